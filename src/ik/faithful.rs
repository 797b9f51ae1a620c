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
    let (d, grad_d) = hp.d_gradient(q, omega)?;
    Some(cost_gradient_with(hp, q, beta, d, grad_d))
}

/// [`cost_gradient`] with `d` and `∂d/∂q` at `q` given.
fn cost_gradient_with(hp: &HoleProblem, q: &[f64], beta: f64, d: f64, grad_d: DVector<f64>) -> (f64, DVector<f64>) {
    let p = hp.problem;
    let kin = forward_kinematics_from(p.robot, q, &p.world_from_base);
    let jac = tip_jacobian(&kin);
    let dp = kin.tip_position() - hp.hole.position;
    let z = kin.tool_axis();
    let dz = z + hp.hole.normal;
    let cost = 1e4 * dp.norm_squared() + 1e2 * dz.norm_squared() + beta * d * d;
    // ∂c_orn/∂q_j = 2e2 (z + n)·(ω_j × z) = 2e2 ω_j·(z × n).
    let zxn = z.cross(&hp.hole.normal);
    let gradient = jac.fixed_rows::<3>(0).transpose() * (dp * 2e4) + jac.fixed_rows::<3>(3).transpose() * (zxn * 2e2) + grad_d * (2.0 * beta * d);
    (cost, gradient)
}

/// The authors' After from `q_before`, squashed into the limits (a continuous joint is left
/// unsquashed). Returns the final configuration before projection.
pub fn adam_after(hp: &HoleProblem, q_before: &[f64], omega: f64) -> Vec<f64> {
    adam_after_all(hp, &[q_before], omega).pop().expect("one start, one result")
}

/// One start's Adam run in the squashed variable.
struct Run {
    x: Vec<f64>,
    adam: Adam,
    /// Stopped when `d` could not be evaluated.
    running: bool,
}

/// [`adam_after`] of every start in `befores`, advanced together: at each iteration the `d`
/// gradients of all running starts come from one batch of the fixed-size kernel (SIMD lanes),
/// where the problem's `d` is one the kernel covers ([`super::Problem::point_kernel`]). Each
/// start's result is the one [`adam_after`] gives alone, to the bit (the kernel's lanes equal
/// its scalar path).
pub fn adam_after_all(hp: &HoleProblem, befores: &[&[f64]], omega: f64) -> Vec<Vec<f64>> {
    let joints = &hp.problem.robot.joints;
    let squashed: Vec<bool> = joints.iter().map(|j| j.lower.is_finite() && j.upper.is_finite()).collect();
    let to_q = |x: &[f64]| -> Vec<f64> {
        x.iter().zip(joints).zip(&squashed).map(|((&xi, j), &s)| if s { sigmoid(xi) * (j.upper - j.lower) + j.lower } else { xi }).collect()
    };
    let mut runs: Vec<Run> = befores
        .iter()
        .map(|q_before| {
            let x: Vec<f64> = q_before.iter().zip(joints).zip(&squashed).map(|((&q, j), &s)| if s { logit(q, j.lower, j.upper) } else { q }).collect();
            Run { adam: Adam::new(x.len(), LEARNING_RATE), x, running: true }
        })
        .collect();
    for t in 0..ITERATIONS {
        let beta = BETA_START * (BETA_END / BETA_START).powf(t as f64 / (ITERATIONS - 1) as f64);
        let active: Vec<usize> = (0..runs.len()).filter(|&k| runs[k].running).collect();
        if active.is_empty() {
            break;
        }
        let qs: Vec<Vec<f64>> = active.iter().map(|&k| to_q(&runs[k].x)).collect();
        let gradients = hp.d_gradient_all(&qs, omega);
        for ((&k, q), d) in active.iter().zip(&qs).zip(gradients) {
            let Some((d, grad_d)) = d else {
                runs[k].running = false;
                continue;
            };
            let (_, g) = cost_gradient_with(hp, q, beta, d, grad_d);
            let run = &mut runs[k];
            let gx: Vec<f64> = g
                .iter()
                .zip(&run.x)
                .zip(joints)
                .zip(&squashed)
                .map(|(((gi, &xi), j), &s)| if s { gi * sigmoid(xi) * (1.0 - sigmoid(xi)) * (j.upper - j.lower) } else { *gi })
                .collect();
            run.adam.step(&mut run.x, &gx);
        }
    }
    runs.iter().map(|r| to_q(&r.x)).collect()
}
