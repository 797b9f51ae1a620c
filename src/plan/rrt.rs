//! RRT-Connect (Kuffner and LaValle, 2000) in joint space, the smaller tree extended toward each
//! random sample and the other connecting to it, with every edge checked by the
//! collision world's motion check, and shortcut smoothing that never lengthens a path.

use std::time::Instant;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::retreat::{retreat, RetreatSettings};
use crate::collision::CollisionWorld;
use crate::ik::random_configuration;
use crate::model::Robot;

/// RRT-Connect and shortcut settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerSettings {
    /// Longest tree edge, rad (joint-space Euclidean). Default 0.5.
    pub step: f64,
    /// Tree-growth iterations per segment: the deterministic budget. Default 20 000.
    pub iterations: usize,
    /// s per segment: the safety net (a segment cut by it fails). Default 5.
    pub time_budget: f64,
    /// Random shortcut attempts per path. Default 100.
    pub shortcut_rounds: usize,
    /// Configurations to route through when the direct search fails (e.g. a retracted posture
    /// clear of the structure): the segment is then planned as two, through the first hub that
    /// works. Default none.
    pub hubs: Vec<Vec<f64>>,
}

impl Default for PlannerSettings {
    fn default() -> Self {
        PlannerSettings { step: 0.5, iterations: 20_000, time_budget: 5.0, shortcut_rounds: 100, hubs: Vec::new() }
    }
}

/// Why a segment has no path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FailureKind {
    /// The configuration it starts from is in collision or outside the limits.
    StartInvalid,
    /// The configuration it goes to is in collision or outside the limits.
    GoalInvalid,
    /// The tool cannot back out of the hole it starts in along the hole's axis.
    NoRetreat,
    /// The iteration budget was spent without joining the trees.
    NoPath,
    /// The time budget (the safety net) cut the search: the plan depends on machine load.
    TimeBudget,
    /// Not planned: the run was stopped (Ctrl-C) before this segment began.
    Interrupted,
}

impl FailureKind {
    pub fn name(self) -> &'static str {
        match self {
            FailureKind::StartInvalid => "start-invalid",
            FailureKind::GoalInvalid => "goal-invalid",
            FailureKind::NoRetreat => "no-retreat",
            FailureKind::NoPath => "no-path",
            FailureKind::TimeBudget => "time-budget",
            FailureKind::Interrupted => "interrupted",
        }
    }
}

/// A segment's failure: its kind and what happened, in words.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentFailure {
    pub kind: FailureKind,
    pub message: String,
}

impl std::fmt::Display for SegmentFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.message, self.kind.name())
    }
}

/// The result of planning one segment.
#[derive(Clone, Debug, PartialEq)]
pub enum SegmentOutcome {
    Solved { path: Vec<Vec<f64>>, planning_s: f64, shortcut_s: f64 },
    Failed { failure: SegmentFailure, planning_s: f64 },
}

pub fn path_length(path: &[Vec<f64>]) -> f64 {
    // From +0: an empty sum of f64 is −0.
    path.windows(2).map(|w| crate::ik::distance(&w[0], &w[1])).fold(0.0, |a, b| a + b)
}

struct Tree {
    nodes: Vec<Vec<f64>>,
    parent: Vec<usize>,
}

impl Tree {
    fn nearest(&self, q: &[f64]) -> usize {
        let d = |a: &[f64]| a.iter().zip(q).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
        (0..self.nodes.len()).min_by(|&a, &b| d(&self.nodes[a]).total_cmp(&d(&self.nodes[b]))).unwrap()
    }

    fn path_to_root(&self, mut i: usize) -> Vec<Vec<f64>> {
        let mut out = vec![self.nodes[i].clone()];
        while i != 0 {
            i = self.parent[i];
            out.push(self.nodes[i].clone());
        }
        out
    }
}

enum Extend {
    Reached(usize),
    Advanced(usize),
    Trapped,
}

fn steer(from: &[f64], to: &[f64], step: f64) -> (Vec<f64>, bool) {
    let d = crate::ik::distance(from, to);
    if d <= step {
        return (to.to_vec(), true);
    }
    (from.iter().zip(to).map(|(a, b)| a + (b - a) * (step / d)).collect(), false)
}

fn extend(tree: &mut Tree, target: &[f64], robot: &Robot, world: &CollisionWorld, step: f64) -> Extend {
    let near = tree.nearest(target);
    let (q, reached) = steer(&tree.nodes[near], target, step);
    // Every node of a tree is valid.
    if !world.is_valid(robot, &q) || !world.steps_valid(robot, &tree.nodes[near], &q) {
        return Extend::Trapped;
    }
    tree.nodes.push(q);
    tree.parent.push(near);
    let i = tree.nodes.len() - 1;
    if reached { Extend::Reached(i) } else { Extend::Advanced(i) }
}

/// Plans from `q0` to `q1` and shortcuts the result. In turn, each only when the one before
/// failed: the straight motion; the tool backed out of both holes along its axis and the
/// retreated ends joined straight; the retreated ends joined by a short search (a twentieth of
/// the iterations); a short direct search; the retreated ends joined through each hub, first
/// with a twentieth of the iterations per search, then with a quarter (and the retreated ends
/// directly with a quarter); the full budget direct.
pub fn plan_segment(robot: &Robot, world: &CollisionWorld, q0: &[f64], q1: &[f64], settings: &PlannerSettings, rng: &mut ChaCha8Rng) -> SegmentOutcome {
    let started = Instant::now();
    for (q, which, kind) in [(q0, "start", FailureKind::StartInvalid), (q1, "goal", FailureKind::GoalInvalid)] {
        if !world.is_valid(robot, q) {
            let failure = SegmentFailure { kind, message: format!("the {which} configuration is in collision or outside the limits") };
            return SegmentOutcome::Failed { failure, planning_s: 0.0 };
        }
    }
    // From here on every end of a motion checked is valid (the start, the goal, the retreats'
    // points, the hubs kept, the trees' nodes, the path's waypoints): only the steps between
    // are checked.
    let search = Search { robot, world, step: settings.step, started, budget: settings.time_budget };
    let finish = |path: Vec<Vec<f64>>, rng: &mut ChaCha8Rng| {
        let planning_s = started.elapsed().as_secs_f64();
        let shortcut_started = Instant::now();
        let path = shortcut(robot, world, path, settings.shortcut_rounds, rng);
        SegmentOutcome::Solved { path, planning_s, shortcut_s: shortcut_started.elapsed().as_secs_f64() }
    };
    let (short, quarter) = ((settings.iterations / 20).max(1), (settings.iterations / 4).max(1));
    if world.steps_valid(robot, q0, q1) {
        return finish(vec![q0.to_vec(), q1.to_vec()], rng);
    }
    let out0 = retreat(robot, world, q0, &RetreatSettings::default());
    let out1 = retreat(robot, world, q1, &RetreatSettings::default());
    let (end0, end1) = (out0.last().map(Vec::as_slice).unwrap_or(q0), out1.last().map(Vec::as_slice).unwrap_or(q1));
    // q0, out of the first hole, `middle` (end0 to end1, both included), into the second, q1.
    let through = |middle: Vec<Vec<f64>>| -> Vec<Vec<f64>> {
        let mut path = vec![q0.to_vec()];
        path.extend(out0.iter().cloned());
        path.extend(middle.into_iter().skip(1));
        path.pop();
        path.extend(out1.iter().rev().cloned());
        path.push(q1.to_vec());
        path
    };
    let retreated = !out0.is_empty() || !out1.is_empty();
    if retreated && world.steps_valid(robot, end0, end1) {
        return finish(through(vec![end0.to_vec(), end1.to_vec()]), rng);
    }
    if retreated && let Ok(middle) = search.connect(end0, end1, short, rng) {
        return finish(through(middle), rng);
    }
    if let Ok(path) = search.connect(q0, q1, short, rng) {
        return finish(path, rng);
    }
    // The retreated ends were joined with the short budget above; with a quarter, once more.
    for (budget, retreated_search) in [(short, false), (quarter, retreated)] {
        if retreated_search && let Ok(middle) = search.connect(end0, end1, budget, rng) {
            return finish(through(middle), rng);
        }
        for hub in settings.hubs.iter().filter(|h| world.is_valid(robot, h)) {
            let Ok(mut middle) = search.connect(end0, hub, budget, rng) else { continue };
            if let Ok(rest) = search.connect(hub, end1, budget, rng) {
                middle.extend(rest.into_iter().skip(1));
                return finish(through(middle), rng);
            }
        }
    }
    match search.connect(q0, q1, settings.iterations, rng) {
        Ok(path) => finish(path, rng),
        Err(failure) => SegmentOutcome::Failed { failure, planning_s: started.elapsed().as_secs_f64() },
    }
}

/// One segment's searches, sharing its time budget.
struct Search<'a> {
    robot: &'a Robot,
    world: &'a CollisionWorld,
    step: f64,
    started: Instant,
    budget: f64,
}

impl Search<'_> {
    /// The straight motion if valid, else RRT-Connect for at most `iterations`.
    fn connect(&self, q0: &[f64], q1: &[f64], iterations: usize, rng: &mut ChaCha8Rng) -> Result<Vec<Vec<f64>>, SegmentFailure> {
        let (robot, world) = (self.robot, self.world);
        if world.steps_valid(robot, q0, q1) {
            return Ok(vec![q0.to_vec(), q1.to_vec()]);
        }
        let mut a = Tree { nodes: vec![q0.to_vec()], parent: vec![0] };
        let mut b = Tree { nodes: vec![q1.to_vec()], parent: vec![0] };
        let mut a_is_start = true;
        for iteration in 1..=iterations {
            if self.started.elapsed().as_secs_f64() > self.budget {
                let message = format!("the time budget of {} s was spent {iteration} iterations into the last search", self.budget);
                return Err(SegmentFailure { kind: FailureKind::TimeBudget, message });
            }
            let sample = random_configuration(robot, rng);
            if let Extend::Reached(i) | Extend::Advanced(i) = extend(&mut a, &sample, robot, world, self.step) {
                let target = a.nodes[i].clone();
                loop {
                    match extend(&mut b, &target, robot, world, self.step) {
                        Extend::Advanced(_) => continue,
                        Extend::Trapped => break,
                        Extend::Reached(j) => {
                            let mut joined = a.path_to_root(i);
                            joined.reverse();
                            joined.extend(b.path_to_root(j).into_iter().skip(1));
                            if !a_is_start {
                                joined.reverse();
                            }
                            return Ok(joined);
                        }
                    }
                }
            }
            // The smaller tree grows next: where one end sits in a narrow passage (a bar in a
            // hole between shelves) its tree is trapped for many draws while the other grows,
            // and alternating would spend half the draws on the tree that needs none.
            if a.nodes.len() > b.nodes.len() {
                std::mem::swap(&mut a, &mut b);
                a_is_start = !a_is_start;
            }
        }
        Err(SegmentFailure { kind: FailureKind::NoPath, message: format!("no path found within {iterations} iterations") })
    }
}

/// Shortcutting stops after this many failed attempts in a row: the path is then about as short
/// as its corridor allows.
const STALE_ROUNDS: usize = 40;

/// Shortcut smoothing: a greedy pass (from each waypoint, straight to the farthest later one
/// reachable), then random shortcuts: two points drawn uniformly along the path (anywhere on
/// its edges, not only at waypoints); when the straight motion between them is valid it
/// replaces what lies between (a draw that would save less than 0.1 % of the length is not
/// checked and counts as a failure); then the greedy pass again. By the triangle inequality the
/// path never gets longer. A shortcut's new ends are checked and the motion between them; the
/// rest of each cut edge, a part of an edge already checked step by step, is not checked again.
/// `path`'s waypoints must be valid, as a planner's are: of a motion between two of them only
/// the steps between are checked.
pub fn shortcut(robot: &Robot, world: &CollisionWorld, path: Vec<Vec<f64>>, rounds: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let mut path = greedy(robot, world, path);
    let mut failed_in_a_row = 0;
    for _ in 0..rounds {
        if path.len() <= 2 || failed_in_a_row == STALE_ROUNDS {
            break;
        }
        let lengths: Vec<f64> = path.windows(2).map(|w| crate::ik::distance(&w[0], &w[1])).collect();
        let total: f64 = lengths.iter().sum();
        if total <= 0.0 {
            break;
        }
        let (mut a, mut b) = (rng.random_range(0.0..total), rng.random_range(0.0..total));
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        let (i, pa) = point_at(&path, &lengths, a);
        let (j, pb) = point_at(&path, &lengths, b);
        if i == j {
            continue; // one edge: already straight
        }
        // A shortcut that would save almost nothing is not worth its collision checks.
        if (b - a) - crate::ik::distance(&pa, &pb) < 1e-3 * total {
            failed_in_a_row += 1;
            continue;
        }
        // The pieces of the two cut edges (`path[i]` to `pa`, `pb` to `path[j + 1]`) are not
        // checked again: each lies on an edge whose steps were all checked, so with its new end
        // checked here no point of the robot moves more than the resolution between two checked
        // configurations along it (a part of a step moves no point farther than the step).
        let valid = world.is_valid(robot, &pa) && world.is_valid(robot, &pb) && world.steps_valid(robot, &pa, &pb);
        if !valid {
            failed_in_a_row += 1;
        } else {
            failed_in_a_row = 0;
            // path[..=i], pa, pb, path[j + 1..]
            let tail = path.split_off(j + 1);
            path.truncate(i + 1);
            for p in [pa, pb] {
                if path.last() != Some(&p) {
                    path.push(p);
                }
            }
            if tail.first() != path.last() {
                path.extend(tail);
            } else {
                path.extend(tail.into_iter().skip(1));
            }
        }
    }
    greedy(robot, world, path)
}

/// From each waypoint, the farthest later one reachable straight (tried from the last back).
fn greedy(robot: &Robot, world: &CollisionWorld, path: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    if path.len() <= 2 {
        return path;
    }
    let mut out = vec![path[0].clone()];
    let mut i = 0;
    while i < path.len() - 1 {
        let mut j = path.len() - 1;
        // Where the motion to the waypoint after failed, the one to this waypoint is checked
        // first: the motions share their start and their ends are neighbours.
        let mut hint = None;
        while j > i + 1
            && let Some(failed) = world.invalid_step(robot, &path[i], &path[j], hint)
        {
            hint = Some(failed);
            j -= 1;
        }
        out.push(path[j].clone());
        i = j;
    }
    out
}

/// The edge index `i` and the point at arc length `s` along `path` (on the edge `i`–`i + 1`).
fn point_at(path: &[Vec<f64>], lengths: &[f64], s: f64) -> (usize, Vec<f64>) {
    let mut before = 0.0;
    for (i, &l) in lengths.iter().enumerate() {
        if s <= before + l || i + 1 == lengths.len() {
            let t = if l > 0.0 { ((s - before) / l).clamp(0.0, 1.0) } else { 0.0 };
            return (i, path[i].iter().zip(&path[i + 1]).map(|(x, y)| x + (y - x) * t).collect());
        }
        before += l;
    }
    (0, path[0].clone())
}
