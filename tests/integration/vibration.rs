//! The vibration model against a slow twin written from the formula with nalgebra's own complex
//! LU (no code shared with the fast path beyond J and M), and its invariants.

use crate::common;

use std::f64::consts::PI;

use common::{libfranka_six_rows, random_configurations, twin_phasors, twin_x};
use nalgebra::{DMatrix, DVector};
use rivet::dynamics::mass_matrix;
use rivet::kinematics::{forward_kinematics, tip_jacobian};
use rivet::model::panda;
use rivet::vibration::{displacement, natural_frequencies, resonance_margin, Gains, VibrationSettings};

fn check_against_twin(settings: VibrationSettings, seed: u64) {
    let robot = panda("bar_tip").unwrap();
    let model = settings.resolve(7).unwrap();
    for q in random_configurations(&robot, 6, seed) {
        let kin = forward_kinematics(&robot, &q);
        let (j, m) = (tip_jacobian(&kin), mass_matrix(&robot, &kin));
        for omega in [70.0, 100.0, 150.0] {
            let fast = displacement(&model, &kin, &j, &m, omega).unwrap();
            let phasors = twin_phasors(&settings, &q, omega);
            let x0 = twin_x(&phasors, 0.0);
            assert!((fast.impact - x0.norm()).abs() <= 1e-10 * x0.norm(), "impact {} vs twin {}", fast.impact, x0.norm());
            // Brute-force peak: 20 000 samples per period bound it from below; the refined
            // peak may only exceed the best sample by the sampling error.
            let samples = 20_000;
            let brute = (0..samples).map(|i| twin_x(&phasors, 2.0 * PI * i as f64 / samples as f64).norm()).fold(0.0, f64::max);
            assert!(fast.peak >= brute * (1.0 - 1e-10), "peak {} below brute force {}", fast.peak, brute);
            assert!(fast.peak <= brute * (1.0 + 1e-4), "peak {} far above brute force {}", fast.peak, brute);
            let at_phase = twin_x(&phasors, fast.peak_phase).norm();
            assert!((at_phase - fast.peak).abs() <= 1e-10 * fast.peak, "peak_phase gives {at_phase}, peak {}", fast.peak);
            assert!(fast.peak >= fast.impact);
        }
    }
}

#[test]
fn proportional_damping_path_matches_the_twin() {
    check_against_twin(VibrationSettings::default(), 21);
}

#[test]
fn general_damping_path_matches_the_twin() {
    check_against_twin(libfranka_six_rows(), 22);
    // Light, uneven damping: sharp resonances through the LU path.
    let light = VibrationSettings { damping: Gains::PerJoint(vec![0.06, 0.05, 0.07, 0.06, 0.04, 0.06, 0.08]), ..Default::default() };
    check_against_twin(light, 23);
}

#[test]
fn force_direction_sign_changes_no_displacement() {
    let robot = panda("bar_tip").unwrap();
    let q = &random_configurations(&robot, 1, 24)[0];
    let kin = forward_kinematics(&robot, q);
    let (j, m) = (tip_jacobian(&kin), mass_matrix(&robot, &kin));
    let up = VibrationSettings { force_direction: Some([0.2, 0.3, 0.9]), ..Default::default() }.resolve(7).unwrap();
    let down = VibrationSettings { force_direction: Some([-0.2, -0.3, -0.9]), ..Default::default() }.resolve(7).unwrap();
    let (a, b) = (displacement(&up, &kin, &j, &m, 70.0).unwrap(), displacement(&down, &kin, &j, &m, 70.0).unwrap());
    assert!((a.impact - b.impact).abs() <= 1e-15 * a.impact);
    assert!((a.peak - b.peak).abs() <= 1e-12 * a.peak);
    assert!((a.impact_vector + b.impact_vector).norm() <= 1e-15 * a.impact);
}

#[test]
fn six_rows_never_report_less_than_three() {
    let robot = panda("bar_tip").unwrap();
    let three = VibrationSettings::default().resolve(7).unwrap();
    let six = VibrationSettings { rows: 6, ..Default::default() }.resolve(7).unwrap();
    for q in random_configurations(&robot, 20, 25) {
        let kin = forward_kinematics(&robot, &q);
        let (j, m) = (tip_jacobian(&kin), mass_matrix(&robot, &kin));
        let (a, b) = (displacement(&three, &kin, &j, &m, 100.0).unwrap(), displacement(&six, &kin, &j, &m, 100.0).unwrap());
        assert!(b.impact >= a.impact);
        let same = (a.impact_vector.clone() - b.impact_vector.rows(0, 3)).norm();
        assert!(same <= 1e-14 * a.impact, "position rows are the same");
    }
}

#[test]
fn natural_frequencies_solve_the_generalised_eigenproblem() {
    let robot = panda("bar_tip").unwrap();
    let k = DVector::from_vec(vec![600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0]);
    for q in random_configurations(&robot, 20, 26) {
        let m = mass_matrix(&robot, &forward_kinematics(&robot, &q));
        let freqs = natural_frequencies(&m, &k).unwrap();
        assert!(freqs.windows(2).all(|w| w[0] <= w[1]), "ascending");
        for w in &freqs {
            // det(K − ω² M) = 0 at each natural frequency: K − ω²M has a zero eigenvalue.
            let a = DMatrix::from_diagonal(&k) - &m * (w * w);
            let smallest = a.symmetric_eigen().eigenvalues.iter().fold(f64::INFINITY, |s, v| s.min(v.abs()));
            assert!(smallest <= 1e-9 * k.max(), "ω = {w}: smallest |eig| {smallest}");
        }
        let margin = resonance_margin(70.0, 9, &freqs);
        let brute = (1..=9).flat_map(|h| freqs.iter().map(move |&f| ((h as f64 * 70.0 - f) / f).abs())).fold(f64::INFINITY, f64::min);
        assert_eq!(margin, brute);
    }
}
