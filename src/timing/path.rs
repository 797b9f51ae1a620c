//! Geometric paths in joint space that can be followed without stopping: the checked
//! piecewise-linear path with every corner replaced by a blend that leaves and rejoins the
//! straight parts with zero curvature (so that q, q′ and q″ are continuous), and natural cubic
//! splines through the samples of a Cartesian line.

use serde::{Deserialize, Serialize};

/// `h(σ) = 3σ² − 2σ³`: the blend's share of the outgoing direction.
fn smoothstep(t: f64) -> (f64, f64, f64) {
    (t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t), 6.0 - 12.0 * t)
}

/// ∫₀^σ h.
fn smoothstep_integral(t: f64) -> f64 {
    t * t * t * (1.0 - 0.5 * t)
}

/// How far (as a multiple of `ℓ |d₂ − d₁|`) a blend's farthest point lies from its corner:
/// `(∫₀^½ (1 − h) − ½) · 2` at σ = ½, i.e. 3/16.
pub const BLEND_DEVIATION: f64 = 0.1875;

/// One piece of a path, parametrised by `s` from 0 to its `length`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Piece {
    /// `a + s (b − a)/|b − a|`.
    Line { a: Vec<f64>, b: Vec<f64> },
    /// Around the corner `p` between unit directions `d1` (in) and `d2` (out), from
    /// `p − ℓ d1` to `p + ℓ d2`: `q′(s) = (1 − h) d1 + h d2` with `h` the smoothstep of
    /// `s / 2ℓ`.
    Blend { p: Vec<f64>, d1: Vec<f64>, d2: Vec<f64>, l: f64 },
    /// A natural cubic spline through `knots` at parameters `at` (increasing, from 0).
    Spline { at: Vec<f64>, knots: Vec<Vec<f64>>, second: Vec<Vec<f64>> },
}

impl Piece {
    /// `q(s)` alone, into `out`.
    pub fn position_into(&self, s: f64, out: &mut [f64]) {
        match self {
            Piece::Line { a, b } => {
                let len = distance(a, b);
                let t = if len > 0.0 { s / len } else { 0.0 };
                for j in 0..a.len() {
                    out[j] = a[j] + t * (b[j] - a[j]);
                }
            }
            Piece::Blend { p, d1, d2, l } => {
                let t = (s / (2.0 * l)).clamp(0.0, 1.0);
                let big = smoothstep_integral(t);
                for j in 0..p.len() {
                    out[j] = p[j] - l * d1[j] + 2.0 * l * ((t - big) * d1[j] + big * d2[j]);
                }
            }
            Piece::Spline { .. } => {
                let (q, _, _) = self.eval(s);
                out.copy_from_slice(&q);
            }
        }
    }

    /// `q‴(s)`, into `out` (zero on lines; piecewise constant on splines).
    pub fn third_into(&self, s: f64, out: &mut [f64]) {
        match self {
            Piece::Line { .. } => out.iter_mut().for_each(|x| *x = 0.0),
            Piece::Blend { d1, d2, l, .. } => {
                let t = (s / (2.0 * l)).clamp(0.0, 1.0);
                let (_, _, ddh) = smoothstep(t);
                for j in 0..d1.len() {
                    out[j] = ddh / (4.0 * l * l) * (d2[j] - d1[j]);
                }
            }
            Piece::Spline { at, second, .. } => {
                let k = match at.partition_point(|x| *x <= s) {
                    0 => 0,
                    i => (i - 1).min(at.len() - 2),
                };
                let h = at[k + 1] - at[k];
                for j in 0..out.len() {
                    out[j] = (second[k + 1][j] - second[k][j]) / h;
                }
            }
        }
    }

    /// The number of joints.
    pub fn position_dim(&self) -> usize {
        match self {
            Piece::Line { a, .. } => a.len(),
            Piece::Blend { p, .. } => p.len(),
            Piece::Spline { knots, .. } => knots.first().map(Vec::len).unwrap_or(0),
        }
    }

    pub fn length(&self) -> f64 {
        match self {
            Piece::Line { a, b } => distance(a, b),
            Piece::Blend { l, .. } => 2.0 * l,
            Piece::Spline { at, .. } => *at.last().unwrap_or(&0.0),
        }
    }

    /// `q(s)`, `q′(s)`, `q″(s)`.
    pub fn eval(&self, s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        match self {
            Piece::Line { a, b } => {
                let len = distance(a, b);
                let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| if len > 0.0 { (y - x) / len } else { 0.0 }).collect();
                let q = a.iter().zip(&d).map(|(x, d)| x + s * d).collect();
                let n = d.len();
                (q, d, vec![0.0; n])
            }
            Piece::Blend { p, d1, d2, l } => {
                let t = (s / (2.0 * l)).clamp(0.0, 1.0);
                let (h, dh, _) = smoothstep(t);
                let big = smoothstep_integral(t);
                // q = p − ℓ d1 + 2ℓ [ (σ − H) d1 + H d2 ]
                let q = (0..p.len()).map(|j| p[j] - l * d1[j] + 2.0 * l * ((t - big) * d1[j] + big * d2[j])).collect();
                let dq = (0..p.len()).map(|j| (1.0 - h) * d1[j] + h * d2[j]).collect();
                let ddq = (0..p.len()).map(|j| dh / (2.0 * l) * (d2[j] - d1[j])).collect();
                (q, dq, ddq)
            }
            Piece::Spline { at, knots, second } => {
                let n = knots[0].len();
                let k = match at.partition_point(|x| *x <= s) {
                    0 => 0,
                    i => (i - 1).min(at.len() - 2),
                };
                let hk = at[k + 1] - at[k];
                let (a, b) = ((at[k + 1] - s) / hk, (s - at[k]) / hk);
                let mut q = vec![0.0; n];
                let mut dq = vec![0.0; n];
                let mut ddq = vec![0.0; n];
                for j in 0..n {
                    let (y0, y1, m0, m1) = (knots[k][j], knots[k + 1][j], second[k][j], second[k + 1][j]);
                    q[j] = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * hk * hk / 6.0;
                    dq[j] = (y1 - y0) / hk - (3.0 * a * a - 1.0) / 6.0 * hk * m0 + (3.0 * b * b - 1.0) / 6.0 * hk * m1;
                    ddq[j] = a * m0 + b * m1;
                }
                (q, dq, ddq)
            }
        }
    }
}

pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

fn unit(a: &[f64], b: &[f64]) -> Vec<f64> {
    let len = distance(a, b);
    a.iter().zip(b).map(|(x, y)| (y - x) / len).collect()
}

/// A path made of pieces, `s` running over their lengths in turn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Path {
    pub pieces: Vec<Piece>,
}

impl Path {
    pub fn length(&self) -> f64 {
        self.pieces.iter().map(Piece::length).sum()
    }

    /// `q(s)`, `q′(s)`, `q″(s)` (s clamped to the path).
    pub fn eval(&self, s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let mut rest = s.max(0.0);
        for (k, p) in self.pieces.iter().enumerate() {
            let len = p.length();
            if rest <= len || k + 1 == self.pieces.len() {
                return p.eval(rest.min(len));
            }
            rest -= len;
        }
        unreachable!("a path has pieces")
    }

    /// `q‴(s)` into `out` (s clamped to the path).
    pub fn third_into(&self, s: f64, out: &mut [f64]) {
        let mut rest = s.max(0.0);
        for (k, p) in self.pieces.iter().enumerate() {
            let len = p.length();
            if rest <= len || k + 1 == self.pieces.len() {
                return p.third_into(rest.min(len), out);
            }
            rest -= len;
        }
    }

    /// `q(s)` alone, into `out` (s clamped to the path).
    pub fn position_into(&self, s: f64, out: &mut [f64]) {
        let mut rest = s.max(0.0);
        for (k, p) in self.pieces.iter().enumerate() {
            let len = p.length();
            if rest <= len || k + 1 == self.pieces.len() {
                return p.position_into(rest.min(len), out);
            }
            rest -= len;
        }
    }

    /// Points along the path at most `step` apart in `s`, both ends included.
    pub fn samples(&self, step: f64) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        for p in &self.pieces {
            let len = p.length();
            let n = ((len / step).ceil() as usize).max(1);
            let first = if out.is_empty() { 0 } else { 1 };
            for k in first..=n {
                out.push(p.eval(len * k as f64 / n as f64).0);
            }
        }
        out
    }
}

/// The piecewise-linear path through `waypoints` with each corner blended: the blend's
/// half-length ℓ is at most `deviation / (3/16 |d₂ − d₁|)` (so the blend stays within
/// `deviation` of the corner), at most 40 % of either adjacent straight part, and `scale(k)`
/// (1, then ½, ¼, … as a caller's check rejects blend k) of that; corners sharper than
/// `max_turn` rad are not blended and split the path (returned as several paths, each
/// followed from rest to rest). Consecutive equal waypoints are merged.
pub fn blended(waypoints: &[Vec<f64>], deviation: f64, max_turn: f64, scale: &dyn Fn(usize) -> f64) -> Vec<Path> {
    let mut points: Vec<&Vec<f64>> = Vec::new();
    for w in waypoints {
        if points.last().is_none_or(|p| distance(p, w) > 1e-12) {
            points.push(w);
        }
    }
    if points.len() < 2 {
        return Vec::new();
    }
    let lengths: Vec<f64> = points.windows(2).map(|w| distance(w[0], w[1])).collect();
    // ℓ per interior corner (0: a stop).
    let mut ell = vec![0.0; points.len()];
    for k in 1..points.len() - 1 {
        let (d1, d2) = (unit(points[k - 1], points[k]), unit(points[k], points[k + 1]));
        let cos: f64 = d1.iter().zip(&d2).map(|(a, b)| a * b).sum();
        let turn = cos.clamp(-1.0, 1.0).acos();
        if turn < 1e-9 || turn > max_turn {
            ell[k] = 0.0;
            continue;
        }
        let diff = distance(&d1, &d2);
        ell[k] = (deviation / (BLEND_DEVIATION * diff)).min(0.4 * lengths[k - 1]).min(0.4 * lengths[k]) * scale(k);
    }
    let mut paths = Vec::new();
    let mut pieces = Vec::new();
    let mut from = points[0].clone();
    for k in 1..points.len() {
        let last = k + 1 == points.len();
        let d1 = unit(points[k - 1], points[k]);
        let to: Vec<f64> = if last || ell[k] == 0.0 { points[k].clone() } else { points[k].iter().zip(&d1).map(|(p, d)| p - ell[k] * d).collect() };
        if distance(&from, &to) > 1e-12 {
            pieces.push(Piece::Line { a: from.clone(), b: to.clone() });
        }
        if last {
            break;
        }
        if ell[k] == 0.0 {
            paths.push(Path { pieces: std::mem::take(&mut pieces) });
            from = points[k].clone();
            continue;
        }
        let d2 = unit(points[k], points[k + 1]);
        from = points[k].iter().zip(&d2).map(|(p, d)| p + ell[k] * d).collect();
        pieces.push(Piece::Blend { p: points[k].clone(), d1, d2, l: ell[k] });
    }
    if !pieces.is_empty() {
        paths.push(Path { pieces });
    }
    paths.retain(|p| !p.pieces.is_empty());
    paths
}

/// The natural cubic spline through `knots` at increasing parameters `at`.
pub fn spline(at: &[f64], knots: &[Vec<f64>]) -> Piece {
    let m = at.len();
    let n = knots[0].len();
    let mut second = vec![vec![0.0; n]; m];
    if m > 2 {
        // Tridiagonal system for the interior second derivatives (Thomas algorithm), per joint.
        for j in 0..n {
            let mut c = vec![0.0; m];
            let mut d = vec![0.0; m];
            for i in 1..m - 1 {
                let (h0, h1) = (at[i] - at[i - 1], at[i + 1] - at[i]);
                let rhs = 6.0 * ((knots[i + 1][j] - knots[i][j]) / h1 - (knots[i][j] - knots[i - 1][j]) / h0);
                let diag = 2.0 * (h0 + h1) - h0 * c[i - 1];
                c[i] = h1 / diag;
                d[i] = (rhs - h0 * d[i - 1]) / diag;
            }
            for i in (1..m - 1).rev() {
                second[i][j] = d[i] - c[i] * second[i + 1][j];
            }
        }
    }
    Piece::Spline { at: at.to_vec(), knots: knots.to_vec(), second }
}
