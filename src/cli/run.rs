//! `rivet run`: the paper end to end — libraries at three ω, Table I, RoboTSP against the
//! baseline, the sweep over M, one replanning — and the report.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, Context};
use clap::Args;
use serde_json::{json, Value};

use std::sync::atomic::{AtomicBool, Ordering};

use super::args::thread_pool;
use super::check::load_task;
use super::optimize::{interrupt_flag, library_doc, progress_bar, render_table, settings_json};
use super::plan::{metrics_json, ordered, planner, report_problems, selector, summary, tour_json, visit_order, PlanRecord};
use super::Failure;
use rivet::ik::{omega_key, optimize_holes, paper_reduction, table_one, HoleResult, Mode, OmegaSolutions, Problem, RunSettings};
use rivet::output::{check_writable, write_atomically};
use rivet::plan::{plan_tour, PlannerSettings, SegmentCache, Selector, SelectorKind, Tour, TourRequest};
use rivet::report::{self, Animation, Picture, Report, SweepRow};
use rivet::task::Task;

#[derive(Args)]
pub struct RunArgs {
    /// Task file (TOML) [default: the embedded Panda with bar and the 64-hole panel].
    #[arg(long, value_name = "T")]
    task: Option<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "rivet-out")]
    out: PathBuf,
    /// M, configurations per hole [default: the task's, 500; 50 with --quick].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    configs_per_hole: Option<usize>,
    /// `fast` or `faithful` (the authors' Adam; minutes) [default: the task's, fast].
    #[arg(long, value_parser = ["fast", "faithful"])]
    mode: Option<String>,
    /// M = 50 and the sweep over M ∈ {1, 10, 50}: a demonstration in seconds.
    #[arg(long)]
    quick: bool,
    /// Write into an existing output folder.
    #[arg(long)]
    force: bool,
    /// Continue the run in this folder from the libraries it saved (an interrupted run keeps the
    /// finished holes): the same task and settings; the later stages are run again.
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    resume: Option<PathBuf>,
    /// Random seed of optimisation and planning [default: the task's `[optimize] seed` and
    /// `[plan] seed`].
    #[arg(long, allow_negative_numbers = true)]
    seed: Option<u64>,
    /// Worker threads [default: all cores]; the outputs do not depend on it.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    threads: Option<usize>,
}

/// The sweep of the paper's Fig. 7.
const SWEEP: [usize; 6] = [1, 10, 50, 100, 200, 500];
const QUICK_SWEEP: [usize; 3] = [1, 10, 50];

/// Stage headers and elapsed times on stderr.
struct Stages {
    count: usize,
    done: Vec<(String, f64)>,
    started: Instant,
}

impl Stages {
    fn begin(&mut self, name: &str) {
        self.started = Instant::now();
        eprintln!("[{}/{}] {name} …", self.done.len() + 1, self.count);
        self.done.push((name.to_string(), 0.0));
    }

    fn end(&mut self) {
        let s = self.started.elapsed().as_secs_f64();
        if let Some(last) = self.done.last_mut() {
            last.1 = s;
            eprintln!("      {} done in {s:.1} s", last.0);
        }
    }
}

fn prepare_folder(out: &Path, force: bool) -> Result<(), Failure> {
    let shown = out.display();
    if out.exists() {
        if !out.is_dir() {
            return Err(Failure::Usage(anyhow!("--out: `{shown}` exists and is not a folder")));
        }
        let empty = std::fs::read_dir(out).map(|mut d| d.next().is_none()).unwrap_or(false);
        if !empty && !force {
            return Err(Failure::Usage(anyhow!("--out: `{shown}` exists; pass --force to write into it, or choose another folder")));
        }
    } else {
        std::fs::create_dir_all(out).map_err(|e| Failure::Failed(anyhow!("cannot create the output folder `{shown}`: {e}")))?;
    }
    check_writable(&out.join("results.json")).map_err(|e| Failure::Failed(anyhow!("cannot write into the output folder `{shown}`: {e}")))
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    write_atomically(path, bytes).with_context(|| format!("cannot write `{}`", path.display())).map_err(Failure::Failed)
}

fn write_json(path: &Path, doc: &Value) -> Result<(), Failure> {
    write(path, rivet::output::to_json_lines(doc).as_bytes())
}

/// The holes' solutions at one ω only, the first `m` After entries of each.
fn at_omega(holes: &[HoleResult], omega: f64, m: usize) -> Vec<HoleResult> {
    holes
        .iter()
        .map(|h| {
            let solutions: Vec<OmegaSolutions> = h
                .solutions
                .iter()
                .filter(|s| s.omega == omega)
                .map(|s| OmegaSolutions { after: s.after.iter().take(m).cloned().collect(), ..s.clone() })
                .collect();
            HoleResult { solutions, ..h.clone() }
        })
        .collect()
}


/// Whether the hole has a configuration to plan with (its one ω's After list is not empty).
fn has_after(hole: &HoleResult) -> bool {
    hole.solutions.first().is_some_and(|s| !s.after.is_empty())
}

/// What every tour of the run shares.
struct Requests<'a> {
    omega_key: String,
    planner: PlannerSettings,
    seed: u64,
    standoff: f64,
    stop: &'a AtomicBool,
    /// Where every tour ends (the task's start, with `[plan] return`).
    finish: Option<Vec<f64>>,
}

impl<'a> Requests<'a> {
    fn make(&self, holes: Vec<&'a HoleResult>, selector: Selector, cache: Option<&'a SegmentCache>, start: Option<Vec<f64>>, start_hole: Option<String>) -> TourRequest<'a> {
        TourRequest {
            holes,
            omega_key: self.omega_key.clone(),
            selector,
            start,
            start_hole,
            finish: self.finish.clone(),
            standoff: self.standoff,
            planner: self.planner.clone(),
            seed: self.seed,
            cache,
            stop: Some(self.stop),
        }
    }
}

fn sweep_row(m: usize, selector: &str, tour: &Tour) -> SweepRow {
    SweepRow {
        configs_per_hole: m,
        selector: selector.to_string(),
        selection_s: tour.selection_s,
        planning_s: tour.planning_s,
        shortcut_s: tour.shortcut_s,
        trajectory_length: tour.trajectory_length,
        selection_length: tour.selection_length,
        mean_displacement: tour.mean_displacement,
        valid: tour.valid,
        reused_segments: tour.segments.iter().filter(|s| s.reused).count(),
        segments: tour.segments.len(),
    }
}

/// A plan's `metrics` and its count of failed segments.
fn tour_metrics(tour: &Tour) -> Value {
    let mut m = metrics_json(tour);
    m["failed_segments"] = json!(tour.segments.iter().filter(|s| s.failure.is_some()).count());
    m
}

pub fn run(args: RunArgs) -> Result<(), Failure> {
    let total = Instant::now();
    let task: Task = load_task(args.task.as_ref())?;
    let configs_per_hole = args.configs_per_hole.unwrap_or(if args.quick { 50 } else { task.optimize.configs_per_hole });
    if configs_per_hole == 0 {
        return Err(Failure::Usage(anyhow!("--configs-per-hole: expected at least 1, found 0")));
    }
    let (pool, threads) = thread_pool(args.threads)?;
    let resuming = args.resume.is_some();
    let args = RunArgs { out: args.resume.clone().unwrap_or(args.out.clone()), force: args.force || resuming, ..args };
    if resuming && !args.out.is_dir() {
        return Err(Failure::Usage(anyhow!("--resume: `{}` is not a folder of an earlier run", args.out.display())));
    }
    prepare_folder(&args.out, args.force)?;
    let omegas = task.omegas.clone().unwrap_or(vec![70.0, 100.0, 150.0]);
    let plan_omega = omegas[0];
    let seed = args.seed.unwrap_or(task.optimize.seed);
    let plan_seed = args.seed.unwrap_or(task.plan.seed);
    let mode = match args.mode.as_deref() {
        Some(name) => name.parse::<Mode>().map_err(|m| Failure::Usage(anyhow!("--mode: {m}")))?,
        None => task.optimize.mode,
    };
    let model = task.vibration.resolve(task.robot.dof()).map_err(|e| anyhow!("{}: vibration.{}", task.source, e))?;
    let metric = task.vibration.metric;
    let world = super::check::collision_world(&task)?;
    let mut stages = Stages { count: 6, done: Vec::new(), started: Instant::now() };

    // 1. The libraries.
    stages.begin(&format!("optimize {} holes, M = {configs_per_hole}, ω = {}", task.scene.holes.len(), omegas.iter().map(|w| omega_key(*w)).collect::<Vec<_>>().join(", ")));
    let run = RunSettings { configs_per_hole, mode, seed, distinct: task.optimize.distinct, omegas: omegas.clone(), starts_per_config: 30 };
    let problem = Problem::new(&task.robot, &world, task.scene.world_from_base, &model, metric, task.collision.rivet_tail);
    let stop = interrupt_flag();
    let bar = progress_bar(task.scene.holes.len(), "optimize".into());
    let started = Instant::now();
    let known: Vec<Option<HoleResult>> = if resuming { saved_holes(&args.out, &task, &model, &run, metric)? } else { vec![None; task.scene.holes.len()] };
    if resuming {
        eprintln!("      resuming: {} of {} holes from the saved libraries", known.iter().flatten().count(), known.len());
    }
    let results = pool.install(|| optimize_holes(&problem, &task.scene.holes, &run, &|i| known[i].clone(), &stop, &|_| bar.inc(1)));
    bar.finish_and_clear();
    let optimize_s = started.elapsed().as_secs_f64();
    let holes: Vec<HoleResult> = results.into_iter().flatten().collect();
    let mut library_files = Vec::new();
    for &omega in &omegas {
        let one = RunSettings { omegas: vec![omega], ..run.clone() };
        let doc = library_doc(settings_json(&task, &model, &one, metric), &one, metric, &at_omega(&holes, omega, usize::MAX), optimize_s, threads);
        let name = format!("library_{}.json", omega_key(omega));
        write_json(&args.out.join(&name), &doc)?;
        library_files.push(name);
    }
    stages.end();
    if holes.len() < task.scene.holes.len() {
        eprintln!("interrupted: {} of {} holes saved in {}", holes.len(), task.scene.holes.len(), args.out.display());
        return Err(Failure::Interrupted);
    }

    // 2. Table I.
    stages.begin("Table I");
    let default_panel = rivet::task::is_default_panel(&rivet::task::fingerprint(&task));
    let table = render_table(&holes, default_panel);
    print!("{table}");
    let cells = table_one(&holes);
    stages.end();

    // 3. RoboTSP against the baseline (Fig. 6), in the task's order.
    stages.begin(&format!("plan at ω = {}, λ = {}: robotsp and the min-displacement baseline", omega_key(plan_omega), task.plan.lambda));
    let library = at_omega(&holes, plan_omega, usize::MAX);
    let key = omega_key(plan_omega);
    let lambda = task.plan.lambda;
    let robotsp = selector(SelectorKind::RoboTsp, task.plan.edge_cost, lambda);
    let order = visit_order(&task, &library, &task.plan.order, task.plan.start.as_deref());
    let cache = SegmentCache::default();
    let requests = Requests { omega_key: key.clone(), planner: planner(&task, task.plan.start.as_ref()), seed: plan_seed, standoff: task.cell.standoff, stop: &stop, finish: task.plan.start.clone().filter(|_| task.plan.return_to_start) };
    let bar = progress_bar(2, "plans (tours)".into());
    let visit = ordered(&library, &order, &key)?.0;
    let plan_tsp = pool.install(|| plan_tour(&task.robot, &world, &requests.make(visit.clone(), robotsp, Some(&cache), task.plan.start.clone(), None)));
    bar.inc(1);
    let plan_base = pool.install(|| plan_tour(&task.robot, &world, &requests.make(visit, Selector::MinDisplacement, Some(&cache), task.plan.start.clone(), None)));
    bar.finish_and_clear();
    eprintln!("      {}", summary("robotsp", &plan_tsp));
    eprintln!("      {}", summary("min-displacement", &plan_base));
    report_problems("robotsp", &plan_tsp);
    report_problems("min-displacement", &plan_base);
    let skipped: Vec<String> = order.iter().filter(|id| library.iter().any(|h| &h.id == *id && !has_after(h))).cloned().collect();
    let finish = requests.finish.clone();
    let record = |kind: SelectorKind| PlanRecord {
        selector: kind,
        edge_cost: task.plan.edge_cost,
        lambda,
        omega: plan_omega,
        seed: plan_seed,
        standoff: task.cell.standoff,
        task_source: &task.source,
        start: task.plan.start.as_deref(),
        finish: finish.as_deref(),
    };
    write_json(&args.out.join("plan_robotsp.json"), &tour_json(&plan_tsp, &record(SelectorKind::RoboTsp), &skipped))?;
    write_json(&args.out.join("plan_baseline.json"), &tour_json(&plan_base, &record(SelectorKind::MinDisplacement), &skipped))?;
    let names = task.robot.joint_names();
    let mut csv = names.join(",") + ",hole\n";
    for (q, hole) in plan_tsp.path.iter().zip(&plan_tsp.path_holes) {
        csv += &q.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",");
        csv += ",";
        csv += hole.as_deref().unwrap_or("");
        csv += "\n";
    }
    write(&args.out.join("trajectory.csv"), csv.as_bytes())?;
    stages.end();
    if stop.load(Ordering::SeqCst) {
        return Err(interrupted(&args.out, "the libraries and the plans so far"));
    }

    // 4. The sweep over M (Fig. 7); segments already planned are reused, with their timings.
    let sweep: Vec<usize> = {
        let base: &[usize] = if args.quick { &QUICK_SWEEP } else { &SWEEP };
        let mut m: Vec<usize> = base.iter().copied().filter(|m| *m < configs_per_hole).collect();
        m.push(configs_per_hole);
        m
    };
    stages.begin(&format!("sweep over M = {}", sweep.iter().map(ToString::to_string).collect::<Vec<_>>().join(", ")));
    let mut rows = Vec::new();
    let mut partial = plan_tsp.partial() || plan_base.partial() || !plan_tsp.valid || !plan_base.valid;
    let bar = progress_bar(2 * sweep.len(), "sweep (tours)".into());
    for &m in &sweep {
        let sub = at_omega(&holes, plan_omega, m);
        let visit = ordered(&sub, &order, &key)?.0;
        for (name, selector) in [("robotsp", robotsp), ("min-displacement", Selector::MinDisplacement)] {
            let tour = if m == configs_per_hole {
                if name == "robotsp" { plan_tsp.clone() } else { plan_base.clone() }
            } else {
                pool.install(|| plan_tour(&task.robot, &world, &requests.make(visit.clone(), selector, Some(&cache), task.plan.start.clone(), None)))
            };
            bar.suspend(|| report_problems(&format!("sweep M = {m}, {name}"), &tour));
            partial |= tour.partial() || !tour.valid;
            rows.push(sweep_row(m, name, &tour));
            bar.inc(1);
        }
        if stop.load(Ordering::SeqCst) {
            break;
        }
        let last = &rows[rows.len() - 2..];
        bar.suspend(|| eprintln!("      M = {m:>3}: robotsp {:.1} rad, baseline {:.1} rad", last[0].trajectory_length, last[1].trajectory_length));
    }
    bar.finish_and_clear();
    stages.end();
    if stop.load(Ordering::SeqCst) {
        return Err(interrupted(&args.out, "the libraries and the plans"));
    }

    // 5. Replanning: halfway through the tour, the operator reverses the remaining holes.
    stages.begin("replan halfway, remaining holes reversed");
    let half = plan_tsp.selected.len() / 2;
    let replan = plan_tsp.selected.get(half).map(|at| {
        let remaining: Vec<&HoleResult> = plan_tsp.selected[half + 1..].iter().rev().map(|s| library.iter().find(|h| h.id == s.hole).unwrap()).collect();
        let started = Instant::now();
        let tour = pool.install(|| plan_tour(&task.robot, &world, &requests.make(remaining, robotsp, None, Some(at.q.clone()), Some(at.hole.clone()))));
        (at.hole.clone(), tour, started.elapsed().as_secs_f64())
    });
    if let Some((at, tour, seconds)) = &replan {
        report_problems("replan", tour);
        partial |= tour.partial() || !tour.valid;
        let mut doc = tour_json(tour, &record(SelectorKind::RoboTsp), &[]);
        doc["start"] = json!(tour.path.first());
        doc["replan"] = json!({"at": at, "replan_s": seconds});
        write_json(&args.out.join("plan_replan.json"), &doc)?;
        eprintln!("      at {at}, {} holes: {seconds:.3} s", tour.selected.len());
    }
    stages.end();
    if stop.load(Ordering::SeqCst) {
        return Err(interrupted(&args.out, "the libraries and the plans"));
    }

    // 6. results.json and the report.
    stages.begin("report");
    let fig6_ratio = (plan_tsp.trajectory_length / plan_base.trajectory_length, plan_tsp.mean_displacement / plan_base.mean_displacement);
    let stage_times: Vec<(String, f64)> = stages.done.iter().filter(|s| s.0 != "report").cloned().collect();
    let mut results = json!({
        "software": {"name": "rivet", "version": env!("CARGO_PKG_VERSION")},
        "task": settings_json(&task, &model, &run, metric),
        "seed": seed,
        "plan_seed": plan_seed,
        "mode": mode,
        "order": order,
        "quick": args.quick,
        "configs_per_hole": configs_per_hole,
        "threads": threads,
        "table_one": cells.iter().map(|c| json!({
            "omega": c.omega, "group": c.group, "before_median": c.before_median, "after_median": c.after_median,
            "reduction_percent": c.reduction_percent, "paper_percent": if default_panel { paper_reduction(&c.group, c.omega) } else { None },
            "before_count": c.before_count, "after_count": c.after_count,
            "worse_than_origin": c.worse_than_origin, "with_origin": c.with_origin,
        })).collect::<Vec<_>>(),
        "fig6": {
            "omega": plan_omega, "lambda": lambda,
            "robotsp": tour_metrics(&plan_tsp), "baseline": tour_metrics(&plan_base),
            "trajectory_ratio": fig6_ratio.0, "displacement_ratio": fig6_ratio.1,
        },
        "fig7": rows.iter().map(|r| json!({
            "configs_per_hole": r.configs_per_hole, "selector": r.selector, "selection_s": r.selection_s,
            "planning_s": r.planning_s, "shortcut_s": r.shortcut_s, "trajectory_length": r.trajectory_length,
            "selection_length": r.selection_length, "mean_displacement": r.mean_displacement, "valid": r.valid,
            "segments": r.segments, "reused_segments": r.reused_segments,
        })).collect::<Vec<_>>(),
        "replan": replan.as_ref().map(|(at, tour, seconds)| json!({
            "at": at, "remaining": tour.selected.len(), "replan_s": seconds, "metrics": tour_metrics(tour),
        })),
        "outputs": {
            "libraries": library_files, "plans": ["plan_robotsp.json", "plan_baseline.json", "plan_replan.json"],
            "trajectory": "trajectory.csv", "report": "report.html",
        },
    });
    let report = Report {
        title: format!("rivet run — {} with {}", task.scene.name, task.robot.name),
        settings: vec![
            ("task".into(), task.source.clone()),
            ("robot".into(), format!("{} ({})", task.robot.name, task.robot.source)),
            ("scene".into(), format!("{} ({} holes)", task.scene.name, task.scene.holes.len())),
            ("M (configurations per hole)".into(), configs_per_hole.to_string()),
            ("ω (rad/s)".into(), omegas.iter().map(|w| omega_key(*w)).collect::<Vec<_>>().join(", ")),
            ("metric".into(), metric.name().into()),
            ("seed".into(), seed.to_string()),
            ("threads".into(), threads.to_string()),
            ("version".into(), env!("CARGO_PKG_VERSION").into()),
        ],
        holes: &holes,
        cells: &cells,
        robotsp: &plan_tsp,
        baseline: &plan_base,
        sweep: &rows,
        replan: replan.as_ref().map(|(at, tour, s)| (at.as_str(), tour.selected.len(), *s)),
        stages: &stage_times,
        paper: default_panel,
    };
    let stage = report::draw::Stage::new(&task.robot, &task.scene).with_context(|| format!("{}: geometry for the pictures", task.source))?;
    let pictures = pictures(&stage, &task, &plan_tsp);
    let animation = animation(&stage, &plan_tsp);
    if stop.load(Ordering::SeqCst) {
        return Err(interrupted(&args.out, "the libraries and the plans"));
    }
    write(&args.out.join("report.html"), report::html(&report, &pictures, animation.as_ref()).as_bytes())?;
    stages.end();
    results["stages"] = json!(stages.done.iter().map(|(name, s)| json!({"name": name, "seconds": s})).collect::<Vec<_>>());
    results["total_s"] = json!(total.elapsed().as_secs_f64());
    write_json(&args.out.join("results.json"), &results)?;

    eprintln!(
        "\nrobotsp trajectory {:.1} rad = {:.3} × the baseline's {:.1} rad; mean d {:.3} × the baseline's",
        plan_tsp.trajectory_length, fig6_ratio.0, plan_base.trajectory_length, fig6_ratio.1
    );
    eprintln!("finished in {:.1} s; outputs in {}/: results.json, {}, plan_robotsp.json, plan_baseline.json, plan_replan.json, trajectory.csv, report.html", total.elapsed().as_secs_f64(), args.out.display(), library_files.join(", "));
    if partial {
        eprintln!("some tours have failed segments or motions the final validation rejects: see the plans' `segments` and results.json");
        return Err(Failure::Partial);
    }
    Ok(())
}

/// The holes an earlier run saved in `dir`: those in every ω's library, their solutions joined.
/// Each library must have been made for this task with these settings.
fn saved_holes(dir: &Path, task: &Task, model: &rivet::vibration::VibrationModel, run: &RunSettings, metric: rivet::vibration::Metric) -> Result<Vec<Option<HoleResult>>, Failure> {
    let mut per_omega: Vec<Vec<HoleResult>> = Vec::new();
    for &omega in &run.omegas {
        let path = dir.join(format!("library_{}.json", omega_key(omega)));
        let (recorded, holes) = super::optimize::read_library_file(&path).map_err(|e| Failure::Failed(anyhow!("--resume: {e}")))?;
        if let Some(differs) = rivet::task::library_mismatch(&recorded, task) {
            return Err(Failure::Failed(anyhow!("--resume: {}: {differs}", path.display())));
        }
        let one = RunSettings { omegas: vec![omega], ..run.clone() };
        if recorded != settings_json(task, model, &one, metric) {
            return Err(Failure::Failed(anyhow!("--resume: {}: made with other settings (M, mode, seed, distinct or metric); resume needs the same", path.display())));
        }
        per_omega.push(holes);
    }
    Ok(task
        .scene
        .holes
        .iter()
        .map(|hole| {
            let found: Vec<&HoleResult> = per_omega.iter().filter_map(|holes| holes.iter().find(|h| h.id == hole.id)).collect();
            if found.len() < per_omega.len() {
                return None;
            }
            let mut merged = found[0].clone();
            merged.solutions = found.iter().flat_map(|h| h.solutions.iter().cloned()).collect();
            Some(merged)
        })
        .collect())
}

/// Ctrl-C: what is complete is written; the run stops with exit 130.
fn interrupted(out: &Path, kept: &str) -> Failure {
    eprintln!("interrupted: {kept} are saved in {}", out.display());
    Failure::Interrupted
}

/// Views of the robot at the first hole of each group on the planned tour.
fn pictures(stage: &report::draw::Stage, task: &Task, tour: &Tour) -> Vec<Picture> {
    let configurations: Vec<Vec<f64>> = tour.selected.iter().map(|s| s.q.clone()).collect();
    let camera = view(stage, &configurations);
    let mut seen: Vec<&str> = Vec::new();
    let mut out = Vec::new();
    for s in &tour.selected {
        let Some(index) = task.scene.holes.iter().position(|h| h.id == s.hole) else { continue };
        let group = task.scene.holes[index].group.as_str();
        if seen.contains(&group) {
            continue;
        }
        seen.push(group);
        out.push(Picture {
            caption: format!("hole {} ({}), d = {:.3} mm", s.hole, if group.is_empty() { "no group" } else { group }, s.d * 1e3),
            svg: stage.picture(&camera, Some(&s.q), Some(index)),
            width: camera.width,
            height: camera.height,
        });
    }
    out
}

fn view(stage: &report::draw::Stage, configurations: &[Vec<f64>]) -> report::draw::Camera {
    report::draw::Camera::framing(nalgebra::Vector3::new(-1.0, -0.35, 0.7), &stage.frame_points(configurations), 560.0, 420.0)
}

/// Frames of the animation, evenly spaced along the planned path in joint space.
const FRAMES: usize = 90;

/// The planned path, resampled at `FRAMES + 1` evenly spaced points of its joint-space length.
fn animation(stage: &report::draw::Stage, tour: &Tour) -> Option<Animation> {
    if tour.path.len() < 2 {
        return None;
    }
    let lengths: Vec<f64> = tour.path.windows(2).map(|w| rivet::ik::distance(&w[0], &w[1])).collect();
    let total: f64 = lengths.iter().sum();
    let (mut edge, mut before) = (0, 0.0);
    let mut frames = Vec::with_capacity(FRAMES + 1);
    for k in 0..=FRAMES {
        let s = total * k as f64 / FRAMES as f64;
        while edge + 1 < lengths.len() && before + lengths[edge] < s {
            before += lengths[edge];
            edge += 1;
        }
        let t = if lengths[edge] > 0.0 { ((s - before) / lengths[edge]).clamp(0.0, 1.0) } else { 0.0 };
        let (a, b) = (&tour.path[edge], &tour.path[edge + 1]);
        frames.push(a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect::<Vec<f64>>());
    }
    let camera = view(stage, &tour.selected.iter().map(|s| s.q.clone()).collect::<Vec<_>>());
    Some(Animation {
        background: stage.background(&camera),
        frames: frames.iter().map(|q| stage.robot_layer(&camera, q)).collect(),
        width: camera.width,
        height: camera.height,
    })
}
