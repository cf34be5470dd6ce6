//! `batch --emit slurm`: a Slurm job array with one task per run, each task calling this program on the
//! same sweep for its run (`batch SWEEP --out OUT --run-index $SLURM_ARRAY_TASK_ID`, with the same
//! finished/resume logic), and a job that collects the summary once every task has ended.

use super::plan::Plan;
use super::sweep::SlurmConfig;
use std::path::{Path, PathBuf};

/// Time limit of a task when `[slurm]` gives none.
const DEFAULT_TIME: &str = "24:00:00";
/// Time limit of the summary job.
const SUMMARY_TIME: &str = "00:30:00";

/// Quotes `s` for a POSIX shell.
fn quoted(s: &Path) -> String {
    format!("'{}'", s.display().to_string().replace('\'', r"'\''"))
}

/// The path from the current directory, so that tasks run from any directory.
fn absolute(p: &Path) -> Result<PathBuf, String> {
    std::path::absolute(p).map_err(|e| format!("{}: {e}", p.display()))
}

impl SlurmConfig {
    /// The `#SBATCH` lines shared by the array and the summary job; every value must be one line.
    fn common_lines(&self, origin: &str) -> Result<Vec<String>, String> {
        let mut lines = Vec::new();
        for (name, v) in [
            ("partition", &self.partition),
            ("account", &self.account),
            ("mem", &self.mem),
        ] {
            if let Some(v) = v {
                one_line(origin, name, v)?;
                lines.push(format!("#SBATCH --{name}={v}"));
            }
        }
        for v in &self.extra {
            one_line(origin, "extra", v)?;
            let v = v.trim();
            lines.push(if v.starts_with("#SBATCH") {
                v.to_string()
            } else {
                format!("#SBATCH {v}")
            });
        }
        Ok(lines)
    }
}

fn one_line(origin: &str, name: &str, v: &str) -> Result<(), String> {
    if v.contains('\n') || v.trim().is_empty() {
        return Err(format!(
            "{origin}: slurm.{name} = {v:?} must be one non-empty line"
        ));
    }
    Ok(())
}

/// Writes OUT/batch.slurm (the array, at most `throttle` tasks at a time) and OUT/summarize.slurm
/// with the resources `s` (the sweep file's `[slurm]`); returns their paths. `exe` is the program the
/// tasks call.
pub fn emit(
    plan: &Plan,
    s: &SlurmConfig,
    exe: &Path,
    throttle: usize,
) -> Result<[PathBuf; 2], String> {
    let origin = &plan.origin;
    let time = s.time.as_deref().unwrap_or(DEFAULT_TIME);
    one_line(origin, "time", time)?;
    let stem = plan.sweep.file_stem().unwrap_or_default().to_string_lossy();
    let name = s
        .job_name
        .clone()
        .unwrap_or_else(|| format!("shellcrush-{stem}"));
    one_line(origin, "job_name", &name)?;
    let cpus = s.cpus_per_task.unwrap_or(plan.threads_per_run);
    if cpus == 0 {
        return Err(format!("{origin}: slurm.cpus_per_task = 0: give 1 or more"));
    }
    let (exe, sweep, out) = (absolute(exe)?, absolute(&plan.sweep)?, absolute(&plan.out)?);
    let logs = out.join("slurm");
    crate::io::ensure_dir(&logs).map_err(|e| e.to_string())?;
    let common = s.common_lines(origin)?.join("\n");
    let batch = |extra: &str| {
        format!(
            "{} batch {} --out {}{extra}",
            quoted(&exe),
            quoted(&sweep),
            quoted(&out)
        )
    };
    let array_path = out.join("batch.slurm");
    let summary_path = out.join("summarize.slurm");
    let n = plan.runs.len();
    let array = format!(
        "#!/bin/bash
# Slurm job array of the sweep {sweep}: one task per run ({n} runs), at most {throttle} at a time.
# Submit it, then the summary once every task has ended:
#   jid=$(sbatch --parsable {array}) && sbatch --dependency=afterany:$jid {summary}
# A task that failed or hit its time limit is taken up again by submitting the array again: finished
# runs are skipped, an oedometer or deposit stage resumes from its checkpoint.
#SBATCH --job-name={name}
#SBATCH --array=0-{last}%{throttle}
#SBATCH --ntasks=1
#SBATCH --cpus-per-task={cpus}
#SBATCH --time={time}
#SBATCH --output={logs}/%A_%a.out
{common}
set -eu
exec {command}
",
        sweep = sweep.display(),
        array = quoted(&array_path),
        summary = quoted(&summary_path),
        last = n - 1,
        logs = logs.display(),
        command = batch(" --run-index \"$SLURM_ARRAY_TASK_ID\""),
    );
    let summary = format!(
        "#!/bin/bash
# Collects the summary of the sweep {sweep} (OUT/summary.csv, OUT/overlay*, OUT/batch.json) once the
# array of batch.slurm has ended (submit it with --dependency=afterany:<array job id>).
#SBATCH --job-name={name}-summary
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time={SUMMARY_TIME}
#SBATCH --output={logs}/summary_%j.out
{common}
set -eu
exec {command}
",
        sweep = sweep.display(),
        logs = logs.display(),
        command = batch(" --summarize"),
    );
    for (path, text) in [(&array_path, array), (&summary_path, summary)] {
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    Ok([array_path, summary_path])
}
