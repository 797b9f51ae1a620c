//! The order of the holes and the configuration chosen at each: an open TSP through
//! the hole positions, and the exact minimum of the layered graph (RoboTSP's selection).

mod select;
mod tsp;

pub use select::{select, select_min_displacement, select_wrapped, EdgeCost, EdgeCostKind, Selection};
pub use tsp::{open_tour, tour_length};
