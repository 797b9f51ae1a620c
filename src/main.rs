//! The `rivet` command: parses arguments, runs one command of the library, prints, and chooses
//! the exit code (0 done, 1 failed, 2 command-line misuse).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
