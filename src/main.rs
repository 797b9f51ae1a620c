//! The `rivet` command: parses arguments, runs one command of the library, prints, and chooses
//! the exit code (0 done, 1 failed, 2 command-line misuse).

mod cli;

/// mimalloc: the model's hot paths make many small short-lived allocations, which it serves
/// faster than the system allocator (BENCHMARKS.md).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    without_huge_pages();
    cli::main()
}

/// Linux backs fresh memory with 2 MB transparent huge pages where the system enables them
/// (`always`); the allocator's freed and reused pages then come back as whole huge pages,
/// each zeroed by the kernel. On the default `rivet optimize` that zeroing took 1.2–1.5 s of
/// system time out of 8 (0.2–0.3 s without). Small pages for this process only.
fn without_huge_pages() {
    #[cfg(target_os = "linux")]
    // SAFETY: PR_SET_THP_DISABLE takes integer arguments only and changes no memory.
    unsafe {
        libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0);
    }
}
