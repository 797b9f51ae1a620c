//! Collision-free joint motion between configurations: RRT-Connect, shortcutting, validation.

mod rrt;
mod tour;

pub use rrt::{path_length, plan_segment, shortcut, PlannerSettings, SegmentOutcome};
pub use tour::{plan_tour, Segment, Selected, Selector, Tour, TourRequest};
