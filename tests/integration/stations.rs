//! `[[cell.station]]`: the robot's base placed per cluster of holes. A station at the scene's own
//! base changes nothing; moved stations give configurations and motions that an independently
//! built cell, with its `robot_base` at the station, finds right; bad stations are refused by name.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use nalgebra::Vector3;
use rivet::collision::CollisionWorld;
use rivet::ik::hole_error;
use rivet::kinematics::forward_kinematics_from;
use rivet::math::Pose;
use rivet::task::{default_task, parse_task, Station, Task};
use rivet::pipeline::{OptimizeRequest, PlanRequest};
use rivet::Cell;

/// The default task on a few holes of each side of the panel, M = 4 at one ω.
fn small_task(ids: &[&str]) -> Task {
    let mut task = default_task();
    task.scene.holes.retain(|h| ids.contains(&h.id.as_str()));
    assert_eq!(task.scene.holes.len(), ids.len());
    task.optimize.configs_per_hole = 4;
    task.omegas = Some(vec![70.0]);
    task
}

const RIGHT: [&str; 3] = ["R-T01", "R-T04", "R-M02"];
const LEFT: [&str; 3] = ["L-T01", "L-T04", "L-M02"];

fn ids() -> Vec<&'static str> {
    RIGHT.iter().chain(LEFT.iter()).copied().collect()
}

fn indices(task: &Task, ids: &[&str]) -> Vec<usize> {
    let mut out: Vec<usize> = ids.iter().map(|id| task.scene.holes.iter().position(|h| h.id == *id).unwrap()).collect();
    out.sort_unstable();
    out
}

fn shifted(dy: f64) -> Pose {
    Pose::new(nalgebra::Matrix3::identity(), Vector3::new(0.0, dy, 0.0))
}

fn with_stations(mut task: Task, stations: &[(&str, Pose, &[&str])]) -> Task {
    task.cell.stations = stations.iter().map(|(name, base, ids)| Station { name: name.to_string(), world_from_base: *base, holes: indices(&task, ids) }).collect();
    task
}

fn optimize(cell: &Cell) -> rivet::Library {
    let request = OptimizeRequest::of_task(&cell.task);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    pool.install(|| cell.optimize(&request, None, &|_, _| {}, &AtomicBool::new(false))).unwrap()
}

#[test]
fn one_station_at_the_scenes_base_gives_the_library_and_plan_of_none() {
    let task = small_task(&ids());
    let plain = Cell::new(task.clone()).unwrap();
    let base = task.scene.world_from_base;
    let placed = Cell::new(with_stations(task, &[("all", base, &ids())])).unwrap();
    let (mut a, mut b) = (optimize(&plain), optimize(&placed));
    for h in a.holes.iter_mut().chain(b.holes.iter_mut()) {
        h.seconds = 0.0;
    }
    assert!(a.holes == b.holes, "the same configurations, bit for bit");
    assert_ne!(a.settings.fingerprint, b.settings.fingerprint, "a library records its stations");
    let mut request = PlanRequest::of_task(&plain.task);
    request.start = plain.task.plan.hub.clone();
    let p = plain.plan(&a, &request, None, None).unwrap();
    let q = placed.plan(&b, &request, None, None).unwrap();
    assert!(p.valid() && q.valid());
    assert_eq!(p.order, q.order);
    assert_eq!(p.selected, q.selected);
    assert_eq!(p.path, q.path);
    assert_eq!(q.stations.len(), 1);
    assert_eq!((q.stations[0].first_segment, q.stations[0].segments), (0, q.segments.len()));
}

/// Every After configuration and every motion of the plan against a cell built apart, from a
/// task whose scene has the robot's base at the station (no stations in it); motions are
/// checked at 0.01 rad steps.
#[test]
fn moved_stations_work_their_holes_from_their_own_base() {
    let right = shifted(-0.12);
    let left = shifted(0.12);
    let task = with_stations(small_task(&ids()), &[("right", right, &RIGHT), ("left", left, &LEFT)]);
    let cell = Cell::new(task.clone()).unwrap();
    let library = optimize(&cell);
    let apart = |base: Pose| {
        let mut t = small_task(&ids());
        t.scene.world_from_base = base;
        let world = CollisionWorld::new(&t.robot, &t.scene, &t.collision).unwrap();
        (t, world)
    };
    let rivet_tail = task.collision.rivet_tail;
    let mut checked = 0;
    for (name, base, holes) in [("right", right, RIGHT), ("left", left, LEFT)] {
        let (t, world) = apart(base);
        for id in holes {
            let hole = t.scene.holes.iter().find(|h| h.id == id).unwrap();
            let result = library.hole(id).unwrap();
            for a in &result.solutions[0].after {
                let (position, angle) = hole_error(&t.robot, &base, &hole.contact(rivet_tail), &a.q);
                assert!(position < 1e-4 && angle < 0.1f64.to_radians(), "{name} {id}: pose error {position} m, {angle} rad");
                assert!(world.is_valid(&t.robot, &a.q), "{name} {id}: in collision from the station's base");
                // From the scene's base the same joints put the bar elsewhere: the base was used.
                let (off, _) = hole_error(&t.robot, &task.scene.world_from_base, &hole.contact(rivet_tail), &a.q);
                assert!(off > 0.1, "{name} {id}: {off} m from the hole at the scene's base");
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 6 * 4, "every hole has its four configurations");

    let mut request = PlanRequest::of_task(&task);
    request.order = rivet::task::Order::Tsp;
    let plan = cell.plan(&library, &request, None, None).unwrap();
    assert!(plan.valid(), "{:?}", plan.segments.iter().filter(|s| !s.valid).map(|s| (&s.from, &s.to)).collect::<Vec<_>>());
    let hub = task.plan.hub.clone().expect("the embedded Panda's ready state");
    assert_eq!(plan.start.as_ref(), Some(&hub), "the hub state is the start without one");
    assert_eq!(plan.stations.iter().map(|s| s.station.as_str()).collect::<Vec<_>>(), ["right", "left"]);
    for (k, (visit, (base, holes))) in plan.stations.iter().zip([(right, RIGHT), (left, LEFT)]).enumerate() {
        // Its own holes, each visited or left out with a reason.
        assert!(visit.order.len() >= 2, "station {k}: {:?}, left out {:?}", visit.order, plan.skipped);
        for id in holes {
            let visited = visit.order.iter().filter(|h| *h == id).count();
            let left_out = plan.skipped.iter().any(|s| s.hole == id);
            assert!(visited + usize::from(left_out) == 1, "station {k}, {id}: visited {visited} times, left out {left_out}");
        }
        assert!(visit.order.iter().all(|h| holes.contains(&h.as_str())), "station {k}: {:?}", visit.order);
        let (t, world) = apart(base);
        let segments = &plan.segments[visit.first_segment..visit.first_segment + visit.segments];
        assert_eq!(segments.first().unwrap().retreat.first().or(segments[0].motion.first()), Some(&hub), "station {k} starts at the hub");
        motions_free(segments, &t, &world).unwrap_or_else(|e| panic!("station {k}: {e}"));
        // Each selected configuration of the station reaches its hole from the station's base.
        for id in &visit.order {
            let sel = plan.selected.iter().find(|s| &s.hole == id).unwrap();
            let tip = forward_kinematics_from(&t.robot, &sel.q, &base).tip_position();
            let hole = t.scene.holes.iter().find(|h| &h.id == id).unwrap();
            assert!((tip - hole.contact(rivet_tail).position).norm() < 1e-4, "station {k}, {id}");
        }
    }
    // Replanned from the first hole: the rest of its station, then the other station.
    let at = plan.order[0].clone();
    let rest: Vec<String> = plan.order[1..].iter().rev().cloned().collect();
    let replanned = cell.replan(&plan, &library, &at, &rest, None).unwrap();
    assert!(replanned.valid());
    let first: Vec<&str> = rest.iter().filter(|id| id.starts_with(&at[..2])).map(String::as_str).collect();
    assert_eq!(replanned.stations[0].station, plan.stations[0].station);
    assert_eq!(replanned.stations[0].order, first, "the rest of `at`'s station first, in the asked order");
    assert_eq!(replanned.stations.len(), 2);
    assert_eq!(replanned.segments[0].from, at);
    assert_eq!(replanned.segments[0].retreat[0], plan.selected[0].q, "out of the contact at `at`");
    for (visit, base) in replanned.stations.iter().zip([right, left]) {
        let (t, world) = apart(base);
        motions_free(&replanned.segments[visit.first_segment..visit.first_segment + visit.segments], &t, &world).unwrap();
    }
    cell.time_plan(&replanned).unwrap();

    // Timed: one trajectory through both stations, each certified in its own cell.
    let (trajectory, timing) = cell.time_plan(&plan).unwrap();
    assert_eq!(timing.holes.iter().map(|h| h.hole.clone()).collect::<Vec<_>>(), plan.order);
    assert!(timing.check.worst() <= 1.0 + 1e-9, "{}", timing.check.worst());
    assert!(trajectory.steps.len() > 6);
}

/// Every step of the segments' retreats, motions and approaches, at 0.01 rad, within the limits
/// and free in `world`.
fn motions_free(segments: &[rivet::pipeline::PlanSegment], t: &Task, world: &CollisionWorld) -> Result<(), String> {
    for s in segments {
        let waypoints: Vec<&Vec<f64>> = s.retreat.iter().chain(&s.motion).chain(&s.approach).collect();
        for w in waypoints.windows(2) {
            let steps = (rivet::ik::distance(w[0], w[1]) / 0.01).ceil().max(1.0) as usize;
            for i in 0..=steps {
                let f = i as f64 / steps as f64;
                let q: Vec<f64> = w[0].iter().zip(w[1]).map(|(a, b)| a + f * (b - a)).collect();
                if !t.robot.within_limits(&q) || !world.is_valid(&t.robot, &q) {
                    return Err(format!("{} → {}: outside the limits or in collision at {f} of a step", s.from, s.to));
                }
            }
        }
    }
    Ok(())
}

#[test]
fn a_task_with_stations_and_no_start_or_hub_is_refused_by_name() {
    let mut task = with_stations(small_task(&ids()), &[("right", shifted(-0.12), &RIGHT), ("left", shifted(0.12), &LEFT)]);
    task.plan.hub = None;
    let cell = Cell::new(task).unwrap();
    let library = optimize(&cell);
    let e = cell.plan(&library, &PlanRequest::of_task(&cell.task), None, None).unwrap_err().to_string();
    assert!(e.contains("start") && e.contains("stations"), "{e}");
}

fn parse(stations: &str) -> Result<Task, String> {
    let text = format!("tip = \"bar_tip\"\nscene = \"scenes/panel64.json\"\n[collision]\nignore_pairs = [[\"panda_link1\", \"floor\"]]\n{stations}");
    parse_task(&text, "stations.toml", Path::new(env!("CARGO_MANIFEST_DIR"))).map_err(|e| e.to_string())
}

fn all_ids(prefix: &str) -> String {
    let task = default_task();
    let ids: Vec<String> = task.scene.holes.iter().filter(|h| h.id.starts_with(prefix)).map(|h| format!("\"{}\"", h.id)).collect();
    ids.join(", ")
}

#[test]
fn stations_are_read_from_the_task_file() {
    let text = format!(
        "[[cell.station]]\nname = \"right\"\nbase = {{ position = [0.0, -0.1, 0.0] }}\nholes = [{}]\n[[cell.station]]\nbase = {{ position = [0.0, 0.1, 0.0], rpy = [0.0, 0.0, 0.05] }}\nholes = [{}]\n",
        all_ids("R-"),
        all_ids("L-")
    );
    let task = parse(&text).unwrap();
    assert_eq!(task.cell.stations.len(), 2);
    assert_eq!(task.cell.stations[1].name, "station 2");
    assert_eq!(task.cell.stations[0].world_from_base.translation, Vector3::new(0.0, -0.1, 0.0));
    let r = task.cell.stations[1].world_from_base.rotation;
    assert!((r[(1, 0)] - 0.05f64.sin()).abs() < 1e-15, "{r}");
    let of = task.station_of_holes();
    for (i, h) in task.scene.holes.iter().enumerate() {
        assert_eq!(of[i], usize::from(h.id.starts_with("L-")), "{}", h.id);
    }
}

#[test]
fn bad_stations_are_refused_naming_the_field() {
    let cases = [
        ("[[cell.station]]\nbase = { position = [0.0, 0.0, 0.0] }\nholes = [\"R-T01\", \"X-99\"]\n", "cell.station[0].holes[1]", "X-99"),
        (&*format!("[[cell.station]]\nbase = {{}}\nholes = [{}]\n[[cell.station]]\nbase = {{}}\nholes = [\"R-T01\", {}]\n", all_ids("R-"), all_ids("L-")), "cell.station[1].holes[0]", "cell.station[0]"),
        (&*format!("[[cell.station]]\nbase = {{}}\nholes = [{}]\n", all_ids("R-")), "cell.station", "L-"),
        (&*format!("[[cell.station]]\nholes = [{}]\n", all_ids("")), "cell.station[0].base", "missing"),
        (&*format!("[[cell.station]]\nbase = {{ position = [0.0, 0.0, 0.0] }}\nholes = [{}]\n[[cell.station]]\nbase = {{ position = [5.0, 0.0, 0.0] }}\nholes = [{}]\n", all_ids("R-"), all_ids("L-")), "holes: hole L-", "station 2"),
        ("[[cell.station]]\nbase = { position = [0.0, 0.0, 0.0] }\nholes = []\n", "cell.station[0].holes", "at least one"),
    ];
    for (stations, field, word) in cases {
        let e = parse(stations).unwrap_err();
        assert!(e.starts_with("stations.toml: ") && e.contains(field) && e.contains(word), "expected `{field}` and `{word}` in: {e}");
    }
}

use crate::common;

#[test]
fn optimize_plan_and_check_a_task_with_stations_from_the_command_line() {
    let holes = common::scratch("stations_holes.csv", &common::panel_holes_csv(&["R-T01", "R-T04", "L-T01", "L-T04"]));
    let task = common::scratch(
        "stations.toml",
        &format!(
            "tip = \"bar_tip\"\nholes = \"{}\"\n[optimize]\nconfigs_per_hole = 4\n[vibration]\nomegas = [70.0]\n[collision]\nignore_pairs = [[\"panda_link1\", \"floor\"]]\n\
             [[cell.station]]\nname = \"right\"\nbase = {{ position = [0.0, -0.12, 0.0] }}\nholes = [\"R-T01\", \"R-T04\"]\n\
             [[cell.station]]\nname = \"left\"\nbase = {{ position = [0.0, 0.12, 0.0] }}\nholes = [\"L-T01\", \"L-T04\"]\n",
            holes.display()
        ),
    );
    let dir = task.parent().unwrap();
    let (library, plan) = (dir.join("stations_library.json"), dir.join("stations_plan.json"));
    let t = task.to_str().unwrap();
    let out = common::rivet(&["optimize", "--task", t, "--out", library.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = common::rivet(&["plan", "--task", t, "--library", library.to_str().unwrap(), "--out", plan.to_str().unwrap(), "--timed"]);
    assert!(out.status.success(), "{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    let stations: Vec<&str> = doc["stations"].as_array().unwrap().iter().map(|s| s["station"].as_str().unwrap()).collect();
    assert_eq!(stations, ["right", "left"]);
    assert!(doc["timing"]["total_s"].as_f64().unwrap() > 0.0);
    // The right station's chosen configurations, checked from its base and from nowhere.
    let right: Vec<&serde_json::Value> = doc["selected"].as_array().unwrap().iter().filter(|s| s["hole"].as_str().unwrap().starts_with("R-")).map(|s| &s["q"]).collect();
    let configs = common::scratch("stations_configs.json", &serde_json::to_string(&right).unwrap());
    let out = common::rivet(&["check", "--task", t, "--configs", configs.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("--station") && e.contains("right, left"), "{e}");
    let out = common::rivet(&["check", "--task", t, "--configs", configs.to_str().unwrap(), "--station", "right"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
    let out = common::rivet(&["check", "--task", t, "--configs", configs.to_str().unwrap(), "--station", "middle"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("no station named `middle`"));
    let out = common::rivet(&["check", "--task", t, "--holes", "--starts", "40"]);
    assert!(out.status.success(), "every hole reached from its station: {}", String::from_utf8_lossy(&out.stdout));
    // The study is made from one base.
    let out = common::rivet(&["run", "--task", t, "--out", dir.join("stations_run").to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cell.station"), "{}", String::from_utf8_lossy(&out.stderr));
}

/// The fuselage generator's section: every hole on the inner face of a skin facet with that
/// facet's inward normal, clear of every frame and stringer by more than the bar's radius, each
/// station's holes in its own frame bay; and every hole reached from its station.
#[test]
fn the_fuselage_generator_writes_a_section_whose_holes_lie_on_the_skin_and_are_reached() {
    let dir = std::env::temp_dir().join(format!("rivet-tests-{}", std::process::id())).join("fuselage");
    let out = std::process::Command::new("python3").args(["scenes/fuselage.py", "330", dir.to_str().unwrap()]).output().expect("python3");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let task = rivet::task::load_task_file(&dir.join("task.toml")).unwrap();
    assert_eq!(task.scene.holes.len(), 330);
    assert_eq!(task.cell.stations.len(), 3, "160 holes per frame bay");
    let boxes: Vec<(&str, &Pose, [f64; 3])> = task
        .scene
        .obstacles
        .iter()
        .filter_map(|o| match o.shape {
            rivet::task::ObstacleShape::Box { size } => Some((o.name.as_str(), &o.world_from_obstacle, size)),
            _ => None,
        })
        .collect();
    assert_eq!(boxes.len(), task.scene.obstacles.len());
    let local = |pose: &Pose, p: Vector3<f64>| pose.rotation.transpose() * (p - pose.translation);
    for (i, h) in task.scene.holes.iter().enumerate() {
        // On a facet's inner face (local −x), inside its outline, the normal along −x.
        let on: Vec<&str> = boxes
            .iter()
            .filter(|(name, pose, size)| {
                let p = local(pose, h.position);
                name.starts_with("skin") && (p.x + size[0] / 2.0).abs() < 1e-7 && p.y.abs() <= size[1] / 2.0 && p.z.abs() <= size[2] / 2.0
            })
            .map(|(name, pose, _)| {
                let n = pose.rotation.transpose() * h.normal;
                assert!((n - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-9, "{}: normal {n} in {name}'s frame", h.id);
                *name
            })
            .collect();
        assert_eq!(on.len(), 1, "{} lies on {on:?}", h.id);
        // The bar (radius 0.02 m) fits: every other box is farther than that from the hole.
        for (name, pose, size) in boxes.iter().filter(|(name, ..)| !name.starts_with("skin")) {
            let p = local(pose, h.position);
            let outside = Vector3::new((p.x.abs() - size[0] / 2.0).max(0.0), (p.y.abs() - size[1] / 2.0).max(0.0), (p.z.abs() - size[2] / 2.0).max(0.0));
            assert!(outside.norm() > 0.025, "{} is {:.4} m from {name}", h.id, outside.norm());
        }
        // Worked from the middle of its own frame bay.
        let base = task.base_of_hole(i).translation;
        assert!((h.position.y - base.y).abs() < 0.25 && base.x == 0.0, "{}: y {} from a base at {}", h.id, h.position.y, base.y);
    }
    let out = common::rivet(&["check", "--task", dir.join("task.toml").to_str().unwrap(), "--holes", "--starts", "100"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && text.contains("330 of 330 holes reached"), "{}", text.lines().last().unwrap_or(""));
}
