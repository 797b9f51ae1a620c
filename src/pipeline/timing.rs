//! Timing a plan: its steps (retreat, move, approach, dwell per hole) as one trajectory, and
//! the seconds per hole that a plan records.

use serde::{Deserialize, Serialize};

use super::cell::Cell;
use super::plan::{Plan, SegmentStatus};
use super::Error;
use crate::task::JointValues;
use crate::timing::{blended_checked, line_path, time_path, LimitCheck, Limits, Step, StepKind, TimingOptions, Trajectory, PANDA_ACCELERATION, PANDA_JERK};

/// Seconds of one hole's visit: the move to it, the approach, the dwell, the retreat out.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct HoleTiming {
    pub hole: String,
    pub move_s: f64,
    pub approach_s: f64,
    pub dwell_s: f64,
    pub retreat_s: f64,
}

/// A plan's timing: per hole, the tour's total, what each kind of step takes, and the
/// trajectory's largest ratio to each limit per joint at 1 kHz.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanTiming {
    pub holes: Vec<HoleTiming>,
    /// The move after the last hole (back to the finish), s.
    pub final_move_s: f64,
    pub total_s: f64,
    pub move_s: f64,
    pub approach_s: f64,
    pub dwell_s: f64,
    pub retreat_s: f64,
    /// Over the time-optimal durations under velocity and acceleration alone: what the jerk
    /// bound and the stretches after the 1 kHz check add, s.
    pub jerk_cost_s: f64,
    pub limits: Limits,
    pub check: LimitCheck,
}

/// Franka's velocity limits of the Panda's joints, rad/s (its datasheet, as its URDF gives them).
const PANDA_VELOCITY: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];

/// A Franka Panda, from wherever it was loaded: seven joints named `panda_joint1` … `panda_joint7`
/// with Franka's velocity limits. Its acceleration and jerk limits are then Franka's datasheet's
/// (a URDF has no field for them).
pub fn is_franka_panda(robot: &crate::model::Robot) -> bool {
    robot.joints.len() == 7 && robot.joints.iter().enumerate().all(|(k, j)| j.name == format!("panda_joint{}", k + 1) && j.velocity_limit == PANDA_VELOCITY[k])
}

impl Cell {
    /// The joint limits of timed trajectories: `[limits]`, else the URDF's velocity and, for
    /// a Franka Panda (embedded or loaded from a file, see [`is_franka_panda`]), Franka's
    /// acceleration and jerk; all scaled by `[limits] scale`.
    pub fn limits(&self) -> Result<Limits, Error> {
        let robot = &self.task.robot;
        let l = &self.task.limits;
        let n = robot.dof();
        let panda = is_franka_panda(robot);
        let velocity = match &l.velocity {
            Some(v) => v.values(n),
            None => {
                if let Some(j) = robot.joints.iter().find(|j| !(j.velocity_limit.is_finite() && j.velocity_limit > 0.0)) {
                    return Err(Error::invalid("limits.velocity", format!("joint `{}` has no velocity limit in {} (`<limit velocity=…>`); give `[limits] velocity` in the task", j.name, robot.source)));
                }
                robot.joints.iter().map(|j| j.velocity_limit).collect()
            }
        };
        let given = |v: &Option<JointValues>, field: &str, panda_values: &[f64; 7]| -> Result<Vec<f64>, Error> {
            match v {
                Some(v) => Ok(v.values(n)),
                None if panda => Ok(panda_values.to_vec()),
                None => Err(Error::invalid(field, format!("not given, and {} has no default (first joint `{}`): give `[{}` in the task", robot.source, robot.joints[0].name, field.replacen('.', "] ", 1)))),
            }
        };
        let acceleration = given(&l.acceleration, "limits.acceleration", &PANDA_ACCELERATION)?;
        let jerk = given(&l.jerk, "limits.jerk", &PANDA_JERK)?;
        let s = l.scale;
        Ok(Limits { velocity: velocity.iter().map(|v| v * s).collect(), acceleration: acceleration.iter().map(|v| v * s).collect(), jerk: jerk.iter().map(|v| v * s).collect() })
    }

    pub fn timing_options(&self) -> TimingOptions {
        TimingOptions { blend_deviation: self.task.timing.blend_deviation, approach_speed: self.task.cell.approach_speed, dwell_s: self.task.cell.dwell_s, ..Default::default() }
    }

    /// The plan as a timed trajectory: per segment the retreat out of the hole it starts at and
    /// the approach into the next, along the holes' axes at `[cell] approach_speed`, the motion
    /// between standoffs blended (blends certified by the final validation) and time-optimal,
    /// and `[cell] dwell_s` in contact; with the seconds per hole.
    pub fn time_plan(&self, plan: &Plan) -> Result<(Trajectory, PlanTiming), Error> {
        let limits = self.limits()?;
        let options = self.timing_options();
        let robot = &self.task.robot;
        if let Some(s) = plan.segments.iter().find(|s| s.status == SegmentStatus::Failed) {
            return Err(Error::Failed(format!("segment {} → {} has no motion: a plan with failed segments cannot be timed", s.from, s.to)));
        }
        let fail = |what: String| move |e: String| Error::Failed(format!("{what}: {e}"));
        let mut steps: Vec<Step> = Vec::new();
        // A tour without a start begins in contact at its first hole: that hole is worked first.
        if let (None, Some(first), Some(seg)) = (&plan.start, plan.order.first(), plan.segments.first()) {
            if &seg.from == first {
                let contact = seg.retreat.first().cloned().or_else(|| seg.motion.first().cloned()).unwrap_or_default();
                steps.push(Step { kind: StepKind::Dwell, hole: Some(first.clone()), motion: None, q: Some(contact), dwell_s: options.dwell_s });
            }
        }
        if !self.stations.is_empty() && plan.stations.iter().map(|s| s.segments).sum::<usize>() != plan.segments.len() {
            return Err(Error::Format(format!("the plan: stations: its parts hold {} segments of {}: a plan of this task's stations is needed", plan.stations.iter().map(|s| s.segments).sum::<usize>(), plan.segments.len())));
        }
        for (j, seg) in plan.segments.iter().enumerate() {
            // Each station's motions are certified in its own cell (the base where it stands).
            let world = match plan.station_of_segment(j) {
                Some(k) => &self.stations.get(k).ok_or_else(|| Error::Format(format!("the plan: stations[{k}]: the task has {} stations", self.stations.len())))?.world,
                None => &self.world,
            };
            let to_hole = plan.order.contains(&seg.to).then(|| seg.to.clone());
            if let Some(path) = line_path(robot, &seg.retreat) {
                let motion = time_path(path, &limits, options.approach_speed, &options).map_err(fail(format!("retreat from {}", seg.from)))?;
                steps.push(Step { kind: StepKind::Retreat, hole: Some(seg.from.clone()), motion: Some(motion), q: None, dwell_s: 0.0 });
            }
            for path in blended_checked(robot, world, &seg.motion, options.blend_deviation) {
                let motion = time_path(path, &limits, f64::INFINITY, &options).map_err(fail(format!("motion {} → {}", seg.from, seg.to)))?;
                steps.push(Step { kind: StepKind::Move, hole: to_hole.clone(), motion: Some(motion), q: None, dwell_s: 0.0 });
            }
            if let Some(path) = line_path(robot, &seg.approach) {
                let motion = time_path(path, &limits, options.approach_speed, &options).map_err(fail(format!("approach to {}", seg.to)))?;
                steps.push(Step { kind: StepKind::Approach, hole: to_hole.clone(), motion: Some(motion), q: None, dwell_s: 0.0 });
            }
            if to_hole.is_some() {
                let contact = seg.approach.last().cloned().or_else(|| seg.motion.last().cloned()).unwrap_or_default();
                steps.push(Step { kind: StepKind::Dwell, hole: to_hole.clone(), motion: None, q: Some(contact), dwell_s: options.dwell_s });
            }
        }
        let mut trajectory = Trajectory { limits: limits.clone(), steps };
        let check = trajectory.enforce(Some(robot)).map_err(Error::Failed)?;
        let mut timing = summarise(plan, &trajectory, &limits);
        timing.check = check;
        Ok((trajectory, timing))
    }
}

fn summarise(plan: &Plan, trajectory: &Trajectory, limits: &Limits) -> PlanTiming {
    let mut holes: Vec<HoleTiming> = plan.order.iter().map(|h| HoleTiming { hole: h.clone(), ..Default::default() }).collect();
    let mut timing = PlanTiming { limits: limits.clone(), ..Default::default() };
    for step in &trajectory.steps {
        let d = step.duration();
        if let Some(m) = &step.motion {
            timing.jerk_cost_s += d - m.optimal_duration();
        }
        let entry = step.hole.as_ref().and_then(|h| holes.iter_mut().find(|x| &x.hole == h));
        match (step.kind, entry) {
            (StepKind::Move, Some(e)) => e.move_s += d,
            (StepKind::Move, None) => timing.final_move_s += d,
            (StepKind::Approach, Some(e)) => e.approach_s += d,
            (StepKind::Dwell, Some(e)) => e.dwell_s += d,
            (StepKind::Retreat, Some(e)) => e.retreat_s += d,
            _ => {}
        }
        match step.kind {
            StepKind::Move => timing.move_s += d,
            StepKind::Approach => timing.approach_s += d,
            StepKind::Dwell => timing.dwell_s += d,
            StepKind::Retreat => timing.retreat_s += d,
        }
    }
    timing.total_s = trajectory.duration();
    timing.holes = holes;
    timing
}

/// The trajectory sampled at `rate` as CSV: `t`, the joints' positions, velocities and
/// accelerations, the step's kind (`move`, `approach`, `dwell`, `retreat`) and the hole it
/// belongs to (`step_hole`), and `hole`: the hole in contact (dwell rows), empty between holes.
pub fn timed_csv(robot: &crate::model::Robot, trajectory: &Trajectory, rate: f64) -> String {
    let names = robot.joint_names();
    let mut out = String::from("t");
    for prefix in ["", "qd_", "qdd_"] {
        for n in &names {
            out += &format!(",{prefix}{n}");
        }
    }
    out += ",step,step_hole,hole\n";
    for s in trajectory.sampled(rate) {
        out += &format!("{:?}", s.t);
        for v in s.q.iter().chain(&s.qd).chain(&s.qdd) {
            out += &format!(",{v:?}");
        }
        let step = &trajectory.steps[s.step];
        let kind = serde_json::to_value(step.kind).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default();
        let at = step.hole.as_deref().unwrap_or("");
        let contact = if step.kind == crate::timing::StepKind::Dwell { at } else { "" };
        out += &format!(",{kind},{at},{contact}\n");
    }
    out
}
