//! shellcrush: discrete element simulation of brittle hollow tubes (shells) made of glued sectors.
//!
//! Data flows one way: config -> scene -> engine -> observers -> outputs.
//! - [`geometry`]: sphero-polyhedra, mass properties, the tube and its sectors;
//! - [`scene`]: bodies, interfaces and walls handed to the engine;
//! - [`engine`]: the DEM loop (links, contacts, walls, neighbour lists, integration);
//! - [`protocols`]: single-shell tests that drive the engine's walls and observe its state;
//! - [`calibrate`]: model parameters from measured single-shell tests; [`batch`]: parameter sweeps;
//! - [`config`]: TOML configs with units and validation; [`io`]: CSV and JSON outputs; [`cli`], with
//!   [`interrupt`] (a long run stopped by a signal checkpoints first); [`memory`]: what fits this
//!   machine's memory, [`machine`]: how many threads its cores take.

// Validation writes `!(x > 0.0)` on purpose: NaN must fail it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod analysis;
pub mod batch;
pub mod bench;
pub mod calibrate;
pub mod cli;
pub mod config;
pub mod engine;
pub mod geometry;
pub mod interrupt;
pub mod io;
pub mod machine;
pub mod math;
pub mod memory;
pub mod model;
pub mod plot;
pub mod protocols;
pub mod rockable;
pub mod scene;
pub mod xray;
