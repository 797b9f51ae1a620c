//! Configurations per hole: the 5-DoF task, the Before population, the After
//! optimisation in fast mode (manifold cover + null-space descent) and faithful mode (the
//! authors' Adam), the library and Table I.

pub mod adam;
mod batch;
mod fast;
mod faithful;
pub mod library;
mod near;
mod optimize;
mod problem;
mod project;
mod reach;
mod table;

pub use batch::{ProjectionKernel, Projections};
pub use faithful::{adam_after, adam_after_all, cost_gradient};
pub use fast::{descend, descend_all, descend_with, distance};
pub use library::{omega_key, parse_library, parse_library_for_planning, After, Dropped, HoleResult, HoleStatus, LibraryError, OmegaSolutions, ParsedLibrary, Origin, OriginKind, Solution};
pub use optimize::{optimize_hole, optimize_hole_for, optimize_holes, optimize_holes_for, random_configuration, Mode, RunSettings};
pub use problem::{check_radius, sensitivity_band, HoleProblem, Problem, Rejection, Robustness};
pub use reach::{reachability, Reachability};
pub use project::{hole_error, project_to_hole, ProjectSettings};
pub use table::{median, paper_reduction, table_one, TableCell};
