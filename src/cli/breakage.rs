//! `shellcrush breakage`: b and e* by both definitions of a broken tube over a whole oedometer run,
//! from its last checkpoint (a finished run is not run again).

use crate::analysis::packing::TubeBreaks;
use crate::analysis::void_ratio::modified_void_ratio_of;
use crate::io::{OedometerRow, Sample, read_rows};
use crate::protocols::oedometer::breakage::{breakage_markers, run_breakage};
use std::path::{Path, PathBuf};

/// `shellcrush breakage` arguments.
#[derive(clap::Args, Debug)]
pub struct BreakageArgs {
    /// Oedometer run directory (its checkpoint and oedometer.csv); writes tube_breaks.csv and
    /// breakage_definitions.csv there.
    run: PathBuf,
    /// The sample the run started from (default: RUN/deposit/sample.json).
    #[arg(long)]
    sample: Option<PathBuf>,
}

/// Reads the run's breakage history, checks that it gives the CSV's b at every row, and writes, per
/// tube, when it broke by either definition (tube_breaks.csv), per row of oedometer.csv, b and e* by
/// both (breakage_definitions.csv), and the paper's markers by both (breakage_definitions.json).
pub fn run(args: BreakageArgs) -> Result<(), String> {
    let sample_path = args
        .sample
        .clone()
        .unwrap_or_else(|| args.run.join("deposit").join("sample.json"));
    let sample = Sample::read(&sample_path)?;
    let history = run_breakage(&args.run, &sample).map_err(|e| e.to_string())?;
    let csv = args.run.join("oedometer.csv");
    let rows: Vec<OedometerRow> = read_rows(&csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    let e0 = history.tube_void_ratio;
    // Per row: (strain, b, e*) by each definition, b counted from the tubes' break times.
    let by = |at: fn(&TubeBreaks) -> Option<f64>| -> Vec<(f64, f64, f64)> {
        rows.iter()
            .map(|r| {
                let broken = history
                    .tubes
                    .iter()
                    .filter(|t| at(t).is_some_and(|x| x <= r.time_s))
                    .count();
                let b = broken as f64 / history.tubes.len() as f64;
                (
                    r.strain_axial,
                    b,
                    modified_void_ratio_of(r.void_ratio, b, e0),
                )
            })
            .collect()
    };
    let (fragmented, opened) = (by(|t| t.fragmented_at), by(|t| t.opened_at));
    // The history must give the b the run wrote, row by row: else the state and the CSV disagree.
    let differing: Vec<usize> = (0..rows.len())
        .filter(|&k| fragmented[k].1 != rows[k].breakage_ratio)
        .map(|k| k + 2)
        .collect();
    if let Some(first) = differing.first() {
        return Err(format!(
            "{}: the checkpoint's break times give another b than the CSV at {} of {} rows (first: row {first}): is the checkpoint this run's last one?",
            csv.display(),
            differing.len(),
            rows.len()
        ));
    }
    let mut out = String::from(
        "time_s,strain_axial,stress_top_pa,void_ratio,breakage_ratio,breakage_ratio_opened,modified_void_ratio,modified_void_ratio_opened,phase,step\n",
    );
    for ((r, f), o) in rows.iter().zip(&fragmented).zip(&opened) {
        let values = [
            r.time_s,
            r.strain_axial,
            r.stress_top_pa,
            r.void_ratio,
            f.1,
            o.1,
            f.2,
            o.2,
            r.phase,
            r.step,
        ];
        let line: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    write(&args.run.join("breakage_definitions.csv"), &out)?;
    let markers = serde_json::json!({
        "run": args.run,
        "tubes": history.tubes.len(),
        "tube_void_ratio": e0,
        "fragmented": breakage_markers(&fragmented),
        "opened": breakage_markers(&opened),
    });
    let json = args.run.join("breakage_definitions.json");
    crate::io::write_json_atomic(&json, &markers).map_err(|e| e.to_string())?;
    let mut tubes = String::from("tube,fragmented_at_s,opened_at_s\n");
    for (k, t) in history.tubes.iter().enumerate() {
        let time = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:e}"));
        tubes.push_str(&format!(
            "{k},{},{}\n",
            time(t.fragmented_at),
            time(t.opened_at)
        ));
    }
    write(&args.run.join("tube_breaks.csv"), &tubes)?;
    let happened = |at: fn(&TubeBreaks) -> Option<f64>| {
        history.tubes.iter().filter(|t| at(t).is_some()).count()
    };
    println!(
        "breakage: {} tubes, {} fragmented and {} opened at the checkpoint; b from the break times equals the CSV's at all {} rows; outputs: {}",
        history.tubes.len(),
        happened(|t| t.fragmented_at),
        happened(|t| t.opened_at),
        rows.len(),
        args.run.display()
    );
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    crate::io::write_text_atomic(path, text).map_err(|e| e.to_string())
}
