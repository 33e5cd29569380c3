//! Odometry: trajectories from FastLIO2, LIO-SAM, wheel odometry, GNSS and user files, as
//! poses of the vehicle (base_link) in a world frame anchored at the run start, interpolated
//! at any stamp, and compared with each other.

mod compare;
mod files;
mod geodesy;
mod sources;
mod trajectory;

pub use compare::{
    absolute_error, relative_error_per_metre, umeyama_rigid, ErrorStats, SourceComparison,
};
pub use files::{read_kitti, read_tum, write_kitti, write_tum};
pub use geodesy::{ecef_to_geodetic, geodetic_to_ecef, EnuFrame};
pub(crate) use sources::{gnss_in_enu, role_views, vehicle_in};
pub use sources::{load_source, OdometrySource};
pub use trajectory::{PoseError, Trajectory};
