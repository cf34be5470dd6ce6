//! The DEM engine: state, interactions (links, contacts, walls), neighbour lists and integration.
//!
//! Not Rapier's pipeline: links are plain data in the force loop and contacts are persistent feature
//! pairs, as in sphero-polyhedral DEM (Rockable).

pub mod bodies;
pub mod contact_list;
pub mod contacts;
pub mod core;
pub mod counters;
pub mod gather;
pub mod implicit_damping;
pub mod integrator;
pub mod kinematics;
pub mod links;
pub mod neighbours;
pub mod params;
pub mod state;
pub mod timestep;
pub mod wall_contacts;

pub use self::core::{Engine, EngineError};
pub use params::{EngineParams, TimeStep};
pub use state::EngineState;
