//! The physical model below the scene and the engine: the interaction laws (the penalty contact law,
//! the paper's link law) as small pure functions, and the walls (planes and cylinders with their drives).
//! The scene is built from these and the engine applies them; neither is imported here.

pub mod contact_law;
pub mod link_law;
pub mod walls;
