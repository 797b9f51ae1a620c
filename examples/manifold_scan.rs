//! Slow twin of `rivet optimize`'s fast mode: a dense scan of every hole's self-motion
//! manifold. With the bar tip on joint 7's axis the manifold is (the hole's solution curve in
//! joints 1–6) × (joint 7 over its range): every branch of the curve that 200 seeded starts
//! reach is followed by pseudo-arclength continuation in 0.01 rad steps (own Newton,
//! `common/scan.rs`, no code shared with `rivet::ik`) and crossed with joint 7 every 0.04 rad.
//! Prints, per hole, the scan's best valid `d`, its best floor `d` (a grid point whose grid
//! neighbours are all valid and within 1.5 × its `d`: not one of the needles the light damping
//! puts where `d` drops for a hundredth of a radian) and the library's best After `d`.
//!
//! `cargo run --release --example manifold_scan -- LIBRARY.json [omega]`

use rayon::prelude::*;
use rivet::collision::CollisionWorld;
use rivet::task::default_task;

#[path = "common/scan.rs"]
mod scan;
use scan::{best_floor, scan};

/// A floor point's grid neighbours are within this factor of its d.
const NEEDLE: f64 = 1.5;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let library: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&args[1]).expect("library")).expect("json");
    let omega: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(70.0);
    let key = rivet::ik::omega_key(omega);
    let task = default_task();
    let robot = &task.robot;
    let world = CollisionWorld::new(robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    let rows: Vec<(String, f64, f64, f64, usize)> = task
        .scene
        .holes
        .par_iter()
        .map(|hole| {
            let scanned = scan(robot, &world, &model, &hole.contact(task.collision.rivet_tail), &[omega]);
            // d at curve point i and roll k; +∞ where invalid.
            let grid = scanned.values(0);
            let curve = scanned.curve;
            let valid = grid.iter().flatten().filter(|v| v.is_finite()).count();
            let best = grid.iter().flatten().copied().fold(f64::INFINITY, f64::min);
            let floor = best_floor(&curve, &grid, NEEDLE).map_or(f64::INFINITY, |f| f.0);
            let lib = library["holes"].as_array().unwrap().iter().find(|h| h["id"] == hole.id.as_str()).unwrap();
            let after = lib["solutions"][&key]["after"].as_array().unwrap().iter().map(|a| a["d"].as_f64().unwrap()).fold(f64::INFINITY, f64::min);
            (hole.id.clone(), best, floor, after, valid)
        })
        .collect();
    println!("{:<8} {:>12} {:>12} {:>12} {:>9} {:>9} {:>8}", "hole", "scan best", "scan floor", "After best", "/ best", "/ floor", "valid");
    let (mut worst, mut worst_floor) = ((String::new(), 0.0f64), (String::new(), 0.0f64));
    for (id, scan, floor, after, valid) in &rows {
        let (ratio, ratio_floor) = (after / scan, after / floor);
        if ratio > worst.1 {
            worst = (id.clone(), ratio);
        }
        if ratio_floor > worst_floor.1 {
            worst_floor = (id.clone(), ratio_floor);
        }
        println!("{id:<8} {:>12.4} {:>12.4} {:>12.4} {:>9.4} {:>9.4} {valid:>8}", scan * 1e3, floor * 1e3, after * 1e3, ratio, ratio_floor);
    }
    let over = |f: &dyn Fn(&(String, f64, f64, f64, usize)) -> f64| rows.iter().filter(|r| f(r) > 1.02).count();
    println!("d in mm; best After over 1.02 × the scan's best at {} holes, over 1.02 × its best floor at {} holes", over(&|r| r.3 / r.1), over(&|r| r.3 / r.2));
    println!("worst hole: {} (best After / best scan = {:.4}); against the floors: {} ({:.4})", worst.0, worst.1, worst_floor.0, worst_floor.1);
}

