//! Collision-free joint motion between configurations: RRT-Connect, shortcutting, validation.

mod retreat;
mod rrt;
mod tour;

pub use retreat::{retreat, RetreatSettings};
pub use rrt::{path_length, plan_segment, shortcut, PlannerSettings, SegmentOutcome};
pub use tour::{plan_tour, Segment, SegmentCache, Selected, Selector, Tour, TourRequest};
