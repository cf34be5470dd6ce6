//! `shellcrush compare`: a URC, shear or oedometer run of ours against a native run.

use super::common::recorded;
use crate::config::flags;
use crate::io::run_record::RunClock;
use crate::rockable;
use std::path::PathBuf;

/// `shellcrush compare` arguments.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// Our run directory (urc.csv or shear.csv, summary.json).
    ours: PathBuf,
    /// The native run directory (drivingSystem.txt, dataExtractors.txt, its TrackBody files, conf*).
    theirs: PathBuf,
    /// Output directory (default: OURS/compare).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Fail (exit 1) when the peak forces differ by more than this fraction.
    #[arg(long, value_parser = flags::non_negative)]
    max_peak_difference: Option<f64>,
}

/// Writes the comparison into OUT (default: OURS/compare), records it in OUT/run.json and prints it;
/// fails when the peak forces differ by more than --max-peak-difference.
pub fn run(args: CompareArgs, clock: &RunClock) -> Result<(), String> {
    let CompareArgs {
        ours,
        theirs,
        out,
        max_peak_difference,
    } = args;
    let out = out.unwrap_or_else(|| ours.join("compare"));
    if rockable::compare_oedometer::is_oedometer_run(&ours) {
        if max_peak_difference.is_some() {
            return Err("--max-peak-difference applies to URC and shear comparisons; an oedometer run has no peak".into());
        }
        let c = rockable::compare_oedometer::compare_oedometer(&ours, &theirs, &out);
        let what = serde_json::json!({ "ours": ours, "theirs": theirs });
        let status = c.as_ref().map(|_| None).map_err(String::clone);
        recorded(clock, &out, "compare", &what, status)?;
        print_oedometer_comparison(&c?, &out);
        return Ok(());
    }
    let c = rockable::compare::compare(&ours, &theirs, &out);
    let what = serde_json::json!({ "ours": ours, "theirs": theirs });
    recorded(
        clock,
        &out,
        "compare",
        &what,
        c.as_ref().map(|_| None).map_err(String::clone),
    )?;
    let c = c?;
    print_comparison(&c, &out);
    if let Some(tol) = max_peak_difference
        && c.peak_force_relative_difference.abs() > tol
    {
        return Err(format!(
            "peak forces differ by {:.2} %, more than --max-peak-difference {:.2} %",
            100.0 * c.peak_force_relative_difference.abs(),
            100.0 * tol
        ));
    }
    Ok(())
}

/// Prints the comparison of two oedometer runs.
fn print_oedometer_comparison(
    c: &rockable::compare_oedometer::OedometerComparison,
    out: &std::path::Path,
) {
    let s = |x: Option<f64>| x.map_or("none".to_string(), |x| format!("{x:.4}"));
    println!(
        "compare (oedometer): strain {:.4} to {:.4} in common, RMS log10(stress ours/native) {} ({} up to the first break)",
        c.strain_from,
        c.strain_to,
        s(c.stress_log10_rms),
        s(c.stress_log10_rms_to_first_break)
    );
    println!(
        "  first break at strain {} (ours) vs {} (native, between snapshots from {}); 10 % broken at {} vs {}",
        s(c.first_break_strain_ours),
        s(c.first_break_strain_theirs),
        s(c.first_break_strain_theirs_after),
        s(c.strain_at_10_percent_broken_ours),
        s(c.strain_at_10_percent_broken_theirs)
    );
    println!("  outputs: {}", out.display());
}

/// Prints the comparison of two URC or shear runs.
fn print_comparison(c: &rockable::compare::Comparison, out: &std::path::Path) {
    println!(
        "compare: peak {:.3} N at {:.4} mm (ours) vs {:.3} N at {:.4} mm (native): {:+.2} % force, {:+.2} % displacement",
        c.peak_force_ours_n,
        c.displacement_at_peak_ours_m * 1e3,
        c.peak_force_theirs_n,
        c.displacement_at_peak_theirs_m * 1e3,
        100.0 * c.peak_force_relative_difference,
        100.0 * c.displacement_at_peak_relative_difference
    );
    let mm = |d: Option<f64>| d.map_or("none".to_string(), |d| format!("{:.4} mm", d * 1e3));
    println!(
        "  primary breakage (force drop below 80 % of its maximum): ours {}, native {}",
        mm(c.primary_breakage_ours_m),
        mm(c.primary_breakage_theirs_m)
    );
    for (name, d) in [
        ("to the peak", &c.distance_to_peak),
        ("whole", &c.distance_whole),
    ] {
        println!(
            "  curve distance {name} (0-{:.4} mm): max {:.3} N ({:.2} % of the native peak), RMS {:.3} N ({:.2} %)",
            d.to_m * 1e3,
            d.max_n,
            100.0 * d.max_relative,
            d.rms_n,
            100.0 * d.rms_relative
        );
    }
    let ours: Vec<String> = c
        .breakage_ours
        .iter()
        .map(|b| format!("{:.4} mm", b.displacement_m * 1e3))
        .collect();
    println!(
        "  breakage, ours: {} interfaces at [{}]",
        ours.len(),
        ours.join(", ")
    );
    let theirs: Vec<String> = c
        .breakage_theirs
        .iter()
        .map(|b| {
            format!(
                "{} by t = {:e} s ({:.4} mm)",
                b.broken_interfaces,
                b.time_s,
                b.displacement_m * 1e3
            )
        })
        .collect();
    println!("  breakage, native (snapshots): [{}]", theirs.join(", "));
    println!("  outputs: {}", out.display());
}
