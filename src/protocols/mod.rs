//! Protocols: tests that build a scene, drive the engine's walls and observe its state.
//!
//! Protocols use only the engine's public interface (wall drives, read-only state); they never reach into
//! its internals.

pub mod deposit;
pub mod difference;
pub mod error;
pub mod oedometer;
pub mod packing;
pub mod predict;
pub mod run_options;
pub mod shear;
pub mod single_shell;
pub mod urc;

pub use error::RunError;
pub use run_options::{RunEnd, RunOptions};

/// Checks a checkpoint's engine clock: its `state.time` is `state.steps` steps of `dt` from time 0
/// (the DEM stage of a settling and the oedometer's compression both start there), within the
/// rounding of the sum.
pub(crate) fn check_resumed_clock(
    state: &crate::engine::state::EngineState,
    dt: f64,
) -> Result<(), String> {
    let expected = state.steps as f64 * dt;
    if (state.time - expected).abs() > 1e-6 * expected + dt {
        return Err(format!(
            "state.steps = {} steps of {dt:e} s make {expected:e} s, not its state.time = {:e} s",
            state.steps, state.time
        ));
    }
    Ok(())
}
