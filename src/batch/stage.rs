//! One step of a run: a `shellcrush` command on a config table, in its own directory. A run of
//! `command = "deposit+oedometer"` has two (the deposit, then the oedometer on its sample), the others one.

use crate::config::{defaults_table, resolve};
use crate::protocols::{deposit, oedometer, shear, urc};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The command of a stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Protocol {
    /// `shellcrush deposit` (resumable from its checkpoint).
    Deposit,
    /// `shellcrush oedometer` (resumable from its checkpoint).
    Oedometer,
    /// `shellcrush urc`.
    Urc,
    /// `shellcrush shear`.
    Shear,
}

impl Protocol {
    /// The subcommand's name (also the key prefix of its parameters in a two-stage run).
    pub fn name(self) -> &'static str {
        match self {
            Protocol::Deposit => "deposit",
            Protocol::Oedometer => "oedometer",
            Protocol::Urc => "urc",
            Protocol::Shear => "shear",
        }
    }

    /// The config type's defaults as TOML (what a missing table of a config stands for).
    pub fn defaults(self) -> Result<toml::Table, String> {
        let t = match self {
            Protocol::Deposit => defaults_table::<deposit::DepositConfig>(),
            Protocol::Oedometer => defaults_table::<oedometer::OedometerConfig>(),
            Protocol::Urc => defaults_table::<urc::UrcConfig>(),
            Protocol::Shear => defaults_table::<shear::ShearConfig>(),
        };
        t.map_err(|e| format!("{}: {e}", self.name()))
    }

    /// Checks that `table`, laid over the command's defaults, is a valid config of this command as far
    /// as it can be without running it: unknown keys and wrong types everywhere, and every value the
    /// command checks before its work (for the oedometer, all but what depends on the sample).
    pub fn check(self, table: &toml::Table, origin: &str) -> Result<(), String> {
        let table = table.clone();
        let e = |e: crate::config::ConfigError| e.to_string();
        let checked = match self {
            Protocol::Deposit => resolve::<deposit::DepositConfig>(table, origin)
                .map_err(e)?
                .validate()
                .map(|_| ()),
            Protocol::Oedometer => resolve::<oedometer::OedometerConfig>(table, origin)
                .map_err(e)?
                .validate(None),
            Protocol::Urc => resolve::<urc::UrcConfig>(table, origin)
                .map_err(e)?
                .validate(),
            Protocol::Shear => resolve::<shear::ShearConfig>(table, origin)
                .map_err(e)?
                .validate(),
        };
        checked.map_err(|m| format!("{origin}: {m}"))
    }
}

/// A stage of a run, resolved.
#[derive(Clone, Debug)]
pub struct Stage {
    /// Its command.
    pub protocol: Protocol,
    /// Output directory of the command (config.toml, stdout.log and stderr.log are written there too).
    pub dir: PathBuf,
    /// The config: the base config with the run's parameters set.
    pub table: toml::Table,
    /// `--sample` of the command, if any.
    pub sample: Option<PathBuf>,
}

/// File name of a stage's config in its directory.
pub const CONFIG_FILE: &str = "config.toml";

impl Stage {
    /// The config file of the stage.
    pub fn config_path(&self) -> PathBuf {
        self.dir.join(CONFIG_FILE)
    }

    /// Whether starting the stage again continues it: an oedometer or a deposit with a checkpoint.
    pub fn resumable(&self) -> bool {
        match self.protocol {
            Protocol::Oedometer => crate::protocols::oedometer::checkpoint_in(&self.dir).is_some(),
            Protocol::Deposit => self
                .dir
                .join(crate::protocols::deposit::checkpoint::SETTLE_CHECKPOINT_FILE)
                .exists(),
            _ => false,
        }
    }

    /// The child process of the stage: `exe --threads T --verbose|--quiet COMMAND config.toml
    /// [--sample S] --out DIR [--resume]`.
    pub fn command(&self, exe: &Path, threads: usize, quiet: bool, resume: bool) -> Command {
        let mut c = Command::new(exe);
        c.arg("--threads")
            .arg(threads.to_string())
            .arg(if quiet { "--quiet" } else { "--verbose" })
            .arg(self.protocol.name())
            .arg(self.config_path());
        if let Some(s) = &self.sample {
            c.arg("--sample").arg(s);
        }
        c.arg("--out").arg(&self.dir);
        if resume {
            c.arg("--resume");
        }
        c
    }
}
