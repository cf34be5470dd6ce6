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
