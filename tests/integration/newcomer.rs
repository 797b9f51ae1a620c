//! A newcomer's mistakes with an own cell: each gives a non-zero exit and a message that says
//! what to do. Holes in millimetres, normals facing away, an arm without collision geometry, a
//! library gone stale after a stiffness or a scene change; holes without configurations show in
//! the exit codes.

use crate::common;

use common::{panel_holes_csv, rivet, scratch};
use rivet::task::default_task;

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// A hole CSV of panel holes, each row transformed.
fn transformed_csv(ids: &[&str], f: impl Fn([f64; 6]) -> [f64; 6]) -> String {
    let task = default_task();
    let mut csv = String::from("id,x,y,z,nx,ny,nz\n");
    for h in task.scene.holes.iter().filter(|h| ids.contains(&h.id.as_str())) {
        let v = f([h.position.x, h.position.y, h.position.z, h.normal.x, h.normal.y, h.normal.z]);
        csv += &format!("{},{},{},{},{},{},{}\n", h.id, v[0], v[1], v[2], v[3], v[4], v[5]);
    }
    csv
}

fn task_with(name: &str, body: &str) -> std::path::PathBuf {
    scratch(&format!("{name}.toml"), body)
}

#[test]
fn holes_in_millimetres_and_normals_facing_away_are_refused() {
    let mm = scratch("mm.csv", &transformed_csv(&["R-T05", "R-M04"], |v| [v[0] * 1e3, v[1] * 1e3, v[2] * 1e3, v[3], v[4], v[5]]));
    let t = task_with("mm", &format!("holes = \"{}\"\n", mm.display()));
    let o = rivet(&["optimize", "--task", t.to_str().unwrap(), "--out", scratch("mm-lib.json", "").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("from the robot's base") && stderr(&o).contains("millimetres"), "{}", stderr(&o));

    let away = scratch("away.csv", &transformed_csv(&["R-T05"], |v| [v[0], v[1], v[2], -v[3], -v[4], -v[5]]));
    let t = task_with("away", &format!("holes = \"{}\"\n", away.display()));
    let o = rivet(&["optimize", "--task", t.to_str().unwrap(), "--out", scratch("away-lib.json", "").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("R-T05") && stderr(&o).contains("points away"), "{}", stderr(&o));
}

#[test]
fn an_arm_without_collision_geometry_is_an_error_unless_allowed() {
    let urdf = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/panda_bucking_bar.urdf")).unwrap();
    let mut bare = String::new();
    let mut rest = urdf.as_str();
    while let Some(a) = rest.find("<collision>") {
        bare += &rest[..a];
        let b = rest[a..].find("</collision>").unwrap() + a + "</collision>".len();
        rest = &rest[b..];
    }
    bare += rest;
    let robot = scratch("bare.urdf", &bare);
    let q = scratch("bare-q.json", "[[0, -0.785, 0, -2.356, 0, 1.571, 0.785]]");
    let t = task_with("bare", &format!("robot = \"{}\"\n", robot.display()));
    let o = rivet(&["check", "--task", t.to_str().unwrap(), "--configs", q.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no collision geometry at all") && stderr(&o).contains("allow_missing"), "{}", stderr(&o));
    // Allowed: it runs, and every link that no check can see is named.
    let t = task_with("bare-allowed", &format!("robot = \"{}\"\n[collision]\nallow_missing = true\n", robot.display()));
    let o = rivet(&["check", "--task", t.to_str().unwrap(), "--configs", q.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    for link in ["panda_link1", "panda_link7", "bucking_bar"] {
        assert!(stderr(&o).contains(link), "{link} named: {}", stderr(&o));
    }
    // The embedded Panda: every link with mass has geometry, nothing to say.
    let o = rivet(&["check", "--configs", q.to_str().unwrap()]);
    assert!(!stderr(&o).contains("no collision geometry"), "{}", stderr(&o));
}

#[test]
fn holes_without_configurations_show_in_the_exit_codes() {
    // A hole inside the robot's own base column: every configuration that reaches it collides.
    let inside = "inside,0.0,0.0,0.3,1,0,0\n";
    let both = scratch("some.csv", &(panel_holes_csv(&["R-T05"]) + inside));
    let t = task_with("some", &format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 2\n", both.display()));
    let lib = scratch("some-lib.json", "");
    let o = rivet(&["optimize", "--task", t.to_str().unwrap(), "--out", lib.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4), "some holes without configurations: {}", stderr(&o));
    assert!(stderr(&o).contains("inside: in-collision"), "{}", stderr(&o));
    assert!(stderr(&o).contains("projections collide") && stderr(&o).contains("with `bucking_bar`"), "the pre-check names the pair: {}", stderr(&o));
    // `rivet check --holes`: the pre-check as a table, exit 5 when a hole is reached by no start.
    let o = rivet(&["check", "--task", t.to_str().unwrap(), "--holes", "--starts", "50"]);
    assert_eq!(o.status.code(), Some(5), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("R-T05") && table.contains("inside:") && table.contains("1 of 2 holes reached"), "{table}");
    let o = rivet(&["check", "--holes", "--starts", "20", "--json"]);
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = doc["holes"].as_array().unwrap();
    assert_eq!(rows.len(), 64);
    let all = rows.iter().all(|r| r["reached"].as_u64().unwrap() > 0);
    assert_eq!(o.status.code(), Some(if all { 0 } else { 5 }), "exit 5 exactly when some hole is reached by no start");
    for r in rows {
        let n = |k: &str| r[k].as_u64().unwrap();
        assert_eq!(n("reached") + n("not_converged") + n("joint_limits") + n("collision"), 20, "every start counted once: {r}");
    }
    // plan leaves it out, names it, and exits 4 too.
    let o = rivet(&["plan", "--task", t.to_str().unwrap(), "--library", lib.to_str().unwrap(), "--out", scratch("some-plan.json", "").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    assert!(stderr(&o).contains("hole inside left out"), "{}", stderr(&o));

    let none = scratch("none.csv", &format!("id,x,y,z,nx,ny,nz\n{inside}"));
    let t = task_with("none", &format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 2\n", none.display()));
    let o = rivet(&["optimize", "--task", t.to_str().unwrap(), "--out", scratch("none-lib.json", "").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "no hole has a configuration: {}", stderr(&o));
    assert!(stderr(&o).contains("no hole has a configuration"), "{}", stderr(&o));
}

#[test]
fn a_library_gone_stale_is_refused_with_what_changed() {
    let csv = scratch("stale.csv", &panel_holes_csv(&["R-T05", "R-T06"]));
    let t = task_with("stale", &format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 2\n", csv.display()));
    let lib = scratch("stale-lib.json", "");
    assert!(rivet(&["optimize", "--task", t.to_str().unwrap(), "--out", lib.to_str().unwrap()]).status.success());
    let plan = |task: &std::path::Path| rivet(&["plan", "--task", task.to_str().unwrap(), "--library", lib.to_str().unwrap(), "--out", scratch("stale-plan.json", "").to_str().unwrap()]);
    assert!(plan(&t).status.success(), "the same task plans");

    let stiffer = task_with("stiffer", &format!("holes = \"{}\"\n[vibration]\nstiffness = 2e5\n", csv.display()));
    let o = plan(&stiffer);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("vibration.stiffness") && stderr(&o).contains("differs from the library's") && stderr(&o).contains("re-run `rivet optimize`"), "{}", stderr(&o));

    // The structure changed after optimising: a shelf moved.
    let scene: serde_json::Value = serde_json::from_str(rivet::task::PANEL64_JSON).unwrap();
    let mut moved = scene.clone();
    moved["obstacles"][30]["pose"]["position"][2] = serde_json::json!(0.41);
    let scene_file = scratch("moved-scene.json", &serde_json::to_string(&moved).unwrap());
    let changed = task_with("moved", &format!("scene = \"{}\"\nholes = \"{}\"\n", scene_file.display(), csv.display()));
    let o = plan(&changed);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("structure") && stderr(&o).contains("re-run `rivet optimize`"), "{}", stderr(&o));
    // The same scene from a file: the same fingerprint, accepted.
    let same_file = scratch("same-scene.json", rivet::task::PANEL64_JSON);
    let same = task_with("same", &format!("scene = \"{}\"\nholes = \"{}\"\n", same_file.display(), csv.display()));
    assert!(plan(&same).status.success(), "{}", stderr(&plan(&same)));
}
