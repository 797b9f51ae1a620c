//! The collision world: the robot's shapes, the obstacles, the pairs to check, and the queries.

use nalgebra::Vector3;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::math::Pose as ParryPose;
use parry3d_f64::query;
use parry3d_f64::shape::{SharedShape, SupportMap};

use super::geometry::{obstacle_shape, parry_pose, robot_shapes, RobotShape};
use super::bvh::ObstacleTree;
use super::climb::ClimbingHull;
use super::obb::{obb_gap, obb_overlap, Obb};
use super::{CollisionError, CollisionSettings};
use crate::kinematics::lanes::{PlacementLanes, MAX_LANES};
use crate::kinematics::{body_placements_into, forward_kinematics_from};
use crate::math::Pose;
use crate::model::{JointKind, Robot};
use crate::task::{ObstacleShape, Scene};

/// Steps next to each end of a motion checked before the rest (see
/// [`CollisionWorld::steps_valid`]).
const END_STEPS: usize = 2;

/// Joint-space length (rad, or m) of the pieces of a motion at whose ends
/// [`CollisionWorld::shape_sweeps`] measures the shapes' distances from the joints' axes, and
/// the most pieces a motion has (a longer motion's pieces are longer). Each end costs one
/// forward kinematics; on the 50 fixed queries more than four pieces saved fewer checks than
/// their ends cost.
const BOUND_PIECE: f64 = 0.1;
const MAX_BOUND_PIECES: usize = 4;

/// Consecutive steps of a motion that share, per robot shape, one list of the obstacles near
/// (see [`CollisionWorld::steps_valid`]).
const CHUNK_STEPS: usize = 8;

/// Per robot shape, the obstacles (checked pairs only, in the obstacle tree's order) that its
/// bounding sphere can reach at any step of one chunk of a motion.
type Nearby = Vec<Vec<usize>>;

/// A pair of names: `[robot link, obstacle]` or `[link, link]`.
pub type Pair = [String; 2];

#[derive(Clone)]
struct WorldObstacle {
    name: String,
    pose: ParryPose,
    shape: SharedShape,
    aabb: Aabb,
    /// Boxes: themselves, for the separating-axis prefilter.
    obb: Option<Obb>,
}

/// A robot shape placed in the world: its body's pose, bounding-sphere centre and bounding box.
/// The shape's own pose (and `parry3d`'s) is made only for the exact queries (most shapes never
/// reach one).
pub(super) struct Placed {
    pub world_from_body: Pose,
    pub center: Vector3<f64>,
    pub obb: Obb,
}

impl Placed {
    /// `shape` on its body at `world_from_body`.
    fn new(shape: &RobotShape, world_from_body: &Pose) -> Placed {
        Placed {
            world_from_body: *world_from_body,
            center: world_from_body.transform_point(&shape.center),
            obb: Obb { center: world_from_body.transform_point(&shape.box_center), rotation: world_from_body.rotation, half: shape.box_half },
        }
    }
}

/// A robot shape placed in the world for the motion validation: its `parry3d` pose, its
/// bounding sphere's radius, and its placement.
pub(super) struct ShapePose {
    pub pose: ParryPose,
    pub radius: f64,
    pub placed: Placed,
}

/// Room for the placements of one configuration, reused from step to step of a motion.
#[derive(Default)]
struct Scratch {
    bodies: Vec<Pose>,
    placed: Vec<Placed>,
}

impl Placed {
    /// The `parry3d` pose of `shape` (this placement's).
    fn pose(&self, shape: &RobotShape) -> ParryPose {
        parry_pose(&self.world_from_body.compose(&shape.body_from_shape))
    }
}

/// Everything a configuration check needs, built once per robot, scene and settings.
#[derive(Clone)]
pub struct CollisionWorld {
    shapes: Vec<RobotShape>,
    /// Per robot shape, its hull's hill-climbing support map (for the intersection tests).
    climbing: Vec<Option<ClimbingHull>>,
    link_names: Vec<String>,
    obstacles: Vec<WorldObstacle>,
    /// `checked[shape][obstacle]`: whether the pair is checked.
    checked: Vec<Vec<bool>>,
    /// Per robot shape: whether any obstacle is checked against it (the root's are not).
    meets_obstacles: Vec<bool>,
    tree: ObstacleTree,
    /// Pairs of robot shapes checked against each other.
    self_pairs: Vec<(usize, usize)>,
    /// The bodies of several steps of a motion placed at once, for an arm of 6 or 7 joints.
    lanes: Option<PlacementLanes>,
    world_from_base: Pose,
    margin: f64,
    resolution: f64,
    /// `shape_reach[s][i]`: an upper bound, in every configuration, of the distance from joint
    /// `i`'s axis of the points of shape `s` (m per rad; 1 for a prismatic joint; 0 for joints
    /// that do not move it).
    shape_reach: Vec<Vec<f64>>,
}

/// Validity of one configuration, with every colliding pair.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigurationCheck {
    pub within_limits: bool,
    pub collisions: Vec<Pair>,
}

impl ConfigurationCheck {
    pub fn valid(&self) -> bool {
        self.within_limits && self.collisions.is_empty()
    }
}

/// The smallest distance between checked pairs; negative: the deepest penetration.
#[derive(Clone, Debug, PartialEq)]
pub struct Clearance {
    pub distance: f64,
    pub pair: Option<Pair>,
}

/// Where a motion first fails.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionCollision {
    /// In [0, 1] along the straight joint-space segment.
    pub fraction: f64,
    pub q: Vec<f64>,
    pub check: ConfigurationCheck,
}

/// The bound on how far a point moves along `q0 → q1` given per-joint reaches: the sum of each
/// reach times its joint's step.
fn sweep(reach: &[f64], q0: &[f64], q1: &[f64]) -> f64 {
    reach.iter().zip(q0.iter().zip(q1)).map(|(r, (a, b))| r * (b - a).abs()).sum()
}

fn sphere_aabb_distance(c: &Vector3<f64>, r: f64, aabb: &Aabb) -> f64 {
    let mut d2 = 0.0;
    for k in 0..3 {
        let (lo, hi) = (aabb.mins[k], aabb.maxs[k]);
        let e = if c[k] < lo { lo - c[k] } else if c[k] > hi { c[k] - hi } else { 0.0 };
        d2 += e * e;
    }
    d2.sqrt() - r
}

/// Room beyond the margin (m) by which [`hull_clear_of_box_faces`] must find a gap: far above
/// the rounding of its sums and of the climb, far below any clearance that matters.
const FACE_GAP_SLACK: f64 = 1e-9;

/// Whether a hull placed at `world_from_shape` lies more than `margin` from a box, shown by a
/// gap along one of the box's three face normals (each one climb of the hull toward the box).
/// `false` proves nothing: the exact query decides. Cheaper than GJK, and most pairs whose
/// bounding boxes overlap (a link along a panel's skin) are apart along the skin's normal.
fn hull_clear_of_box_faces(world_from_shape: &Pose, hull: &ClimbingHull, obb: &Obb, margin: f64) -> bool {
    hull_box_face_gap(world_from_shape, hull, obb) > margin + FACE_GAP_SLACK
}

/// The widest gap between a hull placed at `world_from_shape` and a box along the box's three
/// face normals (negative when they overlap along all three): a lower bound of their distance,
/// to within the rounding of its sums ([`FACE_GAP_SLACK`] covers it).
fn hull_box_face_gap(world_from_shape: &Pose, hull: &ClimbingHull, obb: &Obb) -> f64 {
    let origin = world_from_shape.translation;
    (0..3)
        .map(|k| {
            let axis = obb.rotation.column(k).into_owned();
            let (center, half) = (obb.center.dot(&axis), obb.half[k]);
            // Toward the box from the shape's origin: the hull's farthest point that way, and the
            // box's nearer face, both measured along that direction.
            let below = origin.dot(&axis) < center;
            let (toward, face) = if below { (axis, center - half) } else { (-axis, -(center + half)) };
            let local = world_from_shape.rotation.transpose() * toward;
            let v = hull.local_support_point(parry3d_f64::math::Vector::new(local.x, local.y, local.z));
            let reach = v.x * local.x + v.y * local.y + v.z * local.z + origin.dot(&toward);
            face - reach
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// A shape's support map: its hill-climbing one when it has one.
fn support<'a>(shape: &'a SharedShape, climbing: Option<&'a ClimbingHull>) -> Option<&'a dyn SupportMap> {
    match climbing {
        Some(c) => Some(c),
        None => shape.as_support_map(),
    }
}

/// Both shapes' support maps when at least one is a hill-climbing hull (else parry's own
/// dispatch of the pair is kept).
fn climbing_pair<'a>(s1: &'a SharedShape, c1: Option<&'a ClimbingHull>, s2: &'a SharedShape, c2: Option<&'a ClimbingHull>) -> Option<(&'a dyn SupportMap, &'a dyn SupportMap)> {
    if c1.is_none() && c2.is_none() {
        return None;
    }
    Some((support(s1, c1)?, support(s2, c2)?))
}

impl CollisionWorld {
    pub fn new(robot: &Robot, scene: &Scene, settings: &CollisionSettings) -> Result<CollisionWorld, CollisionError> {
        let shapes = robot_shapes(robot)?;
        if shapes.iter().all(|s| s.body == 0) && !settings.allow_missing {
            return Err(CollisionError::NoGeometry);
        }
        let link_names: Vec<String> = robot.links.iter().map(|l| l.name.clone()).collect();
        let ignored = |a: &str, b: &str| settings.ignore_pairs.iter().any(|(x, y)| (x == a && y == b) || (x == b && y == a));
        let mut obstacles = Vec::with_capacity(scene.obstacles.len());
        for o in &scene.obstacles {
            let (shape, pose) = obstacle_shape(o)?;
            let pose = parry_pose(&pose);
            let aabb = shape.compute_aabb(&pose);
            let obb = match o.shape {
                ObstacleShape::Box { size } => Some(Obb {
                    center: o.world_from_obstacle.translation,
                    rotation: o.world_from_obstacle.rotation,
                    half: Vector3::from(size) / 2.0,
                }),
                _ => None,
            };
            obstacles.push(WorldObstacle { name: o.name.clone(), pose, shape, aabb, obb });
        }
        // The root never moves and stands on the structure: never checked against it.
        let checked: Vec<Vec<bool>> = shapes
            .iter()
            .map(|s| obstacles.iter().map(|o| s.body != 0 && !ignored(&link_names[s.link], &o.name)).collect())
            .collect();
        let meets_obstacles = checked.iter().map(|row| row.iter().any(|&c| c)).collect();
        let tree = ObstacleTree::new(&obstacles.iter().map(|o| o.aabb).collect::<Vec<_>>());
        let mut self_pairs = Vec::new();
        for a in 0..shapes.len() {
            for b in a + 1..shapes.len() {
                let (sa, sb) = (&shapes[a], &shapes[b]);
                let (na, nb) = (&link_names[sa.link], &link_names[sb.link]);
                let checked = match &robot.disabled_collisions {
                    // Without an SRDF: not one rigid body, nor two joined by one joint.
                    None => sa.body.abs_diff(sb.body) > 1,
                    // With one: every pair on two bodies that the SRDF does not disable.
                    Some(pairs) => sa.body != sb.body && !pairs.iter().any(|(x, y)| (x == na && y == nb) || (x == nb && y == na)),
                };
                if checked && !ignored(na, nb) {
                    self_pairs.push((a, b));
                }
            }
        }
        let shape_reach = shape_reach(robot, &shapes);
        let climbing = shapes.iter().map(|s| s.shape.as_convex_polyhedron().map(ClimbingHull::new)).collect();
        Ok(CollisionWorld {
            shapes,
            climbing,
            link_names,
            obstacles,
            checked,
            meets_obstacles,
            tree,
            self_pairs,
            lanes: PlacementLanes::new(robot),
            world_from_base: scene.world_from_base,
            margin: settings.margin,
            resolution: settings.motion_resolution,
            shape_reach,
        })
    }

    /// World placement of every robot shape.
    fn placements(&self, robot: &Robot, q: &[f64]) -> Vec<Placed> {
        let mut scratch = Scratch::default();
        self.place(robot, q, &mut scratch);
        scratch.placed
    }

    /// World placement of every robot shape into `scratch.placed`, reusing its room.
    fn place(&self, robot: &Robot, q: &[f64], scratch: &mut Scratch) {
        body_placements_into(robot, q, &self.world_from_base, &mut scratch.bodies);
        self.place_shapes(&scratch.bodies, &mut scratch.placed);
    }

    /// Every robot shape placed on its body, the bodies placed (`bodies[0]` the root).
    fn place_shapes(&self, bodies: &[Pose], placed: &mut Vec<Placed>) {
        placed.clear();
        placed.extend(self.shapes.iter().map(|s| Placed::new(s, &bodies[s.body])));
    }

    /// Whether two placed shapes touch (or come within the margin); robot hulls answer GJK's
    /// support queries by hill climbing.
    fn touching(&self, p1: &ParryPose, s1: &SharedShape, c1: Option<&ClimbingHull>, p2: &ParryPose, s2: &SharedShape, c2: Option<&ClimbingHull>) -> bool {
        if let Some((g1, g2)) = climbing_pair(s1, c1, s2, c2) {
            let pos12 = p1.inv_mul(p2);
            return if self.margin == 0.0 {
                query::details::intersection_test_support_map_support_map(&pos12, g1, g2)
            } else {
                query::details::distance_support_map_support_map(&pos12, g1, g2) < self.margin
            };
        }
        if self.margin == 0.0 {
            query::intersection_test(p1, &**s1, p2, &**s2).map(|r| r.intersecting).unwrap_or(true)
        } else {
            query::distance(p1, &**s1, p2, &**s2).map(|d| d.distance < self.margin).unwrap_or(true)
        }
    }

    /// Calls `found` for every colliding (robot shape, obstacle or robot shape) pair until it
    /// returns `false`. A shape meets the obstacles the tree finds near its bounding sphere, or
    /// those of `nearby` that [`ObstacleTree::leaf_near`] keeps: the same ones in the same order
    /// when `nearby` holds them.
    fn for_each_collision(&self, placed: &[Placed], nearby: Option<&Nearby>, found: &mut dyn FnMut(Pair) -> bool) {
        for (i, s) in self.shapes.iter().enumerate() {
            if !self.meets_obstacles[i] {
                continue;
            }
            let p = &placed[i];
            let reach = s.radius + self.margin;
            let mut visit = |o: usize| {
                if !self.checked[i][o] {
                    return true;
                }
                let ob = &self.obstacles[o];
                if ob.obb.as_ref().is_some_and(|obb| !obb_overlap(&p.obb, obb, self.margin)) {
                    return true;
                }
                // The shape's pose, once for the face-normal test and the exact query.
                let world_from_shape = p.world_from_body.compose(&s.body_from_shape);
                if let (Some(obb), Some(hull)) = (&ob.obb, &self.climbing[i])
                    && hull_clear_of_box_faces(&world_from_shape, hull, obb, self.margin)
                {
                    return true;
                }
                // Go on unless a collision was found and `found` asks to stop.
                !self.touching(&parry_pose(&world_from_shape), &s.shape, self.climbing[i].as_ref(), &ob.pose, &ob.shape, None) || found([self.link_names[s.link].clone(), ob.name.clone()])
            };
            let finished = match nearby {
                None => self.tree.near(&p.center, reach, &mut visit),
                Some(lists) => lists[i].iter().all(|&o| !self.tree.leaf_near(o, &p.center, reach) || visit(o)),
            };
            if !finished {
                return;
            }
        }
        for &(a, b) in &self.self_pairs {
            let (sa, sb) = (&self.shapes[a], &self.shapes[b]);
            let (pa, pb) = (&placed[a], &placed[b]);
            let reach = sa.radius + sb.radius + self.margin;
            if (pa.center - pb.center).norm_squared() > reach * reach || !obb_overlap(&pa.obb, &pb.obb, self.margin) {
                continue;
            }
            if self.touching(&pa.pose(sa), &sa.shape, self.climbing[a].as_ref(), &pb.pose(sb), &sb.shape, self.climbing[b].as_ref()) && !found([self.link_names[sa.link].clone(), self.link_names[sb.link].clone()]) {
                return;
            }
        }
    }

    /// Within the limits and free of collision (early exit: the fast query).
    pub fn is_valid(&self, robot: &Robot, q: &[f64]) -> bool {
        if !robot.within_limits(q) {
            return false;
        }
        self.free(&self.placements(robot, q), None)
    }

    /// [`CollisionWorld::is_valid`] of each of `qs`, in order: the bodies placed in lanes as many
    /// at a time as they take, the same placements, so the same answers.
    pub fn are_valid(&self, robot: &Robot, qs: &[&[f64]]) -> Vec<bool> {
        let width = self.lanes.as_ref().map_or(1, PlacementLanes::lanes);
        let mut bodies: [Vec<Pose>; MAX_LANES] = std::array::from_fn(|_| Vec::with_capacity(robot.dof() + 1));
        let mut placed = Vec::with_capacity(self.shapes.len());
        let mut out = Vec::with_capacity(qs.len());
        for chunk in qs.chunks(width) {
            self.place_bodies(robot, chunk, &mut bodies);
            for (q, bodies) in chunk.iter().zip(&bodies) {
                out.push(robot.within_limits(q) && {
                    self.place_shapes(bodies, &mut placed);
                    self.free(&placed, None)
                });
            }
        }
        out
    }

    /// `bodies[l]`: the bodies placed at `qs[l]`, in lanes when there are several (at most
    /// [`PlacementLanes::lanes`]; the placements of `body_placements_into`, to the bit).
    fn place_bodies(&self, robot: &Robot, qs: &[&[f64]], bodies: &mut [Vec<Pose>]) {
        match &self.lanes {
            Some(lanes) if qs.len() > 1 => lanes.place_into(qs, &self.world_from_base, bodies),
            _ => body_placements_into(robot, qs[0], &self.world_from_base, &mut bodies[0]),
        }
    }

    /// Whether no checked pair collides at these placements.
    fn free(&self, placed: &[Placed], nearby: Option<&Nearby>) -> bool {
        let mut free = true;
        self.for_each_collision(placed, nearby, &mut |_| {
            free = false;
            false
        });
        free
    }

    /// Per robot shape, the obstacles within `widen[shape]` more than its reach of its bounding
    /// sphere at these placements.
    fn nearby(&self, placed: &[Placed], widen: &[f64]) -> Nearby {
        (0..self.shapes.len())
            .map(|i| {
                let mut list = Vec::new();
                if self.meets_obstacles[i] {
                    self.tree.near(&placed[i].center, self.shapes[i].radius + self.margin + widen[i], &mut |o| {
                        if self.checked[i][o] {
                            list.push(o);
                        }
                        true
                    });
                }
                list
            })
            .collect()
    }

    /// Limits and every colliding pair (each pair of names once).
    pub fn check(&self, robot: &Robot, q: &[f64]) -> ConfigurationCheck {
        let mut collisions: Vec<Pair> = Vec::new();
        self.for_each_collision(&self.placements(robot, q), None, &mut |pair| {
            if !collisions.contains(&pair) {
                collisions.push(pair);
            }
            true
        });
        ConfigurationCheck { within_limits: robot.within_limits(q), collisions }
    }

    /// The minimum signed distance over every checked pair and the pair it is between.
    ///
    /// Pairs are taken in the order of a lower bound of their distance (bounding spheres
    /// against boxes), and exact queries stop once the bound passes the best distance found.
    pub fn clearance(&self, robot: &Robot, q: &[f64]) -> Clearance {
        let placed = self.placements(robot, q);
        // (lower bound, shape, Some(obstacle) | None with the other shape)
        let mut candidates: Vec<(f64, usize, Result<usize, usize>)> = Vec::new();
        for (i, s) in self.shapes.iter().enumerate() {
            for o in (0..self.obstacles.len()).filter(|&o| self.checked[i][o]) {
                candidates.push((sphere_aabb_distance(&placed[i].center, s.radius, &self.obstacles[o].aabb), i, Ok(o)));
            }
        }
        for &(a, b) in &self.self_pairs {
            let bound = (placed[a].center - placed[b].center).norm() - self.shapes[a].radius - self.shapes[b].radius;
            candidates.push((bound, a, Err(b)));
        }
        // A robot hull answers GJK's support queries by hill climbing (the same support points
        // as a scan of its vertices).
        let signed = |p1: &ParryPose, s1: &SharedShape, c1: Option<&ClimbingHull>, p2: &ParryPose, s2: &SharedShape, c2: Option<&ClimbingHull>| -> f64 {
            let d = match climbing_pair(s1, c1, s2, c2) {
                Some((g1, g2)) => query::details::distance_support_map_support_map(&p1.inv_mul(p2), g1, g2),
                None => query::distance(p1, &**s1, p2, &**s2).map(|d| d.distance).unwrap_or(0.0),
            };
            if d > 0.0 {
                return d;
            }
            match query::contact(p1, &**s1, p2, &**s2, 0.0) {
                Ok(Some(c)) => c.dist.min(0.0),
                _ => 0.0,
            }
        };
        // The exact distance of a pair, or infinity for a pair apart by a gap no smaller than
        // `best` along a face normal of their bounding boxes (or, for a hull and a box, of the
        // box, measured on the hull): such a pair cannot be the nearest (GJK's distance, between
        // points of the two, is never below the gap).
        let exact = |i: usize, other: Result<usize, usize>, best: f64| -> f64 {
            let (s, p) = (&self.shapes[i], &placed[i]);
            match other {
                Ok(o) => {
                    if self.obstacle_beyond(i, p, o, best) {
                        return f64::INFINITY;
                    }
                    signed(&p.pose(s), &s.shape, self.climbing[i].as_ref(), &self.obstacles[o].pose, &self.obstacles[o].shape, None)
                }
                Err(b) => {
                    if obb_gap(&p.obb, &placed[b].obb) - FACE_GAP_SLACK >= best.max(0.0) {
                        return f64::INFINITY;
                    }
                    signed(&p.pose(s), &s.shape, self.climbing[i].as_ref(), &placed[b].pose(&self.shapes[b]), &self.shapes[b].shape, self.climbing[b].as_ref())
                }
            }
        };
        let pair = |i: usize, other: Result<usize, usize>| -> [String; 2] {
            let name = match other {
                Ok(o) => self.obstacles[o].name.clone(),
                Err(b) => self.link_names[self.shapes[b].link].clone(),
            };
            [self.link_names[self.shapes[i].link].clone(), name]
        };
        // Pairs in the order of their bound, each until the bound reaches the best distance: the
        // first (lowest bound, the first such in the list) at once; of the rest only those whose
        // bound is below its distance can follow, so only they are sorted (stably: the order of
        // a sort of the whole list).
        let mut best = Clearance { distance: f64::INFINITY, pair: None };
        let Some(first) = (0..candidates.len()).min_by(|&x, &y| candidates[x].0.total_cmp(&candidates[y].0)) else { return best };
        let (bound, i, other) = candidates.remove(first);
        if !(bound < best.distance) {
            return best;
        }
        let d = exact(i, other, best.distance);
        if d < best.distance {
            best = Clearance { distance: d, pair: Some(pair(i, other)) };
        }
        let cut = best.distance;
        candidates.retain(|c| c.0 < cut);
        candidates.sort_by(|x, y| x.0.total_cmp(&y.0));
        for (bound, i, other) in candidates {
            if bound >= best.distance {
                break;
            }
            let d = exact(i, other, best.distance);
            if d < best.distance {
                best = Clearance { distance: d, pair: Some(pair(i, other)) };
            }
        }
        best
    }

    /// Number of equal steps of the straight segment `q0 → q1` such that no point of the robot
    /// moves more than the motion resolution in one step.
    pub fn motion_steps(&self, robot: &Robot, q0: &[f64], q1: &[f64]) -> usize {
        self.steps_for(&self.shape_sweeps(robot, q0, q1))
    }

    /// The steps of a motion along which the shapes' points move at most `sweeps`.
    fn steps_for(&self, sweeps: &[f64]) -> usize {
        ((sweeps.iter().copied().fold(0.0, f64::max) / self.resolution).ceil() as usize).max(1)
    }

    /// [`CollisionWorld::motion_steps`] from the chains' bounds alone (each joint's longest
    /// chain to any robot shape, whatever the configuration): never fewer.
    pub fn motion_steps_by_chain(&self, q0: &[f64], q1: &[f64]) -> usize {
        let n = q0.len();
        let reach: Vec<f64> = (0..n).map(|i| self.shape_reach.iter().map(|r| r[i]).fold(0.0, f64::max)).collect();
        ((sweep(&reach, q0, q1) / self.resolution).ceil() as usize).max(1)
    }

    /// Per robot shape, an upper bound of how far its points move along the straight segment
    /// `q0 → q1` (m): the sum over joints of the joint's travel times the largest distance of
    /// the shape's points from the joint's axis. The largest over shapes gives the motion's steps.
    ///
    /// The distances are those of the shape's bounding sphere from each axis at the ends of
    /// pieces of the segment ([`BOUND_PIECE`] long, at most [`MAX_BOUND_PIECES`]), widened by
    /// how far the shape can move relative to the axis within the piece (the later joints'
    /// travel times their own bounds, from the last joint back), and never above the chain's
    /// bound (`shape_reach`, which holds in every configuration). A shape whose chain's bound
    /// lies below another shape's bound keeps its chain's. The same both ways: the ends are
    /// taken in one order.
    fn shape_sweeps(&self, robot: &Robot, q0: &[f64], q1: &[f64]) -> Vec<f64> {
        let (a, b) = if q0.iter().zip(q1).map(|(x, y)| x.total_cmp(y)).find(|o| o.is_ne()) == Some(std::cmp::Ordering::Greater) { (q1, q0) } else { (q0, q1) };
        let n = robot.dof();
        let travel: Vec<f64> = a.iter().zip(b).map(|(x, y)| (y - x).abs()).collect();
        let chains: Vec<f64> = self.shape_reach.iter().map(|reach| sweep(reach, a, b)).collect();
        let length = travel.iter().map(|t| t * t).sum::<f64>().sqrt();
        if !length.is_finite() || chains.iter().all(|&c| !(c > 0.0)) {
            return chains;
        }
        let pieces = ((length / BOUND_PIECE).ceil() as usize).clamp(1, MAX_BOUND_PIECES);
        let mut q = Vec::with_capacity(n);
        let ends: Vec<Vec<Pose>> = (0..=pieces)
            .map(|piece| {
                Self::interpolate_into(a, b, piece as f64 / pieces as f64, &mut q);
                let mut bodies = Vec::with_capacity(n + 1);
                body_placements_into(robot, &q, &self.world_from_base, &mut bodies);
                bodies
            })
            .collect();
        // Shapes by their chain's bound, largest first: one whose chain's bound is below the
        // largest bound found cannot raise it.
        let mut order: Vec<usize> = (0..self.shapes.len()).collect();
        order.sort_by(|&x, &y| chains[y].total_cmp(&chains[x]));
        let (mut distances, mut bound) = (vec![0.0; (pieces + 1) * n], vec![0.0; n]);
        let mut sweeps = chains.clone();
        let mut largest: f64 = 0.0;
        for s in order {
            if chains[s] <= largest {
                break;
            }
            let (shape, reach) = (&self.shapes[s], &self.shape_reach[s]);
            // The joints that turn the shape about an axis: their bounds come from distances.
            let turns = |i: usize| reach[i] > 0.0 && robot.joints[i].kind != JointKind::Prismatic;
            // Its bounding sphere's farthest from each such joint's axis at each end.
            for (bodies, out) in ends.iter().zip(distances.chunks_exact_mut(n)) {
                let center = bodies[shape.body].transform_point(&shape.center);
                for (i, joint) in robot.joints.iter().enumerate().filter(|&(i, _)| turns(i)) {
                    let frame = &bodies[i + 1];
                    out[i] = (center - frame.translation).cross(&(frame.rotation * joint.axis)).norm() + shape.radius;
                }
            }
            let mut rate: f64 = 0.0;
            for piece in 0..pieces {
                let (start, end) = (&distances[piece * n..(piece + 1) * n], &distances[(piece + 1) * n..(piece + 2) * n]);
                // From the last joint back: the later joints' travel within the piece times
                // their bounds is how far the shape can move relative to this joint's axis.
                let mut relative = 0.0;
                for i in (0..n).rev() {
                    bound[i] = if turns(i) { reach[i].min(0.5 * (start[i] + end[i] + relative)) } else { reach[i] };
                    relative += bound[i] * travel[i] / pieces as f64;
                }
                rate = rate.max(sweep(&bound, a, b));
            }
            sweeps[s] = rate.min(chains[s]);
            largest = largest.max(sweeps[s]);
        }
        sweeps
    }

    fn interpolate(q0: &[f64], q1: &[f64], t: f64) -> Vec<f64> {
        let mut q = Vec::with_capacity(q0.len());
        Self::interpolate_into(q0, q1, t, &mut q);
        q
    }

    /// [`CollisionWorld::interpolate`] into `q`, reusing its room.
    fn interpolate_into(q0: &[f64], q1: &[f64], t: f64, q: &mut Vec<f64>) {
        q.clear();
        q.extend(q0.iter().zip(q1).map(|(a, b)| a + (b - a) * t));
    }

    /// Whether every configuration of the segment, at the motion resolution, is valid (the end
    /// points included). The ends first, then as [`CollisionWorld::steps_valid`] visits the steps
    /// between, so that a collision is found early.
    pub fn motion_valid(&self, robot: &Robot, q0: &[f64], q1: &[f64]) -> bool {
        self.is_valid(robot, q0) && self.is_valid(robot, q1) && self.steps_valid(robot, q0, q1)
    }

    /// [`CollisionWorld::motion_valid`] of a segment whose end points are known to be valid:
    /// only the configurations strictly between them are checked, coarse to fine.
    ///
    /// The steps come in chunks of [`CHUNK_STEPS`]; the first step checked in a chunk asks the
    /// obstacle tree, once per robot shape, for the obstacles its bounding sphere can reach from
    /// any step of the chunk, and every step of the chunk then meets only those. Between two
    /// steps of a motion a shape's centre moves at most the sum over joints of its reach times
    /// the joint's step, so the list holds all the tree would find at each step, and in its
    /// order: the answers are those of [`CollisionWorld::is_valid`] at each step.
    pub fn steps_valid(&self, robot: &Robot, q0: &[f64], q1: &[f64]) -> bool {
        self.invalid_step(robot, q0, q1, None).is_none()
    }

    /// [`CollisionWorld::steps_valid`], with where it failed: `None` when every step is valid,
    /// else the fraction along `q0 → q1` of the invalid step it found. The step nearest the
    /// fraction `hint` is checked first (the rest in the usual order): the answer is the same
    /// whatever the hint, as every step must be valid, but a hint where a neighbouring motion
    /// failed often finds this one's collision at once.
    pub fn invalid_step(&self, robot: &Robot, q0: &[f64], q1: &[f64], hint: Option<f64>) -> Option<f64> {
        let sweeps = self.shape_sweeps(robot, q0, q1);
        let steps = self.steps_for(&sweeps);
        let mut visited = vec![false; steps + 1];
        visited[0] = true;
        visited[steps] = true;
        let widen = Self::chunk_widening(&sweeps, steps);
        let mut nearby: Vec<Option<Nearby>> = vec![None; steps / CHUNK_STEPS + 1];
        // First the steps next to each end: a motion out of contact (the bar at a hole, a few
        // millimetres off the skin) that turns into the structure collides there. Then van der
        // Corput order over the rest of 1 … steps−1. Each step once.
        let hinted = hint.filter(|h| h.is_finite() && steps > 1).map(|h| ((h * steps as f64).round() as usize).clamp(1, steps - 1));
        let ends = hinted.into_iter().chain((1..=END_STEPS.min(steps - 1)).flat_map(|k| [k, steps - k]));
        let strides = std::iter::successors(Some(steps.next_power_of_two()), |&s| (s > 1).then_some(s / 2));
        let mut order = ends.chain(strides.flat_map(|stride| (stride..steps).step_by(stride))).filter(|&k| !std::mem::replace(&mut visited[k], true));
        // The steps are taken in that order, as many at a time as the lanes place together, and
        // checked one by one: the first that collides ends the motion.
        let width = self.lanes.as_ref().map_or(1, PlacementLanes::lanes);
        let mut qs: [Vec<f64>; MAX_LANES] = std::array::from_fn(|_| Vec::with_capacity(q0.len()));
        let mut bodies: [Vec<Pose>; MAX_LANES] = std::array::from_fn(|_| Vec::with_capacity(q0.len() + 1));
        let mut placed = Vec::with_capacity(self.shapes.len());
        let mut ks = [0; MAX_LANES];
        loop {
            let mut count = 0;
            while count < width
                && let Some(k) = order.next()
            {
                ks[count] = k;
                Self::interpolate_into(q0, q1, k as f64 / steps as f64, &mut qs[count]);
                count += 1;
            }
            if count == 0 {
                return None;
            }
            let refs: [&[f64]; MAX_LANES] = std::array::from_fn(|c| qs[c].as_slice());
            self.place_bodies(robot, &refs[..count], &mut bodies);
            for c in 0..count {
                let fraction = ks[c] as f64 / steps as f64;
                if !robot.within_limits(&qs[c]) {
                    return Some(fraction);
                }
                self.place_shapes(&bodies[c], &mut placed);
                let chunk = nearby[ks[c] / CHUNK_STEPS].get_or_insert_with(|| self.nearby(&placed, &widen));
                if !self.free(&placed, Some(chunk)) {
                    return Some(fraction);
                }
            }
        }
    }

    /// Per robot shape, how far its bounding sphere's centre can be from where it is at another
    /// step of the same chunk of a motion in `steps` steps along which its points move at most
    /// `sweeps[shape]` ([`CollisionWorld::shape_sweeps`]), with room for rounding.
    fn chunk_widening(sweeps: &[f64], steps: usize) -> Vec<f64> {
        sweeps.iter().map(|sweep| (CHUNK_STEPS - 1) as f64 * (sweep / steps as f64) * (1.0 + 1e-9) + 1e-9).collect()
    }

    /// The first configuration along the segment (end points included) that is invalid.
    pub fn first_motion_collision(&self, robot: &Robot, q0: &[f64], q1: &[f64]) -> Option<MotionCollision> {
        let steps = self.motion_steps(robot, q0, q1);
        (0..=steps).find_map(|k| {
            let fraction = k as f64 / steps as f64;
            let q = Self::interpolate(q0, q1, fraction);
            if self.is_valid(robot, &q) {
                return None;
            }
            let check = self.check(robot, &q);
            Some(MotionCollision { fraction, q, check })
        })
    }

    /// The same world with motions checked at another resolution (m).
    pub fn with_resolution(&self, resolution: f64) -> CollisionWorld {
        CollisionWorld { resolution, ..self.clone() }
    }

    /// m: the largest motion of any robot point between two checks of a motion.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Per robot shape and joint, the bound on the distance of its points from the joint's axis.
    pub(crate) fn shape_reach(&self) -> &[Vec<f64>] {
        &self.shape_reach
    }

    pub(super) fn margin(&self) -> f64 {
        self.margin
    }

    /// Every robot shape's world pose, bounding-sphere centre (world) and radius at `q`, and the
    /// joints' unit twists there.
    pub(super) fn shape_poses(&self, robot: &Robot, q: &[f64]) -> (Vec<ShapePose>, Vec<crate::math::Motion>) {
        let kin = forward_kinematics_from(robot, q, &self.world_from_base);
        let poses = self
            .shapes
            .iter()
            .map(|s| {
                let world_from_body = &kin.world_from_body[s.body];
                ShapePose { pose: parry_pose(&world_from_body.compose(&s.body_from_shape)), radius: s.radius, placed: Placed::new(s, world_from_body) }
            })
            .collect();
        (poses, kin.joint_motion)
    }

    /// Whether robot shape `i`, placed at `placed`, is shown to lie more than `threshold`
    /// (negative counts as 0) from obstacle `o`, a box: by a gap along a face normal of the
    /// shape's bounding box or of the obstacle, or, for a hull, along the obstacle's normals
    /// measured on the hull (less [`FACE_GAP_SLACK`] for rounding). GJK's distance, between
    /// points of the two shapes, is never below such a gap. `false` proves nothing.
    pub(super) fn obstacle_beyond(&self, i: usize, placed: &Placed, o: usize, threshold: f64) -> bool {
        let Some(obb) = &self.obstacles[o].obb else { return false };
        let beyond = |gap: f64| gap - FACE_GAP_SLACK >= threshold.max(0.0);
        beyond(obb_gap(&placed.obb, obb))
            || self.climbing[i].as_ref().is_some_and(|hull| beyond(hull_box_face_gap(&placed.world_from_body.compose(&self.shapes[i].body_from_shape), hull, obb)))
    }

    /// The body robot shape `i` is on.
    pub(super) fn shape_body(&self, i: usize) -> usize {
        self.shapes[i].body
    }

    pub(super) fn checked_obstacles(&self, shape: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.obstacles.len()).filter(move |&o| self.checked[shape][o])
    }

    /// [`ObstacleTree::within_bound`] over the obstacles checked against robot shape `shape`.
    pub(super) fn checked_within_bound(&self, shape: usize, c: &Vector3<f64>, r: f64, margin: f64, bound: &mut f64, visit: &mut dyn FnMut(usize, &mut f64)) {
        let checked = &self.checked[shape];
        self.tree.within_bound(c, r, margin, bound, &mut |o, bound| {
            if checked[o] {
                visit(o, bound);
            }
        });
    }

    /// A lower bound of the distance from a sphere to obstacle `o` (its bounding box).
    pub(super) fn obstacle_sphere_distance(&self, o: usize, center: &Vector3<f64>, radius: f64) -> f64 {
        sphere_aabb_distance(center, radius, &self.obstacles[o].aabb)
    }

    pub(super) fn self_pair_list(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.self_pairs.iter().copied()
    }

    pub(super) fn shape(&self, i: usize) -> &SharedShape {
        &self.shapes[i].shape
    }

    /// Robot shape `i`'s support map (its hull's hill-climbing one when it is a hull).
    pub(super) fn shape_support(&self, i: usize) -> Option<&dyn SupportMap> {
        support(&self.shapes[i].shape, self.climbing[i].as_ref())
    }

    pub(super) fn shape_link_name(&self, i: usize) -> &str {
        &self.link_names[self.shapes[i].link]
    }

    pub(super) fn obstacle(&self, o: usize) -> (&ParryPose, &SharedShape, &str) {
        let ob = &self.obstacles[o];
        (&ob.pose, &ob.shape, &ob.name)
    }

    /// Where the robot's root sits in the world.
    /// The same robot and structure with the robot's base placed at `world_from_base` (a
    /// station of the cell): shares the robot's shapes, copies the rest.
    pub fn placed_at(&self, world_from_base: Pose) -> CollisionWorld {
        CollisionWorld { world_from_base, ..self.clone() }
    }

    pub fn world_from_base(&self) -> &Pose {
        &self.world_from_base
    }

    /// Names of the robot links that carry collision geometry.
    pub fn links_with_geometry(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self.shapes.iter().map(|s| self.link_names[s.link].as_str()).collect();
        names.dedup();
        names
    }

    /// Whether a pair of names is ever checked (in either order).
    pub fn pair_checked(&self, a: &str, b: &str) -> bool {
        let shape_links = |n: &str| self.shapes.iter().enumerate().filter(|(_, s)| self.link_names[s.link] == n).map(|(i, _)| i).collect::<Vec<_>>();
        let obstacle = |n: &str| self.obstacles.iter().position(|o| o.name == n);
        let robot_obstacle = |link: &str, ob: &str| {
            obstacle(ob).is_some_and(|o| shape_links(link).iter().any(|&i| self.checked[i][o]))
        };
        let robot_robot = |x: &str, y: &str| {
            let (xs, ys) = (shape_links(x), shape_links(y));
            self.self_pairs.iter().any(|&(i, j)| (xs.contains(&i) && ys.contains(&j)) || (xs.contains(&j) && ys.contains(&i)))
        };
        robot_obstacle(a, b) || robot_obstacle(b, a) || robot_robot(a, b)
    }
}

/// Per robot shape and joint, a bound on how far any of the shape's points is from the joint's
/// axis (revolute; 1 for prismatic, 0 for a joint that does not move it): the distances along
/// the chain from the joint to the shape's body, plus its bounding sphere.
fn shape_reach(robot: &Robot, shapes: &[RobotShape]) -> Vec<Vec<f64>> {
    let n = robot.dof();
    // hop[k]: the largest distance from body k's origin to body k+1's origin.
    let hop: Vec<f64> = robot
        .joints
        .iter()
        .map(|j| j.parent_from_joint.translation.norm() + if j.kind == JointKind::Prismatic { j.lower.abs().max(j.upper.abs()) } else { 0.0 })
        .collect();
    shapes
        .iter()
        .map(|s| {
            (0..n)
                .map(|i| {
                    if s.body <= i {
                        0.0
                    } else if robot.joints[i].kind == JointKind::Prismatic {
                        1.0
                    } else {
                        // Joint i's origin is body i+1's origin (plus nothing: revolute).
                        hop[i + 1..s.body].iter().sum::<f64>() + s.center.norm() + s.radius
                    }
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A world placed at another base answers as one built from a scene with its base there.
    #[test]
    fn a_placed_world_is_the_world_built_at_that_base() {
        let task = crate::task::default_task();
        let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
        let base = Pose::new(crate::math::rotation_from_rpy([0.0, 0.0, 0.3]), Vector3::new(0.05, -0.2, 0.0));
        let mut scene = task.scene.clone();
        scene.world_from_base = base;
        let built = CollisionWorld::new(&task.robot, &scene, &task.collision).unwrap();
        let placed = world.placed_at(base);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut differ = 0;
        for _ in 0..400 {
            let q = crate::ik::random_configuration(&task.robot, &mut rng);
            assert_eq!(placed.check(&task.robot, &q), built.check(&task.robot, &q));
            assert_eq!(placed.clearance(&task.robot, &q), built.clearance(&task.robot, &q));
            differ += usize::from(placed.check(&task.robot, &q) != world.check(&task.robot, &q));
        }
        assert!(differ > 0, "the base moved nothing");
    }

    /// Every checked pair's exact signed distance, the least of them: no bound, no order.
    fn brute_force(world: &CollisionWorld, robot: &Robot, q: &[f64]) -> f64 {
        let placed = world.placements(robot, q);
        let signed = |p1: &ParryPose, s1: &SharedShape, p2: &ParryPose, s2: &SharedShape| -> f64 {
            match query::distance(p1, &**s1, p2, &**s2).map(|d| d.distance) {
                Ok(d) if d > 0.0 => d,
                _ => match query::contact(p1, &**s1, p2, &**s2, 0.0) {
                    Ok(Some(c)) => c.dist.min(0.0),
                    _ => 0.0,
                },
            }
        };
        let mut best = f64::INFINITY;
        for (i, s) in world.shapes.iter().enumerate() {
            for (_, ob) in world.obstacles.iter().enumerate().filter(|&(o, _)| world.checked[i][o]) {
                best = best.min(signed(&placed[i].pose(s), &s.shape, &ob.pose, &ob.shape));
            }
        }
        for &(a, b) in &world.self_pairs {
            best = best.min(signed(&placed[a].pose(&world.shapes[a]), &world.shapes[a].shape, &placed[b].pose(&world.shapes[b]), &world.shapes[b].shape));
        }
        best
    }

    /// At every step of a chunk, the obstacles a shape meets from the chunk's list (built at any
    /// step of the chunk) are those the tree finds at that step, in the same order.
    /// The face-normal test claims a hull clear of a box only where parry's exact query (on the
    /// hull itself, not the climbing support) finds them apart by more than the margin; and it
    /// claims so often, near thin plates as near thick boxes.
    #[test]
    fn the_face_normal_test_claims_clear_only_what_the_exact_query_finds_clear() {
        let robot = crate::model::panda("bar_tip").unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (mut claimed, mut apart, mut touching) = (0, 0, 0);
        for shape in crate::collision::robot_shapes(&robot).unwrap() {
            let Some(polyhedron) = shape.shape.as_convex_polyhedron() else { continue };
            let hull = ClimbingHull::new(polyhedron);
            for trial in 0..3000 {
                let margin = if trial % 2 == 0 { 0.0 } else { 0.003 };
                let half: Vector3<f64> = Vector3::new(rng.random_range(0.001..0.3), rng.random_range(0.01..0.3), if trial % 3 == 0 { 0.002 } else { rng.random_range(0.01..0.2) });
                let rpy = |rng: &mut rand_chacha::ChaCha8Rng| -> [f64; 3] { [rng.random_range(-3.2..3.2), rng.random_range(-1.6..1.6), rng.random_range(-3.2..3.2)] };
                let box_pose = Pose::new(crate::math::rotation_from_rpy(rpy(&mut rng)), Vector3::new(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1)));
                let spread = shape.radius + half.norm();
                let shape_pose = Pose::new(crate::math::rotation_from_rpy(rpy(&mut rng)), Vector3::new(rng.random_range(-spread..spread), rng.random_range(-spread..spread), rng.random_range(-spread..spread)));
                let world_from_shape = shape_pose.compose(&shape.body_from_shape);
                let obb = Obb { center: box_pose.translation, rotation: box_pose.rotation, half };
                let cuboid = parry3d_f64::shape::Cuboid::new(parry3d_f64::math::Vector::new(half.x, half.y, half.z));
                let distance = query::distance(&parry_pose(&world_from_shape), polyhedron, &parry_pose(&box_pose), &cuboid).unwrap().distance;
                let intersecting = query::intersection_test(&parry_pose(&world_from_shape), polyhedron, &parry_pose(&box_pose), &cuboid).unwrap().intersecting;
                let clear = !intersecting && distance > margin;
                if hull_clear_of_box_faces(&world_from_shape, &hull, &obb, margin) {
                    claimed += 1;
                    assert!(clear, "claimed clear at distance {distance} (margin {margin}, intersecting {intersecting})");
                } else if clear {
                    apart += 1;
                } else {
                    touching += 1;
                }
            }
        }
        assert!(claimed > 3000 && apart > 0 && touching > 1000, "claimed {claimed}, apart unclaimed {apart}, touching {touching}");
    }

    #[test]
    fn a_chunks_obstacle_lists_give_each_step_the_trees_obstacles_in_its_order() {
        let task = crate::task::default_task();
        let (robot, world) = (&task.robot, CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut met, mut widened) = (0usize, 0usize);
        for motion in 0..24 {
            let q0 = crate::ik::random_configuration(robot, &mut rng);
            // Long motions and short ones (a few chunks).
            let scale = if motion % 2 == 0 { 1.0 } else { 0.05 };
            let q1: Vec<f64> = q0.iter().map(|a| a + scale * rng.random_range(-1.0..1.0)).collect();
            let sweeps = world.shape_sweeps(robot, &q0, &q1);
            let steps = world.steps_for(&sweeps);
            assert_eq!(steps, world.motion_steps(robot, &q0, &q1));
            let widen = CollisionWorld::chunk_widening(&sweeps, steps);
            let at = |k: usize| world.placements(robot, &CollisionWorld::interpolate(&q0, &q1, k as f64 / steps as f64));
            for chunk in 0..=steps / CHUNK_STEPS {
                let ks: Vec<usize> = (chunk * CHUNK_STEPS..((chunk + 1) * CHUNK_STEPS).min(steps + 1)).collect();
                for &anchor in ks.iter().step_by(3) {
                    let lists = world.nearby(&at(anchor), &widen);
                    for &k in &ks {
                        let placed = at(k);
                        for (i, s) in world.shapes.iter().enumerate() {
                            let reach = s.radius + world.margin;
                            let mut from_tree = Vec::new();
                            world.tree.near(&placed[i].center, reach, &mut |o| {
                                if world.checked[i][o] {
                                    from_tree.push(o);
                                }
                                true
                            });
                            let from_list: Vec<usize> = lists[i].iter().copied().filter(|&o| world.tree.leaf_near(o, &placed[i].center, reach)).collect();
                            assert_eq!(from_list, from_tree, "motion {motion}, step {k} of {steps}, list from step {anchor}, shape {i}");
                            met += from_tree.len();
                            widened += lists[i].len() - from_list.len();
                        }
                    }
                }
            }
        }
        assert!(met > 0 && widened > 0, "{met} obstacles met, {widened} in the lists beyond them: both must occur");
    }

    #[test]
    fn the_clearance_is_the_least_distance_over_every_checked_pair() {
        let task = crate::task::default_task();
        let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut colliding = 0;
        for _ in 0..200 {
            let q: Vec<f64> = task.robot.joints.iter().map(|j| rng.random_range(j.lower..=j.upper)).collect();
            let c = world.clearance(&task.robot, &q);
            assert_eq!(c.distance, brute_force(&world, &task.robot, &q), "at {q:?}");
            colliding += usize::from(c.distance <= 0.0);
        }
        assert!(colliding > 0 && colliding < 200, "{colliding} of 200 in contact: both cases must be met");
    }
}
