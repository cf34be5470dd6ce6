//! The error of every protocol run and of the commands built on them, as one line naming the key or
//! the file: a bad config value, a bad input file, a condition met while running, an output that could
//! not be written.

use crate::engine::EngineError;
use crate::geometry::ShapeError;
use crate::io::OutputError;
use crate::scene::GlueError;
use std::path::PathBuf;

/// Any failure of a protocol run, as one line.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Bad configuration value (the message names the key and the fix).
    #[error("{0}")]
    Config(String),
    /// An input file that cannot be read or is not what it should be (a checkpoint, a series).
    #[error("{}: {reason}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// The sample a run was given (`--sample`) is not what the run needs or contradicts itself; the
    /// command names the file.
    #[error("{0}")]
    Sample(String),
    /// Invalid sector shape.
    #[error("sector shape: {0}")]
    Shape(#[from] ShapeError),
    /// Tube assembly failed.
    #[error("{0}")]
    Glue(#[from] GlueError),
    /// Engine refused the setup.
    #[error("{0}")]
    Engine(#[from] EngineError),
    /// Output could not be written.
    #[error("{0}")]
    Output(#[from] OutputError),
    /// The run went wrong while running (a target never reached, non-finite state, a sector thrown
    /// out of its cell).
    #[error("{0}")]
    Runtime(String),
}

impl RunError {
    /// A bad input file.
    pub fn input(path: impl Into<PathBuf>, reason: impl std::fmt::Display) -> Self {
        RunError::Input {
            path: path.into(),
            reason: reason.to_string(),
        }
    }
}
