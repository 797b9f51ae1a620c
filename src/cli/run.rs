//! `rivet run`: the paper end to end — libraries at three ω, Table I, RoboTSP against the
//! baseline, the sweep over M, one replanning — and the report.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::anyhow;
use clap::Args;
use indicatif::ProgressBar;

use super::args::thread_pool;
use super::check::load_cell;
use super::optimize::{interrupt_flag, progress_bar};
use super::{fail, Failure};
use rivet::ik::Mode;
use rivet::output::check_writable;
use rivet::pipeline::{Observer, StudySettings};
use rivet::Study;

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

/// Stage headers, elapsed times and notes on stderr, Table I on stdout, a progress bar per stage.
struct Terminal {
    bar: Mutex<Option<(String, ProgressBar)>>,
}

impl Terminal {
    fn clear(&self) {
        if let Some((_, bar)) = self.bar.lock().unwrap().take() {
            bar.finish_and_clear();
        }
    }
}

impl Observer for Terminal {
    fn begin(&self, index: usize, count: usize, name: &str) {
        self.clear();
        eprintln!("[{index}/{count}] {name} …");
    }

    fn end(&self, name: &str, seconds: f64) {
        self.clear();
        eprintln!("      {name} done in {seconds:.1} s");
    }

    fn progress(&self, what: &str, done: usize, total: usize) {
        let mut slot = self.bar.lock().unwrap();
        if slot.as_ref().is_none_or(|(w, _)| w != what) {
            if let Some((_, old)) = slot.take() {
                old.finish_and_clear();
            }
            *slot = Some((what.to_string(), progress_bar(total, what.to_string())));
        }
        if let Some((_, bar)) = slot.as_ref() {
            bar.set_position(done as u64);
        }
    }

    fn note(&self, text: &str) {
        match self.bar.lock().unwrap().as_ref() {
            Some((_, bar)) => bar.suspend(|| eprintln!("      {text}")),
            None => eprintln!("      {text}"),
        }
    }

    fn table(&self, text: &str) {
        print!("{text}");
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

pub fn run(args: RunArgs) -> Result<(), Failure> {
    let cell = load_cell(args.task.as_ref())?;
    let (pool, _) = thread_pool(args.threads)?;
    let resuming = args.resume.is_some();
    let out = args.resume.clone().unwrap_or(args.out.clone());
    if resuming && !out.is_dir() {
        return Err(Failure::Usage(anyhow!("--resume: `{}` is not a folder of an earlier run", out.display())));
    }
    if args.configs_per_hole == Some(0) {
        return Err(Failure::Usage(anyhow!("--configs-per-hole: expected at least 1, found 0")));
    }
    prepare_folder(&out, args.force || resuming)?;
    let mode = args.mode.as_deref().map(|name| name.parse::<Mode>().map_err(|m| Failure::Usage(anyhow!("--mode: {m}")))).transpose()?;
    let settings = StudySettings { configs_per_hole: args.configs_per_hole, mode, seed: args.seed, quick: args.quick, resume: resuming };
    let stop = interrupt_flag();
    let terminal = Terminal { bar: Mutex::new(None) };
    let study = pool.install(|| Study::run(&cell, &settings, &out, &terminal, &stop));
    terminal.clear();
    let study = study.map_err(fail)?;
    let r = &study.results;
    let fig6 = &r.fig6;
    eprintln!(
        "\nrobotsp trajectory {:.1} rad = {:.3} × the baseline's {:.1} rad; mean d {:.3} × the baseline's",
        fig6.robotsp.metrics.trajectory_length, fig6.trajectory_ratio, fig6.baseline.metrics.trajectory_length, fig6.displacement_ratio
    );
    let trajectory = match &r.outputs.trajectory_json {
        Some(json) => format!("{}, {json}", r.outputs.trajectory),
        None => r.outputs.trajectory.clone(),
    };
    eprintln!(
        "finished in {:.1} s; outputs in {}/: results.json, {}, {}, {trajectory}, {}",
        r.total_s,
        out.display(),
        r.outputs.libraries.join(", "),
        r.outputs.plans.join(", "),
        r.outputs.report
    );
    if let Some(t) = &r.timing.robotsp {
        eprintln!("robotsp tour: cycle time {:.1} s (moves {:.1} s, approach {:.1} s, dwell {:.1} s, retreat {:.1} s)", t.total_s, t.move_s, t.approach_s, t.dwell_s, t.retreat_s);
    }
    if study.partial {
        eprintln!("some tours have failed segments or motions the final validation rejects: see the plans' `segments` and results.json");
        return Err(Failure::Partial);
    }
    Ok(())
}
