//! `rivet optimize` on small problems: constraints, monotonicity, distinctness, determinism
//! across thread counts, unreachable holes, faithful mode, resume and Table I.

use crate::common;

use std::sync::atomic::AtomicBool;

use common::{holes_csv, rivet, scratch, timeless};
use rivet::collision::CollisionWorld;
use rivet::dynamics::mass_matrix;
use rivet::ik::{distance, median, optimize_holes, table_one, HoleResult, HoleStatus, Mode, OriginKind, Problem, RunSettings};
use rivet::kinematics::{forward_kinematics, tip_jacobian};
use rivet::task::{default_task, Hole, Task};
use rivet::vibration::{impact, Metric};
use serde_json::Value;

fn run(mode: Mode, m: usize, omegas: &[f64]) -> RunSettings {
    RunSettings { configs_per_hole: m, mode, seed: 5, distinct: 0.1, omegas: omegas.to_vec(), starts_per_config: 30, soft_poses: false, robust_radius: 0.0 }
}

fn solve(task: &Task, holes: &[Hole], settings: &RunSettings, threads: usize) -> Vec<HoleResult> {
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    let problem = Problem::new(&task.robot, &world, task.scene.world_from_base, &model, Metric::Impact, 0.0, task.collision.rivet_tail);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| optimize_holes(&|_| &problem, holes, 0, settings, &|_| None, &AtomicBool::new(false), &|_| {})).into_iter().map(Option::unwrap).collect()
}

fn some_holes(task: &Task) -> Vec<Hole> {
    ["R-T05", "R-M04", "L-B06"].iter().map(|id| task.scene.holes.iter().find(|h| h.id == *id).unwrap().clone()).collect()
}

fn check_constraints(task: &Task, results: &[HoleResult], m: usize, distinct_after: bool) {
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    for r in results {
        assert_eq!(r.status, HoleStatus::Ok, "{}", r.id);
        let hole = task.scene.holes.iter().find(|h| h.id == r.id).unwrap().contact(task.collision.rivet_tail);
        for s in &r.solutions {
            assert!(!s.after.is_empty() && s.after.len() <= m && s.before.len() <= m);
            for (i, a) in s.after.iter().enumerate() {
                let kin = forward_kinematics(&task.robot, &a.q);
                assert!((kin.tip_position() - hole.position).norm() <= 1e-4, "{}: position", r.id);
                assert!(kin.tool_axis().dot(&-hole.normal).clamp(-1.0, 1.0).acos() <= 0.1f64.to_radians(), "{}: axis", r.id);
                assert!(task.robot.within_limits(&a.q));
                assert!(world.is_valid(&task.robot, &a.q), "{}: after {i} collides", r.id);
                assert!(a.clearance >= 0.0);
                let d = impact(&model, &kin, &tip_jacobian(&kin), &mass_matrix(&task.robot, &kin), s.omega).unwrap().0;
                assert!((d - a.d).abs() <= 1e-12 * d, "{}: the reported d is the model's", r.id);
                // The origin is where the chain really started: a chain of no steps is its
                // origin itself; a Before origin is named by `before_index` with its d.
                let origin = a.origin.expect("an origin is recorded");
                match origin.kind {
                    OriginKind::Before => {
                        assert_eq!(a.before_index, Some(origin.index));
                        assert_eq!(s.before[origin.index].d, origin.d, "{}: the origin's d", r.id);
                        if origin.chain == 0 {
                            assert_eq!(a.q, s.before[origin.index].q, "{}: a chain of no steps ends where it started", r.id);
                        }
                    }
                    OriginKind::Cover => assert_eq!(a.before_index, None),
                }
                for b in &s.after[..i] {
                    assert!(!distinct_after || distance(&a.q, &b.q) > 0.1, "{}: After entries are distinct", r.id);
                }
            }
            for (i, b) in s.before.iter().enumerate() {
                assert!(world.is_valid(&task.robot, &b.q));
                for c in &s.before[..i] {
                    assert!(distance(&b.q, &c.q) > 0.1, "Before entries are distinct");
                }
            }
        }
    }
}

#[test]
fn fast_mode_meets_the_constraints_and_records_where_each_after_came_from() {
    let task = default_task();
    let holes = some_holes(&task);
    let results = solve(&task, &holes, &run(Mode::Fast, 12, &[70.0, 100.0]), 2);
    check_constraints(&task, &results, 12, true);
    // The optimisation lowers the group medians.
    for cell in table_one(&results) {
        assert!(cell.after_median.unwrap() <= cell.before_median.unwrap(), "{cell:?}");
        assert_eq!(cell.with_origin, cell.after_count);
    }
    // Some After configurations come from the extra cover, some from Befores, and chains of
    // descent and expansion have steps.
    let afters: Vec<_> = results.iter().flat_map(|r| r.solutions.iter().flat_map(|s| s.after.iter())).collect();
    assert!(afters.iter().any(|a| a.origin.unwrap().chain > 0));
    assert!(afters.iter().any(|a| a.origin.unwrap().kind == OriginKind::Before));
}

#[path = "../../examples/common/scan.rs"]
#[allow(dead_code)]
mod scan;

/// One hole of the default task at one ω, as `rivet optimize` makes it: fast mode, the task's M
/// and seed, the hole's own random stream (its index in the task). Its constraints checked.
fn optimized_as_the_command_does(task: &Task, world: &CollisionWorld, model: &rivet::vibration::VibrationModel, id: &str, omega: f64) -> HoleResult {
    let settings = RunSettings { configs_per_hole: task.optimize.configs_per_hole, seed: task.optimize.seed, starts_per_config: 10, ..run(Mode::Fast, 0, &[omega]) };
    let problem = Problem::new(&task.robot, world, task.scene.world_from_base, model, Metric::Impact, 0.0, task.collision.rivet_tail);
    let index = task.scene.holes.iter().position(|h| h.id == id).unwrap();
    let hole = &task.scene.holes[index];
    let result = optimize_holes(&|_| &problem, std::slice::from_ref(hole), index, &settings, &|_| None, &AtomicBool::new(false), &|_| {}).remove(0).unwrap();
    check_constraints(task, std::slice::from_ref(&result), settings.configs_per_hole, true);
    result
}

#[test]
fn fast_mode_reaches_the_floor_of_an_independent_scan_in_a_narrow_valley() {
    // At these holes the lowest floor at 70 rad/s is a valley about 0.03 rad wide beside a
    // resonance: fast mode missed it by 4–44 % before the polish by conjugate gradient, the
    // scouts and the floor that takes the place of the points it crowds. R-M05's valley is
    // found only when a cover point falls near it: with another random stream (the first hole's)
    // its best After is 1.046 × the floor.
    //
    // Whether a cover point falls near the valley is a matter of the random stream, so the runs
    // of eight seeds (the task's and the next seven) are judged together. Over 48 seeds, L-T06's
    // best After was above 1.02 × the floor in 2 with the projection's sines by libm and in 3 by
    // `kinematics::trig` (the largest 1.038 × with both); with the task's own seed, 1.005 and
    // 1.024 ×.
    let task = default_task();
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    for id in ["R-M05", "L-T06"] {
        let hole = task.scene.holes.iter().find(|h| h.id == id).unwrap();
        let scanned = scan::scan(&task.robot, &world, &model, &hole.contact(task.collision.rivet_tail), &[70.0]);
        let (floor, _, _) = scan::best_floor(&scanned.curve, &scanned.values(0), 1.5).unwrap();
        let ratios: Vec<f64> = (0..8)
            .map(|s| {
                let mut seeded = task.clone();
                seeded.optimize.seed = task.optimize.seed + s;
                let result = optimized_as_the_command_does(&seeded, &world, &model, id, 70.0);
                result.solutions[0].after.iter().map(|a| a.d).fold(f64::INFINITY, f64::min) / floor
            })
            .collect();
        let near = ratios.iter().filter(|&&r| r <= 1.02).count();
        assert!(near >= 7 && ratios.iter().all(|&r| r <= 1.05), "{id}: best After over the scan's floor {floor}, seed by seed: {ratios:?}");
    }
}

#[path = "../../examples/common/slices.rs"]
mod slices;

#[test]
fn the_two_independent_scans_find_the_same_solution_curve() {
    // The Table I bounds rest on two scans of each hole's solution curve in joints 1–6:
    // pseudo-arclength continuation every 0.01 rad (`scan.rs`) and slices of joints 1 and 3
    // every 0.006 rad (`slices.rs`). Where both see every branch, each one's points lie near the
    // other's curve. (At L-T06, not checked here, the slices also cut short pieces of branches
    // that enter the limits at their corners, up to 4.5 rad from anything the continuation
    // traces.)
    let task = default_task();
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
    for (n, id) in ["R-M05", "L-M06"].into_iter().enumerate() {
        let hole = task.scene.holes.iter().find(|h| h.id == id).unwrap().contact(task.collision.rivet_tail);
        let traced = scan::curve(&task.robot, world.world_from_base(), &hole);
        let cut = slices::slices(&task.robot, world.world_from_base(), &hole, n as u64);
        assert!(traced.len() > 100 && cut.len() > 100, "{id}: {} and {} points", traced.len(), cut.len());
        let nearest = |p: &[f64], set: &[Vec<f64>]| set.iter().map(|q| slices::gap(p, q)).fold(f64::INFINITY, f64::min);
        // A slice point lies on the traced curve: within one continuation step of its samples.
        let off = cut.iter().map(|p| nearest(p, &traced)).fold(0.0, f64::max);
        assert!(off < scan::CURVE_STEP, "{id}: a slice point {off} rad from the traced curve");
        // Every traced point has a slice point near it: no branch or stretch is left uncut.
        let gap = traced.iter().map(|p| nearest(p, &cut)).fold(0.0, f64::max);
        assert!(gap < 0.02, "{id}: a traced point {gap} rad from every slice point");
    }
}

#[test]
fn fast_mode_fills_a_valley_one_point_across_as_the_slice_scans_packing_does() {
    // At R-M04 the lowest d at 100 rad/s lies on two lines along joint 7, each at one point of
    // the solution curve (its neighbours 0.006 rad away are 5× higher), beside joint 5's limit.
    // The lattice's rows missed them: 24 After below the 50th lowest d of the slice scan's
    // greedy packing, until the valleys were followed.
    let task = default_task();
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    let result = optimized_as_the_command_does(&task, &world, &model, "R-M04", 100.0);
    let contact = task.scene.holes.iter().find(|h| h.id == "R-M04").unwrap().contact(task.collision.rivet_tail);
    let curve = slices::slices(&task.robot, world.world_from_base(), &contact, 7);
    let packed = slices::pack(&slices::cut(&task.robot, &world, &model, &curve, &[100.0]), 0, task.optimize.configs_per_hole);
    let threshold = packed[49];
    let below = result.solutions[0].after.iter().filter(|a| a.d <= threshold).count();
    assert!(below >= 45, "{below} After at or below {threshold} m, the packing's 50th lowest");
}

#[test]
fn fast_mode_reaches_at_least_faithful_modes_median_on_a_few_holes() {
    let task = default_task();
    let holes = some_holes(&task);
    let fast = solve(&task, &holes, &run(Mode::Fast, 6, &[70.0]), 2);
    let faithful = solve(&task, &holes, &run(Mode::Faithful, 6, &[70.0]), 2);
    let pooled = |results: &[HoleResult]| median(&mut results.iter().flat_map(|h| h.solutions[0].after.iter().map(|a| a.d)).collect::<Vec<_>>()).unwrap();
    // The same Before population in both modes.
    for (a, b) in fast.iter().zip(&faithful) {
        assert_eq!(a.solutions[0].before, b.solutions[0].before);
    }
    let (f, a) = (pooled(&fast), pooled(&faithful));
    assert!(f <= a, "fast median After {f} > faithful's {a}");
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let task = default_task();
    let holes = some_holes(&task);
    let strip = |mut v: Vec<HoleResult>| {
        for h in &mut v {
            h.seconds = 0.0;
        }
        v
    };
    let one = strip(solve(&task, &holes, &run(Mode::Fast, 6, &[70.0]), 1));
    let two = strip(solve(&task, &holes, &run(Mode::Fast, 6, &[70.0]), 2));
    assert_eq!(one, two);
}

#[test]
fn faithful_mode_meets_the_constraints() {
    let task = default_task();
    let holes = vec![some_holes(&task)[0].clone()];
    let results = solve(&task, &holes, &run(Mode::Faithful, 2, &[70.0]), 1);
    check_constraints(&task, &results, 2, false);
    assert!(results[0].evaluations >= 1000, "Adam runs its 1000 iterations");
}

#[test]
fn an_unreachable_hole_is_reported_and_the_others_succeed() {
    let task = default_task();
    let mut holes = some_holes(&task)[..1].to_vec();
    holes.push(Hole { id: "far".into(), position: nalgebra::Vector3::new(2.5, 0.0, 0.5), normal: -nalgebra::Vector3::x(), group: "top".into(), cluster: String::new() });
    let results = solve(&task, &holes, &run(Mode::Fast, 3, &[70.0]), 2);
    assert_eq!(results[0].status, HoleStatus::Ok);
    assert_eq!(results[1].status, HoleStatus::Unreachable, "{}", results[1].reason);
    assert!(results[1].reason.contains("starts reached"), "{}", results[1].reason);
    assert!(results[1].solutions.is_empty());
    assert!(results[1].dropped.not_converged > 0);
}

#[test]
fn table_one_pools_every_configuration_of_a_group() {
    let task = default_task();
    let holes = some_holes(&task);
    let results = solve(&task, &holes, &run(Mode::Fast, 4, &[70.0]), 2);
    for cell in table_one(&results) {
        let mut before: Vec<f64> = results.iter().filter(|h| h.group == cell.group).flat_map(|h| h.solutions[0].before.iter().map(|b| b.d)).collect();
        let mut after: Vec<f64> = results.iter().filter(|h| h.group == cell.group).flat_map(|h| h.solutions[0].after.iter().map(|a| a.d)).collect();
        assert_eq!(cell.before_median, median(&mut before));
        assert_eq!(cell.after_median, median(&mut after));
        let (b, a) = (cell.before_median.unwrap(), cell.after_median.unwrap());
        assert!((cell.reduction_percent.unwrap() - 100.0 * (1.0 - a / b)).abs() < 1e-12);
    }
}

/// A task of three of the panel's holes, exported as CAD would.
fn small_task(name: &str) -> std::path::PathBuf {
    let csv = scratch(&format!("{name}.csv"), &holes_csv(&some_holes(&default_task())));
    scratch(&format!("{name}.toml"), &format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 4\n", csv.display()))
}

#[test]
fn the_command_is_deterministic_resumes_and_reprints_its_table() {
    let task = small_task("det");
    let (a, b) = (scratch("lib-a.json", ""), scratch("lib-b.json", ""));
    let out_a = rivet(&["optimize", "--task", task.to_str().unwrap(), "--threads", "1", "--out", a.to_str().unwrap()]);
    assert!(out_a.status.success(), "{}", String::from_utf8_lossy(&out_a.stderr));
    let out_b = rivet(&["optimize", "--task", task.to_str().unwrap(), "--threads", "2", "--out", b.to_str().unwrap()]);
    assert!(out_b.status.success());
    let read = |p: &std::path::Path| -> Value { serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    let (la, lb) = (read(&a), read(&b));
    assert_eq!(timeless(la.clone()), timeless(lb));
    assert_eq!(la["holes"].as_array().unwrap().len(), 3);
    assert_eq!(la["mode"], "fast");
    // Every After names its origin: a Before by its index, or a cover point.
    let afters: Vec<&Value> = la["holes"].as_array().unwrap().iter().flat_map(|h| h["solutions"]["70"]["after"].as_array().unwrap()).collect();
    for a in &afters {
        let index = &a["before_index"];
        assert!(index.is_u64() && a["origin"]["kind"] == "before" || index.is_null() && a["origin"]["kind"] == "cover", "{a}");
    }
    assert!(afters.iter().any(|a| a["before_index"].is_u64()));

    // An interrupted run keeps its finished holes: resuming from them gives the same library.
    let mut partial = la.clone();
    partial["holes"].as_array_mut().unwrap().truncate(1);
    let p = scratch("lib-partial.json", &serde_json::to_string(&partial).unwrap());
    let resumed = scratch("lib-resumed.json", "");
    let out = rivet(&["optimize", "--task", task.to_str().unwrap(), "--resume", p.to_str().unwrap(), "--out", resumed.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(timeless(read(&resumed)), timeless(la.clone()));

    // A library of other settings is refused for resume.
    let out = rivet(&["optimize", "--task", task.to_str().unwrap(), "--resume", p.to_str().unwrap(), "--seed", "9", "--out", resumed.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("other settings"));

    // `rivet table` prints the same table as the run did.
    let table = rivet(&["table", a.to_str().unwrap()]);
    let printed = String::from_utf8(out_a.stdout).unwrap();
    let again = String::from_utf8(table.stdout).unwrap();
    assert!(printed.starts_with(&again), "{printed}\n---\n{again}");
}

#[test]
fn bad_optimize_inputs_are_refused() {
    let out = scratch("never.json", "");
    let refused = |args: &[&str], code: i32, needle: &str| {
        let o = rivet(args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {stderr}");
        assert!(stderr.contains(needle) && !stderr.contains("panicked"), "{args:?}: {stderr}");
    };
    let o = out.to_str().unwrap();
    refused(&["optimize", "--configs-per-hole", "0", "--out", o], 2, "--configs-per-hole");
    refused(&["optimize", "--omega", "nan", "--out", o], 2, "--omega");
    refused(&["optimize", "--omega=-70", "--out", o], 2, "--omega");
    refused(&["optimize", "--task", "/nonexistent/task.toml", "--out", o], 1, "/nonexistent/task.toml");
    refused(&["optimize", "--out", "/nonexistent/dir/lib.json"], 1, "/nonexistent/dir/lib.json");
    refused(&["optimize", "--mode", "slow", "--out", o], 2, "--mode");
    refused(&["table", "/nonexistent/lib.json"], 1, "/nonexistent/lib.json");
    let bad = scratch("badlib.json", "{\"holes\": [{\"id\": 3}]}");
    refused(&["table", bad.to_str().unwrap()], 1, "holes[0].id");
}

#[test]
fn faithful_adam_advances_all_starts_together_as_each_would_alone() {
    let task = default_task();
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
    let model = task.vibration.resolve(7).unwrap();
    let problem = Problem::new(&task.robot, &world, task.scene.world_from_base, &model, Metric::Impact, 0.0, task.collision.rivet_tail);
    assert!(problem.point_kernel().is_some(), "the default model is the kernel's");
    let hole = task.scene.holes.iter().find(|h| h.id == "R-T05").unwrap().contact(task.collision.rivet_tail);
    let hp = rivet::ik::HoleProblem::new(&problem, hole);
    // 11 starts: one batch of 8 lanes and a short one.
    let starts = common::random_configurations(&task.robot, 11, 3);
    let refs: Vec<&[f64]> = starts.iter().map(Vec::as_slice).collect();
    let together = rivet::ik::adam_after_all(&hp, &refs, 70.0);
    let counted = hp.evaluations.get();
    assert_eq!(counted, 11 * 1000, "one evaluation per start and iteration");
    for (start, end) in starts.iter().zip(&together) {
        assert_ne!(start, end, "Adam moved");
        assert_eq!(&rivet::ik::adam_after(&hp, start, 70.0), end, "from {start:?}");
    }
    assert_eq!(hp.evaluations.get(), 2 * counted);
}

