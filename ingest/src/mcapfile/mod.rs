//! MCAP files (plain, or the storage files of a ROS2 bag): an indexing walk over the top-level
//! records (chunk bodies are skipped by length), chunks decompressed (zstd, lz4) and
//! CRC-checked on demand, the `mcap` crate parsing each record body; and the writer.

mod reader;
mod writer;

pub use reader::McapReader;
pub use writer::{McapCompression, McapWriter};

/// The MCAP magic at both ends of a file.
pub const MAGIC: &[u8] = b"\x89MCAP0\r\n";
