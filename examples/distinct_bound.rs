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

use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use rivet::collision::CollisionWorld;
use rivet::dynamics::mass_matrix;
use rivet::kinematics::{forward_kinematics, tip_jacobian};
use rivet::task::default_task;
use rivet::vibration::impact;

#[path = "common/scan.rs"]
mod scan;
use scan::trace;

/// rad of arc length along a branch in joints 1–6.
const CURVE_STEP: f64 = 0.01;
const JOINT_7_STEP: f64 = 0.04;
const DISTINCT: f64 = 0.1;
/// Seeded branch starts.
const SEEDS: usize = 200;

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let library: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&args[1]).expect("library")).expect("json");
    let m: usize = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(500);
    let task = default_task();
    let robot = &task.robot;
    let world = CollisionWorld::new(robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    let keys: Vec<String> = library["holes"][0]["solutions"].as_object().unwrap().keys().cloned().collect();
    let omegas: Vec<f64> = keys.iter().map(|k| k.parse().unwrap()).collect();
    let (lo7, hi7) = (robot.joints[6].lower, robot.joints[6].upper);
    // Per hole: per ω, (best d, the M greedily taken d's).
    let rows: Vec<(String, String, Vec<(f64, Vec<f64>)>)> = task
        .scene
        .holes
        .par_iter()
        .map(|hole| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
            let seeds: Vec<Vec<f64>> = (0..SEEDS).map(|_| robot.joints.iter().map(|j| rng.random_range(j.lower..=j.upper)).collect()).collect();
            let families = trace(robot, world.world_from_base(), hole, &seeds, CURVE_STEP, 20_000);
            // (d per ω, q) of every valid grid point.
            let mut points: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
            for base in &families {
                let mut q7 = lo7;
                while q7 <= hi7 {
                    let mut q = base.clone();
                    q[6] = q7;
                    if world.is_valid(robot, &q) {
                        let kin = forward_kinematics(robot, &q);
                        let (jac, mass) = (tip_jacobian(&kin), mass_matrix(robot, &kin));
                        let d: Vec<f64> = omegas.iter().map(|&w| impact(&model, &kin, &jac, &mass, w).unwrap().0).collect();
                        points.push((d, q));
                    }
                    q7 += JOINT_7_STEP;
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
