//! The per-hole pipeline (Before population, After by mode) and the run over all holes.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::faithful::adam_after_all;
use super::batch::Projections;
use super::fast::after_set;
use super::library::{After, Dropped, HoleResult, HoleStatus, OmegaSolutions, Origin, OriginKind, Solution};
use super::problem::{HoleProblem, Problem, Rejection};
use crate::task::Hole;
use crate::vibration::Simd;

/// `fast` (ours) or `faithful` (the authors').
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    Fast,
    Faithful,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Fast => "fast",
            Mode::Faithful => "faithful",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Mode, String> {
        match s {
            "fast" => Ok(Mode::Fast),
            "faithful" => Ok(Mode::Faithful),
            other => Err(format!("expected \"fast\" or \"faithful\", found \"{other}\"")),
        }
    }
}

/// Settings of one run of `rivet optimize`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSettings {
    /// M: distinct configurations kept per hole (Before and After). ≥ 1.
    pub configs_per_hole: usize,
    pub mode: Mode,
    pub seed: u64,
    /// rad: configurations closer than this are one.
    pub distinct: f64,
    /// rad/s, each > 0.
    pub omegas: Vec<f64>,
    /// Random starts tried per kept configuration before giving up. Default 10.
    pub starts_per_config: usize,
    /// Faithful mode only: Adam's After as it ends, without the final exact projection and
    /// without the checks of a reported configuration (the authors' poses, which miss their
    /// holes by their pose error). Default false.
    pub soft_poses: bool,
    /// rad: the robust radius of `d` (recorded; the problem carries it).
    pub robust_radius: f64,
}

/// A configuration uniform in the joint limits (continuous joints in ±π).
pub fn random_configuration(robot: &crate::model::Robot, rng: &mut impl Rng) -> Vec<f64> {
    robot
        .joints
        .iter()
        .map(|j| {
            let (lo, hi) = if j.lower.is_finite() { (j.lower, j.upper) } else { (-std::f64::consts::PI, std::f64::consts::PI) };
            rng.random_range(lo..=hi)
        })
        .collect()
}

fn count(dropped: &mut Dropped, r: Rejection) {
    match r {
        Rejection::NotConverged => dropped.not_converged += 1,
        Rejection::JointLimits => dropped.joint_limits += 1,
        Rejection::Collision => dropped.collision += 1,
    }
}

/// Why a hole has no configuration, from what its starts gave.
fn reason(dropped: &Dropped, starts: usize) -> (HoleStatus, String) {
    if dropped.not_converged + dropped.joint_limits == starts {
        (HoleStatus::Unreachable, format!("none of {starts} starts reached the hole within 0.1 mm and 0.1° inside the joint limits (out of reach?)"))
    } else if dropped.collision > 0 {
        (HoleStatus::InCollision, format!("every one of the {} configurations that reach the hole collides with the structure or the robot", dropped.collision))
    } else {
        (HoleStatus::NoDisplacement, format!("the displacement of none of the {} configurations that reach the hole can be computed (a singular response)", dropped.no_displacement))
    }
}

/// Optimises one hole. Its random stream depends on the seed and the hole's index only.
pub fn optimize_hole(problem: &Problem, index: usize, hole: &Hole, run: &RunSettings) -> HoleResult {
    optimize_hole_for(&[problem], index, hole, run).pop().expect("one result per problem")
}

/// Optimises one hole for each of `problems` (the same robot, world and task; each its own
/// displacement measure: metric, band, radius), drawing the Before population and the cover
/// once: each result is the one [`optimize_hole`] gives for its problem, bit for bit (timings
/// aside).
pub fn optimize_hole_for(problems: &[&Problem], index: usize, hole: &Hole, run: &RunSettings) -> Vec<HoleResult> {
    let started = Instant::now();
    let problem = problems[0];
    let hp = HoleProblem::new(problem, hole.contact(problem.rivet_tail));
    let mut rng = ChaCha8Rng::seed_from_u64(run.seed);
    rng.set_stream(index as u64);
    let m = run.configs_per_hole;
    let mut dropped = Dropped::default();
    let budget = m * run.starts_per_config.max(1);
    let mut before_q: Vec<Vec<f64>> = Vec::with_capacity(m);
    // The random starts are projected several at a time (the kernel's lanes), so a few are
    // drawn beyond the last one used: the stream is rewound to just after that one.
    let simd = Simd::detected();
    let mut starts = 0;
    let word_after = {
        let mut words = vec![rng.get_word_pos()];
        let source = || {
            (words.len() <= budget).then(|| {
                let q = random_configuration(problem.robot, &mut rng);
                words.push(rng.get_word_pos());
                q
            })
        };
        let mut projections = Projections::new(problem.projection.as_ref(), simd, problem.robot, &problem.world_from_base, &hp.hole, &problem.project, source);
        while before_q.len() < m && starts < budget {
            starts += 1;
            match hp.accept_projected(projections.next().expect("a start within the budget")) {
                Err(r) => count(&mut dropped, r),
                Ok(q) if before_q.iter().any(|b| problem.wrap.distance(b, &q) <= run.distinct) => dropped.duplicate += 1,
                Ok(q) => before_q.push(q),
            }
        }
        drop(projections);
        words[starts]
    };
    rng.set_word_pos(word_after);
    let mut result = HoleResult {
        id: hole.id.clone(),
        group: hole.group.clone(),
        cluster: hole.cluster.clone(),
        status: HoleStatus::Ok,
        reason: String::new(),
        solutions: Vec::new(),
        dropped,
        evaluations: 0,
        seconds: 0.0,
    };
    if before_q.is_empty() {
        (result.status, result.reason) = reason(&result.dropped, starts);
        result.seconds = started.elapsed().as_secs_f64();
        return vec![result; problems.len()];
    }
    // Fast mode's manifold cover: as many valid configurations again, duplicates allowed.
    let mut cover = Vec::new();
    if run.mode == Mode::Fast {
        let mut tries = 0;
        let source = || (tries < budget).then(|| { tries += 1; random_configuration(problem.robot, &mut rng) });
        let mut projections = Projections::new(problem.projection.as_ref(), simd, problem.robot, &problem.world_from_base, &hp.hole, &problem.project, source);
        while cover.len() < before_q.len() {
            let Some(projected) = projections.next() else { break };
            if let Ok(q) = hp.accept_projected(projected) {
                cover.push(q);
            }
        }
    }
    let population_s = started.elapsed().as_secs_f64();
    problems.iter().map(|problem| after_for(problem, hole, run, &before_q, &cover, starts, result.clone(), population_s)).collect()
}

/// The After lists at every ω of one problem from a hole's Before population and cover.
#[allow(clippy::too_many_arguments)]
fn after_for(problem: &Problem, hole: &Hole, run: &RunSettings, before_q: &[Vec<f64>], cover: &[Vec<f64>], starts: usize, mut result: HoleResult, population_s: f64) -> HoleResult {
    let started = Instant::now();
    let hp = HoleProblem::new(problem, hole.contact(problem.rivet_tail));
    let m = run.configs_per_hole;
    for &omega in &run.omegas {
        // A configuration whose d cannot be computed is dropped (JSON has no infinity).
        let before: Vec<(Vec<f64>, f64)> = before_q.iter().cloned().zip(hp.d_all(before_q, omega)).filter(|(_, d)| d.is_finite()).collect();
        result.dropped.no_displacement += before_q.len() - before.len();
        let after: Vec<(Vec<f64>, f64, Origin)> = match run.mode {
            Mode::Fast => after_set(&hp, &before, cover, omega, m, run.distinct, &mut result.dropped),
            Mode::Faithful if run.soft_poses => soft_after(&hp, &before, omega),
            Mode::Faithful => faithful_after(&hp, &before, omega, run.distinct, &mut result.dropped),
        };
        let after = after
            .into_iter()
            .map(|(q, d, origin)| {
                let (position_error, axis_error) = hp.errors(&q);
                let clearance = problem.world.clearance(problem.robot, &q).distance;
                let before_index = (origin.kind == OriginKind::Before).then_some(origin.index);
                let robust = hp.robustness(&q, omega);
                After {
                    q,
                    d,
                    before_index,
                    origin: Some(origin),
                    position_error,
                    axis_error,
                    clearance,
                    sensitivity: robust.map(|r| r.sensitivity),
                    worst_omega: robust.map(|r| r.worst_omega),
                    resonance_margin: robust.map(|r| r.resonance_margin),
                }
            })
            .collect();
        let before = before.into_iter().map(|(q, d)| Solution { q, d }).collect();
        result.solutions.push(OmegaSolutions { omega, before, after });
    }
    if result.solutions.iter().all(|s| s.before.is_empty()) {
        (result.status, result.reason) = reason(&result.dropped, starts);
    }
    result.evaluations = hp.evaluations.get();
    result.seconds = population_s + started.elapsed().as_secs_f64();
    result
}

/// Adam from each Before, projected, kept when valid and no worse; otherwise the Before itself.
/// As the authors ran it, near-duplicates are kept (their number is counted in `dropped`).
fn faithful_after(hp: &HoleProblem, before: &[(Vec<f64>, f64)], omega: f64, distinct: f64, dropped: &mut Dropped) -> Vec<(Vec<f64>, f64, Origin)> {
    let starts: Vec<&[f64]> = before.iter().map(|(q, _)| q.as_slice()).collect();
    let ends = adam_after_all(hp, &starts, omega);
    let mut out: Vec<(Vec<f64>, f64, Origin)> = Vec::with_capacity(before.len());
    // Each end projected (the projection's lanes) and checked: `HoleProblem::accept`.
    for (i, ((qb, db), projected)) in before.iter().zip(hp.project_all(&ends)).enumerate() {
        let candidate = projected.ok().filter(|q| hp.is_free(q)).map(|q| {
            let d = hp.d(&q, omega);
            (q, d)
        });
        let (q, d, chain) = match candidate {
            Some((q, d)) if d <= *db => (q, d, super::faithful::ITERATIONS),
            _ => (qb.clone(), *db, 0),
        };
        if out.iter().any(|(c, _, _)| hp.problem.wrap.distance(c, &q) <= distinct) {
            dropped.duplicate += 1;
        }
        out.push((q, d, Origin { kind: OriginKind::Before, index: i, d: *db, chain }));
    }
    out
}

/// Adam from each Before, kept as it ends (no projection, no check): the authors' After with
/// its pose error. A result whose `d` cannot be computed keeps the Before.
fn soft_after(hp: &HoleProblem, before: &[(Vec<f64>, f64)], omega: f64) -> Vec<(Vec<f64>, f64, Origin)> {
    let starts: Vec<&[f64]> = before.iter().map(|(q, _)| q.as_slice()).collect();
    let ends = adam_after_all(hp, &starts, omega);
    before
        .iter()
        .zip(ends)
        .enumerate()
        .map(|(i, ((qb, db), q))| {
            let d = hp.d(&q, omega);
            let origin = |chain| Origin { kind: OriginKind::Before, index: i, d: *db, chain };
            if d.is_finite() { (q, d, origin(super::faithful::ITERATIONS)) } else { (qb.clone(), *db, origin(0)) }
        })
        .collect()
}

/// [`optimize_holes`] for several problems at once (see [`optimize_hole_for`]): per hole, one
/// result per problem, each the one `optimize_holes` gives for that problem alone.
/// `problems_of(k)`: the problems of the task's hole `k` (e.g. those of its station's base).
pub fn optimize_holes_for<'p>(
    problems_of: &(dyn Fn(usize) -> &'p [&'p Problem<'p>] + Sync),
    holes: &[Hole],
    first: usize,
    run: &RunSettings,
    stop: &AtomicBool,
    done: &(dyn Fn(usize) + Sync),
) -> Vec<Option<Vec<HoleResult>>> {
    holes
        .par_iter()
        .enumerate()
        .map(|(i, hole)| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let r = optimize_hole_for(problems_of(first + i), first + i, hole, run);
            done(i);
            Some(r)
        })
        .collect()
}

/// Optimises every hole in parallel; the result does not depend on the number of threads.
/// `done(i)` is told when hole `i` ends; `stop` (e.g. Ctrl-C) keeps holes not yet started from
/// starting (they come back `None`). `known(i)` gives a hole already computed (resume).
/// `holes` are the task's from index `first` on: each hole's random stream is the seed's and
/// its index in the task, so that a part of the task (a shard) gives its holes bit for bit.
/// `problem_of(k)`: the problem of the task's hole `k` (one for all, or its station's).
pub fn optimize_holes<'p>(
    problem_of: &(dyn Fn(usize) -> &'p Problem<'p> + Sync),
    holes: &[Hole],
    first: usize,
    run: &RunSettings,
    known: &(dyn Fn(usize) -> Option<HoleResult> + Sync),
    stop: &AtomicBool,
    done: &(dyn Fn(usize) + Sync),
) -> Vec<Option<HoleResult>> {
    holes
        .par_iter()
        .enumerate()
        .map(|(i, hole)| {
            if let Some(r) = known(i) {
                done(i);
                return Some(r);
            }
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            let r = optimize_hole(problem_of(first + i), first + i, hole, run);
            done(i);
            Some(r)
        })
        .collect()
}
