//! Faithful mode's After (the authors' method): Adam at learning rate 0.01 for 1000 iterations
//! on `c = c_pos + c_orn + β d²` with β rising geometrically from 1e-5 to 1e6, on the squashed
//! variable, from the Before configuration; then the exact projection onto the task.

use nalgebra::DVector;

use super::adam::{logit, sigmoid, Adam};
use super::problem::HoleProblem;
use crate::kinematics::{forward_kinematics_from, tip_jacobian};

/// Iterations and learning rate of the authors' After stage.
pub const ITERATIONS: usize = 1000;
pub const LEARNING_RATE: f64 = 0.01;
const BETA_START: f64 = 1e-5;
const BETA_END: f64 = 1e6;

/// `c(q)` and `∂c/∂q`: `c_pos = 1e4 ‖p − p_hole‖²`, `c_orn = 1e2 ‖z + n‖²`, `c_disp = d²`.
pub fn cost_gradient(hp: &HoleProblem, q: &[f64], omega: f64, beta: f64) -> Option<(f64, DVector<f64>)> {
    let p = hp.problem;
    let kin = forward_kinematics_from(p.robot, q, &p.world_from_base);
    let jac = tip_jacobian(&kin);
    let dp = kin.tip_position() - hp.hole.position;
    let z = kin.tool_axis();
    let dz = z + hp.hole.normal;
    let (d, grad_d) = hp.d_gradient(q, omega)?;
    let cost = 1e4 * dp.norm_squared() + 1e2 * dz.norm_squared() + beta * d * d;
    // ∂c_orn/∂q_j = 2e2 (z + n)·(ω_j × z) = 2e2 ω_j·(z × n).
    let zxn = z.cross(&hp.hole.normal);
    let gradient = jac.fixed_rows::<3>(0).transpose() * (dp * 2e4) + jac.fixed_rows::<3>(3).transpose() * (zxn * 2e2) + grad_d * (2.0 * beta * d);
    Some((cost, gradient))
}

/// The authors' After from `q_before`, squashed into the limits (a continuous joint is left
/// unsquashed). Returns the final configuration before projection.
pub fn adam_after(hp: &HoleProblem, q_before: &[f64], omega: f64) -> Vec<f64> {
    let joints = &hp.problem.robot.joints;
    let squashed: Vec<bool> = joints.iter().map(|j| j.lower.is_finite() && j.upper.is_finite()).collect();
    let mut x: Vec<f64> = q_before.iter().zip(joints).zip(&squashed).map(|((&q, j), &s)| if s { logit(q, j.lower, j.upper) } else { q }).collect();
    let to_q = |x: &[f64]| -> Vec<f64> {
        x.iter().zip(joints).zip(&squashed).map(|((&xi, j), &s)| if s { sigmoid(xi) * (j.upper - j.lower) + j.lower } else { xi }).collect()
    };
    let mut adam = Adam::new(x.len(), LEARNING_RATE);
    for t in 0..ITERATIONS {
        let beta = BETA_START * (BETA_END / BETA_START).powf(t as f64 / (ITERATIONS - 1) as f64);
        let q = to_q(&x);
        let Some((_, g)) = cost_gradient(hp, &q, omega, beta) else { break };
        let gx: Vec<f64> = g
            .iter()
            .zip(&x)
            .zip(joints)
            .zip(&squashed)
            .map(|(((gi, &xi), j), &s)| if s { gi * sigmoid(xi) * (1.0 - sigmoid(xi)) * (j.upper - j.lower) } else { *gi })
            .collect();
        adam.step(&mut x, &gx);
    }
    to_q(&x)
}
