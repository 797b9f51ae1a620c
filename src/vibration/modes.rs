//! Natural frequencies of the impedance-controlled arm and the resonance margin.

use nalgebra::{DMatrix, DVector};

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
    let mut freqs: Vec<f64> = reduced(&l_inv, stiffness).symmetric_eigenvalues().iter().map(|l| l.max(0.0).sqrt()).collect();
    freqs.sort_by(f64::total_cmp);
    Ok(freqs)
}

/// The symmetric `L⁻¹ K L⁻ᵀ` (symmetrised to rounding).
fn reduced(l_inv: &DMatrix<f64>, stiffness: &DVector<f64>) -> DMatrix<f64> {
    let a = l_inv * DMatrix::from_diagonal(stiffness) * l_inv.transpose();
    (&a + a.transpose()) * 0.5
}

/// `min_{k,i} |kω − ω_i| / ω_i` over harmonics `k = 1 … h` and modes `i`.
pub fn resonance_margin(omega: f64, harmonics: usize, natural: &[f64]) -> f64 {
    (1..=harmonics)
        .flat_map(|k| natural.iter().map(move |&wi| (k as f64 * omega - wi).abs() / wi))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    /// The eigenvalues alone are those of the full decomposition (with its eigenvectors), to the
    /// bit: the same rotations on the diagonal, without accumulating them.
    #[test]
    fn the_eigenvalues_alone_are_those_of_the_full_decomposition() {
        let robot = crate::model::panda("bar_tip").unwrap();
        let model = crate::vibration::VibrationSettings::default().resolve(7).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for _ in 0..300 {
            let q = crate::ik::random_configuration(&robot, &mut rng);
            let mass = crate::dynamics::mass_matrix(&robot, &crate::kinematics::forward_kinematics(&robot, &q));
            let l_inv = mass.clone().cholesky().unwrap().l().solve_lower_triangular(&DMatrix::identity(7, 7)).unwrap();
            let mut full: Vec<f64> = nalgebra::SymmetricEigen::new(reduced(&l_inv, &model.stiffness)).eigenvalues.iter().map(|l| l.max(0.0).sqrt()).collect();
            full.sort_by(f64::total_cmp);
            let ours = natural_frequencies(&mass, &model.stiffness).unwrap();
            assert_eq!(ours.iter().map(|w| w.to_bits()).collect::<Vec<_>>(), full.iter().map(|w| w.to_bits()).collect::<Vec<_>>(), "at {q:?}");
            assert!(ours.windows(2).all(|w| w[0] <= w[1]) && ours[0] > 0.0);
        }
    }
}
