//! Reaching a hole: the 5-DoF task (tip on the hole, tool axis along −normal, roll free).

mod project;

pub use project::{hole_error, project_to_hole, ProjectSettings};
