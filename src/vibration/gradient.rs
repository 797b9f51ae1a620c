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

use nalgebra::{DMatrix, DVector, Vector3};

use super::linalg::C64;
use super::response::{force_direction, impact_vector, peak, solve_harmonics, Basis};
use super::{ImpactKernel, Metric, VibrationError, VibrationModel};
use crate::dynamics::{composite_inertias, mass_matrix_derivative_contraction_from, mass_matrix_from_composites};
use crate::kinematics::{forward_kinematics, tip_jacobian, tip_jacobian_contraction};
use crate::model::Robot;

/// The chosen metric's value and its gradient at one configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Gradient {
    /// `d` under `metric`, m.
    pub value: f64,
    /// `∂d/∂q`, m per rad (or per m).
    pub gradient: DVector<f64>,
    /// `x(0)`.
    pub impact_vector: DVector<f64>,
    /// `ω t*` of the peak (`peak` metric only).
    pub peak_phase: Option<f64>,
}

/// `d(q, ω)` under `metric` and `∂d/∂q`. At `d = 0` the gradient is zero.
///
/// The `impact` metric of a 6- or 7-joint arm goes through the fixed-size [`ImpactKernel`]
/// (the same bits); everything else, and what the kernel hands back, through
/// [`displacement_gradient_general`].
pub fn displacement_gradient(
    robot: &Robot,
    model: &VibrationModel,
    q: &[f64],
    omega: f64,
    metric: Metric,
) -> Result<Gradient, VibrationError> {
    if metric == Metric::Impact {
        if let Some(e) = ImpactKernel::new(robot, model).and_then(|k| k.evaluate(q, omega)) {
            return Ok(e.into_gradient(robot.dof(), model.rows));
        }
    }
    displacement_gradient_general(robot, model, q, omega, metric)
}

/// [`displacement_gradient`] by the general path: dynamic sizes, any model and metric.
pub fn displacement_gradient_general(
    robot: &Robot,
    model: &VibrationModel,
    q: &[f64],
    omega: f64,
    metric: Metric,
) -> Result<Gradient, VibrationError> {
    let n = robot.dof();
    let rows = model.rows;
    let kin = forward_kinematics(robot, q);
    let jac = tip_jacobian(&kin);
    let composite = composite_inertias(robot, &kin);
    let mass = mass_matrix_from_composites(&kin, &composite);
    let u = force_direction(model, &kin);
    let harmonics = solve_harmonics(model, &jac, &mass, &u, omega)?;

    let impact_vector = impact_vector(&harmonics);
    let (value, peak_phase) = match metric {
        Metric::Impact => (impact_vector.norm(), None),
        Metric::Peak => {
            let (value, phase) = peak(&harmonics);
            (value, Some(phase))
        }
    };
    let theta = peak_phase.unwrap_or(0.0);
    // a_k φ_k.
    let weights: Vec<C64> =
        model.coefficients.iter().enumerate().map(|(idx, &a)| C64::from_polar(a, (idx + 1) as f64 * theta)).collect();

    let z = weighted_sum(&harmonics.basis, &weights, n);
    // x equals x(θ) of the response up to rounding; `value` is reported as the response
    // computes it, so that it agrees with `displacement` to the bit.
    let x: Vec<f64> = (0..rows).map(|r| (0..n).map(|j| jac[(r, j)] * z[j]).sum()).collect();
    let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm == 0.0 {
        return Ok(Gradient { value, gradient: DVector::zeros(n), impact_vector, peak_phase });
    }
    let r: Vec<f64> = x.iter().map(|v| v / norm).collect();
    let s: Vec<f64> = (0..n).map(|j| (0..rows).map(|i| jac[(i, j)] * r[i]).sum()).collect();
    let (rho, w) = adjoint(&harmonics.basis, &weights, &s, omega);

    // r·(∂J_r/∂q_m) z + ρ·(∂J_vᵀ/∂q_m) u as one contraction of ∂J: column j weighted by
    // a_j = z_j r_v + ρ_j u (linear rows) and b_j = z_j r_ω (angular rows, 6-row response).
    let r_v = Vector3::new(r[0], r[1], r[2]);
    let r_w = if rows == 6 { Vector3::new(r[3], r[4], r[5]) } else { Vector3::zeros() };
    let a: Vec<Vector3<f64>> = (0..n).map(|j| r_v * z[j] + u * rho[j]).collect();
    let b: Vec<Vector3<f64>> = (0..n).map(|j| r_w * z[j]).collect();
    let jacobian_part = tip_jacobian_contraction(&kin, &a, &b);
    let mass_part = mass_matrix_derivative_contraction_from(&kin, &composite, &w);
    // ∂u/∂q_m = ω_m × u when u is the tool axis: ρ·(J_vᵀ ∂u) = (J_v ρ)·(ω_m × u).
    let jv_rho: Vector3<f64> = (0..n).map(|j| jac.fixed_view::<3, 1>(0, j) * rho[j]).sum();
    let gradient = DVector::from_fn(n, |m, _| {
        let turning = if model.force_direction.is_none() { jv_rho.dot(&jac.fixed_view::<3, 1>(3, m).cross(&u)) } else { 0.0 };
        jacobian_part[m] + mass_part[m] + turning
    });
    Ok(Gradient { value, gradient, impact_vector, peak_phase })
}

/// `Re Σ_k w_k v_k` over harmonic-major vectors `v_k`.
fn weighted_real_sum(v: &[C64], weights: &[C64], n: usize) -> Vec<f64> {
    let mut z = vec![0.0; n];
    for (vk, wk) in v.chunks_exact(n).zip(weights) {
        for (zi, vi) in z.iter_mut().zip(vk) {
            *zi += (vi * wk).re;
        }
    }
    z
}

/// `z = Σ_k Re(w_k y_k)`, `w_k = a_k φ_k`.
fn weighted_sum(basis: &Basis, weights: &[C64], n: usize) -> Vec<f64> {
    match basis {
        Basis::Direct { y, .. } => weighted_real_sum(y, weights, n),
        Basis::Reduced { p, y_hat, .. } => mul_vector(p, &weighted_real_sum(y_hat, weights, n)),
    }
}

/// `W += Σ_k (kω)² Re(w_k λ_k y_kᵀ)` over harmonic-major `λ`, `y`.
fn accumulate_w(w: &mut DMatrix<f64>, lambda: &[C64], y: &[C64], weights: &[C64], omega: f64, n: usize) {
    // μ split into real and imaginary parts so that the column updates vectorise.
    let (mut mu_re, mut mu_im) = (vec![0.0; n], vec![0.0; n]);
    for (idx, ((lk, yk), wk)) in lambda.chunks_exact(n).zip(y.chunks_exact(n)).zip(weights).enumerate() {
        let scale = wk * ((idx + 1) as f64 * omega).powi(2);
        for ((re, im), l) in mu_re.iter_mut().zip(mu_im.iter_mut()).zip(lk) {
            let m = l * scale;
            *re = m.re;
            *im = m.im;
        }
        // Column-major: column j is W[.., j].
        for (column, yj) in w.as_mut_slice().chunks_exact_mut(n).zip(yk) {
            for ((x, re), im) in column.iter_mut().zip(&mu_re).zip(&mu_im) {
                *x += re * yj.re - im * yj.im;
            }
        }
    }
}

/// `ρ = Re Σ_k μ_k` and `W = Σ_k (kω)² Re(μ_k y_kᵀ)` with `μ_k = w_k A_k⁻¹ s`.
fn adjoint(basis: &Basis, weights: &[C64], s: &[f64], omega: f64) -> (Vec<f64>, DMatrix<f64>) {
    let n = s.len();
    let mut w = DMatrix::<f64>::zeros(n, n);
    match basis {
        Basis::Direct { factors, y } => {
            let mut lambda = Vec::with_capacity(y.len());
            for lu in factors {
                let start = lambda.len();
                lambda.extend(s.iter().map(|&v| C64::new(v, 0.0)));
                lu.solve_in_place(&mut lambda[start..]);
            }
            accumulate_w(&mut w, &lambda, y, weights, omega, n);
            (weighted_real_sum(&lambda, weights, n), w)
        }
        Basis::Reduced { p, factors, y_hat } => {
            // λ_k = P λ̂_k with λ̂_k = T_k⁻¹ σ, σ = Pᵀ s; then ρ = P Re Σ w_k λ̂_k, W = P Ŵ Pᵀ.
            let sigma: Vec<C64> = (0..n).map(|i| C64::new((0..n).map(|j| p[(j, i)] * s[j]).sum(), 0.0)).collect();
            let lambda = factors.solve_shared(&sigma);
            accumulate_w(&mut w, &lambda, y_hat, weights, omega, n);
            let rho = mul_vector(p, &weighted_real_sum(&lambda, weights, n));
            (rho, congruence(p, &w))
        }
    }
}

/// `P v` for a small square `P`.
fn mul_vector(p: &DMatrix<f64>, v: &[f64]) -> Vec<f64> {
    let n = v.len();
    let mut out = vec![0.0; n];
    for (j, &vj) in v.iter().enumerate() {
        for (o, pij) in out.iter_mut().zip(p.column(j).iter()) {
            *o += pij * vj;
        }
    }
    out
}

/// `P W Pᵀ` for small square matrices, without a general matrix product's set-up.
fn congruence(p: &DMatrix<f64>, w: &DMatrix<f64>) -> DMatrix<f64> {
    let n = p.nrows();
    // T = W Pᵀ (column j of T = W × row j of P).
    let mut t = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        for k in 0..n {
            let pjk = p[(j, k)];
            for i in 0..n {
                t[(i, j)] += w[(i, k)] * pjk;
            }
        }
    }
    let mut out = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        for k in 0..n {
            let tkj = t[(k, j)];
            for i in 0..n {
                out[(i, j)] += p[(i, k)] * tkj;
            }
        }
    }
    out
}
