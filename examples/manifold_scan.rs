//! Slow twin of `rivet optimize`'s fast mode: a dense scan of every hole's self-motion
//! manifold, parametrised by joint 3 (the redundant joint) and joint 7 (the roll), solving the
//! other five joints for the 5-DoF task by its own Newton iteration (no code shared with
//! `rivet::ik`). Prints, per hole, the scan's best `d` and the library's best After `d`.
//!
//! `cargo run --release --example manifold_scan -- LIBRARY.json [omega]`

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use rivet::collision::CollisionWorld;
use rivet::dynamics::mass_matrix;
use rivet::kinematics::{forward_kinematics, tip_jacobian};
use rivet::task::{default_task, Hole};
use rivet::vibration::impact;

const FREE: [usize; 5] = [0, 1, 3, 4, 5];

/// Newton on joints 1, 2, 4, 5, 6 for tip position and tool axis (5 equations: position, and
/// the axis' two components perpendicular to the target).
fn solve(robot: &rivet::model::Robot, hole: &Hole, mut q: Vec<f64>) -> Option<Vec<f64>> {
    let t = -hole.normal;
    let e1 = t.cross(&if t.x.abs() < 0.9 { nalgebra::Vector3::x() } else { nalgebra::Vector3::y() }).normalize();
    let e2 = t.cross(&e1);
    for _ in 0..40 {
        let kin = forward_kinematics(robot, &q);
        let dp = kin.tip_position() - hole.position;
        let z = kin.tool_axis();
        let r = DVector::from_vec(vec![dp.x, dp.y, dp.z, z.dot(&e1), z.dot(&e2)]);
        if dp.norm() < 1e-5 && z.dot(&t) > (0.01f64).to_radians().cos() {
            return robot.within_limits(&q).then_some(q);
        }
        let jac = tip_jacobian(&kin);
        let mut a = DMatrix::zeros(5, 5);
        for (c, &j) in FREE.iter().enumerate() {
            let w = jac.fixed_view::<3, 1>(3, j).into_owned();
            let dz = w.cross(&z);
            for k in 0..3 {
                a[(k, c)] = jac[(k, j)];
            }
            a[(3, c)] = dz.dot(&e1);
            a[(4, c)] = dz.dot(&e2);
        }
        let step = a.lu().solve(&r)?;
        let scale = (0.3 / step.norm()).min(1.0);
        for (c, &j) in FREE.iter().enumerate() {
            q[j] -= scale * step[c];
        }
        if q.iter().any(|v| !v.is_finite()) {
            return None;
        }
    }
    None
}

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
            // Branch seeds for the five solved joints: 54 seeded draws uniform in the limits.
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
            let seeds: Vec<Vec<f64>> = (0..54).map(|_| robot.joints.iter().map(|j| rng.random_range(j.lower..=j.upper)).collect()).collect();
            for i3 in 0..=116 {
                let q3 = -2.8973 + i3 as f64 * 0.05;
                for i7 in 0..=28 {
                    let q7 = -2.8973 + i7 as f64 * 0.2;
                    for seed in &seeds {
                        let mut q = seed.clone();
                        q[2] = q3;
                        q[6] = q7;
                        if let Some(q) = solve(robot, hole, q) {
                            if world.is_valid(robot, &q) {
                                valid += 1;
                                best = best.min(d(&q));
                            }
                        }
                    }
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
