//! Collision-free joint motion between configurations: RRT-Connect, shortcutting, validation.
//!
//! Every visit of a hole is a standoff pose on the hole's axis, a straight approach along the
//! axis to contact, the contact, and the same line back out; the joint-space motions join
//! standoffs, never contact poses.

mod retreat;
mod rrt;
mod tour;

pub use retreat::{retreat, standoff_line, RetreatSettings, STANDOFF_STEP};
pub use rrt::{path_length, plan_segment, shortcut, FailureKind, PlannerSettings, SegmentFailure, SegmentOutcome};
pub use tour::{plan_tour, Segment, SegmentPart, FINISH, SegmentCache, Selected, Selector, SelectorKind, Tour, TourRequest};
