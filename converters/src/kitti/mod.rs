//! KITTI layouts: raw (`<date>/<date>_drive_<NNNN>_sync/`, what `pykitti.raw` loads) and
//! odometry (`sequences/NN/`, `poses/NN.txt`, what `pykitti.odometry` loads).

mod calib_files;
mod layout;
mod oxts;

pub use calib_files::{kitti_frame_names, odometry_calib_txt, raw_calib_files};
pub use layout::{local_timestamp, KittiMapping, KittiOdometryLayout, KittiRawLayout};
pub use oxts::{OxtsSource, DATAFORMAT_TXT};
