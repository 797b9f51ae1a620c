//! Command-line interface: argument definitions and the mapping of errors to exit codes.

mod args;
mod check;
mod inspect;
mod json;

use std::process::ExitCode;

use clap::Parser;

/// How a command failed: misuse of the command line (exit 2) or a failure (exit 1).
pub enum Failure {
    Usage(anyhow::Error),
    Failed(anyhow::Error),
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Failed(e.into())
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
    /// Kinematics, mass matrix, natural frequencies and tip displacement of configurations.
    Inspect(inspect::InspectArgs),
    /// Collision check of configurations or a joint path against the task's structure.
    Check(check::CheckArgs),
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(args) => inspect::run(args),
        Command::Check(args) => check::run(args),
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
    }
}

/// `outer: cause: cause`, the whole chain on one line.
fn chain(e: &anyhow::Error) -> String {
    e.chain().map(ToString::to_string).collect::<Vec<_>>().join(": ")
}
