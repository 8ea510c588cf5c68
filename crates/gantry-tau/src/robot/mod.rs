//! The robot: the user-editable description ([`RobotParams`]), the validated general model
//! ([`Robot`]), the per-chain models ([`ChainModel`]) and the embedded samples.

mod chain_model;
mod layout;
mod mass;
mod model;
mod params;
pub mod samples;
pub mod track_map;
mod validate;

pub use chain_model::{Chain, ChainMasses, ChainModel, TrackLayout};
pub use layout::{Layout, check_layout, home_pose};
pub(crate) use mass::MassDistribution;
pub use model::{Link, Plate, Robot, Track};
pub use params::{
    AssemblyParams, FkSolution, FrictionParams, IkBranch, LinkParams, PlateParams, RobotParams,
    TrackParams,
};
pub use track_map::{TrackMap, TrackMapParams};
pub use validate::{
    MAX_COORDINATE, MAX_FRICTION, MAX_GRAVITY, MAX_INERTIA, MAX_LENGTH, MAX_MASS, MAX_TRACK_SCALE,
    MIN_LENGTH, MIN_TRACK_SCALE,
};
