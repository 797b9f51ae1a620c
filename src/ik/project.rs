//! Projection of a configuration onto a hole's task manifold by damped Gauss–Newton.
//!
//! Residual `f(q) = [p(q) − p_hole; z(q) + n]` (tip position, tool axis against the target
//! axis `−n`), Jacobian `[J_v; −[z]× J_ω]` (rank 5: rotation about the axis is free). Steps
//! `Δq = −Jᵀ (J Jᵀ + μ² I)⁻¹ f`, at most `max_step` long, clamped to the joint limits. A start
//! that stops converging (its residual not halved over 10 iterations) is given up early.

use nalgebra::{DMatrix, DVector, Matrix6, Vector3, Vector6};

use crate::kinematics::{forward_kinematics_from, tip_jacobian};
use crate::math::{skew, Pose};
use crate::model::Robot;
use crate::task::Hole;

/// Tolerances and budget of the projection.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectSettings {
    /// m; default 1e-4 (0.1 mm).
    pub position_tolerance: f64,
    /// rad; default 0.1° in rad.
    pub axis_tolerance: f64,
    /// Default 100.
    pub max_iterations: usize,
    /// Damping μ; default 1e-3.
    pub damping: f64,
    /// Longest joint-space step (rad); default 0.5.
    pub max_step: f64,
}

impl Default for ProjectSettings {
    fn default() -> Self {
        ProjectSettings { position_tolerance: 1e-4, axis_tolerance: 0.1f64.to_radians(), max_iterations: 100, damping: 1e-3, max_step: 0.5 }
    }
}

/// `(‖p − p_hole‖, angle between the tool axis and −n)` at `q`.
pub fn hole_error(robot: &Robot, world_from_base: &Pose, hole: &Hole, q: &[f64]) -> (f64, f64) {
    let kin = forward_kinematics_from(robot, q, world_from_base);
    let position = (kin.tip_position() - hole.position).norm();
    let axis = kin.tool_axis().dot(&-hole.normal).clamp(-1.0, 1.0).acos();
    (position, axis)
}

/// Projects `q0` onto the hole; `None` if it does not converge within the limits.
pub fn project_to_hole(robot: &Robot, world_from_base: &Pose, hole: &Hole, q0: &[f64], settings: &ProjectSettings) -> Option<Vec<f64>> {
    let n = robot.dof();
    let target_axis: Vector3<f64> = -hole.normal;
    let mut q = q0.to_vec();
    let mut checkpoint = f64::INFINITY;
    for iteration in 0..settings.max_iterations {
        let kin = forward_kinematics_from(robot, &q, world_from_base);
        let z = kin.tool_axis();
        let dp = kin.tip_position() - hole.position;
        let dz = z - target_axis;
        let axis_angle = z.dot(&target_axis).clamp(-1.0, 1.0).acos();
        if dp.norm() <= settings.position_tolerance && axis_angle <= settings.axis_tolerance && robot.within_limits(&q) {
            return Some(q);
        }
        let residual = dp.norm() + 0.1 * dz.norm();
        if iteration % 10 == 0 {
            if residual > 0.5 * checkpoint {
                return None;
            }
            checkpoint = residual;
        }
        let jac = tip_jacobian(&kin);
        let mut a = DMatrix::zeros(6, n);
        a.view_mut((0, 0), (3, n)).copy_from(&jac.fixed_rows::<3>(0));
        a.view_mut((3, 0), (3, n)).copy_from(&(-skew(&z) * jac.fixed_rows::<3>(3)));
        let f = Vector6::new(dp.x, dp.y, dp.z, dz.x, dz.y, dz.z);
        let jjt: Matrix6<f64> = (&a * a.transpose()).fixed_view::<6, 6>(0, 0).into_owned() + Matrix6::identity() * settings.damping.powi(2);
        let y = jjt.cholesky()?.solve(&f);
        let mut step: DVector<f64> = a.transpose() * DVector::from_column_slice(y.as_slice());
        let length = step.norm();
        if length > settings.max_step {
            step *= settings.max_step / length;
        }
        for (i, j) in robot.joints.iter().enumerate() {
            q[i] = (q[i] - step[i]).clamp(j.lower, j.upper);
        }
    }
    None
}
