//! Invariants that hold for any input, checked on generated ones (proptest): kinematics against
//! finite differences, the mass matrix symmetric positive definite, selection no worse than any
//! choice, shortcutting never longer, collision queries symmetric.

use std::sync::OnceLock;

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rivet::collision::{validate_motion, CollisionWorld};
use rivet::dynamics::mass_matrix;
use rivet::kinematics::{forward_kinematics, tip_jacobian};
use rivet::plan::{path_length, shortcut};
use rivet::sequence::{select, EdgeCost};
use rivet::task::{default_task, Task};

fn task() -> &'static (Task, CollisionWorld) {
    static TASK: OnceLock<(Task, CollisionWorld)> = OnceLock::new();
    TASK.get_or_init(|| {
        let task = default_task();
        let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
        (task, world)
    })
}

/// Whether the motion `a` → `b` runs along the edge `p` → `q`, in its direction, between its ends.
fn on_edge(a: &[f64], b: &[f64], p: &[f64], q: &[f64]) -> bool {
    let e: Vec<f64> = p.iter().zip(q).map(|(p, q)| q - p).collect();
    let ee: f64 = e.iter().map(|x| x * x).sum();
    let at = |x: &[f64]| -> Option<f64> {
        let s = x.iter().zip(p).zip(&e).map(|((x, p), e)| (x - p) * e).sum::<f64>() / ee;
        let off = x.iter().zip(p).zip(&e).map(|((x, p), e)| (x - p - s * e).powi(2)).sum::<f64>().sqrt();
        (off <= 1e-9 && (-1e-9..=1.0 + 1e-9).contains(&s)).then_some(s)
    };
    ee > 0.0 && matches!((at(a), at(b)), (Some(s), Some(t)) if s <= t)
}

/// A configuration within the Panda's limits, from fractions in [0, 1].
fn configuration() -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(0.0..1.0f64, 7).prop_map(|u| {
        let robot = &task().0.robot;
        robot.joints.iter().zip(u).map(|(j, t)| j.lower + (j.upper - j.lower) * t).collect()
    })
}

/// The rotation vector of `r` (axis × angle), for small angles.
fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    let angle = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
    let axis = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]);
    if angle < 1e-12 { axis / 2.0 } else { axis * (angle / (2.0 * angle.sin())) }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: RngSeed::Fixed(7), ..ProptestConfig::default() })]

    #[test]
    fn the_jacobian_is_the_derivative_of_the_tip_pose(q in configuration()) {
        let robot = &task().0.robot;
        let kin = forward_kinematics(robot, &q);
        let jac = tip_jacobian(&kin);
        let h = 1e-6;
        for i in 0..7 {
            let (mut up, mut down) = (q.clone(), q.clone());
            up[i] += h;
            down[i] -= h;
            let (a, b) = (forward_kinematics(robot, &up).world_from_tip, forward_kinematics(robot, &down).world_from_tip);
            let linear = (a.translation - b.translation) / (2.0 * h);
            let angular = log(&(a.rotation * b.rotation.transpose())) / (2.0 * h);
            for k in 0..3 {
                prop_assert!((jac[(k, i)] - linear[k]).abs() < 1e-7, "∂p/∂q{i}[{k}]: {} vs {}", jac[(k, i)], linear[k]);
                prop_assert!((jac[(k + 3, i)] - angular[k]).abs() < 1e-7, "∂R/∂q{i}[{k}]: {} vs {}", jac[(k + 3, i)], angular[k]);
            }
        }
    }

    #[test]
    fn the_mass_matrix_is_symmetric_positive_definite(q in configuration()) {
        let robot = &task().0.robot;
        let m = mass_matrix(robot, &forward_kinematics(robot, &q));
        let scale = m.amax();
        prop_assert!((&m - m.transpose()).amax() <= 1e-14 * scale);
        let eigen = m.clone().symmetric_eigen();
        prop_assert!(eigen.eigenvalues.min() > 0.0, "eigenvalues {:?}", eigen.eigenvalues);
        prop_assert!(m.cholesky().is_some());
    }

    #[test]
    fn selection_is_never_worse_than_any_choice(
        layers in proptest::collection::vec(proptest::collection::vec((proptest::collection::vec(-3.0..3.0f64, 3), 0.0..5.0f64), 1..6), 1..7),
        picks in proptest::collection::vec(0usize..1000, 7),
        start in proptest::option::of(proptest::collection::vec(-3.0..3.0f64, 3)),
        lambda in 0.0..20.0f64,
        authors in any::<bool>(),
    ) {
        let cost = if authors { EdgeCost::Authors { lambda } } else { EdgeCost::Paper { lambda } };
        let path_cost = |indices: &[usize]| -> f64 {
            let mut total = 0.0;
            let mut previous: Option<(&[f64], f64)> = start.as_deref().map(|s| (s, 0.0));
            for (layer, &i) in layers.iter().zip(indices) {
                let (q, d) = &layer[i];
                if let Some((p, dp)) = previous {
                    total += cost.weight(p, dp, q, *d);
                }
                previous = Some((q, *d));
            }
            total
        };
        let best = select(&layers, start.as_deref(), cost);
        prop_assert!((best.cost - path_cost(&best.indices)).abs() <= 1e-9 * (1.0 + best.cost));
        let any: Vec<usize> = layers.iter().zip(&picks).map(|(l, p)| p % l.len()).collect();
        prop_assert!(best.cost <= path_cost(&any) + 1e-9 * (1.0 + best.cost));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, rng_seed: RngSeed::Fixed(19), ..ProptestConfig::default() })]

    #[test]
    fn shortcutting_never_lengthens_nor_invalidates_a_path(
        offsets in proptest::collection::vec(proptest::collection::vec(-0.25..0.25f64, 7), 2..7),
        seed in any::<u64>(),
    ) {
        let (task, world) = task();
        let robot = &task.robot;
        // Waypoints about Franka's ready pose, clear of the panel.
        let ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
        let path: Vec<Vec<f64>> = offsets.iter().map(|o| ready.iter().zip(o).map(|(a, b)| a + b).collect()).collect();
        // Edges free by the planner's check and by the continuous validation: the discrete check
        // alone lets a graze shallower than half the resolution through, which the validation
        // finds.
        prop_assume!(path.windows(2).all(|w| world.motion_valid(robot, &w[0], &w[1]) && validate_motion(world, robot, &w[0], &w[1]).valid));
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let short = shortcut(robot, world, path.clone(), 30, &mut rng);
        prop_assert!(path_length(&short) <= path_length(&path) + 1e-12);
        prop_assert_eq!(short.first(), path.first());
        prop_assert_eq!(short.last(), path.last());
        // The pieces left of cut edges are not checked again by the shortcut: each lies on an
        // input edge, so the continuous validation finds it free as it found that edge. Every
        // other edge is one the shortcut made, and passes the planner's check.
        for w in short.windows(2) {
            if path.windows(2).any(|e| on_edge(&w[0], &w[1], &e[0], &e[1])) {
                prop_assert!(validate_motion(world, robot, &w[0], &w[1]).valid, "kept piece {:?} → {:?}", w[0], w[1]);
            } else {
                prop_assert!(world.motion_valid(robot, &w[0], &w[1]), "new edge {:?} → {:?}", w[0], w[1]);
            }
        }
    }

    #[test]
    fn collision_queries_are_symmetric(a in configuration(), b in configuration()) {
        let (task, world) = task();
        let robot = &task.robot;
        prop_assert_eq!(world.motion_valid(robot, &a, &b), world.motion_valid(robot, &b, &a));
        prop_assert_eq!(world.motion_steps(robot, &a, &b), world.motion_steps(robot, &b, &a));
        let check = world.check(robot, &a);
        prop_assert_eq!(check.valid(), world.is_valid(robot, &a));
        for [x, y] in &check.collisions {
            prop_assert!(world.pair_checked(x, y) && world.pair_checked(y, x), "{x}–{y} reported but not a checked pair both ways");
        }
    }
}
