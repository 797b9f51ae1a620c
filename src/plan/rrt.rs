//! RRT-Connect (Kuffner and LaValle, 2000) in joint space, with every edge checked by the
//! collision world's motion check, and shortcut smoothing that never lengthens a path.

use std::time::Instant;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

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

/// The result of planning one segment.
#[derive(Clone, Debug, PartialEq)]
pub enum SegmentOutcome {
    Solved { path: Vec<Vec<f64>>, planning_s: f64, shortcut_s: f64 },
    Failed { reason: String, planning_s: f64 },
}

pub fn path_length(path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| crate::ik::distance(&w[0], &w[1])).sum()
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
    if !robot.within_limits(&q) || !world.motion_valid(robot, &tree.nodes[near], &q) {
        return Extend::Trapped;
    }
    tree.nodes.push(q);
    tree.parent.push(near);
    let i = tree.nodes.len() - 1;
    if reached { Extend::Reached(i) } else { Extend::Advanced(i) }
}

/// Plans from `q0` to `q1` (both valid) and shortcuts the result; through a hub when the
/// direct search fails.
pub fn plan_segment(robot: &Robot, world: &CollisionWorld, q0: &[f64], q1: &[f64], settings: &PlannerSettings, rng: &mut ChaCha8Rng) -> SegmentOutcome {
    let started = Instant::now();
    // A quarter of the iterations direct; then through each hub (a quarter per leg); then the
    // full budget direct again.
    let direct = PlannerSettings { hubs: Vec::new(), iterations: (settings.iterations / 4).max(1), ..settings.clone() };
    let outcome = plan_direct(robot, world, q0, q1, &direct, rng);
    let SegmentOutcome::Failed { .. } = &outcome else { return outcome };
    for hub in settings.hubs.iter().filter(|h| world.is_valid(robot, h)) {
        let remaining = settings.time_budget - started.elapsed().as_secs_f64();
        if remaining <= 0.0 {
            break;
        }
        let leg = PlannerSettings { time_budget: remaining / 2.0, ..direct.clone() };
        let first = plan_direct(robot, world, q0, hub, &leg, rng);
        let SegmentOutcome::Solved { path: mut a, .. } = first else { continue };
        let leg = PlannerSettings { time_budget: (settings.time_budget - started.elapsed().as_secs_f64()).max(0.0), ..direct.clone() };
        if let SegmentOutcome::Solved { path: b, .. } = plan_direct(robot, world, hub, q1, &leg, rng) {
            let planning_s = started.elapsed().as_secs_f64();
            a.extend(b.into_iter().skip(1));
            let shortcut_started = Instant::now();
            let path = shortcut(robot, world, a, settings.shortcut_rounds, rng);
            return SegmentOutcome::Solved { path, planning_s, shortcut_s: shortcut_started.elapsed().as_secs_f64() };
        }
    }
    let remaining = (settings.time_budget - started.elapsed().as_secs_f64()).max(0.0);
    let last = PlannerSettings { hubs: Vec::new(), time_budget: remaining, ..settings.clone() };
    match plan_direct(robot, world, q0, q1, &last, rng) {
        SegmentOutcome::Solved { path, shortcut_s, .. } => SegmentOutcome::Solved { path, planning_s: started.elapsed().as_secs_f64() - shortcut_s, shortcut_s },
        SegmentOutcome::Failed { reason, .. } => SegmentOutcome::Failed { reason, planning_s: started.elapsed().as_secs_f64() },
    }
}

fn plan_direct(robot: &Robot, world: &CollisionWorld, q0: &[f64], q1: &[f64], settings: &PlannerSettings, rng: &mut ChaCha8Rng) -> SegmentOutcome {
    let started = Instant::now();
    if !world.is_valid(robot, q0) || !world.is_valid(robot, q1) {
        let which = if world.is_valid(robot, q0) { "goal" } else { "start" };
        return SegmentOutcome::Failed { reason: format!("the {which} configuration is in collision or outside the limits"), planning_s: 0.0 };
    }
    let mut path = if world.motion_valid(robot, q0, q1) {
        Some(vec![q0.to_vec(), q1.to_vec()])
    } else {
        None
    };
    let mut a = Tree { nodes: vec![q0.to_vec()], parent: vec![0] };
    let mut b = Tree { nodes: vec![q1.to_vec()], parent: vec![0] };
    let mut a_is_start = true;
    let mut iteration = 0;
    while path.is_none() && iteration < settings.iterations {
        iteration += 1;
        if started.elapsed().as_secs_f64() > settings.time_budget {
            return SegmentOutcome::Failed {
                reason: format!("time budget of {} s spent after {iteration} iterations", settings.time_budget),
                planning_s: started.elapsed().as_secs_f64(),
            };
        }
        let sample = random_configuration(robot, rng);
        let new = match extend(&mut a, &sample, robot, world, settings.step) {
            Extend::Trapped => None,
            Extend::Reached(i) | Extend::Advanced(i) => Some(i),
        };
        if let Some(i) = new {
            let target = a.nodes[i].clone();
            loop {
                match extend(&mut b, &target, robot, world, settings.step) {
                    Extend::Advanced(_) => continue,
                    Extend::Trapped => break,
                    Extend::Reached(j) => {
                        let mut from_a = a.path_to_root(i);
                        from_a.reverse();
                        let from_b = b.path_to_root(j);
                        let mut joined = from_a;
                        joined.extend(from_b.into_iter().skip(1));
                        if !a_is_start {
                            joined.reverse();
                        }
                        path = Some(joined);
                        break;
                    }
                }
            }
        }
        std::mem::swap(&mut a, &mut b);
        a_is_start = !a_is_start;
    }
    let planning_s = started.elapsed().as_secs_f64();
    let Some(path) = path else {
        return SegmentOutcome::Failed { reason: format!("no path found within {} iterations", settings.iterations), planning_s };
    };
    let shortcut_started = Instant::now();
    let path = shortcut(robot, world, path, settings.shortcut_rounds, rng);
    SegmentOutcome::Solved { path, planning_s, shortcut_s: shortcut_started.elapsed().as_secs_f64() }
}

/// Random shortcuts: a straight motion between two waypoints replaces what lies between
/// them when it is valid. By the triangle inequality the path never gets longer.
pub fn shortcut(robot: &Robot, world: &CollisionWorld, mut path: Vec<Vec<f64>>, rounds: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    for _ in 0..rounds {
        if path.len() <= 2 {
            break;
        }
        let i = rng.random_range(0..path.len() - 2);
        let j = rng.random_range(i + 2..path.len());
        if world.motion_valid(robot, &path[i], &path[j]) {
            path.drain(i + 1..j);
        }
    }
    // A last greedy pass: from each waypoint, jump to the farthest one reachable straight.
    let mut out = vec![path[0].clone()];
    let mut i = 0;
    while i < path.len() - 1 {
        let mut j = path.len() - 1;
        while j > i + 1 && !world.motion_valid(robot, &path[i], &path[j]) {
            j -= 1;
        }
        out.push(path[j].clone());
        i = j;
    }
    out
}
