//! The robot: the user-editable description ([`RobotParams`]), the validated general model
//! ([`Robot`]), the per-chain models ([`ChainModel`]) and the embedded samples.

mod chain_model;
mod layout;
mod mass;
mod model;
mod params;
mod region;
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
pub use region::{
    GANTRY_TAU_CAMPAIGN_BOX, GANTRY_TAU_CART_MASS, GANTRY_TAU_LINK_LENGTH, GANTRY_TAU_MOVE_END,
    GANTRY_TAU_WORKSPACE_BOX, PAPER_CENTRE, PAPER_HELIX_PITCH, PAPER_HELIX_RADIUS, WorkRegion,
};
pub use track_map::{TrackMap, TrackMapParams};
pub use validate::{
    MAX_COORDINATE, MAX_FRICTION, MAX_GRAVITY, MAX_INERTIA, MAX_LENGTH, MAX_MASS, MAX_TRACK_SCALE,
    MIN_LENGTH, MIN_TRACK_SCALE,
};
