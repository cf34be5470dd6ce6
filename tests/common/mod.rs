//! Helpers shared by the command-line tests.

// Each test crate uses its own subset of the helpers.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::Path;
use std::process::{Command, Output};

/// The shellcrush binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_shellcrush"))
}

/// Exited with status 0 (else fails showing stderr).
pub fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Exits non-zero with exactly one line on stderr that contains every `needle`.
pub fn assert_one_line_error(out: &Output, needles: &[&str]) {
    assert!(!out.status.success(), "expected failure, got success");
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected one line, got: {err}");
    for n in needles {
        assert!(
            lines[0].contains(n),
            "'{}' does not mention '{n}'",
            lines[0]
        );
    }
}

/// Runs `shellcrush COMMAND DIR/config.toml [extra...] --out DIR/out` with `toml` written to the config.
pub fn run_in(dir: &Path, command: &str, toml: &str, extra: &[&OsStr]) -> Output {
    let cfg = dir.join("config.toml");
    std::fs::write(&cfg, toml).unwrap();
    bin()
        .arg(command)
        .arg(&cfg)
        .args(extra)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap()
}
