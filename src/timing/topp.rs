//! Time-optimal path parametrisation under joint velocity and acceleration limits, by
//! reachability analysis on a grid of the path parameter (the TOPP-RA construction, with the
//! per-stage sets found in closed form): a backward pass gives at every grid point the largest
//! ṡ² from which the end can still be reached at rest, a forward pass takes the largest
//! acceleration that stays inside those sets.

use super::path::Path;

/// `ṡ²` at grid points `s_i = i Δ` (Δ = length / n), constant `s̈` between them.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Profile {
    pub length: f64,
    /// ṡ² at each grid point, 0 at both ends.
    pub x: Vec<f64>,
}

/// Per grid point, the bounds `u ≥ α_j + β_j x`, `u ≤ γ_j + η_j x` (one pair per joint that
/// moves along the path), and the largest admissible `x` alone.
struct Stage {
    lower: Vec<(f64, f64)>,
    upper: Vec<(f64, f64)>,
    x_max: f64,
}

fn stage(dq: &[f64], ddq: &[f64], velocity: &[f64], acceleration: &[f64], max_speed: f64) -> Stage {
    let mut lower = Vec::with_capacity(dq.len());
    let mut upper = Vec::with_capacity(dq.len());
    let mut x_max = max_speed * max_speed;
    for j in 0..dq.len() {
        let (a, b, amax) = (dq[j], ddq[j], acceleration[j]);
        if a.abs() > 1e-12 {
            x_max = x_max.min((velocity[j] / a).powi(2));
            // −amax ≤ a u + b x ≤ amax.
            // u between −amax/|a| and amax/|a|, both shifted by −(b/a) x.
            let (bound, slope) = (amax / a.abs(), -b / a);
            lower.push((-bound, slope));
            upper.push((bound, slope));
        } else if b.abs() > 1e-12 {
            x_max = x_max.min(amax / b.abs());
        }
    }
    // x is admissible when some u satisfies every pair of bounds: α_j + β_j x ≤ γ_k + η_k x.
    for &(alpha, beta) in &lower {
        for &(gamma, eta) in &upper {
            let (coef, rhs) = (beta - eta, gamma - alpha);
            if coef > 1e-300 {
                x_max = x_max.min(rhs / coef);
            }
        }
    }
    Stage { lower, upper, x_max: x_max.max(0.0) }
}

fn lowest_u(stage: &Stage, x: f64) -> f64 {
    stage.lower.iter().map(|(a, b)| a + b * x).fold(f64::NEG_INFINITY, f64::max)
}

fn highest_u(stage: &Stage, x: f64) -> f64 {
    stage.upper.iter().map(|(g, e)| g + e * x).fold(f64::INFINITY, f64::min)
}

/// The time-optimal `ṡ²` profile along `path`, from rest to rest, under per-joint `velocity`
/// and `acceleration` limits and a path speed limit `max_speed` (∞ for none), on `n` grid
/// intervals.
pub fn parametrize(path: &Path, velocity: &[f64], acceleration: &[f64], max_speed: f64, n: usize) -> Profile {
    let length = path.length();
    let n = n.max(2);
    let delta = length / n as f64;
    let stages: Vec<Stage> = (0..=n)
        .map(|i| {
            let (_, dq, ddq) = path.eval(delta * i as f64);
            stage(&dq, &ddq, velocity, acceleration, max_speed)
        })
        .collect();
    // Backward: the largest x_i from which x_{i+1} ≤ k[i+1] can be reached.
    let mut k = vec![0.0; n + 1];
    for i in (0..n).rev() {
        let s = &stages[i];
        let mut best = s.x_max;
        // x + 2Δ (α_j + β_j x) ≤ k_{i+1} for the lowest u, every j.
        for &(alpha, beta) in &s.lower {
            let coef = 1.0 + 2.0 * delta * beta;
            if coef > 1e-300 {
                best = best.min((k[i + 1] - 2.0 * delta * alpha) / coef);
            }
        }
        k[i] = best.max(0.0);
    }
    // Forward: the largest admissible u that stays controllable.
    let mut x = vec![0.0; n + 1];
    for i in 0..n {
        let s = &stages[i];
        let xi = x[i].min(k[i]);
        let u = highest_u(s, xi).min((k[i + 1] - xi) / (2.0 * delta)).max(lowest_u(s, xi));
        x[i + 1] = (xi + 2.0 * delta * u).clamp(0.0, k[i + 1]);
    }
    x[n] = 0.0;
    Profile { length, x }
}

/// `s(t)` of a profile: per grid interval its start time, `s`, `ṡ` and the constant `s̈`.
#[derive(Clone, Debug)]
pub struct Timed {
    /// Start time of each interval (and the end time last).
    pub t: Vec<f64>,
    pub s: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    /// ∫₀^{t_i} s dt.
    pub area: Vec<f64>,
}

impl Timed {
    pub fn of(profile: &Profile) -> Timed {
        let n = profile.x.len() - 1;
        let delta = profile.length / n as f64;
        let mut t = vec![0.0; n + 1];
        let mut s = vec![0.0; n + 1];
        let mut v = vec![0.0; n + 1];
        let mut a = vec![0.0; n];
        let mut area = vec![0.0; n + 1];
        for i in 0..=n {
            v[i] = profile.x[i].max(0.0).sqrt();
            s[i] = delta * i as f64;
        }
        for i in 0..n {
            let dt = if v[i] + v[i + 1] > 0.0 { 2.0 * delta / (v[i] + v[i + 1]) } else { 0.0 };
            a[i] = if dt > 0.0 { (v[i + 1] - v[i]) / dt } else { 0.0 };
            t[i + 1] = t[i] + dt;
            area[i + 1] = area[i] + s[i] * dt + v[i] * dt * dt / 2.0 + a[i] * dt * dt * dt / 6.0;
        }
        Timed { t, s, v, a, area }
    }

    pub fn duration(&self) -> f64 {
        *self.t.last().unwrap()
    }

    fn interval(&self, t: f64) -> usize {
        match self.t.partition_point(|x| *x <= t) {
            0 => 0,
            i => (i - 1).min(self.a.len() - 1),
        }
    }

    /// `s, ṡ, s̈` at time `t` (held at the ends outside `[0, duration]`).
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        if t <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if t >= self.duration() {
            return (*self.s.last().unwrap(), 0.0, 0.0);
        }
        let i = self.interval(t);
        let tau = t - self.t[i];
        (self.s[i] + self.v[i] * tau + self.a[i] * tau * tau / 2.0, self.v[i] + self.a[i] * tau, self.a[i])
    }

    /// `∫₀^t s dt` (s held at the ends outside `[0, duration]`).
    pub fn integral(&self, t: f64) -> f64 {
        if t <= 0.0 {
            return 0.0;
        }
        let end = self.duration();
        if t >= end {
            return self.area.last().unwrap() + self.s.last().unwrap() * (t - end);
        }
        let i = self.interval(t);
        let tau = t - self.t[i];
        self.area[i] + self.s[i] * tau + self.v[i] * tau * tau / 2.0 + self.a[i] * tau * tau * tau / 6.0
    }
}
