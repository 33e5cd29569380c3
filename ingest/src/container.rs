//! What every file reader provides: its connections, its units (chunks or blocks of rows, each
//! with a time range), and the records of one unit on demand. The readers index first and
//! decompress a unit only when asked, so memory follows the unit, not the file.

use crate::codec::Encoding;
use crate::error::Result;
use crate::msgdef::{DefinitionFormat, Dialect, TypeName};
use memmap2::Mmap;
use std::collections::BTreeMap;
use std::ops::Deref;
use std::path::Path;
use std::sync::Arc;

/// Bytes shared between the messages that borrow them: a region of a memory-mapped file, or a
/// decompressed buffer.
#[derive(Clone, Debug)]
pub enum SharedBytes {
    Mapped {
        map: Arc<Mmap>,
        start: usize,
        len: usize,
    },
    Owned(Arc<Vec<u8>>),
}

impl Deref for SharedBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            SharedBytes::Mapped { map, start, len } => &map[*start..*start + *len],
            SharedBytes::Owned(v) => v,
        }
    }
}

/// One message's payload: a range of shared bytes (zero-copy).
#[derive(Clone, Debug)]
pub struct Payload {
    pub bytes: SharedBytes,
    pub start: usize,
    pub len: usize,
}

impl Deref for Payload {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        &self.bytes[self.start..self.start + self.len]
    }
}

/// A connection (ROS1), channel (MCAP) or topic row (db3) as the file declares it.
#[derive(Clone, Debug)]
pub struct ConnectionInfo {
    /// The id the file uses for it.
    pub id: u32,
    pub topic: String,
    /// ROS2 spelling, whatever the file says.
    pub type_name: TypeName,
    pub encoding: Encoding,
    pub dialect: Dialect,
    /// The definition text the file carries, if any.
    pub definition: Option<(String, DefinitionFormat)>,
    /// Other declared properties: md5sum, callerid, latching, offered_qos_profiles ...
    pub extra: BTreeMap<String, String>,
}

/// A unit of reading: a chunk, or a run of rows or top-level records.
#[derive(Clone, Debug)]
pub struct UnitInfo {
    /// Earliest and latest record time in it (ns).
    pub start_ns: u64,
    pub end_ns: u64,
    /// Where it starts in the file (for messages), or a row id.
    pub offset: u64,
    /// How many message records the index says it holds, when known.
    pub count: Option<u64>,
    /// The connections with records in it and how many each, when known (empty = unknown).
    pub connections: Vec<(u32, u64)>,
}

/// A record of a loaded unit.
#[derive(Clone, Copy, Debug)]
pub struct RecordRef {
    pub conn: u32,
    pub log_time_ns: u64,
    /// Range in [`UnitData::bytes`].
    pub start: usize,
    pub len: usize,
    /// Place for messages: offset inside the unit's data (or row id).
    pub place: u64,
}

/// The records of one unit, in file order.
#[derive(Clone, Debug)]
pub struct UnitData {
    pub bytes: SharedBytes,
    pub records: Vec<RecordRef>,
}

/// A file-level summary for `inspect`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FileSummary {
    pub path: String,
    /// `ros1`, `ros2-db3`, `ros2-mcap`, `mcap`.
    pub format: String,
    /// `none`, `bz2`, `lz4`, `zstd`, or a combination, and the rosbag2 mode when one is used.
    pub compression: String,
    pub bytes: u64,
    /// Problems found while indexing that did not stop the reader (index rebuilt by scanning).
    pub notes: Vec<String>,
}

/// A reader of one file.
/// Containers opened from one path, each with what salvaging it lost.
pub type OpenedContainers = Vec<(Box<dyn Container>, Vec<crate::recording::Loss>)>;

pub trait Container: Send + Sync {
    /// The file.
    fn path(&self) -> &Path;
    /// Format, compression, size.
    fn summary(&self) -> FileSummary;
    /// Declared connections.
    fn connections(&self) -> &[ConnectionInfo];
    /// Units in file order.
    fn units(&self) -> &[UnitInfo];
    /// Reads (and decompresses, verifying checksums where the format has them) one unit.
    fn load_unit(&self, unit: usize) -> Result<UnitData>;
    /// File-level checks of `--verify` beyond what reading the units checks (whole-file CRCs,
    /// database integrity); each problem as text naming its place.
    fn verify_integrity(&self) -> Vec<String> {
        Vec::new()
    }
    /// Where unit `unit`'s record offsets point (for messages): the chunk's file offset.
    fn place_of(&self, unit: usize, record_place: u64) -> crate::error::Place;
}

/// Opens a file read-only and maps it.
pub(crate) fn map_file(path: &Path) -> Result<Arc<Mmap>> {
    let file = std::fs::File::open(path).map_err(|e| crate::error::IngestError::io(path, e))?;
    // SAFETY: the map is read-only; recordings are not modified while being read (a file
    // truncated underneath would fault, the usual caveat of memory-mapped readers).
    let map = unsafe { Mmap::map(&file) }.map_err(|e| crate::error::IngestError::io(path, e))?;
    Ok(Arc::new(map))
}
