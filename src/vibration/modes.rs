//! Natural frequencies of the impedance-controlled arm and the resonance margin.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::VibrationError;

/// `sqrt(λ_i)` of `K v = λ M v`, ascending, rad/s: with `M = L Lᵀ`, the eigenvalues of the
/// symmetric `L⁻¹ K L⁻ᵀ`.
pub fn natural_frequencies(mass: &DMatrix<f64>, stiffness: &DVector<f64>) -> Result<Vec<f64>, VibrationError> {
    let n = mass.nrows();
    let singular = || {
        // A joint with no mass or inertia behind it has a zero diagonal entry (relative to the rest).
        let scale = (0..n).map(|i| mass[(i, i)].abs()).fold(0.0, f64::max);
        VibrationError::MassSingular { joint: (0..n).find(|&i| mass[(i, i)] <= 1e-12 * scale.max(f64::MIN_POSITIVE)) }
    };
    let chol = mass.clone().cholesky().ok_or_else(singular)?;
    let l_inv = chol.l().solve_lower_triangular(&DMatrix::identity(n, n)).ok_or_else(singular)?;
    let mut a = &l_inv * DMatrix::from_diagonal(stiffness) * l_inv.transpose();
    a = (&a + a.transpose()) * 0.5;
    let mut freqs: Vec<f64> = SymmetricEigen::new(a).eigenvalues.iter().map(|l| l.max(0.0).sqrt()).collect();
    freqs.sort_by(f64::total_cmp);
    Ok(freqs)
}

/// `min_{k,i} |kω − ω_i| / ω_i` over harmonics `k = 1 … h` and modes `i`.
pub fn resonance_margin(omega: f64, harmonics: usize, natural: &[f64]) -> f64 {
    (1..=harmonics)
        .flat_map(|k| natural.iter().map(move |&wi| (k as f64 * omega - wi).abs() / wi))
        .fold(f64::INFINITY, f64::min)
}
