//! `rivet show`: a picture of the cell before any optimisation.

use std::path::PathBuf;

use anyhow::{anyhow, Context};
use clap::Args;

use super::args::{float_list, FloatList};
use super::check::load_task;
use super::Failure;
use rivet::output::write_atomically;
use rivet::report::show::{cell_html, cell_svg};

#[derive(Args)]
pub struct ShowArgs {
    /// Task file (TOML) [default: the embedded Panda with bar and the 64-hole panel].
    #[arg(long, value_name = "T")]
    task: Option<PathBuf>,
    /// The robot's configuration [default: the task's start, else the middle of every joint's range].
    #[arg(long, value_name = "q1,…", value_parser = float_list, allow_hyphen_values = true)]
    q: Option<FloatList>,
    /// Output: `.svg` (the four views) or `.html` (a page holding them).
    #[arg(long, value_name = "cell.svg|cell.html")]
    out: PathBuf,
}

pub fn run(args: ShowArgs) -> Result<(), Failure> {
    let html = match args.out.extension().and_then(|e| e.to_str()) {
        Some("svg") => false,
        Some("html") => true,
        _ => return Err(Failure::Usage(anyhow!("--out: expected a file ending in .svg or .html, found `{}`", args.out.display()))),
    };
    let task = load_task(args.task.as_ref())?;
    let q = match args.q.map(|l| l.0).or(task.plan.start.clone()) {
        Some(q) => {
            task.robot.check_within_limits(&q).map_err(|e| Failure::Usage(anyhow!("--q: {e}")))?;
            q
        }
        None => task.robot.joints.iter().map(|j| if j.lower.is_finite() && j.upper.is_finite() { (j.lower + j.upper) / 2.0 } else { 0.0 }).collect(),
    };
    let svg = cell_svg(&task.robot, &task.scene, &q).with_context(|| format!("{}: geometry for the pictures", task.source))?;
    let text = if html { cell_html(&format!("rivet show — {} with {}", task.scene.name, task.robot.name), &svg) } else { svg };
    write_atomically(&args.out, text.as_bytes()).with_context(|| format!("cannot write `{}`", args.out.display()))?;
    println!("{}: {} holes, {} obstacles, 4 views", args.out.display(), task.scene.holes.len(), task.scene.obstacles.len());
    Ok(())
}
