//! Collision checking on the default panel: configurations through a shelf or the rib, free
//! configurations against an independent mesh distance, the margin, motions.

use crate::common;

use common::{hole, on_target, random_configurations, world};
use parry3d_f64::math::Vector as Vec3;
use parry3d_f64::shape::TriMesh;
use rivet::collision::{CollisionSettings, CollisionWorld};
use rivet::kinematics::forward_kinematics;
use rivet::mesh::load_mesh;
use rivet::model::Geometry;
use rivet::task::{default_task, Hole, Task};

const READY: [f64; 7] = [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398];


/// A hole-like target whose tip sits at `position` with the tool axis along `axis`.
fn target(position: [f64; 3], axis: [f64; 3]) -> Hole {
    let a = nalgebra::Vector3::from(axis).normalize();
    Hole { id: "target".into(), position: position.into(), normal: -a, group: String::new(), cluster: String::new() }
}

#[test]
fn a_bar_pushed_through_a_shelf_collides_with_that_shelf() {
    let task = default_task();
    let w = world(&task);
    // Tip 5 cm above the upper shelf (z = 0.70, inner edge r = 0.40) at azimuth −20°, the bar
    // pointing straight down through it.
    let (r, az) = (0.5f64, -20f64.to_radians());
    let t = target([r * az.cos(), r * az.sin(), 0.65], [0.0, 0.0, -1.0]);
    let configs = on_target(&task, &t, 60, 31);
    assert!(!configs.is_empty(), "the target is reachable");
    for q in &configs {
        let check = w.check(&task.robot, q);
        assert!(!check.valid());
        assert!(check.collisions.iter().any(|[link, ob]| link == "bucking_bar" && ob.starts_with("shelf1_")), "{:?}", check.collisions);
        assert!(!w.is_valid(&task.robot, q));
        assert!(w.clearance(&task.robot, q).distance < 0.0);
    }
}

#[test]
fn a_bar_pushed_through_the_rib_collides_with_the_rib() {
    let task = default_task();
    let w = world(&task);
    // The rib is the plane y = 0 for x in 0.40 … 0.60: a tip 3 cm on its left with the bar
    // pointing right passes through it.
    let t = target([0.5, -0.03, 0.55], [0.0, -1.0, 0.0]);
    let configs = on_target(&task, &t, 60, 32);
    assert!(!configs.is_empty());
    for q in &configs {
        let check = w.check(&task.robot, q);
        assert!(check.collisions.iter().any(|[link, ob]| link == "bucking_bar" && ob == "rib_az0"), "{:?}", check.collisions);
    }
}

/// The distance between the raw triangle meshes of the robot's links and the structure,
/// computed with parry's exact trimesh queries: the convex hulls must be no farther than the
/// raw meshes, and within the hull error (the Panda's meshes are hulls already).
fn raw_mesh_clearance(task: &Task, q: &[f64]) -> f64 {
    let kin = forward_kinematics(&task.robot, q);
    let mut best = f64::INFINITY;
    for link in task.robot.links.iter().filter(|l| l.body > 0) {
        for s in &link.collision {
            let Geometry::Mesh { filename, source, .. } = &s.geometry else { continue };
            let mesh = load_mesh(source, filename).unwrap();
            let pose = kin.world_from_body[link.body].compose(&link.body_from_link).compose(&s.link_from_shape);
            let vertices: Vec<Vec3> = mesh
                .vertices
                .iter()
                .map(|v| {
                    let p = pose.transform_point(&nalgebra::Vector3::from(*v));
                    Vec3::new(p.x, p.y, p.z)
                })
                .collect();
            let tri = TriMesh::new(vertices, mesh.triangles.clone()).unwrap();
            for o in &task.scene.obstacles {
                if link.name == "panda_link1" && o.name == "floor" {
                    continue;
                }
                let rivet::task::ObstacleShape::Box { size } = o.shape else { continue };
                let cuboid = parry3d_f64::shape::Cuboid::new(Vec3::new(size[0] / 2.0, size[1] / 2.0, size[2] / 2.0));
                let t = o.world_from_obstacle.translation;
                let rotation = rivet::collision::parry_rotation(&o.world_from_obstacle);
                let placed = parry3d_f64::math::Pose::from_parts(Vec3::new(t.x, t.y, t.z), rotation);
                let d = parry3d_f64::query::distance(&parry3d_f64::math::Pose::identity(), &tri, &placed, &cuboid).unwrap().distance;
                best = best.min(d as f64);
            }
        }
    }
    best
}

#[test]
fn free_configurations_have_the_clearance_of_the_raw_meshes() {
    let task = default_task();
    let w = world(&task);
    let mut compared = 0;
    for q in std::iter::once(READY.to_vec()).chain(random_configurations(&task.robot, 120, 33)) {
        if !w.is_valid(&task.robot, &q) {
            continue;
        }
        let c = w.clearance(&task.robot, &q);
        assert!(c.distance > 0.0);
        let [link, other] = c.pair.clone().unwrap();
        if link == "bucking_bar" || !task.scene.obstacles.iter().any(|o| o.name == other) {
            continue; // the bar (a primitive) or a self pair is closest: no raw mesh pair to compare
        }
        let raw = raw_mesh_clearance(&task, &q);
        // The Panda's collision meshes are convex already: hull and raw mesh coincide.
        assert!((c.distance - raw).abs() <= 1e-7, "hull clearance {} vs raw mesh {raw} ({:?})", c.distance, c.pair);
        compared += 1;
    }
    assert!(compared >= 5, "only {compared} configurations compared");
}

#[test]
fn the_margin_inflates_the_check() {
    let mut task = default_task();
    let q = READY.to_vec();
    let c = world(&task).clearance(&task.robot, &q);
    task.collision.margin = c.distance * 0.9;
    assert!(world(&task).is_valid(&task.robot, &q));
    task.collision.margin = c.distance * 1.1;
    let w = world(&task);
    assert!(!w.is_valid(&task.robot, &q));
    assert!(w.check(&task.robot, &q).collisions.contains(&c.pair.unwrap()), "the closest pair is among the collisions");
}

#[test]
fn a_motion_through_the_rib_between_free_ends_is_rejected() {
    let task = default_task();
    let w = world(&task);
    // Holes on either side of the rib in the middle bay: every straight motion between a free
    // configuration at one and a free configuration at the other must cross the rib region.
    let (a, b) = (hole(&task, "R-M01").clone(), hole(&task, "L-M01").clone());
    let free = |h: &Hole, seed| on_target(&task, h, 200, seed).into_iter().filter(|q| w.is_valid(&task.robot, q)).take(3).collect::<Vec<_>>();
    let (qa, qb) = (free(&a, 35), free(&b, 36));
    assert!(!qa.is_empty() && !qb.is_empty());
    let mut rejected = 0;
    for x in &qa {
        for y in &qb {
            let first = w.first_motion_collision(&task.robot, x, y);
            assert_eq!(first.is_none(), w.motion_valid(&task.robot, x, y), "both motion queries agree");
            if let Some(c) = first {
                assert!(c.fraction > 0.0 && c.fraction < 1.0);
                assert!(!c.check.valid());
                rejected += 1;
            }
        }
    }
    assert!(rejected > 0, "no motion across the rib was rejected");
    // A small motion in free space is accepted.
    let mut near = READY.to_vec();
    near[0] += 0.05;
    assert!(w.motion_valid(&task.robot, &READY, &near));
}

/// The planner's check of a motion between valid ends (the steps between only, coarse to fine)
/// against the scan of every step, ends included: the same answer on motions that collide and
/// on motions that do not, whichever step it is told to check first.
#[test]
fn the_steps_between_valid_ends_answer_as_the_scan_of_the_whole_motion() {
    let task = default_task();
    let w = world(&task);
    let robot = &task.robot;
    let (a, b) = (hole(&task, "R-M01").clone(), hole(&task, "L-T03").clone());
    let mut ends: Vec<Vec<f64>> = Vec::new();
    for (h, seed) in [(&a, 51), (&b, 52)] {
        ends.extend(on_target(&task, h, 200, seed).into_iter().filter(|q| w.is_valid(robot, q)).take(4));
    }
    ends.extend(random_configurations(robot, 400, 53).into_iter().filter(|q| w.is_valid(robot, q)).take(8));
    let (mut valid, mut invalid) = (0, 0);
    for (i, x) in ends.iter().enumerate() {
        for y in &ends[i + 1..] {
            let scan = w.first_motion_collision(robot, x, y).is_none();
            assert_eq!(w.steps_valid(robot, x, y), scan);
            // Whatever step is checked first, the same answer, and a step it names invalid is.
            let steps = w.motion_steps(robot, x, y);
            for hint in [None, Some(0.0), Some(0.37), Some(0.5), Some(1.0), Some(f64::NAN)] {
                let found = w.invalid_step(robot, x, y, hint);
                assert_eq!(found.is_none(), scan, "hint {hint:?}");
                if let Some(fraction) = found {
                    let k = (fraction * steps as f64).round();
                    assert!(k >= 1.0 && k < steps as f64 && k / steps as f64 == fraction, "step {k} of {steps}");
                    let q: Vec<f64> = x.iter().zip(y).map(|(a, b)| a + (b - a) * fraction).collect();
                    assert!(!w.is_valid(robot, &q), "hint {hint:?}: the step at {fraction} is valid");
                }
            }
            if scan { valid += 1 } else { invalid += 1 }
        }
    }
    assert!(valid > 0 && invalid > 0, "{valid} valid and {invalid} invalid motions");
}

/// Points of every collision shape of the robot, in its body's frame: a mesh's vertices, a
/// box's corners, the rims of a cylinder's ends, a sphere's or capsule's extreme points.
fn shape_points(task: &Task) -> Vec<(usize, Vec<nalgebra::Vector3<f64>>)> {
    use nalgebra::Vector3;
    task.robot
        .links
        .iter()
        .flat_map(|l| l.collision.iter().map(move |s| (l, s)))
        .map(|(l, s)| {
            let local: Vec<Vector3<f64>> = match &s.geometry {
                Geometry::Mesh { filename, source, scale } => {
                    let mesh = load_mesh(source, filename).unwrap();
                    mesh.vertices.iter().map(|v| Vector3::new(v[0] * scale[0], v[1] * scale[1], v[2] * scale[2])).collect()
                }
                Geometry::Box { size } => (0..8).map(|k| Vector3::new(size[0], size[1], size[2]).component_mul(&Vector3::new([-0.5, 0.5][k & 1], [-0.5, 0.5][(k >> 1) & 1], [-0.5, 0.5][k >> 2]))).collect(),
                Geometry::Cylinder { radius, length } => (0..64)
                    .map(|k| {
                        let a = (k % 32) as f64 / 32.0 * std::f64::consts::TAU;
                        Vector3::new(radius * a.cos(), radius * a.sin(), if k < 32 { -0.5 * length } else { 0.5 * length })
                    })
                    .collect(),
                Geometry::Capsule { radius, length } => {
                    let h = 0.5 * length + radius;
                    vec![Vector3::new(0.0, 0.0, h), Vector3::new(0.0, 0.0, -h), Vector3::new(*radius, 0.0, 0.0), Vector3::new(0.0, *radius, 0.0)]
                }
                Geometry::Sphere { radius } => vec![Vector3::new(*radius, 0.0, 0.0), Vector3::new(-radius, 0.0, 0.0), Vector3::new(0.0, 0.0, *radius)],
            };
            let pose = l.body_from_link.compose(&s.link_from_shape);
            (l.body, local.iter().map(|v| pose.transform_point(v)).collect())
        })
        .collect()
}

/// The steps of a motion bound every point's path, not only its chord: each step is walked in
/// eight sub-steps and the point's path summed. Long motions across the joint space and short
/// ones near the panel (where the bound from the axes' distances is far below the chain's).
#[test]
fn motion_steps_move_no_point_more_than_the_resolution() {
    let task = default_task();
    let w = world(&task);
    let points = shape_points(&task);
    assert!(points.iter().any(|(body, _)| *body == task.robot.dof()), "the bar's points are there");
    let near: Vec<Vec<f64>> = {
        let hole = task.scene.holes[5].contact(task.collision.rivet_tail);
        let settings = rivet::ik::ProjectSettings::default();
        random_configurations(&task.robot, 80, 11).iter().filter_map(|q| rivet::ik::project_to_hole(&task.robot, &task.scene.world_from_base, &hole, q, &settings)).take(6).collect()
    };
    assert!(near.len() >= 4, "configurations at a hole: {}", near.len());
    let mut motions: Vec<(Vec<f64>, Vec<f64>)> = random_configurations(&task.robot, 12, 37).chunks_exact(2).map(|p| (p[0].clone(), p[1].clone())).collect();
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(4);
    for q in &near {
        for scale in [0.02, 0.1, 0.5] {
            let q1: Vec<f64> = q.iter().map(|x| x + scale * rand::Rng::random_range(&mut rng, -1.0..1.0)).collect();
            motions.push((q.clone(), q1));
        }
    }
    let resolution = task.collision.motion_resolution;
    let (mut tighter, mut worst) = (0, 0.0f64);
    for (q0, q1) in &motions {
        let steps = w.motion_steps(&task.robot, q0, q1);
        let at = |t: f64| -> Vec<f64> { q0.iter().zip(q1).map(|(a, b)| a + (b - a) * t).collect() };
        let place = |t: f64| forward_kinematics(&task.robot, &at(t)).world_from_body;
        // The chain's bound: the longest chain from each joint to any shape point.
        let chain = w.motion_steps_by_chain(q0, q1);
        assert!(steps <= chain, "{steps} steps against the chain's {chain}");
        tighter += usize::from((steps as f64) < 0.8 * chain as f64);
        for k in 0..steps {
            let mut path = vec![0.0; points.iter().map(|(_, p)| p.len()).sum()];
            let mut before = place(k as f64 / steps as f64);
            for sub in 1..=8 {
                let after = place((k as f64 + sub as f64 / 8.0) / steps as f64);
                let mut index = 0;
                for (body, vs) in &points {
                    for v in vs {
                        path[index] += (after[*body].transform_point(v) - before[*body].transform_point(v)).norm();
                        index += 1;
                    }
                }
                before = after;
            }
            let longest = path.iter().copied().fold(0.0, f64::max);
            worst = worst.max(longest / resolution);
            assert!(longest <= resolution * (1.0 + 1e-9), "a point moved {longest} m in one step of {steps}");
        }
    }
    assert!(tighter >= motions.len() / 2, "{tighter} of {} motions with fewer steps than 0.8 × the chain's", motions.len());
    assert!(worst > 0.3, "the steps are not needlessly small: the largest path per step is {worst} × the resolution");
}

#[test]
fn pair_queries_are_symmetric_and_follow_the_defaults() {
    let task = default_task();
    let w = world(&task);
    for (a, b) in [("panda_link2", "panda_link7"), ("bucking_bar", "panda_link3"), ("panda_link7", "skin_03"), ("panda_link1", "floor"), ("panda_link3", "panda_link5"), ("panda_link6", "panda_link7"), ("panda_link0", "floor")] {
        assert_eq!(w.pair_checked(a, b), w.pair_checked(b, a), "{a}, {b}");
    }
    assert!(w.pair_checked("panda_link2", "panda_link7"));
    assert!(w.pair_checked("bucking_bar", "panda_link3"));
    assert!(w.pair_checked("panda_link7", "skin_03"));
    assert!(!w.pair_checked("panda_link1", "floor"), "ignored by the default task");
    assert!(!w.pair_checked("panda_link0", "floor"), "the root never meets obstacles");
    assert!(!w.pair_checked("panda_link3", "panda_link5"), "not in the Panda's list");
    assert!(!w.pair_checked("panda_link6", "panda_link7"), "joined by one joint");
    assert!(!w.pair_checked("bucking_bar", "panda_link7"), "one rigid body");
    let mut custom = task.collision.clone();
    custom.ignore_pairs.push(("panda_link7".into(), "skin_03".into()));
    let w2 = CollisionWorld::new(&task.robot, &task.scene, &custom).unwrap();
    assert!(!w2.pair_checked("skin_03", "panda_link7"));
    let _ = CollisionSettings::default();
}

/// The bodies placed in lanes several configurations at a time answer as one configuration after
/// the other: the Panda on its panel and a six-joint arm before a wall; configurations at holes
/// (near the skin, valid and not), uniform in the limits (many colliding), and beyond a limit;
/// every count from one to nine.
#[test]
fn configurations_checked_together_answer_as_one_after_the_other() {
    let ur5e = rivet::task::load_task_file(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ur5e_wall.toml"))).unwrap();
    let (mut valid, mut invalid) = (0, 0);
    for task in [default_task(), ur5e] {
        let w = world(&task);
        let mut qs = random_configurations(&task.robot, 40, 3);
        for (k, h) in task.scene.holes.iter().step_by(7).enumerate() {
            qs.extend(on_target(&task, &h.contact(task.collision.rivet_tail), 12, 40 + k as u64));
        }
        let mut beyond = qs[0].clone();
        beyond[1] = task.robot.joints[1].upper + 0.01;
        qs.push(beyond);
        let one_by_one: Vec<bool> = qs.iter().map(|q| w.is_valid(&task.robot, q)).collect();
        for count in 1..=9 {
            for chunk in qs.chunks(count).zip(one_by_one.chunks(count)) {
                let refs: Vec<&[f64]> = chunk.0.iter().map(Vec::as_slice).collect();
                assert_eq!(w.are_valid(&task.robot, &refs), chunk.1, "{count} at a time");
            }
        }
        valid += one_by_one.iter().filter(|v| **v).count();
        invalid += one_by_one.iter().filter(|v| !**v).count();
    }
    assert!(valid > 30 && invalid > 30, "{valid} valid, {invalid} invalid");
}
