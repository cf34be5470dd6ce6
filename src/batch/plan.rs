//! A checked sweep: every run resolved to its stages and config tables before anything runs, so that a
//! bad key, value or combination fails at once with a one-line message naming it.

use super::parameter::{set_key, value_text};
use super::stage::{Protocol, Stage};
use super::sweep::{Combine, Kind, SweepFile};
use std::path::{Path, PathBuf};

/// Longest run label (the parameters' short names and values) in a run directory's name.
const MAX_LABEL: usize = 60;

/// One run of the sweep.
#[derive(Clone, Debug)]
pub struct RunPlan {
    /// `r<index>-<label>`, also the name of its directory.
    pub id: String,
    /// Its parameters' values, in the sweep's order of keys.
    pub parameters: Vec<(String, toml::Value)>,
    /// OUT/runs/<id>.
    pub dir: PathBuf,
    /// Its stages, in order.
    pub stages: Vec<Stage>,
    /// One at a time: the index (in the sweep's keys) of the parameter this run moves off its first
    /// value. None for the base run, and for runs of the other combinations.
    pub moved: Option<usize>,
}

/// The sweep, resolved.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The sweep file as given, which starts the messages.
    pub origin: String,
    /// The sweep file.
    pub sweep: PathBuf,
    /// Output directory.
    pub out: PathBuf,
    /// What each run does.
    pub kind: Kind,
    /// How the values were combined.
    pub combine: Combine,
    /// `--threads` of every run.
    pub threads_per_run: usize,
    /// The swept keys, in the sweep's order.
    pub keys: Vec<String>,
    /// The runs.
    pub runs: Vec<RunPlan>,
    /// The sample every run of an oedometer or urc sweep starts from.
    pub sample: Option<PathBuf>,
}

/// A parameter after its checks: the stage it goes into, its path there and its values.
struct Swept {
    key: String,
    stage: usize,
    path: String,
    values: Vec<toml::Value>,
}

impl Plan {
    /// Reads and checks `sweep`; `out` overrides the default output directory (OUT = out/<stem> next to
    /// the sweep file).
    pub fn new(sweep: &Path, out: Option<&Path>) -> Result<Plan, String> {
        Plan::of_file(sweep, &SweepFile::read(sweep)?, out)
    }

    /// Checks `file`, read from `sweep`, as [`Plan::new`] does.
    pub fn of_file(sweep: &Path, file: &SweepFile, out: Option<&Path>) -> Result<Plan, String> {
        let origin = sweep.display().to_string();
        let dir = sweep.parent().unwrap_or(Path::new(""));
        let kind = file.command.ok_or_else(|| {
            format!(
                "{origin}: command is missing: give command = \"oedometer\", \"deposit+oedometer\", \"urc\" or \"shear\""
            )
        })?;
        let bases = base_tables(kind, file, dir, &origin)?;
        let defaults: Vec<toml::Table> = bases
            .iter()
            .map(|(p, _)| p.defaults())
            .collect::<Result<_, _>>()?;
        let sample = sample_path(kind, file, dir, &origin)?;
        let threads_per_run = file.threads_per_run.unwrap_or(1);
        crate::machine::check_thread_count("threads_per_run", threads_per_run)
            .map_err(|e| format!("{origin}: {e}"))?;
        if threads_per_run == 0 {
            return Err(format!("{origin}: threads_per_run = 0: give 1 or more"));
        }
        if file.parameter.is_empty() {
            return Err(format!(
                "{origin}: no [[parameter]]: give at least one (key = \"links.strength_ratio\", values = [...])"
            ));
        }
        let mut swept: Vec<Swept> = Vec::new();
        for p in &file.parameter {
            if swept.iter().any(|s| s.key == p.key) {
                return Err(format!(
                    "{origin}: parameter \"{}\" is given twice: merge its values",
                    p.key
                ));
            }
            let values = p.expand(&origin)?;
            let (stage, path) = route(kind, &p.key)
                .map_err(|e| format!("{origin}: parameter \"{}\": {e}", p.key))?;
            // Each value alone on the base, so that a bad key or value is named as such.
            for v in &values {
                let what = format!("{origin}: parameter \"{}\" = {v}", p.key);
                let mut t = bases[stage].1.clone();
                set_key(&mut t, &path, v.clone(), &defaults[stage])
                    .map_err(|e| format!("{what}: {e}"))?;
                bases[stage].0.check(&t, &what)?;
            }
            swept.push(Swept {
                key: p.key.clone(),
                stage,
                path,
                values,
            });
        }
        let combos = combinations(&swept, file.combine).map_err(|e| format!("{origin}: {e}"))?;
        let out = out.map_or_else(|| default_out(sweep), Path::to_path_buf);
        let keys: Vec<String> = swept.iter().map(|s| s.key.clone()).collect();
        // A parameter with one value is a fixed setting of every run: it names no run.
        let names: Vec<Option<String>> = short_names(&keys)
            .into_iter()
            .zip(&swept)
            .map(|(n, s)| (s.values.len() > 1).then_some(n))
            .collect();
        let width = (combos.len().saturating_sub(1)).to_string().len().max(3);
        let mut runs = Vec::with_capacity(combos.len());
        for (i, combo) in combos.iter().enumerate() {
            let parameters: Vec<(String, toml::Value)> = swept
                .iter()
                .zip(combo)
                .map(|(s, &k)| (s.key.clone(), s.values[k].clone()))
                .collect();
            let moved = match file.combine {
                Combine::OneAtATime => combo.iter().position(|&k| k > 0),
                _ => None,
            };
            // One at a time, a run is named by the parameter it moves off its first value.
            let named: Vec<Option<String>> = match file.combine {
                Combine::OneAtATime => names
                    .iter()
                    .zip(combo)
                    .map(|(n, &k)| n.clone().filter(|_| k > 0))
                    .collect(),
                _ => names.clone(),
            };
            let id = format!("r{i:0width$}-{}", label(&named, &parameters));
            let run_dir = out.join("runs").join(&id);
            let mut tables: Vec<toml::Table> = bases.iter().map(|b| b.1.clone()).collect();
            for (s, &k) in swept.iter().zip(combo) {
                set_key(
                    &mut tables[s.stage],
                    &s.path,
                    s.values[k].clone(),
                    &defaults[s.stage],
                )
                .map_err(|e| format!("{origin}: run {id}: {e}"))?;
            }
            let stages = stages(kind, &run_dir, tables, sample.as_deref());
            for s in &stages {
                s.protocol.check(&s.table, &format!("{origin}: run {id}"))?;
            }
            runs.push(RunPlan {
                id,
                parameters,
                dir: run_dir,
                stages,
                moved,
            });
        }
        Ok(Plan {
            origin,
            sweep: sweep.to_path_buf(),
            out,
            kind,
            combine: file.combine,
            threads_per_run,
            keys,
            runs,
            sample,
        })
    }
}

impl RunPlan {
    /// Writes the stages' config.toml, or checks that the ones already there are the same, so that a run
    /// directory never mixes results of two configs. Written through a temporary file named by this
    /// process, so that Slurm tasks starting together never read a half-written config.
    pub fn prepare(&self, origin: &str) -> Result<(), String> {
        for s in &self.stages {
            let path = s.config_path();
            if path.exists() {
                let text = std::fs::read_to_string(&path)
                    .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                let existing: toml::Table = toml::from_str(&text)
                    .map_err(|e| format!("{}: {}", path.display(), e.message()))?;
                if existing != s.table {
                    return Err(format!(
                        "{origin}: run {}: {} differs from what the sweep resolves to now (the sweep or a base config changed): restore them, use another --out, or remove {}",
                        self.id,
                        path.display(),
                        self.dir.display()
                    ));
                }
                continue;
            }
            crate::io::ensure_dir(&s.dir).map_err(|e| e.to_string())?;
            let text =
                toml::to_string(&s.table).map_err(|e| format!("{origin}: run {}: {e}", self.id))?;
            let tmp = path.with_extension(format!("toml.tmp{}", std::process::id()));
            std::fs::write(&tmp, text)
                .map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
            std::fs::rename(&tmp, &path)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        Ok(())
    }

    /// The stage whose results the summary reports (the last).
    pub fn measured(&self) -> &Stage {
        self.stages.last().expect("every run has a stage")
    }
}

/// OUT by default: `out/<sweep stem>` in the sweep file's directory.
fn default_out(sweep: &Path) -> PathBuf {
    let stem = sweep.file_stem().unwrap_or_default();
    sweep
        .parent()
        .unwrap_or(Path::new(""))
        .join("out")
        .join(stem)
}

/// The base config of each stage (the file's table with its includes, or an empty table for the
/// built-in defaults), checked alone.
fn base_tables(
    kind: Kind,
    file: &SweepFile,
    dir: &Path,
    origin: &str,
) -> Result<Vec<(Protocol, toml::Table)>, String> {
    let two = kind == Kind::DepositOedometer;
    if two && file.config.is_some() {
        return Err(format!(
            "{origin}: config is for one-stage sweeps: with command = \"deposit+oedometer\" give deposit_config and oedometer_config"
        ));
    }
    if !two && (file.deposit_config.is_some() || file.oedometer_config.is_some()) {
        return Err(format!(
            "{origin}: deposit_config and oedometer_config are for command = \"deposit+oedometer\": give config"
        ));
    }
    let files = if two {
        vec![&file.deposit_config, &file.oedometer_config]
    } else {
        vec![&file.config]
    };
    kind.protocols()
        .iter()
        .zip(files)
        .map(|(&p, f)| {
            let (table, what) = match f {
                None => (toml::Table::new(), "the built-in defaults".to_string()),
                Some(f) => {
                    let path = dir.join(f);
                    let t =
                        crate::config::read_table(&path).map_err(|e| format!("{origin}: {e}"))?;
                    (t, path.display().to_string())
                }
            };
            p.check(
                &table,
                &format!("{origin}: base {} config {what}", p.name()),
            )?;
            Ok((p, table))
        })
        .collect()
}

fn sample_path(
    kind: Kind,
    file: &SweepFile,
    dir: &Path,
    origin: &str,
) -> Result<Option<PathBuf>, String> {
    match (kind, &file.sample) {
        (Kind::Oedometer, None) => Err(format!(
            "{origin}: sample is missing: an oedometer sweep runs on a sample written by `shellcrush deposit` (sample = \"path/to/sample.json\", relative to the sweep file)"
        )),
        (Kind::Oedometer | Kind::Urc, Some(s)) => {
            let p = dir.join(s);
            // Canonical, so that the state's record of it does not depend on the current directory.
            match p.canonicalize() {
                Ok(c) if c.is_file() => Ok(Some(c)),
                _ => Err(format!(
                    "{origin}: sample = \"{}\": no file {} (paths are relative to the sweep file)",
                    s.display(),
                    p.display()
                )),
            }
        }
        (_, Some(_)) => Err(format!(
            "{origin}: sample is for command = \"oedometer\" or \"urc\" (a deposit+oedometer run makes its own): remove it"
        )),
        (_, None) => Ok(None),
    }
}

/// The stage a key goes into and its path there: the only one, or the one its first segment names.
fn route(kind: Kind, key: &str) -> Result<(usize, String), String> {
    let protocols = kind.protocols();
    if protocols.len() == 1 {
        return Ok((0, key.to_string()));
    }
    protocols
        .iter()
        .enumerate()
        .find_map(|(i, p)| {
            key.strip_prefix(p.name())
                .and_then(|r| r.strip_prefix('.'))
                .map(|r| (i, r.to_string()))
        })
        .ok_or_else(|| {
            let names: Vec<String> = protocols.iter().map(|p| format!("{}.", p.name())).collect();
            format!(
                "in a {} sweep a key starts with {} (the config it goes into), e.g. {}packing.orientation",
                protocols.iter().map(|p| p.name()).collect::<Vec<_>>().join("+"),
                names.join(" or "),
                names[0]
            )
        })
}

fn stages(
    kind: Kind,
    run_dir: &Path,
    tables: Vec<toml::Table>,
    sample: Option<&Path>,
) -> Vec<Stage> {
    match kind {
        Kind::DepositOedometer => {
            let deposit_dir = run_dir.join("deposit");
            let mut t = tables.into_iter();
            vec![
                Stage {
                    protocol: Protocol::Deposit,
                    dir: deposit_dir.clone(),
                    table: t.next().expect("two tables"),
                    sample: None,
                },
                Stage {
                    protocol: Protocol::Oedometer,
                    dir: run_dir.to_path_buf(),
                    table: t.next().expect("two tables"),
                    sample: Some(deposit_dir.join("sample.json")),
                },
            ]
        }
        _ => tables
            .into_iter()
            .map(|table| Stage {
                protocol: kind.measured(),
                dir: run_dir.to_path_buf(),
                table,
                sample: sample.map(Path::to_path_buf),
            })
            .collect(),
    }
}

/// The value indices of every run.
fn combinations(swept: &[Swept], combine: Combine) -> Result<Vec<Vec<usize>>, String> {
    match combine {
        Combine::Factorial => Ok(swept.iter().fold(vec![Vec::new()], |acc, s| {
            acc.iter()
                .flat_map(|c| {
                    (0..s.values.len()).map(move |k| {
                        let mut c = c.clone();
                        c.push(k);
                        c
                    })
                })
                .collect()
        })),
        Combine::OneAtATime => {
            if let Some(s) = swept.iter().find(|s| s.values[1..].contains(&s.values[0])) {
                return Err(format!(
                    "combine = \"one-at-a-time\": parameter \"{}\" repeats its first value {}: that run would be the base run again; remove the repeat",
                    s.key,
                    super::parameter::value_text(&s.values[0])
                ));
            }
            let base = vec![0; swept.len()];
            let moved = swept.iter().enumerate().flat_map(|(i, s)| {
                (1..s.values.len()).map(move |k| {
                    let mut c = vec![0; swept.len()];
                    c[i] = k;
                    c
                })
            });
            Ok(std::iter::once(base).chain(moved).collect())
        }
        Combine::Zip => {
            let n = swept[0].values.len();
            if let Some(s) = swept.iter().find(|s| s.values.len() != n) {
                return Err(format!(
                    "combine = \"zip\": parameter \"{}\" has {} values and \"{}\" {n}: zipped parameters need as many values each",
                    s.key,
                    s.values.len(),
                    swept[0].key
                ));
            }
            Ok((0..n).map(|k| vec![k; swept.len()]).collect())
        }
    }
}

/// The shortest trailing part of each key that no other key ends with (`sector.mu` next to
/// `wall.mu`, `strength_ratio` alone).
fn short_names(keys: &[String]) -> Vec<String> {
    keys.iter()
        .map(|k| {
            let parts: Vec<&str> = k.split('.').collect();
            (1..=parts.len())
                .map(|n| parts[parts.len() - n..].join("."))
                .find(|s| {
                    keys.iter()
                        .filter(|o| *o != k)
                        .all(|o| o != s && !o.ends_with(&format!(".{s}")))
                })
                .unwrap_or_else(|| k.clone())
        })
        .collect()
}

/// `name-value` pairs of the named (varied) parameters joined by `_`, with characters unfit for a file
/// name replaced; `base` when none varies.
fn label(names: &[Option<String>], parameters: &[(String, toml::Value)]) -> String {
    let pairs: Vec<String> = names
        .iter()
        .zip(parameters)
        .filter_map(|(n, (_, v))| n.as_ref().map(|n| format!("{n}-{}", value_text(v))))
        .collect();
    if pairs.is_empty() {
        return "base".into();
    }
    let text: String = pairs
        .join("_")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    text.chars().take(MAX_LABEL).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn swept(key: &str, n: usize) -> Swept {
        Swept {
            key: key.into(),
            stage: 0,
            path: key.into(),
            values: (0..n as i64).map(toml::Value::Integer).collect(),
        }
    }

    #[test]
    fn factorial_varies_the_last_fastest_and_zip_pairs() {
        let s = [swept("a", 2), swept("b", 3)];
        let f = combinations(&s, Combine::Factorial).unwrap();
        assert_eq!(f.len(), 6);
        assert_eq!(f[0], [0, 0]);
        assert_eq!(f[1], [0, 1]);
        assert_eq!(f[5], [1, 2]);
        let e = combinations(&s, Combine::Zip).unwrap_err();
        assert!(e.contains("\"b\" has 3 values and \"a\" 2"), "{e}");
        let z = combinations(&[swept("a", 3), swept("b", 3)], Combine::Zip).unwrap();
        assert_eq!(z, [[0, 0], [1, 1], [2, 2]]);
    }

    #[test]
    fn one_at_a_time_moves_each_parameter_off_a_shared_base_run() {
        let s = [swept("a", 3), swept("b", 1), swept("c", 2)];
        let o = combinations(&s, Combine::OneAtATime).unwrap();
        assert_eq!(o, [[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 0, 1]]);
        let mut repeat = swept("a", 3);
        repeat.values[2] = repeat.values[0].clone();
        let e = combinations(&[repeat], Combine::OneAtATime).unwrap_err();
        assert!(e.contains("\"a\" repeats its first value 0"), "{e}");
    }

    #[test]
    fn names_are_short_but_distinct() {
        let keys: Vec<String> = [
            "contact.sector.mu",
            "contact.wall.mu",
            "links.strength_ratio",
        ]
        .map(String::from)
        .into();
        assert_eq!(
            short_names(&keys),
            ["sector.mu", "wall.mu", "strength_ratio"]
        );
        let p = vec![
            ("a".to_string(), toml::Value::from(0.3)),
            ("b".to_string(), toml::Value::from("mostly vertical")),
        ];
        assert_eq!(
            label(&[Some("mu".into()), Some("orientation".into())], &p),
            "mu-0.3_orientation-mostly_vertical"
        );
        assert_eq!(label(&[None, Some("o".into())], &p), "o-mostly_vertical");
        assert_eq!(label(&[None, None], &p), "base");
    }

    #[test]
    fn keys_route_to_their_stage() {
        assert_eq!(
            route(Kind::DepositOedometer, "deposit.packing.orientation").unwrap(),
            (0, "packing.orientation".into())
        );
        assert_eq!(
            route(Kind::DepositOedometer, "oedometer.links.q").unwrap(),
            (1, "links.q".into())
        );
        let e = route(Kind::DepositOedometer, "links.q").unwrap_err();
        assert!(e.contains("deposit. or oedometer."), "{e}");
        assert_eq!(route(Kind::Urc, "links.q").unwrap(), (0, "links.q".into()));
    }
}
