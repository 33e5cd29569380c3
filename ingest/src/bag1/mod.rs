//! ROS1 bag format 2.0: reader (indexed, or by scanning when the index is missing) and writer,
//! chunks uncompressed, bz2 or lz4.

mod chunk;
mod header;
mod reader;
mod writer;

pub use reader::Bag1Reader;
pub use writer::{Bag1Compression, Bag1Writer, DEFAULT_CHUNK_BYTES};

/// The first line of every version 2.0 bag.
pub const MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// Record opcodes.
pub(crate) mod op {
    pub const MESSAGE_DATA: u8 = 0x02;
    pub const BAG_HEADER: u8 = 0x03;
    pub const INDEX_DATA: u8 = 0x04;
    pub const CHUNK: u8 = 0x05;
    pub const CHUNK_INFO: u8 = 0x06;
    pub const CONNECTION: u8 = 0x07;
}
