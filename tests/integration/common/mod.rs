//! Helpers shared by the integration tests.
#![allow(dead_code)]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rivet::model::Robot;
use rivet::vibration::{Gains, VibrationSettings};

/// `count` seeded configurations uniform within the limits (continuous joints in ±π).
pub fn random_configurations(robot: &Robot, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count).map(|_| rivet::ik::random_configuration(robot, &mut rng)).collect()
}

/// Central difference of a vector-valued `f` along joint `m`.
pub fn central_difference(f: &dyn Fn(&[f64]) -> Vec<f64>, q: &[f64], m: usize, h: f64) -> Vec<f64> {
    let mut plus = q.to_vec();
    let mut minus = q.to_vec();
    plus[m] += h;
    minus[m] -= h;
    f(&plus).iter().zip(f(&minus)).map(|(a, b)| (a - b) / (2.0 * h)).collect()
}

/// Asserts `|a − b|_∞ ≤ tol · max(|b|_∞, floor)`.
pub fn assert_close(what: &str, ours: &[f64], reference: &[f64], tol: f64, floor: f64) {
    assert_eq!(ours.len(), reference.len(), "{what}: length");
    let scale = reference.iter().fold(floor, |m, v| m.max(v.abs()));
    let worst = ours.iter().zip(reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst <= tol * scale, "{what}: max error {worst:e} > {tol:e} × {scale:e}\nours {ours:?}\nref  {reference:?}");
}

/// The fixture's `alternative` model: libfranka's joint-impedance gains, a 100 N square wave,
/// 7 harmonics, all six rows.
pub fn libfranka_six_rows() -> VibrationSettings {
    VibrationSettings {
        stiffness: Gains::PerJoint(vec![600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0]),
        damping: Gains::PerJoint(vec![50.0, 50.0, 50.0, 50.0, 30.0, 25.0, 15.0]),
        amplitude: 100.0,
        duty: 0.5,
        harmonics: 7,
        rows: 6,
        ..Default::default()
    }
}

/// Runs the `rivet` binary.
pub fn rivet(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_rivet")).args(args).output().expect("run rivet")
}

/// Writes `contents` to a file in this test process's scratch folder.
#[track_caller]
pub fn scratch(name: &str, contents: &str) -> std::path::PathBuf {
    // One directory per test module (the caller's file), so that modules sharing the process
    // never share a name.
    let module = std::path::Path::new(std::panic::Location::caller().file()).file_stem().unwrap().to_owned();
    let dir = std::env::temp_dir().join(format!("rivet-tests-{}", std::process::id())).join(module);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

/// `holes` as a hole CSV exported from CAD: the header and one row each.
pub fn holes_csv<'a>(holes: impl IntoIterator<Item = &'a rivet::task::Hole>) -> String {
    let mut csv = String::from("id,x,y,z,nx,ny,nz,group,cluster\n");
    for h in holes {
        let (p, n) = (h.position, h.normal);
        csv += &format!("{},{},{},{},{},{},{},{},{}\n", h.id, p.x, p.y, p.z, n.x, n.y, n.z, h.group, h.cluster);
    }
    csv
}

/// The default panel's holes with these ids, in the panel's order, as a hole CSV.
pub fn panel_holes_csv(ids: &[&str]) -> String {
    holes_csv(rivet::task::default_task().scene.holes.iter().filter(|h| ids.contains(&h.id.as_str())))
}

/// Blanks every timing field of an output (`timing`, `seconds`, and every key ending in `_s`),
/// leaving what must not depend on the machine's speed.
pub fn without_timings(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(map) => {
            for (k, x) in map.iter_mut() {
                if k == "timing" || k == "seconds" || k.ends_with("_s") {
                    *x = serde_json::Value::Null;
                } else {
                    without_timings(x);
                }
            }
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(without_timings),
        _ => {}
    }
}

/// `v` with its timing fields blanked (see `without_timings`).
pub fn timeless(mut v: serde_json::Value) -> serde_json::Value {
    without_timings(&mut v);
    v
}

/// The task's collision world.
pub fn world(task: &rivet::task::Task) -> rivet::collision::CollisionWorld {
    rivet::collision::CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap()
}

/// The task's hole with this id.
pub fn hole<'a>(task: &'a rivet::task::Task, id: &str) -> &'a rivet::task::Hole {
    task.scene.holes.iter().find(|h| h.id == id).unwrap()
}

/// Seeded configurations projected onto a target (tip on it, axis along −normal), valid or not.
pub fn on_target(task: &rivet::task::Task, target: &rivet::task::Hole, count: usize, seed: u64) -> Vec<Vec<f64>> {
    random_configurations(&task.robot, count, seed)
        .into_iter()
        .filter_map(|q0| rivet::ik::project_to_hole(&task.robot, &task.scene.world_from_base, target, &q0, &rivet::ik::ProjectSettings::default()))
        .collect()
}

type C = nalgebra::Complex<f64>;

/// The slow twin of the vibration model (nalgebra's complex LU; nothing shared with the fast
/// path beyond J and M). Tip phasors `c_k = a_k J_r (K − (kω)²M + jkωC)⁻¹ J_vᵀ u`, straight from SPEC §2.
pub fn twin_phasors(settings: &VibrationSettings, q: &[f64], omega: f64) -> Vec<nalgebra::DVector<C>> {
    let robot = rivet::model::panda("bar_tip").unwrap();
    let kin = rivet::kinematics::forward_kinematics(&robot, q);
    let j = rivet::kinematics::tip_jacobian(&kin);
    let m = rivet::dynamics::mass_matrix(&robot, &kin);
    let n = 7;
    let gains = |g: &rivet::vibration::Gains| match g {
        rivet::vibration::Gains::Uniform(v) => vec![*v; n],
        rivet::vibration::Gains::PerJoint(v) => v.clone(),
    };
    let (k, c) = (gains(&settings.stiffness), gains(&settings.damping));
    let u = match settings.force_direction {
        Some(v) => nalgebra::Vector3::from(v).normalize(),
        None => kin.world_from_tip.rotation.column(2).into_owned(),
    };
    let mut force = nalgebra::DVector::<C>::zeros(6);
    for i in 0..3 {
        force[i] = C::new(u[i], 0.0);
    }
    let jc = j.map(|v| C::new(v, 0.0));
    (1..=settings.harmonics)
        .map(|h| {
            let w = h as f64 * omega;
            let a_k = 2.0 * settings.amplitude * (std::f64::consts::PI * h as f64 * settings.duty).sin() / (std::f64::consts::PI * h as f64);
            let a = nalgebra::DMatrix::from_fn(n, n, |r, s| C::new(if r == s { k[r] } else { 0.0 } - w * w * m[(r, s)], if r == s { w * c[r] } else { 0.0 }));
            let delta = a.lu().solve(&(jc.transpose() * &force)).unwrap();
            (jc.rows(0, settings.rows) * delta) * C::new(a_k, 0.0)
        })
        .collect()
}

pub fn twin_x(phasors: &[nalgebra::DVector<C>], theta: f64) -> nalgebra::DVector<f64> {
    phasors.iter().enumerate().fold(nalgebra::DVector::zeros(phasors[0].len()), |acc, (i, c)| {
        acc + c.map(|z| (z * C::from_polar(1.0, (i + 1) as f64 * theta)).re)
    })
}
