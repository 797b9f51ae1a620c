//! Small rigid-body math: poses as (rotation matrix, translation), rotations from URDF
//! roll-pitch-yaw and axis-angle, and spatial (6-D) motion vectors in world axes.
//!
//! Rotations are kept as matrices (as Pinocchio does): composing and applying them is a few
//! multiply-adds with no normalisation, and they compare to the fixtures without conversion.

use nalgebra::{Matrix3, Vector3};

/// A rigid transform `a_from_b`: a point `p_b` maps to `rotation * p_b + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        translation: Vector3::new(0.0, 0.0, 0.0),
    };

    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Pose {
        Pose { rotation, translation }
    }

    /// The URDF `<origin xyz rpy>`: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
        Pose::new(rotation_from_rpy(rpy), Vector3::from(xyz))
    }

    /// `self ∘ other`: with `self = a_from_b` and `other = b_from_c`, returns `a_from_c`.
    #[inline]
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    pub fn inverse(&self) -> Pose {
        let rt = self.rotation.transpose();
        Pose { rotation: rt, translation: -(rt * self.translation) }
    }
}

/// `Rz(yaw) Ry(pitch) Rx(roll)`, the URDF convention.
pub fn rotation_from_rpy([roll, pitch, yaw]: [f64; 3]) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Rotation by `angle` about the unit vector `axis` (Rodrigues' formula).
#[inline]
pub fn rotation_about(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    rotation_from_sin_cos(axis, s, c)
}

/// [`rotation_about`] from the angle's sine `s` and cosine `c`.
#[inline]
pub fn rotation_from_sin_cos(axis: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    Matrix3::new(
        t * x * x + c,
        t * x * y - s * z,
        t * x * z + s * y,
        t * x * y + s * z,
        t * y * y + c,
        t * y * z - s * x,
        t * x * z - s * y,
        t * y * z + s * x,
        t * z * z + c,
    )
}

/// A spatial motion vector (twist) in world axes, its linear part taken at the world origin:
/// a body turning at `angular` about an axis through `p` has `linear = p × angular`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub angular: Vector3<f64>,
    pub linear: Vector3<f64>,
}

/// A spatial force vector (wrench) in world axes, its moment taken about the world origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    pub moment: Vector3<f64>,
    pub force: Vector3<f64>,
}

impl Motion {
    pub const ZERO: Motion = Motion { angular: Vector3::new(0.0, 0.0, 0.0), linear: Vector3::new(0.0, 0.0, 0.0) };

    /// `self × other` (Featherstone's `crm`): the rate of change of `other` when it is carried
    /// along by a body moving with twist `self`.
    #[inline]
    pub fn cross(&self, other: &Motion) -> Motion {
        Motion {
            angular: self.angular.cross(&other.angular),
            linear: self.angular.cross(&other.linear) + self.linear.cross(&other.angular),
        }
    }

    /// The power pairing `self · f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.angular.dot(&f.moment) + self.linear.dot(&f.force)
    }

    /// Velocity, in world axes, of the point `p` of a body moving with this twist.
    #[inline]
    pub fn velocity_at(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.linear + self.angular.cross(p)
    }
}

/// Spatial inertia about the world origin, in world axes: mass `m`, first moment `h = m c`,
/// and rotational inertia `i_o` about the origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialInertia {
    pub mass: f64,
    pub first_moment: Vector3<f64>,
    pub inertia_origin: Matrix3<f64>,
}

impl SpatialInertia {
    pub const ZERO: SpatialInertia =
        SpatialInertia { mass: 0.0, first_moment: Vector3::new(0.0, 0.0, 0.0), inertia_origin: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) };

    /// From mass, centre of mass `com` and rotational inertia `i_com` about it, all in world.
    pub fn from_com(mass: f64, com: &Vector3<f64>, i_com: &Matrix3<f64>) -> SpatialInertia {
        let shift = Matrix3::identity() * com.norm_squared() - com * com.transpose();
        SpatialInertia { mass, first_moment: com * mass, inertia_origin: i_com + shift * mass }
    }

    #[inline]
    pub fn add(&self, other: &SpatialInertia) -> SpatialInertia {
        SpatialInertia {
            mass: self.mass + other.mass,
            first_moment: self.first_moment + other.first_moment,
            inertia_origin: self.inertia_origin + other.inertia_origin,
        }
    }

    /// The momentum `I v` of a body moving with twist `v`.
    #[inline]
    pub fn apply(&self, v: &Motion) -> Force {
        Force {
            moment: self.inertia_origin * v.angular + self.first_moment.cross(&v.linear),
            force: v.linear * self.mass + v.angular.cross(&self.first_moment),
        }
    }
}

/// The skew matrix `[v]×` with `[v]× w = v × w`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_matches_product_of_elementary_rotations() {
        let (r, p, y) = (0.3, -1.1, 2.4);
        let rx = rotation_about(&Vector3::x(), r);
        let ry = rotation_about(&Vector3::y(), p);
        let rz = rotation_about(&Vector3::z(), y);
        let diff = rotation_from_rpy([r, p, y]) - rz * ry * rx;
        assert!(diff.norm() < 1e-15, "{diff}");
    }

    #[test]
    fn spatial_inertia_gives_kinetic_energy_of_point_mass() {
        let c = Vector3::new(0.3, -0.2, 0.5);
        let inertia = SpatialInertia::from_com(2.0, &c, &Matrix3::zeros());
        let v = Motion { angular: Vector3::new(0.1, 0.7, -0.4), linear: Vector3::new(0.2, 0.0, 1.0) };
        let energy = 0.5 * v.dot(&inertia.apply(&v));
        let point_velocity = v.velocity_at(&c);
        assert!((energy - point_velocity.norm_squared()).abs() < 1e-15);
    }

    #[test]
    fn pose_inverse_composes_to_identity() {
        let a = Pose::from_xyz_rpy([0.1, 0.2, -0.3], [0.4, 0.5, 0.6]);
        let e = a.compose(&a.inverse());
        assert!((e.rotation - Matrix3::identity()).norm() < 1e-15);
        assert!(e.translation.norm() < 1e-15);
    }
}
