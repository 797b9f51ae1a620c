//! `rivet plan` and `rivet replan`.

use std::path::PathBuf;

use anyhow::anyhow;
use clap::Args;

use super::args::{float_list, non_negative, thread_pool, FloatList};
use super::check::load_cell;
use super::{fail, Failure};
use rivet::output::check_writable;
use rivet::pipeline::{problems, summary, PlanRequest, NO_CONFIGURATION};
use rivet::plan::{SelectorKind, Tour};
use rivet::task::Order;
use rivet::{Cell, Library, Plan};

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
    /// Also time the plan (velocity, acceleration and jerk limits of `[limits]`; approach,
    /// dwell and retreat at every hole): the plan gets `timing`, and `<PLAN>_trajectory.csv`
    /// (t, q, q̇, q̈ at --rate) and `<PLAN>_trajectory.json` (the parametrisation) are written
    /// beside it.
    #[arg(long)]
    timed: bool,
    /// Samples per second of the timed trajectory's CSV (1000 for a controller).
    #[arg(long, value_name = "HZ", default_value_t = 100.0, value_parser = super::args::finite, allow_hyphen_values = true)]
    rate: f64,
    /// The λ trade-off instead of one plan: robotsp at each λ (`inf`: the min-displacement
    /// baseline; 0: the shortest selection), each planned in full; `--out` gets the sweep (the
    /// Pareto front of trajectory length against mean d) as JSON.
    #[arg(long, value_name = "l,…,inf", value_parser = super::args::lambda_list, allow_hyphen_values = true)]
    lambda_sweep: Option<FloatList>,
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
    /// Also time the new plan, as `rivet plan --timed` does.
    #[arg(long)]
    timed: bool,
    /// Samples per second of the timed trajectory's CSV.
    #[arg(long, value_name = "HZ", default_value_t = 100.0, value_parser = super::args::finite, allow_hyphen_values = true)]
    rate: f64,
    /// Output plan (JSON).
    #[arg(long, value_name = "PLAN.json")]
    out: PathBuf,
}

/// The library file as planning reads it (at most `m` After entries per hole and ω, no Before
/// entries), each configuration checked to have the robot's joint count.
fn read_library(path: &std::path::Path, cell: &Cell, m: Option<usize>) -> Result<Library, Failure> {
    Library::load_for_planning(path, m, cell.task.robot.dof()).map_err(fail)
}

fn hole_ids(text: &str) -> Vec<String> {
    text.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect()
}

/// Prints a tour's failed segments, its holes left out and its invalid motions on stderr.
fn report_problems(name: &str, tour: &Tour) {
    for p in problems(tour) {
        eprintln!("{name}: {p}");
    }
}

pub fn run(args: PlanArgs) -> Result<(), Failure> {
    let (pool, _) = thread_pool(args.threads)?;
    let cell = load_cell(args.task.as_ref())?;
    check_writable(&args.out).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", args.out.display())))?;
    let library = read_library(&args.library, &cell, args.configs_per_hole)?;
    let mut request = PlanRequest::of_task(&cell.task);
    if let Some(w) = args.omega {
        request.omega = w;
    }
    if let Some(q) = args.start {
        request.start = Some(q.0);
    }
    match args.order.as_deref() {
        None => {}
        Some("task") => request.order = Order::Task,
        Some("tsp") => request.order = Order::Tsp,
        Some(list) => request.order = Order::Ids(hole_ids(list)),
    }
    if let Some(l) = args.lambda {
        request.lambda = l;
    }
    if let Some(name) = args.selector.as_deref() {
        request.selector = name.parse::<SelectorKind>().map_err(|m| Failure::Usage(anyhow!("--selector: {m}")))?;
    }
    if let Some(seed) = args.seed {
        request.seed = seed;
    }
    if args.timed && !(args.rate > 0.0) {
        return Err(Failure::Usage(anyhow!("--rate: expected a positive number of samples per second, found {}", args.rate)));
    }
    if let Some(lambdas) = &args.lambda_sweep {
        return lambda_sweep(&pool, &cell, &library, &request, &lambdas.0, &args.out);
    }
    let (mut plan, tour) = pool.install(|| cell.plan_with_tour(&library, &request, None, None)).map_err(fail)?;
    if args.timed && !plan.partial() {
        if let Err(e) = time_and_write(&pool, &cell, &mut plan, &args.out, args.rate) {
            // What was planned is kept.
            plan.save(&args.out).map_err(fail)?;
            return Err(e);
        }
    }
    plan.save(&args.out).map_err(fail)?;
    let kind = request.selector;
    println!("{}", summary(kind.name(), &tour));
    report_problems(kind.name(), &tour);
    let mut partial = plan.partial();
    if args.compare {
        let other = if kind == SelectorKind::RoboTsp { SelectorKind::MinDisplacement } else { SelectorKind::RoboTsp };
        let (_, baseline) = pool.install(|| cell.plan_with_tour(&library, &PlanRequest { selector: other, ..request.clone() }, None, None)).map_err(fail)?;
        println!("{}", summary(other.name(), &baseline));
        report_problems(other.name(), &baseline);
        partial |= baseline.partial();
        let (r, b) = if kind == SelectorKind::RoboTsp { (&tour, &baseline) } else { (&baseline, &tour) };
        println!("Fig. 6: robotsp trajectory = {:.3} × the baseline's; mean d = {:.3} × the baseline's", r.trajectory_length / b.trajectory_length, r.mean_displacement / b.mean_displacement);
    }
    if partial || !plan.valid() {
        return Err(Failure::Partial);
    }
    left_out(&plan)
}

/// `rivet plan --lambda-sweep`: the sweep written to `out`, a table printed.
fn lambda_sweep(pool: &rayon::ThreadPool, cell: &Cell, library: &Library, request: &rivet::pipeline::PlanRequest, lambdas: &[f64], out: &std::path::Path) -> Result<(), Failure> {
    let cache = rivet::plan::SegmentCache::default();
    let sweep = pool
        .install(|| cell.lambda_sweep(library, request, lambdas, Some(&cache), None, &|k, tour| report_problems(&format!("λ = {}", rivet::pipeline::lambda_label(lambdas[k])), tour)))
        .map_err(fail)?;
    let doc = serde_json::json!({"software": {"name": "rivet", "version": env!("CARGO_PKG_VERSION")}, "task": cell.task.source, "lambda_sweep": sweep});
    rivet::output::write_atomically(out, rivet::output::to_json_lines(&doc).as_bytes()).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", out.display())))?;
    print!("{}", rivet::pipeline::render_lambda_sweep(&sweep));
    if sweep.points.iter().any(|p| p.failed_segments > 0 || !p.metrics.valid) {
        return Err(Failure::Partial);
    }
    Ok(())
}

/// Times the plan (its `timing` set) and writes `<PLAN>_trajectory.csv` at `rate` and
/// `<PLAN>_trajectory.json` beside `out`.
fn time_and_write(pool: &rayon::ThreadPool, cell: &Cell, plan: &mut Plan, out: &std::path::Path, rate: f64) -> Result<(), Failure> {
    let (trajectory, timing) = pool.install(|| cell.time_plan(plan)).map_err(fail)?;
    let stem = out.with_extension("");
    let csv = stem.with_file_name(format!("{}_trajectory.csv", stem.file_name().and_then(|n| n.to_str()).unwrap_or("plan")));
    rivet::output::write_atomically(&csv, rivet::pipeline::timed_csv(&cell.task.robot, &trajectory, rate).as_bytes()).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", csv.display())))?;
    let json = csv.with_extension("json");
    rivet::output::write_atomically(&json, serde_json::to_string(&trajectory).expect("serialises").as_bytes()).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", json.display())))?;
    println!(
        "timed: tour {:.2} s (moves {:.2} s, approach {:.2} s, dwell {:.2} s, retreat {:.2} s); largest ratio to a limit at 1 kHz {:.6}; {} and {}",
        timing.total_s,
        timing.move_s,
        timing.approach_s,
        timing.dwell_s,
        timing.retreat_s,
        timing.check.worst(),
        csv.display(),
        json.display()
    );
    plan.timing = Some(timing);
    Ok(())
}

/// Holes without configurations at ω, and holes none of whose configurations can be
/// approached: named on stderr, exit 4.
fn left_out(plan: &Plan) -> Result<(), Failure> {
    for s in plan.skipped.iter().filter(|s| s.reason == NO_CONFIGURATION) {
        eprintln!("hole {} left out: {}", s.hole, s.reason);
    }
    if !plan.skipped.is_empty() {
        return Err(Failure::Incomplete);
    }
    Ok(())
}

pub fn replan(args: ReplanArgs) -> Result<(), Failure> {
    let (pool, _) = thread_pool(args.threads)?;
    let cell = load_cell(args.task.as_ref())?;
    check_writable(&args.out).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", args.out.display())))?;
    let library = read_library(&args.library, &cell, args.configs_per_hole)?;
    let plan = Plan::load(&args.plan).map_err(fail)?;
    if !plan.order.contains(&args.at) {
        return Err(Failure::Usage(anyhow!("--at: hole `{}` is not in the plan `{}`", args.at, args.plan.display())));
    }
    let order = hole_ids(&args.order);
    let started = std::time::Instant::now();
    if args.timed && !(args.rate > 0.0) {
        return Err(Failure::Usage(anyhow!("--rate: expected a positive number of samples per second, found {}", args.rate)));
    }
    let (mut replanned, tour) = pool.install(|| cell.replan_with_tour(&plan, &library, &args.at, &order, None)).map_err(|e| match e {
        rivet::Error::Format(m) => Failure::Failed(anyhow!("{}", m.replace("the plan:", &format!("{}:", args.plan.display())))),
        other => fail(other),
    })?;
    if args.timed && !replanned.partial() {
        if let Err(e) = time_and_write(&pool, &cell, &mut replanned, &args.out, args.rate) {
            replanned.save(&args.out).map_err(fail)?;
            return Err(e);
        }
    }
    replanned.save(&args.out).map_err(fail)?;
    println!("{}  (replanned in {:.3} s)", summary(replanned.selector.name(), &tour), started.elapsed().as_secs_f64());
    report_problems(replanned.selector.name(), &tour);
    if replanned.partial() || !replanned.valid() {
        return Err(Failure::Partial);
    }
    left_out(&replanned)
}
