//! The `tornado-guard` command: parse the command line, set up logging, run.
use clap::Parser;

fn main() -> std::process::ExitCode {
    bound_malloc_arenas();
    let cli = tornado_guard::cli::Cli::parse();
    tornado_guard::cli::run(cli)
}

/// At most two glibc malloc arenas. glibc gives a thread that finds the
/// arenas busy one of its own (up to 8 per core) and hands little of an
/// arena back to the system; the server's threads allocate megabytes per
/// request (records, line statuses), and in the 10-minute soak
/// (`benches/soak.rs`) its resident memory grew with every arena in use:
/// 130 → 312 MB in 4 minutes, ten arenas of 15–38 MB each in
/// /proc/PID/smaps. The same as `MALLOC_ARENA_MAX=2` in the environment
/// (figures in BENCHMARKS.md, "Soak").
fn bound_malloc_arenas() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets a tunable of the allocator; it runs first
    // in main, before any other thread exists.
    unsafe {
        libc::mallopt(libc::M_ARENA_MAX, 2);
    }
}
