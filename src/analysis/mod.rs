//! State variables of a packing and the paper's analytic model: void ratios, breakage ratio, grading by
//! simulated sieving, orientation statistics, and e*(strain). Pure functions; the oedometer protocol feeds
//! them with what it observes of the engine.

pub mod fit;
pub mod inertial_number;
pub mod orientation;
pub mod packing;
pub mod prediction;
pub mod roots;
pub mod sieving;
pub mod void_ratio;
pub mod weibull;
