//! A whole tour: selection over the library, the straight line out of every chosen contact to
//! its standoff, RRT-Connect and shortcutting per segment between standoffs (in parallel, each
//! with its own seeded stream), then the continuous validation of every motion of the tour.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::retreat::standoff_line;
use super::rrt::{path_length, plan_segment, FailureKind, PlannerSettings, SegmentFailure, SegmentOutcome};
use crate::collision::{validate_motion, CollisionWorld};
use crate::ik::{distance, HoleResult};
use crate::model::{Robot, Wrap};
use crate::sequence::{select_min_displacement, select_wrapped, EdgeCost};

/// `robotsp` (the layered-graph optimum) or `min-displacement` (the paper's baseline), as a
/// task file and a plan name them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SelectorKind {
    #[serde(rename = "robotsp")]
    RoboTsp,
    #[serde(rename = "min-displacement")]
    MinDisplacement,
}

impl SelectorKind {
    pub fn name(self) -> &'static str {
        match self {
            SelectorKind::RoboTsp => "robotsp",
            SelectorKind::MinDisplacement => "min-displacement",
        }
    }
}

impl std::str::FromStr for SelectorKind {
    type Err = String;
    fn from_str(s: &str) -> Result<SelectorKind, String> {
        match s {
            "robotsp" => Ok(SelectorKind::RoboTsp),
            "min-displacement" => Ok(SelectorKind::MinDisplacement),
            other => Err(format!("expected \"robotsp\" or \"min-displacement\", found \"{other}\"")),
        }
    }
}

/// `robotsp` (the layered-graph optimum) or `min-displacement` (the paper's baseline).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Selector {
    RoboTsp(EdgeCost),
    MinDisplacement,
}

/// What to plan: library holes in visiting order, at one ω.
pub struct TourRequest<'a> {
    /// In visiting order; each with an After list at `omega`.
    pub holes: Vec<&'a HoleResult>,
    pub omega_key: String,
    pub selector: Selector,
    pub start: Option<Vec<f64>>,
    /// The hole the start configuration is in contact with (a replan from a hole): the tour
    /// then begins by backing out of it along its axis.
    pub start_hole: Option<String>,
    /// A configuration to end at after the last hole (the start, for `[plan] return`).
    pub finish: Option<Vec<f64>>,
    /// m beyond the contact, on the hole's axis, where visits start and end.
    pub standoff: f64,
    pub planner: PlannerSettings,
    pub seed: u64,
    /// Segments planned before with the same settings and seed, reused (sweeps over M revisit
    /// many of the same pairs of configurations). One cache serves one collision world.
    pub cache: Option<&'a SegmentCache>,
    /// When set (e.g. by Ctrl-C), segments not yet begun are not planned: they come back
    /// failed as `interrupted` (unless the cache holds them). Set from the start, the tour is
    /// the selection with the motions the cache already holds.
    pub stop: Option<&'a AtomicBool>,
}

/// Solved segments by everything they depend on (seed, planner settings, both ends), and the
/// standoff lines of contact configurations. A segment's random stream is drawn from its key
/// alone, so a reused segment is the one that would be planned again (bar its timings, which
/// are those of its first planning). Failures are never kept. The continuous validation of a
/// segment is kept by the segment's every waypoint: the same motion in the same world is not
/// validated twice.
#[derive(Default)]
pub struct SegmentCache {
    segments: Mutex<HashMap<Vec<u64>, SegmentOutcome>>,
    lines: Mutex<HashMap<Vec<u64>, Option<Vec<Vec<f64>>>>>,
    validations: Mutex<HashMap<Vec<u64>, Validation>>,
}

/// A segment's validation: valid, where it is not, and the configurations checked.
type Validation = (bool, Option<(SegmentPart, usize, f64, [String; 2])>, usize);

impl SegmentCache {
    fn key(seed: u64, planner: &PlannerSettings, q0: &[f64], q1: &[f64]) -> Vec<u64> {
        let mut key = vec![seed, planner.step.to_bits(), planner.iterations as u64, planner.time_budget.to_bits(), planner.shortcut_rounds as u64, planner.hubs.len() as u64];
        key.extend(planner.hubs.iter().flatten().map(|x| x.to_bits()));
        key.extend(q0.iter().chain(q1).map(|x| x.to_bits()));
        key
    }

    /// The standoff lines of `configurations` (contacts), computed in parallel and kept: a
    /// later selection among them then looks its lines up.
    pub fn standoff_lines(&self, robot: &Robot, world: &CollisionWorld, configurations: &[&[f64]], standoff: f64) {
        configurations.par_iter().for_each(|q| {
            line_of(robot, world, q, standoff, self);
        });
    }
}

/// SplitMix64 over the key: the segment's random stream.
fn segment_stream(key: &[u64]) -> u64 {
    let mut h: u64 = 0x9E37_79B9_7F4A_7C15;
    for &x in key {
        h ^= x;
        h = h.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = h;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        h = z ^ (z >> 31);
    }
    h
}

#[derive(Clone, Debug, PartialEq)]
pub struct Selected {
    pub hole: String,
    pub index: usize,
    pub q: Vec<f64>,
    pub d: f64,
}

/// The three parts of a segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SegmentPart {
    /// Out of the hole it starts at, to the standoff.
    Retreat,
    /// The joint-space motion between standoffs.
    Motion,
    /// From the standoff into the hole it goes to.
    Approach,
}

impl SegmentPart {
    pub fn name(self) -> &'static str {
        match self {
            SegmentPart::Retreat => "retreat",
            SegmentPart::Motion => "motion",
            SegmentPart::Approach => "approach",
        }
    }
}

/// One leg of the tour: out of the hole it starts at, the joint-space motion between standoffs,
/// and into the next hole.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub from: String,
    pub to: String,
    /// Ends of the joint-space motion: the standoffs (or the start configuration).
    pub from_q: Vec<f64>,
    pub to_q: Vec<f64>,
    /// From the `from` hole's contact out to its standoff, both included (empty from a start
    /// configuration that is not at a hole).
    pub retreat: Vec<Vec<f64>>,
    /// The joint-space motion's waypoints, both ends included (empty when it failed).
    pub path: Vec<Vec<f64>>,
    /// From the `to` hole's standoff in to contact, both included.
    pub approach: Vec<Vec<f64>>,
    /// rad, over retreat, motion and approach.
    pub length: f64,
    pub planning_s: f64,
    pub shortcut_s: f64,
    /// Why it failed, when it did.
    pub failure: Option<SegmentFailure>,
    /// Taken from the request's cache (its timings are those of its first planning).
    pub reused: bool,
    /// Planned again at a finer motion resolution after the final validation rejected the
    /// motion the planner first found.
    pub repaired: bool,
    /// Every motion of the segment passed the continuous validation.
    pub valid: bool,
    /// Where the validation failed: the part, the edge, the fraction along it and the pair.
    pub invalid_at: Option<(SegmentPart, usize, f64, [String; 2])>,
    /// Configurations whose exact distances the validation computed.
    pub validation_checks: usize,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tour {
    pub selected: Vec<Selected>,
    pub segments: Vec<Segment>,
    /// All waypoints, start to end (a failed segment leaves a jump, reported in `segments`).
    pub path: Vec<Vec<f64>>,
    /// Per waypoint of `path`, the hole it is in contact with (`None` between holes).
    pub path_holes: Vec<Option<String>>,
    /// Holes of the request left out, with the reason.
    pub skipped: Vec<(String, String)>,
    /// Chosen configurations whose line to the standoff was blocked, replaced by the next best.
    pub unapproachable: usize,
    pub selection_s: f64,
    pub planning_s: f64,
    pub shortcut_s: f64,
    /// Wall time of the continuous validation of the whole tour.
    pub validation_s: f64,
    /// `Σ ‖q_i − q_{i+1}‖` over the final path, rad.
    pub trajectory_length: f64,
    /// Over the visited holes, m.
    pub mean_displacement: f64,
    /// `Σ ‖q_sel,i − q_sel,i+1‖` over the chosen configurations (start included), rad.
    pub selection_length: f64,
    /// Every segment solved and every motion certified free by the continuous validation.
    pub valid: bool,
}

impl Tour {
    pub fn partial(&self) -> bool {
        self.segments.iter().any(|s| s.failure.is_some())
    }

    /// Tours worked one after the other (one per station, the base moved between them) as one:
    /// their lists end to end, their lengths and times summed, `d` averaged over every hole.
    pub fn joined(parts: Vec<Tour>) -> Tour {
        let holes: usize = parts.iter().map(|t| t.selected.len()).sum();
        let d_sum: f64 = parts.iter().map(|t| t.mean_displacement * t.selected.len() as f64).sum();
        let mut out = Tour { valid: true, ..Tour::default() };
        for t in parts {
            out.selected.extend(t.selected);
            out.segments.extend(t.segments);
            out.path.extend(t.path);
            out.path_holes.extend(t.path_holes);
            out.skipped.extend(t.skipped);
            out.unapproachable += t.unapproachable;
            out.selection_s += t.selection_s;
            out.planning_s += t.planning_s;
            out.shortcut_s += t.shortcut_s;
            out.validation_s += t.validation_s;
            out.trajectory_length += t.trajectory_length;
            out.selection_length += t.selection_length;
            out.valid &= t.valid;
        }
        out.mean_displacement = if holes == 0 { 0.0 } else { d_sum / holes as f64 };
        out
    }
}

fn q_key(q: &[f64], standoff: f64) -> Vec<u64> {
    std::iter::once(standoff.to_bits()).chain(q.iter().map(|x| x.to_bits())).collect()
}

/// The standoff line of `q`, from the cache when it has it. A line is kept only when its first
/// step, out of the contact, passes the final validation as well (continuous, every pair
/// certified apart): a contact configuration that touches the structure within the
/// validation's certainty is blocked here, and another configuration of its hole chosen,
/// instead of its approach and retreat being rejected at the end. (The whole line validated
/// here cost the selection 3× at 1 000 holes and gave the same tour.)
fn line_of(robot: &Robot, world: &CollisionWorld, q: &[f64], standoff: f64, cache: &SegmentCache) -> Option<Vec<Vec<f64>>> {
    let key = q_key(q, standoff);
    if let Some(line) = cache.lines.lock().unwrap().get(&key).cloned() {
        return line;
    }
    let line = standoff_line(robot, world, q, standoff).filter(|line| line.len() < 2 || validate_motion(world, robot, &line[0], &line[1]).valid);
    cache.lines.lock().unwrap().insert(key, line.clone());
    line
}

/// The selection, with every chosen configuration's line to its standoff: a configuration whose
/// line is blocked is taken out and the selection made again, until every chosen one has its
/// line. Returns per kept hole (index into `layers`) the chosen index and line, the holes left
/// without any approachable configuration, and how many chosen ones were replaced.
#[allow(clippy::type_complexity)]
fn select_approachable(
    robot: &Robot,
    world: &CollisionWorld,
    layers: &[Vec<(Vec<f64>, f64)>],
    request: &TourRequest,
    cache: &SegmentCache,
    banned: &mut [Vec<bool>],
) -> (Vec<(usize, usize, Vec<Vec<f64>>)>, Vec<usize>, usize) {
    let mut lines: HashMap<(usize, usize), Option<Vec<Vec<f64>>>> = HashMap::new();
    let mut replaced = 0;
    loop {
        let active: Vec<usize> = (0..layers.len()).filter(|&h| banned[h].iter().any(|b| !b)).collect();
        let maps: Vec<Vec<usize>> = active.iter().map(|&h| (0..layers[h].len()).filter(|&i| !banned[h][i]).collect()).collect();
        let filtered: Vec<Vec<(Vec<f64>, f64)>> = active.iter().zip(&maps).map(|(&h, m)| m.iter().map(|&i| layers[h][i].clone()).collect()).collect();
        let indices = match request.selector {
            Selector::RoboTsp(cost) => select_wrapped(&filtered, request.start.as_deref(), cost, &Wrap::of(robot)).indices,
            Selector::MinDisplacement => select_min_displacement(&filtered),
        };
        let chosen: Vec<(usize, usize)> = active.iter().zip(&maps).zip(&indices).map(|((&h, m), &i)| (h, m[i])).collect();
        let missing: Vec<(usize, usize)> = chosen.iter().copied().filter(|c| !lines.contains_key(c)).collect();
        let found: Vec<((usize, usize), Option<Vec<Vec<f64>>>)> =
            missing.par_iter().map(|&(h, i)| ((h, i), line_of(robot, world, &layers[h][i].0, request.standoff, cache))).collect();
        let mut blocked = false;
        let mut crowded: Vec<usize> = Vec::new();
        for (c, line) in found {
            if line.is_none() {
                banned[c.0][c.1] = true;
                blocked = true;
                replaced += 1;
                crowded.push(c.0);
            }
            lines.insert(c, line);
        }
        // A hole whose chosen line is blocked has its neighbours' blocked too, often: every
        // configuration of it is tried now, so that the next selection is the last for it
        // (one round per such hole instead of one per configuration).
        let rest: Vec<(usize, usize)> = crowded.iter().flat_map(|&h| (0..layers[h].len()).map(move |i| (h, i))).filter(|&(h, i)| !banned[h][i] && !lines.contains_key(&(h, i))).collect();
        let tried: Vec<((usize, usize), Option<Vec<Vec<f64>>>)> = rest.par_iter().map(|&(h, i)| ((h, i), line_of(robot, world, &layers[h][i].0, request.standoff, cache))).collect();
        for (c, line) in tried {
            if line.is_none() {
                banned[c.0][c.1] = true;
            }
            lines.insert(c, line);
        }
        if !blocked {
            let without: Vec<usize> = (0..layers.len()).filter(|h| !active.contains(h)).collect();
            let kept = chosen.into_iter().map(|(h, i)| (h, i, lines[&(h, i)].clone().expect("approachable"))).collect();
            return (kept, without, replaced);
        }
    }
}

/// Each chosen configuration, with its line, moved by whole turns on the joints that wrap to
/// the representative nearest the one before it (the start for the first): the tour never
/// swings a joint a turn round between neighbouring holes.
fn nearest_turns(wrap: &Wrap, start: Option<&[f64]>, chosen: Vec<(usize, usize, Vec<Vec<f64>>)>) -> Vec<(usize, usize, Vec<Vec<f64>>)> {
    if wrap.is_none() {
        return chosen;
    }
    let mut previous: Option<Vec<f64>> = start.map(<[f64]>::to_vec);
    chosen
        .into_iter()
        .map(|(h, i, line)| {
            let contact = match &previous {
                Some(p) => wrap.nearest(&line[0], p),
                None => line[0].clone(),
            };
            let line: Vec<Vec<f64>> = line.iter().map(|c| wrap.nearest(c, &contact)).collect();
            previous = Some(contact);
            (h, i, line)
        })
        .collect()
}

/// A stop of the tour: a name, the contact configuration and its line out to the standoff
/// (the configuration alone for a free start or finish, or when the line is `blocked`).
struct Stop {
    name: String,
    line: Vec<Vec<f64>>,
    blocked: bool,
}

impl Stop {
    fn standoff(&self) -> &[f64] {
        self.line.last().expect("a line holds its contact")
    }
}

/// The motion resolutions, as fractions of the world's, at which a segment is planned again
/// after the final validation rejected its motion (each only when the one before was rejected).
const REPAIR_RESOLUTIONS: [f64; 2] = [0.25, 0.0625];
/// Rounds of re-selection when the final validation rejects a standoff line.
const LINE_ROUNDS: usize = 4;

pub fn plan_tour(robot: &Robot, world: &CollisionWorld, request: &TourRequest) -> Tour {
    let layers: Vec<Vec<(Vec<f64>, f64)>> = request
        .holes
        .iter()
        .map(|h| {
            let s = h.solutions.iter().find(|s| crate::ik::omega_key(s.omega) == request.omega_key).expect("checked by the caller");
            s.after.iter().map(|a| (a.q.clone(), a.d * 1e3)).collect()
        })
        .collect();
    let local = SegmentCache::default();
    let cache = request.cache.unwrap_or(&local);
    let finer: Vec<CollisionWorld> = REPAIR_RESOLUTIONS.iter().map(|f| world.with_resolution(world.resolution() * f)).collect();
    let mut banned: Vec<Vec<bool>> = layers.iter().map(|l| vec![false; l.len()]).collect();
    let (mut selection_s, mut validation_s, mut rejected_lines) = (0.0, 0.0, 0);
    let mut round = 0;
    loop {
        round += 1;
        let selection_started = Instant::now();
        let (chosen, without, unapproachable) = select_approachable(robot, world, &layers, request, cache, &mut banned);
        let chosen = nearest_turns(&Wrap::of(robot), request.start.as_deref(), chosen);
        selection_s += selection_started.elapsed().as_secs_f64();
        let stops = tour_stops(robot, world, request, &chosen, cache);
        let start_blocked = request.start.is_some() && stops[0].blocked;
        let free_start = request.start.is_some() && request.start_hole.is_none();
        let legs: Vec<Segment> = stops
            .par_windows(2)
            .enumerate()
            .map(|(k, w)| plan_leg(robot, world, request, cache, &w[0], &w[1], k == 0 && start_blocked, k == 0 && free_start, false))
            .collect();
        let validation_started = Instant::now();
        let legs: Vec<Segment> = legs.into_par_iter().map(|s| validated(robot, world, s, cache)).collect();
        validation_s += validation_started.elapsed().as_secs_f64();
        // A motion the planner's sampled check let through: planned again at a finer resolution
        // and validated again, finer still if need be.
        let legs: Vec<Segment> = legs
            .into_par_iter()
            .enumerate()
            .map(|(k, mut s)| {
                for fine in &finer {
                    if !matches!(&s.invalid_at, Some((SegmentPart::Motion, ..))) {
                        break;
                    }
                    let w = &stops[k..k + 2];
                    s = validated(robot, world, plan_leg(robot, fine, request, cache, &w[0], &w[1], false, k == 0 && free_start, true), cache);
                }
                s
            })
            .collect();
        // A standoff line the validation rejects: that configuration is taken out and the tour
        // selected again (the segments already planned come from the cache).
        let offset = usize::from(request.start.is_some());
        let mut again = false;
        for (k, s) in legs.iter().enumerate() {
            let Some((part, ..)) = &s.invalid_at else { continue };
            let stop = match part {
                SegmentPart::Retreat => k,
                SegmentPart::Approach => k + 1,
                SegmentPart::Motion => continue,
            };
            if stop >= offset && stop - offset < chosen.len() && round < LINE_ROUNDS {
                let (h, i, _) = &chosen[stop - offset];
                banned[*h][*i] = true;
                rejected_lines += 1;
                again = true;
            }
        }
        if !again {
            return finish_tour(request, &layers, chosen, without, unapproachable + rejected_lines, &stops, legs, selection_s, validation_s);
        }
    }
}

/// The start (backed out of its hole when it is at one) and the chosen configurations, each
/// with its standoff line.
fn tour_stops(robot: &Robot, world: &CollisionWorld, request: &TourRequest, chosen: &[(usize, usize, Vec<Vec<f64>>)], cache: &SegmentCache) -> Vec<Stop> {
    let mut stops: Vec<Stop> = Vec::new();
    if let Some(q) = &request.start {
        let line = match &request.start_hole {
            Some(_) => line_of(robot, world, q, request.standoff, cache),
            None => Some(vec![q.clone()]),
        };
        let name = request.start_hole.clone().unwrap_or_else(|| "start".into());
        stops.push(Stop { name, blocked: line.is_none(), line: line.unwrap_or_else(|| vec![q.clone()]) });
    }
    stops.extend(chosen.iter().map(|(h, _, line)| Stop { name: request.holes[*h].id.clone(), line: line.clone(), blocked: false }));
    if let Some(q) = &request.finish {
        stops.push(Stop { name: FINISH.into(), line: vec![q.clone()], blocked: false });
    }
    stops
}

/// The name of the configuration a tour ends at after its last hole.
pub const FINISH: &str = "end";

#[allow(clippy::too_many_arguments)]
fn finish_tour(
    request: &TourRequest,
    layers: &[Vec<(Vec<f64>, f64)>],
    chosen: Vec<(usize, usize, Vec<Vec<f64>>)>,
    without: Vec<usize>,
    unapproachable: usize,
    stops: &[Stop],
    segments: Vec<Segment>,
    selection_s: f64,
    validation_s: f64,
) -> Tour {
    let skipped: Vec<(String, String)> = without
        .iter()
        .map(|&h| (request.holes[h].id.clone(), format!("none of its {} configurations can be approached along the hole's axis from the standoff", layers[h].len())))
        .collect();
    let selected: Vec<Selected> =
        chosen.iter().map(|(h, i, line)| Selected { hole: request.holes[*h].id.clone(), index: *i, q: line[0].clone(), d: layers[*h][*i].1 / 1e3 }).collect();
    let mut path: Vec<Vec<f64>> = Vec::new();
    let mut path_holes: Vec<Option<String>> = Vec::new();
    let is_hole = |name: &str| selected.iter().any(|s| s.hole == name) || request.start_hole.as_deref() == Some(name);
    let mut push = |pieces: &[Vec<f64>], first: Option<&str>, last: Option<&str>| {
        for (k, q) in pieces.iter().enumerate() {
            let hole = if k == 0 { first } else if k + 1 == pieces.len() { last } else { None };
            if path.last() != Some(q) {
                path.push(q.clone());
                path_holes.push(hole.map(str::to_string));
            } else if let Some(h) = hole {
                *path_holes.last_mut().expect("a waypoint") = Some(h.to_string());
            }
        }
    };
    for s in &segments {
        let (from, to) = (Some(s.from.as_str()).filter(|n| is_hole(n)), Some(s.to.as_str()).filter(|n| is_hole(n)));
        push(&s.retreat, from, None);
        if s.failure.is_some() {
            push(&[s.from_q.clone(), s.to_q.clone()], None, None);
        } else {
            push(&s.path, None, None);
        }
        push(&s.approach, None, to);
    }
    if segments.is_empty() {
        for s in stops {
            let name = Some(s.name.as_str()).filter(|n| is_hole(n));
            push(&s.line[..1], name, name);
        }
    }
    let valid = segments.iter().all(|s| s.failure.is_none() && s.valid);
    let mean_displacement = if selected.is_empty() { 0.0 } else { selected.iter().map(|s| s.d).sum::<f64>() / selected.len() as f64 };
    let mut firsts: Vec<&[f64]> = Vec::new();
    if let Some(q) = &request.start {
        firsts.push(q);
    }
    firsts.extend(selected.iter().map(|s| s.q.as_slice()));
    Tour {
        // Sums from +0 (an empty sum of f64 is −0).
        selection_length: firsts.windows(2).map(|w| distance(w[0], w[1])).fold(0.0, |a, b| a + b),
        trajectory_length: segments.iter().map(|s| s.length).fold(0.0, |a, b| a + b),
        planning_s: segments.iter().map(|s| s.planning_s).fold(0.0, |a, b| a + b),
        shortcut_s: segments.iter().map(|s| s.shortcut_s).fold(0.0, |a, b| a + b),
        selected,
        segments,
        path,
        path_holes,
        skipped,
        unapproachable,
        selection_s,
        validation_s,
        mean_displacement,
        valid,
    }
}

/// Plans one leg: out of `from` (unless it is a free start), joint space between standoffs,
/// into `to`.
#[allow(clippy::too_many_arguments)]
fn plan_leg(robot: &Robot, world: &CollisionWorld, request: &TourRequest, cache: &SegmentCache, from: &Stop, to: &Stop, blocked: bool, free_start: bool, fine: bool) -> Segment {
    let (q0, q1) = (from.standoff().to_vec(), to.standoff().to_vec());
    let retreat = if free_start { Vec::new() } else { from.line.clone() };
    let approach: Vec<Vec<f64>> = to.line.iter().rev().cloned().collect();
    let outcome = if blocked {
        let message = format!("the tool cannot back out of hole {} along its axis to the standoff", from.name);
        SegmentOutcome::Failed { failure: SegmentFailure { kind: FailureKind::NoRetreat, message }, planning_s: 0.0 }
    } else {
        let mut key = SegmentCache::key(request.seed, &request.planner, &q0, &q1);
        key.push(world.resolution().to_bits());
        let cached = cache.segments.lock().unwrap().get(&key).cloned();
        match cached {
            Some(cached) => return leg(from, to, q0, q1, retreat, approach, cached, true, fine),
            None if request.stop.is_some_and(|s| s.load(Ordering::Relaxed)) => {
                let message = "stopped before this segment began".to_string();
                SegmentOutcome::Failed { failure: SegmentFailure { kind: FailureKind::Interrupted, message }, planning_s: 0.0 }
            }
            None => {
                let mut rng = ChaCha8Rng::seed_from_u64(request.seed);
                rng.set_stream(segment_stream(&key));
                let outcome = plan_segment(robot, world, &q0, &q1, &request.planner, &mut rng);
                if let SegmentOutcome::Solved { .. } = &outcome {
                    cache.segments.lock().unwrap().insert(key, outcome.clone());
                }
                outcome
            }
        }
    };
    leg(from, to, q0, q1, retreat, approach, outcome, false, fine)
}

#[allow(clippy::too_many_arguments)]
fn leg(from: &Stop, to: &Stop, q0: Vec<f64>, q1: Vec<f64>, retreat: Vec<Vec<f64>>, approach: Vec<Vec<f64>>, outcome: SegmentOutcome, reused: bool, repaired: bool) -> Segment {
    let (path, planning_s, shortcut_s, failure) = match outcome {
        SegmentOutcome::Solved { path, planning_s, shortcut_s } => (path, planning_s, shortcut_s, None),
        SegmentOutcome::Failed { failure, planning_s } => (Vec::new(), planning_s, 0.0, Some(failure)),
    };
    let length = path_length(&retreat) + path_length(&path) + path_length(&approach);
    Segment {
        from: from.name.clone(),
        to: to.name.clone(),
        from_q: q0,
        to_q: q1,
        retreat,
        path,
        approach,
        length,
        planning_s,
        shortcut_s,
        failure,
        reused,
        repaired,
        valid: false,
        invalid_at: None,
        validation_checks: 0,
    }
}

/// The segment with every edge of its three parts validated continuously (once per motion and
/// world: a repeated motion takes the validation kept in `cache`).
fn validated(robot: &Robot, world: &CollisionWorld, mut s: Segment, cache: &SegmentCache) -> Segment {
    let mut key = vec![world.resolution().to_bits(), u64::from(s.failure.is_none()), s.retreat.len() as u64, s.path.len() as u64, s.approach.len() as u64];
    key.extend(s.retreat.iter().chain(&s.path).chain(&s.approach).flatten().map(|x| x.to_bits()));
    if let Some((valid, invalid_at, checks)) = cache.validations.lock().unwrap().get(&key).cloned() {
        s.valid = valid;
        s.invalid_at = invalid_at;
        s.validation_checks = checks;
        return s;
    }
    let parts = [(SegmentPart::Retreat, &s.retreat), (SegmentPart::Motion, &s.path), (SegmentPart::Approach, &s.approach)];
    let mut valid = s.failure.is_none();
    let mut checks = 0;
    let mut invalid_at = None;
    'parts: for (name, part) in parts {
        for (e, w) in part.windows(2).enumerate() {
            let v = validate_motion(world, robot, &w[0], &w[1]);
            checks += v.checks;
            if !v.valid {
                valid = false;
                let (t, pair) = v.failure.expect("an invalid motion says where");
                invalid_at = Some((name, e, t, pair));
                break 'parts;
            }
        }
    }
    cache.validations.lock().unwrap().insert(key, (valid, invalid_at.clone(), checks));
    s.valid = valid;
    s.invalid_at = invalid_at;
    s.validation_checks = checks;
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_segment_key_holds_every_planner_setting() {
        let (q0, q1) = ([0.0, 1.0], [1.0, 0.0]);
        let base = PlannerSettings::default();
        let key = |p: &PlannerSettings, seed: u64| SegmentCache::key(seed, p, &q0, &q1);
        let k = key(&base, 1);
        assert_ne!(k, key(&base, 2));
        for other in [
            PlannerSettings { step: 0.25, ..base.clone() },
            PlannerSettings { iterations: 10, ..base.clone() },
            PlannerSettings { time_budget: 1.0, ..base.clone() },
            PlannerSettings { shortcut_rounds: 3, ..base.clone() },
            PlannerSettings { hubs: vec![vec![0.0, 0.0]], ..base.clone() },
        ] {
            assert_ne!(k, key(&other, 1), "{other:?}");
        }
        assert_eq!(k, key(&base.clone(), 1));
    }
}
