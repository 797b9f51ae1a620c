//! MoveIt SRDFs: the self-collision pairs they leave checked, their named states as the
//! planner's hub, the embedded Panda's own SRDF against the pairs of `robots/README.md`, and a
//! Panda read from files giving the embedded one's library and plan bit for bit.

use crate::common;

use std::path::{Path, PathBuf};

use common::{panel_holes_csv, rivet, scratch, without_timings};
use rivet::collision::{CollisionSettings, CollisionWorld};
use rivet::model::{load_urdf_file, load_urdf_str, panda, parse_srdf, Robot, PANDA_TIP};
use rivet::pipeline::Cell;
use rivet::task::{default_task, load_task_file};
use serde_json::Value;

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn world(robot: &Robot) -> CollisionWorld {
    CollisionWorld::new(robot, &default_task().scene, &CollisionSettings::default()).unwrap()
}

fn collision_links(robot: &Robot) -> Vec<String> {
    robot.links.iter().filter(|l| !l.collision.is_empty()).map(|l| l.name.clone()).collect()
}

/// The pairs of `robots/README.md`, written out: links 0–2 against links 5–7, and the bar
/// against links 0–5.
fn readme_pairs(a: &str, b: &str) -> bool {
    let link = |n: &str| n.strip_prefix("panda_link").and_then(|i| i.parse::<u32>().ok());
    let one = |x: &str, y: &str| match (link(x), link(y), x == "bucking_bar") {
        (Some(i), Some(j), _) => i <= 2 && (5..=7).contains(&j),
        (None, Some(j), true) => j <= 5,
        _ => false,
    };
    one(a, b) || one(b, a)
}

#[test]
fn the_embedded_srdf_leaves_checked_exactly_the_pairs_of_the_robots_readme() {
    let robot = panda(PANDA_TIP).unwrap();
    assert_eq!(robot.srdf.as_deref(), Some("embedded:panda_bucking_bar.srdf"));
    let w = world(&robot);
    let links = collision_links(&robot);
    assert_eq!(links.len(), 9, "links 0–7 and the bar");
    let mut checked = 0;
    for (i, a) in links.iter().enumerate() {
        for b in &links[i + 1..] {
            assert_eq!(w.pair_checked(a, b), readme_pairs(a, b), "{a} / {b}");
            checked += usize::from(readme_pairs(a, b));
        }
    }
    assert_eq!(checked, 15);
}

#[test]
fn an_srdf_replaces_the_adjacency_rule() {
    let plain = load_urdf_file(&repo("robots/panda_bucking_bar.urdf"), PANDA_TIP).unwrap();
    assert!(plain.disabled_collisions.is_none());
    let w = world(&plain);
    // Without an SRDF: every pair on bodies not joined by one joint.
    assert!(!w.pair_checked("panda_link3", "panda_link4"));
    assert!(w.pair_checked("panda_link3", "panda_link5"));
    assert!(w.pair_checked("panda_link4", "bucking_bar"));
    // An SRDF that disables one pair: adjacent links are checked now (MoveIt's rule: only the
    // pairs it lists are left out), the listed pair is not, one rigid body never is.
    let srdf = r#"<robot name="p"><disable_collisions link1="panda_link5" link2="panda_link3" reason="Never"/></robot>"#;
    let mut robot = plain.clone();
    robot.apply_srdf(parse_srdf(srdf, "one.srdf").unwrap()).unwrap();
    let w = world(&robot);
    assert!(w.pair_checked("panda_link3", "panda_link4"));
    assert!(!w.pair_checked("panda_link3", "panda_link5"));
    assert!(!w.pair_checked("panda_link7", "bucking_bar"), "one rigid body");
    let ready = robot.named_state("ready").err();
    assert!(ready.is_some_and(|e| e.to_string().contains("no group_state `ready`")), "this SRDF names no state");
}

#[test]
fn a_panda_read_from_files_with_its_srdf_gives_the_embedded_library_and_plan_bit_for_bit() {
    let ids = ["R-T03", "R-M05", "L-M05", "L-T02"];
    let csv = scratch("srdf-holes.csv", &panel_holes_csv(&ids));
    let common = format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 6\nseed = 3\n", csv.display());
    let embedded = scratch("srdf-embedded.toml", &common);
    let files = scratch(
        "srdf-files.toml",
        &format!("robot = \"{}\"\nsrdf = \"{}\"\n{common}", repo("robots/panda_bucking_bar.urdf").display(), repo("robots/panda_bucking_bar.srdf").display()),
    );
    let both = [embedded, files].map(|task| {
        let t = task.to_str().unwrap().to_string();
        let library = scratch(&format!("{}.library.json", task.file_stem().unwrap().to_str().unwrap()), "");
        let plan = library.with_extension("plan.json");
        let o = rivet(&["optimize", "--task", &t, "--threads", "2", "--out", library.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let o = rivet(&["plan", "--task", &t, "--library", library.to_str().unwrap(), "--out", plan.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        [library, plan].map(|p| {
            let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
            without_timings(&mut doc);
            doc["task"] = Value::Null;
            doc
        })
    });
    assert_eq!(both[0][0]["fingerprint"], both[1][0]["fingerprint"], "the same robot, semantics included");
    assert_eq!(both[0][0], both[1][0], "library");
    assert_eq!(both[0][1], both[1][1], "plan");
    assert_eq!(both[0][1]["metrics"]["valid"], true);
}

#[test]
fn the_hub_is_the_srdf_state_named_by_the_task() {
    let cell = Cell::embedded();
    let ready = cell.task.robot.named_state("ready").unwrap();
    let expected = [0.0, -std::f64::consts::FRAC_PI_4, 0.0, -3.0 * std::f64::consts::FRAC_PI_4, 0.0, std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_4];
    assert_eq!(ready, expected, "Franka's ready pose, to the last bit");
    assert_eq!(cell.planner(None).hubs, vec![ready.clone()]);

    let srdf = std::fs::read_to_string(repo("robots/panda_bucking_bar.srdf")).unwrap().replace(
        "<end_effector",
        r#"<group_state name="tucked" group="panda_arm">
    <joint name="panda_joint1" value="0.1"/><joint name="panda_joint2" value="-1.2"/><joint name="panda_joint3" value="0"/>
    <joint name="panda_joint4" value="-2.8"/><joint name="panda_joint5" value="0"/><joint name="panda_joint6" value="1.7"/>
    <joint name="panda_joint7" value="0.7"/>
  </group_state>
  <end_effector"#,
    );
    let srdf = scratch("hub.srdf", &srdf);
    let task = |plan: &str| {
        let path = scratch("hub.toml", &format!("srdf = \"{}\"\n[plan]\n{plan}\n", srdf.display()));
        load_task_file(&path).map(|t| Cell::new(t).unwrap())
    };
    assert_eq!(task("hub_state = \"tucked\"").unwrap().planner(None).hubs, vec![vec![0.1, -1.2, 0.0, -2.8, 0.0, 1.7, 0.7]]);
    assert_eq!(task("").unwrap().planner(None).hubs, vec![ready.clone()], "`ready` by default");
    assert!(task("hub_state = \"none\"").unwrap().planner(None).hubs.is_empty());
    let start = [0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8];
    assert_eq!(task("hub_state = \"tucked\"").unwrap().planner(Some(&start)).hubs, vec![start.to_vec(), vec![0.1, -1.2, 0.0, -2.8, 0.0, 1.7, 0.7]], "the start first");
    let e = task("hub_state = \"home\"").err().unwrap().to_string();
    assert!(e.contains("plan.hub_state") && e.contains("no group_state `home`") && e.contains("ready, tucked"), "{e}");
}

/// The error of a task whose SRDF is `srdf`.
fn srdf_error(name: &str, srdf: &str) -> String {
    let file = scratch(name, srdf);
    let task = scratch(&format!("{name}.toml"), &format!("srdf = \"{}\"\n", file.display()));
    let e = load_task_file(&task).err().expect("refused").to_string();
    assert!(e.contains(&file.display().to_string()), "names the SRDF: {e}");
    e
}

#[test]
fn bad_srdfs_are_refused_naming_the_file_and_the_element() {
    let e = srdf_error("nolink.srdf", r#"<robot name="p"><disable_collisions link1="panda_link1" link2="panda_hand" reason="Never"/></robot>"#);
    assert!(e.contains("`panda_hand` is not a link") && e.contains("panda_link1"), "{e}");
    let short = r#"<robot name="p"><group_state name="ready" group="arm">
  <joint name="panda_joint1" value="0"/><joint name="panda_joint2" value="0"/><joint name="panda_joint3" value="0"/>
  <joint name="panda_joint4" value="-2"/><joint name="panda_joint5" value="0"/><joint name="panda_joint6" value="1"/>
</group_state></robot>"#;
    let e = srdf_error("short.srdf", short);
    assert!(e.contains("plan.hub_state") && e.contains(":1: group_state `ready`") && e.contains("gives 6 of the chain's 7 joint values; missing: panda_joint7"), "{e}");
    let e = srdf_error("unknown-joint.srdf", &short.replace("</group_state>", r#"<joint name="elbow" value="0"/></group_state>"#));
    assert!(e.contains("`elbow` is not a joint"), "{e}");
    let e = srdf_error("outside.srdf", &short.replace("</group_state>", r#"<joint name="panda_joint7" value="9"/></group_state>"#));
    assert!(e.contains("panda_joint7") && e.contains("outside its limits"), "{e}");
    let e = srdf_error("value.srdf", &short.replace(r#"value="-2""#, r#"value="-2 1""#));
    assert!(e.contains(":3: group_state `ready` > joint `panda_joint4`") && e.contains("expected one finite number"), "{e}");
    let e = srdf_error("xml.srdf", "<robot name=\"p\">\n<disable_collisions link1=\"a\"\n</robot>");
    assert!(e.contains("malformed XML"), "{e}");
    let e = srdf_error("attr.srdf", r#"<robot name="p"><disable_collisions link1="panda_link1"/></robot>"#);
    assert!(e.contains("missing attribute `link2`"), "{e}");
    let missing = scratch("missing.toml", "srdf = \"does-not-exist.srdf\"\n");
    let e = load_task_file(&missing).err().unwrap().to_string();
    assert!(e.contains("does-not-exist.srdf"), "{e}");
}

#[test]
fn links_and_joints_the_chain_leaves_out_may_be_named() {
    // A gripper finger behind a prismatic joint off the chain, as in vendors' SRDFs.
    let urdf = r#"<robot name="arm">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l1"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l2"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="tip"/>
  <link name="finger"><collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0 0 0.4"/></joint>
  <joint name="grip" type="prismatic"><parent link="l2"/><child link="finger"/><axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>
</robot>"#;
    let mut robot = load_urdf_str(urdf, "arm.urdf", "tip", Path::new(".")).unwrap();
    assert_eq!(robot.left_out_links, ["finger"]);
    let srdf = r#"<robot name="arm">
  <group_state name="open" group="hand"><joint name="grip" value="0.04"/></group_state>
  <group_state name="up" group="arm"><joint name="j2" value="0.5"/><joint name="j1" value="-1"/><joint name="grip" value="0"/></group_state>
  <disable_collisions link1="finger" link2="l1" reason="Never"/>
  <disable_collisions link1="base" link2="l2" reason="Never"/>
</robot>"#;
    robot.apply_srdf(parse_srdf(srdf, "arm.srdf").unwrap()).unwrap();
    assert_eq!(robot.disabled_collisions.as_deref(), Some(&[("base".to_string(), "l2".to_string())][..]), "pairs on the model only");
    assert_eq!(robot.named_state("up").unwrap(), [-1.0, 0.5], "in the chain's joint order");
    let e = robot.named_state("open").err().unwrap().to_string();
    assert!(e.contains("gives 0 of the chain's 2 joint values; missing: j1, j2"), "{e}");
}
