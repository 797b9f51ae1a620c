//! Optimise and plan on arms that are not the Panda, every result re-checked from the model:
//! a KUKA iiwa 7-like arm (seven axes) before the default panel and a UR5e-like arm (six axes,
//! joints that wrap) before a wall (`tests/data/robots/`, sources in `tests/data/README.md`).

use crate::common;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use common::{holes_csv, scratch};
use rivet::kinematics::forward_kinematics_from;
use rivet::pipeline::{Cell, OptimizeRequest, PlanRequest};

fn repo(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path).display().to_string()
}

fn cell(name: &str, text: &str) -> Cell {
    Cell::load(&scratch(name, text)).unwrap()
}

/// Every After of `library` on its hole (0.1 mm, 0.1°), within the limits, free, distinct
/// from the hole's others; the plan valid with every selected entry one of the library's.
fn check(cell: &Cell, m: usize) -> rivet::Library {
    let mut request = OptimizeRequest::of_task(&cell.task);
    request.configs_per_hole = m;
    let library = cell.optimize(&request, None, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let robot = &cell.task.robot;
    let wrap = rivet::model::Wrap::of(robot);
    for h in &library.holes {
        let hole = cell.task.scene.holes.iter().find(|x| x.id == h.id).unwrap();
        let after = &h.solutions[0].after;
        assert!(!after.is_empty() && after.len() <= m, "{}: {} configurations", h.id, after.len());
        for (k, a) in after.iter().enumerate() {
            let kin = forward_kinematics_from(robot, &a.q, &cell.task.scene.world_from_base);
            let target = hole.position + cell.task.collision.rivet_tail * hole.normal;
            assert!((kin.tip_position() - target).norm() < 1e-4, "{} #{k}: tip off the hole", h.id);
            let axis = kin.tool_axis();
            assert!(axis.dot(&-hole.normal) > (0.1f64).to_radians().cos(), "{} #{k}: axis off −normal", h.id);
            assert!(robot.within_limits(&a.q), "{} #{k}: limits", h.id);
            assert!(cell.world.check(robot, &a.q).valid(), "{} #{k}: collision", h.id);
            assert!(after[..k].iter().all(|b| wrap.distance(&a.q, &b.q) > cell.task.optimize.distinct), "{} #{k}: distinct", h.id);
        }
    }
    let plan = cell.plan(&library, &PlanRequest::of_task(&cell.task), None, None).unwrap();
    assert!(plan.metrics.valid && plan.segments.iter().all(|s| s.failure.is_none()), "the plan is valid");
    assert_eq!(plan.order.len(), library.holes.len());
    for q in &plan.path {
        assert!(robot.within_limits(q));
    }
    library
}

#[test]
fn a_seven_axis_iiwa_optimises_and_plans_on_the_panel() {
    let panel = rivet::task::default_task().scene;
    let ids = ["R-T02", "R-T05", "R-T08", "R-M05"];
    let csv = scratch("iiwa.csv", &holes_csv(panel.holes.iter().filter(|h| ids.contains(&h.id.as_str()))));
    let cell = cell(
        "iiwa.toml",
        &format!("robot = \"{}\"\nholes = \"{}\"\n[collision]\nignore_pairs = [[\"iiwa_link_1\", \"floor\"]]\n", repo("tests/data/robots/iiwa7_bar.urdf"), csv.display()),
    );
    assert_eq!(cell.task.robot.dof(), 7);
    assert!(rivet::model::Wrap::of(&cell.task.robot).is_none());
    let library = check(&cell, 10);
    assert!(library.holes.iter().all(|h| h.solutions[0].after.len() == 10), "a 2-D manifold holds M = 10");
}

#[test]
fn a_six_axis_arm_reports_holes_whose_curve_holds_fewer_than_m() {
    let cell = cell(
        "ur-arms.toml",
        &format!(
            "robot = \"{}\"\nscene = \"{}\"\n[collision]\nignore_pairs = [[\"shoulder_link\", \"floor\"]]\n",
            repo("tests/data/robots/ur5e_bar.urdf"),
            repo("tests/data/wall11.json")
        ),
    );
    check(&cell, 12);
    // M = 400 on a one-dimensional manifold: each hole holds what its curves hold (the roll
    // about the bar per branch of the inverse kinematics, 0.1 rad apart), counted, not padded.
    let mut request = OptimizeRequest::of_task(&cell.task);
    request.configs_per_hole = 400;
    let library = cell.optimize(&request, None, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let short = library.short_holes();
    assert_eq!(short.len(), library.holes.len(), "every hole is short of 400");
    for (id, omega, n) in short {
        let after = &library.hole(&id).unwrap().solutions[0].after;
        assert_eq!(after.len(), n);
        assert_eq!(omega, 70.0);
        // Bounded by the curves' length: at most 8 branches of a 2π roll, 0.1 rad apart.
        assert!(n > 20 && n < 8 * 63, "{id}: {n}");
    }
}

#[test]
fn the_whole_study_runs_and_reports_on_a_six_axis_arm() {
    let out = std::env::temp_dir().join(format!("rivet-arms-run-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = common::rivet(&["run", "--quick", "--task", &repo("tests/data/ur5e_wall.toml"), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for name in ["plan_robotsp.json", "plan_baseline.json", "plan_replan.json"] {
        let plan: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join(name)).unwrap()).unwrap();
        assert_eq!(plan["metrics"]["valid"], true, "{name}");
        assert!(plan["path"].as_array().unwrap().iter().all(|q| q.as_array().unwrap().len() == 6), "{name}: six joints");
    }
    let report = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("ur5e_bar") || report.contains("W-00"), "the report is of this cell");
}
