//! The status of a long run: a progress bar on a terminal, otherwise a one-line log record on stderr
//! every [`LOG_EVERY_S`] seconds, so that piped and batch runs stay quiet and outputs stay clean.

use indicatif::{ProgressBar, ProgressStyle};
use std::time::Instant;

/// Without a terminal, a log record goes to stderr this often (s of wall time).
pub const LOG_EVERY_S: u64 = 60;
/// With `--verbose`, this often.
pub const VERBOSE_LOG_EVERY_S: u64 = 10;

/// What long runs show while they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgressMode {
    /// A bar on a terminal, a log record every [`LOG_EVERY_S`] otherwise.
    Auto,
    /// Nothing (`--quiet`).
    Quiet,
    /// Log records every [`VERBOSE_LOG_EVERY_S`], no bar (`--verbose`).
    Verbose,
}

static MODE: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

/// Sets the mode for the whole process (the command line's `--quiet` / `--verbose`).
pub fn set_progress_mode(mode: ProgressMode) {
    MODE.store(mode as u8, std::sync::atomic::Ordering::Relaxed);
}

/// The process's mode.
pub fn progress_mode() -> ProgressMode {
    match MODE.load(std::sync::atomic::Ordering::Relaxed) {
        1 => ProgressMode::Quiet,
        2 => ProgressMode::Verbose,
        _ => ProgressMode::Auto,
    }
}

/// Progress bar or periodic log lines.
pub struct StatusLine {
    bar: ProgressBar,
    terminal: bool,
    every: Option<u64>,
    last_log: Instant,
    prefix: String,
}

impl StatusLine {
    /// A bar of `length` positions on a terminal (`terminal` true), log records prefixed by `prefix`
    /// otherwise. `template` is indicatif's.
    pub fn new(terminal: bool, length: Option<u64>, template: &str, prefix: &str) -> Self {
        let (terminal, every) = match progress_mode() {
            ProgressMode::Auto => (terminal, Some(LOG_EVERY_S)),
            ProgressMode::Quiet => (false, None),
            ProgressMode::Verbose => (false, Some(VERBOSE_LOG_EVERY_S)),
        };
        let bar = match (terminal, length) {
            (false, _) => ProgressBar::hidden(),
            (true, Some(n)) => ProgressBar::new(n),
            (true, None) => ProgressBar::new_spinner(),
        };
        bar.set_style(ProgressStyle::with_template(template).expect("template"));
        Self {
            bar,
            terminal,
            every,
            last_log: Instant::now(),
            prefix: prefix.to_string(),
        }
    }

    /// Shows `line` (and `position`, for a bar).
    pub fn update(&mut self, line: String, position: Option<u64>) {
        if self.terminal {
            if let Some(p) = position {
                self.bar.set_position(p);
            }
            self.bar.set_message(line);
            self.bar.tick();
        } else if self
            .every
            .is_some_and(|e| self.last_log.elapsed().as_secs() >= e)
        {
            eprintln!("{}{line}", self.prefix);
            self.last_log = Instant::now();
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
