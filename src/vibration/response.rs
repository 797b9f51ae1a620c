//! Steady-state tip response to the hammer's force at one configuration.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix, DVector, Dyn, Matrix6xX, Vector3, LU};

use super::{Metric, VibrationError, VibrationModel};
use crate::kinematics::Kinematics;

type C64 = Complex<f64>;

/// The tip displacement at one configuration and one fundamental frequency ω.
#[derive(Clone, Debug, PartialEq)]
pub struct Response {
    /// `x(0)`: the displacement at the instant of impact (rows 0–2 m, rows 3–5 rad).
    pub impact_vector: DVector<f64>,
    /// `‖x(0)‖`.
    pub impact: f64,
    /// `max_t ‖x(t)‖` over one period.
    pub peak: f64,
    /// `ω t*` in [0, 2π) at which the peak occurs.
    pub peak_phase: f64,
}

impl Response {
    pub fn metric(&self, metric: Metric) -> f64 {
        match metric {
            Metric::Impact => self.impact,
            Metric::Peak => self.peak,
        }
    }
}

/// The joint-space solutions `y_k = A_k⁻¹ g`, `A_k = K − (kω)² M + j kω C`, `g = J_vᵀ u`,
/// kept with their factorisations for the adjoint pass of the gradient.
pub(super) struct Harmonics {
    pub factors: Vec<LU<C64, Dyn, Dyn>>,
    pub y: Vec<DVector<C64>>,
    /// Tip-space phasors `c_k = a_k J_r y_k`, so that `x(θ) = Σ_k Re(c_k e^{jkθ})`, `θ = ωt`.
    pub tip: Vec<DVector<C64>>,
}

/// The unit force direction: the model's, or else the tool axis.
pub(super) fn force_direction(model: &VibrationModel, kin: &Kinematics) -> Vector3<f64> {
    model.force_direction.unwrap_or_else(|| kin.tool_axis())
}

pub(super) fn solve_harmonics(
    model: &VibrationModel,
    jac: &Matrix6xX<f64>,
    mass: &DMatrix<f64>,
    u: &Vector3<f64>,
    omega: f64,
) -> Result<Harmonics, VibrationError> {
    let n = mass.nrows();
    let g: DVector<f64> = jac.fixed_rows::<3>(0).transpose() * u;
    let g = g.map(|v| C64::new(v, 0.0));
    let jr = jac.rows(0, model.rows).map(|v| C64::new(v, 0.0));
    let mut factors = Vec::with_capacity(model.coefficients.len());
    let mut ys = Vec::with_capacity(model.coefficients.len());
    let mut tip = Vec::with_capacity(model.coefficients.len());
    for (idx, &a) in model.coefficients.iter().enumerate() {
        let w = (idx + 1) as f64 * omega;
        let a_k = DMatrix::from_fn(n, n, |i, j| {
            let re = -w * w * mass[(i, j)] + if i == j { model.stiffness[i] } else { 0.0 };
            let im = if i == j { w * model.damping[i] } else { 0.0 };
            C64::new(re, im)
        });
        let lu = a_k.lu();
        let y = lu.solve(&g).ok_or(VibrationError::Singular { harmonic: idx + 1, omega })?;
        tip.push(&jr * &y * C64::new(a, 0.0));
        ys.push(y);
        factors.push(lu);
    }
    Ok(Harmonics { factors, y: ys, tip })
}

/// `x(θ)`, `x'(θ)`, `x''(θ)` of `x(θ) = Σ_k Re(c_k e^{jkθ})`.
fn tip_at(tip: &[DVector<C64>], theta: f64) -> [DVector<f64>; 3] {
    let rows = tip[0].len();
    let mut out = [DVector::zeros(rows), DVector::zeros(rows), DVector::zeros(rows)];
    for (idx, c) in tip.iter().enumerate() {
        let k = (idx + 1) as f64;
        let (s, co) = (k * theta).sin_cos();
        for r in 0..rows {
            let v = c[r] * C64::new(co, s);
            out[0][r] += v.re;
            out[1][r] -= k * v.im;
            out[2][r] -= k * k * v.re;
        }
    }
    out
}

/// The global maximum of `‖x(θ)‖` over one period: a dense sample, then a safeguarded Newton
/// refinement of `d/dθ ‖x‖² = 0` from every sampled local maximum.
pub(super) fn peak(tip: &[DVector<C64>]) -> (f64, f64) {
    let h = tip.len();
    let samples = (64 * h).max(128);
    let step = 2.0 * PI / samples as f64;
    let f: Vec<f64> = (0..samples).map(|i| tip_at(tip, i as f64 * step)[0].norm_squared()).collect();
    let mut best = (f[0], 0.0);
    for i in 0..samples {
        let (prev, next) = (f[(i + samples - 1) % samples], f[(i + 1) % samples]);
        if f[i] < prev || f[i] < next {
            continue;
        }
        let (value, theta) = refine(tip, i as f64 * step, step);
        if value > best.0 {
            best = (value, theta);
        }
    }
    (best.0.sqrt(), best.1.rem_euclid(2.0 * PI))
}

/// Maximises `‖x‖²` in `[θ0 − step, θ0 + step]`.
fn refine(tip: &[DVector<C64>], theta0: f64, step: f64) -> (f64, f64) {
    let slope = |t: f64| {
        let [x, dx, ddx] = tip_at(tip, t);
        (x.norm_squared(), 2.0 * x.dot(&dx), 2.0 * (dx.norm_squared() + x.dot(&ddx)))
    };
    let (mut lo, mut hi) = (theta0 - step, theta0 + step);
    let (f0, _, _) = slope(theta0);
    if slope(lo).1 < 0.0 || slope(hi).1 > 0.0 {
        return (f0, theta0);
    }
    let mut t = theta0;
    for _ in 0..60 {
        let (_, d1, d2) = slope(t);
        if d1 > 0.0 { lo = t } else { hi = t }
        let newton = if d2 < 0.0 { t - d1 / d2 } else { f64::NAN };
        let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if (next - t).abs() <= 1e-15 * (1.0 + t.abs()) {
            t = next;
            break;
        }
        t = next;
    }
    let (ft, _, _) = slope(t);
    if ft >= f0 { (ft, t) } else { (f0, theta0) }
}

/// `x(0)`, `‖x(0)‖` and the peak over one period at fundamental ω (rad/s), for the Jacobian and
/// mass matrix at the configuration that `kin` places.
pub fn displacement(
    model: &VibrationModel,
    kin: &Kinematics,
    jac: &Matrix6xX<f64>,
    mass: &DMatrix<f64>,
    omega: f64,
) -> Result<Response, VibrationError> {
    let u = force_direction(model, kin);
    let harmonics = solve_harmonics(model, jac, mass, &u, omega)?;
    let impact_vector = harmonics.tip.iter().fold(DVector::zeros(model.rows), |acc, c| acc + c.map(|v| v.re));
    let (peak, peak_phase) = peak(&harmonics.tip);
    let impact = impact_vector.norm();
    Ok(Response { impact_vector, impact, peak, peak_phase })
}
