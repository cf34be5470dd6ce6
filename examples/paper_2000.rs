//! An oedometer run set beside the paper (Stasiak et al.): for each quantity the paper states, the
//! paper's value and where it says it, ours from the run's files, and the verdict.
//!
//!     cargo run --release --example paper_2000 -- RUN_DIR OUT.md
//!
//! RUN_DIR holds what `shellcrush oedometer` wrote: summary.json, oedometer.csv, prediction.csv and the
//! gsd_<stress>MPa.csv files, and breakage_definitions.json when `shellcrush breakage RUN_DIR` wrote it
//! (b as opened tubes beside b as fragmented ones, and which of the two comes closer to each of the
//! paper's markers). A run still in progress gives the rows it has reached ("not reached" for
//! the rest); a quantity its later rows can still change (the slope of b before phase II ends, the
//! maximum of e*, the inflexion) is shown "so far", without a verdict. Every number of the table is read
//! or computed from those files here.

use shellcrush::analysis::fit;
use shellcrush::analysis::prediction::virgin_loading;
use shellcrush::io::Table;
use std::fmt::Write;
use std::path::Path;

/// The virgin loading branch of the test (strain >= 0, each row a new maximum of strain).
struct Branch {
    strain: Vec<f64>,
    stress: Vec<f64>,
    breakage: Vec<f64>,
    modified_void_ratio: Vec<f64>,
    inertial: Vec<f64>,
    inertial_paper: Vec<f64>,
}

impl Branch {
    fn of(t: &Table) -> Result<Self, String> {
        let col = |n: &str| t.column(n);
        let (strain, stress, b) = (
            col("strain_axial")?,
            col("stress_top_pa")?,
            col("breakage_ratio")?,
        );
        let es = col("modified_void_ratio")?;
        let (i, ip) = (col("inertial_number")?, col("inertial_number_paper")?);
        // The test's rows: from strain 0 (the seat's rows come before, with negative strains).
        let rows: Vec<usize> = virgin_loading(&strain)
            .into_iter()
            .filter(|&k| strain[k] >= 0.0)
            .collect();
        let pick = |c: &[f64]| -> Vec<f64> { rows.iter().map(|&k| c[k]).collect() };
        let out = Branch {
            strain: pick(&strain),
            stress: pick(&stress),
            breakage: pick(&b),
            modified_void_ratio: pick(&es),
            inertial: pick(&i),
            inertial_paper: pick(&ip),
        };
        if out.strain.is_empty() {
            return Err("no row at strain >= 0 yet (still seating?)".into());
        }
        Ok(out)
    }

    /// Strain of the first row where `y` reaches `level`.
    fn first_reaching(&self, y: &[f64], level: f64) -> Option<f64> {
        (0..self.strain.len())
            .find(|&k| y[k] >= level)
            .map(|k| self.strain[k])
    }

    /// Mean of `y` over the rows with strain in [x - w, x + w]; None beyond the last row.
    fn around(&self, y: &[f64], x: f64, w: f64) -> Option<f64> {
        if *self.strain.last()? < x + w {
            return None;
        }
        let v: Vec<f64> = (0..self.strain.len())
            .filter(|&k| (self.strain[k] - x).abs() <= w)
            .map(|k| y[k])
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }

    /// Least-squares slope of the stress against the strain over the rows with strain in [a, b] (the
    /// oedometric tangent modulus, Pa); None until the run has passed `b`.
    fn tangent_modulus(&self, a: f64, b: f64) -> Option<f64> {
        if *self.strain.last()? < b {
            return None;
        }
        let points: Vec<(f64, f64)> = (0..self.strain.len())
            .filter(|&k| self.strain[k] >= a && self.strain[k] <= b)
            .map(|k| (self.strain[k], self.stress[k]))
            .collect();
        fit::line(&points).map(|(slope, _)| slope)
    }

    /// The inflexion of log10(stress) vs strain, where its slope is smallest (the plateau of phase II
    /// turning into the stiffening of phase III): slopes of the means over 0.02-wide bins, from strain
    /// 0.1 (past the first contacts), smoothed over three bins. None unless the slope has risen again
    /// by a factor 2 after its minimum (the stiffening is under way).
    fn inflexion(&self) -> Option<f64> {
        let w = 0.02;
        let last = *self.strain.last()?;
        let bins: Vec<(f64, f64)> = (0..)
            .map(|k| 0.1 + k as f64 * w)
            .take_while(|x| x + w <= last)
            .filter_map(|x| {
                let v: Vec<f64> = (0..self.strain.len())
                    .filter(|&k| self.strain[k] >= x && self.strain[k] < x + w)
                    .map(|k| self.stress[k].max(1.0).log10())
                    .collect();
                (!v.is_empty()).then(|| (x + w / 2.0, v.iter().sum::<f64>() / v.len() as f64))
            })
            .collect();
        let slopes: Vec<(f64, f64)> = bins
            .windows(2)
            .map(|p| {
                (
                    (p[0].0 + p[1].0) / 2.0,
                    (p[1].1 - p[0].1) / (p[1].0 - p[0].0),
                )
            })
            .collect();
        let smooth: Vec<(f64, f64)> = slopes
            .windows(3)
            .map(|p| (p[1].0, (p[0].1 + p[1].1 + p[2].1) / 3.0))
            .collect();
        let (k, min) = smooth
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.1.total_cmp(&b.1.1))?;
        let risen = smooth[k..].iter().any(|s| s.1 > 2.0 * min.1.max(0.1));
        risen.then_some(min.0)
    }
}

/// A number of the run, or "–" where the run has not reached it (or its summary does not hold it).
fn f(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.digits$}"))
}

/// Verdict of a stated value against ours: within `tol` (absolute) or the difference.
fn verdict(paper: f64, ours: Option<f64>, tol: f64, unit: &str) -> String {
    match ours {
        None => "– (not reached, or not in this summary)".into(),
        Some(o) if (o - paper).abs() <= tol => format!("agrees (within {tol}{unit})"),
        Some(o) => format!(
            "differs by {:+.3}{unit} ({:+.0} %)",
            o - paper,
            100.0 * (o / paper - 1.0)
        ),
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, out] = args.as_slice() else {
        return Err("usage: paper_2000 RUN_DIR OUT.md".into());
    };
    let dir = Path::new(dir);
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .map_err(|e| format!("{}/summary.json: {e}", dir.display()))?;
    let s: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    let num = |k: &str| s[k].as_f64();
    let t = Table::read(&dir.join("oedometer.csv"))?;
    let br = Branch::of(&t)?;
    let last = *br.strain.last().unwrap();
    let mut md = String::new();
    let w = &mut md;
    let _ = writeln!(
        w,
        "Run: {} tubes, {} steps, reached strain {last:.4} (b = {:.3}){}.\n",
        s["n_tubes"],
        s["steps"],
        br.breakage.last().unwrap(),
        if s["interrupted"].as_bool() == Some(true) {
            ", in progress"
        } else {
            ""
        }
    );
    let _ = writeln!(
        w,
        "| quantity | paper (where) | ours | verdict |\n|---|---|---|---|"
    );
    let mut row = |q: &str, p: &str, o: String, v: String| {
        let _ = writeln!(w, "| {q} | {p} | {o} | {v} |");
    };
    let n = num("number_density_per_m3");
    row(
        "number density n, 1/m^3",
        "140,388, loose (Table 2)",
        f(n, 0),
        verdict(140_388.0, n, 0.03 * 140_388.0, " /m^3"),
    );
    // Seated value (value at the deposit's top).
    let seated = |key: &str, deposit: &str, digits: usize| {
        format!("{} ({})", f(num(key), digits), f(num(deposit), digits))
    };
    for (q, p, o) in [
        (
            "H0, m (deposit top)",
            "not stated for the DEM sample (Fig. 17: D = 35 cm, H0 ≈ 13 cm)",
            seated("initial_height_m", "deposit_height_m", 4),
        ),
        (
            "initial e (deposit top)",
            "not stated (Fig. 20)",
            seated("initial_void_ratio", "deposit_void_ratio", 3),
        ),
    ] {
        row(q, p, o, "–".into());
    }
    row(
        "initial e*",
        "not stated (Fig. 20)",
        f(br.modified_void_ratio.first().copied(), 3),
        "–".into(),
    );
    let e0 = num("tube_void_ratio");
    row(
        "E0 (nominal annulus; model shell)",
        "1.062 (section 6.3)",
        format!("{}; {}", f(num("tube_void_ratio_nominal"), 4), f(e0, 4)),
        verdict(1.062, num("tube_void_ratio_nominal"), 0.002, ""),
    );
    let onset2 = br.first_reaching(&br.breakage, 0.05);
    let onset3 = br.first_reaching(&br.breakage, 0.8);
    row(
        "phase I (rearrangement, b < 0.05)",
        "b < 0.05; strains not stated (Fig. 18)",
        format!("strain 0 to {}", f(onset2, 3)),
        "–".into(),
    );
    row(
        "phase II (breakage, b linear)",
        "slope 2.093; strains not stated (Fig. 18)",
        format!("strain {} to {}", f(onset2, 3), f(onset3, 3)),
        "–".into(),
    );
    row(
        "phase III (stress rise)",
        "b >= 0.8 (section 6.1)",
        format!("from strain {}", f(onset3, 3)),
        "–".into(),
    );
    let in_progress = s["interrupted"].as_bool() == Some(true);
    // A value the rest of a run in progress can still change (`settled` false) reads "so far" and gets
    // no verdict.
    let unsettled = |settled: bool, v: Option<f64>| in_progress && !settled && v.is_some();
    let so_far = |settled: bool, v: Option<f64>, digits: usize| {
        if unsettled(settled, v) {
            format!("{} (so far)", f(v, digits))
        } else {
            f(v, digits)
        }
    };
    let judged = |settled: bool, v: Option<f64>, digits: usize, paper: f64, tol: f64| {
        let judgement = if unsettled(settled, v) {
            "– (run in progress)".to_string()
        } else {
            verdict(paper, v, tol, "")
        };
        (so_far(settled, v, digits), judgement)
    };
    let phase_two_done = onset3.is_some();
    let (slope, slope_verdict) = judged(
        phase_two_done,
        s["breakage_slope"][0].as_f64(),
        3,
        2.093,
        0.1,
    );
    row(
        "slope of b in phase II (least squares, with intercept)",
        "2.093 (Fig. 18)",
        format!(
            "{slope} (intercept {})",
            f(s["breakage_slope"][1].as_f64(), 3)
        ),
        slope_verdict,
    );
    let (origin, origin_verdict) = judged(
        phase_two_done,
        num("breakage_slope_through_origin"),
        3,
        2.0,
        0.1,
    );
    row(
        "slope of b through the origin (the model's form)",
        "2 (Eq. 18)",
        origin,
        origin_verdict,
    );
    let peak = (
        s["max_modified_void_ratio"][0].as_f64(),
        s["max_modified_void_ratio"][1].as_f64(),
    );
    let (peak_strain, peak_verdict) = judged(false, peak.0, 3, 0.42, 0.03);
    row(
        "strain of the maximum of e*",
        "≈ 0.42 (section 6.2)",
        peak_strain,
        peak_verdict,
    );
    row(
        "maximum of e*",
        "not stated (Fig. 20)",
        so_far(false, peak.1, 3),
        "–".into(),
    );
    // The height of the rise says whether the maximum is a hump or a wiggle on a plateau (the 4.8 mm
    // wall's 0.014).
    let (min_strain, min_estar) = (
        s["min_modified_void_ratio"][0].as_f64(),
        s["min_modified_void_ratio"][1].as_f64(),
    );
    let rise = match (peak.1, min_estar, min_strain) {
        (Some(top), Some(low), Some(at)) => format!(
            "{} from {low:.3} at strain {at:.3}",
            so_far(false, Some(top - low), 3)
        ),
        _ => so_far(false, None, 3),
    };
    row(
        "rise of e* to its maximum (from its minimum)",
        "not stated (Fig. 20)",
        rise,
        "–".into(),
    );
    // b as opened tubes, when `shellcrush breakage RUN_DIR` has counted both definitions.
    let definitions = read_definitions(dir)?;
    if let Some(d) = &definitions {
        let v = |k: &str, i: Option<usize>| definition_value(d, "opened", k, i);
        row(
            "b as opened tubes: slope in phase II (with intercept)",
            "2.093 (Fig. 18)",
            format!(
                "{} (intercept {})",
                f(v("slope", Some(0)), 3),
                f(v("slope", Some(1)), 3)
            ),
            verdict(2.093, v("slope", Some(0)), 0.1, ""),
        );
        row(
            "b as opened tubes: slope through the origin",
            "2 (Eq. 18)",
            f(v("slope_through_origin", None), 3),
            verdict(2.0, v("slope_through_origin", None), 0.1, ""),
        );
        row(
            "b as opened tubes: phase III (b >= 0.8)",
            "b >= 0.8 (section 6.1)",
            format!("from strain {}", f(v("phase_three_from", None), 3)),
            "–".into(),
        );
        row(
            "b as opened tubes: strain of the maximum of e*",
            "≈ 0.42 (section 6.2)",
            format!(
                "{} (e* {})",
                f(v("max_modified_void_ratio", Some(0)), 3),
                f(v("max_modified_void_ratio", Some(1)), 3)
            ),
            verdict(0.42, v("max_modified_void_ratio", Some(0)), 0.03, ""),
        );
    }
    let (infl, infl_verdict) = judged(false, br.inflexion(), 2, 0.45, 0.03);
    row(
        "inflexion of the stress-strain curve (semi-log)",
        "≈ 0.45 DEM, ≈ 0.6 experiment (section 5.4)",
        infl,
        infl_verdict,
    );
    let at07 = br.around(&br.stress, 0.685, 0.01);
    row(
        "limit strain",
        "≈ 0.7 (section 5.4: the model 'limits' the strain)",
        format!(
            "stress {} MPa at strain 0.675-0.695; tangent modulus {} MPa over 0.65-0.695",
            f(at07.map(|v| v / 1e6), 2),
            f(br.tangent_modulus(0.65, 0.695).map(|v| v / 1e6), 0)
        ),
        "–".into(),
    );
    for (level, name) in [
        (0.14e6, "0.14"),
        (0.42e6, "0.42"),
        (2.8e6, "2.8"),
        (6.8e6, "6.8"),
    ] {
        let strain = br.first_reaching(&br.stress, level);
        let gsd = Table::read(&dir.join(format!("gsd_{name}MPa.csv"))).ok();
        let passing = gsd.and_then(|g| {
            let (sieve, lo, hi, exp) = (
                g.column("sieve_m").ok()?,
                g.column("passing_min").ok()?,
                g.column("passing_max").ok()?,
                g.column("experimental_sieve").ok()?,
            );
            Some(
                (0..sieve.len())
                    .filter(|&k| exp[k] != 0.0)
                    .map(|k| {
                        format!(
                            "{:.2} mm: {:.0}-{:.0} %",
                            sieve[k] * 1e3,
                            100.0 * lo[k],
                            100.0 * hi[k]
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; "),
            )
        });
        row(
            &format!("grading stop at {name} MPa"),
            "experimental stops; passing in Fig. 16 only, 'good agreement'",
            format!(
                "strain {}; passing {}",
                f(strain, 3),
                passing.unwrap_or_else(|| "–".into())
            ),
            "–".into(),
        );
    }
    if let Some(unloads) = s["unloads"].as_array() {
        for (k, u) in unloads.iter().enumerate() {
            let g = |key: &str| u[key].as_f64();
            let secant = match (
                g("stress_start"),
                g("stress_end"),
                g("strain_start"),
                g("strain_end"),
            ) {
                (Some(a), Some(b), Some(x), Some(y)) if x > y => Some((a - b) / (x - y)),
                _ => None,
            };
            row(
                &format!(
                    "unload-reload cycle {} (from strain {})",
                    k + 1,
                    f(g("strain_start"), 3)
                ),
                "UR moduli 'equivalent' to the experiment's; no number (section 5.4)",
                format!(
                    "unload secant {} MPa; virgin tangent before it {} MPa",
                    f(secant.map(|v| v / 1e6), 2),
                    f(g("virgin_modulus_pa").map(|v| v / 1e6), 2)
                ),
                "–".into(),
            );
        }
    }
    // The dimensionless I goes up and down with the stress: the share of rows above 1e-3 and the last.
    let above: Vec<f64> = (0..br.strain.len())
        .filter(|&k| br.strain[k] > 0.005 && br.inertial[k] > 1e-3)
        .map(|k| br.strain[k])
        .collect();
    let rows_after_start = br.strain.iter().filter(|&&x| x > 0.005).count().max(1);
    let paper_max = (0..br.strain.len())
        .filter(|&k| br.stress[k] >= 1e4 && br.inertial_paper[k].is_finite())
        .map(|k| br.inertial_paper[k])
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))));
    row(
        "inertial number",
        "I = rate sqrt(m/sigma) < 1e-3 (section 5)",
        format!(
            "I_paper at most {} above 10 kPa; dimensionless I above 1e-3 on {:.0} % of the rows past strain 0.005, the last at strain {}",
            paper_max.map_or("–".into(), |v| format!("{v:.1e}")),
            100.0 * above.len() as f64 / rows_after_start as f64,
            f(above.last().copied(), 3)
        ),
        match paper_max {
            Some(v) if v < 1e-3 => "agrees, in the paper's units".into(),
            Some(_) => "differs".into(),
            None => "– (not reached)".into(),
        },
    );
    if let Some(d) = &definitions {
        which_definition(&mut md, d);
    }
    std::fs::write(out, md).map_err(|e| format!("{out}: {e}"))?;
    println!("{out}");
    Ok(())
}

/// RUN_DIR/breakage_definitions.json, which `shellcrush breakage RUN_DIR` writes, if it is there.
fn read_definitions(dir: &Path) -> Result<Option<serde_json::Value>, String> {
    let path = dir.join("breakage_definitions.json");
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// A number of breakage_definitions.json: `key` of `definition`, or its element `index` (a pair such
/// as (strain, e*) or (slope, intercept)).
fn definition_value(
    d: &serde_json::Value,
    definition: &str,
    key: &str,
    index: Option<usize>,
) -> Option<f64> {
    let v = &d[definition][key];
    match index {
        Some(i) => v[i].as_f64(),
        None => v.as_f64(),
    }
}

/// The paragraph after the table: for each marker that b decides, which definition of b comes closer
/// to the paper's value ("fragmented": at least two fragments, the table's b; "opened": a crack along
/// a whole generator).
fn which_definition(md: &mut String, d: &serde_json::Value) {
    let markers = [
        (
            "the slope of b in phase II (Fig. 18: 2.093)",
            "slope",
            Some(0),
            2.093,
        ),
        (
            "the slope of b through the origin (Eq. 18: 2)",
            "slope_through_origin",
            None,
            2.0,
        ),
        (
            "the strain of the maximum of e* (section 6.2: 0.42)",
            "max_modified_void_ratio",
            Some(0),
            0.42,
        ),
    ];
    let _ = writeln!(
        md,
        "\nWhich definition of b fits the paper (b counts a tube once it is in at least two fragments \
         above, \"fragmented\", or once a crack runs along a whole generator, \"opened\"; both \
         counted from the run's checkpoints by `shellcrush breakage`):\n"
    );
    for (what, key, index, paper) in markers {
        let value = |definition: &str| definition_value(d, definition, key, index);
        let (Some(fragmented), Some(opened)) = (value("fragmented"), value("opened")) else {
            continue;
        };
        let closer = if (fragmented - paper).abs() <= (opened - paper).abs() {
            "fragmented"
        } else {
            "opened"
        };
        let _ = writeln!(
            md,
            "- {what}: fragmented {fragmented:.3} ({:+.0} %), opened {opened:.3} ({:+.0} %): {closer} is closer.",
            100.0 * (fragmented / paper - 1.0),
            100.0 * (opened / paper - 1.0)
        );
    }
    let three = |definition: &str| d[definition]["phase_three_from"].as_f64();
    if let (Some(a), Some(b)) = (three("fragmented"), three("opened")) {
        let _ = writeln!(
            md,
            "- the onset of phase III (b >= 0.8, section 6.1, at no stated strain): strain {a:.3} fragmented, {b:.3} opened; the paper gives no strain to choose by."
        );
    }
}

fn main() {
    if let Err(e) = run() {
        eprintln!("paper_2000: {e}");
        std::process::exit(1);
    }
}
