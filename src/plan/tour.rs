//! A whole tour: selection over the library, then RRT-Connect and shortcutting per segment
//! (in parallel, each with its own seeded stream), then validation of the final path.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::rrt::{path_length, plan_segment, PlannerSettings, SegmentOutcome};
use crate::collision::CollisionWorld;
use crate::ik::{distance, HoleResult};
use crate::model::Robot;
use crate::sequence::{select, select_min_displacement, EdgeCost};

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
    pub planner: PlannerSettings,
    pub seed: u64,
    /// Segments planned before with the same planner settings and seed, reused (sweeps over M
    /// revisit many of the same pairs of configurations).
    pub cache: Option<&'a SegmentCache>,
}

/// Planned segments by their end configurations and seed. A segment's random stream is drawn
/// from its ends and the seed alone, so a reused segment is the one that would be planned
/// again (bar its timings, which are those of its first planning).
#[derive(Default)]
pub struct SegmentCache {
    segments: Mutex<HashMap<Vec<u64>, SegmentOutcome>>,
}

impl SegmentCache {
    fn key(seed: u64, q0: &[f64], q1: &[f64]) -> Vec<u64> {
        std::iter::once(seed).chain(q0.iter().chain(q1).map(|x| x.to_bits())).collect()
    }
}

/// SplitMix64 over the seed and the bits of both ends: the segment's random stream.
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

#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub from: String,
    pub to: String,
    pub from_q: Vec<f64>,
    pub to_q: Vec<f64>,
    /// The segment's waypoints, both ends included (empty when it failed).
    pub path: Vec<Vec<f64>>,
    pub length: f64,
    pub planning_s: f64,
    pub shortcut_s: f64,
    /// Why it failed, when it did.
    pub failure: Option<String>,
    /// Taken from the request's cache (its timings are those of its first planning).
    pub reused: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Tour {
    pub selected: Vec<Selected>,
    pub segments: Vec<Segment>,
    /// All waypoints, start to end (a failed segment leaves a jump, reported in `segments`).
    pub path: Vec<Vec<f64>>,
    pub selection_s: f64,
    pub planning_s: f64,
    pub shortcut_s: f64,
    /// `Σ ‖q_i − q_{i+1}‖` over the final path, rad.
    pub trajectory_length: f64,
    /// Over the visited holes, m.
    pub mean_displacement: f64,
    /// `Σ ‖q_sel,i − q_sel,i+1‖` over the chosen configurations (start included), rad.
    pub selection_length: f64,
    /// The final path re-validated at the checker's resolution.
    pub valid: bool,
}

impl Tour {
    pub fn partial(&self) -> bool {
        self.segments.iter().any(|s| s.failure.is_some())
    }
}

pub fn plan_tour(robot: &Robot, world: &CollisionWorld, request: &TourRequest) -> Tour {
    let started = Instant::now();
    let layers: Vec<Vec<(Vec<f64>, f64)>> = request
        .holes
        .iter()
        .map(|h| {
            let s = h.solutions.iter().find(|s| crate::ik::omega_key(s.omega) == request.omega_key).expect("checked by the caller");
            s.after.iter().map(|a| (a.q.clone(), a.d * 1e3)).collect()
        })
        .collect();
    let indices = match request.selector {
        Selector::RoboTsp(cost) => select(&layers, request.start.as_deref(), cost).indices,
        Selector::MinDisplacement => select_min_displacement(&layers),
    };
    let selection_s = started.elapsed().as_secs_f64();
    let selected: Vec<Selected> = request
        .holes
        .iter()
        .zip(&indices)
        .zip(&layers)
        .map(|((h, &i), l)| Selected { hole: h.id.clone(), index: i, q: l[i].0.clone(), d: l[i].1 / 1e3 })
        .collect();
    let mut stops: Vec<(String, Vec<f64>)> = Vec::new();
    if let Some(s) = &request.start {
        stops.push(("start".into(), s.clone()));
    }
    stops.extend(selected.iter().map(|s| (s.hole.clone(), s.q.clone())));
    let segments: Vec<Segment> = stops
        .par_windows(2)
        .map(|w| {
            let (from, to) = (&w[0], &w[1]);
            let key = SegmentCache::key(request.seed, &from.1, &to.1);
            let cached = request.cache.and_then(|c| c.segments.lock().unwrap().get(&key).cloned());
            let reused = cached.is_some();
            let outcome = cached.unwrap_or_else(|| {
                let mut rng = ChaCha8Rng::seed_from_u64(request.seed);
                rng.set_stream(segment_stream(&key));
                let outcome = plan_segment(robot, world, &from.1, &to.1, &request.planner, &mut rng);
                if let Some(c) = request.cache {
                    c.segments.lock().unwrap().insert(key, outcome.clone());
                }
                outcome
            });
            let (path, planning_s, shortcut_s, failure) = match outcome {
                SegmentOutcome::Solved { path, planning_s, shortcut_s } => (path, planning_s, shortcut_s, None),
                SegmentOutcome::Failed { reason, planning_s } => (Vec::new(), planning_s, 0.0, Some(reason)),
            };
            Segment { from: from.0.clone(), to: to.0.clone(), from_q: from.1.clone(), to_q: to.1.clone(), length: path_length(&path), path, planning_s, shortcut_s, failure, reused }
        })
        .collect();
    let mut path: Vec<Vec<f64>> = Vec::new();
    for (k, s) in segments.iter().enumerate() {
        let pieces: Vec<Vec<f64>> = if s.failure.is_some() { vec![s.from_q.clone(), s.to_q.clone()] } else { s.path.clone() };
        let skip = if k == 0 { 0 } else { 1 };
        path.extend(pieces.into_iter().skip(skip));
    }
    if path.is_empty() {
        path.extend(stops.iter().map(|s| s.1.clone()));
    }
    let valid = segments.iter().all(|s| s.failure.is_none())
        && segments.iter().flat_map(|s| s.path.windows(2)).collect::<Vec<_>>().par_iter().all(|w| world.motion_valid(robot, &w[0], &w[1]));
    let mean_displacement = if selected.is_empty() { 0.0 } else { selected.iter().map(|s| s.d).sum::<f64>() / selected.len() as f64 };
    Tour {
        // Sums from +0 (an empty sum of f64 is −0).
        selection_length: stops.windows(2).map(|w| distance(&w[0].1, &w[1].1)).fold(0.0, |a, b| a + b),
        trajectory_length: segments.iter().map(|s| s.length).fold(0.0, |a, b| a + b),
        planning_s: segments.iter().map(|s| s.planning_s).fold(0.0, |a, b| a + b),
        shortcut_s: segments.iter().map(|s| s.shortcut_s).fold(0.0, |a, b| a + b),
        selected,
        segments,
        path,
        selection_s,
        mean_displacement,
        valid,
    }
}
