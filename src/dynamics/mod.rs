//! Joint-space mass matrix by the composite rigid body algorithm, and its exact derivatives.

mod crba;

pub use crba::{mass_matrix, mass_matrix_derivative_contraction, mass_matrix_derivatives, world_inertias};
