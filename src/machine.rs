//! What this machine's cores allow: counts of threads and processes a command line asks for.

/// More worker threads than this per core only slow a run down (and thousands exhaust the machine).
pub const MAX_THREADS_PER_CORE: usize = 4;

/// The most threads (or processes) a count of them may ask for on this machine: `what` (`--threads N`,
/// `--thread-counts`, `--jobs`) beyond it is refused naming it.
pub fn check_thread_count(what: &str, n: usize) -> Result<(), String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if n > MAX_THREADS_PER_CORE * cores {
        return Err(format!(
            "{what} {n} is more than {MAX_THREADS_PER_CORE} per core of the {cores} cores available: use at most {}",
            MAX_THREADS_PER_CORE * cores
        ));
    }
    Ok(())
}
