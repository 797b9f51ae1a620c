//! The exact gradient of the displacement with respect to `q`, by the adjoint method.
//!
//! With `x = J_r z`, `z = Σ_k a_k Re(φ_k y_k)`, `y_k = A_k⁻¹ g`, `g = J_vᵀ u` and `φ_k = e^{jkθ}`
//! (`θ = 0` for `impact`, the maximising phase for `peak`, where the envelope theorem makes the
//! derivative of the maximum that of `‖x(θ*)‖`), `d = ‖x‖`, `r = x/d`, `s = J_rᵀ r`:
//!
//! `∂d/∂q_m = r·(∂J_r/∂q_m) z + ρ·∂g/∂q_m + Σ_ij (∂M/∂q_m)_ij W_ij`
//!
//! with `λ_k = A_k⁻¹ s` (`A_k` is complex symmetric), `μ_k = a_k φ_k λ_k`, `ρ = Re Σ_k μ_k`, and
//! `W = Σ_k (kω)² Re(μ_k y_kᵀ)`. One extra solve per harmonic, whatever `n`.

use nalgebra::{Complex, DMatrix, DVector};

use super::response::{force_direction, peak, solve_harmonics};
use super::{Metric, Response, VibrationError, VibrationModel};
use crate::dynamics::{mass_matrix, mass_matrix_derivatives};
use crate::kinematics::{forward_kinematics, tip_jacobian, tip_jacobian_derivatives};
use crate::model::Robot;

/// The chosen metric's value and its gradient at one configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Gradient {
    /// `d` under `metric`, m.
    pub value: f64,
    /// `∂d/∂q`, m per rad (or per m).
    pub gradient: DVector<f64>,
    pub response: Response,
}

/// `d(q, ω)` under `metric` and `∂d/∂q`. At `d = 0` the gradient is zero.
pub fn displacement_gradient(
    robot: &Robot,
    model: &VibrationModel,
    q: &[f64],
    omega: f64,
    metric: Metric,
) -> Result<Gradient, VibrationError> {
    let n = robot.dof();
    let kin = forward_kinematics(robot, q);
    let jac = tip_jacobian(&kin);
    let mass = mass_matrix(robot, &kin);
    let u = force_direction(model, &kin);
    let harmonics = solve_harmonics(model, &jac, &mass, &u, omega)?;

    let impact_vector = harmonics.tip.iter().fold(DVector::zeros(model.rows), |acc, c| acc + c.map(|v| v.re));
    let (peak_value, peak_phase) = peak(&harmonics.tip);
    let response = Response { impact: impact_vector.norm(), impact_vector, peak: peak_value, peak_phase };
    let theta = match metric {
        Metric::Impact => 0.0,
        Metric::Peak => peak_phase,
    };
    let phase: Vec<Complex<f64>> = (1..=model.coefficients.len()).map(|k| Complex::from_polar(1.0, k as f64 * theta)).collect();

    let z = harmonics
        .y
        .iter()
        .zip(&model.coefficients)
        .zip(&phase)
        .fold(DVector::zeros(n), |acc, ((y, &a), &p)| acc + y.map(|v| (v * p).re * a));
    let jr = jac.rows(0, model.rows);
    let x = &jr * &z;
    // Reported as the response computes it (the same number up to rounding as ‖x‖).
    let value = response.metric(metric);
    if x.norm() == 0.0 {
        return Ok(Gradient { value, gradient: DVector::zeros(n), response });
    }
    let r = &x / x.norm();
    let s = (jr.transpose() * &r).map(|v| Complex::new(v, 0.0));

    let mut rho = DVector::zeros(n);
    let mut w = DMatrix::zeros(n, n);
    for (idx, ((lu, y), (&a, &p))) in harmonics.factors.iter().zip(&harmonics.y).zip(model.coefficients.iter().zip(&phase)).enumerate() {
        let lambda = lu.solve(&s).ok_or(VibrationError::Singular { harmonic: idx + 1, omega })?;
        let mu = lambda * (p * a);
        rho += mu.map(|v| v.re);
        let wk = (idx + 1) as f64 * omega;
        for j in 0..n {
            for i in 0..n {
                w[(i, j)] += wk * wk * (mu[i] * y[j]).re;
            }
        }
    }

    let d_jac = tip_jacobian_derivatives(&kin);
    let d_mass = mass_matrix_derivatives(robot, &kin);
    let jv = jac.fixed_rows::<3>(0);
    let gradient = DVector::from_fn(n, |m, _| {
        let dj = &d_jac[m];
        let dx = dj.rows(0, model.rows) * &z;
        let mut dg = dj.fixed_rows::<3>(0).transpose() * u;
        if model.force_direction.is_none() {
            let du = jac.fixed_view::<3, 1>(3, m).cross(&u);
            dg += jv.transpose() * du;
        }
        r.dot(&dx) + rho.dot(&dg) + d_mass[m].dot(&w)
    });
    Ok(Gradient { value, gradient, response })
}
