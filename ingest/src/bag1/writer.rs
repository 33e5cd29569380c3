//! Writing ROS1 bags (format 2.0) the way `rosbag record` lays them out: padded bag header,
//! chunks followed by their index data, then connections and chunk infos. Written under a
//! temporary name and renamed when complete, so a half-written bag never looks finished.

use super::header::write_record;
use super::{op, MAGIC};
use crate::compression::{compress, Codec};
use crate::error::{IngestError, Result};
use crate::msgdef::{ros1_md5, ros1_message_definition, Schema};
use std::collections::BTreeMap;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Chunk compression of a written bag.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bag1Compression {
    None,
    Bz2,
    Lz4,
}

impl Bag1Compression {
    fn codec(self) -> Codec {
        match self {
            Bag1Compression::None => Codec::None,
            Bag1Compression::Bz2 => Codec::Bz2,
            Bag1Compression::Lz4 => Codec::Lz4,
        }
    }

    fn name(self) -> &'static str {
        self.codec().name()
    }
}

/// The bag header record occupies this many bytes after the version line (rosbag's value).
const HEADER_RECORD_BYTES: usize = 4096;
/// A chunk is closed once its uncompressed data reaches this size (rosbag's default).
pub const DEFAULT_CHUNK_BYTES: usize = 768 * 1024;

struct ChunkInfo {
    pos: u64,
    start: u64,
    end: u64,
    counts: BTreeMap<u32, u32>,
}

struct Conn {
    topic: String,
    header: Vec<u8>,
}

/// Streams messages into a new bag.
pub struct Bag1Writer {
    path: PathBuf,
    tmp: PathBuf,
    file: std::io::BufWriter<std::fs::File>,
    pos: u64,
    compression: Bag1Compression,
    chunk_bytes: usize,
    connections: Vec<Conn>,
    written_in_chunk: Vec<bool>,
    chunk: Vec<u8>,
    chunk_index: BTreeMap<u32, Vec<(u64, u32)>>,
    chunk_range: Option<(u64, u64)>,
    chunks: Vec<ChunkInfo>,
}

fn time_bytes(ns: u64) -> [u8; 8] {
    let sec = (ns / 1_000_000_000) as u32;
    let nsec = (ns % 1_000_000_000) as u32;
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&sec.to_le_bytes());
    b[4..].copy_from_slice(&nsec.to_le_bytes());
    b
}

impl Bag1Writer {
    /// Creates `path` (through a temporary file beside it).
    pub fn create(path: &Path, compression: Bag1Compression) -> Result<Bag1Writer> {
        let tmp = path.with_extension("bag.partial");
        let file = std::fs::File::create(&tmp).map_err(|e| IngestError::io(&tmp, e))?;
        let mut w = Bag1Writer {
            path: path.to_path_buf(),
            tmp,
            file: std::io::BufWriter::with_capacity(1 << 20, file),
            pos: 0,
            compression,
            chunk_bytes: DEFAULT_CHUNK_BYTES,
            connections: Vec::new(),
            written_in_chunk: Vec::new(),
            chunk: Vec::new(),
            chunk_index: BTreeMap::new(),
            chunk_range: None,
            chunks: Vec::new(),
        };
        w.put(MAGIC)?;
        let header = w.bag_header(0, 0, 0);
        w.put(&header)?;
        Ok(w)
    }

    /// Closes chunks at this uncompressed size instead of the default.
    pub fn with_chunk_bytes(mut self, bytes: usize) -> Bag1Writer {
        self.chunk_bytes = bytes.max(1);
        self
    }

    fn io(&self, e: std::io::Error) -> IngestError {
        IngestError::io(&self.tmp, e)
    }

    fn put(&mut self, bytes: &[u8]) -> Result<()> {
        self.file
            .write_all(bytes)
            .map_err(|e| IngestError::io(&self.tmp, e))?;
        self.pos += bytes.len() as u64;
        Ok(())
    }

    fn bag_header(&self, index_pos: u64, conns: u32, chunks: u32) -> Vec<u8> {
        let fields: [(&str, &[u8]); 4] = [
            ("index_pos", &index_pos.to_le_bytes()),
            ("conn_count", &conns.to_le_bytes()),
            ("chunk_count", &chunks.to_le_bytes()),
            ("op", &[op::BAG_HEADER]),
        ];
        let header_len: usize = fields.iter().map(|(k, v)| 4 + k.len() + 1 + v.len()).sum();
        let padding = vec![b' '; HEADER_RECORD_BYTES - header_len - 8];
        let mut out = Vec::with_capacity(HEADER_RECORD_BYTES);
        write_record(&mut out, &fields, &padding);
        out
    }

    /// Declares a topic; returns its connection id.
    pub fn add_connection(
        &mut self,
        topic: &str,
        schema: &Schema,
        callerid: &str,
        latching: bool,
    ) -> u32 {
        let id = self.connections.len() as u32;
        let type_name = schema.root_name().ros1();
        let definition = ros1_message_definition(schema);
        let md5 = ros1_md5(schema);
        let mut header = Vec::new();
        let mut fields: Vec<(&str, &[u8])> = vec![
            ("callerid", callerid.as_bytes()),
            ("md5sum", md5.as_bytes()),
            ("message_definition", definition.as_bytes()),
            ("topic", topic.as_bytes()),
            ("type", type_name.as_bytes()),
        ];
        if latching {
            fields.insert(1, ("latching", b"1"));
        }
        for (k, v) in fields {
            header.extend_from_slice(&((k.len() + 1 + v.len()) as u32).to_le_bytes());
            header.extend_from_slice(k.as_bytes());
            header.push(b'=');
            header.extend_from_slice(v);
        }
        self.connections.push(Conn {
            topic: topic.to_string(),
            header,
        });
        self.written_in_chunk.push(false);
        id
    }

    fn connection_record(&self, id: u32, out: &mut Vec<u8>) {
        let c = &self.connections[id as usize];
        write_record(
            out,
            &[
                ("conn", &id.to_le_bytes()),
                ("op", &[op::CONNECTION]),
                ("topic", c.topic.as_bytes()),
            ],
            &c.header,
        );
    }

    /// Appends one message (record time `time_ns`, serialised payload).
    pub fn write(&mut self, conn: u32, time_ns: u64, data: &[u8]) -> Result<()> {
        if conn as usize >= self.connections.len() {
            return Err(IngestError::Usage(format!(
                "connection {conn} was never added"
            )));
        }
        if !self.written_in_chunk[conn as usize] {
            let mut rec = Vec::new();
            self.connection_record(conn, &mut rec);
            self.chunk.extend_from_slice(&rec);
            self.written_in_chunk[conn as usize] = true;
        }
        let offset = self.chunk.len() as u32;
        write_record(
            &mut self.chunk,
            &[
                ("conn", &conn.to_le_bytes()),
                ("op", &[op::MESSAGE_DATA]),
                ("time", &time_bytes(time_ns)),
            ],
            data,
        );
        self.chunk_index
            .entry(conn)
            .or_default()
            .push((time_ns, offset));
        self.chunk_range = Some(match self.chunk_range {
            Some((lo, hi)) => (lo.min(time_ns), hi.max(time_ns)),
            None => (time_ns, time_ns),
        });
        if self.chunk.len() >= self.chunk_bytes {
            self.flush_chunk()?;
        }
        Ok(())
    }

    fn flush_chunk(&mut self) -> Result<()> {
        let Some((start, end)) = self.chunk_range.take() else {
            return Ok(());
        };
        let pos = self.pos;
        let packed = compress(self.compression.codec(), &self.chunk).map_err(|e| self.io(e))?;
        let mut rec = Vec::with_capacity(packed.len() + 64);
        let size = self.chunk.len() as u32;
        write_record(
            &mut rec,
            &[
                ("compression", self.compression.name().as_bytes()),
                ("op", &[op::CHUNK]),
                ("size", &size.to_le_bytes()),
            ],
            &packed,
        );
        let index = std::mem::take(&mut self.chunk_index);
        let mut counts = BTreeMap::new();
        for (conn, entries) in &index {
            let mut data = Vec::with_capacity(entries.len() * 12);
            for (t, off) in entries {
                data.extend_from_slice(&time_bytes(*t));
                data.extend_from_slice(&off.to_le_bytes());
            }
            let count = entries.len() as u32;
            write_record(
                &mut rec,
                &[
                    ("conn", &conn.to_le_bytes()),
                    ("count", &count.to_le_bytes()),
                    ("op", &[op::INDEX_DATA]),
                    ("ver", &1u32.to_le_bytes()),
                ],
                &data,
            );
            counts.insert(*conn, count);
        }
        self.put(&rec)?;
        self.chunks.push(ChunkInfo {
            pos,
            start,
            end,
            counts,
        });
        self.chunk.clear();
        Ok(())
    }

    /// Writes the index, fills in the header and renames the bag to its final name.
    pub fn finish(mut self) -> Result<PathBuf> {
        self.flush_chunk()?;
        let index_pos = self.pos;
        let mut rec = Vec::new();
        for id in 0..self.connections.len() as u32 {
            self.connection_record(id, &mut rec);
        }
        for c in &self.chunks {
            let mut data = Vec::new();
            for (conn, n) in &c.counts {
                data.extend_from_slice(&conn.to_le_bytes());
                data.extend_from_slice(&n.to_le_bytes());
            }
            let n = c.counts.len() as u32;
            write_record(
                &mut rec,
                &[
                    ("chunk_pos", &c.pos.to_le_bytes()),
                    ("count", &n.to_le_bytes()),
                    ("end_time", &time_bytes(c.end)),
                    ("op", &[op::CHUNK_INFO]),
                    ("start_time", &time_bytes(c.start)),
                    ("ver", &1u32.to_le_bytes()),
                ],
                &data,
            );
        }
        self.put(&rec)?;
        let header = self.bag_header(
            index_pos,
            self.connections.len() as u32,
            self.chunks.len() as u32,
        );
        self.file
            .seek(SeekFrom::Start(MAGIC.len() as u64))
            .map_err(|e| self.io(e))?;
        self.file.write_all(&header).map_err(|e| self.io(e))?;
        self.file.flush().map_err(|e| self.io(e))?;
        self.file.get_ref().sync_all().map_err(|e| self.io(e))?;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| IngestError::io(&self.path, e))?;
        Ok(self.path.clone())
    }
}
