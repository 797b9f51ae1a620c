//! The vibration model: frequency response of the impedance-controlled arm to the
//! hammer's periodic force, the tip displacement (`impact` and `peak` metrics) with its exact
//! gradient, and the natural frequencies.
//!
//! `H(ω) = J (K − ω² M + jωC)⁻¹ Jᵀ` (paper eq. 3–4 with the first factor corrected to `J`).
//! The force is the cosine series of a rectangular pulse train about the pulse centre,
//! `a_k = 2 Fm sin(πkD)/(πk)`, `k = 1 … h`, acting along `u` at the tip with no torque.

mod band;
mod gradient;
pub(crate) mod kernel;
pub(crate) mod lanes;
mod linalg;
mod modes;
mod response;
mod settings;

pub(crate) use band::{band_gradient_with_kernel_given, band_value_given, band_value_with_kernel_given};
pub(crate) use response::force_direction;
pub use band::{band_gradient, band_gradient_with_kernel, band_limits, band_value, band_value_at, band_value_with_kernel, response_curve, response_frequencies, BandValue};
pub use gradient::{displacement_gradient, displacement_gradient_general, Gradient};
pub use kernel::{Evaluation, ImpactKernel, KernelConfiguration, Simd, MAX_HARMONICS};
pub use lanes::OperationCounts;
pub use modes::{natural_frequencies, resonance_margin};
pub use response::{displacement, impact, Response};
pub use settings::{check_band, Gains, Metric, SettingsError, VibrationModel, VibrationSettings};

/// A numerical failure of the model at one configuration.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum VibrationError {
    /// The mass matrix is singular: `joint` (an index; `None` when no single joint is to blame)
    /// has no mass or inertia behind it.
    #[error("the mass matrix is singular{}", match joint { Some(j) => format!(": joint {j} (0-based) moves no mass or inertia"), None => String::new() })]
    MassSingular { joint: Option<usize> },
    #[error("K − ω²M + jωC is singular at harmonic {harmonic} of ω = {omega} rad/s")]
    Singular { harmonic: usize, omega: f64 },
}
