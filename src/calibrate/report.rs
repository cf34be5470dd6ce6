//! What a calibration writes: the parameter file, the report with its figures, calibration.json.

use super::Calibration;
use super::measurements::{UrcMeasurements, std_dev};
use crate::analysis::weibull::WeibullLaw;
use crate::io::Table;
use crate::io::run_record::{program_version, utc_iso8601};
use crate::plot::{Figure, Legend, Series, Style, weibull_figures};
use crate::scene::LINKS_PER_INTERFACE;
use std::fmt::Write;
use std::path::Path;

/// The paper's section-3 values, for the comparison table: (what, value, unit).
pub const PAPER: [(&str, &str, &str); 5] = [
    ("Weibull modulus m of f_I*", "7.2", ""),
    ("Weibull scale x0 of f_I*", "92.4", "N"),
    ("k_I at 24 sectors", "1.1e7", "N/m"),
    ("alpha = F_I / f_I*", "1.414", ""),
    ("f_II*", "250", "N"),
];

/// Writes parameters.toml, report.md, calibration.json and the figures into `out`; returns the
/// names written.
pub fn write(
    cal: &Calibration,
    meas: &UrcMeasurements,
    config_path: &Path,
    out: &Path,
) -> Result<Vec<String>, String> {
    let err = |e: crate::io::OutputError| e.to_string();
    crate::io::write_text_atomic(
        &out.join("parameters.toml"),
        &parameters_toml(cal, config_path),
    )
    .map_err(err)?;
    crate::io::write_json_atomic(&out.join("calibration.json"), cal).map_err(err)?;
    let plots = out.join("plots");
    crate::io::ensure_dir(&plots).map_err(err)?;
    let mut figures = Vec::new();
    for (stem, fig) in figures_of(cal, meas)? {
        fig.save(&plots.join(&stem))?;
        figures.push(stem);
    }
    crate::io::write_text_atomic(
        &out.join("report.md"),
        &report_markdown(cal, config_path, &figures),
    )
    .map_err(err)?;
    Ok(vec![
        "parameters.toml".into(),
        "report.md".into(),
        "calibration.json".into(),
        format!("plots/ ({} figures)", figures.len()),
    ])
}

/// The `[links]` section of the calibrated parameters, commented, ready to be included.
pub fn parameters_toml(cal: &Calibration, config_path: &Path) -> String {
    let c = &cal.calibrated;
    let cfg = &cal.config;
    let t = &cfg.tube;
    let f = &cal.peak_force;
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(
        w,
        "# Link parameters calibrated by `shellcrush calibrate {}` (shellcrush {}, {}).",
        config_path.display(),
        program_version(),
        utc_iso8601(std::time::SystemTime::now())
    );
    let _ = writeln!(
        w,
        "# Measurements: {} ({} shells, F_I = {:.1} +- {:.1} N); shear failure force F_II = {} N.",
        cal.measurements_file.display(),
        f.n,
        f.mean,
        f.std_dev,
        cfg.measurements.shear_failure_force
    );
    let _ = writeln!(
        w,
        "# Cluster: D = {} mm, H = {} mm, t = {} mm, r = {} mm, N_circ = {}, N_axial = {}.",
        t.outer_diameter * 1e3,
        t.length * 1e3,
        t.wall_thickness * 1e3,
        t.sphere_radius * 1e3,
        t.n_circ,
        t.n_axial
    );
    let _ = writeln!(
        w,
        "# Use it from a deposit or oedometer config: include = \"<path of this file>\" (keys set there win)."
    );
    let _ = writeln!(
        w,
        "# reference_n_circ/reference_n_axial carry k_I (x N_circ/{}) and f_I* (x {}/N_axial) to other",
        t.n_circ, t.n_axial
    );
    let _ = writeln!(
        w,
        "# partitions; f_II* is per link for N_axial = {}. Details: report.md next to this file.",
        t.n_axial
    );
    let _ = writeln!(w, "[links]");
    let _ = writeln!(
        w,
        "k_normal = {:?}  # N/m, k_I: simulated URC stiffness {:.4e} N/m, target {:.4e} N/m",
        c.k_normal,
        cal.stiffness_search.best().stiffness_n_per_m,
        cal.stiffness_search.target_n_per_m
    );
    let _ = writeln!(
        w,
        "k_tangential = {:?}  # N/m, k_II = {} k_I",
        c.k_tangential, cfg.calibrate.tangential_stiffness_ratio
    );
    let _ = writeln!(
        w,
        "strength_normal = {:?}  # N, Weibull scale x0 of f_I* = x0 of F_I / alpha, alpha = {:.4}",
        c.strength_normal_scale, c.alpha
    );
    let _ = writeln!(
        w,
        "weibull_modulus = {:?}  # m of F_I ({} fit); mean of this f_I* law {:.2} N",
        c.strength_normal_modulus,
        method_name(c.weibull_fit),
        c.strength_normal_mean
    );
    let _ = writeln!(
        w,
        "strength_scatter = \"{}\"",
        match cfg.calibrate.strength_scatter {
            crate::scene::StrengthScatter::Cluster => "cluster",
            crate::scene::StrengthScatter::Interface => "interface",
            crate::scene::StrengthScatter::Link => "link",
        }
    );
    let _ = writeln!(w, "seed = 1  # of the Weibull draw; change it for replicas");
    let _ = writeln!(
        w,
        "strength_tangential = {:?}  # N, f_II* = F_II / ({} cracks x {} links)",
        c.strength_tangential,
        cfg.measurements.shear_cracks,
        LINKS_PER_INTERFACE * t.n_axial
    );
    let _ = writeln!(w, "q = {:?}", cfg.links.q);
    let _ = writeln!(w, "reference_n_circ = {}", t.n_circ);
    let _ = writeln!(w, "reference_n_axial = {}", t.n_axial);
    s
}

fn method_name(m: super::config::WeibullMethod) -> &'static str {
    match m {
        super::config::WeibullMethod::MaximumLikelihood => "maximum-likelihood",
        super::config::WeibullMethod::Regression => "regression",
    }
}

fn figures_of(cal: &Calibration, meas: &UrcMeasurements) -> Result<Vec<(String, Figure)>, String> {
    let f = &cal.peak_force;
    // Both fits, with their scales divided by `scale` (1 for F_I, alpha for f_I*).
    let fits = |scale: f64| {
        [
            ("regression", f.regression.law),
            ("maximum likelihood", f.maximum_likelihood.law),
        ]
        .map(|(name, law)| {
            let law = WeibullLaw {
                scale: law.scale / scale,
                ..law
            };
            (
                format!("{name}: m = {:.2}, x0 = {:.1} N", law.modulus, law.scale),
                law,
            )
        })
    };
    let mut out = Vec::new();
    let x = &meas.peak_force_n;
    if let Some([cdf, lin]) = weibull_figures(x, "F_I", &fits(1.0)) {
        out.push(("peak_force_weibull".to_string(), cdf));
        out.push(("peak_force_weibull_linearised".to_string(), lin));
    }
    let alpha = cal.calibrated.alpha;
    let f_star: Vec<f64> = x.iter().map(|v| v / alpha).collect();
    if let Some([cdf, _]) = weibull_figures(&f_star, "f_I* = F_I / alpha", &fits(alpha)) {
        out.push(("link_strength_weibull".to_string(), cdf));
    }
    let v = &cal.verification;
    let curve =
        Table::read(&v.dir.join("urc.csv"))?.points("displacement_m", "force_top_n", 1e3, 1.0)?;
    let mut series = vec![Series {
        label: format!(
            "simulated: k_I = {:.3e} N/m, f_I* = {:.1} N",
            v.links.k_normal, v.links.strength_normal
        ),
        points: curve,
        style: Style::Line,
    }];
    if let (Some(d), Some(dm)) = (&meas.displacement_at_peak_m, meas.mean_displacement()) {
        let fm = meas.mean_force();
        let (sd_f, sd_d) = (std_dev(x), std_dev(d));
        series.push(Series {
            label: "measured peaks".into(),
            points: d.iter().zip(x).map(|(d, f)| (d * 1e3, *f)).collect(),
            style: Style::Points,
        });
        // One polyline draws the cross: across, back to the centre, then down and up.
        let (x0, x1, xm) = ((dm - sd_d) * 1e3, (dm + sd_d) * 1e3, dm * 1e3);
        series.push(Series {
            label: "measured mean +- sd".into(),
            points: vec![
                (x0, fm),
                (x1, fm),
                (xm, fm),
                (xm, fm - sd_f),
                (xm, fm + sd_f),
            ],
            style: Style::Line,
        });
    }
    let k = cal.stiffness_search.target_n_per_m;
    let d_end = v.displacement_at_peak_m * 1.2;
    series.push(Series {
        label: format!("target stiffness {k:.3e} N/m"),
        points: vec![(0.0, 0.0), (d_end * 1e3, k * d_end)],
        style: Style::Dashed,
    });
    out.push((
        "urc_calibration".to_string(),
        Figure {
            title: "URC: simulated shell with the calibrated links over the measured shells".into(),
            x_label: "displacement (mm)".into(),
            y_label: "force (N)".into(),
            series,
            legend: Legend::LowerRight,
            ..Figure::default()
        },
    ));
    let s = &cal.shear;
    let curve =
        Table::read(&s.dir.join("shear.csv"))?.points("displacement_m", "force_top_n", 1e3, 1.0)?;
    let end = curve.last().map_or(1.0, |p| p.0);
    out.push((
        "shear_check".to_string(),
        Figure {
            title: "In-plane shear with the calibrated links".into(),
            x_label: "displacement (mm)".into(),
            y_label: "shear force (N)".into(),
            series: vec![
                Series {
                    label: format!("simulated, f_II* = {:.1} N", s.links.strength_tangential),
                    points: curve,
                    style: Style::Line,
                },
                Series {
                    label: format!("measured F_II = {} N", s.measured_force_n),
                    points: vec![(0.0, s.measured_force_n), (end, s.measured_force_n)],
                    style: Style::Dashed,
                },
            ],
            ..Figure::default()
        },
    ));
    Ok(out)
}

fn interval((a, b): (f64, f64), digits: usize) -> String {
    format!("[{a:.digits$}, {b:.digits$}]")
}

/// report.md: every number and how it was obtained.
pub fn report_markdown(cal: &Calibration, config_path: &Path, figures: &[String]) -> String {
    let mut s = String::new();
    write_header(&mut s, config_path);
    write_cluster_design(&mut s, cal);
    write_measured_strengths(&mut s, cal);
    write_shear_strength(&mut s, cal);
    write_stiffness_search(&mut s, cal);
    write_alpha(&mut s, cal);
    write_checks(&mut s, cal);
    write_against_paper(&mut s, cal);
    write_figures(&mut s, figures);
    s
}

// Each section of report.md below appends its text; writing to a String cannot fail, hence the
// `let _ =`.

/// The title and how the report was made.
fn write_header(w: &mut String, config_path: &Path) {
    let _ = writeln!(w, "# Calibration report\n");
    let _ = writeln!(
        w,
        "`shellcrush calibrate {}`, shellcrush {}, {}. All values SI unless stated.\n",
        config_path.display(),
        program_version(),
        utc_iso8601(std::time::SystemTime::now())
    );
}

/// The cluster: tube geometry, sectors, links and contact laws.
fn write_cluster_design(w: &mut String, cal: &Calibration) {
    let cfg = &cal.config;
    let t = &cfg.tube;
    let _ = writeln!(w, "## Cluster design\n");
    let _ = writeln!(
        w,
        "D = {} mm, H = {} mm, t = {} mm, r = {} mm, N_circ = {}, N_axial = {}, q = {}; contacts kn = {:e} N/m, mu = {} (sector), {} (plates).\n",
        t.outer_diameter * 1e3,
        t.length * 1e3,
        t.wall_thickness * 1e3,
        t.sphere_radius * 1e3,
        t.n_circ,
        t.n_axial,
        cfg.links.q,
        cfg.contact.sector.kn,
        cfg.contact.sector.mu,
        cfg.contact.wall.mu
    );
}

/// Section 1: the measured strengths F_I, their two Weibull fits and the goodness of fit.
fn write_measured_strengths(w: &mut String, cal: &Calibration) {
    let cfg = &cal.config;
    let f = &cal.peak_force;
    let conf = 100.0 * cfg.calibrate.confidence;
    let _ = writeln!(w, "## 1. Measured URC strengths\n");
    let _ = writeln!(
        w,
        "{} shells from `{}`: F_I = {:.2} +- {:.2} N (mean +- sample sd){}.\n",
        f.n,
        cal.measurements_file.display(),
        f.mean,
        f.std_dev,
        cal.mean_displacement_m.map_or(String::new(), |d| format!(
            ", mean displacement at peak {:.4} mm",
            d * 1e3
        ))
    );
    let _ = writeln!(
        w,
        "Survival probability by rank: {}. Intervals at {conf:.0} %.\n",
        f.survival_estimator
    );
    let _ = writeln!(w, "| fit of F_I | m | x0 (N) | how |");
    let _ = writeln!(w, "|---|---|---|---|");
    let r = &f.regression;
    let _ = writeln!(
        w,
        "| linearised regression (the paper's) | {:.3} {} | {:.2} {} | least squares of ln(ln(1/Ps)) on ln x, R2 = {:.4}; intervals: parametric bootstrap, {} replicates, seed {}, of the pivots m_hat/m and m ln(x0_hat/x0) |",
        r.law.modulus,
        interval(r.modulus_interval, 3),
        r.law.scale,
        interval(r.scale_interval, 2),
        r.r_squared,
        f.bootstrap.0,
        f.bootstrap.1
    );
    let m = &f.maximum_likelihood;
    let _ = writeln!(
        w,
        "| maximum likelihood | {:.3} {} | {:.2} {} | score equations by Brent's method; intervals: profile likelihood (drop of chi2_1/2) |",
        m.law.modulus,
        interval(m.modulus_interval, 3),
        m.law.scale,
        interval(m.scale_interval, 2)
    );
    let g = &f.goodness_of_fit;
    let _ = writeln!(
        w,
        "\nGoodness of fit of the maximum-likelihood law: Kolmogorov-Smirnov D = {:.4} (p = {:.3}), Anderson-Darling A2 = {:.4} (p = {:.3}); p-values by parametric bootstrap with a refit per replicate (Lilliefors), so that fitting the parameters is accounted for. A p-value below {:.2} would reject the Weibull law.\n",
        g.distance.kolmogorov_smirnov,
        g.kolmogorov_smirnov_p_value,
        g.distance.anderson_darling,
        g.anderson_darling_p_value,
        1.0 - cfg.calibrate.confidence
    );
}

/// Section 2: f_II* from the measured shear failure force.
fn write_shear_strength(w: &mut String, cal: &Calibration) {
    let cfg = &cal.config;
    let c = &cal.calibrated;
    let t = &cfg.tube;
    let _ = writeln!(w, "## 2. f_II* from the shear failure force\n");
    let _ = writeln!(
        w,
        "f_II* = F_II / (cracks x links per crack) = {} / ({} x {}) = {:.2} N ({} links per interface x N_axial = {}).\n",
        cfg.measurements.shear_failure_force,
        cfg.measurements.shear_cracks,
        LINKS_PER_INTERFACE * t.n_axial,
        c.strength_tangential,
        LINKS_PER_INTERFACE,
        t.n_axial
    );
}

/// Section 3: the search for k_I, run by run.
fn write_stiffness_search(w: &mut String, cal: &Calibration) {
    let cfg = &cal.config;
    let ss = &cal.stiffness_search;
    let _ = writeln!(w, "## 3. k_I from the shell stiffness\n");
    let _ = writeln!(
        w,
        "Target K = {:.4e} N/m ({}). Brent's method on ln(K_sim/K) over ln k_I, each evaluation a simulated URC (plates at {} m/s, stopped at primary breakage), tolerance {:.2} % on K. K_sim = peak force / displacement at peak, as measured.\n",
        ss.target_n_per_m,
        cal.target_stiffness.1,
        cfg.urc.plate_velocity,
        100.0 * ss.tolerance
    );
    let _ = writeln!(
        w,
        "| run | k_I (N/m) | K_sim (N/m) | K_sim/K - 1 | peak (N) | at (mm) | alpha | steps | wall (s) |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|---|");
    for (i, r) in ss.runs.iter().enumerate() {
        let _ = writeln!(
            w,
            "| {}{} | {:.5e} | {:.5e} | {:+.3} % | {:.2} | {:.4} | {:.4} | {} | {:.1} |",
            i,
            if i == ss.solution { " (solution)" } else { "" },
            r.links.k_normal,
            r.stiffness_n_per_m,
            100.0 * (r.stiffness_n_per_m / ss.target_n_per_m - 1.0),
            r.peak_force_n,
            r.displacement_at_peak_m * 1e3,
            r.alpha,
            r.steps,
            r.wall_time_s
        );
    }
}

/// Section 4: alpha in the solution run and the f_I* law it gives.
fn write_alpha(w: &mut String, cal: &Calibration) {
    let f = &cal.peak_force;
    let c = &cal.calibrated;
    let best = cal.stiffness_search.best();
    let _ = writeln!(w, "\n## 4. alpha and the f_I* distribution\n");
    let _ = writeln!(
        w,
        "alpha = F_I / f_I* = {:.2} N / {:.2} N = {:.4} in the solution run. f_I* = F_I / alpha: m = {:.3}, x0 = {:.2} N, mean {:.2} N ({} fit of F_I; the other fit gives x0 = {:.2} N).\n",
        best.peak_force_n,
        best.links.strength_normal,
        c.alpha,
        c.strength_normal_modulus,
        c.strength_normal_scale,
        c.strength_normal_mean,
        method_name(c.weibull_fit),
        match c.weibull_fit {
            super::config::WeibullMethod::MaximumLikelihood => f.regression.law.scale,
            super::config::WeibullMethod::Regression => f.maximum_likelihood.law.scale,
        } / c.alpha
    );
}

/// Section 5: the URC and shear checks with the calibrated links.
fn write_checks(w: &mut String, cal: &Calibration) {
    let f = &cal.peak_force;
    let ss = &cal.stiffness_search;
    let v = &cal.verification;
    let sh = &cal.shear;
    let _ = writeln!(w, "## 5. Checks\n");
    let _ = writeln!(
        w,
        "- URC at k_I = {:.4e} N/m and f_I* = mean measured F_I / alpha = {:.2} N: peak {:.2} N vs mean measured {:.2} N ({:+.2} %), stiffness {:.4e} N/m vs target ({:+.2} %).",
        v.links.k_normal,
        v.links.strength_normal,
        v.peak_force_n,
        f.mean,
        100.0 * (v.peak_force_n / f.mean - 1.0),
        v.stiffness_n_per_m,
        100.0 * (v.stiffness_n_per_m / ss.target_n_per_m - 1.0)
    );
    let _ = writeln!(
        w,
        "- In-plane shear with these links and f_II* = {:.2} N: failure at {:.1} N vs measured {} N ({:+.1} %); interfaces broken at {:?} degrees (0 and 180 are the shear plane).\n",
        sh.links.strength_tangential,
        sh.peak_force_n,
        sh.measured_force_n,
        100.0 * (sh.ratio - 1.0),
        sh.broken_at_deg
    );
}

/// Section 6: the calibrated values beside the paper's.
fn write_against_paper(w: &mut String, cal: &Calibration) {
    let c = &cal.calibrated;
    let t = &cal.config.tube;
    let _ = writeln!(w, "## 6. Against the paper (its section 3)\n");
    let _ = writeln!(w, "| parameter | this calibration | paper |");
    let _ = writeln!(w, "|---|---|---|");
    let k24 = crate::model::link_law::scaled_link_stiffness(c.k_normal, t.n_circ, 24);
    let ours = [
        format!("{:.3}", c.strength_normal_modulus),
        format!("{:.2}", c.strength_normal_scale),
        if t.n_circ == 24 {
            format!("{k24:.4e}")
        } else {
            format!(
                "{k24:.4e} (by the scaling rule from {:.4e} at {} sectors)",
                c.k_normal, t.n_circ
            )
        },
        format!("{:.4}", c.alpha),
        format!("{:.2}", c.strength_tangential),
    ];
    for ((what, paper, unit), o) in PAPER.iter().zip(ours) {
        let _ = writeln!(w, "| {what} | {o} {unit} | {paper} {unit} |");
    }
}

/// The figures, one image each.
fn write_figures(w: &mut String, figures: &[String]) {
    let _ = writeln!(w, "\n## Figures\n");
    for fig in figures {
        let _ = writeln!(w, "![{fig}](plots/{fig}.png)\n");
    }
}

/// The console summary.
pub fn print(cal: &Calibration) {
    let c = &cal.calibrated;
    let f = &cal.peak_force;
    let m = &f.maximum_likelihood;
    println!(
        "calibrate: {} shells, F_I = {:.2} +- {:.2} N; Weibull of F_I: regression m = {:.3}, x0 = {:.2} N; maximum likelihood m = {:.3} {}, x0 = {:.2} {} N",
        f.n,
        f.mean,
        f.std_dev,
        f.regression.law.modulus,
        f.regression.law.scale,
        m.law.modulus,
        interval(m.modulus_interval, 3),
        m.law.scale,
        interval(m.scale_interval, 2)
    );
    println!(
        "  k_I = {:.4e} N/m ({} URC runs, stiffness {:.4e} N/m for target {:.4e}); alpha = {:.4}; f_I*: m = {:.3}, x0 = {:.2} N; f_II* = {:.2} N",
        c.k_normal,
        cal.stiffness_search.runs.len(),
        cal.stiffness_search.best().stiffness_n_per_m,
        cal.stiffness_search.target_n_per_m,
        c.alpha,
        c.strength_normal_modulus,
        c.strength_normal_scale,
        c.strength_tangential
    );
    println!(
        "  checks: URC peak {:.2} N at f_I* = mean F_I / alpha (measured mean {:.2} N); shear failure {:.1} N (measured {} N)",
        cal.verification.peak_force_n, f.mean, cal.shear.peak_force_n, cal.shear.measured_force_n
    );
}
