//! `shellcrush find-shells`: the shells of a 3D binary image found (the paper's 3DShellFinder), with
//! the |cos alpha| pdf, the number density and, with --truth, the comparison with a rendered image's.

use crate::xray::FindShellsArgs;

/// Finds the shells, writes their files into OUT and prints the summary line; the driver stays with
/// the finder ([`crate::xray::find_shells_main`]), whose output writers it shares.
pub fn run(args: FindShellsArgs) -> Result<(), String> {
    crate::xray::find_shells_main(&args)
}
