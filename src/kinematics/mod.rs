//! Forward kinematics, the tip Jacobian and their exact derivatives with respect to `q`.
//!
//! Everything is expressed in world axes (the robot's base frame; see `Robot`). Each joint's
//! motion is kept as a unit twist `S_i` at the world origin (`math::Motion`), which makes the
//! derivatives one cross product each: a quantity carried by body `b` changes with joint `m`
//! (`m < b`) at rate `S_m × (·)`.

mod derivatives;
mod forward;
pub mod lanes;
pub mod trig;

pub use derivatives::{tip_jacobian_contraction, tip_jacobian_derivatives, tip_pose_derivative};
pub use forward::{
    body_placements_into, forward_kinematics, forward_kinematics_by, forward_kinematics_from, tip_and_motions_by, tip_and_motions_into, tip_jacobian, Kinematics,
};
