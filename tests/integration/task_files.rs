//! Task files, scenes and hole lists: the defaults, every documented field, relative paths,
//! and the errors that name the file, line and field.

use crate::common;

use std::path::{Path, PathBuf};

use rivet::collision::CollisionWorld;
use rivet::task::{default_task, load_task_file, parse_holes_csv, parse_scene, ObstacleShape, Order, TaskError};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rivet-task-tests-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

fn message(e: TaskError) -> String {
    let mut s = e.to_string();
    let mut source = std::error::Error::source(&e);
    while let Some(c) = source {
        s += &format!(": {c}");
        source = c.source();
    }
    s
}

const TETRAHEDRON_STL: &str = "solid t
facet normal 0 0 -1
 outer loop
  vertex 0 0 0
  vertex 0 1 0
  vertex 1 0 0
 endloop
endfacet
facet normal 0 -1 0
 outer loop
  vertex 0 0 0
  vertex 1 0 0
  vertex 0 0 1
 endloop
endfacet
facet normal -1 0 0
 outer loop
  vertex 0 0 0
  vertex 0 0 1
  vertex 0 1 0
 endloop
endfacet
facet normal 1 1 1
 outer loop
  vertex 1 0 0
  vertex 0 1 0
  vertex 0 0 1
 endloop
endfacet
endsolid t
";

const TETRAHEDRON_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

fn scene_json(extra_obstacles: &str) -> String {
    format!(
        r#"{{"name": "small", "robot_base": {{"position": [0, 0, 0.1], "quaternion_wxyz": [1, 0, 0, 0]}},
  "obstacles": [
    {{"name": "wall", "shape": "box", "size": [0.1, 1, 1], "pose": {{"position": [1.5, 0, 0.5], "rpy": [0, 0, 0]}}}},
    {{"name": "post", "shape": "cylinder", "radius": 0.05, "length": 1.0, "pose": {{"position": [-1, 1, 0.5]}}}},
    {{"name": "ball", "shape": "sphere", "radius": 0.1, "pose": {{"position": [-1, -1, 1]}}}},
    {{"name": "stl", "shape": "mesh", "file": "meshes/t.stl", "scale": [0.1, 0.1, 0.1], "pose": {{"position": [2, 2, 0]}}}},
    {{"name": "obj", "shape": "mesh", "file": "meshes/t.obj", "pose": {{"position": [-2, 2, 0]}}}}{extra_obstacles}
  ],
  "holes": [
    {{"id": "A", "group": "top", "cluster": "right", "position": [0.5, 0, 0.5], "normal": [-2, 0, 0]}},
    {{"id": "B", "position": [0.5, 0.1, 0.5], "normal": [-1, 0, 0]}}
  ]}}"#
    )
}

#[test]
fn the_default_task_is_the_panda_and_the_panel() {
    let task = default_task();
    assert_eq!(task.robot.dof(), 7);
    assert_eq!(task.robot.tip_frame, "bar_tip");
    assert_eq!(task.scene.holes.len(), 64);
    assert_eq!(task.scene.obstacles.len(), 80);
    assert_eq!(task.scene.holes[0].id, "R-T01");
    assert_eq!(task.collision.ignore_pairs, vec![("panda_link1".to_string(), "floor".to_string())]);
    assert_eq!(task.collision.rivet_tail, 0.005);
    assert_eq!(task.cell.standoff, 0.02);
    assert!(task.warnings.is_empty());
    assert_eq!(task.optimize.configs_per_hole, 500);
    assert_eq!(task.plan.lambda, 10.0);
    assert!(task.omegas.is_none());
    for h in &task.scene.holes {
        assert!((h.normal.norm() - 1.0).abs() < 1e-12);
        assert!(["top", "middle", "bottom"].contains(&h.group.as_str()));
    }
}

#[test]
fn every_documented_field_is_read_with_paths_relative_to_the_task() {
    let d = dir("full");
    write(&d, "meshes/t.stl", TETRAHEDRON_STL);
    write(&d, "meshes/t.obj", TETRAHEDRON_OBJ);
    write(&d, "scenes/small.json", &scene_json("").replace("meshes/", "../meshes/"));
    write(&d, "holes.csv", "id,x,y,z,nx,ny,nz,group,cluster\nH1,0.5,0,0.4,-1,0,0,bottom,left\nH2, 0.5, 0.1, 0.4, 0, 0, 2\n");
    let urdf = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/panda_bucking_bar.urdf")).unwrap();
    write(&d, "robots/panda.urdf", &urdf);
    for i in 0..8 {
        let mesh = std::fs::read(format!("{}/robots/panda/meshes/collision/link{i}.stl", env!("CARGO_MANIFEST_DIR"))).unwrap();
        std::fs::create_dir_all(d.join("robots/panda/meshes/collision")).unwrap();
        std::fs::write(d.join(format!("robots/panda/meshes/collision/link{i}.stl")), mesh).unwrap();
    }
    let task_path = write(
        &d,
        "task.toml",
        r#"robot = "robots/panda.urdf"
tip = "bar_tip"
scene = "scenes/small.json"
holes = "holes.csv"

[vibration]
stiffness = [600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0]
damping = 5
amplitude = 100.0
duty = 0.5
harmonics = 7
rows = 6
metric = "peak"
omegas = [72.5]
force_direction = [0.0, 0.0, 1.0]

[optimize]
configs_per_hole = 50
mode = "faithful"
seed = 7
distinct = 0.2

[collision]
rivet_tail = 0.004
margin = 0.001
ignore_pairs = [["panda_link7", "wall"], ["panda_link2", "panda_link6"]]
motion_resolution = 0.01

[plan]
selector = "min-displacement"
lambda = 3.0
order = ["H2", "H1"]
edge_cost = "authors"
seed = 3
start = [0, -0.785, 0, -2.356, 0, 1.571, 0.785]
segment_time_budget = 2.0
iterations = 1000

[cell]
standoff = 0.03
"#,
    );
    let task = load_task_file(&task_path).unwrap();
    assert!(task.robot.source.ends_with("panda.urdf"));
    assert_eq!(task.scene.obstacles.len(), 5);
    assert_eq!(task.scene.world_from_base.translation.z, 0.1);
    assert_eq!(task.scene.holes.len(), 2, "the CSV replaces the scene's holes");
    assert_eq!(task.scene.holes[1].normal.z, 1.0, "normals are normalised");
    assert_eq!(task.scene.holes[0].group, "bottom");
    assert_eq!(task.vibration.rows, 6);
    assert_eq!(task.vibration.metric, rivet::vibration::Metric::Peak);
    assert_eq!(task.omegas, Some(vec![72.5]));
    assert_eq!(task.optimize.mode, rivet::ik::Mode::Faithful);
    assert_eq!(task.collision.margin, 0.001);
    assert_eq!(task.collision.rivet_tail, 0.004);
    assert_eq!(task.cell.standoff, 0.03);
    assert_eq!(task.plan.selector, rivet::plan::SelectorKind::MinDisplacement);
    assert_eq!(task.plan.edge_cost, rivet::sequence::EdgeCostKind::Authors);
    assert!(task.warnings.is_empty());
    assert_eq!(task.plan.order, Order::Ids(vec!["H2".into(), "H1".into()]));
    assert_eq!(task.plan.iterations, Some(1000));
    match &task.scene.obstacles[3].shape {
        ObstacleShape::Mesh { mesh, .. } => {
            assert_eq!(mesh.triangles.len(), 4);
            assert!(mesh.vertices.iter().flatten().all(|v| *v <= 0.1 + 1e-9), "scaled by 0.1");
        }
        other => panic!("{other:?}"),
    }
    // Every shape kind becomes a collision shape, and the robot far from them is free.
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
    assert!(world.is_valid(&task.robot, &[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]));
    assert!(!world.pair_checked("panda_link7", "wall"));
    assert!(world.pair_checked("panda_link6", "wall"));
    // Without its meshes the robot's collision model names the link and the file.
    std::fs::remove_file(d.join("robots/panda/meshes/collision/link3.stl")).unwrap();
    let e = CollisionWorld::new(&task.robot, &task.scene, &task.collision).err().unwrap().to_string();
    assert!(e.contains("panda_link3") && e.contains("link3.stl"), "{e}");
}

fn task_error(toml: &str, name: &str) -> String {
    let d = dir(name);
    write(&d, "meshes/t.stl", TETRAHEDRON_STL);
    write(&d, "meshes/t.obj", TETRAHEDRON_OBJ);
    write(&d, "scene.json", &scene_json(""));
    let p = write(&d, "task.toml", toml);
    message(load_task_file(&p).unwrap_err())
}

#[test]
fn task_file_errors_name_the_field() {
    let e = task_error("[vibration]\nstifness = 1\n", "typo");
    assert!(e.contains("stifness") && e.contains("task.toml") && e.contains("line 2"), "{e}");
    let e = task_error("tip = \"bar_tip\"\nrobot_file = \"x\"\n", "unknown-top");
    assert!(e.contains("robot_file"), "{e}");
    let e = task_error("[vibration]\nharmonics = \"nine\"\n", "type");
    assert!(e.contains("harmonics") && e.contains("line 2"), "{e}");
    let e = task_error("[vibration\n", "malformed");
    assert!(e.contains("task.toml") && e.contains("line 1"), "{e}");
    let e = task_error("[vibration]\nstiffness = [1, 2]\n", "stiffness");
    assert!(e.contains("vibration.stiffness") && e.contains("7 values"), "{e}");
    let e = task_error("[vibration]\nomegas = [70, -1]\n", "omega");
    assert!(e.contains("vibration.omegas"), "{e}");
    let e = task_error("[optimize]\nconfigs_per_hole = 0\n", "m0");
    assert!(e.contains("optimize.configs_per_hole"), "{e}");
    let e = task_error("[collision]\nignore_pairs = [[\"panda_link9\", \"floor\"]]\n", "ignore");
    assert!(e.contains("collision.ignore_pairs[0]") && e.contains("panda_link9"), "{e}");
    let e = task_error("[collision]\nignore_pairs = [[\"panda_link2\", \"ceiling\"]]\n", "ignore2");
    assert!(e.contains("ceiling"), "{e}");
    let e = task_error("[plan]\norder = [\"R-T01\", \"nope\"]\n", "order");
    assert!(e.contains("plan.order") && e.contains("nope"), "{e}");
    let e = task_error("[plan]\nstart = [0, 0]\n", "start");
    assert!(e.contains("plan.start") && e.contains("7 joint values"), "{e}");
    let e = task_error("tip = \"wrist\"\n", "tip");
    assert!(e.contains("tip frame `wrist`"), "{e}");
    let e = task_error("scene = \"missing.json\"\n", "noscene");
    assert!(e.contains("missing.json"), "{e}");
    let e = task_error("robot = \"missing.urdf\"\n", "norobot");
    assert!(e.contains("missing.urdf"), "{e}");
    let e = task_error("[collision]\nmargin = nan\n", "nan");
    assert!(e.contains("collision.margin"), "{e}");
}

#[test]
fn scene_errors_name_the_element() {
    let d = dir("scene");
    let err = |text: &str| message(parse_scene(text, "s.json", &d).unwrap_err());
    let e = err("{\"obstacles\": [ {\"name\": \"a\", \"shape\": \"box\" ");
    assert!(e.contains("s.json") && e.contains("line 1"), "{e}");
    let e = err(r#"{"obstacles": [{"name": "a", "shape": "box", "size": [1, 0, 1]}], "holes": [{"id": "h", "position": [0,0,0], "normal": [1,0,0]}]}"#);
    assert!(e.contains("obstacles[0] (\"a\").size"), "{e}");
    let e = err(r#"{"obstacles": [{"name": "a", "shape": "cone", "radius": 1}], "holes": []}"#);
    assert!(e.contains("obstacles[0] (\"a\").shape") && e.contains("cone"), "{e}");
    let e = err(r#"{"obstacles": [{"name": "a", "shape": "box", "size": [1,1,1], "colour": "red"}], "holes": []}"#);
    assert!(e.contains("colour"), "{e}");
    let e = err(r#"{"obstacles": [{"name": "m", "shape": "mesh", "file": "nowhere.stl"}], "holes": [{"id": "h", "position": [0,0,0], "normal": [1,0,0]}]}"#);
    assert!(e.contains("obstacles[0] (\"m\").file") && e.contains("nowhere.stl"), "{e}");
    let e = err(r#"{"obstacles": [], "holes": [{"id": "h", "position": [0,0,0], "normal": [0,0,0]}]}"#);
    assert!(e.contains("holes[0] (\"h\").normal") && e.contains("non-zero"), "{e}");
    let e = err(r#"{"obstacles": [], "holes": [{"id": "h", "position": [0,0,0], "normal": [1,0,0]}, {"id": "h", "position": [1,0,0], "normal": [1,0,0]}]}"#);
    assert!(e.contains("holes[1] (\"h\").id") && e.contains("duplicate"), "{e}");
    let e = err(r#"{"obstacles": [{"name": "a", "shape": "box", "size": [1,1,1]}, {"name": "a", "shape": "sphere", "radius": 1}], "holes": [{"id": "h", "position": [0,0,0], "normal": [1,0,0]}]}"#);
    assert!(e.contains("duplicate obstacle"), "{e}");
    let e = err(r#"{"obstacles": [{"name": "a", "shape": "box", "size": [1,1,1], "pose": {"quaternion_wxyz": [2, 0, 0, 0]}}], "holes": [{"id": "h", "position": [0,0,0], "normal": [1,0,0]}]}"#);
    assert!(e.contains("quaternion_wxyz") && e.contains("unit"), "{e}");
    // A scene without holes is read (a task's hole CSV may give them) ...
    assert!(parse_scene(r#"{"obstacles": [], "holes": []}"#, "s.json", &d).unwrap().holes.is_empty());
    // ... unknown top-level keys are errors, `units` is read, and degrees in `rpy` are caught.
    let e = err(r#"{"obstacles": [], "holes": [], "unit": "mm"}"#);
    assert!(e.contains("unit"), "{e}");
    let e = err(r#"{"units": {"length": "inch"}, "obstacles": [], "holes": []}"#);
    assert!(e.contains("units.length") && e.contains("inch"), "{e}");
    let e = err(r#"{"obstacles": [{"name": "a", "shape": "box", "size": [1,1,1], "pose": {"rpy": [0, 0, 90]}}], "holes": []}"#);
    assert!(e.contains("obstacles[0] (\"a\").pose.rpy") && e.contains("degrees"), "{e}");
    let mm = parse_scene(
        r#"{"units": {"length": "mm", "angle": "deg"}, "obstacles": [{"name": "a", "shape": "box", "size": [10, 20, 30], "pose": {"position": [100, 0, 0], "rpy": [0, 0, 90]}}], "holes": [{"id": "h", "position": [500, 0, 400], "normal": [-1, 0, 0]}]}"#,
        "s.json",
        &d,
    )
    .unwrap();
    let ObstacleShape::Box { size } = mm.obstacles[0].shape else { panic!() };
    assert_eq!(size, [0.01, 0.02, 0.03]);
    assert!((mm.obstacles[0].world_from_obstacle.translation.x - 0.1).abs() < 1e-15);
    assert!((mm.obstacles[0].world_from_obstacle.rotation[(1, 0)] - 1.0).abs() < 1e-12, "90° about z");
    assert!((mm.holes[0].position - nalgebra::Vector3::new(0.5, 0.0, 0.4)).norm() < 1e-15);
    let bad_stl = write(&d, "bad.stl", "solid x\nfacet nonsense\n");
    let text = format!(r#"{{"obstacles": [{{"name": "m", "shape": "mesh", "file": "{}"}}], "holes": [{{"id": "h", "position": [0,0,0], "normal": [1,0,0]}}]}}"#, bad_stl.display());
    let e = err(&text);
    assert!(e.contains("bad.stl") && e.contains("STL"), "{e}");
}

#[test]
fn hole_csv_errors_name_the_line_and_column() {
    let err = |text: &str| message(parse_holes_csv(text, "h.csv").unwrap_err());
    assert!(parse_holes_csv("id,x,y,z,nx,ny,nz\n", "h.csv").unwrap().is_empty(), "no holes: the task refuses it");
    let ok = parse_holes_csv("id,x,y,z,nx,ny,nz\na,0,0,0,0,0,1\n", "h.csv").unwrap();
    assert_eq!(ok[0].group, "");
    let e = err("name,x,y,z,nx,ny,nz\na,0,0,0,0,0,1\n");
    assert!(e.contains("header") && e.contains("id,x,y,z,nx,ny,nz"), "{e}");
    let e = err("id,x,y,z,nx,ny,nz\na,0,0,0,0,0,1\nb,0,zero,0,0,0,1\n");
    assert!(e.contains("line 3") && e.contains("column `y`") && e.contains("zero"), "{e}");
    let e = err("id,x,y,z,nx,ny,nz\na,0,0,0,0,0,0\n");
    assert!(e.contains("line 2") && e.contains("normal"), "{e}");
    let e = err("id,x,y,z,nx,ny,nz\na,0,0,0,0,0,1\na,1,0,0,0,0,1\n");
    assert!(e.contains("line 3") && e.contains("duplicate"), "{e}");
    let e = err("id,x,y,z,nx,ny,nz\na,0,0,NaN,0,0,1\n");
    assert!(e.contains("column `z`"), "{e}");
    let e = err("id,x,y,z,nx,ny,nz\na,0,0\n");
    assert!(e.contains("line 2") && e.contains("expected 7 fields"), "{e}");
}

#[test]
fn tip_allowance_is_read_as_the_rivet_tail_with_a_warning() {
    let d = dir("allowance");
    let path = write(&d, "task.toml", "[collision]\ntip_allowance = 0.004\n");
    let task = load_task_file(&path).unwrap();
    assert_eq!(task.collision.rivet_tail, 0.004);
    assert_eq!(task.warnings.len(), 1);
    assert!(task.warnings[0].contains("collision.tip_allowance") && task.warnings[0].contains("rivet_tail"), "{:?}", task.warnings);
    // Both names at once: refused, naming the field.
    let both = write(&d, "both.toml", "[collision]\ntip_allowance = 0.004\nrivet_tail = 0.005\n");
    let e = load_task_file(&both).unwrap_err().to_string();
    assert!(e.contains("collision.tip_allowance"), "{e}");
    // The binary prints the warning.
    let o = common::rivet(&["check", "--task", path.to_str().unwrap(), "--configs", write(&d, "q.json", "[[0, -0.785, 0, -2.356, 0, 1.571, 0.785]]").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("warning: ") && String::from_utf8_lossy(&o.stderr).contains("tip_allowance"));
}

#[test]
fn the_readme_task_file_reads_as_written() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme.find("```toml\n").unwrap() + "```toml\n".len();
    let text = &readme[start..start + readme[start..].find("```").unwrap()];
    // Its hole CSV is the user's own: the panel's holes stand in for it.
    let dir = std::env::temp_dir().join(format!("rivet-readme-task-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let text = text.replace("\"robots/", &format!("\"{root}/robots/")).replace("\"scenes/", &format!("\"{root}/scenes/"));
    let panel = rivet::task::default_task();
    let ids: Vec<&str> = panel.scene.holes.iter().map(|h| h.id.as_str()).take(3).collect();
    std::fs::write(dir.join("holes.csv"), common::panel_holes_csv(&ids)).unwrap();
    let task = rivet::task::parse_task(&text, "README.md", &dir).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(task.cell.dwell_s, 2.0);
    assert_eq!(task.limits.scale, 0.9);
    assert_eq!(task.scene.holes.len(), 3);
    assert_eq!(task.cell.stations.iter().map(|s| (s.name.as_str(), s.holes.len())).collect::<Vec<_>>(), [("bay 1", 2), ("bay 2", 1)]);
    std::fs::remove_dir_all(&dir).unwrap();
}
