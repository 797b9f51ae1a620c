//! The second slow twin for Table I under the distinctness rule, independent of
//! `distinct_bound` (its own scan, `common/slices.rs`: slices of joints 1 and 3 every 0.006 rad,
//! Gauss–Newton per slice; its own roll grid, joint 7 every 0.03 rad from 0.015 rad inside its
//! lower limit; its own packing).
//!
//! Per hole and ω, the valid points (limits, collision) are taken lowest `d` first, each more
//! than 0.1 rad from every one taken, until M are taken: a set the rule allows, so its pooled
//! median per group is a Table I the library can reach. Printed per cell: the library's
//! reduction, the packing's, and the difference.
//!
//! `cargo run --release --example slice_bound -- LIBRARY.json [M [PACKED.json]]`

use rayon::prelude::*;
use rivet::collision::CollisionWorld;
use rivet::kinematics::forward_kinematics_from;
use rivet::task::default_task;

#[path = "common/slices.rs"]
mod slices;
use slices::{cut, pack, slices};
#[path = "common/table.rs"]
mod table;
use table::{args, median, Args};

fn main() {
    let Args { library, m, keys, omegas, rest } = args();
    let task = default_task();
    let robot = &task.robot;
    let world = CollisionWorld::new(robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    let (lo7, hi7) = (robot.joints[6].lower, robot.joints[6].upper);
    // Per hole: (id, group, curve points, per ω the d's taken).
    let rows: Vec<(String, String, usize, Vec<Vec<f64>>)> = task
        .scene
        .holes
        .par_iter()
        .enumerate()
        .map(|(n, hole)| {
            let hole = hole.contact(task.collision.rivet_tail);
            let curve = slices(robot, world.world_from_base(), &hole, 1000 + n as u64);
            // The scan rests on joint 7 moving neither the tip nor the tool axis: check it.
            if let Some(q) = curve.first() {
                let (mut a, mut b) = (q.clone(), q.clone());
                (a[6], b[6]) = (lo7, hi7);
                let (ka, kb) = (forward_kinematics_from(robot, &a, world.world_from_base()), forward_kinematics_from(robot, &b, world.world_from_base()));
                assert!((ka.tip_position() - kb.tip_position()).norm() < 1e-9 && (ka.tool_axis() - kb.tool_axis()).norm() < 1e-9, "joint 7 moves the tip: this scan does not apply");
            }
            let points = cut(robot, &world, &model, &curve, &omegas);
            let taken = (0..omegas.len()).map(|w| pack(&points, w, m)).collect();
            (hole.id.clone(), hole.group.clone(), curve.len(), taken)
        })
        .collect();
    let pooled = |key: &str, group: &str, list: &str| -> Vec<f64> {
        library["holes"].as_array().unwrap().iter().filter(|h| h["group"] == group).flat_map(|h| h["solutions"][key][list].as_array().unwrap().iter().map(|e| e["d"].as_f64().unwrap())).collect()
    };
    println!("{:>6} {:<8} {:>10} {:>10} {:>10} {:>10}", "ω", "group", "library %", "slices %", "diff", "short");
    for (k, key) in keys.iter().enumerate() {
        for group in ["top", "middle", "bottom"] {
            let before = median(pooled(key, group, "before"));
            let after = median(pooled(key, group, "after"));
            let ours: Vec<_> = rows.iter().filter(|r| r.1 == group).collect();
            let packed = median(ours.iter().flat_map(|r| r.3[k].iter().copied()).collect());
            let short = ours.iter().filter(|r| r.3[k].len() < m).count();
            let (library_cut, slice_cut) = (100.0 * (1.0 - after / before), 100.0 * (1.0 - packed / before));
            println!("{key:>6} {group:<8} {library_cut:>10.3} {slice_cut:>10.3} {:>+10.3} {short:>10}", library_cut - slice_cut);
        }
    }
    // Per ω, the holes whose own After median is more than 2 % above their packing's.
    for (k, key) in keys.iter().enumerate() {
        let mut over = Vec::new();
        for r in &rows {
            let lib = library["holes"].as_array().unwrap().iter().find(|h| h["id"] == r.0.as_str()).unwrap();
            let after = median(lib["solutions"][key]["after"].as_array().unwrap().iter().map(|e| e["d"].as_f64().unwrap()).collect());
            let packed = median(r.3[k].clone());
            if after > 1.02 * packed {
                over.push(format!("{} ×{:.3}", r.0, after / packed));
            }
        }
        println!("ω = {key}: holes whose After median is over 1.02 × their packing's: {}", if over.is_empty() { "none".into() } else { over.join(", ") });
    }
    if let Some(path) = rest.first() {
        // Every hole's packed d's per ω, for a closer look.
        let dump: serde_json::Map<String, serde_json::Value> = keys.iter().enumerate().map(|(k, key)| (key.clone(), rows.iter().map(|r| (r.0.clone(), serde_json::json!(r.3[k]))).collect())).collect();
        std::fs::write(path, serde_json::to_string(&dump).unwrap()).expect("packed d's");
    }
    let points: Vec<String> = rows.iter().map(|r| format!("{} {}", r.0, r.2)).collect();
    println!("curve points per hole: {}", points.join(", "));
}
