//! Where fast mode misses the scan's floor: per hole, the scan's best floor point, the library's
//! best After, the After nearest the floor point, and what `rivet::ik::descend` reaches from the
//! After points nearest the floor.
//!
//! `cargo run --release --example floor_gap -- LIBRARY.json OMEGA HOLE...`

use rivet::collision::CollisionWorld;
use rivet::ik::{descend, HoleProblem, Problem};
use rivet::task::default_task;
use rivet::vibration::Metric;

#[path = "common/scan.rs"]
mod scan;
use scan::{best_floor, distance, scan, Grid};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let library: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&args[1]).expect("library")).expect("json");
    let omega: f64 = args[2].parse().unwrap();
    let key = rivet::ik::omega_key(omega);
    let task = default_task();
    let robot = &task.robot;
    let world = CollisionWorld::new(robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    let problem = Problem::new(robot, &world, world.world_from_base().clone(), &model, Metric::Impact, 0.0, task.collision.rivet_tail);
    for id in &args[3..] {
        let hole = task.scene.holes.iter().find(|h| &h.id == id).expect("hole id");
        let contact = hole.contact(task.collision.rivet_tail);
        let scanned = scan(robot, &world, &model, &contact, &[omega]);
        let grid = scanned.values(0);
        let Grid { curve, rolls, .. } = scanned;
        let floor = best_floor(&curve, &grid, 1.5).expect("a floor point");
        let mut qf = curve[floor.1].clone();
        qf[6] = rolls[floor.2];
        let lib = library["holes"].as_array().unwrap().iter().find(|h| h["id"] == id.as_str()).unwrap();
        let after: Vec<(Vec<f64>, f64)> = lib["solutions"][&key]["after"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| (a["q"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect(), a["d"].as_f64().unwrap()))
            .collect();
        let best = after.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        println!("{id}: floor {:.4} mm at q = {:.3?} (curve {} roll {})", floor.0 * 1e3, qf, floor.1, floor.2);
        println!("  best After {:.4} mm at {:.3} rad from the floor", best.1 * 1e3, distance(&best.0, &qf));
        // Profile across the curve and along the roll at the floor.
        let along: Vec<String> = (floor.1.saturating_sub(6)..(floor.1 + 7).min(curve.len())).map(|i| format!("{:.3}", grid[i][floor.2] * 1e3)).collect();
        let roll: Vec<String> = (floor.2.saturating_sub(4)..(floor.2 + 5).min(rolls.len())).map(|k| format!("{:.3}", grid[floor.1][k] * 1e3)).collect();
        println!("  along the curve (0.01 rad): {}", along.join(" "));
        println!("  along joint 7 (0.04 rad, upper limit {:.3}): {}", robot.joints[6].upper, roll.join(" "));
        let mut near: Vec<(f64, usize)> = after.iter().enumerate().map(|(i, (q, _))| (distance(q, &qf), i)).collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        let hp = HoleProblem::new(&problem, contact.clone());
        for &(dist, i) in near.iter().take(8) {
            let (q, d0) = &after[i];
            let path = descend(&hp, q, *d0, omega);
            let end = path.last().map(|(q, d)| (distance(q, &qf), *d)).unwrap_or((dist, *d0));
            println!("  After {i:>3} at {dist:.3} rad, d {:.4} mm → descent {} steps to {:.4} mm at {:.3} rad", d0 * 1e3, path.len(), end.1 * 1e3, end.0);
        }
    }
}
