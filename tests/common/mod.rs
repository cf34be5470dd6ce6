//! Helpers shared by the command-line tests.

// Each test crate uses its own subset of the helpers.
#![allow(dead_code)]

use shellcrush::engine::EngineState;
use shellcrush::engine::state::BodyState;
use shellcrush::geometry::TubeGeometry;
use shellcrush::io::Sample;
use shellcrush::io::sample::{SAMPLE_FORMAT, SAMPLE_VERSION};
use shellcrush::math::{DQuat, DVec3};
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
    // A huge value is written as 1e308, not as its 309 digits.
    let longest_digits = lines[0]
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(
        longest_digits <= 20,
        "a number of {longest_digits} digits in: {}",
        lines[0]
    );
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

/// A PNG file of `size` pixels (signature and IHDR).
pub fn assert_png(path: &Path, size: (u32, u32)) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        b.len() > 33 && b.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{}: not a PNG",
        path.display()
    );
    assert_eq!(&b[12..16], b"IHDR", "{}", path.display());
    let be = |k: usize| u32::from_be_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
    assert_eq!((be(16), be(20)), size, "{}", path.display());
}

/// An SVG document of `size` pixels.
pub fn assert_svg(path: &Path, size: (u32, u32)) {
    let s = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        s.trim_start().starts_with("<svg"),
        "{}: not an SVG",
        path.display()
    );
    assert!(
        s.contains(&format!("width=\"{}\"", size.0))
            && s.contains(&format!("height=\"{}\"", size.1)),
        "{}: not {size:?}",
        path.display()
    );
    assert!(
        s.trim_end().ends_with("</svg>"),
        "{}: truncated",
        path.display()
    );
}

/// Both renderings of figure `name` in `dir/plots`, at the figures' size.
pub fn assert_figure(dir: &Path, name: &str) {
    let plots = dir.join("plots");
    assert_png(&plots.join(format!("{name}.png")), (900, 600));
    assert_svg(&plots.join(format!("{name}.svg")), (900, 600));
}

/// A sample of rigid tubes of `tube` at `poses` (centre, rotation of the tube frame), links and contacts
/// empty: what `voxelize` and `import-shells` need.
pub fn sample_of(tube: &TubeGeometry, poses: &[(DVec3, DQuat)]) -> Sample {
    let tube = tube.clone();
    let body = tube.sector_body().unwrap();
    let placements = tube.placements(&body, 0.0);
    let bodies = poses
        .iter()
        .flat_map(|&(c, q)| {
            placements.iter().map(move |p| BodyState {
                position: c + q * p.position,
                orientation: (q * p.orientation).normalize(),
                velocity: DVec3::ZERO,
                angular_momentum: DVec3::ZERO,
                force: DVec3::ZERO,
                torque: DVec3::ZERO,
            })
        })
        .collect();
    Sample {
        format: SAMPLE_FORMAT.into(),
        version: SAMPLE_VERSION,
        tube,
        cell: None,
        walls: Vec::new(),
        sector_mass: None,
        n_tubes: poses.len(),
        provenance: serde_json::Value::Null,
        state: EngineState {
            time: 0.0,
            steps: 0,
            bodies,
            broken_at: Vec::new(),
            links: Vec::new(),
            contacts: Vec::new(),
            walls: Vec::new(),
            wall_contacts: Vec::new(),
            neighbours: None,
        },
    }
}

/// The checkpoint of the oedometer run in `dir`, as a JSON value (to inspect or spoil it).
pub fn read_checkpoint(dir: &Path) -> serde_json::Value {
    shellcrush::io::read_compressed_or_json(
        &dir.join(shellcrush::protocols::oedometer::CHECKPOINT_FILE),
    )
    .unwrap()
}

/// Writes `v` as the checkpoint of the oedometer run in `dir`.
pub fn write_checkpoint(dir: &Path, v: &serde_json::Value) {
    shellcrush::io::write_compressed_atomic(
        &dir.join(shellcrush::protocols::oedometer::CHECKPOINT_FILE),
        v,
    )
    .unwrap()
}
