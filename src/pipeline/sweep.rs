//! The λ trade-off: robotsp at each λ of a list (the baseline as λ = ∞, the shortest selection
//! as λ = 0), planned in full, as the Pareto front of trajectory length against mean `d`.

use std::sync::atomic::AtomicBool;

use serde::Serialize;

use super::cell::{Cell, PlanRequest};
use super::library::Library;
use super::plan::PlanMetrics;
use super::Error;
use crate::plan::{SegmentCache, SelectorKind, Tour};
use crate::sequence::EdgeCostKind;

/// One point of the sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LambdaPoint {
    /// λ; `None` for ∞ (the min-displacement baseline).
    pub lambda: Option<f64>,
    /// `"10"`, `"inf"`.
    pub label: String,
    pub selector: SelectorKind,
    #[serde(flatten)]
    pub metrics: PlanMetrics,
    /// The selection objective's two parts over the chosen configurations (the start first,
    /// when given, with `d` = 0): motion `Σ ‖q_i − q_{i+1}‖²` (paper edge cost) or
    /// `Σ ‖q_i − q_{i+1}‖` (authors'), and displacement `Σ (d_i + d_{i+1})/2` or `Σ d_i` over
    /// the edges' first ends, mm. The objective is `motion + λ · displacement`.
    pub selection_motion_cost: f64,
    pub selection_displacement_cost: f64,
    pub failed_segments: usize,
    /// No other point has a trajectory as short or shorter and a mean `d` as low or lower, with
    /// one of them strictly.
    pub pareto: bool,
}

/// The sweep at one ω.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LambdaSweep {
    pub omega: f64,
    /// In the order of the list asked (ascending λ, ∞ last, when asked so).
    pub points: Vec<LambdaPoint>,
    /// Over the points sorted by λ: the selection objective's motion part never falls and its
    /// displacement part never rises (what the exact optimum at each λ guarantees).
    pub selection_monotone: bool,
    /// Over the points sorted by λ: the planned trajectory never gets shorter and the mean `d`
    /// never rises (longer trajectories never buy a higher mean `d`).
    pub front_monotone: bool,
}

/// λ as a label: its shortest decimal form, `inf` for ∞.
pub fn lambda_label(lambda: f64) -> String {
    if lambda.is_infinite() { "inf".into() } else { crate::ik::omega_key(lambda) }
}

/// Parses a λ list: numbers ≥ 0, `inf` (or `∞`) for the baseline.
pub fn parse_lambdas(text: &str) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let v = match part {
            "inf" | "∞" | "infinity" => f64::INFINITY,
            _ => part.parse::<f64>().map_err(|_| format!("expected numbers ≥ 0 or `inf`, found `{part}`"))?,
        };
        if v.is_nan() || v < 0.0 {
            return Err(format!("expected numbers ≥ 0 or `inf`, found `{part}`"));
        }
        out.push(v);
    }
    if out.is_empty() {
        return Err("expected at least one λ".into());
    }
    Ok(out)
}

/// `(motion, displacement)` parts of the selection objective of `tour` under `edge_cost`.
pub fn objective_parts(start: Option<&[f64]>, tour: &Tour, edge_cost: EdgeCostKind) -> (f64, f64) {
    let mut nodes: Vec<(&[f64], f64)> = start.map(|q| (q, 0.0)).into_iter().collect();
    nodes.extend(tour.selected.iter().map(|s| (s.q.as_slice(), s.d * 1e3)));
    let (mut motion, mut displacement) = (0.0, 0.0);
    for w in nodes.windows(2) {
        let squared: f64 = w[0].0.iter().zip(w[1].0).map(|(a, b)| (a - b).powi(2)).sum();
        match edge_cost {
            EdgeCostKind::Paper => {
                motion += squared;
                displacement += 0.5 * (w[0].1 + w[1].1);
            }
            EdgeCostKind::Authors => {
                motion += squared.sqrt();
                displacement += w[0].1;
            }
        }
    }
    (motion, displacement)
}

fn sorted_by_lambda(points: &[LambdaPoint]) -> Vec<&LambdaPoint> {
    let mut sorted: Vec<&LambdaPoint> = points.iter().collect();
    sorted.sort_by(|a, b| a.lambda.unwrap_or(f64::INFINITY).total_cmp(&b.lambda.unwrap_or(f64::INFINITY)));
    sorted
}

/// Monotone within rounding: `a` never above `b` by more than 1e-12 relative.
fn not_above(a: f64, b: f64) -> bool {
    a <= b + 1e-12 * b.abs().max(a.abs())
}

impl LambdaSweep {
    /// The sweep's points, flags set.
    pub fn new(omega: f64, mut points: Vec<LambdaPoint>) -> LambdaSweep {
        let snapshot = points.clone();
        for p in &mut points {
            let (t, d) = (p.metrics.trajectory_length, p.metrics.mean_displacement);
            p.pareto = !snapshot.iter().any(|o| {
                let (ot, od) = (o.metrics.trajectory_length, o.metrics.mean_displacement);
                ot <= t && od <= d && (ot < t || od < d)
            });
        }
        let sorted = sorted_by_lambda(&points);
        let pairs = || sorted.windows(2).map(|w| (w[0], w[1]));
        let selection_monotone =
            pairs().all(|(a, b)| not_above(a.selection_motion_cost, b.selection_motion_cost) && not_above(b.selection_displacement_cost, a.selection_displacement_cost));
        let front_monotone = pairs().all(|(a, b)| not_above(a.metrics.trajectory_length, b.metrics.trajectory_length) && not_above(b.metrics.mean_displacement, a.metrics.mean_displacement));
        LambdaSweep { omega, points, selection_monotone, front_monotone }
    }
}

/// The sweep as printed.
pub fn render_lambda_sweep(sweep: &LambdaSweep) -> String {
    let mut out = format!("λ sweep at ω = {} rad/s: trajectory length against mean d\n", crate::ik::omega_key(sweep.omega));
    out += &format!("{:>6} {:<17} {:>15} {:>14} {:>12} {:>7}\n", "λ", "selector", "trajectory rad", "selection rad", "mean d mm", "front");
    for p in &sweep.points {
        out += &format!(
            "{:>6} {:<17} {:>15.2} {:>14.2} {:>12.4} {:>7}{}\n",
            p.label,
            p.selector.name(),
            p.metrics.trajectory_length,
            p.metrics.selection_length,
            p.metrics.mean_displacement * 1e3,
            if p.pareto { "yes" } else { "no" },
            if p.failed_segments > 0 { format!("  ({} failed segments)", p.failed_segments) } else { String::new() }
        );
    }
    out += &format!(
        "selection objective monotone in λ: {}; trajectory and mean d monotone in λ: {}\n",
        if sweep.selection_monotone { "yes" } else { "no" },
        if sweep.front_monotone { "yes" } else { "no" }
    );
    out
}

impl Cell {
    /// Plans `request` at each λ of `lambdas` (∞: the min-displacement baseline; λ = 0: the
    /// shortest selection), segments shared through `cache`. `done(k)` is told after point `k`.
    pub fn lambda_sweep(
        &self,
        library: &Library,
        request: &PlanRequest,
        lambdas: &[f64],
        cache: Option<&SegmentCache>,
        stop: Option<&AtomicBool>,
        done: &dyn Fn(usize, &Tour),
    ) -> Result<LambdaSweep, Error> {
        if lambdas.is_empty() {
            return Err(Error::invalid("lambda_sweep", "expected at least one λ"));
        }
        if let Some(bad) = lambdas.iter().find(|l| l.is_nan() || **l < 0.0) {
            return Err(Error::invalid("lambda_sweep", format!("expected numbers ≥ 0 or `inf`, found {bad}")));
        }
        let mut points = Vec::with_capacity(lambdas.len());
        for (k, &lambda) in lambdas.iter().enumerate() {
            let asked = if lambda.is_infinite() {
                PlanRequest { selector: SelectorKind::MinDisplacement, ..request.clone() }
            } else {
                PlanRequest { selector: SelectorKind::RoboTsp, lambda, ..request.clone() }
            };
            let (_, tour) = self.plan_with_tour(library, &asked, cache, stop)?;
            done(k, &tour);
            let parts = objective_parts(request.start.as_deref(), &tour, request.edge_cost);
            points.push(LambdaPoint {
                lambda: lambda.is_finite().then_some(lambda),
                label: lambda_label(lambda),
                selector: asked.selector,
                metrics: PlanMetrics::of(&tour),
                selection_motion_cost: parts.0,
                selection_displacement_cost: parts.1,
                failed_segments: tour.segments.iter().filter(|s| s.failure.is_some()).count(),
                pareto: false,
            });
        }
        Ok(LambdaSweep::new(request.omega, points))
    }
}
