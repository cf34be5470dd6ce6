//! The sweep file as written (see docs/batch.md): what each run does, its base config(s), the
//! parameters to vary and how to combine them, and the resources of its Slurm tasks. [`super::plan::Plan`]
//! checks it and resolves the runs.

use super::parameter::ParameterSpec;
use super::stage::Protocol;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What each run of a sweep does (`command`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kind {
    /// An oedometer run on `sample`.
    #[serde(rename = "oedometer")]
    Oedometer,
    /// A deposit, then an oedometer run on its sample (to sweep deposit parameters too).
    #[serde(rename = "deposit+oedometer")]
    DepositOedometer,
    /// A URC test.
    #[serde(rename = "urc")]
    Urc,
    /// A shear test.
    #[serde(rename = "shear")]
    Shear,
}

impl Kind {
    /// The stages of one run, in order.
    pub fn protocols(self) -> &'static [Protocol] {
        match self {
            Kind::Oedometer => &[Protocol::Oedometer],
            Kind::DepositOedometer => &[Protocol::Deposit, Protocol::Oedometer],
            Kind::Urc => &[Protocol::Urc],
            Kind::Shear => &[Protocol::Shear],
        }
    }

    /// The protocol whose results the summary reports (the last stage's).
    pub fn measured(self) -> Protocol {
        *self.protocols().last().expect("every kind has a stage")
    }
}

/// How the parameters' values make runs (`combine`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Combine {
    /// Every combination (the last parameter varies fastest).
    #[default]
    Factorial,
    /// The i-th values of every parameter together (all lists of one length).
    Zip,
    /// A base run with every parameter at its first value, then one run for each other value of
    /// each parameter, the rest at their first values: the one-factor-at-a-time study of a
    /// sensitivity analysis, whose base run is not repeated for every parameter.
    OneAtATime,
}

/// A sweep file. Paths are relative to the file.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SweepFile {
    /// "oedometer", "deposit+oedometer", "urc" or "shear" (required).
    pub command: Option<Kind>,
    /// Base config of an oedometer, urc or shear sweep (absent: the built-in defaults).
    pub config: Option<PathBuf>,
    /// Base deposit config of a deposit+oedometer sweep (absent: the built-in defaults).
    pub deposit_config: Option<PathBuf>,
    /// Base oedometer config of a deposit+oedometer sweep (absent: the built-in defaults).
    pub oedometer_config: Option<PathBuf>,
    /// Sample of an oedometer sweep (required) or a urc sweep (optional).
    pub sample: Option<PathBuf>,
    /// "factorial" (default), "zip" or "one-at-a-time".
    pub combine: Combine,
    /// `--threads` of every run (default 1).
    pub threads_per_run: Option<usize>,
    /// The parameters (`[[parameter]]`), at least one.
    pub parameter: Vec<ParameterSpec>,
    /// Resources of `--emit slurm`.
    pub slurm: SlurmConfig,
}

impl SweepFile {
    /// Reads `path` (unknown keys refused, `include` resolved).
    pub fn read(path: &Path) -> Result<SweepFile, String> {
        crate::config::load(Some(path)).map_err(|e| e.to_string())
    }
}

/// `[slurm]` of a sweep file: the resources of every task.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SlurmConfig {
    /// `--partition` (absent: the cluster's default).
    pub partition: Option<String>,
    /// `--time` of a task (default 24:00:00).
    pub time: Option<String>,
    /// `--cpus-per-task` (default: the sweep's threads_per_run).
    pub cpus_per_task: Option<usize>,
    /// `--mem` (absent: the cluster's default).
    pub mem: Option<String>,
    /// `--account` (absent: the user's default).
    pub account: Option<String>,
    /// `--job-name` (default: shellcrush-<sweep stem>).
    pub job_name: Option<String>,
    /// More sbatch options, one per line, e.g. "--mail-type=END" (written as `#SBATCH <line>`).
    pub extra: Vec<String>,
}
