//! Time-optimal path parametrisation under joint velocity and acceleration limits, by
//! reachability analysis on a grid of the path parameter (the TOPP-RA construction, with the
//! per-stage sets found in closed form): a backward pass gives at every grid point the largest
//! ṡ² from which the end can still be reached at rest, a forward pass takes the largest
//! acceleration that stays inside those sets.

use super::path::Path;

/// `ṡ²` at grid points `s_i = i Δ` (Δ = length / n); between two grid points the path
/// accelerates at `umax` from the first, decelerates at `umin` into the second, and cruises at
/// `cap` between (the largest ṡ² the limits allow there), whichever is lowest.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Profile {
    pub length: f64,
    /// The grid points' `s`, from 0 to `length`.
    pub s: Vec<f64>,
    /// ṡ² at each grid point, 0 at both ends.
    pub x: Vec<f64>,
    /// Per interval: the largest and smallest s̈ and the largest ṡ².
    pub umax: Vec<f64>,
    pub umin: Vec<f64>,
    pub cap: Vec<f64>,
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
    Stage { lower, upper, x_max }
}

/// Lowers `x_max` to where some u still satisfies every pair of bounds:
/// α_j + β_j x ≤ γ_k + η_k x.
fn admissible(st: &mut Stage) {
    for &(alpha, beta) in &st.lower {
        for &(gamma, eta) in &st.upper {
            let (coef, rhs) = (beta - eta, gamma - alpha);
            if coef > 1e-300 {
                st.x_max = st.x_max.min(rhs / coef);
            }
        }
    }
    st.x_max = st.x_max.max(0.0);
}

fn lowest_u(stage: &Stage, x: f64) -> f64 {
    stage.lower.iter().map(|(a, b)| a + b * x).fold(f64::NEG_INFINITY, f64::max)
}

fn highest_u(stage: &Stage, x: f64) -> f64 {
    stage.upper.iter().map(|(g, e)| g + e * x).fold(f64::INFINITY, f64::min)
}

/// The time-optimal `ṡ²` profile along `path`, from rest to rest, under per-joint `velocity`
/// and `acceleration` limits and a path speed limit `max_speed` (∞ for none), on `n` grid
/// intervals. With `jerk`, the path speed is also kept where the geometry's own jerk
/// `q‴ ṡ³` uses at most half of each joint's jerk limit.
pub fn parametrize(path: &Path, velocity: &[f64], acceleration: &[f64], jerk: Option<&[f64]>, max_speed: f64, grid: &[f64]) -> Profile {
    let length = path.length();
    let n = grid.len() - 1;
    let dof = velocity.len();
    let mut third = vec![0.0; dof];
    let unlimited = vec![f64::INFINITY; dof];
    let derivatives: Vec<(Vec<f64>, Vec<f64>)> = grid.iter().map(|&s| {
        let (_, dq, ddq) = path.eval(s);
        (dq, ddq)
    }).collect();
    let stages: Vec<Stage> = (0..=n)
        .map(|i| {
            let (dq, ddq) = &derivatives[i];
            let mut st = stage(dq, ddq, velocity, acceleration, max_speed);
            // The interpolation scheme: the interval's acceleration must also hold at its far
            // end, where ṡ² = x + 2Δu: a′u + b′(x + 2Δu) = (a′ + 2Δb′) u + b′ x.
            if i < n {
                let delta = grid[i + 1] - grid[i];
                let (dq1, ddq1) = &derivatives[i + 1];
                let effective: Vec<f64> = (0..dof).map(|j| dq1[j] + 2.0 * delta * ddq1[j]).collect();
                let far = stage(&effective, ddq1, &unlimited, acceleration, f64::INFINITY);
                st.lower.extend(far.lower);
                st.upper.extend(far.upper);
                st.x_max = st.x_max.min(far.x_max);
            }
            admissible(&mut st);
            if let Some(jerk) = jerk {
                path.third_into(grid[i], &mut third);
                for j in 0..dof {
                    if third[j].abs() > 1e-12 && jerk[j].is_finite() {
                        st.x_max = st.x_max.min((0.5 * jerk[j] / third[j].abs()).powf(2.0 / 3.0));
                    }
                }
            }
            st
        })
        .collect();
    // Backward: the largest x_i from which x_{i+1} ≤ k[i+1] can be reached.
    let mut k: Vec<f64> = vec![0.0; n + 1];
    for i in (0..n).rev() {
        let s = &stages[i];
        let delta = grid[i + 1] - grid[i];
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
    let mut x: Vec<f64> = vec![0.0; n + 1];
    for i in 0..n {
        let s = &stages[i];
        let delta = grid[i + 1] - grid[i];
        let xi = x[i].min(k[i]);
        let u = highest_u(s, xi).min((k[i + 1] - xi) / (2.0 * delta)).max(lowest_u(s, xi));
        x[i + 1] = (xi + 2.0 * delta * u).clamp(0.0, k[i + 1]);
    }
    x[n] = 0.0;
    let mut umax = Vec::with_capacity(n);
    let mut umin = Vec::with_capacity(n);
    let mut cap = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (&stages[i], &stages[i + 1]);
        let c = a.x_max.min(b.x_max).max(x[i]).max(x[i + 1]);
        // The bounds hold at both ends for every ṡ² the envelope can reach (they are linear in
        // ṡ², so checking the lowest and the highest suffices).
        let lo = x[i].min(x[i + 1]);
        umax.push([highest_u(a, lo), highest_u(a, c), highest_u(b, lo), highest_u(b, c)].into_iter().fold(f64::INFINITY, f64::min));
        umin.push([lowest_u(a, lo), lowest_u(a, c), lowest_u(b, lo), lowest_u(b, c)].into_iter().fold(f64::NEG_INFINITY, f64::max));
        cap.push(c);
    }
    Profile { length, s: grid.to_vec(), x, umax, umin, cap }
}

/// The pieces of constant s̈ of interval `[s0, s0 + delta]` from `x0` to `x1` (ṡ²): the
/// envelope of accelerating at `umax`, cruising at `cap` and decelerating at `umin`; the
/// straight chord when those bounds cannot join the ends.
fn envelope(s0: f64, delta: f64, x0: f64, x1: f64, umax: f64, umin: f64, cap: f64) -> Vec<(f64, f64, f64)> {
    let chord = vec![(s0, delta, x0), (s0 + delta, 0.0, x1)];
    if !(umax > 0.0 && umin < 0.0) || !umax.is_finite() || !umin.is_finite() || x0 + 2.0 * umax * delta < x1 - 1e-12 || x1 - 2.0 * umin * delta < x0 - 1e-12 {
        return chord;
    }
    // (s, x) corners of the envelope.
    let up = |s: f64| x0 + 2.0 * umax * (s - s0);
    let down = |s: f64| x1 - 2.0 * umin * (s0 + delta - s);
    let sa = s0 + (cap - x0) / (2.0 * umax);
    let sb = s0 + delta - (cap - x1) / (-2.0 * umin);
    let mut corners = vec![(s0, x0)];
    if sa <= sb {
        if sa > s0 {
            corners.push((sa.min(s0 + delta), up(sa.min(s0 + delta))));
        }
        if sb < s0 + delta && sb > sa {
            corners.push((sb.max(s0), cap));
        }
    } else {
        let sc = ((x1 - x0) + 2.0 * umax * s0 - 2.0 * umin * (s0 + delta)) / (2.0 * (umax - umin));
        let sc = sc.clamp(s0, s0 + delta);
        corners.push((sc, up(sc).min(down(sc))));
    }
    corners.push((s0 + delta, x1));
    corners.dedup_by(|b, a| (b.0 - a.0).abs() < 1e-15);
    corners.windows(2).map(|w| (w[0].0, w[1].0 - w[0].0, w[0].1)).chain(std::iter::once((s0 + delta, 0.0, x1))).collect()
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
        // Knots (s, ṡ²): every grid point and the envelope's corners between them.
        let mut knots: Vec<(f64, f64)> = Vec::with_capacity(2 * n + 1);
        for i in 0..n {
            let (s0, delta) = (profile.s[i], profile.s[i + 1] - profile.s[i]);
            let pieces = envelope(s0, delta, profile.x[i], profile.x[i + 1], profile.umax[i], profile.umin[i], profile.cap[i]);
            knots.extend(pieces[..pieces.len() - 1].iter().map(|(s, _, x)| (*s, *x)));
        }
        knots.push((profile.length, profile.x[n]));
        let n = knots.len() - 1;
        let mut t = vec![0.0; n + 1];
        let mut s = vec![0.0; n + 1];
        let mut v = vec![0.0; n + 1];
        let mut a = vec![0.0; n];
        let mut area = vec![0.0; n + 1];
        for i in 0..=n {
            v[i] = knots[i].1.max(0.0).sqrt();
            s[i] = knots[i].0;
        }
        for i in 0..n {
            let delta = s[i + 1] - s[i];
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
