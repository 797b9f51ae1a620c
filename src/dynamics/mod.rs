//! Joint-space mass matrix by the composite rigid body algorithm, and its exact derivatives.

mod crba;

pub use crba::{
    composite_inertias, mass_matrix, mass_matrix_derivative_contraction, mass_matrix_derivative_contraction_from, mass_matrix_derivatives,
    mass_matrix_from_composites, world_inertias,
};
