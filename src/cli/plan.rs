//! `rivet plan` and `rivet replan`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, Context};
use clap::Args;
use serde_json::{json, Value};

use super::args::{float_list, non_negative, FloatList};
use super::args::thread_pool;
use super::check::load_task;
use super::Failure;
use rivet::collision::CollisionWorld;
use rivet::ik::{omega_key, parse_library_for_planning, HoleResult};
use rivet::kinematics::forward_kinematics_from;
use rivet::output::{check_writable, write_atomically};
use rivet::plan::{plan_tour, PlannerSettings, Selector, SelectorKind, Tour, TourRequest};
use rivet::sequence::{open_tour, EdgeCostKind};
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
    #[arg(long, allow_negative_numbers = true)]
    omega: Option<f64>,
    /// `robotsp` or `min-displacement` (the paper's baseline) [default: the task's, robotsp].
    #[arg(long, value_parser = ["robotsp", "min-displacement"])]
    selector: Option<String>,
    /// λ ≥ 0, the weight of displacement (mm) against joint motion (rad²) [default: the task's, 10].
    #[arg(long, value_parser = non_negative, allow_hyphen_values = true)]
    lambda: Option<f64>,
    /// `task`, `tsp`, or hole ids `ID,ID,…`.
    #[arg(long, value_name = "task|tsp|ID,…")]
    order: Option<String>,
    /// The robot's current configuration (layer 0 of the selection).
    #[arg(long, value_name = "q1,…", value_parser = float_list, allow_hyphen_values = true)]
    start: Option<FloatList>,
    /// Planner seed [default: the task's, 0].
    #[arg(long, allow_negative_numbers = true)]
    seed: Option<u64>,
    /// Also plan the baseline and print the paper's Fig. 6 comparison.
    #[arg(long)]
    compare: bool,
    /// Worker threads [default: all cores]; the plan does not depend on it.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    threads: Option<usize>,
    /// Use the sub-library of the first M After entries of each hole.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    configs_per_hole: Option<usize>,
    /// Output plan (JSON).
    #[arg(long, value_name = "PLAN.json")]
    out: PathBuf,
}

#[derive(Args)]
pub struct ReplanArgs {
    /// Task file (TOML) [default: the embedded Panda with bar and the 64-hole panel].
    #[arg(long, value_name = "T")]
    task: Option<PathBuf>,
    /// The plan being executed.
    #[arg(long, value_name = "PLAN.json")]
    plan: PathBuf,
    /// The library the plan was made from.
    #[arg(long, value_name = "LIBRARY.json")]
    library: PathBuf,
    /// The hole the robot is at now.
    #[arg(long, value_name = "ID")]
    at: String,
    /// The remaining holes, in the operator's new order (without the `--at` hole).
    #[arg(long, value_name = "ID,…")]
    order: String,
    /// Use the sub-library of the first M After entries of each hole.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    configs_per_hole: Option<usize>,
    /// Worker threads [default: all cores]; the plan does not depend on it.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    threads: Option<usize>,
    /// Output plan (JSON).
    #[arg(long, value_name = "PLAN.json")]
    out: PathBuf,
}

/// What planning needs of a library file (at most `m` After entries per hole and ω,
/// the sub-library of M; no Before entries), checked against the task: made for the same holes, with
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
    if let Some(differs) = rivet::task::library_mismatch(&recorded, task) {
        return Err(Failure::Failed(anyhow!("{file}: {differs}: re-run `rivet optimize` for this task")));
    }
    Ok((recorded, holes))
}

fn hole_ids(text: &str) -> Vec<String> {
    text.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect()
}

/// The library's holes in the requested order; holes without configurations at ω are left out.
pub(super) fn ordered<'a>(holes: &'a [HoleResult], ids: &[String], key: &str) -> Result<(Vec<&'a HoleResult>, Vec<String>), Failure> {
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
        "planning_s": tour.planning_s, "shortcut_s": tour.shortcut_s, "validation_s": tour.validation_s,
        "validation_checks": tour.segments.iter().map(|s| s.validation_checks).sum::<usize>(),
        "unapproachable": tour.unapproachable, "valid": tour.valid,
    })
}

/// The settings a plan was made with, recorded so that `replan` uses them.
pub(super) struct PlanRecord<'a> {
    pub selector: SelectorKind,
    pub edge_cost: EdgeCostKind,
    pub lambda: f64,
    pub omega: f64,
    pub seed: u64,
    pub standoff: f64,
    pub task_source: &'a str,
    /// Where the tour starts and ends (absent: at its first and last hole).
    pub start: Option<&'a [f64]>,
    pub finish: Option<&'a [f64]>,
}

pub(super) fn tour_json(tour: &Tour, record: &PlanRecord, skipped: &[String]) -> Value {
    let mut skipped: Vec<Value> = skipped.iter().map(|id| json!({"hole": id, "reason": "no configuration at this ω in the library"})).collect();
    skipped.extend(tour.skipped.iter().map(|(id, reason)| json!({"hole": id, "reason": reason})));
    json!({
        "selector": record.selector,
        "edge_cost": record.edge_cost,
        "lambda": record.lambda,
        "omega": record.omega,
        "seed": record.seed,
        "standoff": record.standoff,
        "task": record.task_source,
        "start": record.start,
        "finish": record.finish,
        "order": tour.selected.iter().map(|s| s.hole.as_str()).collect::<Vec<_>>(),
        "skipped": skipped,
        "selected": tour.selected.iter().map(|s| json!({"hole": s.hole, "index": s.index, "q": s.q, "d": s.d})).collect::<Vec<_>>(),
        "path": tour.path,
        "path_holes": tour.path_holes,
        "segments": tour.segments.iter().map(|s| json!({
            "from": s.from, "to": s.to, "waypoints": s.path.len(), "length": s.length,
            "retreat": s.retreat, "motion": s.path, "approach": s.approach,
            "planning_s": s.planning_s, "shortcut_s": s.shortcut_s,
            "status": if s.failure.is_some() { "failed" } else { "ok" },
            "failure": s.failure.as_ref().map(|f| json!({"reason": f.kind, "message": f.message, "from_q": s.from_q, "to_q": s.to_q})),
            "valid": s.valid,
            "repaired": s.repaired,
            "invalid_at": s.invalid_at.as_ref().map(|(part, edge, t, pair)| json!({"part": part, "edge": edge, "fraction": t, "pair": pair})),
            "validation_checks": s.validation_checks,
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
    let world = super::check::collision_world(&task)?;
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

/// The selector of a kind, with the edge cost and λ.
pub(super) fn selector(kind: SelectorKind, edge_cost: EdgeCostKind, lambda: f64) -> Selector {
    match kind {
        SelectorKind::RoboTsp => Selector::RoboTsp(edge_cost.with_lambda(lambda)),
        SelectorKind::MinDisplacement => Selector::MinDisplacement,
    }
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

/// The library's holes in the order asked for: the task's, the TSP's (from the hole nearest to
/// the start's tip, when there is a start), or the listed ids.
pub(super) fn visit_order(task: &Task, holes: &[HoleResult], order: &Order, start: Option<&[f64]>) -> Vec<String> {
    let library_ids: Vec<String> = task.scene.holes.iter().filter(|h| holes.iter().any(|l| l.id == h.id)).map(|h| h.id.clone()).collect();
    match order {
        Order::Task => library_ids,
        Order::Ids(ids) => ids.clone(),
        Order::Tsp => {
            let points: Vec<_> = library_ids.iter().map(|id| task.scene.holes.iter().find(|h| &h.id == id).unwrap().position).collect();
            let first = start.map(|q| {
                let tip = forward_kinematics_from(&task.robot, q, &task.scene.world_from_base).tip_position();
                (0..points.len()).min_by(|&a, &b| (points[a] - tip).norm().total_cmp(&(points[b] - tip).norm())).unwrap()
            });
            open_tour(&points, first, 200, task.plan.seed).into_iter().map(|i| library_ids[i].clone()).collect()
        }
    }
}

/// Hole ids of `--order`, each once.
fn unique_ids(flag: &str, text: &str) -> Result<Vec<String>, Failure> {
    let ids = hole_ids(text);
    for (k, id) in ids.iter().enumerate() {
        if ids[..k].contains(id) {
            return Err(Failure::Usage(anyhow!("{flag}: hole `{id}` is listed twice")));
        }
    }
    Ok(ids)
}

/// Prints a tour's failed segments, its holes left out and its invalid motions on stderr.
pub(super) fn report_problems(name: &str, tour: &Tour) {
    for s in &tour.segments {
        if let Some(f) = &s.failure {
            eprintln!("{name}: segment {} → {} failed: {f}", s.from, s.to);
        } else if let Some((part, edge, t, pair)) = &s.invalid_at {
            eprintln!("{name}: segment {} → {}: the final validation rejects its {} at edge {edge}, {:.1} % along ({} against {})", s.from, s.to, part.name(), t * 100.0, pair[0], pair[1]);
        }
    }
    for (id, reason) in &tour.skipped {
        eprintln!("{name}: hole {id} left out: {reason}");
    }
}

pub fn run(args: PlanArgs) -> Result<(), Failure> {
    let (pool, _) = thread_pool(args.threads)?;
    let Setup { task, world } = setup(args.task.as_ref())?;
    check_writable(&args.out).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", args.out.display())))?;
    let (_, holes) = read_library(&args.library, &task, args.configs_per_hole)?;
    let omega = args.omega.or(task.omegas.as_ref().map(|w| w[0])).unwrap_or(70.0);
    if !(omega.is_finite() && omega > 0.0) {
        return Err(Failure::Usage(anyhow!("--omega: expected a positive frequency in rad/s, found {omega}")));
    }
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
    let order_spec = match args.order.as_deref() {
        None => task.plan.order.clone(),
        Some("task") => Order::Task,
        Some("tsp") => Order::Tsp,
        Some(list) => Order::Ids(unique_ids("--order", list)?),
    };
    let ids = visit_order(&task, &holes, &order_spec, start.as_deref());
    let (visit, skipped) = ordered(&holes, &ids, &key)?;
    let lambda = args.lambda.unwrap_or(task.plan.lambda);
    let kind = match args.selector.as_deref() {
        Some(name) => name.parse::<SelectorKind>().map_err(|m| Failure::Usage(anyhow!("--selector: {m}")))?,
        None => task.plan.selector,
    };
    let seed = args.seed.unwrap_or(task.plan.seed);
    let finish = start.clone().filter(|_| task.plan.return_to_start);
    let record = PlanRecord { selector: kind, edge_cost: task.plan.edge_cost, lambda, omega, seed, standoff: task.cell.standoff, task_source: &task.source, start: start.as_deref(), finish: finish.as_deref() };
    let request = TourRequest {
        holes: visit.clone(),
        omega_key: key.clone(),
        selector: selector(kind, task.plan.edge_cost, lambda),
        start: start.clone(),
        start_hole: None,
        finish: start.clone().filter(|_| task.plan.return_to_start),
        standoff: task.cell.standoff,
        planner: planner(&task, start.as_ref()),
        seed,
        cache: None,
        stop: None,
    };
    let tour = pool.install(|| plan_tour(&task.robot, &world, &request));
    let doc = tour_json(&tour, &record, &skipped);
    write_atomically(&args.out, rivet::output::to_json_lines(&doc).as_bytes()).with_context(|| format!("cannot write `{}`", args.out.display()))?;
    println!("{}", summary(kind.name(), &tour));
    report_problems(kind.name(), &tour);
    let mut partial = tour.partial();
    if args.compare {
        let other_kind = if kind == SelectorKind::RoboTsp { SelectorKind::MinDisplacement } else { SelectorKind::RoboTsp };
        let baseline = pool.install(|| plan_tour(&task.robot, &world, &TourRequest { selector: selector(other_kind, task.plan.edge_cost, lambda), ..request }));
        println!("{}", summary(other_kind.name(), &baseline));
        report_problems(other_kind.name(), &baseline);
        partial |= baseline.partial();
        let (r, b) = if kind == SelectorKind::RoboTsp { (&tour, &baseline) } else { (&baseline, &tour) };
        println!("Fig. 6: robotsp trajectory = {:.3} × the baseline's; mean d = {:.3} × the baseline's", r.trajectory_length / b.trajectory_length, r.mean_displacement / b.mean_displacement);
    }
    if partial || !tour.valid {
        return Err(Failure::Partial);
    }
    left_out(&skipped, &tour)
}

/// Holes without configurations at ω, and holes none of whose configurations can be
/// approached: named on stderr, exit 4.
fn left_out(skipped: &[String], tour: &Tour) -> Result<(), Failure> {
    for id in skipped {
        eprintln!("hole {id} left out: no configuration at this ω in the library");
    }
    if !skipped.is_empty() || !tour.skipped.is_empty() {
        return Err(Failure::Incomplete);
    }
    Ok(())
}

/// A field of a plan file, read with `read`, or an error naming the file and the field.
fn plan_field<T>(plan: &Value, file: &str, field: &str, expected: &str, read: impl Fn(&Value) -> Option<T>) -> Result<T, Failure> {
    read(&plan[field]).ok_or_else(|| Failure::Failed(anyhow!("{file}: {field}: expected {expected}, found {}", plan[field])))
}

pub fn replan(args: ReplanArgs) -> Result<(), Failure> {
    let (pool, _) = thread_pool(args.threads)?;
    let started = Instant::now();
    let Setup { task, world } = setup(args.task.as_ref())?;
    check_writable(&args.out).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", args.out.display())))?;
    let (_, holes) = read_library(&args.library, &task, args.configs_per_hole)?;
    let file = args.plan.display().to_string();
    let plan: Value = serde_json::from_str(&std::fs::read_to_string(&args.plan).with_context(|| format!("cannot read plan `{file}`"))?)
        .with_context(|| format!("{file}: not a plan (JSON)"))?;
    let order: Vec<String> = plan_field(&plan, &file, "order", "a list of hole ids", |v| v.as_array()?.iter().map(|x| x.as_str().map(str::to_string)).collect())?;
    let done_count = order.iter().position(|id| id == &args.at).ok_or_else(|| Failure::Usage(anyhow!("--at: hole `{}` is not in the plan `{file}`", args.at)))?;
    let at = plan["selected"]
        .as_array()
        .and_then(|s| s.iter().find(|e| e["hole"] == args.at.as_str()))
        .ok_or_else(|| Failure::Failed(anyhow!("{file}: selected: no entry for hole `{}` of its order", args.at)))?;
    let q: Vec<f64> = at["q"].as_array().and_then(|a| a.iter().map(Value::as_f64).collect()).ok_or_else(|| anyhow!("{file}: selected `{}`.q: expected numbers", args.at))?;
    task.robot.check_configuration(&q).map_err(|e| anyhow!("{file}: selected `{}`.q: {e}", args.at))?;
    let omega = plan_field(&plan, &file, "omega", "a positive number", |v| v.as_f64().filter(|w| w.is_finite() && *w > 0.0))?;
    let lambda = plan_field(&plan, &file, "lambda", "a non-negative number", |v| v.as_f64().filter(|l| l.is_finite() && *l >= 0.0))?;
    let kind: SelectorKind = plan_field(&plan, &file, "selector", "\"robotsp\" or \"min-displacement\"", |v| v.as_str()?.parse().ok())?;
    let edge_cost: EdgeCostKind = plan_field(&plan, &file, "edge_cost", "\"paper\" or \"authors\"", |v| v.as_str()?.parse().ok())?;
    let seed = plan_field(&plan, &file, "seed", "a non-negative integer", Value::as_u64)?;
    let standoff = plan_field(&plan, &file, "standoff", "a non-negative length in m", |v| v.as_f64().filter(|x| x.is_finite() && *x >= 0.0))?;
    let finish: Option<Vec<f64>> = match &plan["finish"] {
        Value::Null => None,
        v => {
            let q: Vec<f64> = v.as_array().and_then(|a| a.iter().map(Value::as_f64).collect()).ok_or_else(|| anyhow!("{file}: finish: expected a configuration or null"))?;
            task.robot.check_within_limits(&q).map_err(|e| anyhow!("{file}: finish: {e}"))?;
            Some(q)
        }
    };
    let ids = unique_ids("--order", &args.order)?;
    if ids.contains(&args.at) {
        return Err(Failure::Usage(anyhow!("--order: lists the --at hole `{}`; give the remaining holes only", args.at)));
    }
    if let Some(done) = ids.iter().find(|id| order[..done_count].contains(id)) {
        return Err(Failure::Usage(anyhow!("--order: hole `{done}` was visited before `{}` in the plan: give the remaining holes only", args.at)));
    }
    let key = omega_key(omega);
    let (visit, skipped) = ordered(&holes, &ids, &key)?;
    let record = PlanRecord { selector: kind, edge_cost, lambda, omega, seed, standoff, task_source: &task.source, start: Some(&q), finish: finish.as_deref() };
    let planner = planner(&task, Some(&q));
    let request = TourRequest {
        holes: visit,
        omega_key: key,
        selector: selector(kind, edge_cost, lambda),
        start: Some(q.clone()),
        start_hole: Some(args.at.clone()),
        finish: finish.clone(),
        standoff,
        planner,
        seed,
        cache: None,
        stop: None,
    };
    let tour = pool.install(|| plan_tour(&task.robot, &world, &request));
    let mut doc = tour_json(&tour, &record, &skipped);
    doc["replan"] = json!({"at": args.at, "replan_s": started.elapsed().as_secs_f64()});
    write_atomically(&args.out, rivet::output::to_json_lines(&doc).as_bytes()).with_context(|| format!("cannot write `{}`", args.out.display()))?;
    println!("{}  (replanned in {:.3} s)", summary(kind.name(), &tour), started.elapsed().as_secs_f64());
    report_problems(kind.name(), &tour);
    if tour.partial() || !tour.valid {
        return Err(Failure::Partial);
    }
    left_out(&skipped, &tour)
}
