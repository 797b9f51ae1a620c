//! Oriented bounding boxes and their separating-axis overlap test (Gottschalk, Lin and
//! Manocha, *OBBTree*, 1996): the broad phase that spares most exact queries.

use nalgebra::{Matrix3, Vector3};

/// A box with centre `center`, axes the columns of `rotation`, half extents `half`.
#[derive(Clone, Copy, Debug)]
pub struct Obb {
    pub center: Vector3<f64>,
    pub rotation: Matrix3<f64>,
    pub half: Vector3<f64>,
}

/// Whether two boxes, the first grown by `margin` on every side, overlap (touching counts).
pub fn obb_overlap(a: &Obb, b: &Obb, margin: f64) -> bool {
    let ea = a.half.add_scalar(margin);
    let eb = b.half;
    let r = a.rotation.transpose() * b.rotation;
    let t = a.rotation.transpose() * (b.center - a.center);
    // A tiny epsilon keeps near-parallel edge axes from giving false separations.
    let abs_r = r.abs().add_scalar(1e-12);
    for i in 0..3 {
        let rb = eb.x * abs_r[(i, 0)] + eb.y * abs_r[(i, 1)] + eb.z * abs_r[(i, 2)];
        if t[i].abs() > ea[i] + rb {
            return false;
        }
    }
    for j in 0..3 {
        let ra = ea.x * abs_r[(0, j)] + ea.y * abs_r[(1, j)] + ea.z * abs_r[(2, j)];
        let tj = t.x * r[(0, j)] + t.y * r[(1, j)] + t.z * r[(2, j)];
        if tj.abs() > ra + eb[j] {
            return false;
        }
    }
    for i in 0..3 {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        for j in 0..3 {
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            let ra = ea[i1] * abs_r[(i2, j)] + ea[i2] * abs_r[(i1, j)];
            let rb = eb[j1] * abs_r[(i, j2)] + eb[j2] * abs_r[(i, j1)];
            let tl = t[i2] * r[(i1, j)] - t[i1] * r[(i2, j)];
            if tl.abs() > ra + rb {
                return false;
            }
        }
    }
    true
}

/// The widest gap between two boxes along their six face normals: a lower bound of their
/// distance (negative when they overlap along all six).
pub fn obb_gap(a: &Obb, b: &Obb) -> f64 {
    let r = a.rotation.transpose() * b.rotation;
    let t = a.rotation.transpose() * (b.center - a.center);
    let mut gap = f64::NEG_INFINITY;
    for i in 0..3 {
        let rb = b.half.x * r[(i, 0)].abs() + b.half.y * r[(i, 1)].abs() + b.half.z * r[(i, 2)].abs();
        gap = gap.max(t[i].abs() - a.half[i] - rb);
    }
    for j in 0..3 {
        let ra = a.half.x * r[(0, j)].abs() + a.half.y * r[(1, j)].abs() + a.half.z * r[(2, j)].abs();
        let tj = t.x * r[(0, j)] + t.y * r[(1, j)] + t.z * r[(2, j)];
        gap = gap.max(tj.abs() - ra - b.half[j]);
    }
    gap
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rotation_about;

    /// Against a brute-force twin: sample points of one box and test containment in the other
    /// cannot prove overlap in general, so compare with parry's exact cuboid–cuboid test.
    #[test]
    fn agrees_with_an_exact_cuboid_test() {
        use parry3d_f64::math::{Pose, Vector};
        use parry3d_f64::shape::Cuboid;
        let mut disagreements = 0;
        for k in 0..2000 {
            let f = k as f64;
            let a = Obb { center: Vector3::zeros(), rotation: rotation_about(&Vector3::new(1.0, 2.0, 3.0).normalize(), 0.3 * f), half: Vector3::new(0.3, 0.1, 0.2) };
            let b = Obb {
                center: Vector3::new((f * 0.37).sin() * 0.6, (f * 0.11).cos() * 0.6, (f * 0.07).sin() * 0.6),
                rotation: rotation_about(&Vector3::new(-1.0, 0.5, 2.0).normalize(), 0.7 * f),
                half: Vector3::new(0.05, 0.25, 0.1),
            };
            let pose = |o: &Obb| crate::collision::parry_pose(&crate::math::Pose::new(o.rotation, o.center));
            let exact = parry3d_f64::query::intersection_test(
                &pose(&a),
                &Cuboid::new(Vector::new(a.half.x, a.half.y, a.half.z)),
                &pose(&b),
                &Cuboid::new(Vector::new(b.half.x, b.half.y, b.half.z)),
            )
            .unwrap()
            .intersecting;
            let _ = Pose::identity();
            if exact != obb_overlap(&a, &b, 0.0) {
                disagreements += 1;
            }
        }
        assert_eq!(disagreements, 0);
    }

    /// The face-normal gap never exceeds the exact distance of the two boxes (parry's), and
    /// equals it for boxes apart along a shared axis.
    #[test]
    fn the_face_gap_is_a_lower_bound_of_the_distance_and_tight_along_an_axis() {
        use parry3d_f64::math::Vector;
        use parry3d_f64::shape::Cuboid;
        let pose = |o: &Obb| crate::collision::parry_pose(&crate::math::Pose::new(o.rotation, o.center));
        let cuboid = |o: &Obb| Cuboid::new(Vector::new(o.half.x, o.half.y, o.half.z));
        let (mut apart, mut tight) = (0, 0);
        for k in 0..4000 {
            let f = k as f64;
            let a = Obb { center: Vector3::new(0.1, -0.2, 0.05), rotation: rotation_about(&Vector3::new(1.0, 2.0, 3.0).normalize(), 0.3 * f), half: Vector3::new(0.3, 0.1, 0.2) };
            let b = Obb {
                center: Vector3::new((f * 0.37).sin() * 1.2, (f * 0.11).cos() * 1.2, (f * 0.07).sin() * 1.2),
                rotation: rotation_about(&Vector3::new(-1.0, 0.5, 2.0).normalize(), 0.7 * f),
                half: Vector3::new(0.05, 0.25, 0.1),
            };
            let distance = parry3d_f64::query::distance(&pose(&a), &cuboid(&a), &pose(&b), &cuboid(&b)).unwrap().distance;
            let gap = obb_gap(&a, &b);
            assert!(gap <= distance + 1e-12, "box pair {k}: gap {gap} above the distance {distance}");
            assert_eq!(gap > 0.0, !obb_overlap(&a, &b, 0.0) && gap > 0.0);
            if gap > 0.0 {
                apart += 1;
            }
            // The same boxes turned alike and moved apart along the first box's first axis.
            let c = Obb { center: a.center + a.rotation.column(0) * (0.5 + 0.001 * f), rotation: a.rotation, half: b.half };
            let d = parry3d_f64::query::distance(&pose(&a), &cuboid(&a), &pose(&c), &cuboid(&c)).unwrap().distance;
            assert!((obb_gap(&a, &c) - d).abs() <= 1e-12, "box pair {k}: {} against {d}", obb_gap(&a, &c));
            tight += 1;
        }
        assert!(apart > 1000 && tight == 4000, "{apart} pairs apart");
    }
}
