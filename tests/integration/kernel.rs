//! The fixed-size kernel of `d` and its gradient against the general path, to the bit, and its
//! batch lanes against the scalar kernel, to the bit: 6- and 7-joint arms, joint axes along and
//! off the coordinate axes, a prismatic joint, every model option the kernel covers.

use crate::common;

use std::path::Path;

use common::random_configurations;
use nalgebra::Vector3;
use rivet::model::{load_urdf_file, panda, JointKind, Robot};
use rivet::vibration::{displacement_gradient, displacement_gradient_general, Evaluation, Gains, ImpactKernel, Metric, Simd, VibrationSettings};

fn repo(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// The Panda with its axes turned along ±x, ±y, off-axis, and its last joint prismatic.
fn turned_panda() -> Robot {
    let mut robot = panda("bar_tip").unwrap();
    for (i, joint) in robot.joints.iter_mut().enumerate() {
        joint.axis = [Vector3::x(), -Vector3::y(), -Vector3::z(), Vector3::y(), -Vector3::x(), Vector3::new(0.0, 0.6, -0.8), Vector3::z()][i];
    }
    robot.joints[6].kind = JointKind::Prismatic;
    robot.joints[6].lower = -0.05;
    robot.joints[6].upper = 0.05;
    robot
}

/// The Panda, the turned Panda, and the 6- and 7-joint arms of `tests/data`.
fn arms() -> [(&'static str, Robot); 4] {
    [
        ("panda", panda("bar_tip").unwrap()),
        ("turned panda", turned_panda()),
        ("ur5e", load_urdf_file(&repo("tests/data/robots/ur5e_bar.urdf"), "bar_tip").unwrap()),
        ("iiwa7", load_urdf_file(&repo("tests/data/robots/iiwa7_bar.urdf"), "bar_tip").unwrap()),
    ]
}

fn models(dof: usize) -> Vec<VibrationSettings> {
    let stiffness: Vec<f64> = (0..dof).map(|i| 4e4 + 1.5e4 * i as f64).collect();
    vec![
        VibrationSettings::default(),
        VibrationSettings { rows: 6, ..Default::default() },
        VibrationSettings { force_direction: Some([0.2, -0.5, 0.8]), harmonics: 5, ..Default::default() },
        VibrationSettings {
            damping: Gains::PerJoint(stiffness.iter().map(|k| k * 1e-6).collect()),
            stiffness: Gains::PerJoint(stiffness),
            harmonics: 16,
            duty: 0.3,
            ..Default::default()
        },
    ]
}

fn assert_same(what: &str, kernel: &Evaluation, general: &rivet::vibration::Gradient) {
    let dof = general.gradient.len();
    assert_eq!(kernel.value.to_bits(), general.value.to_bits(), "{what}: d {} vs {}", kernel.value, general.value);
    for (m, (a, b)) in kernel.gradient[..dof].iter().zip(general.gradient.iter()).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "{what}: ∂d/∂q{m} {a} vs {b}");
    }
    for (r, (a, b)) in kernel.impact_vector.iter().zip(general.impact_vector.iter()).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "{what}: x(0) row {r} {a} vs {b}");
    }
}

#[test]
fn the_kernel_gives_the_general_paths_bits_and_its_lanes_the_kernels() {
    let robots = arms();
    let levels = [Simd::Baseline, Simd::Avx2, Simd::Avx512];
    let mut compared = 0;
    for (name, robot) in &robots {
        let dof = robot.dof();
        for (index, settings) in models(dof).iter().enumerate() {
            let model = settings.resolve(dof).unwrap();
            let kernel = ImpactKernel::new(robot, &model).expect("the kernel covers this model");
            assert_eq!(kernel.dof(), dof);
            // 61 configurations: a count no lane width divides.
            let qs = random_configurations(robot, 61, 11 + index as u64);
            for omega in [70.0, 150.0] {
                let scalar: Vec<Evaluation> = qs
                    .iter()
                    .map(|q| {
                        let general = displacement_gradient_general(robot, &model, q, omega, Metric::Impact).unwrap();
                        let ours = kernel.evaluate(q, omega).expect("a regular configuration");
                        assert_same(&format!("{name}, model {index}, ω {omega}, q {q:?}"), &ours, &general);
                        ours
                    })
                    .collect();
                let flat: Vec<f64> = qs.concat();
                let mut batch = Vec::new();
                for simd in levels {
                    kernel.evaluate_batch_with(simd, &flat, omega, &mut batch);
                    assert_eq!(batch.len(), qs.len());
                    for (i, (b, s)) in batch.iter().zip(&scalar).enumerate() {
                        let b = b.as_ref().expect("a regular configuration");
                        assert!(b.value.to_bits() == s.value.to_bits() && b.gradient.map(f64::to_bits) == s.gradient.map(f64::to_bits) && b.impact_vector.map(f64::to_bits) == s.impact_vector.map(f64::to_bits),
                            "{name}, model {index}, {simd:?}, configuration {i}: {b:?} vs {s:?}");
                    }
                    // Every short batch: its tail goes to narrower lanes or alone.
                    for count in 1..=9 {
                        kernel.evaluate_batch_with(simd, &flat[..count * dof], omega, &mut batch);
                        assert_eq!(batch.len(), count);
                        let bits = |e: &Evaluation| (e.value.to_bits(), e.gradient.map(f64::to_bits), e.impact_vector.map(f64::to_bits));
                        assert!(batch.iter().zip(&scalar).all(|(b, s)| b.as_ref().map(bits) == Some(bits(s))), "{name}, model {index}, {simd:?}, {count} configurations");
                    }
                }
                compared += qs.len();
            }
        }
    }
    assert_eq!(compared, 4 * 4 * 2 * 61);
}

#[test]
fn what_the_kernel_does_not_cover_goes_to_the_general_path() {
    let robot = panda("bar_tip").unwrap();
    let uneven = VibrationSettings { damping: Gains::PerJoint(vec![0.06, 0.05, 0.06, 0.06, 0.06, 0.06, 0.06]), ..Default::default() }.resolve(7).unwrap();
    assert!(ImpactKernel::new(&robot, &uneven).is_none(), "damping not proportional to stiffness");
    let many = VibrationSettings { harmonics: 17, ..Default::default() }.resolve(7).unwrap();
    assert!(ImpactKernel::new(&robot, &many).is_none(), "more harmonics than the kernel holds");
    let q = [0.1, -0.7, 0.2, -2.3, 0.1, 1.6, 0.8];
    for model in [&uneven, &many] {
        let a = displacement_gradient(&robot, model, &q, 70.0, Metric::Impact).unwrap();
        let b = displacement_gradient_general(&robot, model, &q, 70.0, Metric::Impact).unwrap();
        assert_eq!(a, b);
    }
    // The peak metric is the general path's whatever the model.
    let model = VibrationSettings::default().resolve(7).unwrap();
    let peak = displacement_gradient(&robot, &model, &q, 70.0, Metric::Peak).unwrap();
    assert!(peak.peak_phase.is_some() && peak.value > displacement_gradient(&robot, &model, &q, 70.0, Metric::Impact).unwrap().value * 0.999);
}

#[test]
fn a_singular_system_in_one_lane_leaves_the_other_lanes_alone() {
    // ω = 0 with no stiffness offset is regular; a configuration with a NaN joint makes its
    // lane fail, and the batch hands that lane back while the others keep the scalar bits.
    let robot = panda("bar_tip").unwrap();
    let model = VibrationSettings::default().resolve(7).unwrap();
    let kernel = ImpactKernel::new(&robot, &model).unwrap();
    let mut qs = random_configurations(&robot, 8, 5);
    qs[3][2] = f64::NAN;
    let flat: Vec<f64> = qs.concat();
    let mut batch = Vec::new();
    for simd in [Simd::Baseline, Simd::Avx2, Simd::Avx512] {
        kernel.evaluate_batch_with(simd, &flat, 70.0, &mut batch);
        assert!(batch[3].is_none(), "{simd:?}: the NaN lane is handed back");
        for (i, q) in qs.iter().enumerate().filter(|&(i, _)| i != 3) {
            assert_eq!(batch[i], kernel.evaluate(q, 70.0), "{simd:?}: lane {i}");
        }
    }
    assert!(kernel.evaluate(&qs[3], 70.0).is_none());
}

/// The projection's lanes end every start where the scalar projection ends it, to the bit: four
/// arms (axes along and off the coordinate axes, a prismatic joint), every lane width, a base
/// turned and moved, holes each made by the arm's own tip at a random configuration (so that
/// many starts converge) and some out of reach, starts in a count no lane width divides.
#[test]
fn the_projections_lanes_end_every_start_where_the_scalar_projection_does() {
    use rivet::ik::{project_to_hole, ProjectSettings, ProjectionKernel};
    use rivet::kinematics::forward_kinematics_from;
    use rivet::math::{rotation_about, Pose};
    use rivet::task::Hole;
    let robots = arms();
    let base = Pose::new(rotation_about(&Vector3::new(0.3, -0.2, 0.9).normalize(), 0.7), Vector3::new(0.1, -0.25, 0.05));
    let settings = ProjectSettings::default();
    for (name, robot) in &robots {
        let kernel = ProjectionKernel::new(robot, &base).expect("6 or 7 joints");
        let targets = random_configurations(robot, 6, 31);
        let starts = random_configurations(robot, 123, 32);
        let (mut converged, mut ended) = (0, 0);
        for (h, target) in targets.iter().enumerate() {
            let kin = forward_kinematics_from(robot, target, &base);
            // The last hole is 3 m away: no start reaches it.
            let position = if h == 5 { kin.tip_position() + Vector3::new(3.0, 0.0, 0.0) } else { kin.tip_position() };
            let hole = Hole { id: format!("h{h}"), position, normal: -kin.tool_axis(), group: String::new(), cluster: String::new() };
            let scalar: Vec<Option<Vec<f64>>> = starts.iter().map(|q| project_to_hole(robot, &base, &hole, q, &settings)).collect();
            for simd in [Simd::Baseline, Simd::Avx2, Simd::Avx512] {
                let lanes = kernel.project_all_with(simd, robot, &hole, &starts, &settings);
                assert_eq!(lanes.len(), starts.len());
                for (i, (a, b)) in lanes.iter().zip(&scalar).enumerate() {
                    let bits = |q: &Option<Vec<f64>>| q.as_ref().map(|q| q.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
                    assert_eq!(bits(a), bits(b), "{name}, hole {h}, start {i}, {simd:?}");
                }
            }
            converged += scalar.iter().filter(|q| q.is_some()).count();
            ended += scalar.len();
        }
        assert!(converged >= 40 && converged + 200 <= ended, "{name}: {converged} of {ended} converged");
    }
}

/// A configuration prepared once by the kernel gives, at any ω, the kernel's `d` and gradient to
/// the bit, and the Jacobian, mass matrix and force direction of the general path to the bit;
/// the band metric through it (value, `d` at ω, worst ω', gradient) equals the general band
/// metric's.
#[test]
fn a_prepared_configuration_and_the_band_through_it_give_the_general_paths_bits() {
    use rivet::dynamics::mass_matrix;
    use rivet::kinematics::{forward_kinematics, tip_jacobian};
    use rivet::vibration::{band_gradient, band_gradient_with_kernel, band_value, band_value_with_kernel};
    let bits = |m: &[f64]| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (mut compared, mut moved) = (0, 0);
    for (name, robot) in &arms() {
        let dof = robot.dof();
        for (index, settings) in models(dof).iter().enumerate() {
            let model = settings.resolve(dof).unwrap();
            let kernel = ImpactKernel::new(robot, &model).expect("the kernel covers this model");
            for q in random_configurations(robot, 12, 41 + index as u64) {
                let what = format!("{name}, model {index}, q {q:?}");
                let configuration = kernel.configuration(&q);
                let kin = forward_kinematics(robot, &q);
                assert_eq!(bits(configuration.jacobian().as_slice()), bits(tip_jacobian(&kin).as_slice()), "{what}: J");
                assert_eq!(bits(configuration.mass_matrix().as_slice()), bits(mass_matrix(robot, &kin).as_slice()), "{what}: M");
                let u = model.force_direction.unwrap_or_else(|| kin.tool_axis());
                assert_eq!(bits(configuration.force_direction().as_slice()), bits(u.as_slice()), "{what}: u");
                for omega in [55.0, 70.0, 133.0] {
                    assert_eq!(configuration.value(omega).map(f64::to_bits), kernel.value(&q, omega).map(f64::to_bits), "{what}, ω {omega}");
                    let evaluation_bits = |e: Option<Evaluation>| e.map(|e| (e.value.to_bits(), e.gradient.map(f64::to_bits), e.impact_vector.map(f64::to_bits)));
                    assert_eq!(evaluation_bits(configuration.evaluate(omega)), evaluation_bits(kernel.evaluate(&q, omega)), "{what}, ω {omega}: gradient");
                }
                for (omega, band) in [(70.0, 0.05), (100.0, 0.2), (150.0, 0.0)] {
                    let general = band_value(robot, &model, &q, omega, band, Metric::Impact).unwrap();
                    let ours = band_value_with_kernel(&model, &kernel, &q, omega, band, Metric::Impact).unwrap();
                    assert_eq!(
                        [ours.value, ours.nominal, ours.worst_omega].map(f64::to_bits),
                        [general.value, general.nominal, general.worst_omega].map(f64::to_bits),
                        "{what}, ω {omega}, b {band}: {ours:?} vs {general:?}"
                    );
                    let (g_general, w_general) = band_gradient(robot, &model, &q, omega, band, Metric::Impact).unwrap();
                    let (g_ours, w_ours) = band_gradient_with_kernel(robot, &model, &kernel, &q, omega, band, Metric::Impact).unwrap();
                    assert_eq!(w_ours.to_bits(), w_general.to_bits(), "{what}, ω {omega}, b {band}: worst ω'");
                    assert_eq!(g_ours.value.to_bits(), g_general.value.to_bits(), "{what}, ω {omega}, b {band}: d");
                    assert_eq!(bits(g_ours.gradient.as_slice()), bits(g_general.gradient.as_slice()), "{what}, ω {omega}, b {band}: ∂d/∂q");
                    moved += usize::from(general.worst_omega != omega);
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, 4 * 4 * 12 * 3);
    // The band's worst ω' lies off ω for many of them: the exact value at ω' is compared too.
    assert!(moved > compared / 4, "{moved} of {compared}");
}
