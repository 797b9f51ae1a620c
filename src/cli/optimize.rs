//! `rivet optimize` and `rivet table`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::anyhow;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::args::{float_list, thread_pool, FloatList};
use super::check::load_cell;
use super::{fail, Failure};
use rivet::ik::Mode;
use rivet::output::check_writable;
use rivet::pipeline::{render_table, HoleSelection, OptimizeRequest};
use rivet::vibration::Metric;
use rivet::Library;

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
    /// Relative band b: d is the worst displacement over ω' ∈ [ω(1 − b), ω(1 + b)], 0 ≤ b < 1
    /// [default: the task's omega_band, 0].
    #[arg(long, value_name = "b", value_parser = super::args::finite, allow_hyphen_values = true)]
    omega_band: Option<f64>,
    /// With `--mode faithful`: keep Adam's After as it ends, without the final exact projection,
    /// and report each configuration's pose error (the paper's method with the pose error it
    /// tolerates; such a library is for Table I, not for planning).
    #[arg(long)]
    soft_poses: bool,
    /// rad: d is the largest over the hole's manifold within this distance, so that broad
    /// floors are preferred to needles [default: the task's robust_radius, 0].
    #[arg(long, value_name = "r", value_parser = super::args::finite, allow_hyphen_values = true)]
    robust_radius: Option<f64>,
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
    /// Only holes A..B of the task (0-based, B excluded): a shard of a run over several
    /// machines, merged with `rivet library merge` into the one run's library, bit for bit.
    #[arg(long, value_name = "A..B", value_parser = hole_range, conflicts_with = "shard")]
    holes: Option<HoleSelection>,
    /// Only shard i of n (0-based) of the task's holes: holes ⌊i·N/n⌋..⌊(i+1)·N/n⌋.
    #[arg(long, value_name = "i/n", value_parser = shard)]
    shard: Option<HoleSelection>,
}

fn hole_range(text: &str) -> Result<HoleSelection, String> {
    match text.parse::<HoleSelection>()? {
        range @ HoleSelection::Range(_) => Ok(range),
        HoleSelection::Shard { .. } => Err(format!("`{text}`: expected A..B (use --shard for i/n)")),
    }
}

fn shard(text: &str) -> Result<HoleSelection, String> {
    match text.parse::<HoleSelection>()? {
        shard @ HoleSelection::Shard { .. } => Ok(shard),
        HoleSelection::Range(_) => Err(format!("`{text}`: expected i/n (use --holes for A..B)")),
    }
}

#[derive(Args)]
pub struct LibraryArgs {
    #[command(subcommand)]
    command: LibraryCommand,
}

#[derive(clap::Subcommand)]
enum LibraryCommand {
    /// Merges the libraries of a run's shards (`rivet optimize --holes`/`--shard`) into the
    /// library of one run: the same task and settings, no hole twice, a contiguous range.
    Merge {
        /// The shards' libraries, in any order.
        #[arg(required = true, value_name = "LIBRARY.json")]
        libraries: Vec<PathBuf>,
        /// The merged library.
        #[arg(long, value_name = "LIBRARY.json")]
        out: PathBuf,
    },
}

pub fn library(args: LibraryArgs) -> Result<(), Failure> {
    match args.command {
        LibraryCommand::Merge { libraries, out } => {
            check_writable(&out).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", out.display())))?;
            let parts = libraries.iter().map(|p| Library::load(p)).collect::<Result<Vec<_>, _>>().map_err(fail)?;
            let merged = Library::merge(&parts).map_err(fail)?;
            merged.save(&out).map_err(fail)?;
            let range = merged.range();
            let whole = if merged.settings.shard.is_none() { "every hole of the task".to_string() } else { format!("holes {range} of {}", merged.settings.hole_ids.len()) };
            println!("{} libraries merged: {} holes ({whole}); library: {}", parts.len(), merged.holes.len(), out.display());
            Ok(())
        }
    }
}

pub fn run(args: OptimizeArgs) -> Result<(), Failure> {
    let cell = load_cell(args.task.as_ref())?;
    let task = &cell.task;
    let mut request = OptimizeRequest::of_task(task);
    if let Some(m) = args.configs_per_hole {
        request.configs_per_hole = m;
    }
    if let Some(w) = args.omega {
        request.omegas = w.0;
    }
    if let Some(name) = args.mode.as_deref() {
        request.mode = name.parse::<Mode>().map_err(|m| Failure::Usage(anyhow!("--mode: {m}")))?;
    }
    match args.metric.as_deref() {
        Some("peak") => request.metric = Metric::Peak,
        Some(_) => request.metric = Metric::Impact,
        None => {}
    }
    if let Some(seed) = args.seed {
        request.seed = seed;
    }
    if args.soft_poses {
        if request.mode != Mode::Faithful {
            return Err(Failure::Usage(anyhow!("--soft-poses: soft poses are faithful mode's (the authors' Adam without the final projection); add --mode faithful")));
        }
        request.soft_poses = true;
    }
    if let Some(r) = args.robust_radius {
        rivet::ik::check_radius(r).map_err(|m| Failure::Usage(anyhow!("--robust-radius: {m}")))?;
        request.robust_radius = r;
    }
    if let Some(b) = args.omega_band {
        rivet::vibration::check_band(b).map_err(|m| Failure::Usage(anyhow!("--omega-band: {m}")))?;
        request.omega_band = b;
    }
    request.holes = args.holes.or(args.shard);
    let range = cell.hole_range(&request).map_err(fail)?;
    check_writable(&args.out).map_err(|e| Failure::Failed(anyhow!("cannot write `{}`: {e}", args.out.display())))?;
    let resume = args.resume.as_deref().map(Library::load).transpose().map_err(fail)?;
    let (pool, threads) = thread_pool(args.threads)?;
    let stop = interrupt_flag();
    let bar = progress_bar(range.len(), format!("optimize ({}, M = {}, ω = {:?})", request.mode.name(), request.configs_per_hole, request.omegas));
    let library = pool.install(|| cell.optimize(&request, resume.as_ref(), &|done, _| bar.set_position(done as u64), &stop)).map_err(fail)?;
    bar.finish_and_clear();
    library.save(&args.out).map_err(fail)?;
    print!("{}", render_table(&library.holes, rivet::task::is_default_panel(&rivet::task::fingerprint(task))));
    if request.soft_poses {
        print!("{}", rivet::pipeline::render_pose_errors(&library.holes));
    }
    let short = library.short_holes();
    if !short.is_empty() {
        let listed: Vec<String> = short.iter().take(8).map(|(id, omega, n)| format!("{id} {n} at ω = {}", rivet::ik::omega_key(*omega))).collect();
        let more = if short.len() > 8 { format!(", and {} more", short.len() - 8) } else { String::new() };
        println!(
            "{} hole–ω pairs hold fewer than M = {} distinct configurations (their manifold holds no more; kept as found, not padded): {}{more}",
            short.len(),
            request.configs_per_hole,
            listed.join(", ")
        );
    }
    // Holes without configurations, explained by the reachability pre-check.
    let unreachable = cell.explain_unreachable(&library, 200);
    if !unreachable.is_empty() {
        let lines: Vec<String> = unreachable.iter().map(|(id, why)| format!("  {id}: {why}")).collect();
        eprintln!("{} of {} holes without a configuration:\n{}", unreachable.len(), library.holes.len(), lines.join("\n"));
    }
    println!(
        "{} holes in {:.1} s ({threads} threads), {:.0} evaluations per kept configuration; library: {}",
        library.holes.len(),
        library.timing.total_s,
        library.timing.evaluations_per_configuration,
        args.out.display()
    );
    let missing = cell.missing_holes(&library);
    if !missing.is_empty() {
        let shown = args.out.display();
        eprintln!("interrupted: {} of {} holes saved in {shown}; continue with --resume {shown}", library.holes.len(), range.len());
        return Err(Failure::Interrupted);
    }
    if !library.holes.is_empty() && unreachable.len() == library.holes.len() {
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

#[derive(Args)]
pub struct TableArgs {
    /// A library written by `rivet optimize`.
    library: PathBuf,
}

pub fn table(args: TableArgs) -> Result<(), Failure> {
    let library = Library::load(&args.library).map_err(fail)?;
    let print = library.settings.fingerprint.clone().unwrap_or_default();
    print!("{}", render_table(&library.holes, rivet::task::is_default_panel(&print)));
    Ok(())
}
