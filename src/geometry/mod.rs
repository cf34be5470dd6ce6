//! Geometry: sphero-polyhedral shapes, their mass properties, and the tube (shell) made of sectors.

pub mod features;
pub mod mass_properties;
pub mod overlap;
pub mod sphero_polyhedron;
pub mod tube;

pub use mass_properties::MassProperties;
pub use sphero_polyhedron::{Face, ShapeError, SpheroPolyhedron};
pub use tube::{SectorPlacement, TubeGeometry};
