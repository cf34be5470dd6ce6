fn main() {
    // Rust ignores SIGPIPE, so `shellcrush urc | head -1` would panic on the next print; a command-line
    // tool should end quietly when its reader goes away, as other Unix tools do.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of one signal before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // A stdout that cannot be written (a full disk, /dev/full) makes `println!` panic: end with one
    // line and status 1 instead of a backtrace. Every other panic keeps the default report.
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") {
            eprintln!("error: {msg}: give a standard output that can be written");
            std::process::exit(1);
        }
        report(info);
    }));
    if let Err(msg) = shellcrush::cli::run() {
        eprintln!("error: {}", printable(&msg));
        std::process::exit(1);
    }
}

/// The longest error line printed, characters: a message echoing a 10 MB value is cut there.
const MAX_ERROR_CHARS: usize = 2000;

/// `msg` readable: control characters (a NUL inside an echoed value) escaped but the newline that
/// puts clap's usage line under a refused command line, and cut at [`MAX_ERROR_CHARS`].
fn printable(msg: &str) -> String {
    let mut out = String::new();
    for (n, c) in msg.chars().enumerate() {
        if n == MAX_ERROR_CHARS {
            out.push_str("... (cut)");
            break;
        }
        if c.is_control() && c != '\n' {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}
