//! Continuous validation of a straight joint-space motion by conservative advancement, the
//! final check of every plan. It shares the robot's shapes (and the hulls' support points) with
//! the planner's check but not its query: exact GJK distances instead of intersection tests at
//! sampled configurations.
//!
//! Along `q(t) = q0 + t (q1 − q0)`, a point of a shape on body `b` moves at most
//! `B_s = Σ_{i<b} r_{i,s} |Δq_i|` per unit of `t`, `r_{i,s}` bounding its distance from joint
//! `i`'s axis over the rest of the motion: the distance at the checked configuration plus what
//! the later joints can add, capped by the chain's lengths (1 for a prismatic joint). A pair at
//! distance `d` (less the margin) cannot touch before `t + d / B` (`B` = the shape's bound
//! against an obstacle, the sum of both against another shape), so the next check is there: no
//! collision can hide between two checks.

use parry3d_f64::query;
use parry3d_f64::shape::SupportMap;

use super::world::{CollisionWorld, ShapePose};
use crate::model::Robot;

/// Certified free when every pair stays this far (m) beyond the margin; closer counts as touching.
pub const CERTIFY_DISTANCE: f64 = 1e-6;
/// Queue entries evaluated per motion after which it is reported as not certified.
const MAX_CHECKS: usize = 200_000;

/// The outcome of validating one motion.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionValidation {
    pub valid: bool,
    /// Configurations whose distances were computed.
    pub checks: usize,
    /// The smallest distance met (m), less the margin.
    pub min_distance: f64,
    /// Where it failed: fraction along the motion and the pair (robot link, obstacle or link).
    pub failure: Option<(f64, [String; 2])>,
}

/// What a queue entry checks: one robot shape against every obstacle it is checked with, or a
/// pair of robot shapes.
#[derive(Clone, Copy)]
enum Item {
    Shape(usize),
    SelfPair(usize, usize),
}

/// An item's next check, ordered by time (earliest first in a max-heap).
struct Due {
    t: f64,
    item: Item,
}

impl PartialEq for Due {
    fn eq(&self, other: &Self) -> bool {
        self.t.total_cmp(&other.t).is_eq()
    }
}
impl Eq for Due {}
impl PartialOrd for Due {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Due {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.t.total_cmp(&self.t)
    }
}

/// m: pairs whose bounding sphere and box are further apart than this count that gap (a lower
/// bound of their distance) without an exact query.
const SPHERE_SHORTCUT: f64 = 0.05;

/// Validates `q0 → q1` continuously (limits at both ends and, the path being straight, between).
///
/// Over the obstacles checked against robot shape `i` (bounding sphere `c`, `r`), the least of
/// each one's distance less `margin`: its box's gap to the sphere when that exceeds
/// [`SPHERE_SHORTCUT`], else the exact distance `exact(o, above)` (which may answer ∞ for an
/// obstacle it shows to lie more than `above` away, the least so far plus `margin`); with the
/// obstacle (the first in
/// order of gap, then index, among those at the least; `usize::MAX` when none is checked).
/// Obstacles come from the tree, nearer first, and those whose box is beyond the least so far
/// are never asked for.
fn nearest_obstacle(world: &CollisionWorld, i: usize, c: &nalgebra::Vector3<f64>, r: f64, margin: f64, exact: &dyn Fn(usize, f64) -> f64) -> (f64, usize) {
    let mut best = (f64::INFINITY, (f64::INFINITY, usize::MAX));
    let mut bound = f64::INFINITY;
    world.checked_within_bound(i, c, r, margin, &mut bound, &mut |o, bound| {
        let gap = world.obstacle_sphere_distance(o, c, r) - margin;
        if gap > best.0 {
            return;
        }
        let d = if gap > SPHERE_SHORTCUT { gap } else { exact(o, best.0 + margin) - margin };
        if d < best.0 || (d == best.0 && (gap, o) < best.1) {
            best = (d, (gap, o));
            *bound = d;
        }
    });
    (best.0, best.1 .1)
}

/// [`nearest_obstacle`] by a scan of every checked obstacle in order of gap: its slow twin.
#[cfg(test)]
fn nearest_obstacle_by_scan(world: &CollisionWorld, i: usize, c: &nalgebra::Vector3<f64>, r: f64, margin: f64, exact: &dyn Fn(usize, f64) -> f64) -> (f64, usize) {
    let mut gaps: Vec<(f64, usize)> = world.checked_obstacles(i).map(|o| (world.obstacle_sphere_distance(o, c, r) - margin, o)).collect();
    gaps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best = (f64::INFINITY, usize::MAX);
    for (gap, o) in gaps {
        if gap >= best.0 {
            break;
        }
        let d = if gap > SPHERE_SHORTCUT { gap } else { exact(o, f64::INFINITY) - margin };
        if d < best.0 {
            best = (d, o);
        }
    }
    best
}

/// Each robot shape (against all its obstacles) and each pair of robot shapes advances on its
/// own: from a check at `t` with smallest distance `d` it is next checked at `t + d / B` (B its
/// speed bound, the sum of both for two shapes), taken from a queue in time order. Obstacles
/// whose box is further than [`SPHERE_SHORTCUT`] from the shape's bounding sphere count by that
/// gap, without an exact query.
pub fn validate_motion(world: &CollisionWorld, robot: &Robot, q0: &[f64], q1: &[f64]) -> MotionValidation {
    validate_motion_with_margin(world, robot, q0, q1, 0.0)
}

/// [`validate_motion`] with every pair required to stay `extra` m beyond the world's margin
/// as well (e.g. the most a curve can leave the straight motion that stands for it).
pub fn validate_motion_with_margin(world: &CollisionWorld, robot: &Robot, q0: &[f64], q1: &[f64], extra: f64) -> MotionValidation {
    let mut out = MotionValidation { valid: true, checks: 0, min_distance: f64::INFINITY, failure: None };
    if !robot.within_limits(q0) || !robot.within_limits(q1) {
        out.valid = false;
        out.failure = Some((if robot.within_limits(q0) { 1.0 } else { 0.0 }, ["joint limits".into(), String::new()]));
        return out;
    }
    let dq: Vec<f64> = q0.iter().zip(q1).map(|(a, b)| (b - a).abs()).collect();
    let prismatic: Vec<bool> = robot.joints.iter().map(|j| j.kind == crate::model::JointKind::Prismatic).collect();
    // tail[s][k] = Σ_{m>k} r̄_{m,s} |Δq_m|: how much the distance of shape s from joint k's
    // axis can change over the whole motion.
    let tail: Vec<Vec<f64>> = world
        .shape_reach()
        .iter()
        .map(|r| (0..dq.len()).map(|k| (k + 1..dq.len()).map(|m| r[m] * dq[m]).sum()).collect())
        .collect();
    let margin = world.margin() + extra;
    let mut queue: std::collections::BinaryHeap<Due> = std::collections::BinaryHeap::new();
    for i in 0..world.shape_reach().len() {
        if world.checked_obstacles(i).next().is_some() {
            queue.push(Due { t: 0.0, item: Item::Shape(i) });
        }
    }
    for (a, b) in world.self_pair_list() {
        queue.push(Due { t: 0.0, item: Item::SelfPair(a, b) });
    }
    // Shape poses at the time last asked for (items due at one time share them).
    #[allow(clippy::type_complexity)]
    let mut at: Option<(f64, (Vec<ShapePose>, Vec<crate::math::Motion>))> = None;
    let mut evaluations = 0usize;
    while let Some(Due { t, item }) = queue.pop() {
        if at.as_ref().is_none_or(|(ta, _)| *ta != t) {
            let q: Vec<f64> = q0.iter().zip(q1).map(|(a, b)| a + (b - a) * t).collect();
            at = Some((t, world.shape_poses(robot, &q)));
            out.checks += 1;
        }
        evaluations += 1;
        let (poses, twists) = &at.as_ref().expect("just set").1;
        // The speed bound of shape i over the rest of the motion, from its distances to the
        // joints' axes now (each can grow by the later joints' motion only).
        let speed_now = |i: usize| -> f64 {
            let (c, r) = (&poses[i].placed.center, poses[i].radius);
            (0..world.shape_body(i).min(dq.len()))
                .map(|k| {
                    let axis_distance = if prismatic[k] { 1.0 } else { (c.cross(&twists[k].angular) - twists[k].linear).norm() + r };
                    dq[k] * (axis_distance + (1.0 - t) * tail[i][k]).min(world.shape_reach()[i][k])
                })
                .sum()
        };
        // Exact distance (GJK); a robot hull answers its support queries by hill climbing
        // over its vertex graph (the same support points as a scan of its vertices).
        let exact = |i: usize, pose: &parry3d_f64::math::Pose, shape: &parry3d_f64::shape::SharedShape, other: Option<&dyn SupportMap>| {
            match (world.shape_support(i), other.or_else(|| shape.as_support_map())) {
                (Some(a), Some(b)) => query::details::distance_support_map_support_map(&poses[i].pose.inv_mul(pose), a, b),
                _ => query::distance(&poses[i].pose, &**world.shape(i), pose, &**shape).map(|d| d.distance).unwrap_or(0.0),
            }
        };
        // (rate, smallest distance less the margin, the other side: obstacle or robot shape)
        let (rate, distance, other) = match item {
            Item::Shape(i) => {
                // An obstacle shown beyond the nearest so far by a face-normal gap is not asked.
                let (d, o) = nearest_obstacle(world, i, &poses[i].placed.center, poses[i].radius, margin, &|o, above| {
                    if world.obstacle_beyond(i, &poses[i].placed, o, above) {
                        return f64::INFINITY;
                    }
                    let (pose_o, shape_o, _) = world.obstacle(o);
                    exact(i, pose_o, shape_o, None)
                });
                (speed_now(i), d, Ok(o))
            }
            Item::SelfPair(i, j) => {
                let gap = (poses[i].placed.center - poses[j].placed.center).norm() - poses[i].radius - poses[j].radius;
                let d = if gap - margin > SPHERE_SHORTCUT { gap } else { exact(i, &poses[j].pose, world.shape(j), world.shape_support(j)) } - margin;
                (speed_now(i) + speed_now(j), d, Err(j))
            }
        };
        out.min_distance = out.min_distance.min(distance);
        if distance < CERTIFY_DISTANCE || evaluations >= MAX_CHECKS {
            let i = match item {
                Item::Shape(i) | Item::SelfPair(i, _) => i,
            };
            let other = match other {
                Ok(o) => world.obstacle(o).2,
                Err(j) => world.shape_link_name(j),
            };
            out.valid = false;
            out.failure = Some((t, [world.shape_link_name(i).to_string(), other.to_string()]));
            return out;
        }
        // Free until `t + distance / rate`: checked again there; when that lies beyond the end,
        // the item is certified to the end (its distance there at least `distance − rate (1 − t)`).
        if t < 1.0 && distance - rate * (1.0 - t) < CERTIFY_DISTANCE {
            queue.push(Due { t: (t + distance / rate).min(1.0), item });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    /// The tree's nearest obstacle equals the scan's, distance to the bit and obstacle, for every
    /// shape on configurations in and out of contact, with and without a margin, in the panel and
    /// in the panel repeated along y (five copies: 5 × its boxes, most far from the robot).
    #[test]
    fn the_trees_nearest_obstacle_is_the_scans() {
        let task = crate::task::default_task();
        let mut long = task.clone();
        for k in 1..5 {
            for o in &task.scene.obstacles {
                let mut copy = o.clone();
                copy.name = format!("{}_{k}", o.name);
                copy.world_from_obstacle.translation.y += 1.2 * k as f64;
                long.scene.obstacles.push(copy);
            }
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut compared, skipped) = (0, std::cell::Cell::new(0));
        for (t, margin) in [(&task, 0.0), (&task, 0.01), (&long, 0.0)] {
            let world = CollisionWorld::new(&t.robot, &t.scene, &t.collision).unwrap();
            for _ in 0..300 {
                let q = crate::ik::random_configuration(&t.robot, &mut rng);
                let (poses, _) = world.shape_poses(&t.robot, &q);
                for i in 0..poses.len() {
                    let exact = |o: usize, _: f64| {
                        let (pose_o, shape_o, _) = world.obstacle(o);
                        query::distance(&poses[i].pose, &**world.shape(i), pose_o, &**shape_o).map(|d| d.distance).unwrap_or(0.0)
                    };
                    // The fast search with the validation's face-normal gaps, the scan without.
                    let pruned = |o: usize, above: f64| {
                        if world.obstacle_beyond(i, &poses[i].placed, o, above) {
                            skipped.set(skipped.get() + 1);
                            return f64::INFINITY;
                        }
                        exact(o, above)
                    };
                    let fast = nearest_obstacle(&world, i, &poses[i].placed.center, poses[i].radius, margin, &pruned);
                    let slow = nearest_obstacle_by_scan(&world, i, &poses[i].placed.center, poses[i].radius, margin, &exact);
                    assert_eq!((fast.0.to_bits(), fast.1), (slow.0.to_bits(), slow.1), "shape {i} at {q:?}");
                    compared += 1;
                }
            }
        }
        assert!(compared > 5000 && skipped.get() > 100, "{compared} compared, {} exact queries skipped", skipped.get());
    }
}
