//! Slow twin of `rivet optimize`'s fast mode: a dense scan of every hole's self-motion
//! manifold. With the bar tip on joint 7's axis the manifold is (the hole's solution curve in
//! joints 1–6) × (joint 7 over its range): every branch of the curve that 200 seeded starts
//! reach is followed by pseudo-arclength continuation in 0.01 rad steps (own Newton,
//! `common/scan.rs`, no code shared with `rivet::ik`) and crossed with joint 7 every 0.04 rad.
//! Prints, per hole, the scan's best valid `d` and the library's best After `d`.
//!
//! `cargo run --release --example manifold_scan -- LIBRARY.json [omega]`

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

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let library: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&args[1]).expect("library")).expect("json");
    let omega: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(70.0);
    let key = rivet::ik::omega_key(omega);
    let task = default_task();
    let robot = &task.robot;
    let world = CollisionWorld::new(robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    let d = |q: &[f64]| {
        let kin = forward_kinematics(robot, q);
        impact(&model, &kin, &tip_jacobian(&kin), &mass_matrix(robot, &kin), omega).unwrap().0
    };
    let rows: Vec<(String, f64, f64, usize)> = task
        .scene
        .holes
        .par_iter()
        .map(|hole| {
            let (mut best, mut valid) = (f64::INFINITY, 0);
            // Branch seeds for the five solved joints: 200 seeded draws uniform in the limits.
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
            let seeds: Vec<Vec<f64>> = (0..200).map(|_| robot.joints.iter().map(|j| rng.random_range(j.lower..=j.upper)).collect()).collect();
            let (lo7, hi7) = (robot.joints[6].lower, robot.joints[6].upper);
            for base in trace(robot, world.world_from_base(), hole, &seeds, 0.01, 20_000) {
                let mut q7 = lo7;
                while q7 <= hi7 {
                    let mut q = base.clone();
                    q[6] = q7;
                    if world.is_valid(robot, &q) {
                        valid += 1;
                        best = best.min(d(&q));
                    }
                    q7 += 0.04;
                }
            }
            let lib = library["holes"].as_array().unwrap().iter().find(|h| h["id"] == hole.id.as_str()).unwrap();
            let after = lib["solutions"][&key]["after"].as_array().unwrap().iter().map(|a| a["d"].as_f64().unwrap()).fold(f64::INFINITY, f64::min);
            (hole.id.clone(), best, after, valid)
        })
        .collect();
    println!("{:<8} {:>14} {:>14} {:>9} {:>8}", "hole", "scan best mm", "after best mm", "ratio", "valid");
    let mut worst = (String::new(), 0.0f64);
    for (id, scan, after, valid) in &rows {
        let ratio = after / scan;
        if ratio > worst.1 {
            worst = (id.clone(), ratio);
        }
        println!("{id:<8} {:>14.4} {:>14.4} {:>9.4} {valid:>8}", scan * 1e3, after * 1e3, ratio);
    }
    println!("worst hole: {} (best After / best scan = {:.4})", worst.0, worst.1);
}
