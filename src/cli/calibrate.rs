//! `shellcrush calibrate`: the link parameters calibrated on measured single-shell tests (the paper's
//! section 3).

use crate::calibrate::measurements::UrcMeasurements;
use crate::calibrate::{CalibrateArgs, calibrate, load, report};
use crate::io::run_record::RunClock;

/// Runs the calibration into OUT, records it in OUT/run.json, then writes its parameter file, report
/// and figures and prints its summary.
pub fn run(args: CalibrateArgs) -> Result<(), String> {
    let clock = RunClock::start();
    let cfg = load(&args.config)?;
    let cal = UrcMeasurements::read(&cfg.measurements.urc_csv)
        .and_then(|meas| Ok((calibrate(&cfg, &meas, &args.out)?, meas)));
    let steps = cal.as_ref().ok().map(|(c, _)| {
        let runs = &c.stiffness_search.runs;
        runs.iter().map(|r| r.steps).sum::<u64>() + c.verification.steps + c.shear.steps
    });
    let outcome = cal.as_ref().map(|_| ()).map_err(String::as_str);
    clock.write(&args.out, "calibrate", &cfg, steps, outcome)?;
    let (cal, meas) = cal?;
    let files = report::write(&cal, &meas, &args.config, &args.out)?;
    report::print(&cal);
    println!("  outputs: {}", files.join(", "));
    Ok(())
}
