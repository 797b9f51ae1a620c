//! The bad-input suite: distinct bad inputs across URDFs, scenes, hole CSVs, task files,
//! configuration and library files, command lines and output paths. Each must give a non-zero
//! exit (2 for misuse of the command line, 1 for a failure), no panic, and a message that names
//! what is wrong. Files are written into a folder per case; `{dir}` in arguments and contents
//! stands for it.

use crate::common;

use std::path::PathBuf;
use std::sync::OnceLock;

use common::{holes_csv, rivet};
use rivet::task::default_task;

const URDF_OK: &str = r#"<robot name="r">
  <link name="base"/>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="fix" type="fixed"><parent link="l1"/><child link="tip"/><origin xyz="0.5 0 0"/></joint>
</robot>"#;

struct Case {
    name: &'static str,
    files: Vec<(&'static str, String)>,
    args: Vec<String>,
    code: i32,
    /// Every one must appear in stderr.
    needles: Vec<String>,
}

fn case(name: &'static str, files: &[(&'static str, &str)], args: &str, code: i32, needles: &[&str]) -> Case {
    Case {
        name,
        files: files.iter().map(|(n, c)| (*n, c.to_string())).collect(),
        args: args.split_whitespace().map(String::from).collect(),
        code,
        needles: needles.iter().map(|s| s.to_string()).collect(),
    }
}

/// A library of the default task with M = 2 at ω = 70, made once.
fn library() -> &'static PathBuf {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("rivet-bad-{}-library", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = dir.join("holes.csv");
        std::fs::write(&csv, holes_csv(default_task().scene.holes.iter().take(3))).unwrap();
        let task = dir.join("task.toml");
        std::fs::write(&task, format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 2\n", csv.display())).unwrap();
        let library = dir.join("library.json");
        let o = rivet(&["optimize", "--task", task.to_str().unwrap(), "--out", library.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        library
    })
}

/// A plan of the library's task, at R-T02 halfway.
const PLAN: &str = r#"{"order": ["R-T01", "R-T02", "R-T03"], "selected": [{"hole": "R-T02", "index": 0, "q": [0, -0.785, 0, -2.356, 0, 1.571, 0.785], "d": 0.001}], "omega": 70, "lambda": 10, "selector": "robotsp", "edge_cost": "paper", "seed": 0, "standoff": 0.02}"#;

fn cases() -> Vec<Case> {
    let lib = library().display().to_string();
    let lib_task = library().with_file_name("task.toml").display().to_string();
    let library_text = std::fs::read_to_string(library()).unwrap();
    let short_q = library_text.replacen("\"q\":[", "\"q\":[0.5,", 1);
    let lib_case = |name: &'static str, text: String, needle: &str| Case {
        name,
        files: vec![("lib.json", text)],
        args: format!("plan --task {lib_task} --library {{dir}}/lib.json --out {{dir}}/plan.json").split_whitespace().map(String::from).collect(),
        code: 1,
        needles: vec![needle.to_string()],
    };
    let urdf = |name: &'static str, text: &str, needles: &[&str]| case(name, &[("r.urdf", text)], "inspect --robot {dir}/r.urdf --tip tip --q 0", 1, needles);
    const Q: &str = "[[0, 0, 0, -1.5, 0, 1.5, 0]]";
    let toml = |name: &'static str, text: &str, needles: &[&str]| case(name, &[("t.toml", text), ("q.json", Q)], "check --task {dir}/t.toml --configs {dir}/q.json", 1, needles);
    let scene = |name: &'static str, text: &str, needles: &[&str]| {
        case(name, &[("s.json", text), ("t.toml", "scene = \"s.json\"\n"), ("q.json", Q)], "check --task {dir}/t.toml --configs {dir}/q.json", 1, needles)
    };
    let csv = |name: &'static str, text: &str, needles: &[&str]| {
        case(name, &[("h.csv", text), ("t.toml", "holes = \"h.csv\"\n"), ("q.json", Q)], "check --task {dir}/t.toml --configs {dir}/q.json", 1, needles)
    };
    let box_scene = |obstacle: &str, holes: &str| format!(r#"{{"name": "s", "obstacles": [{obstacle}], "holes": [{holes}]}}"#);
    let hole = r#"{"id": "A", "position": [0.5, 0, 0.5], "normal": [-1, 0, 0]}"#;
    let good_box = r#"{"name": "b", "shape": "box", "size": [0.1, 0.1, 0.1], "pose": {"position": [1, 1, 0.05], "rpy": [0, 0, 0]}}"#;
    vec![
        // URDF
        // Timing limits and the cell's approach and dwell.
        toml("limits zero", "[limits]\nacceleration = 0\n", &["t.toml", "limits.acceleration", "positive"]),
        toml("limits wrong count", "[limits]\njerk = [1.0, 2.0]\n", &["t.toml", "limits.jerk", "7"]),
        toml("limits NaN", "[limits]\nvelocity = nan\n", &["t.toml", "limits.velocity"]),
        toml("limits negative for one joint", "[limits]\nvelocity = [2, 2, 2, -2, 2, 2, 2]\n", &["t.toml", "limits.velocity", "panda_joint4"]),
        toml("limits scale above one", "[limits]\nscale = 1.5\n", &["t.toml", "limits.scale"]),
        toml("dwell negative", "[cell]\ndwell_s = -1\n", &["t.toml", "cell.dwell_s"]),
        toml("approach speed zero", "[cell]\napproach_speed = 0\n", &["t.toml", "cell.approach_speed"]),
        case("timed plan at rate 0", &[], &format!("plan --task {lib_task} --library {lib} --timed --rate 0 --out {{dir}}/p.json"), 2, &["--rate"]),
        urdf("urdf truncated", "<robot name=\"r\"><link name=\"base\">", &["r.urdf:1:", "malformed"]),
        urdf("urdf not XML", "this is not a robot", &["r.urdf"]),
        urdf("urdf unknown parent link", &URDF_OK.replace("<parent link=\"base\"/>", "<parent link=\"nowhere\"/>"), &["r.urdf", "nowhere"]),
        urdf("urdf NaN in an origin", &URDF_OK.replace("xyz=\"0.5 0 0\"", "xyz=\"0.5 NaN 0\""), &["r.urdf", "xyz"]),
        urdf("urdf negative mass", &URDF_OK.replace("mass value=\"1\"", "mass value=\"-1\""), &["r.urdf", "mass", "non-negative"]),
        urdf("urdf inertia against the triangle inequality", &URDF_OK.replace("izz=\"0.1\"", "izz=\"0.5\""), &["r.urdf", "inertia", "triangle inequality"]),
        urdf("urdf inertia not positive semi-definite", &URDF_OK.replace("ixx=\"0.1\"", "ixx=\"-0.1\""), &["r.urdf", "inertia", "semi-definite"]),
        urdf("urdf revolute joint without limits", &URDF_OK.replace("<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>", ""), &["r.urdf", "limit"]),
        urdf("urdf duplicate link", &URDF_OK.replace("<link name=\"tip\"/>", "<link name=\"l1\"/>"), &["r.urdf", "l1"]),
        urdf("urdf zero joint axis", &URDF_OK.replace("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>"), &["r.urdf", "axis"]),
        urdf("urdf unknown joint type", &URDF_OK.replace("type=\"revolute\"", "type=\"spherical\""), &["r.urdf", "spherical"]),
        case("urdf unknown tip frame", &[("r.urdf", URDF_OK)], "inspect --robot {dir}/r.urdf --tip nope --q 0", 1, &["nope"]),
        case("urdf missing file", &[], "inspect --robot {dir}/absent.urdf --q 0", 1, &["absent.urdf"]),
        // Scene JSON
        scene("scene truncated", r#"{"name": "s", "obstacles": ["#, &["s.json", "line"]),
        scene("scene negative box size", &box_scene(&good_box.replace("[0.1, 0.1, 0.1]", "[0.1, -0.1, 0.1]"), hole), &["s.json", "size"]),
        scene("scene unknown shape", &box_scene(&good_box.replace("\"box\"", "\"cone\""), hole), &["s.json", "cone"]),
        scene("scene zero hole normal", &box_scene(good_box, &hole.replace("[-1, 0, 0]", "[0, 0, 0]")), &["s.json", "normal"]),
        scene("scene duplicate hole ids", &box_scene(good_box, &format!("{hole}, {hole}")), &["s.json", "A"]),
        scene("scene zero quaternion", &box_scene(&good_box.replace("\"rpy\": [0, 0, 0]", "\"quaternion_wxyz\": [0, 0, 0, 0]"), hole), &["s.json", "quaternion"]),
        scene("scene holes of the wrong type", r#"{"name": "s", "obstacles": [], "holes": "many"}"#, &["s.json", "holes"]),
        scene("scene missing mesh file", &box_scene(r#"{"name": "m", "shape": "mesh", "file": "gone.stl", "pose": {"position": [1, 1, 0], "rpy": [0, 0, 0]}}"#, hole), &["gone.stl"]),
        scene("scene infinite position", &box_scene(good_box, &hole.replace("[0.5, 0, 0.5]", "[0.5, 0, 1e999]")), &["s.json"]),
        // Hole CSV
        csv("csv missing column", "id,x,y,z,nx,ny\nA,0.5,0,0.5,-1,0\n", &["h.csv", "nz"]),
        csv("csv not a number", "id,x,y,z,nx,ny,nz\nA,0.5,zero,0.5,-1,0,0\n", &["h.csv", "y"]),
        csv("csv infinite value", "id,x,y,z,nx,ny,nz\nA,0.5,0,inf,-1,0,0\n", &["h.csv", "z"]),
        csv("csv zero normal", "id,x,y,z,nx,ny,nz\nA,0.5,0,0.5,0,0,0\n", &["h.csv", "normal"]),
        csv("csv duplicate ids", "id,x,y,z,nx,ny,nz\nA,0.5,0,0.5,-1,0,0\nA,0.5,0.1,0.5,-1,0,0\n", &["h.csv", "A"]),
        csv("csv no holes", "id,x,y,z,nx,ny,nz\n", &["h.csv", "has no holes"]),
        // Task TOML
        toml("task unknown field", "[vibration]\ndampnig = 0.1\n", &["t.toml", "dampnig"]),
        toml("task wrong type", "[vibration]\ndamping = \"much\"\n", &["t.toml", "damping"]),
        toml("task stiffness of the wrong length", "[vibration]\nstiffness = [1e5, 1e5]\n", &["t.toml", "stiffness"]),
        toml("task duty out of range", "[vibration]\nduty = 1.5\n", &["t.toml", "duty"]),
        toml("task zero harmonics", "[vibration]\nharmonics = 0\n", &["t.toml", "harmonics"]),
        toml("task rows neither 3 nor 6", "[vibration]\nrows = 4\n", &["t.toml", "rows"]),
        toml("task unknown metric", "[vibration]\nmetric = \"max\"\n", &["t.toml", "metric"]),
        toml("task empty omegas", "[vibration]\nomegas = []\n", &["t.toml", "omegas"]),
        toml("task negative omega", "[vibration]\nomegas = [70.0, -1.0]\n", &["t.toml", "omegas"]),
        toml("task zero force direction", "[vibration]\nforce_direction = [0.0, 0.0, 0.0]\n", &["t.toml", "force_direction"]),
        toml("task missing robot file", "robot = \"no-such.urdf\"\n", &["no-such.urdf"]),
        toml("task unknown pair to ignore", "[collision]\nignore_pairs = [[\"panda_link9\", \"floor\"]]\n", &["t.toml", "panda_link9"]),
        toml("task unknown selector", "[plan]\nselector = \"greedy\"\n", &["t.toml", "selector"]),
        toml("task unknown mode", "[optimize]\nmode = \"slow\"\n", &["t.toml", "mode"]),
        toml("task order with a hole twice", "[plan]\norder = [\"R-T01\", \"R-T01\"]\n", &["t.toml", "plan.order", "twice"]),
        toml("task negative standoff", "[cell]\nstandoff = -0.01\n", &["t.toml", "cell.standoff"]),
        toml("task negative rivet tail", "[collision]\nrivet_tail = -0.001\n", &["t.toml", "rivet_tail"]),
        toml("task zero configurations per hole", "[optimize]\nconfigs_per_hole = 0\n", &["t.toml", "configs_per_hole"]),
        toml("task truncated", "[vibration\n", &["t.toml", "line"]),
        // Configurations
        case("configuration of the wrong length", &[], "inspect --q 0,0,0", 2, &["--q", "7", "found 3"]),
        case("configuration with NaN", &[], "inspect --q 0,0,0,NaN,0,0,0", 2, &["--q"]),
        case("configurations file not JSON", &[("c.json", "[[0, 0")], "inspect --configs {dir}/c.json", 1, &["c.json"]),
        case("configurations file with a short entry", &[("c.json", "[[0, 0, 0, -1.5, 0, 1.5, 0], [0, 0]]")], "check --configs {dir}/c.json", 1, &["c.json", "1"]),
        case("path file with one configuration", &[("p.json", "[[0, 0, 0, -1.5, 0, 1.5, 0]]")], "check --path {dir}/p.json", 1, &["p.json"]),
        // Libraries
        lib_case("library truncated", library_text[..library_text.len() / 2].to_string(), "lib.json"),
        lib_case("library not an object", "[1, 2, 3]".into(), "holes"),
        lib_case("library with a short configuration", short_q, "joint values"),
        case("library from another task", &[], &format!("plan --library {lib} --out {{dir}}/plan.json"), 1, &["another task"]),
        case("library without the ω asked for", &[], &format!("plan --task {lib_task} --library {lib} --omega 90 --out {{dir}}/plan.json"), 1, &["90"]),
        // Command lines
        case("negative ω", &[], "optimize --omega -5 --out {dir}/l.json", 2, &["--omega"]),
        case("NaN ω", &[], "optimize --omega NaN --out {dir}/l.json", 2, &["--omega"]),
        case("zero configurations per hole", &[], "optimize --configs-per-hole 0 --out {dir}/l.json", 2, &["--configs-per-hole"]),
        case("zero threads", &[], "optimize --threads 0 --out {dir}/l.json", 2, &["--threads"]),
        case("unknown hole in the order", &[], &format!("plan --task {lib_task} --library {lib} --order R-T01,X-99 --out {{dir}}/plan.json"), 2, &["X-99"]),
        case("unknown selector flag value", &[], &format!("plan --library {lib} --selector greedy --out {{dir}}/plan.json"), 2, &["greedy"]),
        case("start in collision", &[], &format!("plan --task {lib_task} --library {lib} --start 0,1.7,0,-0.1,0,0.5,0 --out {{dir}}/plan.json"), 2, &["--start"]),
        case("replan at a hole not in the plan", &[("p.json", PLAN)], &format!("replan --task {lib_task} --plan {{dir}}/p.json --library {lib} --at Z-1 --order R-T01 --out {{dir}}/r.json"), 2, &["Z-1"]),
        case("replan of a plan with an unknown selector", &[("p.json", &PLAN.replace("robotsp", "greedy"))], &format!("replan --task {lib_task} --plan {{dir}}/p.json --library {lib} --at R-T02 --order R-T03 --out {{dir}}/r.json"), 1, &["p.json", "selector", "greedy"]),
        case("replan of a plan without its seed", &[("p.json", &PLAN.replace("\"seed\": 0, ", ""))], &format!("replan --task {lib_task} --plan {{dir}}/p.json --library {lib} --at R-T02 --order R-T03 --out {{dir}}/r.json"), 1, &["p.json", "seed"]),
        case("replan order with a hole twice", &[("p.json", PLAN)], &format!("replan --task {lib_task} --plan {{dir}}/p.json --library {lib} --at R-T02 --order R-T03,R-T03 --out {{dir}}/r.json"), 2, &["--order", "R-T03", "twice"]),
        case("replan order with a hole already done", &[("p.json", PLAN)], &format!("replan --task {lib_task} --plan {{dir}}/p.json --library {lib} --at R-T02 --order R-T03,R-T01 --out {{dir}}/r.json"), 2, &["--order", "R-T01", "visited before"]),
        case("plan order with a hole twice", &[], &format!("plan --task {lib_task} --library {lib} --order R-T01,R-T02,R-T01 --out {{dir}}/plan.json"), 2, &["--order", "R-T01", "twice"]),
        case("NaN λ", &[], &format!("plan --task {lib_task} --library {lib} --lambda NaN --out {{dir}}/plan.json"), 2, &["--lambda", "NaN"]),
        case("negative λ", &[], &format!("plan --task {lib_task} --library {lib} --lambda -1 --out {{dir}}/plan.json"), 2, &["--lambda", "-1"]),
        case("infinite λ", &[], &format!("plan --task {lib_task} --library {lib} --lambda inf --out {{dir}}/plan.json"), 2, &["--lambda", "inf"]),
        case("negative ω to inspect", &[], "inspect --omega -70 --q 0,-0.785,0,-2.356,0,1.571,0.785", 2, &["--omega", "expected positive frequencies", "-70"]),
        case("library made before the rivet tail", &[("old.json", &library_text.replace("\"rivet_tail\"", "\"tip_allowance\""))], &format!("plan --task {lib_task} --library {{dir}}/old.json --out {{dir}}/plan.json"), 1, &["old.json", "rivet_tail", "re-run"]),
        case("unknown command", &[], "fly", 2, &["fly"]),
        // Output paths
        case("library into a missing folder", &[], "optimize --configs-per-hole 1 --out {dir}/missing/l.json", 1, &["missing"]),
        case("run into a file", &[("taken", "x")], "run --out {dir}/taken", 2, &["not a folder"]),
        case("run into an existing folder", &[("old/results.json", "{}")], "run --out {dir}/old", 2, &["--force"]),
    ]
}

#[test]
fn every_bad_input_gets_a_clear_error() {
    let cases = cases();
    assert!(cases.len() >= 40, "{} cases", cases.len());
    let mut names: Vec<&str> = cases.iter().map(|c| c.name).collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), cases.len(), "distinct cases");
    let mut failures = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        let dir = std::env::temp_dir().join(format!("rivet-bad-{}-{i}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let d = dir.display().to_string();
        for (name, text) in &c.files {
            let path = dir.join(name);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, text.replace("{dir}", &d)).unwrap();
        }
        let args: Vec<String> = c.args.iter().map(|a| a.replace("{dir}", &d)).collect();
        let o = rivet(&args.iter().map(String::as_str).collect::<Vec<_>>());
        let stderr = String::from_utf8_lossy(&o.stderr);
        let missing: Vec<&String> = c.needles.iter().filter(|n| !stderr.contains(n.as_str())).collect();
        if o.status.code() != Some(c.code) || stderr.contains("panicked") || !missing.is_empty() {
            failures.push(format!("{}: exit {:?} (expected {}), missing {missing:?}\n    {}", c.name, o.status.code(), c.code, stderr.trim()));
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
    assert!(failures.is_empty(), "{} of {} cases:\n{}", failures.len(), cases.len(), failures.join("\n"));
}
