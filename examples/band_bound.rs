//! What the band metric allows on the default panel: over every hole's scanned self-motion
//! manifold (the grid of `distinct_bound`, `common/scan.rs`), each valid point's band value
//! `max d(ω')` over `[ω(1 − b), ω(1 + b)]` and its sensitivity (that over `d(ω)`).
//!
//! Per hole and ω, two libraries of M points pairwise more than 0.1 rad apart are taken
//! greedily: the M lowest in sensitivity (the quietest library the rule allows by that
//! measure), and the M lowest in band value (what `omega_band = b` optimises). Pooled per group
//! as Table I does, their median sensitivities are printed beside the library's own, with the
//! share of the manifold whose sensitivity is at most 1.5.
//!
//! `cargo run --release --example band_bound -- [LIBRARY.json] [M] [b]`

use rayon::prelude::*;
use rivet::collision::CollisionWorld;
use rivet::task::default_task;
use rivet::vibration::{band_value, Metric};

#[path = "common/scan.rs"]
mod scan;
use scan::{distance, scan};
#[path = "common/table.rs"]
mod table;
use table::median;

const DISTINCT: f64 = 0.1;
const OMEGAS: [f64; 3] = [70.0, 100.0, 150.0];

/// Greedy: lowest `key` first, skipping points within 0.1 rad of one taken, until `m`.
fn take(points: &[(Vec<f64>, f64, f64)], m: usize, key: impl Fn(&(Vec<f64>, f64, f64)) -> f64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| key(&points[a]).total_cmp(&key(&points[b])));
    let mut taken: Vec<usize> = Vec::with_capacity(m);
    for &i in &order {
        if taken.len() == m {
            break;
        }
        if taken.iter().all(|&t| distance(&points[t].0, &points[i].0) > DISTINCT) {
            taken.push(i);
        }
    }
    taken
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let library: Option<serde_json::Value> = args.get(1).filter(|a| *a != "-").map(|p| serde_json::from_str(&std::fs::read_to_string(p).expect("library")).expect("json"));
    let m: usize = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(500);
    let b: f64 = args.get(3).map(|s| s.parse().unwrap()).unwrap_or(0.05);
    let task = default_task();
    let robot = &task.robot;
    let world = CollisionWorld::new(robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    // Per hole and ω: (sensitivities of the sensitivity-greedy M, sensitivities of the
    // band-greedy M, band values of the band-greedy M, share of points with sensitivity ≤ 1.5).
    type Row = (String, String, Vec<(Vec<f64>, Vec<f64>, Vec<f64>, f64)>);
    let rows: Vec<Row> = task
        .scene
        .holes
        .par_iter()
        .map(|hole| {
            let grid = scan(robot, &world, &model, &hole.contact(task.collision.rivet_tail), &[]);
            let valid: Vec<Vec<f64>> = (0..grid.curve.len())
                .flat_map(|i| (0..grid.rolls.len()).map(move |k| (i, k)))
                .filter(|&(i, k)| grid.d[i][k].is_some())
                .map(|(i, k)| grid.configuration(i, k))
                .collect();
            let per_omega = OMEGAS
                .iter()
                .map(|&omega| {
                    let points: Vec<(Vec<f64>, f64, f64)> = valid
                        .iter()
                        .filter_map(|q| band_value(robot, &model, q, omega, b, Metric::Impact).ok().map(|v| (q.clone(), v.value, v.sensitivity())))
                        .collect();
                    let quiet = take(&points, m, |p| p.2);
                    let low = take(&points, m, |p| p.1);
                    let share = points.iter().filter(|p| p.2 <= 1.5).count() as f64 / points.len().max(1) as f64;
                    (quiet.iter().map(|&i| points[i].2).collect(), low.iter().map(|&i| points[i].2).collect(), low.iter().map(|&i| points[i].1).collect(), share)
                })
                .collect();
            eprintln!("{} done ({} valid points)", hole.id, valid.len());
            (hole.id.clone(), hole.group.clone(), per_omega)
        })
        .collect();
    println!("band ±{}%, M = {m}, 0.1 rad apart", b * 100.0);
    println!("{:>6} {:<8} {:>16} {:>16} {:>14} {:>12} {:>16} {:>14}", "ω", "group", "min sensitivity", "sens. of min d", "min d [mm]", "share ≤ 1.5", "library sens.", "library d [mm]");
    for (k, omega) in OMEGAS.iter().enumerate() {
        for group in ["top", "middle", "bottom"] {
            let ours: Vec<&Row> = rows.iter().filter(|r| r.1 == group).collect();
            let quiet = median(ours.iter().flat_map(|r| r.2[k].0.iter().copied()).collect());
            let low = median(ours.iter().flat_map(|r| r.2[k].1.iter().copied()).collect());
            let low_d = median(ours.iter().flat_map(|r| r.2[k].2.iter().copied()).collect());
            let share = ours.iter().map(|r| r.2[k].3).sum::<f64>() / ours.len().max(1) as f64;
            let (lib_s, lib_d) = match &library {
                Some(l) => {
                    let key = rivet::ik::omega_key(*omega);
                    let after: Vec<&serde_json::Value> = l["holes"].as_array().unwrap().iter().filter(|h| h["group"] == group).filter_map(|h| h["solutions"][&key]["after"].as_array()).flatten().collect();
                    (median(after.iter().filter_map(|e| e["sensitivity"].as_f64()).collect()), median(after.iter().filter_map(|e| e["d"].as_f64()).collect()))
                }
                None => (f64::NAN, f64::NAN),
            };
            println!("{omega:>6} {group:<8} {quiet:>16.3} {low:>16.3} {:>14.4} {:>11.1}% {lib_s:>16.3} {:>14.4}", low_d * 1e3, share * 100.0, lib_d * 1e3);
        }
    }
}
