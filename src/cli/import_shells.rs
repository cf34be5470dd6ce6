//! `shellcrush import-shells`: a sample from detected shells, tubes at the detected poses, small
//! overlaps resolved.

use crate::protocols::deposit::DepositEngine;
use crate::xray::import::{ImportConfig, ImportShellsArgs, import_shells, read_detections};

/// Makes the sample into OUT and prints its summary.
pub fn run(args: ImportShellsArgs) -> Result<(), String> {
    let cfg: ImportConfig =
        crate::config::load(args.config.as_deref()).map_err(|e| e.to_string())?;
    // Its errors name the config file (those of a run with it are checked again inside).
    cfg.validate()
        .map_err(|e| super::common::in_config(&args.config, e))?;
    let detections = read_detections(&args.detections)?;
    let progress = crate::io::status::progress_mode() == crate::io::status::ProgressMode::Auto
        && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let (_, s, _) = import_shells(
        &cfg,
        &detections,
        &args.detections,
        Some(&args.out),
        progress,
    )?;
    let engine = match s.settle.engine {
        DepositEngine::Rapier => "rapier + DEM",
        DepositEngine::Dem => "DEM",
    };
    println!(
        "import-shells: {} tubes, overlap {:.3e} m -> {:.3e} m ({engine}, {}), displacement max {:.3e} m / median {:.3e} m, rotation max {:.3} / median {:.3} deg, n = {:.0} /m3; outputs: {}",
        s.n_tubes,
        s.max_overlap_before_m,
        s.max_overlap_after_m,
        if s.gravity { "gravity" } else { "no gravity" },
        s.max_displacement_m,
        s.median_displacement_m,
        s.max_rotation_deg,
        s.median_rotation_deg,
        s.number_density_per_m3,
        args.out.display()
    );
    Ok(())
}
