fn main() {
    // Rust ignores SIGPIPE, so `shellcrush urc | head -1` would panic on the next print; a command-line
    // tool should end quietly when its reader goes away, as other Unix tools do.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of one signal before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    if let Err(msg) = shellcrush::cli::run() {
        eprintln!("error: {msg}");
        std::process::exit(1);
    }
}
