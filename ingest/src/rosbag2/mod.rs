//! ROS2 bag folders: `metadata.yaml` (versions 1 to 9), storage files in sqlite3 (`.db3`) or
//! MCAP, rosbag2's file and message compression (zstd); and the writers.

mod db3;
mod folder;
mod metadata;
mod writer;

pub use db3::Db3Reader;
pub use folder::open_folder;
pub use metadata::{BagMetadata, TopicMetadata, TopicWithCount};
pub use writer::{Rosbag2Storage, Rosbag2Writer};
