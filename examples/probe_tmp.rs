use rand::{Rng, SeedableRng};
use rivet::collision::CollisionWorld;
use rivet::dynamics::mass_matrix;
use rivet::kinematics::{forward_kinematics, tip_jacobian};
use rivet::task::default_task;
use rivet::vibration::impact;
#[path = "common/scan.rs"]
mod scan;
fn main() {
    let id = std::env::args().nth(1).unwrap();
    let lib: serde_json::Value = serde_json::from_str(&std::fs::read_to_string("/tmp/rv/l3_lat.json").unwrap()).unwrap();
    let task = default_task();
    let robot = &task.robot;
    let world = CollisionWorld::new(robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    let d = |q: &[f64]| { let kin = forward_kinematics(robot, q); impact(&model, &kin, &tip_jacobian(&kin), &mass_matrix(robot, &kin), 70.0).unwrap().0 };
    let hole = task.scene.holes.iter().find(|x| x.id == id).unwrap();
    let h = lib["holes"].as_array().unwrap().iter().find(|h| h["id"] == id.as_str()).unwrap();
    let after: Vec<(f64, Vec<f64>)> = h["solutions"]["70"]["after"].as_array().unwrap().iter().map(|a| (a["d"].as_f64().unwrap(), a["q"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect())).collect();
    let before: Vec<(f64, Vec<f64>)> = h["solutions"]["70"]["before"].as_array().unwrap().iter().map(|a| (a["d"].as_f64().unwrap(), a["q"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect())).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let seeds: Vec<Vec<f64>> = (0..200).map(|_| robot.joints.iter().map(|j| rng.random_range(j.lower..=j.upper)).collect()).collect();
    let fam = scan::trace(robot, world.world_from_base(), hole, &seeds, 0.01, 20000);
    let mut best = (f64::INFINITY, vec![]);
    for f in &fam { let mut q7 = -2.8973; while q7 < 2.8973 { let mut q = f.clone(); q[6] = q7; if world.is_valid(robot, &q) { let v = d(&q); if v < best.0 { best = (v, q); } } q7 += 0.04; } }
    let r = |q: &[f64]| q.iter().map(|x| (x * 1000.0).round() / 1000.0).collect::<Vec<_>>();
    println!("scan best {:.4} at {:?}", best.0 * 1e3, r(&best.1));
    let near = |set: &[(f64, Vec<f64>)]| set.iter().map(|(dd, q)| (scan_dist(q, &best.1), *dd, q.clone())).min_by(|a, b| a.0.total_cmp(&b.0)).unwrap();
    fn scan_dist(a: &[f64], b: &[f64]) -> f64 { a.iter().zip(b).take(6).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt() }
    let (dist, dd, q) = near(&after); println!("nearest After (joints 1-6) {:.3} rad, d {:.4}: {:?}", dist, dd * 1e3, r(&q));
    let (dist, dd, q) = near(&before); println!("nearest Before (joints 1-6) {:.3} rad, d {:.4}: {:?}", dist, dd * 1e3, r(&q));
    // d along q7 at the best curve point
    let mut line = String::new();
    let mut q7 = -2.8973; while q7 < 2.8973 { let mut q = best.1.clone(); q[6] = q7; line += &format!("{:.2}:{:.3}{} ", q7, d(&q) * 1e3, if world.is_valid(robot, &q) { "" } else { "x" }); q7 += 0.2; }
    println!("along q7: {line}");
    // d along the curve near best (q7 fixed at best)
    let mut pts: Vec<(f64, f64, bool)> = fam.iter().filter(|f| scan_dist(f, &best.1) < 0.3).map(|f| { let mut q = f.clone(); q[6] = best.1[6]; (scan_dist(f, &best.1), d(&q) * 1e3, world.is_valid(robot, &q)) }).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    println!("near along curve: {:?}", pts.iter().step_by(3).map(|p| format!("{:.2}:{:.3}{}", p.0, p.1, if p.2 { "" } else { "x" })).collect::<Vec<_>>());
}
