//! Libraries made with the band metric, the λ sweep against brute force, soft poses, and the
//! refusals of bad settings.

use crate::common;

use std::sync::atomic::AtomicBool;

use common::{panel_holes_csv, rivet, scratch};
use rivet::pipeline::{objective_parts, OptimizeRequest, PlanRequest};
use rivet::plan::SelectorKind;
use rivet::vibration::{band_value, displacement_gradient, natural_frequencies, resonance_margin, Metric};
use rivet::Cell;

const HOLES: [&str; 5] = ["L-T01", "L-T02", "L-T03", "L-M01", "L-M02"];

/// The default panel's structure with five of its holes.
fn cell(name: &str) -> Cell {
    let csv = scratch(&format!("{name}.csv"), &panel_holes_csv(&HOLES));
    let task = scratch(&format!("{name}.toml"), &format!("holes = \"{}\"\n", csv.display()));
    Cell::load(&task).unwrap()
}

fn library(cell: &Cell, m: usize, band: f64) -> rivet::Library {
    let request = OptimizeRequest { configs_per_hole: m, omegas: vec![70.0], omega_band: band, ..OptimizeRequest::of_task(&cell.task) };
    cell.optimize(&request, None, &|_, _| {}, &AtomicBool::new(false)).unwrap()
}

#[test]
fn a_band_library_records_band_values_sensitivities_and_margins() {
    let cell = cell("band-library");
    let band_library = library(&cell, 6, 0.05);
    assert_eq!((band_library.settings.vibration.omega_band, band_library.settings.vibration.sensitivity_band), (0.05, 0.05));
    let robot = &cell.task.robot;
    let model = cell.model_in_base();
    let mut entries = 0;
    for hole in &band_library.holes {
        for s in &hole.solutions {
            for a in &s.after {
                entries += 1;
                let band = band_value(robot, &model, &a.q, 70.0, 0.05, Metric::Impact).unwrap();
                let plain = displacement_gradient(robot, &model, &a.q, 70.0, Metric::Impact).unwrap().value;
                assert_eq!(a.d.to_bits(), band.value.to_bits(), "the library's d is the band value");
                assert!(a.d >= plain, "band d {} below d at ω {plain}", a.d);
                let sensitivity = a.sensitivity.unwrap();
                assert!(sensitivity >= 1.0 && (sensitivity - a.d / plain).abs() <= 1e-12 * sensitivity, "sensitivity {sensitivity} vs {}", a.d / plain);
                let w = a.worst_omega.unwrap();
                assert!((66.5..=73.5).contains(&w), "worst ω' {w}");
                let kin = rivet::kinematics::forward_kinematics(robot, &a.q);
                let mass = rivet::dynamics::mass_matrix(robot, &kin);
                let margin = resonance_margin(70.0, 9, &natural_frequencies(&mass, &model.stiffness).unwrap());
                assert!((a.resonance_margin.unwrap() - margin).abs() <= 1e-12, "margin {:?} vs {margin}", a.resonance_margin);
                assert!(a.position_error <= 1e-4 && a.axis_error <= 0.1f64.to_radians());
            }
        }
    }
    assert!(entries >= 20, "{entries} entries");
    // A b = 0 library still records each entry's sensitivity (at ±5 %), and its d is d at ω.
    let plain = library(&cell, 3, 0.0);
    assert_eq!(plain.settings.vibration.sensitivity_band, 0.05);
    let a = &plain.holes[0].solutions[0].after[0];
    assert_eq!(a.d.to_bits(), displacement_gradient(robot, &model, &a.q, 70.0, Metric::Impact).unwrap().value.to_bits());
    assert!(a.sensitivity.unwrap() >= 1.0);
}

/// The cheapest selection by enumeration of every choice (6⁵ of them), sharing nothing with the
/// layered dynamic programme.
fn brute_force(layers: &[Vec<(Vec<f64>, f64)>], lambda: f64) -> f64 {
    let mut best = f64::INFINITY;
    let total: usize = layers.iter().map(Vec::len).product();
    for mut code in 0..total {
        let mut pick = Vec::new();
        for layer in layers {
            pick.push(&layer[code % layer.len()]);
            code /= layer.len();
        }
        let cost: f64 = pick
            .windows(2)
            .map(|w| w[0].0.iter().zip(&w[1].0).map(|(a, b)| (a - b).powi(2)).sum::<f64>() + lambda / 2.0 * (w[0].1 + w[1].1) * 1e3)
            .sum();
        best = best.min(cost);
    }
    best
}

#[test]
fn each_point_of_the_lambda_sweep_is_the_exact_optimum_at_its_lambda() {
    let cell = cell("lambda-sweep");
    let library = self::library(&cell, 6, 0.0);
    let request = PlanRequest { omega: 70.0, ..PlanRequest::of_task(&cell.task) };
    let lambdas = [0.0, 1.0, 10.0, 100.0, f64::INFINITY];
    let sweep = cell.lambda_sweep(&library, &request, &lambdas, None, None, &|_, _| {}).unwrap();
    assert_eq!(sweep.points.len(), 5);
    assert!(sweep.selection_monotone, "{sweep:?}");
    let layers: Vec<Vec<(Vec<f64>, f64)>> = HOLES.iter().map(|id| library.hole(id).unwrap().solutions[0].after.iter().map(|a| (a.q.clone(), a.d)).collect()).collect();
    for (p, &lambda) in sweep.points.iter().zip(&lambdas) {
        assert!(p.metrics.valid && p.failed_segments == 0);
        if lambda.is_infinite() {
            assert_eq!((p.selector, p.label.as_str(), p.lambda), (SelectorKind::MinDisplacement, "inf", None));
            let least: f64 = layers.iter().map(|l| l.iter().map(|e| e.1).fold(f64::INFINITY, f64::min)).sum::<f64>() / layers.len() as f64;
            assert!((p.metrics.mean_displacement - least).abs() <= 1e-15, "the baseline takes each hole's least d");
            continue;
        }
        assert_eq!(p.metrics.unapproachable, 0, "every chosen configuration could be approached (else the layers differ)");
        let ours = p.selection_motion_cost + lambda * p.selection_displacement_cost;
        let best = brute_force(&layers, lambda);
        assert!((ours - best).abs() <= 1e-9 * best.max(1.0), "λ = {lambda}: selection {ours} vs brute force {best}");
    }
    // Pareto flags: a point is on the front exactly when no other dominates it.
    for p in &sweep.points {
        let dominated = sweep.points.iter().any(|o| {
            let (t, d, ot, od) = (p.metrics.trajectory_length, p.metrics.mean_displacement, o.metrics.trajectory_length, o.metrics.mean_displacement);
            ot <= t && od <= d && (ot < t || od < d)
        });
        assert_eq!(p.pareto, !dominated);
    }
    // The parts are those of the plan's own selection.
    let (_, tour) = cell.plan_with_tour(&library, &PlanRequest { lambda: 10.0, ..request.clone() }, None, None).unwrap();
    let parts = objective_parts(None, &tour, request.edge_cost);
    assert_eq!((parts.0, parts.1), (sweep.points[2].selection_motion_cost, sweep.points[2].selection_displacement_cost));
}

#[test]
fn soft_poses_keep_adams_pose_error_and_are_not_planned() {
    let cell = cell("soft-poses");
    let request = OptimizeRequest { configs_per_hole: 4, omegas: vec![70.0], mode: rivet::ik::Mode::Faithful, soft_poses: true, ..OptimizeRequest::of_task(&cell.task) };
    let soft = cell.optimize(&request, None, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    assert!(soft.settings.optimize.soft_poses);
    let errors: Vec<f64> = soft.holes.iter().flat_map(|h| h.solutions[0].after.iter().map(|a| a.position_error)).collect();
    // Recorded errors are the configurations' own.
    for h in &soft.holes {
        let hole = cell.task.scene.holes.iter().find(|x| x.id == h.id).unwrap().contact(cell.task.collision.rivet_tail);
        for a in &h.solutions[0].after {
            let (p, _) = rivet::ik::hole_error(&cell.task.robot, &cell.task.scene.world_from_base, &hole, &a.q);
            assert!((p - a.position_error).abs() <= 1e-15);
        }
    }
    assert!(errors.iter().any(|e| *e > 1e-4), "Adam's After misses its hole by more than 0.1 mm somewhere: {errors:?}");
    let e = cell.plan_with_tour(&soft, &PlanRequest::of_task(&cell.task), None, None).unwrap_err();
    assert!(e.to_string().contains("soft_poses"), "{e}");
    let exact = OptimizeRequest { soft_poses: true, mode: rivet::ik::Mode::Fast, ..request };
    assert!(cell.optimize(&exact, None, &|_, _| {}, &AtomicBool::new(false)).unwrap_err().to_string().contains("soft_poses"));
}

#[test]
fn bad_bands_lambdas_and_soft_poses_are_refused_naming_the_field() {
    for (value, shown) in [("1.0", "1"), ("-0.1", "-0.1"), ("nan", "NaN")] {
        let task = scratch(&format!("band-{shown}.toml"), &format!("[vibration]\nomega_band = {value}\n"));
        let out = rivet(&["optimize", "--task", task.to_str().unwrap(), "--out", "/dev/null"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains("vibration.omega_band") && err.contains(shown), "{err}");
    }
    let out = rivet(&["optimize", "--omega-band", "1.5", "--out", "/dev/null"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--omega-band"));
    let out = rivet(&["inspect", "--q", "0,-0.7,0,-2.3,0,1.6,0.8", "--omega-band", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    for list in ["0,-1,inf", "1,x", "nan"] {
        let out = rivet(&["plan", "--library", "/dev/null", "--lambda-sweep", list, "--out", "/dev/null"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{list}: {err}");
        assert!(err.contains("--lambda-sweep") && err.contains("≥ 0"), "{err}");
    }
    let out = rivet(&["optimize", "--soft-poses", "--out", "/dev/null"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--mode faithful"));
}

/// With a robust radius, `d` is the worst over the manifold's points within it: at least `d`
/// at the configuration, and the optimiser does better at that measure than a library made
/// without it.
#[test]
fn the_joint_space_robust_metric_prefers_broad_floors() {
    let cell = cell("robust-radius");
    let r = 0.05;
    let robust_request = OptimizeRequest { configs_per_hole: 6, omegas: vec![70.0], robust_radius: r, ..OptimizeRequest::of_task(&cell.task) };
    let robust = cell.optimize(&robust_request, None, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(robust.settings.optimize.robust_radius, r);
    let plain = library(&cell, 6, 0.0);
    let mut problem = rivet::ik::Problem::new(&cell.task.robot, &cell.world, cell.task.scene.world_from_base, &cell.model, Metric::Impact, 0.0, cell.task.collision.rivet_tail);
    problem.robust_radius = r;
    let model = cell.model_in_base();
    let robust_d = |lib: &rivet::Library| -> Vec<f64> {
        let mut out = Vec::new();
        for h in &lib.holes {
            let hole = cell.task.scene.holes.iter().find(|x| x.id == h.id).unwrap().contact(cell.task.collision.rivet_tail);
            let hp = rivet::ik::HoleProblem::new(&problem, hole);
            for a in &h.solutions[0].after {
                let neighbours = hp.neighbours(&a.q);
                assert!(neighbours.len() >= 4, "a 7-axis arm's 2-D manifold gives 8 neighbours, found {}", neighbours.len());
                for x in &neighbours {
                    let step: f64 = x.iter().zip(&a.q).map(|(p, q)| (p - q).powi(2)).sum::<f64>().sqrt();
                    assert!(step > 0.5 * r && step < 1.5 * r, "a neighbour {step} rad away");
                    let (pos, axis) = hp.errors(x);
                    assert!(pos <= 1e-4 && axis <= 0.1f64.to_radians(), "neighbours are on the manifold");
                }
                let worst = hp.d(&a.q, 70.0);
                assert!(worst >= displacement_gradient(&cell.task.robot, &model, &a.q, 70.0, Metric::Impact).unwrap().value);
                out.push(worst);
            }
        }
        out
    };
    let ours = robust_d(&robust);
    // The library's d is that measure.
    let recorded: Vec<f64> = robust.holes.iter().flat_map(|h| h.solutions[0].after.iter().map(|a| a.d)).collect();
    for (a, b) in ours.iter().zip(&recorded) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    let median = |mut v: Vec<f64>| rivet::ik::median(&mut v).unwrap();
    let (ours, theirs) = (median(ours), median(robust_d(&plain)));
    assert!(ours <= theirs, "robust library's median worst-neighbour d {ours} above the plain library's {theirs}");
}

/// Libraries of two bands made together (one Before population and cover per hole) are those
/// made one at a time.
#[test]
fn libraries_of_two_bands_made_together_are_those_made_apart() {
    let cell = cell("two-bands");
    let request = OptimizeRequest { configs_per_hole: 5, omegas: vec![70.0, 100.0], ..OptimizeRequest::of_task(&cell.task) };
    let both = cell.optimize_bands(&request, &[0.05], &|_, _| {}, &AtomicBool::new(false)).unwrap();
    let apart = [library_with(&cell, &request, 0.0), library_with(&cell, &request, 0.05)];
    assert_eq!(both.len(), 2);
    for (together, alone) in both.iter().zip(&apart) {
        assert_eq!(together.settings, alone.settings);
        assert_eq!(common::timeless(together.to_json()), common::timeless(alone.to_json()));
    }
    assert_ne!(common::timeless(both[0].to_json())["holes"], common::timeless(both[1].to_json())["holes"], "the bands give other libraries");
}

fn library_with(cell: &Cell, request: &OptimizeRequest, band: f64) -> rivet::Library {
    cell.optimize(&OptimizeRequest { omega_band: band, ..request.clone() }, None, &|_, _| {}, &AtomicBool::new(false)).unwrap()
}
