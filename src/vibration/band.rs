//! The band metric: `d` at the worst fundamental frequency of a band `[ω(1 − b), ω(1 + b)]`,
//! found exactly per configuration, with its gradient at the maximiser.
//!
//! With light damping, `d(ω')` has needles where a harmonic meets a mode (`kω' = ω_i`): the real
//! part of a mode's response `Re 1/D`, `D = 1 − (kω')²λ_i + j kω' c`, peaks at `±1/(2kω'c)`
//! about `ω_i(1 ∓ ζ_i)/k`, within a relative width `ζ_i` (the mode's damping ratio, 1e-4 for
//! the default gains). The search samples the band uniformly, adds every such pair of extremes
//! (and points at 3 ζ_i) for the modes whose resonances fall in the band, and refines every
//! sampled local maximum: on `d‖x‖²/dω' = 0` by safeguarded regula falsi where the response
//! has the modal form (damping proportional to stiffness, the impact metric), else by golden
//! section on the value. The maximiser's value and gradient are then those of the ordinary
//! model at that ω' (envelope theorem: the maximiser's derivative in ω' is zero, or it is a
//! band edge), so that the band metric agrees with the plain one wherever the worst ω' is ω.

use nalgebra::{DMatrix, Matrix6xX, SymmetricEigen, Vector3};

use super::gradient::{displacement_gradient, displacement_gradient_general};
use super::kernel::{ImpactKernel, KernelConfiguration, Simd};
use super::lanes::{Lane, Wide};
use super::response::{force_direction, impact_vector, peak, solve_harmonics};
use super::{Gradient, Metric, VibrationError, VibrationModel};
use crate::dynamics::mass_matrix;
use crate::kinematics::{forward_kinematics, tip_jacobian, Kinematics};
use crate::model::Robot;

/// The band metric at one configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandValue {
    /// `max d(ω')` over the band, m.
    pub value: f64,
    /// `d(ω)`, m.
    pub nominal: f64,
    /// The maximising ω', rad/s.
    pub worst_omega: f64,
}

impl BandValue {
    /// `d` at the band's worst ω' over `d` at ω (≥ 1; 1 when `d(ω)` is 0).
    pub fn sensitivity(&self) -> f64 {
        if self.nominal > 0.0 { self.value / self.nominal } else { 1.0 }
    }
}

/// The band `[ω(1 − b), ω(1 + b)]`, `0 ≤ b < 1`.
pub fn band_limits(omega: f64, band: f64) -> (f64, f64) {
    (omega * (1.0 - band), omega * (1.0 + band))
}

/// Modes of `K v = ω² M v` through `S M S = Q Λ Qᵀ`, `S = K^{-1/2}`: `λ_i = 1/ω_i²`, with each
/// mode's damping ratio and its share of the tip response, `β_ri = (J_r P)_ri (Pᵀ g)_i`,
/// `P = S Q`, `g = J_vᵀ u`.
struct Modes {
    lambda: Vec<f64>,
    zeta: Vec<f64>,
    /// rows × n, row-major.
    beta: Vec<f64>,
    rows: usize,
}

impl Modes {
    fn new(model: &VibrationModel, jac: &Matrix6xX<f64>, mass: &DMatrix<f64>, u: &Vector3<f64>) -> Modes {
        let n = mass.nrows();
        let s: Vec<f64> = model.stiffness.iter().map(|k| 1.0 / k.sqrt()).collect();
        let scaled = DMatrix::from_fn(n, n, |i, j| s[i] * mass[(i, j)] * s[j]);
        let eigen = SymmetricEigen::new(scaled);
        let p = DMatrix::from_fn(n, n, |i, j| s[i] * eigen.eigenvectors[(i, j)]);
        let g: Vec<f64> = (0..n).map(|j| jac[(0, j)] * u.x + jac[(1, j)] * u.y + jac[(2, j)] * u.z).collect();
        let gamma: Vec<f64> = (0..n).map(|i| (0..n).map(|j| p[(j, i)] * g[j]).sum()).collect();
        let rows = model.rows;
        let mut beta = vec![0.0; rows * n];
        for r in 0..rows {
            for i in 0..n {
                beta[r * n + i] = (0..n).map(|j| jac[(r, j)] * p[(j, i)]).sum::<f64>() * gamma[i];
            }
        }
        let lambda: Vec<f64> = eigen.eigenvalues.iter().copied().collect();
        // ζ_i = v_iᵀ C v_i / (2 ω_i v_iᵀ M v_i), v_i = P e_i (v_iᵀ K v_i = 1, v_iᵀ M v_i = λ_i).
        let zeta = (0..n)
            .map(|i| {
                let c: f64 = (0..n).map(|j| model.damping[j] * p[(j, i)] * p[(j, i)]).sum();
                if lambda[i] > 0.0 { 0.5 * c / lambda[i].sqrt() } else { 0.0 }
            })
            .collect();
        Modes { lambda, zeta, beta, rows }
    }

    /// Natural frequencies (rad/s) with their damping ratios, modes of no mass left out.
    fn frequencies(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.lambda.iter().zip(&self.zeta).filter(|(l, _)| **l > 0.0).map(|(l, z)| (1.0 / l.sqrt(), *z))
    }
}

/// `‖x(0)‖²` as a function of the fundamental ω', and its slope, in the modal form.
struct ModalCurve<'a> {
    modes: &'a Modes,
    coefficients: &'a [f64],
    /// `c` of `C = c K`.
    ratio: f64,
}

impl ModalCurve<'_> {
    /// `‖x‖²`.
    fn value(&self, omega: f64) -> f64 {
        self.value_lanes(omega)
    }

    /// [`ModalCurve::value`] over lanes of ω' (each lane's bits those of `value`).
    #[inline(always)]
    fn value_lanes<T: Lane>(&self, omega: T) -> T {
        let m = self.modes;
        let n = m.lambda.len();
        let one = T::splat(1.0);
        let mut x = [T::splat(0.0); 6];
        for (k, &a) in self.coefficients.iter().enumerate() {
            let w = T::splat((k + 1) as f64) * omega;
            let wc = w * T::splat(self.ratio);
            let v2 = wc * wc;
            for i in 0..n {
                let p = one - w * w * T::splat(m.lambda[i]);
                let ar = T::splat(a) * p / (p * p + v2);
                for row in 0..m.rows {
                    x[row] = x[row] + T::splat(m.beta[row * n + i]) * ar;
                }
            }
        }
        // `Σ v²` from the first term (adding it to a zero changes no bit of a square).
        let mut sum = x[0] * x[0];
        for v in &x[1..m.rows] {
            sum = sum + *v * *v;
        }
        sum
    }

    /// [`ModalCurve::value`] at each of `points`, [`Simd::detected`]'s lanes at a time.
    fn values(&self, points: &[f64]) -> Vec<f64> {
        self.values_with(Simd::detected(), points)
    }

    /// [`ModalCurve::values`] with the lanes of `simd` (at most what the processor offers).
    fn values_with(&self, simd: Simd, points: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(points.len() + 8);
        #[cfg(target_arch = "x86_64")]
        match simd.supported() {
            // SAFETY: the features were detected on this processor (`Simd::supported`).
            Simd::Avx512 => unsafe { self.values_avx512(points, &mut out) },
            Simd::Avx2 => unsafe { self.values_avx2(points, &mut out) },
            // SSE2 is part of x86-64.
            Simd::Baseline => self.values_wide::<super::lanes::F64x2>(points, &mut out),
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = simd;
            out.extend(points.iter().map(|&w| self.value(w)));
        }
        out.truncate(points.len());
        out
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn values_avx512(&self, points: &[f64], out: &mut Vec<f64>) {
        self.values_wide::<super::lanes::F64x8>(points, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn values_avx2(&self, points: &[f64], out: &mut Vec<f64>) {
        self.values_wide::<super::lanes::F64x4>(points, out)
    }

    /// The values of `points` a register at a time, the last short chunk padded with its last
    /// point (the padding's values are truncated by the caller).
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    fn values_wide<T: Wide>(&self, points: &[f64], out: &mut Vec<f64>) {
        let mut buffer = [0.0; 8];
        for chunk in points.chunks(T::LANES) {
            for (l, b) in buffer[..T::LANES].iter_mut().enumerate() {
                *b = chunk[l.min(chunk.len() - 1)];
            }
            self.value_lanes(T::load(&buffer)).store(&mut buffer);
            out.extend_from_slice(&buffer[..T::LANES]);
        }
    }

    /// `(‖x‖², d‖x‖²/dω')`.
    fn at(&self, omega: f64) -> (f64, f64) {
        let m = self.modes;
        let n = m.lambda.len();
        let mut x = [0.0; 6];
        let mut dx = [0.0; 6];
        for (k, &a) in self.coefficients.iter().enumerate() {
            let k = (k + 1) as f64;
            let w = k * omega;
            let v = w * self.ratio;
            for i in 0..n {
                // R = p / (p² + v²), p = 1 − w²λ, v = w c; dR/dw, then dR/dω' = k dR/dw.
                let p = 1.0 - w * w * m.lambda[i];
                let den = p * p + v * v;
                let r = p / den;
                let dp = -2.0 * w * m.lambda[i];
                let dv = self.ratio;
                let dr = (dp * den - p * (2.0 * p * dp + 2.0 * v * dv)) / (den * den);
                let (ar, adr) = (a * r, a * k * dr);
                for row in 0..m.rows {
                    let b = m.beta[row * n + i];
                    x[row] += b * ar;
                    dx[row] += b * adr;
                }
            }
        }
        let rows = m.rows;
        let f: f64 = x[..rows].iter().map(|v| v * v).sum();
        let df: f64 = 2.0 * (0..rows).map(|r| x[r] * dx[r]).sum::<f64>();
        (f, df)
    }
}

/// `d(ω')²` by the ordinary model (any damping, either metric).
fn general_value(model: &VibrationModel, jac: &Matrix6xX<f64>, mass: &DMatrix<f64>, u: &Vector3<f64>, metric: Metric, omega: f64) -> f64 {
    match solve_harmonics(model, jac, mass, u, omega) {
        Ok(h) => match metric {
            Metric::Impact => impact_vector(&h).norm_squared(),
            Metric::Peak => peak(&h).0.powi(2),
        },
        // A singular response at ω' is an exact resonance of an undamped mode: unbounded.
        Err(_) => f64::INFINITY,
    }
}

/// The common ratio `C_i / K_i`, when damping is proportional to stiffness.
fn proportional(model: &VibrationModel) -> Option<f64> {
    let c = model.damping[0] / model.stiffness[0];
    model.damping.iter().zip(model.stiffness.iter()).all(|(d, k)| ((d / k) - c).abs() <= 1e-15 * c).then_some(c)
}

/// Where in `[lo, hi]` the value is sampled: a uniform grid, ω itself, and around every
/// harmonic's resonance with a mode the extremes of its real part and points 3 widths out.
fn sample_points(modes: &Modes, harmonics: usize, omega: f64, lo: f64, hi: f64) -> Vec<f64> {
    const GRID: usize = 16;
    let mut points: Vec<f64> = (0..=GRID).map(|i| lo + (hi - lo) * i as f64 / GRID as f64).collect();
    points.push(omega);
    for (wi, zeta) in modes.frequencies() {
        let width = zeta.max(1e-9);
        for k in 1..=harmonics {
            let centre = wi / k as f64;
            if centre < lo * (1.0 - 4.0 * width) || centre > hi * (1.0 + 4.0 * width) {
                continue;
            }
            for t in [-3.0, -1.0, 1.0, 3.0] {
                points.push((centre * (1.0 + t * width)).clamp(lo, hi));
            }
        }
    }
    points.sort_by(f64::total_cmp);
    points.dedup();
    points
}

/// The maximum of `f` in `[a, b]` around the sampled best `m` (golden section), as
/// `(value, ω')`, never below `f(m)`.
fn golden(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, m: (f64, f64)) -> (f64, f64) {
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let mut best = m;
    let mut x1 = b - INV_PHI * (b - a);
    let mut x2 = a + INV_PHI * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..90 {
        if f1 > best.0 {
            best = (f1, x1);
        }
        if f2 > best.0 {
            best = (f2, x2);
        }
        if (b - a) <= 1e-14 * b.abs() {
            break;
        }
        if f1 >= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - INV_PHI * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + INV_PHI * (b - a);
            f2 = f(x2);
        }
    }
    best
}

/// The zero of the slope in `[a, b]` (slope ≥ 0 at `a`, ≤ 0 at `b`) by regula falsi with the
/// Illinois safeguard, as `(value, ω')`; `m` when the zero's value is below it. The maximiser is
/// the slope's zero, not the best value met: the value is flat there to rounding over a range
/// of ω' that the slope resolves, and the gradient at a needle depends on ω' to that precision.
fn slope_root(curve: &ModalCurve, mut a: f64, mut b: f64, mut sa: f64, mut sb: f64, m: (f64, f64)) -> (f64, f64) {
    let mut side = 0;
    let mut x = 0.5 * (a + b);
    for _ in 0..200 {
        x = if sa != sb { (a * sb - b * sa) / (sb - sa) } else { 0.5 * (a + b) };
        if !(x > a && x < b) {
            x = 0.5 * (a + b);
        }
        if !(x > a && x < b) {
            break;
        }
        let s = curve.at(x).1;
        if s == 0.0 || b - a <= 1e-13 * b {
            break;
        }
        if s > 0.0 {
            a = x;
            sa = s;
            if side == 1 {
                sb *= 0.5;
            }
            side = 1;
        } else {
            b = x;
            sb = s;
            if side == -1 {
                sa *= 0.5;
            }
            side = -1;
        }
    }
    let f = curve.at(x).0;
    if f >= m.0 { (f, x) } else { m }
}

/// The worst ω' of the band for the configuration of Jacobian `jac` and mass matrix `mass`,
/// the hammer's force along `u`.
fn worst_omega(model: &VibrationModel, u: &Vector3<f64>, jac: &Matrix6xX<f64>, mass: &DMatrix<f64>, omega: f64, band: f64, metric: Metric) -> f64 {
    let modes = Modes::new(model, jac, mass, u);
    let (lo, hi) = band_limits(omega, band);
    let points = sample_points(&modes, model.coefficients.len(), omega, lo, hi);
    let ratio = proportional(model).filter(|_| metric == Metric::Impact);
    let curve = ratio.map(|ratio| ModalCurve { modes: &modes, coefficients: &model.coefficients, ratio });
    let general = |w: f64| general_value(model, jac, mass, u, metric, w);
    let value = |w: f64| match &curve {
        Some(c) => c.value(w),
        None => general(w),
    };
    let values: Vec<f64> = match &curve {
        Some(c) => c.values(&points),
        None => points.iter().map(|&w| general(w)).collect(),
    };
    let top = values.iter().copied().fold(0.0, f64::max);
    let mut best = (values[0], points[0]);
    for j in 0..points.len() {
        if values[j] > best.0 {
            best = (values[j], points[j]);
        }
        if j == 0 || j + 1 == points.len() || values[j] < values[j - 1] || values[j] < values[j + 1] || values[j] < 0.7 * top {
            continue;
        }
        let m = (values[j], points[j]);
        let refined = match &curve {
            Some(c) => {
                let (sm, (sl, sr)) = (c.at(points[j]).1, (c.at(points[j - 1]).1, c.at(points[j + 1]).1));
                let (a, b, sa, sb) = if sm > 0.0 { (points[j], points[j + 1], sm, sr) } else { (points[j - 1], points[j], sl, sm) };
                if sa >= 0.0 && sb <= 0.0 { slope_root(c, a, b, sa, sb, m) } else { golden(&value, points[j - 1], points[j + 1], m) }
            }
            None => golden(&value, points[j - 1], points[j + 1], m),
        };
        if refined.0 > best.0 {
            best = refined;
        }
    }
    best.1
}

/// The band metric's value at `q` (no gradient), with `d(ω)` and the worst ω'.
pub fn band_value(robot: &Robot, model: &VibrationModel, q: &[f64], omega: f64, band: f64, metric: Metric) -> Result<BandValue, VibrationError> {
    let kin = forward_kinematics(robot, q);
    let jac = tip_jacobian(&kin);
    let mass = mass_matrix(robot, &kin);
    band_value_at(model, &kin, &jac, &mass, omega, band, metric)
}

/// [`band_value`] for a configuration's kinematics, Jacobian and mass matrix.
pub fn band_value_at(model: &VibrationModel, kin: &Kinematics, jac: &Matrix6xX<f64>, mass: &DMatrix<f64>, omega: f64, band: f64, metric: Metric) -> Result<BandValue, VibrationError> {
    band_value_given(model, force_direction(model, kin), jac, mass, None, omega, band, metric, None).map(|(value, _)| value)
}

/// [`band_value`] by `kernel`: the configuration's Jacobian, mass matrix and force direction,
/// and `d` at ω and at the worst ω' (the impact metric), the same bits as the general model's,
/// which decides what the kernel hands back.
pub fn band_value_with_kernel(model: &VibrationModel, kernel: &ImpactKernel, q: &[f64], omega: f64, band: f64, metric: Metric) -> Result<BandValue, VibrationError> {
    band_value_with_kernel_given(model, kernel, q, omega, band, metric, None).map(|(value, _)| value)
}

/// [`band_value_with_kernel`] with the search's worst ω' for this configuration given when
/// known (what an earlier call returned for the same `q`, ω and band: the search is not run
/// again), and returned: the same value.
pub(crate) fn band_value_with_kernel_given(model: &VibrationModel, kernel: &ImpactKernel, q: &[f64], omega: f64, band: f64, metric: Metric, known: Option<f64>) -> Result<(BandValue, f64), VibrationError> {
    let configuration = kernel.configuration(q);
    let (jac, mass) = (configuration.jacobian(), configuration.mass_matrix());
    band_value_given(model, configuration.force_direction(), &jac, &mass, Some(&configuration), omega, band, metric, known)
}

/// [`band_value_at`] for force direction `u`, `d` at one ω' by `kernel` (the configuration's)
/// where one is given; with the search's worst ω' given when `known` (see
/// [`band_value_with_kernel_given`]), and returned (ω when `band` is 0).
#[allow(clippy::too_many_arguments)]
pub(crate) fn band_value_given(model: &VibrationModel, u: Vector3<f64>, jac: &Matrix6xX<f64>, mass: &DMatrix<f64>, kernel: Option<&KernelConfiguration>, omega: f64, band: f64, metric: Metric, known: Option<f64>) -> Result<(BandValue, f64), VibrationError> {
    let exact = |w: f64| -> Result<f64, VibrationError> {
        if metric == Metric::Impact
            && let Some(d) = kernel.and_then(|k| k.value(w))
        {
            return Ok(d);
        }
        let h = solve_harmonics(model, jac, mass, &u, w)?;
        Ok(match metric {
            Metric::Impact => impact_vector(&h).norm(),
            Metric::Peak => peak(&h).0,
        })
    };
    let nominal = exact(omega)?;
    if band == 0.0 {
        return Ok((BandValue { value: nominal, nominal, worst_omega: omega }, omega));
    }
    let w = known.unwrap_or_else(|| worst_omega(model, &u, jac, mass, omega, band, metric));
    let worst = if w == omega { nominal } else { exact(w)? };
    let value = if worst > nominal { BandValue { value: worst, nominal, worst_omega: w } } else { BandValue { value: nominal, nominal, worst_omega: omega } };
    Ok((value, w))
}

/// The band metric's value and gradient at `q`: those of `d` at the worst ω' of the band.
pub fn band_gradient(robot: &Robot, model: &VibrationModel, q: &[f64], omega: f64, band: f64, metric: Metric) -> Result<(Gradient, f64), VibrationError> {
    if band == 0.0 {
        return Ok((displacement_gradient(robot, model, q, omega, metric)?, omega));
    }
    let kin = forward_kinematics(robot, q);
    let jac = tip_jacobian(&kin);
    let mass = mass_matrix(robot, &kin);
    let w = worst_omega(model, &force_direction(model, &kin), &jac, &mass, omega, band, metric);
    Ok((displacement_gradient(robot, model, q, w, metric)?, w))
}

/// [`band_gradient`] by `kernel`: the configuration's Jacobian, mass matrix and force
/// direction, and `d` with its gradient at the worst ω' (the impact metric), the same bits as
/// the general model's, which decides what the kernel hands back.
pub fn band_gradient_with_kernel(robot: &Robot, model: &VibrationModel, kernel: &ImpactKernel, q: &[f64], omega: f64, band: f64, metric: Metric) -> Result<(Gradient, f64), VibrationError> {
    band_gradient_with_kernel_given(robot, model, kernel, q, omega, band, metric, None)
}

/// [`band_gradient_with_kernel`] with the search's worst ω' given when `known` (see
/// [`band_value_with_kernel_given`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn band_gradient_with_kernel_given(robot: &Robot, model: &VibrationModel, kernel: &ImpactKernel, q: &[f64], omega: f64, band: f64, metric: Metric, known: Option<f64>) -> Result<(Gradient, f64), VibrationError> {
    let configuration = kernel.configuration(q);
    let w = match known {
        _ if band == 0.0 => omega,
        Some(w) => w,
        None => {
            let (jac, mass) = (configuration.jacobian(), configuration.mass_matrix());
            worst_omega(model, &configuration.force_direction(), &jac, &mass, omega, band, metric)
        }
    };
    let by_kernel = if metric == Metric::Impact { configuration.evaluate(w) } else { None };
    let gradient = match by_kernel {
        Some(e) => e.into_gradient(q.len(), model.rows),
        None => displacement_gradient_general(robot, model, q, w, metric)?,
    };
    Ok((gradient, w))
}

/// `d(ω')` at each of `omegas` (the hole's frequency response), by the ordinary model.
pub fn response_curve(robot: &Robot, model: &VibrationModel, q: &[f64], omegas: &[f64], metric: Metric) -> Vec<f64> {
    let kin = forward_kinematics(robot, q);
    let jac = tip_jacobian(&kin);
    let mass = mass_matrix(robot, &kin);
    let u = force_direction(model, &kin);
    omegas.iter().map(|&w| general_value(model, &jac, &mass, &u, metric, w).sqrt()).collect()
}

/// Frequencies for drawing `d(ω')` over `[lo, hi]`: `samples` uniform ones and the extremes
/// around every resonance in the range (where the curve's needles are).
pub fn response_frequencies(robot: &Robot, model: &VibrationModel, q: &[f64], lo: f64, hi: f64, samples: usize) -> Vec<f64> {
    let kin = forward_kinematics(robot, q);
    let jac = tip_jacobian(&kin);
    let mass = mass_matrix(robot, &kin);
    let modes = Modes::new(model, &jac, &mass, &force_direction(model, &kin));
    let mut points: Vec<f64> = (0..samples.max(2)).map(|i| lo + (hi - lo) * i as f64 / (samples.max(2) - 1) as f64).collect();
    points.extend(sample_points(&modes, model.coefficients.len(), lo, lo, hi));
    points.sort_by(f64::total_cmp);
    points.dedup();
    points
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;

    /// `‖x‖²` of the modal form as first written, one ω' at a time.
    fn reference_value(curve: &ModalCurve, omega: f64) -> f64 {
        let m = curve.modes;
        let n = m.lambda.len();
        let mut x = [0.0; 6];
        for (k, &a) in curve.coefficients.iter().enumerate() {
            let w = (k + 1) as f64 * omega;
            let v2 = (w * curve.ratio).powi(2);
            for i in 0..n {
                let p = 1.0 - w * w * m.lambda[i];
                let ar = a * p / (p * p + v2);
                for row in 0..m.rows {
                    x[row] += m.beta[row * n + i] * ar;
                }
            }
        }
        x[..m.rows].iter().map(|v| v * v).sum()
    }

    /// The modal curve's lanes give its value as first written, to the bit: 3 and 6 response
    /// rows, 9 and 16 harmonics, every lane width, the band's sample points (needles included)
    /// and points between, in counts no lane width divides.
    #[test]
    fn the_modal_curves_lanes_give_the_values_bits() {
        let robot = crate::model::panda("bar_tip").unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut compared = 0;
        for settings in [crate::vibration::VibrationSettings::default(), crate::vibration::VibrationSettings { rows: 6, harmonics: 16, ..Default::default() }] {
            let model = settings.resolve(7).unwrap();
            let ratio = proportional(&model).expect("the default damping is proportional");
            for _ in 0..20 {
                let q = crate::ik::random_configuration(&robot, &mut rng);
                let kin = forward_kinematics(&robot, &q);
                let jac = tip_jacobian(&kin);
                let mass = mass_matrix(&robot, &kin);
                let modes = Modes::new(&model, &jac, &mass, &force_direction(&model, &kin));
                let curve = ModalCurve { modes: &modes, coefficients: &model.coefficients, ratio };
                let omega = rng.random_range(60.0..160.0);
                let (lo, hi) = band_limits(omega, 0.05);
                let mut points = sample_points(&modes, model.coefficients.len(), omega, lo, hi);
                points.extend((0..rng.random_range(1..12)).map(|_| rng.random_range(lo..hi)));
                let reference: Vec<u64> = points.iter().map(|&w| reference_value(&curve, w).to_bits()).collect();
                for simd in [Simd::Baseline, Simd::Avx2, Simd::Avx512] {
                    assert_eq!(curve.values_with(simd, &points).iter().map(|v| v.to_bits()).collect::<Vec<_>>(), reference, "{simd:?} at {q:?}");
                }
                assert!(points.iter().all(|&w| curve.value(w).to_bits() == reference_value(&curve, w).to_bits()));
                compared += points.len();
            }
        }
        assert!(compared > 600, "{compared}");
    }
}
