//! The model against the Pinocchio reference values of `tests/data/panda_reference.json`
//! (see `tests/data/README.md`): tip pose, Jacobian, mass matrix, natural frequencies and the
//! displacements under both of the fixture's settings, each to a relative 1e-9.

use rivet::inspect::inspect;
use rivet::model::panda;
use rivet::vibration::{Gains, VibrationSettings};
use serde_json::Value;

const TOLERANCE: f64 = 1e-9;

fn fixture() -> Value {
    serde_json::from_str(include_str!("../data/panda_reference.json")).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        other => panic!("not a number: {other}"),
    }
}

/// `|a − b| ≤ tol · max(|b|_∞ of the whole quantity, tiny)`: relative to the quantity's scale,
/// so that entries that are zero up to rounding compare sensibly.
fn assert_close(what: &str, ours: &[f64], reference: &[f64], tol: f64) {
    assert_eq!(ours.len(), reference.len(), "{what}: length");
    let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    for (i, (a, b)) in ours.iter().zip(reference).enumerate() {
        assert!((a - b).abs() <= tol * scale, "{what}[{i}]: ours {a:e}, reference {b:e}, scale {scale:e}");
    }
}

fn settings(v: &Value) -> VibrationSettings {
    VibrationSettings {
        stiffness: Gains::PerJoint(floats(&v["K"])),
        damping: Gains::PerJoint(floats(&v["C"])),
        amplitude: v["Fm"].as_f64().unwrap(),
        duty: v["duty"].as_f64().unwrap(),
        harmonics: v["harmonics"].as_u64().unwrap() as usize,
        rows: v["rows"].as_u64().unwrap() as usize,
        ..Default::default()
    }
}

#[test]
fn kinematics_dynamics_and_vibration_match_pinocchio() {
    let fx = fixture();
    let robot = panda("bar_tip").unwrap();
    assert_eq!(robot.joint_names(), floats_names(&fx["joint_names"]));
    let omegas = floats(&fx["omegas"]);
    let configurations = fx["configurations"].as_array().unwrap();
    assert_eq!(configurations.len(), 25);
    for (c, conf) in configurations.iter().enumerate() {
        let q = floats(&conf["q"]);
        for name in ["default", "alternative"] {
            let model = settings(&fx["settings"][name]).resolve(7).unwrap();
            let got = inspect(&robot, &model, &q, &omegas, 0.0).unwrap();
            let at = |what: &str| format!("configuration {c}, {name}: {what}");
            assert_eq!(got.within_limits, conf["within_limits"].as_bool().unwrap(), "{}", at("within_limits"));
            assert_close(&at("tip_position"), got.tip_position.as_slice(), &floats(&conf["tip_position"]), TOLERANCE);
            let rotation_rows: Vec<f64> = got.tip_rotation.transpose().as_slice().to_vec();
            assert_close(&at("tip_rotation"), &rotation_rows, &floats(&conf["tip_rotation"]), TOLERANCE);
            let jac_rows: Vec<f64> = got.jacobian.transpose().as_slice().to_vec();
            assert_close(&at("jacobian"), &jac_rows, &floats(&conf["jacobian"]), TOLERANCE);
            assert_close(&at("mass_matrix"), got.mass_matrix.as_slice(), &floats(&conf["mass_matrix"]), TOLERANCE);
            let freqs = floats(&conf["natural_frequencies"][name]);
            for (i, (a, b)) in got.natural_frequencies.iter().zip(&freqs).enumerate() {
                assert!((a - b).abs() <= TOLERANCE * b, "{} [{i}]: {a} vs {b}", at("natural_frequencies"));
            }
            for (d, reference) in got.displacement.iter().zip(conf["displacement"][name].as_array().unwrap()) {
                let w = d.omega;
                assert_eq!(w, reference["omega"].as_f64().unwrap());
                let rel = |what: &str, a: f64, b: f64| {
                    assert!((a - b).abs() <= TOLERANCE * b.abs(), "{} at ω={w}: ours {a:e}, reference {b:e}", at(what));
                };
                rel("impact", d.response.impact, reference["impact"].as_f64().unwrap());
                rel("peak", d.response.peak, reference["peak"].as_f64().unwrap());
                rel("resonance_margin", d.resonance_margin, reference["resonance_margin"].as_f64().unwrap());
                assert_close(&at("impact_vector"), d.response.impact_vector.as_slice(), &floats(&reference["impact_vector"]), TOLERANCE);
            }
        }
    }
}

fn floats_names(v: &Value) -> Vec<&str> {
    v.as_array().unwrap().iter().map(|s| s.as_str().unwrap()).collect()
}
