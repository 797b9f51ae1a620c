//! Backing the tool out of the structure along its own axis, the way a bar leaves a hole: the
//! narrow passage between the structure's parts that random sampling rarely finds.

use crate::collision::CollisionWorld;
use crate::ik::{project_to_hole, ProjectSettings};
use crate::kinematics::forward_kinematics_from;
use crate::model::Robot;
use crate::task::Hole;

/// How far (m) and in what steps the tool backs out.
#[derive(Clone, Debug, PartialEq)]
pub struct RetreatSettings {
    /// Default 0.4 m.
    pub distance: f64,
    /// Default 0.025 m.
    pub step: f64,
}

impl Default for RetreatSettings {
    fn default() -> Self {
        RetreatSettings { distance: 0.4, step: 0.025 }
    }
}

/// Waypoints after `q` (not included) that move the tip back along the tool axis, the axis
/// held, each reached from the one before by a valid straight joint motion. Stops where the
/// next step cannot be reached (joint limits, collision, no convergence): it may be empty.
pub fn retreat(robot: &Robot, world: &CollisionWorld, q: &[f64], settings: &RetreatSettings) -> Vec<Vec<f64>> {
    let kin = forward_kinematics_from(robot, q, world.world_from_base());
    let (tip, axis) = (kin.tip_position(), kin.tool_axis());
    let projection = ProjectSettings { max_iterations: 30, max_step: 0.2, ..Default::default() };
    let steps = (settings.distance / settings.step).round().max(1.0) as usize;
    let mut out: Vec<Vec<f64>> = Vec::with_capacity(steps);
    if !world.is_valid(robot, q) {
        return out;
    }
    for k in 1..=steps {
        let target = Hole { id: String::new(), position: tip - axis * (settings.step * k as f64), normal: -axis, group: String::new(), cluster: String::new() };
        let last = out.last().map(Vec::as_slice).unwrap_or(q);
        match project_to_hole(robot, world.world_from_base(), &target, last, &projection) {
            // `last` is valid: `q`, or a point already taken.
            Some(next) if world.is_valid(robot, &next) && world.steps_valid(robot, last, &next) => out.push(next),
            _ => break,
        }
    }
    out
}

/// Step (m) of the straight line from contact out to the standoff pose.
pub const STANDOFF_STEP: f64 = 0.002;

/// The visit's straight line at a hole: from the contact configuration `q` (included) out along
/// the tool axis to `standoff` m beyond it (included), each step a valid straight joint motion;
/// the approach is the same line reversed. `None` when the line is blocked before the standoff.
pub fn standoff_line(robot: &Robot, world: &CollisionWorld, q: &[f64], standoff: f64) -> Option<Vec<Vec<f64>>> {
    if standoff <= 0.0 {
        return Some(vec![q.to_vec()]);
    }
    let steps = (standoff / STANDOFF_STEP).ceil().max(1.0) as usize;
    let settings = RetreatSettings { distance: standoff, step: standoff / steps as f64 };
    let out = retreat(robot, world, q, &settings);
    if out.len() < steps {
        return None;
    }
    let mut line = Vec::with_capacity(steps + 1);
    line.push(q.to_vec());
    line.extend(out);
    Some(line)
}
