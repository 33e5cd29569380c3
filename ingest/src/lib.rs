//! Reading (and, for tests and synthetic runs, writing) robot recordings: ROS1 bags, ROS2 bag
//! folders (sqlite3 `.db3` or `.mcap`) and plain MCAP files, with every message decoded from the
//! definitions the file carries.

pub mod bag1;
pub mod codec;
pub mod compression;
pub mod container;
pub mod error;
#[doc(hidden)]
pub mod fuzzing;
pub mod inspect;
pub mod mcapfile;
pub mod msgdef;
pub mod recording;
pub mod role;
pub mod rosbag2;
pub mod views;
pub mod writer;

pub use error::{IngestError, Place, Result};
pub use recording::{Loss, Message, OpenOptions, Recording};
