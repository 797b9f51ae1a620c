//! rivet: vibration-aware robot configurations and task planning for robotic riveting.
//!
//! Data flows one way: robot model → kinematics and dynamics → vibration analysis. See
//! `ARCHITECTURE.md` for the layout. The library never prints and never exits.

pub mod collision;
pub mod dynamics;
pub mod ik;
pub mod inspect;
pub mod kinematics;
pub mod math;
pub mod mesh;
pub mod model;
pub mod output;
pub mod pipeline;
pub mod plan;
pub mod report;
pub mod sequence;
pub mod station;
pub mod task;
pub mod timing;
pub mod vibration;

pub use pipeline::{Cell, Error, Library, Plan, Study, StudyResults};
