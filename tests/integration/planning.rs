//! Selection against brute force and a Dijkstra twin, the TSP against brute force, RRT-Connect
//! and shortcutting on the panel, and `rivet plan` / `rivet replan` end to end.

use crate::common;

use std::collections::BinaryHeap;

use common::{panel_holes_csv, random_configurations, rivet, scratch};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rivet::collision::CollisionWorld;
use rivet::plan::{path_length, plan_segment, shortcut, PlannerSettings, SegmentOutcome};
use rivet::sequence::{open_tour, select, tour_length, EdgeCost};
use rivet::task::default_task;
use serde_json::Value;

type Layers = Vec<Vec<(Vec<f64>, f64)>>;

fn random_layers(rng: &mut ChaCha8Rng, layers: usize, width: usize) -> Layers {
    (0..layers).map(|_| (0..width).map(|_| ((0..3).map(|_| rng.random_range(-1.0..1.0)).collect(), rng.random_range(0.0..3.0))).collect()).collect()
}

fn path_cost(layers: &Layers, start: Option<&[f64]>, pick: &[usize], cost: EdgeCost) -> f64 {
    let mut total = start.map_or(0.0, |s| cost.weight(s, 0.0, &layers[0][pick[0]].0, layers[0][pick[0]].1));
    for l in 1..layers.len() {
        let (a, b) = (&layers[l - 1][pick[l - 1]], &layers[l][pick[l]]);
        total += cost.weight(&a.0, a.1, &b.0, b.1);
    }
    total
}

#[test]
fn selection_equals_brute_force_on_small_graphs() {
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    for case in 0..30 {
        let layers = random_layers(&mut rng, 4, 4);
        let start: Vec<f64> = vec![0.2, -0.1, 0.3];
        let cost = if case % 2 == 0 { EdgeCost::Paper { lambda: 10.0 } } else { EdgeCost::Authors { lambda: 2.0 } };
        let with_start = case % 3 == 0;
        let s = select(&layers, with_start.then_some(&start[..]), cost);
        let mut best = f64::INFINITY;
        for code in 0..4usize.pow(4) {
            let pick: Vec<usize> = (0..4).map(|l| (code / 4usize.pow(l as u32)) % 4).collect();
            best = best.min(path_cost(&layers, with_start.then_some(&start[..]), &pick, cost));
        }
        assert!((s.cost - best).abs() < 1e-12, "case {case}: {} vs {best}", s.cost);
        assert!((path_cost(&layers, with_start.then_some(&start[..]), &s.indices, cost) - s.cost).abs() < 1e-12);
    }
}

/// Dijkstra on the explicit layered graph (nodes numbered layer by layer, a source before
/// layer 0 and a sink after the last), sharing nothing with the dynamic programme.
fn dijkstra(layers: &Layers, cost: EdgeCost) -> f64 {
    #[derive(PartialEq)]
    struct Item(f64, usize);
    impl Eq for Item {}
    impl PartialOrd for Item {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Item {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            o.0.total_cmp(&self.0)
        }
    }
    let offsets: Vec<usize> = layers.iter().scan(1, |acc, l| {
        let o = *acc;
        *acc += l.len();
        Some(o)
    }).collect();
    let sink = offsets.last().unwrap() + layers.last().unwrap().len();
    let mut dist = vec![f64::INFINITY; sink + 1];
    dist[0] = 0.0;
    let mut heap = BinaryHeap::from([Item(0.0, 0)]);
    while let Some(Item(d, u)) = heap.pop() {
        if d > dist[u] {
            continue;
        }
        if u == sink {
            return d;
        }
        let edges: Vec<(usize, f64)> = if u == 0 {
            (0..layers[0].len()).map(|j| (offsets[0] + j, 0.0)).collect()
        } else {
            let l = offsets.iter().rposition(|&o| o <= u).unwrap();
            let (q, dq) = &layers[l][u - offsets[l]];
            if l + 1 == layers.len() {
                vec![(sink, 0.0)]
            } else {
                layers[l + 1].iter().enumerate().map(|(j, (r, dr))| (offsets[l + 1] + j, cost.weight(q, *dq, r, *dr))).collect()
            }
        };
        for (v, w) in edges {
            if d + w < dist[v] {
                dist[v] = d + w;
                heap.push(Item(d + w, v));
            }
        }
    }
    f64::INFINITY
}

#[test]
fn selection_equals_dijkstra_on_medium_graphs() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for _ in 0..5 {
        let layers = random_layers(&mut rng, 12, 30);
        let cost = EdgeCost::Paper { lambda: 10.0 };
        let s = select(&layers, None, cost);
        let d = dijkstra(&layers, cost);
        assert!((s.cost - d).abs() <= 1e-9 * d.max(1.0), "{} vs {d}", s.cost);
    }
}

fn brute_force_open(points: &[Vector3<f64>], first: Option<usize>) -> f64 {
    fn permute(rest: &mut Vec<usize>, k: usize, points: &[Vector3<f64>], best: &mut f64) {
        if k == rest.len() {
            *best = best.min(tour_length(points, rest));
            return;
        }
        for i in k..rest.len() {
            rest.swap(k, i);
            permute(rest, k + 1, points, best);
            rest.swap(k, i);
        }
    }
    let mut best = f64::INFINITY;
    match first {
        None => permute(&mut (0..points.len()).collect(), 0, points, &mut best),
        Some(f) => {
            let mut order: Vec<usize> = std::iter::once(f).chain((0..points.len()).filter(|&i| i != f)).collect();
            permute(&mut order, 1, points, &mut best);
        }
    }
    best
}

#[test]
fn tsp_equals_brute_force_on_up_to_nine_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(43);
    for n in 3..=9 {
        for case in 0..4 {
            let points: Vec<Vector3<f64>> = (0..n).map(|_| Vector3::new(rng.random(), rng.random(), rng.random())).collect();
            let first = (case % 2 == 1).then_some(case % n);
            let order = open_tour(&points, first, 50, 1);
            let mut sorted = order.clone();
            sorted.sort();
            assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "a permutation");
            if let Some(f) = first {
                assert_eq!(order[0], f);
            }
            let best = brute_force_open(&points, first);
            assert!((tour_length(&points, &order) - best).abs() <= 1e-9, "n = {n}: {} vs optimum {best}", tour_length(&points, &order));
        }
    }
}

#[test]
fn rrt_connect_and_shortcut_give_valid_paths_on_the_panel() {
    let task = default_task();
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
    let robot = &task.robot;
    let valid: Vec<Vec<f64>> = random_configurations(robot, 200, 44).into_iter().filter(|q| world.is_valid(robot, q)).take(8).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(45);
    let settings = PlannerSettings::default();
    for pair in valid.chunks_exact(2) {
        match plan_segment(robot, &world, &pair[0], &pair[1], &settings, &mut rng) {
            SegmentOutcome::Solved { path, .. } => {
                assert_eq!(path.first().unwrap(), &pair[0]);
                assert_eq!(path.last().unwrap(), &pair[1]);
                for w in path.windows(2) {
                    assert!(world.motion_valid(robot, &w[0], &w[1]), "every edge valid at the checker's resolution");
                }
                // Shortcutting again never lengthens it or makes it invalid.
                let again = shortcut(robot, &world, path.clone(), 50, &mut rng);
                assert!(path_length(&again) <= path_length(&path) + 1e-12);
                for w in again.windows(2) {
                    assert!(world.motion_valid(robot, &w[0], &w[1]));
                }
            }
            SegmentOutcome::Failed { failure, .. } => panic!("no path between free configurations: {failure}"),
        }
    }
    // A start in collision is refused, not planned.
    let bad = vec![0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0];
    assert!(matches!(plan_segment(robot, &world, &bad, &valid[0], &settings, &mut rng), SegmentOutcome::Failed { .. }));
}

#[test]
fn plan_and_replan_end_to_end() {
    let csv = scratch("plan-holes.csv", &panel_holes_csv(&["R-T05", "R-T06", "R-T07", "R-M04"]));
    let task = scratch("plan-task.toml", &format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 6\n", csv.display()));
    let library = scratch("plan-lib.json", "");
    assert!(rivet(&["optimize", "--task", task.to_str().unwrap(), "--out", library.to_str().unwrap()]).status.success());
    let plan = scratch("plan.json", "");
    let start = "0,-0.785398,0,-2.356194,0,1.570796,0.785398";
    let out = rivet(&["plan", "--task", task.to_str().unwrap(), "--library", library.to_str().unwrap(), "--start", start, "--compare", "--out", plan.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("Fig. 6"));
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    assert_eq!(doc["selector"], "robotsp");
    assert_eq!(doc["order"].as_array().unwrap().len(), 4);
    assert_eq!(doc["segments"].as_array().unwrap().len(), 5, "start → 4 holes → back to the start ([plan] return)");
    assert_eq!(doc["segments"][4]["to"], "end");
    let path = doc["path"].as_array().unwrap();
    let start_q: Vec<f64> = start.split(',').map(|s| s.parse::<f64>().unwrap()).collect();
    let first: Vec<f64> = path[0].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let last: Vec<f64> = path.last().unwrap().as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(first, start_q);
    assert_eq!(last, start_q, "the tour returns to its start");
    assert_eq!(doc["start"], serde_json::json!(start_q));
    assert_eq!(doc["finish"], serde_json::json!(start_q));
    // Which waypoint is which hole: the contact configurations, in order.
    let labels: Vec<&str> = doc["path_holes"].as_array().unwrap().iter().filter_map(|v| v.as_str()).collect();
    assert_eq!(serde_json::json!(labels), doc["order"]);
    assert_eq!(doc["path_holes"].as_array().unwrap().len(), path.len());
    let m = &doc["metrics"];
    assert_eq!(m["valid"], true);
    for k in ["trajectory_length", "mean_displacement", "selection_s", "planning_s", "shortcut_s", "selection_length"] {
        assert!(m[k].is_number(), "{k}");
    }
    // The trajectory length is the length of the path it reports.
    let q: Vec<Vec<f64>> = path.iter().map(|w| w.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()).collect();
    assert!((path_length(&q) - m["trajectory_length"].as_f64().unwrap()).abs() < 1e-9);
    // The selected configurations are the library's.
    let lib: Value = serde_json::from_str(&std::fs::read_to_string(&library).unwrap()).unwrap();
    for s in doc["selected"].as_array().unwrap() {
        let h = lib["holes"].as_array().unwrap().iter().find(|h| h["id"] == s["hole"]).unwrap();
        assert_eq!(h["solutions"]["70"]["after"][s["index"].as_u64().unwrap() as usize]["q"], s["q"]);
    }
    // A sub-library of the first 2 After entries per hole.
    let small = scratch("plan-small.json", "");
    let out = rivet(&["plan", "--task", task.to_str().unwrap(), "--library", library.to_str().unwrap(), "--configs-per-hole", "2", "--out", small.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let sub: Value = serde_json::from_str(&std::fs::read_to_string(&small).unwrap()).unwrap();
    assert!(sub["selected"].as_array().unwrap().iter().all(|s| s["index"].as_u64().unwrap() < 2));

    let replanned = scratch("replan.json", "");
    let out = rivet(&["replan", "--task", task.to_str().unwrap(), "--plan", plan.to_str().unwrap(), "--library", library.to_str().unwrap(), "--at", "R-T06", "--order", "R-M04,R-T07", "--out", replanned.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let re: Value = serde_json::from_str(&std::fs::read_to_string(&replanned).unwrap()).unwrap();
    assert_eq!(re["order"], serde_json::json!(["R-M04", "R-T07"]));
    // The replan takes the plan's settings, not the task's of today.
    for key in ["seed", "edge_cost", "lambda", "selector", "standoff"] {
        assert_eq!(re[key], doc[key], "{key}");
    }
    // Every visit: the approach ends at the chosen contact configuration, from a standoff on
    // the hole's axis, and the next segment's retreat is the same line back out.
    let t = rivet::task::load_task_file(&task).unwrap();
    let segments = doc["segments"].as_array().unwrap();
    let as_q = |v: &Value| v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect::<Vec<f64>>();
    for (k, s) in segments.iter().enumerate().filter(|(_, s)| s["to"] != "end") {
        let approach: Vec<Vec<f64>> = s["approach"].as_array().unwrap().iter().map(as_q).collect();
        let selected = &doc["selected"][k];
        assert_eq!(s["to"], selected["hole"]);
        assert_eq!(approach.last().unwrap(), &as_q(&selected["q"]), "the approach ends in contact");
        let hole = t.scene.holes.iter().find(|h| h.id == s["to"].as_str().unwrap()).unwrap();
        let tip = |q: &[f64]| rivet::kinematics::forward_kinematics_from(&t.robot, q, &t.scene.world_from_base).tip_position();
        let standoff = hole.position + hole.normal * (t.collision.rivet_tail + t.cell.standoff);
        assert!((tip(&approach[0]) - standoff).norm() < 2e-4, "the approach starts at the standoff");
        for q in &approach {
            let off_axis = (tip(q) - hole.position).cross(&hole.normal).norm();
            assert!(off_axis < 2e-4, "on the hole's axis ({off_axis} m off)");
        }
        if let Some(next) = segments.get(k + 1) {
            let retreat: Vec<Vec<f64>> = next["retreat"].as_array().unwrap().iter().map(as_q).collect();
            assert_eq!(retreat, approach.iter().rev().cloned().collect::<Vec<_>>(), "the same line back out");
        }
    }
    assert!(re["replan"]["replan_s"].is_number());
    let at = doc["selected"].as_array().unwrap().iter().find(|s| s["hole"] == "R-T06").unwrap();
    assert_eq!(re["path"][0], at["q"], "replanning starts where the robot is");
    assert_eq!(re["path"].as_array().unwrap().last().unwrap(), &serde_json::json!(start_q), "and ends where the plan ends");

    // Bad input.
    let refused = |args: &[&str], code: i32, needle: &str| {
        let o = rivet(args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {stderr}");
        assert!(stderr.contains(needle) && !stderr.contains("panicked"), "{args:?}: {stderr}");
    };
    let t = task.to_str().unwrap();
    let l = library.to_str().unwrap();
    let o = scratch("never-plan.json", "");
    let o = o.to_str().unwrap();
    refused(&["plan", "--task", t, "--library", l, "--order", "R-T05,nope", "--out", o], 2, "nope");
    refused(&["plan", "--task", t, "--library", l, "--start", "0,0,0,-1.5,0,1.5,0", "--out", o], 2, "--start");
    let p = plan.to_str().unwrap();
    refused(&["replan", "--task", t, "--plan", p, "--library", l, "--at", "R-T06", "--order", "R-M04,R-T07,R-T05", "--out", o], 2, "visited before");
    refused(&["replan", "--task", t, "--plan", p, "--library", l, "--at", "R-T06", "--order", "R-M04,R-M04", "--out", o], 2, "twice");

}

#[test]
fn a_library_from_another_task_is_refused() {
    let lib = scratch("foreign-lib.json", r#"{"holes": [{"id": "X-99", "group": "", "cluster": "", "status": "ok", "solutions": {}, "dropped": {}}]}"#);
    let o = rivet(&["plan", "--library", lib.to_str().unwrap(), "--out", scratch("foreign-plan.json", "").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("X-99") && stderr.contains("another task"), "{stderr}");
}

/// Valid configurations at `count` holes of the default panel, one per hole.
fn hole_configurations(task: &rivet::task::Task, world: &CollisionWorld, ids: &[&str]) -> Vec<Vec<f64>> {
    use rivet::ik::{project_to_hole, ProjectSettings};
    let robot = &task.robot;
    ids.iter()
        .map(|id| {
            let hole = task.scene.holes.iter().find(|h| h.id == *id).unwrap().contact(task.collision.rivet_tail);
            random_configurations(robot, 400, 7)
                .into_iter()
                .filter_map(|q0| project_to_hole(robot, &task.scene.world_from_base, &hole, &q0, &ProjectSettings::default()))
                .find(|q| world.is_valid(robot, q))
                .unwrap_or_else(|| panic!("no valid configuration found at {id}"))
        })
        .collect()
}

#[test]
fn the_retreat_backs_the_tool_out_along_its_axis() {
    use rivet::kinematics::forward_kinematics_from;
    use rivet::plan::{retreat, RetreatSettings};
    let task = default_task();
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
    let robot = &task.robot;
    let settings = RetreatSettings::default();
    for q in hole_configurations(&task, &world, &["R-M03", "L-B05", "R-T08"]) {
        let start = forward_kinematics_from(robot, &q, &task.scene.world_from_base);
        let out = retreat(robot, &world, &q, &settings);
        assert!(!out.is_empty(), "a bar in a hole of the panel can back out");
        let mut last = q.clone();
        for (k, p) in out.iter().enumerate() {
            assert!(world.is_valid(robot, p) && world.motion_valid(robot, &last, p), "step {k}: valid and reached by a valid motion");
            let kin = forward_kinematics_from(robot, p, &task.scene.world_from_base);
            let back = start.tip_position() - start.tool_axis() * (settings.step * (k + 1) as f64);
            assert!((kin.tip_position() - back).norm() < 1e-4, "step {k}: on the tool axis, {} m back", settings.step * (k + 1) as f64);
            assert!(kin.tool_axis().dot(&start.tool_axis()) > (0.1f64).to_radians().cos(), "step {k}: the axis held");
            last = p.clone();
        }
    }
}

/// A hole of a library at ω = 70 with the After list `after` (configuration, d).
fn hole_result(id: &str, after: &[(&[f64], f64)]) -> rivet::ik::HoleResult {
    use rivet::ik::{After, HoleResult, HoleStatus, OmegaSolutions};
    let after = after
        .iter()
        .map(|(q, d)| After { q: q.to_vec(), d: *d, before_index: None, origin: None, position_error: 0.0, axis_error: 0.0, clearance: 0.0, sensitivity: None, worst_omega: None, resonance_margin: None })
        .collect();
    HoleResult {
        id: id.to_string(),
        group: String::new(),
        cluster: String::new(),
        status: HoleStatus::Ok,
        reason: String::new(),
        solutions: vec![OmegaSolutions { omega: 70.0, before: Vec::new(), after }],
        dropped: Default::default(),
        evaluations: 0,
        seconds: 0.0,
    }
}

/// The baseline's tour of `holes` at ω = 70, no start or finish, seed 3, no cache.
fn baseline_request<'a>(holes: Vec<&'a rivet::ik::HoleResult>, standoff: f64) -> rivet::plan::TourRequest<'a> {
    rivet::plan::TourRequest {
        holes,
        omega_key: "70".into(),
        selector: rivet::plan::Selector::MinDisplacement,
        start: None,
        start_hole: None,
        finish: None,
        standoff,
        planner: PlannerSettings::default(),
        seed: 3,
        cache: None,
        stop: None,
    }
}

#[test]
fn segments_between_groups_are_planned_and_the_cache_returns_the_same_tour() {
    use rivet::ik::HoleResult;
    use rivet::plan::{plan_tour, SegmentCache, TourRequest};
    let task = default_task();
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).unwrap();
    let ids = ["R-B02", "R-M02", "R-T02", "L-M02"];
    let holes: Vec<HoleResult> = ids.iter().zip(hole_configurations(&task, &world, &ids)).map(|(id, q)| hole_result(id, &[(&q, 1e-3)])).collect();
    let cache = SegmentCache::default();
    let request = |cache| TourRequest { cache, ..baseline_request(holes.iter().collect(), task.cell.standoff) };
    let fresh = plan_tour(&task.robot, &world, &request(None));
    assert!(!fresh.partial() && fresh.valid, "bottom → middle → top → the other wing: every segment solved and valid");
    let first = plan_tour(&task.robot, &world, &request(Some(&cache)));
    let again = plan_tour(&task.robot, &world, &request(Some(&cache)));
    assert!(first.segments.iter().all(|s| !s.reused) && again.segments.iter().all(|s| s.reused));
    assert_eq!(fresh.path, first.path, "the cache changes nothing planned");
    assert_eq!(first.path, again.path);
    // Failures are never cached: with one iteration some segments fail, and are planned again.
    let starved = |cache| TourRequest { planner: PlannerSettings { iterations: 1, ..PlannerSettings::default() }, ..request(cache) };
    let cache = SegmentCache::default();
    let first = plan_tour(&task.robot, &world, &starved(Some(&cache)));
    let again = plan_tour(&task.robot, &world, &starved(Some(&cache)));
    assert!(first.partial(), "one iteration is not enough for every segment");
    for (a, b) in first.segments.iter().zip(&again.segments) {
        assert_eq!(b.reused, a.failure.is_none(), "{} → {}: reused only when it was solved", a.from, a.to);
    }
    // A cache filled under other settings gives nothing to these.
    let other = plan_tour(&task.robot, &world, &request(Some(&cache)));
    assert!(other.segments.iter().all(|s| !s.reused));
}

#[test]
fn a_failed_segment_keeps_the_rest_of_the_plan_and_exits_3() {
    let csv = scratch("partial-holes.csv", &panel_holes_csv(&["R-B02", "R-M02", "L-M02", "L-T02", "R-T02", "R-T03"]));
    // One RRT-Connect iteration: only the straight motions (direct or between the retreated
    // ends) can succeed.
    let task = scratch("partial-task.toml", &format!("holes = \"{}\"\n[optimize]\nconfigs_per_hole = 3\n[plan]\niterations = 1\n", csv.display()));
    let (library, plan) = (scratch("partial-lib.json", ""), scratch("partial-plan.json", ""));
    let t = task.to_str().unwrap();
    assert!(rivet(&["optimize", "--task", t, "--out", library.to_str().unwrap()]).status.success());
    let out = rivet(&["plan", "--task", t, "--library", library.to_str().unwrap(), "--selector", "min-displacement", "--order", "R-T02,R-T03,R-M02,R-B02,L-M02,L-T02", "--out", plan.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).expect("the plan is written");
    let segments = doc["segments"].as_array().unwrap();
    let failed: Vec<&Value> = segments.iter().filter(|s| s["status"] == "failed").collect();
    let solved: Vec<&Value> = segments.iter().filter(|s| s["status"] == "ok").collect();
    assert!(!failed.is_empty() && !solved.is_empty(), "this task has both kinds: {segments:?}");
    assert_eq!(out.status.code(), Some(3), "a partial plan: {stderr}");
    assert_eq!(doc["metrics"]["valid"], false);
    for s in &failed {
        let f = &s["failure"];
        assert_eq!(f["reason"], "no-path", "{f}");
        assert!(f["message"].as_str().unwrap().contains("iterations"), "{f}");
        assert_eq!(f["from_q"].as_array().unwrap().len(), 7);
        assert_eq!(f["to_q"].as_array().unwrap().len(), 7);
        assert!(stderr.contains(&format!("segment {} → {} failed", s["from"].as_str().unwrap(), s["to"].as_str().unwrap())), "{stderr}");
    }
    // The solved segments are kept: their waypoints are in the path, and the lengths of every
    // segment (a failed one still has its retreat and approach) add up to the trajectory.
    let total: f64 = segments.iter().map(|s| s["length"].as_f64().unwrap()).sum();
    assert!((doc["metrics"]["trajectory_length"].as_f64().unwrap() - total).abs() < 1e-12);
    let waypoints: usize = solved.iter().map(|s| s["waypoints"].as_u64().unwrap() as usize).sum();
    assert!(doc["path"].as_array().unwrap().len() >= waypoints);
}

#[test]
fn a_contact_that_the_final_validation_cannot_certify_is_not_selected() {
    use rivet::collision::validate_motion;
    use rivet::ik::{project_to_hole, ProjectSettings};
    use rivet::plan::{plan_tour, standoff_line};
    let mut task = default_task();
    let robot = task.robot.clone();
    let world = CollisionWorld::new(&robot, &task.scene, &task.collision).unwrap();
    // At some hole, a configuration `touching` and one with more room; the margin then set so
    // that `touching` sits half a micrometre beyond it: valid, its discrete standoff line free,
    // but closer than the final validation certifies.
    let mut found = None;
    'holes: for hole in task.scene.holes.iter().step_by(3) {
        let contact = hole.contact(task.collision.rivet_tail);
        let mut on_hole: Vec<(f64, Vec<f64>)> = random_configurations(&robot, 300, 21)
            .into_iter()
            .filter_map(|q0| project_to_hole(&robot, &task.scene.world_from_base, &contact, &q0, &ProjectSettings::default()))
            .filter(|q| world.is_valid(&robot, q))
            .map(|q| (world.clearance(&robot, &q).distance, q))
            .collect();
        on_hole.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (room, touching) in &on_hole {
            let Some((_, free)) = on_hole.iter().rev().find(|(c, _)| *c > room + 1e-3) else { continue };
            let mut tight = task.clone();
            tight.collision.margin = room - 5e-7;
            let tight_world = CollisionWorld::new(&robot, &tight.scene, &tight.collision).unwrap();
            let line = standoff_line(&robot, &tight_world, touching, task.cell.standoff);
            let free_line = standoff_line(&robot, &tight_world, free, task.cell.standoff);
            if let (Some(line), Some(_)) = (line, free_line)
                && !validate_motion(&tight_world, &robot, &line[0], &line[1]).valid {
                    found = Some((hole.id.clone(), touching.clone(), free.clone(), tight));
                    break 'holes;
                }
        }
    }
    let (id, touching, free, tight) = found.expect("a hole with a contact configuration the discrete checks pass and the validation does not");
    task = tight;
    let world = CollisionWorld::new(&robot, &task.scene, &task.collision).unwrap();
    // The lowest d is the touching configuration's: the baseline's first choice.
    let hole = hole_result(&id, &[(&touching, 1e-3), (&free, 2e-3)]);
    let request = baseline_request(vec![&hole], task.cell.standoff);
    let tour = plan_tour(&robot, &world, &request);
    assert_eq!(tour.selected.len(), 1, "{id}: the hole is visited");
    assert_eq!(tour.selected[0].q, free, "{id}: the configuration with room is chosen");
    assert_eq!(tour.unapproachable, 1);
    assert!(tour.valid);
}
