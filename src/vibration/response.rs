//! Steady-state tip response to the hammer's force at one configuration.

use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};

use super::linalg::{tridiagonalize, ComplexLu, TridiagonalFamily, C64};
use super::{Metric, VibrationError, VibrationModel};
use crate::kinematics::Kinematics;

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

/// The joint-space response to `g = J_vᵀ u` at every harmonic, `y_k = A_k⁻¹ g` with
/// `A_k = K − (kω)² M + j kω C`, in the form the gradient's adjoint pass needs.
pub(super) struct Harmonics {
    pub rows: usize,
    /// Tip phasors `c_k = a_k J_r y_k`, harmonic-major, so that `x(θ) = Σ_k Re(c_k e^{jkθ})`
    /// with `θ = ωt`.
    pub tip: Vec<C64>,
    pub basis: Basis,
}

/// How the harmonics were solved.
pub(super) enum Basis {
    /// Any diagonal `K`, `C`: one complex LU per harmonic, and `y_k` (harmonic-major).
    Direct { factors: Vec<ComplexLu>, y: Vec<C64> },
    /// Proportional damping `C = c K`: with `S = K^{-1/2}` and the tridiagonal reduction
    /// `S M S = Q T Qᵀ`, `A_k = P⁻ᵀ T_k P⁻¹` with `P = S Q` and the complex symmetric tridiagonal
    /// `T_k = (1 + j kω c) I − (kω)² T`, so `y_k = P ŷ_k`, `ŷ_k = T_k⁻¹ γ`, `γ = Pᵀ g`: one real
    /// reduction for all harmonics, then O(n) per solve.
    Reduced { p: DMatrix<f64>, factors: TridiagonalFamily, y_hat: Vec<C64> },
}

/// The unit force direction: the model's, or else the tool axis.
pub(crate) fn force_direction(model: &VibrationModel, kin: &Kinematics) -> Vector3<f64> {
    model.force_direction.unwrap_or_else(|| kin.tool_axis())
}

/// The common ratio `c = C_i / K_i` when damping is proportional to stiffness.
pub(super) fn proportional_damping(model: &VibrationModel) -> Option<f64> {
    let c = model.damping[0] / model.stiffness[0];
    let same = model.damping.iter().zip(model.stiffness.iter()).all(|(d, k)| ((d / k) - c).abs() <= 1e-15 * c);
    same.then_some(c)
}

fn reduced_basis(model: &VibrationModel, mass: &DMatrix<f64>, g: &[f64], omega: f64, ratio: f64) -> Result<Basis, VibrationError> {
    let n = mass.nrows();
    let scale: Vec<f64> = model.stiffness.iter().map(|k| 1.0 / k.sqrt()).collect();
    // S M S, row-major (symmetric).
    let mut scaled: Vec<f64> = Vec::with_capacity(n * n);
    for (column, &sj) in mass.as_slice().chunks_exact(n).zip(&scale) {
        scaled.extend(column.iter().zip(&scale).map(|(m, si)| si * m * sj));
    }
    let (q, t_diagonal, t_sub) = tridiagonalize(n, scaled);
    let p = DMatrix::from_fn(n, n, |i, j| scale[i] * q[i * n + j]);
    let gamma: Vec<C64> = (0..n).map(|i| C64::new((0..n).map(|j| p[(j, i)] * g[j]).sum(), 0.0)).collect();
    let h = model.coefficients.len();
    // T_k = (1 + j kω c) I − (kω)² T for k = 1 … h, element-major.
    let w: Vec<f64> = (1..=h).map(|k| k as f64 * omega).collect();
    let mut off: Vec<C64> = Vec::with_capacity(n * h);
    for &t in &t_sub {
        off.extend(w.iter().map(|&wk| C64::new(-wk * wk * t, 0.0)));
    }
    let mut diagonal: Vec<C64> = Vec::with_capacity(n * h);
    for &t in &t_diagonal {
        diagonal.extend(w.iter().map(|&wk| C64::new(1.0 - wk * wk * t, wk * ratio)));
    }
    let factors = TridiagonalFamily::new(n, h, off.clone(), diagonal, off).map_err(|m| VibrationError::Singular { harmonic: m + 1, omega })?;
    let y_hat = factors.solve_shared(&gamma);
    Ok(Basis::Reduced { p, factors, y_hat })
}

fn direct_basis(model: &VibrationModel, mass: &DMatrix<f64>, g: &[f64], omega: f64) -> Result<Basis, VibrationError> {
    let n = mass.nrows();
    // M is symmetric: its column-major storage is also row-major.
    let mass = mass.as_slice();
    let h = model.coefficients.len();
    let mut factors = Vec::with_capacity(h);
    let mut y = Vec::with_capacity(h * n);
    for k in 1..=h {
        let w = k as f64 * omega;
        let mut a_k: Vec<C64> = mass.iter().map(|&m| C64::new(-w * w * m, 0.0)).collect();
        for i in 0..n {
            a_k[i * n + i] += C64::new(model.stiffness[i], w * model.damping[i]);
        }
        let lu = ComplexLu::new(n, a_k).ok_or(VibrationError::Singular { harmonic: k, omega })?;
        let start = y.len();
        y.extend(g.iter().map(|&v| C64::new(v, 0.0)));
        lu.solve_in_place(&mut y[start..]);
        factors.push(lu);
    }
    Ok(Basis::Direct { factors, y })
}

pub(super) fn solve_harmonics(
    model: &VibrationModel,
    jac: &Matrix6xX<f64>,
    mass: &DMatrix<f64>,
    u: &Vector3<f64>,
    omega: f64,
) -> Result<Harmonics, VibrationError> {
    let n = mass.nrows();
    let rows = model.rows;
    let g: Vec<f64> = (0..n).map(|j| jac[(0, j)] * u.x + jac[(1, j)] * u.y + jac[(2, j)] * u.z).collect();
    let basis = match proportional_damping(model) {
        Some(ratio) => reduced_basis(model, mass, &g, omega, ratio)?,
        None => direct_basis(model, mass, &g, omega)?,
    };
    let mut tip = Vec::with_capacity(model.coefficients.len() * rows);
    match &basis {
        Basis::Direct { y, .. } => {
            for (yk, &a) in y.chunks_exact(n).zip(&model.coefficients) {
                for r in 0..rows {
                    tip.push((0..n).fold(C64::new(0.0, 0.0), |s, j| s + yk[j] * jac[(r, j)]) * a);
                }
            }
        }
        Basis::Reduced { p, y_hat, .. } => {
            // B = J_r P, then c_k = a_k B ŷ_k.
            // B = J_r P, rows × n, row-major.
            let mut b = vec![0.0; rows * n];
            for r in 0..rows {
                for i in 0..n {
                    b[r * n + i] = (0..n).map(|j| jac[(r, j)] * p[(j, i)]).sum();
                }
            }
            for (yk, &a) in y_hat.chunks_exact(n).zip(&model.coefficients) {
                for row in b.chunks_exact(n) {
                    tip.push(row.iter().zip(yk).fold(C64::new(0.0, 0.0), |s, (bi, yi)| s + yi * *bi) * a);
                }
            }
        }
    }
    Ok(Harmonics { rows, tip, basis })
}

/// `x(0) = Σ_k Re c_k`.
pub(super) fn impact_vector(harmonics: &Harmonics) -> DVector<f64> {
    let mut x = DVector::zeros(harmonics.rows);
    for c in harmonics.tip.chunks_exact(harmonics.rows) {
        for (xr, cr) in x.iter_mut().zip(c) {
            *xr += cr.re;
        }
    }
    x
}

/// `‖x(θ)‖²` and its first two derivatives in θ, with `cos kθ`, `sin kθ` evaluated directly.
fn norm_squared_at(tip: &[C64], rows: usize, theta: f64) -> (f64, f64, f64) {
    let mut x = [0.0; 6];
    let mut dx = [0.0; 6];
    let mut ddx = [0.0; 6];
    for (idx, c) in tip.chunks_exact(rows).enumerate() {
        let k = (idx + 1) as f64;
        let (s, co) = (k * theta).sin_cos();
        for r in 0..rows {
            let re = c[r].re * co - c[r].im * s;
            let im = c[r].re * s + c[r].im * co;
            x[r] += re;
            dx[r] -= k * im;
            ddx[r] -= k * k * re;
        }
    }
    let dot = |a: &[f64; 6], b: &[f64; 6]| (0..rows).map(|r| a[r] * b[r]).sum::<f64>();
    (dot(&x, &x), 2.0 * dot(&x, &dx), 2.0 * (dot(&dx, &dx) + dot(&x, &ddx)))
}

/// The global maximum of `‖x(θ)‖` over one period, and its phase.
///
/// `‖x‖²` is a trigonometric polynomial of degree `2h`: sampled 24h times per period, a sample
/// lies within `π/(24h)` of every maximum, so that a sampled maximum is at most ~4 % below the
/// true one. Every sampled local maximum within 10 % of the best is refined by safeguarded
/// Newton on `d/dθ ‖x‖² = 0`.
pub(super) fn peak(harmonics: &Harmonics) -> (f64, f64) {
    let (tip, rows) = (&harmonics.tip[..], harmonics.rows);
    let h = tip.len() / rows;
    let samples = (24 * h).max(64);
    let step = 2.0 * PI / samples as f64;
    let mut f = vec![0.0; samples];
    // e^{jkθ} by rotation per sample: (cos, sin) of kθ for every k, advanced by k·step.
    let rotations: Vec<(f64, f64)> = (1..=h).map(|k| ((k as f64 * step).cos(), (k as f64 * step).sin())).collect();
    let mut phase: Vec<(f64, f64)> = vec![(1.0, 0.0); h];
    for (i, fi) in f.iter_mut().enumerate() {
        if i % 32 == 0 {
            for (k, p) in phase.iter_mut().enumerate() {
                let (s, c) = ((k + 1) as f64 * i as f64 * step).sin_cos();
                *p = (c, s);
            }
        }
        let mut x = [0.0; 6];
        for (c, &(co, s)) in tip.chunks_exact(rows).zip(&phase) {
            for r in 0..rows {
                x[r] += c[r].re * co - c[r].im * s;
            }
        }
        *fi = x[..rows].iter().map(|v| v * v).sum();
        for (p, &(rc, rs)) in phase.iter_mut().zip(&rotations) {
            *p = (p.0 * rc - p.1 * rs, p.0 * rs + p.1 * rc);
        }
    }
    let best_sample = f.iter().copied().fold(0.0, f64::max);
    let mut best = (norm_squared_at(tip, rows, 0.0).0, 0.0);
    for i in 0..samples {
        let (prev, next) = (f[(i + samples - 1) % samples], f[(i + 1) % samples]);
        if f[i] < prev || f[i] < next || f[i] < 0.9 * best_sample {
            continue;
        }
        let (value, theta) = refine(tip, rows, i as f64 * step, step);
        if value > best.0 {
            best = (value, theta);
        }
    }
    (best.0.sqrt(), best.1.rem_euclid(2.0 * PI))
}

/// Maximises `‖x‖²` in `[θ0 − step, θ0 + step]`.
fn refine(tip: &[C64], rows: usize, theta0: f64, step: f64) -> (f64, f64) {
    let at = |t: f64| norm_squared_at(tip, rows, t);
    let (mut lo, mut hi) = (theta0 - step, theta0 + step);
    let (f0, _, _) = at(theta0);
    if at(lo).1 < 0.0 || at(hi).1 > 0.0 {
        return (f0, theta0);
    }
    let mut t = theta0;
    for _ in 0..60 {
        let (_, d1, d2) = at(t);
        if d1 > 0.0 { lo = t } else { hi = t }
        let newton = if d2 < 0.0 { t - d1 / d2 } else { f64::NAN };
        let next = if newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        let done = (next - t).abs() <= 1e-15 * (1.0 + t.abs());
        t = next;
        if done {
            break;
        }
    }
    let (ft, _, _) = at(t);
    if ft >= f0 { (ft, t) } else { (f0, theta0) }
}

/// `‖x(0)‖` and `x(0)` alone (no peak search): the cheap path of the `impact` metric.
pub fn impact(
    model: &VibrationModel,
    kin: &Kinematics,
    jac: &Matrix6xX<f64>,
    mass: &DMatrix<f64>,
    omega: f64,
) -> Result<(f64, DVector<f64>), VibrationError> {
    let harmonics = solve_harmonics(model, jac, mass, &force_direction(model, kin), omega)?;
    let x = impact_vector(&harmonics);
    Ok((x.norm(), x))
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
    let impact_vector = impact_vector(&harmonics);
    let (peak, peak_phase) = peak(&harmonics);
    let impact = impact_vector.norm();
    Ok(Response { impact_vector, impact, peak, peak_phase })
}
