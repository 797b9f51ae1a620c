//! Slow twin for Table I under the distinctness rule: what the reduction of the median `d` can
//! be when every hole keeps M configurations pairwise more than 0.1 rad apart.
//!
//! With the bar tip on joint 7's axis, joint 7 moves neither the tip nor the tool axis, so a
//! hole's self-motion manifold is (the hole's solution curve in joints 1–6) × (joint 7 over its
//! range). The scan follows every branch of that curve that 200 seeded starts reach, by
//! pseudo-arclength continuation in 0.01 rad steps (own Newton, `common/scan.rs`), crosses every
//! point with joint 7 every 0.04 rad, keeps the valid ones (limits, collision), and per hole and
//! ω takes greedily the
//! lowest `d` first, skipping any point within 0.1 rad of one taken, until M are taken. Pooled
//! per group as Table I does, the median of those is an estimate of the lowest After median the
//! rule allows (greedy packing of a grid: close to, not exactly, the optimum). Printed beside
//! it: the median if every configuration sat at its hole's best `d` (SPEC §5's bound) and the
//! library's own Before and After medians.
//!
//! `cargo run --release --example distinct_bound -- LIBRARY.json [M]`

use rayon::prelude::*;
use rivet::collision::CollisionWorld;
use rivet::task::default_task;

#[path = "common/scan.rs"]
mod scan;
use scan::{distance, scan};
#[path = "common/table.rs"]
mod table;
use table::{args, median, Args};

const DISTINCT: f64 = 0.1;

fn main() {
    let Args { library, m, keys, omegas, .. } = args();
    let task = default_task();
    let robot = &task.robot;
    let world = CollisionWorld::new(robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    // Per hole: per ω, (best d, the M greedily taken d's).
    let rows: Vec<(String, String, Vec<(f64, Vec<f64>)>)> = task
        .scene
        .holes
        .par_iter()
        .map(|hole| {
            let grid = scan(robot, &world, &model, &hole.contact(task.collision.rivet_tail), &omegas);
            // (d per ω, q) of every valid grid point.
            let mut points: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
            for (i, row) in grid.d.iter().enumerate() {
                for (k, d) in row.iter().enumerate() {
                    if let Some(d) = d {
                        points.push((d.clone(), grid.configuration(i, k)));
                    }
                }
            }
            let per_omega = (0..omegas.len())
                .map(|k| {
                    let mut order: Vec<usize> = (0..points.len()).collect();
                    order.sort_by(|&a, &b| points[a].0[k].total_cmp(&points[b].0[k]));
                    let mut taken: Vec<usize> = Vec::with_capacity(m);
                    for &i in &order {
                        if taken.len() == m {
                            break;
                        }
                        if taken.iter().all(|&t| distance(&points[t].1, &points[i].1) > DISTINCT) {
                            taken.push(i);
                        }
                    }
                    let best = order.first().map_or(f64::NAN, |&i| points[i].0[k]);
                    (best, taken.iter().map(|&i| points[i].0[k]).collect())
                })
                .collect();
            (hole.id.clone(), hole.group.clone(), per_omega)
        })
        .collect();
    println!("{:>6} {:<8} {:>12} {:>12} {:>12} {:>12} | {:>9} {:>9} {:>9}", "ω", "group", "Before mm", "After mm", "distinct mm", "best mm", "library %", "distinct %", "best %");
    for (k, key) in keys.iter().enumerate() {
        for group in ["top", "middle", "bottom"] {
            let holes: Vec<&serde_json::Value> = library["holes"].as_array().unwrap().iter().filter(|h| h["group"] == group).collect();
            let pooled = |list: &str| -> Vec<f64> { holes.iter().flat_map(|h| h["solutions"][key][list].as_array().unwrap().iter().map(|e| e["d"].as_f64().unwrap())).collect() };
            let (before, after) = (median(pooled("before")), median(pooled("after")));
            let ours: Vec<&(String, String, Vec<(f64, Vec<f64>)>)> = rows.iter().filter(|r| r.1 == group).collect();
            let distinct = median(ours.iter().flat_map(|r| r.2[k].1.iter().copied()).collect());
            let best = median(ours.iter().map(|r| r.2[k].0).collect());
            println!(
                "{key:>6} {group:<8} {:>12.4} {:>12.4} {:>12.4} {:>12.4} | {:>9.1} {:>9.1} {:>9.1}",
                before * 1e3,
                after * 1e3,
                distinct * 1e3,
                best * 1e3,
                100.0 * (1.0 - after / before),
                100.0 * (1.0 - distinct / before),
                100.0 * (1.0 - best / before)
            );
        }
    }
    let short: Vec<String> = rows.iter().filter(|r| r.2.iter().any(|o| o.1.len() < m)).map(|r| format!("{} ({})", r.0, r.2[0].1.len())).collect();
    println!("holes with fewer than {m} distinct valid grid points: {}", if short.is_empty() { "none".into() } else { short.join(", ") });
}
