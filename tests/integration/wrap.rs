//! Joints whose range exceeds one turn (a UR's ±360°): one representative per posture in the
//! library, distances modulo whole turns, and tours that take at each hole the representative
//! nearest the configuration before it. On a UR5e-like arm with a bar before a wall
//! (`tests/data/robots/ur5e_bar.urdf`, `tests/data/wall11.json`).

use crate::common;

use std::f64::consts::PI;
use std::path::Path;
use std::sync::atomic::AtomicBool;

use common::{random_configurations, scratch};
use rand::{Rng, SeedableRng};
use rivet::kinematics::forward_kinematics;
use rivet::model::{load_urdf_file, panda, Robot, Wrap, PANDA_TIP};
use rivet::pipeline::{Cell, OptimizeRequest, PlanRequest};
use rivet::sequence::{select_wrapped, EdgeCost};

const TURN: f64 = 2.0 * PI;

fn repo(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn ur5e() -> Robot {
    load_urdf_file(&repo("tests/data/robots/ur5e_bar.urdf"), "bar_tip").unwrap()
}

/// The slow twin of the nearest representative: every whole turn from −4 to 4 tried.
fn nearest_by_search(v: f64, to: f64, lower: f64, upper: f64) -> f64 {
    (-4..=4).map(|k| v + TURN * k as f64).filter(|x| *x >= lower && *x <= upper).min_by(|a, b| (a - to).abs().total_cmp(&(b - to).abs())).unwrap_or(v)
}

fn twin_distance_squared(robot: &Robot, a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(&robot.joints)
        .map(|((&x, &y), j)| {
            let y = if j.upper - j.lower > TURN { nearest_by_search(y, x, j.lower, j.upper) } else { y };
            (x - y) * (x - y)
        })
        .sum()
}

#[test]
fn representatives_are_whole_turns_apart_and_nearest() {
    let robot = ur5e();
    let wrap = Wrap::of(&robot);
    assert_eq!((0..6).map(|i| wrap.wraps(i)).collect::<Vec<_>>(), [true, true, false, true, true, true], "the elbow's ±π does not wrap");
    assert!(Wrap::of(&panda(PANDA_TIP).unwrap()).is_none(), "no Panda joint spans a turn");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    for q in random_configurations(&robot, 200, 9) {
        let to: Vec<f64> = robot.joints.iter().map(|j| rng.random_range(j.lower.max(-8.0)..j.upper.min(8.0))).collect();
        let near = wrap.nearest(&q, &to);
        for (i, j) in robot.joints.iter().enumerate() {
            let expected = if wrap.wraps(i) { nearest_by_search(q[i], to[i], j.lower, j.upper) } else { q[i] };
            assert!((near[i] - expected).abs() < 1e-12, "joint {i}: {} vs {expected}", near[i]);
            let turns = (near[i] - q[i]) / TURN;
            assert!((turns - turns.round()).abs() < 1e-12, "whole turns");
        }
        assert!(robot.within_limits(&near));
        let canonical = wrap.canonical(q.clone());
        assert!(canonical.iter().enumerate().all(|(i, v)| !wrap.wraps(i) || (-PI..=PI).contains(v)), "the middle of ±2π is 0: {canonical:?}");
        assert_eq!(wrap.canonical(canonical.clone()), canonical, "canonical is a fixed point");
        // One posture: the same tip pose to rounding.
        for other in [&near, &canonical] {
            let (a, b) = (forward_kinematics(&robot, &q), forward_kinematics(&robot, other));
            assert!((a.tip_position() - b.tip_position()).norm() < 1e-12);
        }
        assert!((wrap.distance_squared(&q, &to) - twin_distance_squared(&robot, &q, &to)).abs() < 1e-9);
        assert!(wrap.distance(&q, &canonical) < 1e-9, "a posture is at distance 0 from itself");
    }
}

#[test]
fn the_selection_with_wrapping_joints_is_the_exact_optimum() {
    let robot = ur5e();
    let wrap = Wrap::of(&robot);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    for case in 0..12 {
        let layers: Vec<Vec<(Vec<f64>, f64)>> = (0..4)
            .map(|_| (0..5).map(|_| (random_configurations(&robot, 1, rng.random())[0].clone(), rng.random_range(0.0..3.0))).collect())
            .collect();
        let start = (case % 2 == 0).then(|| random_configurations(&robot, 1, 77)[0].clone());
        let cost = if case % 3 == 0 { EdgeCost::Authors { lambda: 2.0 } } else { EdgeCost::Paper { lambda: 10.0 } };
        let weight = |qi: &[f64], di: f64, qj: &[f64], dj: f64| {
            let s = twin_distance_squared(&robot, qi, qj);
            match cost {
                EdgeCost::Paper { lambda } => s + 0.5 * lambda * (di + dj),
                EdgeCost::Authors { lambda } => s.sqrt() + lambda * di,
            }
        };
        let mut best = (f64::INFINITY, vec![]);
        for code in 0..5usize.pow(4) {
            let idx: Vec<usize> = (0..4).map(|l| code / 5usize.pow(l) % 5).collect();
            let mut c = start.as_ref().map_or(0.0, |s| weight(s, 0.0, &layers[0][idx[0]].0, layers[0][idx[0]].1));
            for l in 1..4 {
                let (a, b) = (&layers[l - 1][idx[l - 1]], &layers[l][idx[l]]);
                c += weight(&a.0, a.1, &b.0, b.1);
            }
            if c < best.0 {
                best = (c, idx);
            }
        }
        let s = select_wrapped(&layers, start.as_deref(), cost, &wrap);
        assert!((s.cost - best.0).abs() < 1e-9 * best.0.max(1.0), "case {case}: {} vs {}", s.cost, best.0);
        assert_eq!(s.indices, best.1, "case {case}");
    }
}

#[test]
fn a_six_axis_arm_before_a_wall_gets_one_representative_per_posture_and_a_tour_without_turns() {
    let task = scratch(
        "wrap.toml",
        &format!(
            "robot = \"{}\"\nscene = \"{}\"\n[optimize]\nconfigs_per_hole = 12\n[collision]\nignore_pairs = [[\"shoulder_link\", \"floor\"]]\n",
            repo("tests/data/robots/ur5e_bar.urdf").display(),
            repo("tests/data/wall11.json").display()
        ),
    );
    let cell = Cell::load(&task).unwrap();
    let robot = &cell.task.robot;
    let wrap = Wrap::of(robot);
    let request = OptimizeRequest::of_task(&cell.task);
    let library = cell.optimize(&request, None, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(library.holes.len(), 11);
    for h in &library.holes {
        let hole = cell.task.scene.holes.iter().find(|x| x.id == h.id).unwrap();
        let after = &h.solutions[0].after;
        assert!(!after.is_empty(), "{}: {:?}", h.id, h.reason);
        for (k, a) in after.iter().enumerate() {
            assert_eq!(wrap.canonical(a.q.clone()), a.q, "{} #{k}: canonical", h.id);
            assert!(cell.world.is_valid(robot, &a.q), "{} #{k}: within limits and free", h.id);
            let kin = rivet::kinematics::forward_kinematics_from(robot, &a.q, &cell.task.scene.world_from_base);
            let target = hole.position + cell.task.collision.rivet_tail * hole.normal;
            assert!((kin.tip_position() - target).norm() < 1e-4, "{} #{k}: on the hole", h.id);
            for b in &after[..k] {
                assert!(twin_distance_squared(robot, &a.q, &b.q).sqrt() > request_distinct(&cell), "{} #{k}: distinct modulo whole turns", h.id);
            }
        }
    }
    let plan = cell.plan(&library, &PlanRequest::of_task(&cell.task), None, None).unwrap();
    assert!(plan.metrics.valid, "every segment planned and validated");
    for pair in plan.selected.windows(2) {
        for i in (0..6).filter(|&i| wrap.wraps(i)) {
            assert!((pair[1].q[i] - pair[0].q[i]).abs() <= PI + 1e-9, "{} → {}: joint {i} turns {} rad", pair[0].hole, pair[1].hole, pair[1].q[i] - pair[0].q[i]);
        }
    }
    for s in &plan.selected {
        let entry = &library.hole(&s.hole).unwrap().solutions[0].after[s.index].q;
        for i in 0..6 {
            let turns = (s.q[i] - entry[i]) / TURN;
            assert!((turns - turns.round()).abs() < 1e-9 && (wrap.wraps(i) || turns == 0.0), "{} joint {i}: a representative of its library entry", s.hole);
        }
        assert!(robot.within_limits(&s.q));
    }
    // The path between holes moves each wrapping joint the short way: no step of the waypoints
    // turns one by more than π (the elbow's ±π is not a turn: it may flip the long way).
    for w in plan.path.windows(2) {
        assert!((0..6).filter(|&i| wrap.wraps(i)).all(|i| (w[0][i] - w[1][i]).abs() < PI), "a waypoint step of more than π on a wrapping joint");
    }
    // The selection length is the wrapped one: the representatives' plain distances.
    let plain: f64 = plan.selected.windows(2).map(|w| rivet::ik::distance(&w[0].q, &w[1].q)).sum();
    assert!((plan.metrics.selection_length - plain).abs() < 1e-9);
}

fn request_distinct(cell: &Cell) -> f64 {
    cell.task.optimize.distinct
}
