//! Command-line interface: argument definitions and the mapping of errors to exit codes.

mod args;
mod check;
mod inspect;
mod json;
mod optimize;
mod plan;
mod run;
mod serve;
mod show;

use std::process::ExitCode;

use clap::Parser;

/// How a command failed: misuse of the command line (exit 2) or a failure (exit 1).
pub enum Failure {
    Usage(anyhow::Error),
    Failed(anyhow::Error),
    /// Stopped by Ctrl-C; what was finished is saved (exit 130).
    Interrupted,
    /// A plan with failed segments, written with the rest (exit 3).
    Partial,
    /// Some holes have no configuration (optimize) or were left out (plan): written, exit 4.
    Incomplete,
    /// `rivet check` found something invalid (exit 5).
    Invalid,
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Failed(e.into())
    }
}

/// The library's error as the command line says it: a wrong argument names its flag (exit 2).
pub fn fail(e: rivet::Error) -> Failure {
    match e {
        rivet::Error::Invalid { field, message } => Failure::Usage(anyhow::anyhow!("--{}: {message}", field.replace('_', "-"))),
        rivet::Error::Interrupted => Failure::Interrupted,
        other => Failure::Failed(anyhow::Error::new(other)),
    }
}

#[derive(Parser)]
#[command(name = "rivet", version, about = "Vibration-aware configurations and task planning for robotic riveting")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// The paper end to end: libraries at three ω, Table I, RoboTSP against the baseline, the
    /// sweep over M, one replanning, and report.html.
    Run(run::RunArgs),
    /// Kinematics, mass matrix, natural frequencies and tip displacement of configurations.
    Inspect(inspect::InspectArgs),
    /// Collision check of configurations or a joint path against the task's structure.
    Check(check::CheckArgs),
    /// Vibration-optimal configurations for every hole: the library.
    Optimize(optimize::OptimizeArgs),
    /// Table I (median reduction per group and ω) of a saved library.
    Table(optimize::TableArgs),
    /// Operations on libraries: `merge` the shards of a run.
    Library(optimize::LibraryArgs),
    /// Order, configuration per hole (RoboTSP) and collision-free motion through them.
    Plan(plan::PlanArgs),
    /// Re-select and replan the remaining holes from the hole the robot is at.
    Replan(plan::ReplanArgs),
    /// A picture of the cell (structure, holes with ids and normals, the robot) from three
    /// standard views and a free one, before any optimisation.
    Show(show::ShowArgs),
    /// The operator's station: a local web page and JSON API that replan the tour from the
    /// robot's position after every action (next hole, new order, done, skip, selector, λ).
    Serve(serve::ServeArgs),
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Check(args) => check::run(args),
        Command::Optimize(args) => optimize::run(args),
        Command::Table(args) => optimize::table(args),
        Command::Library(args) => optimize::library(args),
        Command::Plan(args) => plan::run(args),
        Command::Replan(args) => plan::replan(args),
        Command::Show(args) => show::run(args),
        Command::Serve(args) => serve::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(e)) => {
            eprintln!("error: {}", chain(&e));
            eprintln!("\nFor more information, try '--help'.");
            ExitCode::from(2)
        }
        Err(Failure::Failed(e)) => {
            eprintln!("error: {}", chain(&e));
            ExitCode::from(1)
        }
        Err(Failure::Interrupted) => ExitCode::from(130),
        Err(Failure::Partial) => ExitCode::from(3),
        Err(Failure::Incomplete) => ExitCode::from(4),
        Err(Failure::Invalid) => ExitCode::from(5),
    }
}

/// `outer: cause: cause`, the whole chain on one line.
fn chain(e: &anyhow::Error) -> String {
    e.chain().map(ToString::to_string).collect::<Vec<_>>().join(": ")
}
