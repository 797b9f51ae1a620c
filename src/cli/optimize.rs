//! `rivet optimize` and `rivet table`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{anyhow, Context};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::{json, Value};

use super::args::{float_list, FloatList};
use super::args::thread_pool;
use super::check::load_task;
use super::Failure;
use rivet::ik::{omega_key, optimize_holes, parse_library, paper_reduction, table_one, HoleResult, HoleStatus, Mode, Problem, RunSettings};
use rivet::output::{check_writable, write_atomically};
use rivet::task::Task;
use rivet::vibration::{Metric, VibrationModel};

#[derive(Args)]
pub struct OptimizeArgs {
    /// Task file (TOML) [default: the embedded Panda with bar and the 64-hole panel].
    #[arg(long, value_name = "T")]
    task: Option<PathBuf>,
    /// M: distinct configurations kept per hole [default: the task's, 500].
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    configs_per_hole: Option<usize>,
    /// Fundamental frequencies, rad/s [default: the task's, else 70].
    #[arg(long, value_name = "w,…", value_parser = float_list, allow_hyphen_values = true)]
    omega: Option<FloatList>,
    /// `fast` (manifold cover and null-space descent) or `faithful` (the authors' Adam).
    #[arg(long, value_parser = ["fast", "faithful"])]
    mode: Option<String>,
    /// Displacement minimised: `impact` (x at the instant of impact) or `peak` (max over a period).
    #[arg(long, value_parser = ["impact", "peak"])]
    metric: Option<String>,
    /// Random seed [default: the task's, 0].
    #[arg(long, allow_negative_numbers = true)]
    seed: Option<u64>,
    /// Worker threads [default: all cores]; the output does not depend on it.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    threads: Option<usize>,
    /// Output library (JSON).
    #[arg(long, value_name = "LIBRARY.json")]
    out: PathBuf,
    /// Continue an interrupted run: its completed holes are kept.
    #[arg(long, value_name = "LIBRARY.json")]
    resume: Option<PathBuf>,
}

/// The resolved settings a library records (names as on the command line).
pub fn settings_json(task: &Task, model: &VibrationModel, run: &RunSettings, metric: Metric) -> Value {
    let v = &task.vibration;
    let print = rivet::task::fingerprint(task);
    json!({
        "source": task.source,
        "robot": task.robot.source,
        "tip": task.robot.tip_frame,
        "scene": task.scene.source,
        "hole_ids": task.scene.holes.iter().map(|h| h.id.as_str()).collect::<Vec<_>>(),
        "fingerprint": {"robot": print.robot, "scene": print.scene, "holes": print.holes},
        "vibration": {
            "stiffness": model.stiffness.as_slice(), "damping": model.damping.as_slice(),
            "amplitude": v.amplitude, "duty": v.duty, "harmonics": v.harmonics, "rows": v.rows,
            "metric": metric.name(), "force_direction": v.force_direction,
        },
        "optimize": {"configs_per_hole": run.configs_per_hole, "mode": run.mode.name(), "seed": run.seed, "distinct": run.distinct, "omegas": run.omegas},
        "collision": {"rivet_tail": task.collision.rivet_tail, "margin": task.collision.margin,
                      "ignore_pairs": task.collision.ignore_pairs, "motion_resolution": task.collision.motion_resolution},
    })
}

pub fn run(args: OptimizeArgs) -> Result<(), Failure> {
    let task = load_task(args.task.as_ref())?;
    let configs_per_hole = args.configs_per_hole.unwrap_or(task.optimize.configs_per_hole);
    if configs_per_hole == 0 {
        return Err(Failure::Usage(anyhow!("--configs-per-hole: expected at least 1, found 0")));
    }
    let omegas = args.omega.map(|l| l.0).or(task.omegas.clone()).unwrap_or(vec![70.0]);
    if let Some(w) = omegas.iter().find(|w| w.is_nan() || **w <= 0.0) {
        return Err(Failure::Usage(anyhow!("--omega: expected positive frequencies in rad/s, found {w}")));
    }
    let mode = match args.mode.as_deref() {
        Some(name) => name.parse::<Mode>().map_err(|m| Failure::Usage(anyhow!("--mode: {m}")))?,
        None => task.optimize.mode,
    };
    let metric = match args.metric.as_deref() {
        Some("peak") => Metric::Peak,
        Some(_) => Metric::Impact,
        None => task.vibration.metric,
    };
    let run = RunSettings {
        configs_per_hole,
        mode,
        seed: args.seed.unwrap_or(task.optimize.seed),
        distinct: task.optimize.distinct,
        omegas,
        starts_per_config: 30,
    };
    check_writable(&args.out).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", args.out.display())))?;
    let model = task.vibration.resolve(task.robot.dof()).map_err(|e| anyhow!("{}: vibration.{}", task.source, e))?;
    let settings = settings_json(&task, &model, &run, metric);
    let known: Vec<Option<HoleResult>> = match &args.resume {
        None => vec![None; task.scene.holes.len()],
        Some(path) => resume(path, &settings, &task)?,
    };
    let (pool, threads) = thread_pool(args.threads)?;
    let world = super::check::collision_world(&task)?;
    let problem = Problem::new(&task.robot, &world, task.scene.world_from_base, &model, metric, task.collision.rivet_tail);

    let stop = interrupt_flag();
    let bar = progress_bar(task.scene.holes.len(), format!("optimize ({}, M = {}, ω = {:?})", mode.name(), configs_per_hole, run.omegas));
    let started = Instant::now();
    let results = pool.install(|| optimize_holes(&problem, &task.scene.holes, &run, &|i| known[i].clone(), &stop, &|_| bar.inc(1)));
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    let completed: Vec<HoleResult> = results.iter().flatten().cloned().collect();
    let doc = library_doc(settings, &run, metric, &completed, seconds, threads);
    let evaluations: u64 = completed.iter().map(|h| h.evaluations).sum();
    let kept: usize = completed.iter().flat_map(|h| h.solutions.iter().map(|s| s.after.len())).sum();
    write_atomically(&args.out, rivet::output::to_json_lines(&doc).as_bytes()).with_context(|| format!("cannot write `{}`", args.out.display()))?;
    print!("{}", render_table(&completed, rivet::task::is_default_panel(&rivet::task::fingerprint(&task))));
    // Holes without configurations, explained by the reachability pre-check.
    let unreachable: Vec<String> = completed
        .iter()
        .filter(|h| h.status != HoleStatus::Ok)
        .map(|h| {
            let (index, hole) = task.scene.holes.iter().enumerate().find(|(_, x)| x.id == h.id).expect("a hole of the task");
            let reach = rivet::ik::reachability(&task.robot, &world, &task.scene.world_from_base, hole, task.collision.rivet_tail, 200, run.seed, index as u64);
            format!("  {}: {}: {}; pre-check: {}", h.id, h.status.name(), h.reason, reach.explanation())
        })
        .collect();
    if !unreachable.is_empty() {
        eprintln!("{} of {} holes without a configuration:\n{}", unreachable.len(), completed.len(), unreachable.join("\n"));
    }
    println!(
        "{} holes in {seconds:.1} s ({threads} threads), {:.0} evaluations per kept configuration; library: {}",
        completed.len(),
        evaluations as f64 / kept.max(1) as f64,
        args.out.display()
    );
    if completed.len() < task.scene.holes.len() {
        eprintln!(
            "interrupted: {} of {} holes saved in {}; continue with --resume {}",
            completed.len(),
            task.scene.holes.len(),
            args.out.display(),
            args.out.display()
        );
        return Err(Failure::Interrupted);
    }
    if !completed.is_empty() && unreachable.len() == completed.len() {
        return Err(Failure::Failed(anyhow!("no hole has a configuration (the library `{}` is written with their reasons)", args.out.display())));
    }
    if !unreachable.is_empty() {
        return Err(Failure::Incomplete);
    }
    Ok(())
}

/// A flag that Ctrl-C sets (the run then stops taking new holes and keeps the finished ones).
pub fn interrupt_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    stop
}

/// A progress bar on stderr, hidden when stderr is not a terminal.
pub fn progress_bar(len: usize, prefix: String) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    if std::io::stderr().is_terminal() {
        bar.set_style(ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len}, {elapsed} (eta {eta})").unwrap().progress_chars("=> "));
        bar.set_prefix(prefix);
    } else {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar
}

/// The library document (`LIBRARY.json`) of `holes`.
pub fn library_doc(settings: Value, run: &RunSettings, metric: Metric, holes: &[HoleResult], seconds: f64, threads: usize) -> Value {
    let evaluations: u64 = holes.iter().map(|h| h.evaluations).sum();
    let kept: usize = holes.iter().flat_map(|h| h.solutions.iter().map(|s| s.after.len())).sum();
    json!({
        "software": {"name": "rivet", "version": env!("CARGO_PKG_VERSION")},
        "task": settings,
        "seed": run.seed,
        "mode": run.mode.name(),
        "metric": metric.name(),
        "omegas": run.omegas,
        "holes": holes.iter().map(HoleResult::to_json).collect::<Vec<_>>(),
        "timing": {"total_s": seconds, "threads": threads, "evaluations": evaluations,
                   "evaluations_per_configuration": evaluations as f64 / kept.max(1) as f64},
    })
}

/// The completed holes of an earlier run with the same settings.
fn resume(path: &PathBuf, settings: &Value, task: &Task) -> Result<Vec<Option<HoleResult>>, Failure> {
    let count = task.scene.holes.len();
    let file = path.display();
    let (recorded, holes) = read_library_file(path)?;
    if let Some(differs) = rivet::task::library_mismatch(&recorded, task) {
        return Err(Failure::Failed(anyhow!("{file}: {differs}: resume needs the same task and settings")));
    }
    if &recorded != settings {
        return Err(Failure::Failed(anyhow!("{file}: the library was made with other settings or another task; resume needs the same task, M, mode, metric, seed and ω")));
    }
    let ids = settings["hole_ids"].as_array().cloned().unwrap_or_default();
    let mut known = vec![None; count];
    for (i, hole) in holes.into_iter().enumerate() {
        let index = ids.iter().position(|id| id.as_str() == Some(hole.id.as_str())).ok_or_else(|| Failure::Failed(anyhow!("{file}: holes[{i}]: unknown hole id `{}`", hole.id)))?;
        known[index] = Some(hole);
    }
    Ok(known)
}

/// Table I as printed; `paper`: with the paper's column (the default panel only).
pub fn render_table(holes: &[HoleResult], paper: bool) -> String {
    let mut out = String::from("Table I: median d (mm) of every configuration per group, Before → After, and the reduction\n");
    let paper_header = if paper { format!(" {:>8}", "paper") } else { String::new() };
    out += &format!("{:>8}  {:<10} {:>12} {:>12} {:>10}{paper_header}  {}\n", "ω rad/s", "group", "before [mm]", "after [mm]", "reduction", "After worse than its origin");
    let mm = |m: Option<f64>| m.map(|v| format!("{:.3}", v * 1e3)).unwrap_or_else(|| "—".into());
    for c in table_one(holes) {
        let paper_cell = if paper { format!(" {:>8}", paper_reduction(&c.group, c.omega).map(|p| format!("{p:.1} %")).unwrap_or_else(|| "—".into())) } else { String::new() };
        let worse = if c.with_origin == 0 { "(not recorded)".to_string() } else { format!("{} of {}", c.worse_than_origin, c.with_origin) };
        out += &format!(
            "{:>8}  {:<10} {:>12} {:>12} {:>10}{paper_cell}  {worse}\n",
            omega_key(c.omega),
            if c.group.is_empty() { "(none)" } else { &c.group },
            mm(c.before_median),
            mm(c.after_median),
            c.reduction_percent.map(|r| format!("{r:.1} %")).unwrap_or_else(|| "—".into()),
        );
    }
    out
}

#[derive(Args)]
pub struct TableArgs {
    /// A library written by `rivet optimize`.
    library: PathBuf,
}

/// Reads a library file: its recorded settings (`task`) and its holes, each error naming the
/// file and field.
pub fn read_library_file(path: &PathBuf) -> anyhow::Result<(Value, Vec<HoleResult>)> {
    let file = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read library `{file}`"))?;
    parse_library(&text).map_err(|e| anyhow!("{file}: {e}"))
}

pub fn table(args: TableArgs) -> Result<(), Failure> {
    let (recorded, holes) = read_library_file(&args.library)?;
    let print = rivet::task::Fingerprint {
        robot: String::new(),
        scene: recorded["fingerprint"]["scene"].as_str().unwrap_or_default().to_string(),
        holes: recorded["fingerprint"]["holes"].as_str().unwrap_or_default().to_string(),
    };
    print!("{}", render_table(&holes, rivet::task::is_default_panel(&print)));
    Ok(())
}
