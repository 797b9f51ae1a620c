//! Timed trajectories a controller accepts: every joint-space motion of a plan blended at its
//! corners (bounded deviation, the blends certified collision-free), parametrised time-optimally
//! under joint velocity and acceleration limits, its path acceleration then averaged over a
//! window that bounds the jerk; the approach and retreat at every hole followed along the
//! hole's axis at a task-space speed; a dwell in contact. Every motion starts and ends at rest.
//! Whatever the construction, the result is sampled at 1 kHz and differentiated as libfranka
//! does; a motion over a limit is slowed uniformly until none is.

pub mod path;
pub mod topp;

use serde::{Deserialize, Serialize};

use crate::collision::{validate_motion_with_margin, CollisionWorld};
use crate::kinematics::forward_kinematics;
use crate::model::Robot;
pub use path::{blended, spline, Path, Piece};
pub use topp::{Profile, Timed};

/// Per-joint limits, rad/s, rad/s², rad/s³ (m for prismatic joints).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
    pub jerk: Vec<f64>,
}

/// How a plan is timed.
#[derive(Clone, Debug, PartialEq)]
pub struct TimingOptions {
    /// Largest distance (rad, joint space) of a blend from the corner it replaces.
    pub blend_deviation: f64,
    /// Tip speed along a hole's axis, m/s.
    pub approach_speed: f64,
    /// Time in contact at each hole, s.
    pub dwell_s: f64,
    /// Grid intervals per rad of path (at least 50 per motion).
    pub grid_per_rad: f64,
}

impl Default for TimingOptions {
    fn default() -> Self {
        TimingOptions { blend_deviation: 0.02, approach_speed: 0.05, dwell_s: 2.0, grid_per_rad: 100.0 }
    }
}

/// Franka's published joint limits (velocity from the URDF: 2.175 ×4, 2.61 ×3 rad/s).
pub const PANDA_ACCELERATION: [f64; 7] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];
pub const PANDA_JERK: [f64; 7] = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0];

/// A ratio to a limit counts as within it up to this much above 1: the rounding of positions
/// (1e-16 rad) divided by a second difference at 1 ms (a h² ≈ 1e-6 rad) is already 1e-10–1e-9,
/// and more for the third difference.
pub const LIMIT_TOLERANCE: f64 = 1e-6;

/// The controller's period, s: samples are checked at this rate.
pub const CONTROL_PERIOD: f64 = 1e-3;

/// What a step of a tour is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StepKind {
    /// A joint-space motion between standoffs.
    Move,
    /// Along the hole's axis into contact.
    Approach,
    /// In contact: the riveting.
    Dwell,
    /// Along the hole's axis out to the standoff.
    Retreat,
}

/// A path followed from rest to rest: the time-optimal profile, averaged over `window` s (the
/// jerk bound), its time stretched by `scale` (≥ 1) where the check asked for it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TimedPath {
    pub path: Path,
    pub profile: Profile,
    pub window: f64,
    pub scale: f64,
    /// `s(t)` of the profile, made once (also after deserialisation).
    #[serde(skip)]
    timed: std::sync::OnceLock<Timed>,
}

impl TimedPath {
    fn new(path: Path, profile: Profile, window: f64) -> TimedPath {
        TimedPath { path, profile, window, scale: 1.0, timed: std::sync::OnceLock::new() }
    }

    fn timed(&self) -> &Timed {
        self.timed.get_or_init(|| Timed::of(&self.profile))
    }

    /// Seconds, from rest to rest.
    pub fn duration(&self) -> f64 {
        (self.timed().duration() + self.window) * self.scale
    }

    /// The time-optimal duration alone (no window, no stretch).
    pub fn optimal_duration(&self) -> f64 {
        self.timed().duration()
    }

    /// `s, ṡ, s̈` at `t` ∈ [0, duration].
    fn path_state(&self, timed: &Timed, t: f64) -> (f64, f64, f64) {
        let tau = t / self.scale;
        let (s, v, a) = if self.window > 0.0 {
            let w = self.window;
            let s = (timed.integral(tau) - timed.integral(tau - w)) / w;
            let (s1, v1, _) = timed.at(tau);
            let (s0, v0, _) = timed.at(tau - w);
            (s, (s1 - s0) / w, (v1 - v0) / w)
        } else {
            timed.at(tau)
        };
        (s, v / self.scale, a / (self.scale * self.scale))
    }

    /// Positions every `CONTROL_PERIOD` from 0 to the end.
    fn control_positions(&self) -> Vec<Vec<f64>> {
        let timed = self.timed();
        let d = self.duration();
        let count = (d / CONTROL_PERIOD - 1e-9).ceil().max(0.0) as usize;
        let n = self.path.pieces.first().map(|p| p.position_dim()).unwrap_or(0);
        (0..=count)
            .map(|k| {
                let (s, _, _) = self.path_state(timed, (k as f64 * CONTROL_PERIOD).min(d));
                let mut q = vec![0.0; n];
                self.path.position_into(s, &mut q);
                q
            })
            .collect()
    }

    /// Stretches the time so that the duration is a whole number of control periods.
    fn round_to_period(&mut self) {
        let base = self.timed().duration() + self.window;
        if base > 0.0 {
            let periods = (base * self.scale / CONTROL_PERIOD - 1e-9).ceil();
            self.scale = (periods * CONTROL_PERIOD / base).max(self.scale);
        }
    }

    /// `q, q̇, q̈` at `t`.
    pub fn sample(&self, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let timed = self.timed();
        let (s, v, a) = self.path_state(timed, t.clamp(0.0, self.duration()));
        let (q, dq, ddq) = self.path.eval(s);
        let qd = dq.iter().map(|d| d * v).collect();
        let qdd = dq.iter().zip(&ddq).map(|(d, dd)| d * a + dd * v * v).collect();
        (q, qd, qdd)
    }
}

/// One step of a tour.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Step {
    pub kind: StepKind,
    /// The hole it belongs to (the hole moved to, approached, worked, retreated from).
    pub hole: Option<String>,
    /// The followed path, or for a dwell `None`.
    pub motion: Option<TimedPath>,
    /// For a dwell: where, and how long.
    pub q: Option<Vec<f64>>,
    pub dwell_s: f64,
}

impl Step {
    pub fn duration(&self) -> f64 {
        match &self.motion {
            Some(m) => m.duration(),
            None => self.dwell_s,
        }
    }

    fn sample(&self, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        match &self.motion {
            Some(m) => m.sample(t),
            None => {
                let q = self.q.clone().unwrap_or_default();
                let n = q.len();
                (q, vec![0.0; n], vec![0.0; n])
            }
        }
    }
}

/// A timed trajectory: steps one after another, each from rest to rest.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Trajectory {
    pub limits: Limits,
    pub steps: Vec<Step>,
}

/// One sample: time, position, velocity, acceleration, and the hole in contact (a dwell).
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub step: usize,
}

impl Trajectory {
    pub fn duration(&self) -> f64 {
        self.steps.iter().map(Step::duration).sum()
    }

    /// The step at `t` and the time within it.
    fn locate(&self, t: f64) -> (usize, f64) {
        let mut rest = t.max(0.0);
        for (k, s) in self.steps.iter().enumerate() {
            let d = s.duration();
            if rest <= d || k + 1 == self.steps.len() {
                return (k, rest.min(d));
            }
            rest -= d;
        }
        (0, 0.0)
    }

    /// `q, q̇, q̈` at `t` (held at the ends).
    pub fn sample(&self, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (k, local) = self.locate(t);
        self.steps[k].sample(local)
    }

    /// Samples every `1/rate` s from 0 until the first sample at or after the end (which holds
    /// the end, at rest).
    pub fn sampled(&self, rate: f64) -> Vec<Sample> {
        let total = self.duration();
        let count = (total * rate - 1e-9).ceil().max(0.0) as usize;
        let starts: Vec<f64> = self.steps.iter().scan(0.0, |t, s| {
            let start = *t;
            *t += s.duration();
            Some(start)
        }).collect();
        let mut index = 0;
        (0..=count)
            .map(|k| {
                let t = k as f64 / rate;
                while index + 1 < self.steps.len() && t > starts[index] + self.steps[index].duration() {
                    index += 1;
                }
                let step = &self.steps[index];
                let (q, qd, qdd) = step.sample((t - starts[index]).clamp(0.0, step.duration()));
                Sample { t, q, qd, qdd, step: index }
            })
            .collect()
    }
}

/// The largest ratio to each limit, per joint, of a trajectory sampled at 1 kHz and
/// differentiated by backward differences (as libfranka checks commanded positions), and the
/// largest excursion beyond the joint position limits (rad; 0 when inside).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LimitCheck {
    pub velocity: Vec<f64>,
    pub acceleration: Vec<f64>,
    pub jerk: Vec<f64>,
    pub position_excess: f64,
}

impl LimitCheck {
    pub fn worst(&self) -> f64 {
        self.velocity.iter().chain(&self.acceleration).chain(&self.jerk).copied().fold(0.0, f64::max)
    }

    pub fn within(&self) -> bool {
        self.worst() <= 1.0 + LIMIT_TOLERANCE && self.position_excess <= 1e-12
    }
}

/// Positions sampled every `CONTROL_PERIOD` from `q(0)` to `q(end)`, padded at rest on both
/// sides, differentiated three times by backward differences.
pub fn check_positions(positions: &[Vec<f64>], limits: &Limits, robot: Option<&Robot>) -> LimitCheck {
    let n = limits.velocity.len();
    let mut out = LimitCheck { velocity: vec![0.0; n], acceleration: vec![0.0; n], jerk: vec![0.0; n], position_excess: 0.0 };
    if positions.is_empty() {
        return out;
    }
    let mut padded: Vec<&Vec<f64>> = vec![&positions[0]; 3];
    padded.extend(positions.iter());
    padded.extend(std::iter::repeat_n(positions.last().unwrap(), 3));
    let h = CONTROL_PERIOD;
    for i in 3..padded.len() {
        for j in 0..n {
            let (p0, p1, p2, p3) = (padded[i - 3][j], padded[i - 2][j], padded[i - 1][j], padded[i][j]);
            let v = (p3 - p2) / h;
            let a = (p3 - 2.0 * p2 + p1) / (h * h);
            let jerk = (p3 - 3.0 * p2 + 3.0 * p1 - p0) / (h * h * h);
            out.velocity[j] = out.velocity[j].max(v.abs() / limits.velocity[j]);
            out.acceleration[j] = out.acceleration[j].max(a.abs() / limits.acceleration[j]);
            out.jerk[j] = out.jerk[j].max(jerk.abs() / limits.jerk[j]);
        }
    }
    if let Some(robot) = robot {
        for q in positions {
            for (j, joint) in robot.joints.iter().enumerate() {
                out.position_excess = out.position_excess.max(joint.lower - q[j]).max(q[j] - joint.upper);
            }
        }
    }
    out
}

/// The jerk bound's window: a path acceleration that changes by at most 2 a_j/|q′_j| over a
/// window of `T` gives joint jerk ≤ 2 a_j / T through the `q′ s⃛` term.
fn window(limits: &Limits) -> f64 {
    limits.acceleration.iter().zip(&limits.jerk).map(|(a, j)| 2.0 * a / j).fold(0.0, f64::max)
}

/// Grid points along `path`: `grid_per_rad` per unit of `s` on straight parts (at least 50 on
/// the whole path), 16 at least across each blend (whose curvature changes fast), 4 per knot
/// interval of a spline.
fn grid(path: &Path, grid_per_rad: f64) -> Vec<f64> {
    let total = path.length();
    let per_unit = grid_per_rad.max(50.0 / total.max(1e-12));
    let mut out = vec![0.0];
    let mut start = 0.0;
    for piece in &path.pieces {
        let len = piece.length();
        let n = match piece {
            Piece::Line { .. } => (len * per_unit).ceil() as usize,
            Piece::Blend { .. } => ((len * per_unit).ceil() as usize).max(16),
            Piece::Spline { at, .. } => ((len * per_unit).ceil() as usize).max(4 * (at.len() - 1)),
        }
        .clamp(1, 20_000);
        out.extend((1..=n).map(|k| start + len * k as f64 / n as f64));
        start += len;
    }
    *out.last_mut().unwrap() = total;
    out
}

/// The time-optimal, jerk-bounded parametrisation of `path` from rest to rest; `max_speed`
/// bounds the path speed ṡ. Not yet checked: see [`Trajectory::enforce`].
pub fn time_path(path: Path, limits: &Limits, max_speed: f64, options: &TimingOptions) -> Result<TimedPath, String> {
    let profile = topp::parametrize(&path, &limits.velocity, &limits.acceleration, Some(&limits.jerk), max_speed, &grid(&path, options.grid_per_rad));
    let timed = TimedPath::new(path, profile, window(limits));
    if !timed.duration().is_finite() || timed.duration() > 86_400.0 {
        return Err(format!("the path cannot be followed within the limits in less than a day ({} s)", timed.duration()));
    }
    Ok(timed)
}

impl Trajectory {
    /// Makes every step last a whole number of control periods (so that a controller's 1 kHz
    /// clock from the start meets every step at its own start), samples each motion every
    /// `CONTROL_PERIOD`, differentiates as libfranka does (backward differences, at rest before
    /// and after), and stretches in time each motion whose samples exceed a limit, until none
    /// does (at most 12 rounds per motion). Returns the check of the whole.
    pub fn enforce(&mut self, robot: Option<&Robot>) -> Result<LimitCheck, String> {
        use rayon::prelude::*;
        let limits = self.limits.clone();
        let n = limits.velocity.len();
        let checks: Result<Vec<LimitCheck>, String> = self
            .steps
            .par_iter_mut()
            .map(|step| {
                let Some(m) = &mut step.motion else {
                    step.dwell_s = (step.dwell_s / CONTROL_PERIOD - 1e-9).ceil().max(0.0) * CONTROL_PERIOD;
                    return Ok(LimitCheck { velocity: vec![0.0; n], acceleration: vec![0.0; n], jerk: vec![0.0; n], position_excess: 0.0 });
                };
                for _ in 0..12 {
                    m.round_to_period();
                    let check = check_positions(&m.control_positions(), &limits, robot);
                    if check.worst() <= 1.0 + LIMIT_TOLERANCE {
                        return Ok(check);
                    }
                    let stretch = check.velocity.iter().copied().chain(check.acceleration.iter().map(|r| r.sqrt())).chain(check.jerk.iter().map(|r| r.cbrt())).fold(1.0, f64::max);
                    m.scale *= stretch * (1.0 + 1e-6);
                }
                Err("the parametrisation does not come within the limits".to_string())
            })
            .collect();
        let mut out = LimitCheck { velocity: vec![0.0; n], acceleration: vec![0.0; n], jerk: vec![0.0; n], position_excess: 0.0 };
        for c in &checks? {
            for j in 0..n {
                out.velocity[j] = out.velocity[j].max(c.velocity[j]);
                out.acceleration[j] = out.acceleration[j].max(c.acceleration[j]);
                out.jerk[j] = out.jerk[j].max(c.jerk[j]);
            }
            out.position_excess = out.position_excess.max(c.position_excess);
        }
        Ok(out)
    }
}

/// A single motion through `waypoints` (blended within `options.blend_deviation`, not checked
/// for collision), timed under `limits`: the library's entry point without a cell.
pub fn parametrize(waypoints: &[Vec<f64>], limits: &Limits, options: &TimingOptions) -> Result<Trajectory, String> {
    let mut steps = Vec::new();
    for path in blended(waypoints, options.blend_deviation, 2.9, &|_| 1.0) {
        steps.push(Step { kind: StepKind::Move, hole: None, motion: Some(time_path(path, limits, f64::INFINITY, options)?), q: None, dwell_s: 0.0 });
    }
    let mut trajectory = Trajectory { limits: limits.clone(), steps };
    trajectory.enforce(None)?;
    Ok(trajectory)
}

/// How far (m) any point of the robot may be from where the chords that stand for a blend
/// put it: the chords are validated with this much clearance beyond the world's margin.
pub const BLEND_CLEARANCE: f64 = 5e-4;

/// A blended motion whose blends are certified collision-free by the final validation: each
/// blend is replaced by chords close enough that no point of the robot strays more than
/// [`BLEND_CLEARANCE`] from them (the chord's sagitta in joint space, `|q″|max Δs²/8`, times
/// the most a point moves per rad of joint motion), and the chords are validated with that
/// clearance; a rejected blend is halved, up to four times, then dropped (the motion stops at
/// that corner).
pub fn blended_checked(robot: &Robot, world: &CollisionWorld, waypoints: &[Vec<f64>], deviation: f64) -> Vec<Path> {
    let mut points: Vec<Vec<f64>> = Vec::new();
    for w in waypoints {
        if points.last().is_none_or(|p| path::distance(p, w) > 1e-12) {
            points.push(w.clone());
        }
    }
    let waypoints = &points;
    let corners = waypoints.len();
    let reach = world.shape_reach();
    let lever = (0..robot.dof()).map(|m| reach.iter().map(|r| r[m]).fold(0.0, f64::max).powi(2)).sum::<f64>().sqrt().max(1e-9);
    let tolerance = BLEND_CLEARANCE / lever;
    let mut halvings = vec![0u32; corners];
    loop {
        let scale = |k: usize| if halvings[k] > 4 { 0.0 } else { 0.5f64.powi(halvings[k] as i32) };
        let paths = blended(waypoints, deviation, 2.9, &scale);
        let mut rejected = None;
        let mut corner = 0usize;
        'outer: for p in &paths {
            for piece in &p.pieces {
                if let Piece::Blend { p: at, d1, d2, l } = piece {
                    corner = (corner + 1..corners).find(|&k| waypoints[k] == *at).unwrap_or(corner);
                    let curvature = 1.5 * path::distance(d1, d2) / (2.0 * l);
                    let step = (8.0 * tolerance / curvature.max(1e-12)).sqrt();
                    let samples = Path { pieces: vec![piece.clone()] }.samples(step);
                    if samples.windows(2).any(|w| !validate_motion_with_margin(world, robot, &w[0], &w[1], BLEND_CLEARANCE).valid) {
                        rejected = Some(corner);
                        break 'outer;
                    }
                }
            }
        }
        match rejected {
            None => return paths,
            Some(k) => halvings[k] += 1,
        }
    }
}

/// A line along a hole's axis (joint configurations, contact or standoff first) as a spline
/// parametrised by the tip's distance travelled.
pub fn line_path(robot: &Robot, line: &[Vec<f64>]) -> Option<Path> {
    let mut at = Vec::with_capacity(line.len());
    let mut knots: Vec<Vec<f64>> = Vec::with_capacity(line.len());
    let mut previous: Option<nalgebra::Vector3<f64>> = None;
    for q in line {
        let tip = forward_kinematics(robot, q).tip_position();
        match previous {
            None => at.push(0.0),
            // Knots closer than a nanometre of tip travel are one.
            Some(p) if (tip - p).norm() <= 1e-9 => continue,
            Some(p) => at.push(at.last().unwrap() + (tip - p).norm()),
        }
        knots.push(q.clone());
        previous = Some(tip);
    }
    if knots.len() < 2 {
        return None;
    }
    Some(Path { pieces: vec![spline(&at, &knots)] })
}
