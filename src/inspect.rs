//! Everything `rivet inspect` reports about one configuration.

use nalgebra::{DMatrix, Matrix3, Matrix6xX, Vector3};

use crate::dynamics::mass_matrix;
use crate::kinematics::{forward_kinematics, tip_jacobian};
use crate::model::{ConfigurationError, Robot};
use crate::vibration::{band_value_at, displacement, natural_frequencies, resonance_margin, BandValue, Metric, Response, VibrationError, VibrationModel};

/// The displacement at one fundamental frequency.
#[derive(Clone, Debug)]
pub struct OmegaReport {
    pub omega: f64,
    pub response: Response,
    pub resonance_margin: f64,
    /// The band metric over `[ω(1 − b), ω(1 + b)]` for the impact and the peak metrics.
    pub band: BandReport,
}

/// The worst of a band of fundamental frequencies, per metric.
#[derive(Clone, Copy, Debug)]
pub struct BandReport {
    /// `b`.
    pub band: f64,
    pub impact: BandValue,
    pub peak: BandValue,
}

/// Kinematics, dynamics and vibration of one configuration.
#[derive(Clone, Debug)]
pub struct Inspection {
    pub q: Vec<f64>,
    pub within_limits: bool,
    pub tip_position: Vector3<f64>,
    pub tip_rotation: Matrix3<f64>,
    pub jacobian: Matrix6xX<f64>,
    pub mass_matrix: DMatrix<f64>,
    pub natural_frequencies: Vec<f64>,
    pub displacement: Vec<OmegaReport>,
}

#[derive(Debug, thiserror::Error)]
pub enum InspectError {
    #[error(transparent)]
    Configuration(#[from] ConfigurationError),
    #[error(transparent)]
    Vibration(#[from] VibrationError),
    #[error("the mass matrix is singular: joint `{0}` has no mass or inertia behind it (the natural frequencies need M⁻¹)")]
    MassSingular(String),
    #[error("omega: expected positive finite frequencies in rad/s, found {0}")]
    Omega(f64),
    #[error("omega_band: {0}")]
    Band(String),
}

/// The configuration `q` at each of `omegas`, with the band metric over `[ω(1 − band), ω(1 + band)]`.
pub fn inspect(robot: &Robot, model: &VibrationModel, q: &[f64], omegas: &[f64], band: f64) -> Result<Inspection, InspectError> {
    crate::vibration::check_band(band).map_err(InspectError::Band)?;
    robot.check_configuration(q)?;
    if let Some(&bad) = omegas.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
        return Err(InspectError::Omega(bad));
    }
    let kin = forward_kinematics(robot, q);
    let jacobian = tip_jacobian(&kin);
    let mass = mass_matrix(robot, &kin);
    let natural = natural_frequencies(&mass, &model.stiffness).map_err(|e| match e {
        VibrationError::MassSingular { joint: Some(j) } => InspectError::MassSingular(robot.joints[j].name.clone()),
        other => InspectError::Vibration(other),
    })?;
    let harmonics = model.coefficients.len();
    let displacement = omegas
        .iter()
        .map(|&omega| {
            Ok(OmegaReport {
                omega,
                response: displacement(model, &kin, &jacobian, &mass, omega)?,
                resonance_margin: resonance_margin(omega, harmonics, &natural),
                band: BandReport {
                    band,
                    impact: band_value_at(model, &kin, &jacobian, &mass, omega, band, Metric::Impact)?,
                    peak: band_value_at(model, &kin, &jacobian, &mass, omega, band, Metric::Peak)?,
                },
            })
        })
        .collect::<Result<_, VibrationError>>()?;
    Ok(Inspection {
        q: q.to_vec(),
        within_limits: robot.within_limits(q),
        tip_position: kin.tip_position(),
        tip_rotation: kin.world_from_tip.rotation,
        jacobian,
        mass_matrix: mass,
        natural_frequencies: natural,
        displacement,
    })
}
