//! Forward kinematics and the geometric Jacobian of the tip.

use nalgebra::{Matrix6xX, Vector3};

use crate::math::{rotation_about, Motion, Pose};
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
    assert_eq!(q.len(), robot.dof(), "joint vector length must equal the robot's dof");
    let n = robot.dof();
    let mut world_from_body = Vec::with_capacity(n + 1);
    let mut joint_motion = Vec::with_capacity(n);
    world_from_body.push(*world_from_root);
    for (i, joint) in robot.joints.iter().enumerate() {
        let world_from_joint = world_from_body[i].compose(&joint.parent_from_joint);
        let axis = world_from_joint.rotation * joint.axis;
        let (motion, joint_from_child) = match joint.kind {
            JointKind::Prismatic => (
                Motion { angular: Vector3::zeros(), linear: axis },
                Pose::new(nalgebra::Matrix3::identity(), joint.axis * q[i]),
            ),
            JointKind::Revolute | JointKind::Continuous => (
                Motion { angular: axis, linear: world_from_joint.translation.cross(&axis) },
                Pose::new(rotation_about(&joint.axis, q[i]), Vector3::zeros()),
            ),
        };
        joint_motion.push(motion);
        world_from_body.push(world_from_joint.compose(&joint_from_child));
    }
    let world_from_tip = world_from_body[n].compose(&robot.body_from_tip);
    Kinematics { world_from_body, joint_motion, world_from_tip }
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
