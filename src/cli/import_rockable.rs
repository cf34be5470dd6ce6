//! `shellcrush import-rockable`: a Rockable configuration read as a sample, with the model config
//! its laws map to and an import report.

use crate::rockable;
use std::path::PathBuf;

/// `shellcrush import-rockable` arguments.
#[derive(clap::Args, Debug)]
pub struct ImportRockableArgs {
    /// The native configuration (input.txt, conf<N>).
    conf: PathBuf,
    /// Shape library (default: the conf's shapeFile, next to the conf).
    #[arg(long)]
    shapes: Option<PathBuf>,
    /// Driving system (default: drivingSystem.txt next to the conf, if present).
    #[arg(long)]
    driving: Option<PathBuf>,
    /// Sample file to write.
    #[arg(long)]
    out: PathBuf,
}

/// Writes the sample to OUT, its model config to OUT with the extension .toml and the import report
/// to OUT with the extension .import.json, and prints what was read.
pub fn run(args: ImportRockableArgs) -> Result<(), String> {
    let ImportRockableArgs {
        conf,
        shapes,
        driving,
        out,
    } = args;
    let opts = rockable::import::ImportOptions { shapes, driving };
    let imp = rockable::import::import(&conf, &opts).map_err(|e| e.to_string())?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        crate::io::ensure_dir(dir).map_err(|e| e.to_string())?;
    }
    imp.sample.write(&out).map_err(|e| e.to_string())?;
    let toml_path = out.with_extension("toml");
    std::fs::write(&toml_path, imp.config_toml())
        .map_err(|e| format!("cannot write {}: {e}", toml_path.display()))?;
    let report_path = out.with_extension("import.json");
    crate::io::write_json_atomic(&report_path, &imp.report).map_err(|e| e.to_string())?;
    let r = &imp.report;
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "import-rockable: {} particles -> {} tube(s) of {} sectors and {} wall(s); {} interfaces holding ({} bonds), {} broken; {} contact records",
        r.particles,
        r.tubes,
        r.sectors_per_tube,
        r.walls,
        r.interfaces_holding,
        r.bonds,
        r.interfaces_broken,
        r.contacts_in_file
    );
    println!(
        "  tube {:?}; vertices match this program's sector to {:.1e} m; bond gaps up to {:.1e} m",
        imp.sample.tube, r.max_vertex_mismatch_m, r.max_bond_gap_m
    );
    if let (Some(vf), Some(i)) = (r.volume_file_m3, r.inertia_per_mass_file_m2) {
        println!(
            "  sector volume {vf:e} m3 from the shape file (ours {:e}, {:+.3} %); I/m {:?} m2 (ours {:?}): the file's values are kept",
            r.volume_ours_m3,
            100.0 * (r.volume_ours_m3 - vf) / vf,
            i,
            r.inertia_per_mass_ours_m2
        );
    }
    println!(
        "  outputs: {} (sample), {} (model config{}), {}",
        out.display(),
        toml_path.display(),
        if imp.is_urc {
            " with [urc]: run `shellcrush urc CONFIG --sample SAMPLE`"
        } else {
            ""
        },
        report_path.display()
    );
    Ok(())
}
