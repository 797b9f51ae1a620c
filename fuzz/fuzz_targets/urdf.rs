//! The URDF reader on arbitrary text: an error or a robot, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let empty = std::env::temp_dir().join("rivet-fuzz-empty");
        let _ = std::fs::create_dir_all(&empty);
        if let Ok(robot) = rivet::model::load_urdf_str(text, "fuzz.urdf", "tip", &empty) {
            // A robot that loads must be usable: kinematics and the mass matrix at mid-range.
            let q: Vec<f64> = robot.joints.iter().map(|j| if j.lower.is_finite() && j.upper.is_finite() { (j.lower + j.upper) / 2.0 } else { 0.0 }).collect();
            let kin = rivet::kinematics::forward_kinematics(&robot, &q);
            let _ = rivet::dynamics::mass_matrix(&robot, &kin);
        }
    }
});
