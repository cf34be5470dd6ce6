//! Runs the runs as child processes of this same program, at most `jobs` at a time: each stage's
//! stdout and stderr appended to OUT/runs/<id>/<stage dir>/stdout.log and stderr.log, the running
//! child's pid in OUT/runs/<id>/pid, the run's state saved at every start and end. A stage that fails
//! or is killed ends its run (reported in its state); the others go on.

use super::plan::{Plan, RunPlan};
use super::state::{Attempt, BatchState, RunState, Status};
use crate::io::run_record::utc_iso8601;
use std::collections::VecDeque;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ExitStatus, Stdio};
use std::time::{Duration, Instant, SystemTime};

/// How often the children are polled.
const POLL: Duration = Duration::from_millis(50);

/// A running stage.
struct Active {
    run: usize,
    child: Child,
    started: Instant,
}

/// What the runner needs besides the plan.
pub struct Runner<'a> {
    /// The sweep.
    pub plan: &'a Plan,
    /// The program the children run (this one).
    pub exe: PathBuf,
    /// Children run with `--quiet` (else `--verbose`: a log record every 10 s); this batch prints
    /// nothing either.
    pub quiet: bool,
    /// Rewrite OUT/batch.json at every change (not in a one-run Slurm task, whose siblings run at the
    /// same time).
    pub write_batch: bool,
}

impl Runner<'_> {
    /// Runs the unfinished runs among `selection`, `jobs` at a time, updating `states`. Errors are
    /// those of the batch itself (files it cannot write, a child it cannot start); failed runs are
    /// only recorded.
    pub fn run(
        &self,
        states: &mut [RunState],
        selection: &[usize],
        jobs: usize,
    ) -> Result<(), String> {
        let mut queue: VecDeque<usize> = selection
            .iter()
            .copied()
            .filter(|&i| states[i].status != Status::Done)
            .collect();
        self.say(&format!(
            "batch: {} of {} runs to run, {jobs} at a time, {} thread(s) each -> {}",
            queue.len(),
            selection.len(),
            self.plan.threads_per_run,
            self.plan.out.display()
        ));
        let mut active: Vec<Active> = Vec::new();
        loop {
            while active.len() < jobs
                && let Some(i) = queue.pop_front()
            {
                active.push(self.start(i, &mut states[i])?);
                self.record(states)?;
            }
            if active.is_empty() {
                return Ok(());
            }
            std::thread::sleep(POLL);
            let mut k = 0;
            while k < active.len() {
                let a = &mut active[k];
                let Some(status) = a.child.try_wait().map_err(|e| e.to_string())? else {
                    k += 1;
                    continue;
                };
                let (i, elapsed) = (a.run, a.started.elapsed().as_secs_f64());
                active.swap_remove(k);
                let run = &self.plan.runs[i];
                let state = &mut states[i];
                let stage = &run.stages[state.stages_done];
                let exit = describe(status, &stage.dir);
                let attempt = state
                    .attempts
                    .last_mut()
                    .expect("a started stage has an attempt");
                attempt.wall_time_s = Some(elapsed);
                attempt.exit = Some(exit.clone());
                state.wall_time_s += elapsed;
                let _ = std::fs::remove_file(run.dir.join("pid"));
                if status.success() {
                    state.stages_done += 1;
                    if state.stages_done == run.stages.len() {
                        state.status = Status::Done;
                        state.save(run)?;
                        self.say(&format!("{}: done ({:.1} s)", run.id, state.wall_time_s));
                    } else {
                        active.push(self.start(i, state)?);
                    }
                } else {
                    state.status = Status::Failed;
                    state.save(run)?;
                    self.say(&format!("{}: FAILED: {exit}", run.id));
                }
                self.record(states)?;
            }
        }
    }

    /// Starts the run's next stage: resumed from its checkpoint when it has one, else from scratch.
    fn start(&self, i: usize, state: &mut RunState) -> Result<Active, String> {
        let run = &self.plan.runs[i];
        let stage = &run.stages[state.stages_done];
        let resume = stage.resumable();
        crate::io::ensure_dir(&stage.dir).map_err(|e| e.to_string())?;
        let started = utc_iso8601(SystemTime::now());
        let how = if resume {
            "resumed from its checkpoint"
        } else {
            "from scratch"
        };
        let attempt = next_attempt(&state.attempts, stage.protocol.name());
        let header = format!(
            "== {} attempt {attempt} of run {}, {how}, {started} ==\n",
            stage.protocol.name(),
            run.id
        );
        let stdout = log(&stage.dir.join("stdout.log"), &header)?;
        let stderr = log(&stage.dir.join("stderr.log"), &header)?;
        let child = stage
            .command(&self.exe, self.plan.threads_per_run, self.quiet, resume)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(stderr)
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", self.exe.display()))?;
        let pid = child.id();
        write_pid(run, pid)?;
        state.attempts.push(Attempt {
            stage: stage.protocol.name().into(),
            resumed: resume,
            pid,
            started,
            wall_time_s: None,
            exit: None,
        });
        state.status = Status::Running;
        state.save(run)?;
        self.say(&format!(
            "{}: {} started, {how} (pid {pid})",
            run.id,
            stage.protocol.name()
        ));
        Ok(Active {
            run: i,
            child,
            started: Instant::now(),
        })
    }

    fn record(&self, states: &[RunState]) -> Result<(), String> {
        if self.write_batch {
            BatchState::write(self.plan, states)?;
        }
        Ok(())
    }

    fn say(&self, line: &str) {
        if !self.quiet {
            println!("{line}");
        }
    }
}

/// The number of the next attempt of `stage`, counted among that stage's attempts only (a run's
/// first oedometer attempt is its first, after the deposit's).
fn next_attempt(attempts: &[Attempt], stage: &str) -> usize {
    1 + attempts.iter().filter(|a| a.stage == stage).count()
}

/// Opens a log for appending (earlier attempts stay above) and writes the attempt's header.
fn log(path: &Path, header: &str) -> Result<File, String> {
    let mut f = OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    f.write_all(header.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(f)
}

fn write_pid(run: &RunPlan, pid: u32) -> Result<(), String> {
    let path = run.dir.join("pid");
    std::fs::write(&path, format!("{pid}\n"))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// "exit code 0", "exit code 1: <the child's error line>", or "killed by signal 9 (SIGKILL)".
fn describe(status: ExitStatus, dir: &Path) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(s) = status.signal() {
            let name = match s {
                1 => " (SIGHUP)",
                2 => " (SIGINT)",
                6 => " (SIGABRT)",
                9 => " (SIGKILL)",
                11 => " (SIGSEGV)",
                15 => " (SIGTERM)",
                _ => "",
            };
            return format!("killed by signal {s}{name}");
        }
    }
    match status.code() {
        Some(0) => "exit code 0".into(),
        Some(c) => {
            // The program prints its failure as one `error: ...` line: the reason, next to the code.
            // Only this attempt's lines count: they follow the last header.
            let text = std::fs::read_to_string(dir.join("stderr.log")).unwrap_or_default();
            let attempt = text.lines().rev().take_while(|l| !l.starts_with("== "));
            match attempt.into_iter().find(|l| l.starts_with("error: ")) {
                Some(l) => format!("exit code {c}: {}", &l["error: ".len()..]),
                None => format!("exit code {c}"),
            }
        }
        None => "ended without an exit code".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attempts_are_counted_per_stage() {
        let attempt = |stage: &str| Attempt {
            stage: stage.into(),
            resumed: false,
            pid: 1,
            started: String::new(),
            wall_time_s: None,
            exit: None,
        };
        let a = [attempt("deposit"), attempt("oedometer")];
        assert_eq!(next_attempt(&a[..1], "oedometer"), 1);
        assert_eq!(next_attempt(&a, "oedometer"), 2);
        assert_eq!(next_attempt(&a, "deposit"), 2);
    }
}
