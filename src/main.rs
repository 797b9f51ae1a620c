//! The `rivet` command: parses arguments, runs one command of the library, prints, and chooses
//! the exit code (0 done, 1 failed, 2 command-line misuse).

mod cli;

/// mimalloc: the model's hot paths make many small short-lived allocations, which it serves
/// faster than the system allocator (BENCHMARKS.md).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    cli::main()
}
