//! `run.json`: how a run directory was made (command line, resolved config, seeds, program version,
//! machine, start and end times, steps, wall time, exit status), so that every figure can be traced.

use super::write_json_atomic;
use serde::Serialize;
use std::path::Path;
use std::time::{Instant, SystemTime};

/// Program version and the git description of the tree it was built from (when built from a checkout).
pub fn program_version() -> String {
    match option_env!("SHELLCRUSH_GIT_DESCRIBE") {
        Some(g) if !g.is_empty() => format!("{} ({g})", env!("CARGO_PKG_VERSION")),
        _ => env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// `t` as an ISO 8601 UTC time, to the second.
pub fn utc_iso8601(t: SystemTime) -> String {
    let secs = t
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    let s = secs % 86_400;
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        s / 3600,
        s / 60 % 60,
        s % 60
    )
}

/// (year, month, day) of a day count since 1970-01-01 (H. Hinnant's civil-from-days).
pub fn civil_from_days(days: i64) -> (i64, i64, i64) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + i64::from(month <= 2), month, day)
}

/// The record of one run.
#[derive(Debug, Serialize)]
pub struct RunRecord {
    /// The subcommand.
    pub command: String,
    /// The whole command line.
    pub arguments: Vec<String>,
    /// Program version (and git description).
    pub program_version: String,
    /// Logical cores of the machine.
    pub machine_cores: usize,
    /// Worker threads used.
    pub threads: usize,
    /// Host name, when known.
    pub host: Option<String>,
    /// Start, ISO 8601 UTC.
    pub started: String,
    /// End, ISO 8601 UTC.
    pub ended: String,
    /// Wall-clock time, s.
    pub wall_time_s: f64,
    /// Engine steps taken, when the command steps an engine.
    pub steps: Option<u64>,
    /// Peak resident memory of this invocation, bytes (VmHWM of /proc/self/status; None where the
    /// system has no such file).
    pub peak_rss_bytes: Option<u64>,
    /// "ok" or "error".
    pub exit_status: String,
    /// The error, for a failed run.
    pub error: Option<String>,
    /// Every `seed` of the resolved config, by its path (e.g. `links.seed`).
    pub seeds: serde_json::Map<String, serde_json::Value>,
    /// The resolved config (defaults filled in).
    pub config: serde_json::Value,
}

/// Clock of a run, started when the command starts.
pub struct RunClock {
    started: SystemTime,
    timer: Instant,
}

impl Default for RunClock {
    fn default() -> Self {
        Self::start()
    }
}

impl RunClock {
    /// Starts now.
    pub fn start() -> Self {
        Self {
            started: SystemTime::now(),
            timer: Instant::now(),
        }
    }

    /// Writes `dir/run.json` for `command` with `config`, `steps` and the outcome.
    pub fn write<C: Serialize>(
        &self,
        dir: &Path,
        command: &str,
        config: &C,
        steps: Option<u64>,
        outcome: Result<(), &str>,
    ) -> Result<(), String> {
        let config = serde_json::to_value(config).map_err(|e| e.to_string())?;
        let mut seeds = serde_json::Map::new();
        collect_seeds(&config, "", &mut seeds);
        let record = RunRecord {
            command: command.into(),
            // Lossy: a path that is not UTF-8 is recorded with U+FFFD, not a panic at the end of the run.
            arguments: std::env::args_os()
                .map(|a| a.to_string_lossy().into_owned())
                .collect(),
            program_version: program_version(),
            machine_cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            threads: rayon::current_num_threads(),
            host: std::fs::read_to_string("/etc/hostname")
                .ok()
                .map(|h| h.trim().to_string()),
            started: utc_iso8601(self.started),
            ended: utc_iso8601(SystemTime::now()),
            wall_time_s: self.timer.elapsed().as_secs_f64(),
            steps,
            peak_rss_bytes: peak_rss_bytes(),
            exit_status: if outcome.is_ok() { "ok" } else { "error" }.into(),
            error: outcome.err().map(String::from),
            seeds,
            config,
        };
        super::ensure_dir(dir).map_err(|e| e.to_string())?;
        write_json_atomic(&dir.join("run.json"), &record).map_err(|e| e.to_string())
    }
}

/// Peak resident memory of this process so far, bytes (Linux' VmHWM), when the system tells it.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn collect_seeds(
    v: &serde_json::Value,
    path: &str,
    out: &mut serde_json::Map<String, serde_json::Value>,
) {
    if let serde_json::Value::Object(m) = v {
        for (k, x) in m {
            let p = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            if k == "seed" || k.ends_with("_seed") {
                out.insert(p.clone(), x.clone());
            }
            collect_seeds(x, &p, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_are_civil_utc() {
        assert_eq!(civil_from_days(0), (1970, 1, 1));
        // 2000-03-01 is day 11017; 2026-12-12 is day 20799.
        assert_eq!(civil_from_days(11_017), (2000, 3, 1));
        assert_eq!(civil_from_days(20_799), (2026, 12, 12));
        let t = SystemTime::UNIX_EPOCH + std::time::Duration::from_secs(20_799 * 86_400 + 3_723);
        assert_eq!(utc_iso8601(t), "2026-12-12T01:02:03Z");
    }

    #[test]
    fn seeds_are_found_by_path() {
        let v = serde_json::json!({"links": {"seed": 7, "k": 1}, "packing": {"seed": 3}, "x": 1});
        let mut m = serde_json::Map::new();
        collect_seeds(&v, "", &mut m);
        assert_eq!(m.get("links.seed"), Some(&serde_json::json!(7)));
        assert_eq!(m.get("packing.seed"), Some(&serde_json::json!(3)));
        assert_eq!(m.len(), 2);
    }
}
