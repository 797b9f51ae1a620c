//! How short any tour of a library can be at a given mean `d` (an independent bound for Fig. 6).
//!
//! A tour's trajectory is at least its selection's length `Σ ‖q_i − q_{i+1}‖` (the path between
//! two contact configurations is no shorter than the straight line). The shortest selection
//! whose mean `d` is at most `ratio` × the baseline's is a resource-constrained shortest path;
//! for every μ ≥ 0, `min_sel Σ‖Δq‖ + μ (Σ d − n · ratio · d̄_base)` is below it (Lagrangian
//! relaxation), and each such minimum is an exact layered dynamic programme of its own here
//! (over every configuration of the library, approachable or not: a superset, so still a
//! bound). The largest over μ, divided by the baseline's trajectory, bounds the trajectory
//! ratio any selector can reach at that mean `d`; divided by the baseline's selection length, it
//! bounds the ratio of the selections (the trajectories' ratio without the planner's detours).
//!
//! With the standoff lines (the run's `standoff`, lines made as the planner makes them, in the
//! default task's world): every hole is left and reached along its line, so the same programme
//! over configurations whose line is not blocked, each step the line out, the straight
//! distance to the next standoff and that one's line in, bounds the trajectory itself.
//!
//! `cargo run --release --example fig6_bound -- RUN_FOLDER [ratio]` (a `rivet run` output:
//! `library_70.json`, `plan_baseline.json`).

use rayon::prelude::*;
use rivet::ik::distance;
use serde_json::Value;

fn read(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).expect("JSON")
}

/// A configuration of the library: contact `q`, the end of its standoff line `s` and the
/// line's length (`q` and 0 for the bound without lines), `d` in mm.
struct Node {
    q: Vec<f64>,
    s: Vec<f64>,
    line: f64,
    d: f64,
}

/// The least a tour moves from `a`'s hole to `b`'s: out along `a`'s line, straight to `b`'s
/// standoff, in along `b`'s line (`‖q_a − q_b‖` without lines).
fn step(a: &Node, b: &Node) -> f64 {
    a.line + distance(&a.s, &b.s) + b.line
}

/// `min Σ (line_i + ‖s_i − s_{i+1}‖ + line_{i+1}) + μ Σ d_i` over one node per layer, with the
/// minimiser's (length, Σ d). Without lines the step is `‖q_i − q_{i+1}‖`.
fn dp(layers: &[Vec<Node>], mu: f64) -> (f64, f64, f64) {
    // Per node: (cost, length, Σ d).
    let mut best: Vec<(f64, f64, f64)> = layers[0].iter().map(|n| (mu * n.d, 0.0, n.d)).collect();
    for w in layers.windows(2) {
        let next: Vec<(f64, f64, f64)> = w[1]
            .par_iter()
            .map(|b| {
                let mut choice = (f64::INFINITY, 0.0, 0.0);
                for (a, c) in w[0].iter().zip(&best) {
                    let step = step(a, b);
                    let cost = c.0 + step + mu * b.d;
                    if cost < choice.0 {
                        choice = (cost, c.1 + step, c.2 + b.d);
                    }
                }
                choice
            })
            .collect();
        best = next;
    }
    best.into_iter().fold((f64::INFINITY, 0.0, 0.0), |a, b| if b.0 < a.0 { b } else { a })
}

/// The largest Lagrangian bound over μ ≥ 0 on `Σ step` for selections with `Σ d ≤ budget`:
/// (bound, μ, the relaxation's own selection's length and Σ d).
fn lagrangian(layers: &[Vec<Node>], budget: f64) -> (f64, f64, f64, f64) {
    // μ on a log grid, then refined around the best (the dual is concave in μ).
    let dual = |mu: f64| {
        let (cost, length, sum) = dp(layers, mu);
        (cost - mu * budget, length, sum)
    };
    let mut best = (dual(0.0).0, 0.0);
    let grid: Vec<f64> = (0..=60).map(|k| 10f64.powf(-2.0 + 5.0 * k as f64 / 60.0)).collect();
    for &mu in &grid {
        let v = dual(mu).0;
        if v > best.0 {
            best = (v, mu);
        }
    }
    let (mut lo, mut hi) = (best.1 / 1.3, best.1 * 1.3);
    for _ in 0..40 {
        let (a, b) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if dual(a).0 < dual(b).0 { lo = a } else { hi = b }
    }
    let mu = 0.5 * (lo + hi);
    let (bound, length, sum) = dual(mu);
    (bound.max(best.0), mu, length, sum)
}

/// The shortest selection with `Σ step ≤ target` and `Σ d ≤ budget`, if there is one, exactly:
/// labels (length, Σ d) per node, layer by layer, each kept only when it is Pareto-optimal at
/// its node and the Lagrangian bound on its completions (the backward programme's cost-to-go
/// `h` at `mu`: a completion from `v` with Σ d ≤ budget − D is at least `h(v) − μ (budget − D)`
/// long) leaves it within `target`. With the largest number of labels a layer held.
fn exact(layers: &[Vec<Node>], budget: f64, target: f64, mu: f64) -> (Option<(f64, f64)>, usize) {
    // Cost-to-go per layer and node: Σ steps + μ Σ d of the nodes after it.
    let mut h: Vec<Vec<f64>> = vec![vec![0.0; layers.last().map_or(0, Vec::len)]];
    for w in layers.windows(2).rev() {
        let after = h.last().unwrap();
        let here: Vec<f64> = w[0].par_iter().map(|a| w[1].iter().zip(after).map(|(b, g)| step(a, b) + mu * b.d + g).fold(f64::INFINITY, f64::min)).collect();
        h.push(here);
    }
    h.reverse();
    let alive = |l: f64, d: f64, h: f64| d <= budget && l + h - mu * (budget - d) <= target;
    let pareto = |mut labels: Vec<(f64, f64)>| {
        labels.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let mut kept: Vec<(f64, f64)> = Vec::new();
        for l in labels {
            if kept.last().is_none_or(|k| l.1 < k.1) {
                kept.push(l);
            }
        }
        kept
    };
    let mut labels: Vec<Vec<(f64, f64)>> = layers[0].iter().zip(&h[0]).map(|(v, &g)| if alive(0.0, v.d, g) { vec![(0.0, v.d)] } else { Vec::new() }).collect();
    let mut widest: usize = labels.iter().map(Vec::len).sum();
    for (i, w) in layers.windows(2).enumerate() {
        let next: Vec<Vec<(f64, f64)>> = w[1]
            .par_iter()
            .zip(&h[i + 1])
            .map(|(b, &g)| {
                let mut found = Vec::new();
                for (a, list) in w[0].iter().zip(&labels) {
                    if list.is_empty() {
                        continue;
                    }
                    let s = step(a, b);
                    for &(l, d) in list {
                        let (l, d) = (l + s, d + b.d);
                        if alive(l, d, g) {
                            found.push((l, d));
                        }
                    }
                }
                pareto(found)
            })
            .collect();
        labels = next;
        widest = widest.max(labels.iter().map(Vec::len).sum());
    }
    let best = labels.into_iter().flatten().filter(|&(l, d)| l <= target && d <= budget).min_by(|a, b| a.0.total_cmp(&b.0));
    (best, widest)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::PathBuf::from(args.get(1).expect("a rivet run folder"));
    let ratio: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(1.1);
    let baseline = read(&dir.join("plan_baseline.json"));
    let omega = rivet::ik::omega_key(baseline["omega"].as_f64().unwrap());
    let library = read(&dir.join(format!("library_{omega}.json")));
    let order: Vec<&str> = baseline["order"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let holes = library["holes"].as_array().unwrap();
    let d_of = |e: &Value| e["d"].as_f64().unwrap() * 1e3;
    let q_of = |e: &Value| -> Vec<f64> { e["q"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect() };
    let entries: Vec<&Vec<Value>> = order.iter().map(|id| holes.iter().find(|h| h["id"] == *id).unwrap()["solutions"][&omega]["after"].as_array().unwrap()).collect();
    let layers: Vec<Vec<Node>> = entries.iter().map(|list| list.iter().map(|e| Node { q: q_of(e), s: q_of(e), line: 0.0, d: d_of(e) }).collect()).collect();
    let n = layers.len() as f64;
    let trajectory = baseline["metrics"]["trajectory_length"].as_f64().unwrap();
    let mean = baseline["metrics"]["mean_displacement"].as_f64().unwrap() * 1e3;
    let budget = n * ratio * mean;
    let (bound, mu, length, sum) = lagrangian(&layers, budget);
    println!("library {} at ω = {omega}: {} holes, baseline trajectory {trajectory:.2} rad, mean d {mean:.4} mm", dir.display(), layers.len());
    println!("selections with mean d ≤ {ratio} × the baseline's ({:.4} mm): Σ‖Δq‖ ≥ {bound:.2} rad (Lagrangian bound, μ = {mu:.4} rad/mm)", ratio * mean);
    println!("  the relaxation's own selection at μ: Σ‖Δq‖ = {length:.2} rad, mean d = {:.4} mm", sum / n);
    println!("trajectory ratio ≥ {:.4} (1/{:.2}) for any selector at that mean d", bound / trajectory, trajectory / bound);
    // Against the baseline's selection (the length of its tour were every motion straight and
    // the standoff lines free): the ratio any selection can reach at that mean d.
    let selection = baseline["metrics"]["selection_length"].as_f64().unwrap();
    println!("selection ratio ≥ {:.4} (1/{:.2}) against the baseline's selection of {selection:.2} rad", bound / selection, selection / bound);

    // With the standoff lines: a tour leaves each hole along its line to the standoff pose and
    // reaches the next along that one's, so its trajectory is at least Σ (line_i +
    // ‖s_i − s_{i+1}‖ + line_{i+1}), over configurations whose line is not blocked (the
    // planner chooses no other). The default task's world; the run's standoff.
    let standoff = baseline["standoff"].as_f64().unwrap();
    if standoff > 0.0 {
        let task = rivet::task::default_task();
        let world = rivet::collision::CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
        let lined: Vec<Vec<Node>> = layers
            .into_par_iter()
            .map(|layer| {
                layer
                    .into_iter()
                    .filter_map(|node| {
                        let line = rivet::plan::standoff_line(&task.robot, &world, &node.q, standoff)?;
                        let length = line.windows(2).map(|w| distance(&w[0], &w[1])).sum();
                        Some(Node { s: line.last()?.clone(), line: length, ..node })
                    })
                    .collect::<Vec<Node>>()
            })
            .collect();
        let kept: usize = lined.iter().map(Vec::len).sum();
        // A hole whose every line is blocked is left out of the tour (and of the bound).
        let lined: Vec<Vec<Node>> = lined.into_iter().filter(|l| !l.is_empty()).collect();
        let n = lined.len() as f64;
        let (bound, mu, length, sum) = lagrangian(&lined, n * ratio * mean);
        println!("with the standoff lines ({standoff} m; {kept} configurations not blocked, {n} holes): trajectory ≥ {bound:.2} rad (μ = {mu:.4}; own selection {length:.2} rad, mean d {:.4} mm)", sum / n);
        println!("trajectory ratio ≥ {:.4} (1/{:.2}) for any selector at that mean d, against the baseline's {trajectory:.2} rad", bound / trajectory, trajectory / bound);
        // Exactly: is there a selection whose lines and straight transits fit in 1/5 of the
        // baseline's trajectory at that mean d?
        let target = trajectory / 5.0;
        match exact(&lined, n * ratio * mean, target, mu) {
            (Some((length, sum)), widest) => println!("exact search (labels ≤ {widest} per layer): a selection of {length:.4} rad at mean d {:.4} mm fits in 1/5 ({target:.4} rad) were every transit straight", sum / n),
            (None, widest) => println!("exact search (labels ≤ {widest} per layer): no selection at mean d ≤ {ratio} × the baseline's has lines and straight transits within 1/5 of its trajectory ({target:.4} rad): 1/5 is out of reach for any tour of this library in this order"),
        }
        // The search's own check: the relaxation's selection is feasible, so with its length as
        // the target the search must find a selection at most that long.
        let (found, _) = exact(&lined, n * ratio * mean, length + 1e-9, mu);
        println!("check: with the relaxation's selection's {length:.4} rad as the target, the search finds {}", found.map_or("nothing (a fault)".into(), |f| format!("{:.4} rad at mean d {:.4} mm", f.0, f.1 / n)));
    }
}
