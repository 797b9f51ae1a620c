//! Settings of the vibration model, as the user gives them, and resolved for one robot.

use nalgebra::{DVector, Vector3};

/// Which displacement is minimised and reported as `d`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Metric {
    /// `‖x(0)‖`, the tip displacement at the instant of impact (the authors' definition).
    #[default]
    Impact,
    /// `max_t ‖x(t)‖` over one period of the force.
    Peak,
}

impl Metric {
    pub fn name(self) -> &'static str {
        match self {
            Metric::Impact => "impact",
            Metric::Peak => "peak",
        }
    }
}

/// Diagonal joint gains: one value for every joint, or one per joint.
#[derive(Clone, Debug, PartialEq)]
pub enum Gains {
    Uniform(f64),
    PerJoint(Vec<f64>),
}

impl Gains {
    fn resolve(&self, field: &'static str, dof: usize) -> Result<DVector<f64>, SettingsError> {
        let values = match self {
            Gains::Uniform(v) => vec![*v; dof],
            Gains::PerJoint(v) if v.len() == dof => v.clone(),
            Gains::PerJoint(v) => {
                return Err(SettingsError::new(field, format!("expected {dof} values (one per joint) or a single value, found {}", v.len())));
            }
        };
        if let Some(i) = values.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(SettingsError::new(field, format!("expected positive finite values, found {} for joint {}", values[i], i + 1)));
        }
        Ok(DVector::from_vec(values))
    }
}

/// The vibration model as configured; [`VibrationSettings::resolve`] checks it against a robot.
#[derive(Clone, Debug, PartialEq)]
pub struct VibrationSettings {
    /// Joint stiffness `K`, N·m/rad (N/m for prismatic joints). Default `1e5` for every joint.
    pub stiffness: Gains,
    /// Joint damping `C`, N·m·s/rad. Default `0.06` for every joint.
    pub damping: Gains,
    /// Pulse amplitude `Fm`, N. Default 550.
    pub amplitude: f64,
    /// Duty cycle `D` of the pulse train, in (0, 1); 0.5 is a square wave. Default 0.08.
    pub duty: f64,
    /// Number of harmonics `h` (k = 1 … h), ≥ 1. Default 9.
    pub harmonics: usize,
    /// Rows of the response: 3 = tip position, 6 = position and rotation. Default 3.
    pub rows: usize,
    /// Default `impact`.
    pub metric: Metric,
    /// Force direction `u` in world axes (normalised); `None` = the tip frame's +z. Default None.
    pub force_direction: Option<[f64; 3]>,
    /// `b`: `d` is the largest displacement over ω' ∈ [ω(1 − b), ω(1 + b)], `0 ≤ b < 1`.
    /// Default 0 (`d` at ω).
    pub omega_band: f64,
}

impl Default for VibrationSettings {
    fn default() -> Self {
        VibrationSettings {
            stiffness: Gains::Uniform(1e5),
            damping: Gains::Uniform(0.06),
            amplitude: 550.0,
            duty: 0.08,
            harmonics: 9,
            rows: 3,
            metric: Metric::Impact,
            force_direction: None,
            omega_band: 0.0,
        }
    }
}

/// A setting that cannot be used, with the field it is about.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{field}: {message}")]
pub struct SettingsError {
    pub field: &'static str,
    pub message: String,
}

impl SettingsError {
    pub fn new(field: &'static str, message: impl Into<String>) -> Self {
        SettingsError { field, message: message.into() }
    }
}

/// The vibration model resolved for a robot with `dof` joints.
#[derive(Clone, Debug, PartialEq)]
pub struct VibrationModel {
    pub stiffness: DVector<f64>,
    pub damping: DVector<f64>,
    /// `a_k`, k = 1 … h (index k − 1), N.
    pub coefficients: Vec<f64>,
    pub rows: usize,
    pub metric: Metric,
    pub force_direction: Option<Vector3<f64>>,
    pub settings: VibrationSettings,
}

impl VibrationModel {
    /// The model with its force direction (world axes) turned into the frame of a robot base
    /// placed at `world_from_base`: the frame `d` is evaluated in.
    pub fn in_base(&self, world_from_base: &crate::math::Pose) -> VibrationModel {
        let mut model = self.clone();
        model.force_direction = self.force_direction.map(|u| world_from_base.rotation.transpose() * u);
        model
    }
}

impl VibrationSettings {
    pub fn resolve(&self, dof: usize) -> Result<VibrationModel, SettingsError> {
        let stiffness = self.stiffness.resolve("stiffness", dof)?;
        let damping = self.damping.resolve("damping", dof)?;
        if !(self.amplitude.is_finite() && self.amplitude > 0.0) {
            return Err(SettingsError::new("amplitude", format!("expected a positive force in N, found {}", self.amplitude)));
        }
        if !(self.duty > 0.0 && self.duty < 1.0) {
            return Err(SettingsError::new("duty", format!("expected a duty cycle strictly between 0 and 1, found {}", self.duty)));
        }
        if self.harmonics == 0 {
            return Err(SettingsError::new("harmonics", "expected at least 1 harmonic, found 0"));
        }
        if self.rows != 3 && self.rows != 6 {
            return Err(SettingsError::new("rows", format!("expected 3 (position) or 6 (position and rotation), found {}", self.rows)));
        }
        let force_direction = match self.force_direction {
            None => None,
            Some(v) => {
                let v = Vector3::from(v);
                let norm = v.norm();
                if !(norm.is_finite() && norm > 0.0) {
                    return Err(SettingsError::new("force_direction", format!("expected a non-zero finite vector, found [{}, {}, {}]", v.x, v.y, v.z)));
                }
                Some(v / norm)
            }
        };
        check_band(self.omega_band).map_err(|m| SettingsError::new("omega_band", m))?;
        let coefficients = (1..=self.harmonics).map(|k| pulse_coefficient(self.amplitude, self.duty, k)).collect();
        Ok(VibrationModel { stiffness, damping, coefficients, rows: self.rows, metric: self.metric, force_direction, settings: self.clone() })
    }
}

/// A band `b` of the band metric: `0 ≤ b < 1`, else what was expected.
pub fn check_band(b: f64) -> Result<(), String> {
    if b.is_finite() && (0.0..1.0).contains(&b) { Ok(()) } else { Err(format!("expected a relative band b with 0 ≤ b < 1 (ω' from ω(1 − b) to ω(1 + b)), found {b}")) }
}

/// Cosine coefficient `a_k = 2 Fm sin(πkD)/(πk)` of a pulse train about the pulse centre.
pub fn pulse_coefficient(amplitude: f64, duty: f64, k: usize) -> f64 {
    let k = k as f64;
    2.0 * amplitude * (std::f64::consts::PI * k * duty).sin() / (std::f64::consts::PI * k)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series must rebuild the pulse train: at the pulse centre the sum of all harmonics plus
    /// the mean `Fm D` is `Fm`; half a period away it is 0.
    #[test]
    fn coefficients_rebuild_the_pulse_train() {
        let (fm, d) = (550.0, 0.08);
        let sum = |phase: f64| -> f64 {
            fm * d + (1..200_000).map(|k| pulse_coefficient(fm, d, k) * (k as f64 * phase).cos()).sum::<f64>()
        };
        assert!((sum(0.0) - fm).abs() < 0.5, "{}", sum(0.0));
        assert!(sum(std::f64::consts::PI).abs() < 0.5, "{}", sum(std::f64::consts::PI));
    }

    #[test]
    fn wrong_length_stiffness_names_the_field() {
        let s = VibrationSettings { stiffness: Gains::PerJoint(vec![1.0; 3]), ..Default::default() };
        let e = s.resolve(7).unwrap_err();
        assert_eq!(e.field, "stiffness");
        let s = VibrationSettings { damping: Gains::Uniform(-1.0), ..Default::default() };
        assert_eq!(s.resolve(7).unwrap_err().field, "damping");
        let s = VibrationSettings { force_direction: Some([0.0; 3]), ..Default::default() };
        assert_eq!(s.resolve(7).unwrap_err().field, "force_direction");
    }
}
