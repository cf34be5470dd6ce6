//! The status of a long run: a progress bar on a terminal, otherwise a one-line log record on stderr
//! every [`LOG_EVERY_S`] seconds, so that piped and batch runs stay quiet and outputs stay clean.

use indicatif::{ProgressBar, ProgressStyle};
use std::time::Instant;

/// Without a terminal, a log record goes to stderr this often (s of wall time).
pub const LOG_EVERY_S: u64 = 60;

/// Progress bar or periodic log lines.
pub struct StatusLine {
    bar: ProgressBar,
    terminal: bool,
    last_log: Instant,
    prefix: &'static str,
}

impl StatusLine {
    /// A bar of `length` positions on a terminal (`terminal` true), log records prefixed by `prefix`
    /// otherwise. `template` is indicatif's.
    pub fn new(terminal: bool, length: Option<u64>, template: &str, prefix: &'static str) -> Self {
        let bar = match (terminal, length) {
            (false, _) => ProgressBar::hidden(),
            (true, Some(n)) => ProgressBar::new(n),
            (true, None) => ProgressBar::new_spinner(),
        };
        bar.set_style(ProgressStyle::with_template(template).expect("template"));
        Self {
            bar,
            terminal,
            last_log: Instant::now(),
            prefix,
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
        } else if self.last_log.elapsed().as_secs() >= LOG_EVERY_S {
            eprintln!("{}{line}", self.prefix);
            self.last_log = Instant::now();
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
