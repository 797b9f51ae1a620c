//! Forward kinematics and the geometric Jacobian of the tip.

use nalgebra::{Matrix3, Matrix6xX, Vector3};

use crate::math::{rotation_from_sin_cos, Motion, Pose};
use crate::model::{JointKind, Robot};

/// Placements at one configuration. Computed by [`forward_kinematics`], read by everything
/// downstream (Jacobian, mass matrix, collision), so that no call order has to be remembered.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// `world_from_body[b]` for the `n + 1` bodies (`0` = root).
    pub world_from_body: Vec<Pose>,
    /// Unit twist of each joint at the world origin, world axes: `[z; p × z]` for a revolute
    /// joint with axis `z` through `p`, `[0; z]` for a prismatic one.
    pub joint_motion: Vec<Motion>,
    /// The tip frame.
    pub world_from_tip: Pose,
}

impl Kinematics {
    pub fn tip_position(&self) -> Vector3<f64> {
        self.world_from_tip.translation
    }

    /// The tool axis: the tip frame's +z in world axes.
    pub fn tool_axis(&self) -> Vector3<f64> {
        self.world_from_tip.rotation.column(2).into_owned()
    }
}

/// Places every body and the tip at `q` (`q.len() == robot.dof()`, see
/// [`Robot::check_configuration`]), the root at the world origin.
pub fn forward_kinematics(robot: &Robot, q: &[f64]) -> Kinematics {
    forward_kinematics_from(robot, q, &Pose::IDENTITY)
}

/// As [`forward_kinematics`], with the root link placed at `world_from_root`.
pub fn forward_kinematics_from(robot: &Robot, q: &[f64], world_from_root: &Pose) -> Kinematics {
    forward_kinematics_by(robot, q, world_from_root, f64::sin_cos)
}

/// As [`forward_kinematics_from`], with the joints' sines and cosines by `sin_cos`.
pub fn forward_kinematics_by(robot: &Robot, q: &[f64], world_from_root: &Pose, sin_cos: fn(f64) -> (f64, f64)) -> Kinematics {
    let n = robot.dof();
    let mut world_from_body = Vec::with_capacity(n + 1);
    let mut joint_motion = Vec::with_capacity(n);
    world_from_body.push(*world_from_root);
    let world_from_tip = walk(robot, q, world_from_root, sin_cos, |_, child, motion| {
        world_from_body.push(*child);
        joint_motion.push(motion);
    });
    Kinematics { world_from_body, joint_motion, world_from_tip }
}

/// The tip frame at `q`, the joints' unit twists written into `motions` (at least `dof` long):
/// the operations of [`forward_kinematics_from`], so the same bits, without allocation.
pub fn tip_and_motions_into(robot: &Robot, q: &[f64], world_from_root: &Pose, motions: &mut [Motion]) -> Pose {
    tip_and_motions_by(robot, q, world_from_root, f64::sin_cos, motions)
}

/// As [`tip_and_motions_into`], with the joints' sines and cosines by `sin_cos`: the operations
/// of [`forward_kinematics_by`].
pub fn tip_and_motions_by(robot: &Robot, q: &[f64], world_from_root: &Pose, sin_cos: fn(f64) -> (f64, f64), motions: &mut [Motion]) -> Pose {
    walk(robot, q, world_from_root, sin_cos, |i, _, motion| motions[i] = motion)
}

/// Places the bodies in order from `world_from_root`, handing each joint's index, its child
/// body placed and its unit twist to `visit`; returns the tip frame.
#[inline(always)]
fn walk(robot: &Robot, q: &[f64], world_from_root: &Pose, sin_cos: fn(f64) -> (f64, f64), mut visit: impl FnMut(usize, &Pose, Motion)) -> Pose {
    assert_eq!(q.len(), robot.dof(), "joint vector length must equal the robot's dof");
    // The body placed last, kept at hand rather than read back from a list.
    let mut current = *world_from_root;
    for (i, joint) in robot.joints.iter().enumerate() {
        let world_from_joint = current.compose(&joint.parent_from_joint);
        let axis = world_from_joint.rotation * joint.axis;
        let motion = match joint.kind {
            JointKind::Prismatic => Motion { angular: Vector3::zeros(), linear: axis },
            JointKind::Revolute | JointKind::Continuous => Motion { angular: axis, linear: world_from_joint.translation.cross(&axis) },
        };
        current = child_placement(joint, &world_from_joint, q[i], sin_cos(q[i]));
        visit(i, &current, motion);
    }
    current.compose(&robot.body_from_tip)
}

/// The child body of `joint` placed, from the joint frame placed and the joint's value (and
/// its sine and cosine).
#[inline(always)]
fn child_placement(joint: &crate::model::Joint, world_from_joint: &Pose, q: f64, trig: (f64, f64)) -> Pose {
    match joint.kind {
        JointKind::Prismatic => world_from_joint.compose(&Pose::new(Matrix3::identity(), joint.axis * q)),
        JointKind::Revolute | JointKind::Continuous => Pose::new(turned(&world_from_joint.rotation, &joint.axis, trig), world_from_joint.translation),
    }
}

/// The bodies' placements of [`forward_kinematics_by`] with the sines and cosines of
/// [`super::trig::sin_cos`] (the same operations, so the same bits) into `out` (cleared first;
/// `out[0]` is the root), without the joints' twists or the tip: what a collision check needs,
/// with no allocation once `out` has room.
pub fn body_placements_into(robot: &Robot, q: &[f64], world_from_root: &Pose, out: &mut Vec<Pose>) {
    assert_eq!(q.len(), robot.dof(), "joint vector length must equal the robot's dof");
    out.clear();
    out.push(*world_from_root);
    let mut current = *world_from_root;
    for (joint, &x) in robot.joints.iter().zip(q) {
        let world_from_joint = current.compose(&joint.parent_from_joint);
        let trig = if joint.kind == JointKind::Prismatic { (0.0, 1.0) } else { super::trig::sin_cos(x) };
        current = child_placement(joint, &world_from_joint, x, trig);
        out.push(current);
    }
}

/// `w · R(axis, angle)` (Rodrigues' rotation, [`crate::math::rotation_about`]) from the angle's sine and cosine. For an axis along ±x, ±y
/// or ±z (most joints) only the two columns in the plane of rotation are mixed: each entry of
/// the product is then a sum of two non-zero terms (the third is a product with an exact
/// zero), which is the general product's value in any order of summation.
fn turned(w: &Matrix3<f64>, axis: &Vector3<f64>, (s, c): (f64, f64)) -> Matrix3<f64> {
    let Some((k, sign)) = (0..3).find(|&k| axis[k].abs() == 1.0 && axis[(k + 1) % 3] == 0.0 && axis[(k + 2) % 3] == 0.0).map(|k| (k, axis[k])) else {
        return w * rotation_from_sin_cos(axis, s, c);
    };
    // R[u][u] = R[v][v] = c, R[v][u] = ±s, R[u][v] = ∓s, R[k][k] = (1 − c) + c.
    let (u, v) = ((k + 1) % 3, (k + 2) % 3);
    let s = if sign > 0.0 { s } else { -s };
    let mut out = Matrix3::zeros();
    for i in 0..3 {
        out[(i, u)] = w[(i, u)] * c + w[(i, v)] * s;
        out[(i, v)] = w[(i, u)] * -s + w[(i, v)] * c;
        out[(i, k)] = w[(i, k)] * ((1.0 - c) + c);
    }
    out
}

/// The 6×n geometric Jacobian of the tip point in world axes: rows 0–2 the tip's linear
/// velocity, rows 3–5 its angular velocity, per unit joint rate.
pub fn tip_jacobian(kin: &Kinematics) -> Matrix6xX<f64> {
    let p = kin.tip_position();
    let n = kin.joint_motion.len();
    let mut jac = Matrix6xX::zeros(n);
    for (i, s) in kin.joint_motion.iter().enumerate() {
        // z × (p_tip − p_joint) written as v_O + ω × p_tip.
        let v = s.velocity_at(&p);
        jac.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        jac.fixed_view_mut::<3, 1>(3, i).copy_from(&s.angular);
    }
    jac
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::rotation_about;
    use rand::{Rng, SeedableRng};

    /// The placements as first written: every joint's rotation made whole and composed.
    fn reference(robot: &Robot, q: &[f64], world_from_root: &Pose) -> Vec<Pose> {
        let mut out = vec![*world_from_root];
        for (i, joint) in robot.joints.iter().enumerate() {
            let world_from_joint = out[i].compose(&joint.parent_from_joint);
            let child = match joint.kind {
                JointKind::Prismatic => Pose::new(Matrix3::identity(), joint.axis * q[i]),
                _ => Pose::new(rotation_about(&joint.axis, q[i]), Vector3::zeros()),
            };
            out.push(world_from_joint.compose(&child));
        }
        out
    }

    #[test]
    fn placements_are_those_of_whole_rotations_composed() {
        let robot = crate::model::panda("bar_tip").unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let root = Pose::new(rotation_about(&Vector3::new(0.0, 0.6, 0.8), 0.7), Vector3::new(0.5, -1.0, 0.25));
        // The Panda's axes are ±z; the same arm with its axes along ±x, ±y and off-axis.
        let mut turned_robot = robot.clone();
        for (i, joint) in turned_robot.joints.iter_mut().enumerate() {
            joint.axis = [Vector3::x(), -Vector3::y(), -Vector3::z(), Vector3::y(), -Vector3::x(), Vector3::new(0.0, 0.6, -0.8), Vector3::z()][i % 7];
        }
        for r in [&robot, &turned_robot] {
            for _ in 0..200 {
                let q: Vec<f64> = r.joints.iter().map(|j| rng.random_range(j.lower..=j.upper)).collect();
                let fast = forward_kinematics_from(r, &q, &root).world_from_body;
                for (a, b) in fast.iter().zip(reference(r, &q, &root)) {
                    assert_eq!(a.rotation, b.rotation, "at {q:?}");
                    assert_eq!(a.translation, b.translation, "at {q:?}");
                }
            }
        }
    }

    /// The placements alone are those of the full forward kinematics with the same sines and
    /// cosines, to the bit, for revolute and prismatic joints, into a buffer reused from call to
    /// call.
    #[test]
    fn body_placements_alone_are_the_forward_kinematics_placements() {
        let robot = crate::model::panda("bar_tip").unwrap();
        let mut sliding = robot.clone();
        sliding.joints[2].kind = JointKind::Prismatic;
        sliding.joints[2].axis = Vector3::new(0.0, 0.6, 0.8);
        (sliding.joints[2].lower, sliding.joints[2].upper) = (-0.2, 0.3);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(8);
        let root = Pose::new(rotation_about(&Vector3::new(0.6, 0.0, 0.8), -0.4), Vector3::new(-0.3, 0.2, 0.1));
        let mut out = Vec::new();
        for r in [&robot, &sliding] {
            for _ in 0..200 {
                let q: Vec<f64> = r.joints.iter().map(|j| rng.random_range(j.lower..=j.upper)).collect();
                body_placements_into(r, &q, &root, &mut out);
                let full = forward_kinematics_by(r, &q, &root, crate::kinematics::trig::sin_cos).world_from_body;
                assert_eq!(out.len(), full.len());
                for (a, b) in out.iter().zip(&full) {
                    assert_eq!(a.rotation, b.rotation, "at {q:?}");
                    assert_eq!(a.translation, b.translation, "at {q:?}");
                }
            }
        }
    }
}
