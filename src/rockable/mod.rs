//! Interoperability with Rockable, the native DEM code of the paper (github.com/richefeu/rockable):
//! its shape libraries and configuration files are read and written, and runs are compared with its
//! TrackBody outputs.
//!
//! # Mapping (native keyword -> shellcrush)
//! | native | shellcrush | note |
//! |---|---|---|
//! | particles of one `cluster`, one shape | one tube (`[tube]` inferred from the shape's vertices) | the shape must be a sector as [`crate::geometry::TubeGeometry`] builds it; the N_circ x N_axial sectors are matched to their places in the tube |
//! | driven particles (`nDriven`), one flat face | [`crate::io::sample::SampleWall`] planes | the plane is the face dilated by the shape radius; a finite plate becomes an infinite plane |
//! | `Control _x_Vel_`/`_y_Vel_`/`_z_Vel_ i v` (drivingSystem.txt) | wall velocity | other controls are refused |
//! | `Interfaces` (vertex-vertex bonds) | glued interfaces and their links | interfaces of the tube missing from the file are broken |
//! | `knInnerBond`, `ktInnerBond` | `links.k_normal`, `links.k_tangential` with `reference_n_circ` = N_circ | no scaling |
//! | `fn0InnerBond`, `ft0InnerBond`, `powInnerBond` | `links.strength_normal`, `strength_tangential`, `q` | native yield (\|ft\|/ft0)^pow + (\|mom\|/mom0)^pow - fn/fn0 - 1, fn > 0 in compression = ours without the moment term |
//! | `mom0InnerBond` | (none) | unset, it is 0 in the native code and its yield is NaN: bonds never break (warned); a finite value is not modelled (warned); exports write 1e20 |
//! | `en2InnerBond` | (none) | links are undamped: values < 1 are warned; exports write 1. The native bond's tangential viscosity accumulates into its spring; ours has none |
//! | `knContact`, `ktContact`, `muContact`, `en2Contact` (sector group with itself / with the walls' group) | `[contact.sector]`, `[contact.wall]` | damping 2 zeta sqrt(kn m_eff), zeta = -ln e / sqrt(ln^2 e + pi^2), e = sqrt(en2), both codes |
//! | `krContact`, `murContact`, `krInnerBond` | (none) | non-zero values are warned |
//! | `dt`, `numericalDampingCoeff`, `gravity` | `engine.dt`, `engine.cundall_damping`, `engine.gravity` | |
//! | `density` of the sector group, shape `volume`, `I/m` | tube density, [`crate::io::sample::SectorMass`] | the native Monte-Carlo values are kept |
//!
//! Not carried over: the forces of bonds and contacts (the springs start relaxed; a warning counts the
//! non-zero ones), contact histories, accelerations.

pub mod compare;
pub mod compare_oedometer;
pub mod conf_file;
pub mod driving;
pub mod export;
pub mod import;
pub mod shape_file;
pub mod tokens;

use std::path::PathBuf;

/// An error in a native file: the file, the line when known, and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct RockableError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for RockableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.path.display(), self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl std::error::Error for RockableError {}
