//! Exact derivatives against central finite differences, and the invariants of M.

use crate::common;

use common::{assert_close, central_difference, libfranka_six_rows, random_configurations};
use rivet::dynamics::{mass_matrix, mass_matrix_derivatives};
use rivet::kinematics::{forward_kinematics, tip_jacobian, tip_jacobian_derivatives, tip_pose_derivative};
use rivet::model::{panda, Robot};
use rivet::vibration::{displacement, displacement_gradient, Metric, VibrationSettings};

const H: f64 = 1e-6;

fn robot() -> Robot {
    panda("bar_tip").unwrap()
}

#[test]
fn jacobian_is_the_derivative_of_forward_kinematics() {
    let robot = robot();
    for q in random_configurations(&robot, 20, 1) {
        let kin = forward_kinematics(&robot, &q);
        let jac = tip_jacobian(&kin);
        for m in 0..robot.dof() {
            let position = |q: &[f64]| forward_kinematics(&robot, q).tip_position().as_slice().to_vec();
            let dp = central_difference(&position, &q, m, H);
            assert_close(&format!("J_v column {m}"), jac.fixed_view::<3, 1>(0, m).as_slice(), &dp, 1e-7, 1e-3);
            // Angular velocity from dR Rᵀ = [ω]×.
            let rotation = |q: &[f64]| forward_kinematics(&robot, q).world_from_tip.rotation.as_slice().to_vec();
            let dr = nalgebra::Matrix3::from_column_slice(&central_difference(&rotation, &q, m, H));
            let w = dr * kin.world_from_tip.rotation.transpose();
            let omega = [w[(2, 1)], w[(0, 2)], w[(1, 0)]];
            assert_close(&format!("J_w column {m}"), jac.fixed_view::<3, 1>(3, m).as_slice(), &omega, 1e-7, 1.0);
            let (dp_exact, dr_exact) = tip_pose_derivative(&kin, m);
            assert_close("tip position derivative", dp_exact.as_slice(), &dp, 1e-7, 1e-3);
            assert_close("tip rotation derivative", dr_exact.as_slice(), dr.as_slice(), 1e-7, 1.0);
        }
    }
}

#[test]
fn jacobian_derivatives_match_finite_differences() {
    let robot = robot();
    let jacobian = |q: &[f64]| tip_jacobian(&forward_kinematics(&robot, q)).as_slice().to_vec();
    for q in random_configurations(&robot, 20, 2) {
        let exact = tip_jacobian_derivatives(&forward_kinematics(&robot, &q));
        for (m, d) in exact.iter().enumerate() {
            assert_close(&format!("dJ/dq{m}"), d.as_slice(), &central_difference(&jacobian, &q, m, H), 1e-7, 1e-2);
        }
    }
}

#[test]
fn mass_matrix_derivatives_match_finite_differences() {
    let robot = robot();
    let mass = |q: &[f64]| mass_matrix(&robot, &forward_kinematics(&robot, q)).as_slice().to_vec();
    for q in random_configurations(&robot, 20, 3) {
        let exact = mass_matrix_derivatives(&robot, &forward_kinematics(&robot, &q));
        for (m, d) in exact.iter().enumerate() {
            assert_close(&format!("dM/dq{m}"), d.as_slice(), &central_difference(&mass, &q, m, H), 1e-7, 0.1);
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let robot = robot();
    for q in random_configurations(&robot, 200, 4) {
        let m = mass_matrix(&robot, &forward_kinematics(&robot, &q));
        assert_eq!(m, m.transpose(), "M must be exactly symmetric");
        let eig = m.symmetric_eigen().eigenvalues;
        assert!(eig.min() > 0.0, "M not positive definite at {q:?}: {eig}");
    }
}

fn check_gradient(settings: VibrationSettings, metric: Metric, seed: u64) {
    let robot = robot();
    let model = settings.resolve(robot.dof()).unwrap();
    for omega in [70.0, 100.0, 150.0] {
        for q in random_configurations(&robot, 8, seed) {
            let g = displacement_gradient(&robot, &model, &q, omega, metric).unwrap();
            let value = |q: &[f64]| vec![displacement_gradient(&robot, &model, q, omega, metric).unwrap().value];
            let fd: Vec<f64> = (0..robot.dof()).map(|m| central_difference(&value, &q, m, 1e-7)[0]).collect();
            assert_close(&format!("∂d/∂q ({metric:?}, ω={omega}, q={q:?})"), g.gradient.as_slice(), &fd, 2e-5, 1e-9);
            let kin = forward_kinematics(&robot, &q);
            let response = displacement(&model, &kin, &tip_jacobian(&kin), &mass_matrix(&robot, &kin), omega).unwrap();
            assert_eq!(g.value, response.metric(metric), "value equals the response's metric");
        }
    }
}

#[test]
fn impact_gradient_matches_finite_differences() {
    check_gradient(VibrationSettings::default(), Metric::Impact, 5);
}

#[test]
fn peak_gradient_matches_finite_differences() {
    check_gradient(VibrationSettings::default(), Metric::Peak, 6);
}

#[test]
fn gradients_match_finite_differences_with_six_rows_and_square_wave() {
    check_gradient(libfranka_six_rows(), Metric::Impact, 7);
    check_gradient(libfranka_six_rows(), Metric::Peak, 8);
}

#[test]
fn gradients_match_finite_differences_with_a_fixed_world_force_direction() {
    let s = VibrationSettings { force_direction: Some([0.3, -0.5, 0.8]), ..Default::default() };
    check_gradient(s.clone(), Metric::Impact, 9);
    check_gradient(s, Metric::Peak, 10);
}

#[test]
fn derivative_contractions_equal_the_explicit_derivatives() {
    use nalgebra::{DMatrix, Vector3};
    use rivet::dynamics::mass_matrix_derivative_contraction;
    use rivet::kinematics::tip_jacobian_contraction;
    let robot = robot();
    for (c, q) in random_configurations(&robot, 10, 15).into_iter().enumerate() {
        let kin = forward_kinematics(&robot, &q);
        let w = DMatrix::from_fn(7, 7, |i, j| ((i * 3 + j * 5 + c) % 7) as f64 - 3.0);
        let contracted = mass_matrix_derivative_contraction(&robot, &kin, &w);
        let explicit: Vec<f64> = mass_matrix_derivatives(&robot, &kin).iter().map(|d| d.dot(&w)).collect();
        assert_close("⟨∂M, W⟩", &contracted, &explicit, 1e-13, 1.0);
        let a: Vec<Vector3<f64>> = (0..7).map(|j| Vector3::new(j as f64, 1.0 - c as f64, 0.5)).collect();
        let b: Vec<Vector3<f64>> = (0..7).map(|j| Vector3::new(-0.3, j as f64 * 0.1, c as f64)).collect();
        let contracted = tip_jacobian_contraction(&kin, &a, &b);
        let explicit: Vec<f64> = tip_jacobian_derivatives(&kin)
            .iter()
            .map(|d| (0..7).map(|j| a[j].dot(&d.fixed_view::<3, 1>(0, j)) + b[j].dot(&d.fixed_view::<3, 1>(3, j))).sum())
            .collect();
        assert_close("⟨∂J, (a, b)⟩", &contracted, &explicit, 1e-13, 1.0);
    }
}
