//! `rivet plan` and `rivet replan`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, Context};
use clap::Args;
use serde_json::{json, Value};

use super::args::{float_list, FloatList};
use super::args::thread_pool;
use super::check::load_task;
use super::Failure;
use rivet::collision::CollisionWorld;
use rivet::ik::{omega_key, parse_library_for_planning, HoleResult};
use rivet::kinematics::forward_kinematics_from;
use rivet::output::{check_writable, write_atomically};
use rivet::plan::{plan_tour, PlannerSettings, Selector, Tour, TourRequest};
use rivet::sequence::{open_tour, EdgeCost};
use rivet::task::{Order, Task};

#[derive(Args)]
pub struct PlanArgs {
    /// Task file (TOML) [default: the embedded Panda with bar and the 64-hole panel].
    #[arg(long, value_name = "T")]
    task: Option<PathBuf>,
    /// A library written by `rivet optimize` for this task.
    #[arg(long, value_name = "LIBRARY.json")]
    library: PathBuf,
    /// ω of the library to plan with, rad/s [default: the task's first, else 70].
    #[arg(long)]
    omega: Option<f64>,
    /// `robotsp` or `min-displacement` (the paper's baseline).
    #[arg(long, value_parser = ["robotsp", "min-displacement"])]
    selector: Option<String>,
    /// λ, the weight of displacement (mm) against joint motion (rad²).
    #[arg(long)]
    lambda: Option<f64>,
    /// `task`, `tsp`, or hole ids `ID,ID,…`.
    #[arg(long, value_name = "task|tsp|ID,…")]
    order: Option<String>,
    /// The robot's current configuration (layer 0 of the selection).
    #[arg(long, value_name = "q1,…", value_parser = float_list, allow_hyphen_values = true)]
    start: Option<FloatList>,
    /// Planner seed [default: the task's, 0].
    #[arg(long)]
    seed: Option<u64>,
    /// Also plan the baseline and print the paper's Fig. 6 comparison.
    #[arg(long)]
    compare: bool,
    /// Worker threads [default: all cores]; the plan does not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Use the sub-library of the first M After entries of each hole (SPEC §7).
    #[arg(long, value_name = "M")]
    configs_per_hole: Option<usize>,
    /// Output plan (JSON).
    #[arg(long, value_name = "PLAN.json")]
    out: PathBuf,
}

#[derive(Args)]
pub struct ReplanArgs {
    #[arg(long, value_name = "T")]
    task: Option<PathBuf>,
    /// The plan being executed.
    #[arg(long, value_name = "PLAN.json")]
    plan: PathBuf,
    #[arg(long, value_name = "LIBRARY.json")]
    library: PathBuf,
    /// The hole the robot is at now.
    #[arg(long, value_name = "ID")]
    at: String,
    /// The remaining holes, in the operator's new order (without the `--at` hole).
    #[arg(long, value_name = "ID,…")]
    order: String,
    /// Use the sub-library of the first M After entries of each hole (SPEC §7).
    #[arg(long, value_name = "M")]
    configs_per_hole: Option<usize>,
    /// Worker threads [default: all cores]; the plan does not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    #[arg(long, value_name = "PLAN.json")]
    out: PathBuf,
}

/// What planning needs of a library file (at most `m` After entries per hole and ω, SPEC §7's
/// sub-library; no Before entries), checked against the task: made for the same holes, with
/// configurations of the robot's length (checked while reading).
pub fn read_library(path: &PathBuf, task: &Task, m: Option<usize>) -> Result<(Value, Vec<HoleResult>), Failure> {
    if m == Some(0) {
        return Err(Failure::Usage(anyhow!("--configs-per-hole: expected at least 1, found 0")));
    }
    let file = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read library `{file}`"))?;
    let (recorded, holes) = parse_library_for_planning(&text, m, task.robot.dof()).map_err(|e| anyhow!("{file}: {e}"))?;
    let ours: Vec<&str> = task.scene.holes.iter().map(|h| h.id.as_str()).collect();
    if let Some(theirs) = recorded["hole_ids"].as_array() {
        let theirs: Vec<&str> = theirs.iter().filter_map(Value::as_str).collect();
        if theirs != ours {
            let first = theirs.iter().zip(&ours).position(|(a, b)| a != b).unwrap_or(theirs.len().min(ours.len()));
            return Err(Failure::Failed(anyhow!(
                "{file}: task.hole_ids: the library was made for another task ({} holes; this task ({}) has {}; they differ from position {first})",
                theirs.len(),
                task.source,
                ours.len()
            )));
        }
    }
    for h in &holes {
        if !ours.contains(&h.id.as_str()) {
            return Err(Failure::Failed(anyhow!("{file}: hole `{}` is not a hole of the task ({}): the library comes from another task", h.id, task.source)));
        }
    }
    Ok((recorded, holes))
}

fn hole_ids(text: &str) -> Vec<String> {
    text.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect()
}

/// The library's holes in the requested order; holes without configurations at ω are left out.
fn ordered<'a>(holes: &'a [HoleResult], ids: &[String], key: &str) -> Result<(Vec<&'a HoleResult>, Vec<String>), Failure> {
    let mut out = Vec::new();
    let mut skipped = Vec::new();
    for id in ids {
        let h = holes.iter().find(|h| &h.id == id).ok_or_else(|| Failure::Usage(anyhow!("--order: unknown hole id `{id}`")))?;
        match h.solutions.iter().find(|s| omega_key(s.omega) == key) {
            Some(s) if !s.after.is_empty() => out.push(h),
            _ => skipped.push(id.clone()),
        }
    }
    Ok((out, skipped))
}

/// A plan's `metrics`.
pub(super) fn metrics_json(tour: &Tour) -> Value {
    json!({
        "trajectory_length": tour.trajectory_length, "mean_displacement": tour.mean_displacement,
        "selection_length": tour.selection_length, "selection_s": tour.selection_s,
        "planning_s": tour.planning_s, "shortcut_s": tour.shortcut_s, "valid": tour.valid,
    })
}

pub(super) fn tour_json(tour: &Tour, selector: &str, lambda: f64, omega: f64, skipped: &[String]) -> Value {
    json!({
        "selector": selector,
        "lambda": lambda,
        "omega": omega,
        "order": tour.selected.iter().map(|s| s.hole.as_str()).collect::<Vec<_>>(),
        "skipped": skipped,
        "selected": tour.selected.iter().map(|s| json!({"hole": s.hole, "index": s.index, "q": s.q, "d": s.d})).collect::<Vec<_>>(),
        "path": tour.path,
        "segments": tour.segments.iter().map(|s| json!({
            "from": s.from, "to": s.to, "waypoints": s.path.len(), "length": s.length,
            "planning_s": s.planning_s, "shortcut_s": s.shortcut_s,
            "status": if s.failure.is_some() { "failed" } else { "ok" },
            "failure": s.failure.as_ref().map(|r| json!({"reason": r, "from_q": s.from_q, "to_q": s.to_q})),
        })).collect::<Vec<_>>(),
        "metrics": metrics_json(tour),
    })
}

struct Setup {
    task: Task,
    world: CollisionWorld,
}

fn setup(task: Option<&PathBuf>) -> Result<Setup, Failure> {
    let task = load_task(task)?;
    let world = CollisionWorld::new(&task.robot, &task.scene, &task.collision).with_context(|| format!("{}: collision model", task.source))?;
    Ok(Setup { task, world })
}

/// Planner settings of the task; hubs: the start configuration, and for the embedded Panda its
/// ready pose (retracted, clear of the panel).
pub(super) fn planner(task: &Task, start: Option<&Vec<f64>>) -> PlannerSettings {
    let mut hubs: Vec<Vec<f64>> = start.into_iter().cloned().collect();
    if task.robot.source.starts_with("embedded:") && task.robot.dof() == 7 {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
        // Franka's ready pose: (0, −π/4, 0, −3π/4, 0, π/2, π/4).
        hubs.push(vec![0.0, -FRAC_PI_4, 0.0, -3.0 * FRAC_PI_4, 0.0, FRAC_PI_2, FRAC_PI_4]);
    }
    PlannerSettings {
        time_budget: task.plan.segment_time_budget,
        iterations: task.plan.iterations.unwrap_or(PlannerSettings::default().iterations),
        hubs,
        ..Default::default()
    }
}

pub(super) fn edge_cost(task: &Task, lambda: f64) -> EdgeCost {
    if task.plan.edge_cost == "authors" { EdgeCost::Authors { lambda } } else { EdgeCost::Paper { lambda } }
}

pub(super) fn summary(name: &str, tour: &Tour) -> String {
    format!(
        "{name:<18} trajectory {:>8.2} rad  selection {:>7.2} rad  mean d {:>7.4} mm  selection {:.3} s  planning {:.2} s  shortcut {:.2} s{}",
        tour.trajectory_length,
        tour.selection_length,
        tour.mean_displacement * 1e3,
        tour.selection_s,
        tour.planning_s,
        tour.shortcut_s,
        if tour.partial() { "  (PARTIAL)" } else { "" }
    )
}

pub fn run(args: PlanArgs) -> Result<(), Failure> {
    let (pool, _) = thread_pool(args.threads)?;
    let Setup { task, world } = setup(args.task.as_ref())?;
    check_writable(&args.out).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", args.out.display())))?;
    let (_, holes) = read_library(&args.library, &task, args.configs_per_hole)?;
    let omega = args.omega.or(task.omegas.as_ref().map(|w| w[0])).unwrap_or(70.0);
    let key = omega_key(omega);
    if !holes.iter().any(|h| h.solutions.iter().any(|s| omega_key(s.omega) == key)) {
        return Err(Failure::Failed(anyhow!("{}: no configurations at ω = {key} rad/s", args.library.display())));
    }
    let start = match args.start.map(|l| l.0).or(task.plan.start.clone()) {
        None => None,
        Some(q) => {
            task.robot.check_configuration(&q).map_err(|e| Failure::Usage(anyhow!("--start: {e}")))?;
            if !world.is_valid(&task.robot, &q) {
                return Err(Failure::Usage(anyhow!("--start: the start configuration is in collision or outside the joint limits")));
            }
            Some(q)
        }
    };
    let library_ids: Vec<String> = task.scene.holes.iter().filter(|h| holes.iter().any(|l| l.id == h.id)).map(|h| h.id.clone()).collect();
    let order_spec = match args.order.as_deref() {
        None => task.plan.order.clone(),
        Some("task") => Order::Task,
        Some("tsp") => Order::Tsp,
        Some(list) => Order::Ids(hole_ids(list)),
    };
    let ids = match order_spec {
        Order::Task => library_ids.clone(),
        Order::Ids(ids) => ids,
        Order::Tsp => {
            let points: Vec<_> = library_ids.iter().map(|id| task.scene.holes.iter().find(|h| &h.id == id).unwrap().position).collect();
            let first = start.as_ref().map(|q| {
                let tip = forward_kinematics_from(&task.robot, q, &task.scene.world_from_base).tip_position();
                (0..points.len()).min_by(|&a, &b| (points[a] - tip).norm().total_cmp(&(points[b] - tip).norm())).unwrap()
            });
            open_tour(&points, first, 200, task.plan.seed).into_iter().map(|i| library_ids[i].clone()).collect()
        }
    };
    let (visit, skipped) = ordered(&holes, &ids, &key)?;
    let lambda = args.lambda.unwrap_or(task.plan.lambda);
    let selector_name = args.selector.unwrap_or(task.plan.selector.clone());
    let selector = if selector_name == "min-displacement" { Selector::MinDisplacement } else { Selector::RoboTsp(edge_cost(&task, lambda)) };
    let seed = args.seed.unwrap_or(task.plan.seed);
    let request = TourRequest { holes: visit.clone(), omega_key: key.clone(), selector, start: start.clone(), planner: planner(&task, start.as_ref()), seed, cache: None };
    let tour = pool.install(|| plan_tour(&task.robot, &world, &request));
    let doc = tour_json(&tour, &selector_name, lambda, omega, &skipped);
    write_atomically(&args.out, serde_json::to_string_pretty(&doc)?.as_bytes()).with_context(|| format!("cannot write `{}`", args.out.display()))?;
    println!("{}", summary(&selector_name, &tour));
    if args.compare {
        let other_name = if selector_name == "robotsp" { "min-displacement" } else { "robotsp" };
        let other = if other_name == "robotsp" { Selector::RoboTsp(edge_cost(&task, lambda)) } else { Selector::MinDisplacement };
        let baseline = pool.install(|| plan_tour(&task.robot, &world, &TourRequest { selector: other, ..request }));
        println!("{}", summary(other_name, &baseline));
        let (r, b) = if selector_name == "robotsp" { (&tour, &baseline) } else { (&baseline, &tour) };
        println!("Fig. 6: robotsp trajectory = {:.3} × the baseline's; mean d = {:.3} × the baseline's", r.trajectory_length / b.trajectory_length, r.mean_displacement / b.mean_displacement);
    }
    for s in tour.segments.iter().filter(|s| s.failure.is_some()) {
        eprintln!("segment {} → {} failed: {}", s.from, s.to, s.failure.as_ref().unwrap());
    }
    if tour.partial() {
        return Err(Failure::Partial);
    }
    Ok(())
}

pub fn replan(args: ReplanArgs) -> Result<(), Failure> {
    let (pool, _) = thread_pool(args.threads)?;
    let started = Instant::now();
    let Setup { task, world } = setup(args.task.as_ref())?;
    check_writable(&args.out).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", args.out.display())))?;
    let (_, holes) = read_library(&args.library, &task, args.configs_per_hole)?;
    let file = args.plan.display();
    let plan: Value = serde_json::from_str(&std::fs::read_to_string(&args.plan).with_context(|| format!("cannot read plan `{file}`"))?)
        .with_context(|| format!("{file}: not a plan (JSON)"))?;
    let at = plan["selected"]
        .as_array()
        .and_then(|s| s.iter().find(|e| e["hole"] == args.at.as_str()))
        .ok_or_else(|| Failure::Usage(anyhow!("--at: hole `{}` is not in the plan `{file}`", args.at)))?;
    let q: Vec<f64> = at["q"].as_array().and_then(|a| a.iter().map(Value::as_f64).collect()).ok_or_else(|| anyhow!("{file}: selected `{}`.q: expected numbers", args.at))?;
    task.robot.check_configuration(&q).map_err(|e| anyhow!("{file}: selected `{}`.q: {e}", args.at))?;
    let omega = plan["omega"].as_f64().ok_or_else(|| anyhow!("{file}: omega: expected a number"))?;
    let lambda = plan["lambda"].as_f64().unwrap_or(task.plan.lambda);
    let selector_name = plan["selector"].as_str().unwrap_or("robotsp").to_string();
    let ids = hole_ids(&args.order);
    if ids.contains(&args.at) {
        return Err(Failure::Usage(anyhow!("--order: lists the --at hole `{}`; give the remaining holes only", args.at)));
    }
    let key = omega_key(omega);
    let (visit, skipped) = ordered(&holes, &ids, &key)?;
    let selector = if selector_name == "min-displacement" { Selector::MinDisplacement } else { Selector::RoboTsp(edge_cost(&task, lambda)) };
    let planner = planner(&task, Some(&q));
    let request = TourRequest { holes: visit, omega_key: key, selector, start: Some(q), planner, seed: task.plan.seed, cache: None };
    let tour = pool.install(|| plan_tour(&task.robot, &world, &request));
    let mut doc = tour_json(&tour, &selector_name, lambda, omega, &skipped);
    doc["replan"] = json!({"at": args.at, "replan_s": started.elapsed().as_secs_f64()});
    write_atomically(&args.out, serde_json::to_string_pretty(&doc)?.as_bytes()).with_context(|| format!("cannot write `{}`", args.out.display()))?;
    println!("{}  (replanned in {:.3} s)", summary(&selector_name, &tour), started.elapsed().as_secs_f64());
    if tour.partial() {
        return Err(Failure::Partial);
    }
    Ok(())
}
