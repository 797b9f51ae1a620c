//! What the final validation of a plan costs, one thread: every edge of every segment's
//! retreat, motion and approach checked by the planner's sampled check and by the continuous
//! validation (conservative advancement), with the time of each.
//!
//! `cargo run --release --example validation_cost -- PLAN.json [PLAN.json …]`

use std::time::Instant;

use rivet::collision::{validate_motion, CollisionWorld};
use rivet::task::default_task;
use serde_json::Value;

fn main() {
    let task = default_task();
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).expect("the default world");
    for file in std::env::args().skip(1) {
        let plan: Value = serde_json::from_str(&std::fs::read_to_string(&file).expect("a plan file")).expect("JSON");
        let q = |v: &Value| v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect::<Vec<f64>>();
        let mut edges: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
        for s in plan["segments"].as_array().unwrap() {
            for part in ["retreat", "motion", "approach"] {
                let points: Vec<Vec<f64>> = s[part].as_array().unwrap().iter().map(q).collect();
                edges.extend(points.windows(2).map(|w| (w[0].clone(), w[1].clone())));
            }
        }
        let started = Instant::now();
        let sampled = edges.iter().filter(|(a, b)| world.motion_valid(&task.robot, a, b)).count();
        let sampled_s = started.elapsed().as_secs_f64();
        let steps: usize = edges.iter().map(|(a, b)| world.motion_steps(&task.robot, a, b) + 1).sum();
        let started = Instant::now();
        let results: Vec<_> = edges.iter().map(|(a, b)| validate_motion(&world, &task.robot, a, b)).collect();
        let continuous_s = started.elapsed().as_secs_f64();
        let certified = results.iter().filter(|r| r.valid).count();
        let checks: usize = results.iter().map(|r| r.checks).sum();
        let closest = results.iter().map(|r| r.min_distance).fold(f64::INFINITY, f64::min);
        if std::env::var("RIVET_CLOSEST").is_ok() {
            let (k, r) = results.iter().enumerate().min_by(|a, b| a.1.min_distance.total_cmp(&b.1.min_distance)).unwrap();
            let (a, b) = &edges[k];
            let clearance = |q: &[f64]| world.clearance(&task.robot, q);
            let at = |t: f64| a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect::<Vec<f64>>();
            let best = (0..=2000).map(|i| clearance(&at(i as f64 / 2000.0))).min_by(|x, y| x.distance.total_cmp(&y.distance)).unwrap();
            println!("closest edge {k}: {} mm; dense sampling {:.4} mm at {:?}; ends {:.4} / {:.4} mm", r.min_distance * 1e3, best.distance * 1e3, best.pair, clearance(a).distance * 1e3, clearance(b).distance * 1e3);
        }
        println!(
            "{file}: {} edges; sampled check {sampled} valid, {steps} configurations, {:.1} ms; continuous {certified} certified, {checks} configurations, {:.1} ms, closest {:.3} mm",
            edges.len(),
            sampled_s * 1e3,
            continuous_s * 1e3,
            closest * 1e3
        );
    }
}
