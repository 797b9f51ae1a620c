//! `rivet inspect` end to end: its JSON against the library, and every bad input it must refuse
//! with a message naming the offending file, element or flag.

use crate::common;

use std::path::PathBuf;
use std::process::Output;

use common::{rivet, scratch};

use serde_json::Value;


/// Asserts exit `code`, no panic, and every one of `needles` in stderr.
fn assert_refused(out: &Output, code: i32, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "exit code; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks `{n}`: {stderr}");
    }
    assert!(out.stdout.is_empty(), "no partial output on stdout");
}

const READY: &str = "0,-0.785398,0,-2.356194,0,1.570796,0.785398";

#[test]
fn json_report_holds_the_public_fields_at_full_precision() {
    let out = rivet(&["inspect", "--q", READY, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["tip"], "bar_tip");
    assert_eq!(doc["settings"]["stiffness"].as_array().unwrap().len(), 7);
    assert_eq!(doc["settings"]["duty"], 0.08);
    let c = &doc["configurations"][0];
    for key in ["q", "within_limits", "tip_position", "tip_rotation", "jacobian", "mass_matrix", "natural_frequencies", "displacement"] {
        assert!(!c[key].is_null(), "missing `{key}`");
    }
    assert_eq!(c["jacobian"].as_array().unwrap().len(), 6);
    assert_eq!(c["mass_matrix"].as_array().unwrap().len(), 7);
    let d = c["displacement"].as_array().unwrap();
    assert_eq!(d.iter().map(|x| x["omega"].as_f64().unwrap()).collect::<Vec<_>>(), [70.0, 100.0, 150.0]);

    // The printed numbers are the library's to the last bit.
    let robot = rivet::model::panda("bar_tip").unwrap();
    let model = rivet::vibration::VibrationSettings::default().resolve(7).unwrap();
    let q: Vec<f64> = READY.split(',').map(|t| t.parse().unwrap()).collect();
    let direct = rivet::inspect::inspect(&robot, &model, &q, &[70.0, 100.0, 150.0], 0.05).unwrap();
    for (printed, exact) in d.iter().zip(&direct.displacement) {
        assert_eq!(printed["impact"].as_f64().unwrap().to_bits(), exact.response.impact.to_bits());
        assert_eq!(printed["peak"].as_f64().unwrap().to_bits(), exact.response.peak.to_bits());
        // The band (default ±5 %): at least d at ω, attained at the worst ω' it names.
        let band = &printed["band"];
        assert_eq!(band["omega_band"], 0.05);
        let (worst, at) = (band["impact"].as_f64().unwrap(), band["impact_worst_omega"].as_f64().unwrap());
        assert!(worst >= exact.response.impact && (band["sensitivity"].as_f64().unwrap() - worst / exact.response.impact).abs() <= 1e-12 * worst / exact.response.impact);
        let omega = printed["omega"].as_f64().unwrap();
        assert!((at - omega).abs() <= 0.05 * omega + 1e-9);
        let kin = rivet::kinematics::forward_kinematics(&robot, &q);
        let (jac, mass) = (rivet::kinematics::tip_jacobian(&kin), rivet::dynamics::mass_matrix(&robot, &kin));
        assert_eq!(rivet::vibration::impact(&model, &kin, &jac, &mass, at).unwrap().0.to_bits(), worst.to_bits());
        assert!(band["peak"].as_f64().unwrap() >= exact.response.peak);
    }
    for (i, row) in c["mass_matrix"].as_array().unwrap().iter().enumerate() {
        for (j, v) in row.as_array().unwrap().iter().enumerate() {
            assert_eq!(v.as_f64().unwrap().to_bits(), direct.mass_matrix[(i, j)].to_bits());
        }
    }
}

#[test]
fn configs_file_and_options_are_honoured() {
    let file = scratch("two.json", &format!("[[{READY}], [0.1,0.2,0.3,-1.5,0.4,1.0,0.5]]"));
    let out = rivet(&[
        "inspect", "--configs", file.to_str().unwrap(), "--json", "--omega", "80", "--stiffness", "600,600,600,600,250,150,50",
        "--damping", "5", "--duty", "0.5", "--harmonics", "3", "--rows", "6", "--force-direction", "0,0,-2",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["configurations"].as_array().unwrap().len(), 2);
    assert_eq!(doc["settings"]["damping"][6], 5.0);
    assert_eq!(doc["settings"]["rows"], 6);
    assert_eq!(doc["settings"]["force_direction"], serde_json::json!([0.0, 0.0, -1.0]));
    let d = &doc["configurations"][1]["displacement"][0];
    assert_eq!(d["omega"], 80.0);
    assert_eq!(d["impact_vector"].as_array().unwrap().len(), 6);
}

#[test]
fn readable_table_reports_millimetres_and_hertz() {
    let out = rivet(&["inspect", "--q", READY]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("impact [mm]") && text.contains("modes [Hz]"), "{text}");
}

const ARM: &str = r#"<robot name="one">
  <link name="base"/>
  <link name="arm">MASS</link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;

fn arm_with(inertial: &str) -> PathBuf {
    scratch(&format!("arm{}.urdf", inertial.len()), &ARM.replace("MASS", inertial))
}

/// The Panda written as franka_description writes it: frame links with `<mass value="0"/>`
/// and a fixed `panda_joint8` with a zero axis.
fn franka_description_style() -> String {
    let urdf = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/panda_bucking_bar.urdf")).unwrap();
    let frame = r#"<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>"#;
    let urdf = urdf.replace("<link name=\"bar_tip\"/>", &format!("<link name=\"bar_tip\">{frame}</link>"));
    let at = urdf.find("name=\"panda_joint8\"").expect("the URDF has panda_joint8");
    let end = at + urdf[at..].find("</joint>").unwrap();
    let joint8 = &urdf[at..end];
    assert!(joint8.contains("type=\"fixed\""), "{joint8}");
    let with_axis = joint8.replacen(">", "><axis xyz=\"0 0 0\"/>", 1);
    let urdf = format!("{}{}{}", &urdf[..at], with_axis, &urdf[end..]);
    let meshes = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/panda/");
    scratch("franka-style.urdf", &urdf.replace("filename=\"panda/", &format!("filename=\"{meshes}"))).display().to_string()
}

#[test]
fn a_urdf_written_like_franka_description_is_loaded_and_inspected_like_ours() {
    let path = franka_description_style();
    let theirs = rivet(&["inspect", "--robot", &path, "--q", READY, "--json"]);
    let ours = rivet(&["inspect", "--q", READY, "--json"]);
    assert!(theirs.status.success(), "{}", String::from_utf8_lossy(&theirs.stderr));
    let (a, b): (serde_json::Value, serde_json::Value) = (serde_json::from_slice(&theirs.stdout).unwrap(), serde_json::from_slice(&ours.stdout).unwrap());
    let c = |v: &serde_json::Value| v["configurations"][0].clone();
    for key in ["tip_position", "mass_matrix", "natural_frequencies", "displacement"] {
        assert_eq!(c(&a)[key], c(&b)[key], "{key}: massless frame links change nothing");
    }
}

#[test]
fn bad_urdfs_are_refused_with_file_line_and_element() {
    let missing = rivet(&["inspect", "--robot", "/nonexistent/robot.urdf", "--q", "0"]);
    assert_refused(&missing, 1, &["/nonexistent/robot.urdf", "cannot read"]);

    let malformed = scratch("malformed.urdf", "<robot name='x'><link name='a'></robot>");
    assert_refused(&rivet(&["inspect", "--robot", malformed.to_str().unwrap(), "--q", "0"]), 1, &["malformed.urdf", "malformed XML"]);

    // A massless frame link is accepted; the analysis fails only where the mass matrix it needs
    // is singular, naming the joint.
    let frame = arm_with(r#"<inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>"#);
    assert_refused(&rivet(&["inspect", "--robot", frame.to_str().unwrap(), "--tip", "arm", "--q", "0"]), 1, &["mass matrix is singular", "joint `j`"]);
    let negative = arm_with(r#"<inertial><mass value="-1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#);
    assert_refused(&rivet(&["inspect", "--robot", negative.to_str().unwrap(), "--tip", "arm", "--q", "0"]), 1, &["link `arm` > inertial > mass @value", "non-negative mass", ":3:"]);

    let bad_inertia = arm_with(r#"<inertial><mass value="1"/><inertia ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#);
    assert_refused(&rivet(&["inspect", "--robot", bad_inertia.to_str().unwrap(), "--tip", "arm", "--q", "0"]), 1, &["inertia", "positive semi-definite"]);

    let nan = arm_with(r#"<inertial><mass value="NaN"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#);
    assert_refused(&rivet(&["inspect", "--robot", nan.to_str().unwrap(), "--tip", "arm", "--q", "0"]), 1, &["mass @value", "finite number", "NaN"]);

    let ok = arm_with(r#"<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>"#);
    assert_refused(&rivet(&["inspect", "--robot", ok.to_str().unwrap(), "--tip", "hand", "--q", "0"]), 1, &["tip frame `hand`", "base, arm"]);
    assert_refused(&rivet(&["inspect", "--robot", ok.to_str().unwrap(), "--tip", "base", "--q", "0"]), 1, &["no movable joint", "root link `base`"]);
    assert!(rivet(&["inspect", "--robot", ok.to_str().unwrap(), "--tip", "arm", "--q", "0.5"]).status.success());

    let two_roots = scratch("roots.urdf", &ARM.replace("MASS", "").replace("</robot>", "<link name='stray'/></robot>"));
    assert_refused(&rivet(&["inspect", "--robot", two_roots.to_str().unwrap(), "--tip", "arm", "--q", "0"]), 1, &["one root link", "stray"]);

    let no_limit = scratch("nolimit.urdf", &ARM.replace("MASS", "").replace(r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#, ""));
    assert_refused(&rivet(&["inspect", "--robot", no_limit.to_str().unwrap(), "--tip", "arm", "--q", "0"]), 1, &["joint `j`", "<limit>"]);
}

#[test]
fn bad_command_lines_exit_with_2_and_name_the_flag() {
    assert_refused(&rivet(&["inspect"]), 2, &["--q"]);
    assert_refused(&rivet(&["inspect", "--q", "0,0,0"]), 2, &["--q", "expected 7 joint values", "found 3"]);
    assert_refused(&rivet(&["inspect", "--q", "0,0,nan,0,0,0,0"]), 2, &["--q", "finite"]);
    assert_refused(&rivet(&["inspect", "--q", READY, "--stiffness", "1,2,3"]), 2, &["--stiffness", "7 values"]);
    assert_refused(&rivet(&["inspect", "--q", READY, "--damping", "-0.1"]), 2, &["--damping", "positive"]);
    assert_refused(&rivet(&["inspect", "--q", READY, "--stiffness", "0"]), 2, &["--stiffness", "positive"]);
    assert_refused(&rivet(&["inspect", "--q", READY, "--duty", "1.5"]), 2, &["--duty"]);
    assert_refused(&rivet(&["inspect", "--q", READY, "--rows", "4"]), 2, &["--rows", "3", "6"]);
    assert_refused(&rivet(&["inspect", "--q", READY, "--harmonics", "0"]), 2, &["--harmonics"]);
    assert_refused(&rivet(&["inspect", "--q", READY, "--omega", "70,-1"]), 2, &["--omega"]);
    assert_refused(&rivet(&["inspect", "--q", READY, "--omega", "inf"]), 2, &["--omega", "finite"]);
    assert_refused(&rivet(&["inspect", "--q", READY, "--force-direction", "0,0,0"]), 2, &["--force-direction", "non-zero"]);
    assert_refused(&rivet(&["inspect", "--q", READY, "--amplitude", "-5"]), 2, &["--amplitude"]);
}

#[test]
fn bad_configuration_files_name_the_file_and_entry() {
    let short = scratch("short.json", &format!("[[{READY}], [0, 1]]"));
    assert_refused(&rivet(&["inspect", "--configs", short.to_str().unwrap()]), 1, &["short.json", "configuration 1", "expected 7"]);
    let truncated = scratch("truncated.json", "[[0, 1, 2");
    assert_refused(&rivet(&["inspect", "--configs", truncated.to_str().unwrap()]), 1, &["truncated.json", "JSON array of joint vectors", "line 1"]);
    let wrong_type = scratch("strings.json", r#"[["a", "b"]]"#);
    assert_refused(&rivet(&["inspect", "--configs", wrong_type.to_str().unwrap()]), 1, &["strings.json"]);
    let empty = scratch("empty.json", "[]");
    assert_refused(&rivet(&["inspect", "--configs", empty.to_str().unwrap()]), 1, &["empty.json", "empty"]);
    assert_refused(&rivet(&["inspect", "--configs", "/nonexistent/c.json"]), 1, &["/nonexistent/c.json"]);
}

#[test]
fn negative_numbers_are_values_not_flags() {
    let q = "-0.3,-0.785398,0,-2.356194,0,1.570796,0.785398";
    let o = rivet(&["inspect", "--q", q, "--omega", "70"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = rivet(&["inspect", "--q", q, "--omega", "-70"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr.contains("--omega: expected positive frequencies in rad/s, found -70"), "{stderr}");
}

#[test]
fn optimize_works_on_a_urdf_with_massless_frame_links() {
    let urdf = franka_description_style();
    let holes = common::panel_holes_csv(&["R-T05", "R-M04"]);
    let csv = scratch("franka-holes.csv", &holes);
    let task = scratch("franka-task.toml", &format!("robot = \"{urdf}\"\nholes = \"{}\"\n[optimize]\nconfigs_per_hole = 3\n", csv.display()));
    let library = scratch("franka-lib.json", "");
    let o = rivet(&["optimize", "--task", task.to_str().unwrap(), "--out", library.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&library).unwrap()).unwrap();
    for h in doc["holes"].as_array().unwrap() {
        assert_eq!(h["status"], "ok");
        assert!(!h["solutions"]["70"]["after"].as_array().unwrap().is_empty());
    }
}

#[test]
fn inspect_takes_the_tasks_vibration_settings_and_flags_win() {
    let task = scratch("inspect-task.toml", "[vibration]\nstiffness = 2e5\nharmonics = 5\nomegas = [80.0]\n");
    let json = |extra: &[&str]| -> Value {
        let mut args = vec!["inspect", "--task", task.to_str().unwrap(), "--q", READY, "--json"];
        args.extend(extra);
        let o = rivet(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let doc = json(&[]);
    assert_eq!(doc["settings"]["stiffness"][0], 2e5);
    assert_eq!(doc["settings"]["harmonics"], 5);
    assert_eq!(doc["configurations"][0]["displacement"].as_array().unwrap().len(), 1, "the task's ω");
    let doc = json(&["--harmonics", "7", "--omega", "70,100"]);
    assert_eq!((doc["settings"]["harmonics"].clone(), doc["settings"]["stiffness"][0].clone()), (serde_json::json!(7), serde_json::json!(2e5)));
    assert_eq!(doc["configurations"][0]["displacement"].as_array().unwrap().len(), 2);
}

/// A force direction in world axes is turned into the robot's base frame as the optimiser
/// turns it: from the named station's base, else the scene's; the printed `d` is the one the
/// station's cell evaluates, to the bit.
#[test]
fn the_force_direction_is_turned_from_the_base_it_is_worked_from() {
    let ids: Vec<String> = rivet::task::default_task().scene.holes.iter().map(|h| format!("\"{}\"", h.id)).collect();
    let text = format!(
        "tip = \"bar_tip\"\n[vibration]\nforce_direction = [0.0, 0.6, 0.8]\nomegas = [70.0]\n[collision]\nignore_pairs = [[\"panda_link1\", \"floor\"]]\n\
         [[cell.station]]\nname = \"turned\"\nbase = {{ position = [0.0, 0.0, 0.0], rpy = [0.0, 0.0, 0.4] }}\nholes = [{}]\n",
        ids.join(", ")
    );
    let task = scratch("inspect-station.toml", &text);
    let impact = |extra: &[&str]| -> f64 {
        let mut args = vec!["inspect", "--task", task.to_str().unwrap(), "--q", READY, "--json"];
        args.extend(extra);
        let o = rivet(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let doc: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(doc["settings"]["force_direction"], serde_json::json!([0.0, 0.6, 0.8]), "reported in world axes");
        doc["configurations"][0]["displacement"][0]["impact"].as_f64().unwrap()
    };
    let cell = rivet::Cell::load(&task).unwrap();
    let q: Vec<f64> = READY.split(',').map(|t| t.parse().unwrap()).collect();
    let of = |c: &rivet::Cell| rivet::inspect::inspect(&c.task.robot, &c.model_in_base(), &q, &[70.0], 0.05).unwrap().displacement[0].response.impact;
    let (turned, scene) = (impact(&["--station", "turned"]), impact(&[]));
    assert_eq!(turned.to_bits(), of(&cell.stations[0]).to_bits());
    assert_eq!(scene.to_bits(), of(&cell).to_bits());
    assert!((turned - scene).abs() > 1e-3 * scene, "the turn changes d: {turned} vs {scene}");
    let o = rivet(&["inspect", "--task", task.to_str().unwrap(), "--q", READY, "--station", "bay"]);
    assert_refused(&o, 2, &["--station", "no station named `bay`", "turned"]);
}
