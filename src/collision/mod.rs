//! Collision checking of the robot against the structure and itself, with `parry3d-f64`.
//!
//! The robot's collision model comes from the URDF: meshes as their convex hulls, primitives as
//! they are, every part of every link whole (the bar's end included: at a hole the tip stands
//! on the rivet's tail, `rivet_tail` out of the surface, so it never needs to touch the
//! structure). Obstacles are the scene's boxes, cylinders,
//! spheres and triangle meshes. Queries: a configuration's validity (limits and collisions),
//! every colliding pair, the minimum clearance and its pair, and a motion's validity checked at
//! a step that moves no point of the robot more than `motion_resolution`.
//!
//! Never checked: shapes on the same rigid body; bodies joined by one joint; the root body
//! against obstacles; the pairs the task ignores.

mod bvh;
mod climb;
mod geometry;
mod obb;
mod validate;
mod world;

pub use geometry::{obstacle_shape, parry_pose, parry_rotation, robot_shapes, RobotShape};
pub use validate::{validate_motion, validate_motion_with_margin, MotionValidation};
pub use world::{Clearance, CollisionWorld, ConfigurationCheck, MotionCollision, Pair};

use crate::model::Robot;
use crate::task::Scene;

/// `[collision]` of the task file.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionSettings {
    /// How far (m) the rivet's tail stands out of the surface: at a hole the tip's target is
    /// `position + rivet_tail · normal`. Default 0.005.
    pub rivet_tail: f64,
    /// Safety margin (m): shapes closer than this count as colliding. Default 0.
    pub margin: f64,
    /// Robot–robot or robot–obstacle name pairs never checked, beside the defaults.
    pub ignore_pairs: Vec<(String, String)>,
    /// Largest motion (m) of any point of the robot between two checks of a motion. Default 0.005.
    pub motion_resolution: f64,
    /// Accept a robot without any collision geometry (it then never collides). Default false.
    pub allow_missing: bool,
}

impl Default for CollisionSettings {
    fn default() -> Self {
        CollisionSettings { rivet_tail: 0.005, margin: 0.0, ignore_pairs: Vec::new(), motion_resolution: 0.005, allow_missing: false }
    }
}

impl CollisionSettings {
    /// Checks values and names against the robot and scene: `Err((field, message))`.
    pub fn check(&self, robot: &Robot, scene: &Scene) -> Result<(), (String, String)> {
        let non_negative = |v: f64, field: &str| {
            if v.is_finite() && v >= 0.0 { Ok(()) } else { Err((field.to_string(), format!("expected a non-negative length in m, found {v}"))) }
        };
        non_negative(self.rivet_tail, "rivet_tail")?;
        non_negative(self.margin, "margin")?;
        if !(self.motion_resolution.is_finite() && self.motion_resolution > 0.0) {
            return Err(("motion_resolution".into(), format!("expected a positive length in m, found {}", self.motion_resolution)));
        }
        let is_link = |n: &str| robot.link(n).is_some();
        let is_obstacle = |n: &str| scene.obstacles.iter().any(|o| o.name == n);
        for (i, (a, b)) in self.ignore_pairs.iter().enumerate() {
            let field = format!("ignore_pairs[{i}]");
            match (is_link(a), is_link(b)) {
                (true, true) => {}
                (true, false) | (false, true) => {
                    let other = if is_link(a) { b } else { a };
                    if !is_obstacle(other) {
                        return Err((field, format!("`{other}` is neither a link of the robot nor an obstacle of the scene")));
                    }
                }
                (false, false) => {
                    let bad = if is_obstacle(a) { b } else { a };
                    return Err((field, format!("expected a robot link in the pair, found `{a}` and `{b}` (`{bad}` is not a link)")));
                }
            }
        }
        Ok(())
    }
}

/// The links of moving bodies with mass on which no link has collision geometry: invisible to
/// every check (massless frame links are left out).
pub fn links_without_geometry(robot: &Robot) -> Vec<String> {
    (1..robot.bodies.len())
        .filter(|&b| robot.bodies[b].mass > 0.0 && !robot.links.iter().any(|l| l.body == b && !l.collision.is_empty()))
        .flat_map(|b| robot.links.iter().filter(move |l| l.body == b).map(|l| l.name.clone()))
        .collect()
}

#[derive(Debug, thiserror::Error)]
pub enum CollisionError {
    #[error("the robot has no collision geometry at all: every check would pass (add <collision> elements to the URDF, or set [collision] allow_missing = true)")]
    NoGeometry,
    #[error("link `{link}`: {message}")]
    Geometry { link: String, message: String },
    #[error("obstacle `{obstacle}`: {message}")]
    Obstacle { obstacle: String, message: String },
}
