//! Opening a ROS1 bag: the version line, the bag header, then the index at its end
//! (connections and chunk infos). A bag whose index is missing or damaged (recording killed) is
//! indexed by scanning its records instead.

use super::chunk::{walk, ChunkContents};
use super::header::{parse_record, Fields};
use super::{op, MAGIC};
use crate::codec::Encoding;
use crate::compression::{decompress, Codec};
use crate::container::{
    map_file, ConnectionInfo, Container, FileSummary, SharedBytes, UnitData, UnitInfo,
};
use crate::error::{IngestError, Place, Result};
use crate::msgdef::{DefinitionFormat, Dialect, TypeName};
use crate::recording::Loss;
use memmap2::Mmap;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A ROS1 bag, indexed and memory-mapped.
pub struct Bag1Reader {
    path: PathBuf,
    map: Arc<Mmap>,
    connections: Vec<ConnectionInfo>,
    units: Vec<UnitInfo>,
    notes: Vec<String>,
    losses: Vec<Loss>,
    codecs: BTreeSet<&'static str>,
}

struct ChunkHead {
    codec: Codec,
    size: u64,
    data_start: usize,
    data_len: usize,
}

impl Bag1Reader {
    /// Opens and indexes a bag. With `salvage`, damage found while scanning is recorded as a
    /// loss instead of failing.
    pub fn open(path: &Path, salvage: bool) -> Result<Bag1Reader> {
        let map = map_file(path)?;
        let mut reader = Bag1Reader {
            path: path.to_path_buf(),
            map,
            connections: Vec::new(),
            units: Vec::new(),
            notes: Vec::new(),
            losses: Vec::new(),
            codecs: BTreeSet::new(),
        };
        let buf: &[u8] = &reader.map.clone();
        if !buf.starts_with(MAGIC) {
            if buf.starts_with(b"#ROSBAG V") {
                let line: String = buf
                    .iter()
                    .take(16)
                    .take_while(|&&b| b != b'\n')
                    .map(|&b| b as char)
                    .collect();
                return Err(IngestError::Unsupported {
                    path: path.into(),
                    what: format!("bag version `{line}` (only V2.0 is read)"),
                });
            }
            return Err(reader.corrupt(0, "the ROS1 bag version line `#ROSBAG V2.0`"));
        }
        let header =
            parse_record(buf, MAGIC.len()).map_err(|(o, w)| reader.corrupt(o as u64, w))?;
        if header.fields.op() != Some(op::BAG_HEADER) {
            return Err(reader.corrupt(MAGIC.len() as u64, "the bag header record (op 0x03)"));
        }
        let field = |name: &str| {
            header
                .fields
                .u64(name)
                .map_err(|w| reader.corrupt(MAGIC.len() as u64, w))
        };
        let index_pos = field("index_pos")?;
        let conn_count = header
            .fields
            .u32("conn_count")
            .map_err(|w| reader.corrupt(MAGIC.len() as u64, w))?;
        let chunk_count = header
            .fields
            .u32("chunk_count")
            .map_err(|w| reader.corrupt(MAGIC.len() as u64, w))?;
        let data_start = header.end;
        let indexed = if index_pos == 0 {
            reader
                .notes
                .push("no index (the recording was not closed): indexed by scanning".into());
            false
        } else if index_pos as usize > buf.len() || index_pos < data_start as u64 {
            reader.notes.push(format!(
                "index position {index_pos} outside the file ({} bytes): indexed by scanning",
                buf.len()
            ));
            false
        } else {
            match reader.read_index(buf, index_pos as usize, conn_count, chunk_count) {
                Ok(()) => true,
                Err(e) => {
                    reader
                        .notes
                        .push(format!("index damaged ({e}): indexed by scanning"));
                    reader.connections.clear();
                    reader.units.clear();
                    false
                }
            }
        };
        if !indexed {
            reader.scan(buf, data_start, salvage)?;
        }
        reader.connections.sort_by_key(|c| c.id);
        Ok(reader)
    }

    /// Damage recorded while opening with salvage.
    pub fn losses(&self) -> &[Loss] {
        &self.losses
    }

    fn chunk_corrupt(&self, at: u64, what: impl Into<String>) -> IngestError {
        IngestError::corrupt(&self.path, Place::Chunk(at), what)
    }

    fn corrupt(&self, at: u64, what: impl Into<String>) -> IngestError {
        IngestError::corrupt(&self.path, Place::Byte(at), what)
    }

    fn topic_of(&self, conn: u32) -> Option<&str> {
        self.connections
            .iter()
            .find(|c| c.id == conn)
            .map(|c| c.topic.as_str())
    }

    fn read_index(
        &mut self,
        buf: &[u8],
        mut at: usize,
        conn_count: u32,
        chunk_count: u32,
    ) -> Result<()> {
        for _ in 0..conn_count {
            let rec = parse_record(buf, at).map_err(|(o, w)| self.corrupt(o as u64, w))?;
            if rec.fields.op() != Some(op::CONNECTION) {
                return Err(self.corrupt(at as u64, "a connection record (op 0x07) in the index"));
            }
            let conn = self.connection(&rec.fields, rec.data, at)?;
            self.connections.push(conn);
            at = rec.end;
        }
        for _ in 0..chunk_count {
            let rec = parse_record(buf, at).map_err(|(o, w)| self.corrupt(o as u64, w))?;
            if rec.fields.op() != Some(op::CHUNK_INFO) {
                return Err(self.corrupt(at as u64, "a chunk info record (op 0x06) in the index"));
            }
            let f = &rec.fields;
            let bad = |w: String| self.corrupt(at as u64, w);
            let pos = f.u64("chunk_pos").map_err(bad)?;
            let start_ns = f.time("start_time").map_err(bad)?;
            let end_ns = f.time("end_time").map_err(bad)?;
            let n = f.u32("count").map_err(bad)? as usize;
            if rec.data.len() != n * 8 {
                return Err(self.corrupt(
                    at as u64,
                    format!(
                        "{} bytes of chunk info data for {n} connections, found {}",
                        n * 8,
                        rec.data.len()
                    ),
                ));
            }
            let mut total = 0u64;
            let mut conns = Vec::with_capacity(n);
            for pair in rec.data.chunks_exact(8) {
                let n = u64::from(u32::from_le_bytes([pair[4], pair[5], pair[6], pair[7]]));
                conns.push((u32::from_le_bytes([pair[0], pair[1], pair[2], pair[3]]), n));
                total += n;
            }
            if pos as usize >= buf.len() {
                return Err(self.corrupt(
                    at as u64,
                    format!("a chunk position inside the file, found {pos}"),
                ));
            }
            self.units.push(UnitInfo {
                start_ns,
                end_ns,
                offset: pos,
                count: Some(total),
                connections: conns,
            });
            at = rec.end;
        }
        // Chunks are located by the index; make sure each one parses as a chunk record header.
        for u in &self.units {
            let head = self.chunk_head(buf, u.offset as usize)?;
            self.codecs.insert(head.codec.name());
        }
        Ok(())
    }

    fn connection(&self, fields: &Fields<'_>, data: &[u8], at: usize) -> Result<ConnectionInfo> {
        let id = fields.u32("conn").map_err(|w| self.corrupt(at as u64, w))?;
        let header =
            super::header::parse_fields(data).map_err(|(o, w)| self.corrupt((at + o) as u64, w))?;
        let mut text: Vec<(String, String)> = header.all_text().collect();
        // The record header's topic is the one rosbag reports (the connection header may
        // spell it differently, e.g. with a leading slash, or omit it).
        if let Ok(topic) = fields.str("topic") {
            text.retain(|(k, _)| k != "topic");
            text.push(("topic".into(), topic));
        }
        self.connection_from_text(id, text, at)
    }

    fn chunk_head(&self, buf: &[u8], pos: usize) -> Result<ChunkHead> {
        let rec = parse_record(buf, pos).map_err(|(o, w)| self.corrupt(o as u64, w))?;
        if rec.fields.op() != Some(op::CHUNK) {
            return Err(self.corrupt(pos as u64, "a chunk record (op 0x05)"));
        }
        let comp = rec
            .fields
            .str("compression")
            .map_err(|w| self.corrupt(pos as u64, w))?;
        let codec = match comp.as_str() {
            "none" => Codec::None,
            "bz2" => Codec::Bz2,
            "lz4" => Codec::Lz4,
            other => {
                return Err(IngestError::Unsupported {
                    path: self.path.clone(),
                    what: format!("chunk compression `{other}` at byte {pos}"),
                })
            }
        };
        let size = rec
            .fields
            .u32("size")
            .map_err(|w| self.corrupt(pos as u64, w))? as u64;
        Ok(ChunkHead {
            codec,
            size,
            data_start: rec.end - rec.data.len(),
            data_len: rec.data.len(),
        })
    }

    fn chunk_contents(&self, pos: usize) -> Result<(SharedBytes, ChunkContents)> {
        let buf: &[u8] = &self.map;
        let head = self.chunk_head(buf, pos)?;
        let raw = &buf[head.data_start..head.data_start + head.data_len];
        let bytes = match head.codec {
            Codec::None => {
                if raw.len() as u64 != head.size {
                    return Err(self.chunk_corrupt(
                        pos as u64,
                        format!(
                            "an uncompressed chunk of {} bytes, found {}",
                            head.size,
                            raw.len()
                        ),
                    ));
                }
                SharedBytes::Mapped {
                    map: self.map.clone(),
                    start: head.data_start,
                    len: head.data_len,
                }
            }
            codec => {
                let out = decompress(codec, raw, Some(head.size))
                    .map_err(|w| self.chunk_corrupt(pos as u64, w))?;
                SharedBytes::Owned(Arc::new(out))
            }
        };
        let (contents, err) = walk(&bytes);
        if let Some((offset, what, conn)) = err {
            let topic = conn.and_then(|c| self.topic_of(c)).map(str::to_string);
            return Err(IngestError::Corrupt {
                path: self.path.clone(),
                place: Place::InChunk {
                    chunk: pos as u64,
                    offset: offset as u64,
                },
                topic,
                what,
            });
        }
        Ok((bytes, contents))
    }

    /// Indexes by walking every record from `at`: chunks are read to learn their connections
    /// and time ranges.
    fn scan(&mut self, buf: &[u8], mut at: usize, salvage: bool) -> Result<()> {
        let mut conns: BTreeMap<u32, ConnectionInfo> = BTreeMap::new();
        while at < buf.len() {
            let rec = match parse_record(buf, at) {
                Ok(r) => r,
                Err((o, w)) => {
                    let what = format!("{w} (the file ends inside a record: truncated?)");
                    if salvage {
                        self.losses.push(Loss {
                            path: self.path.clone(),
                            place: Place::Byte(o as u64),
                            what,
                            records: None,
                        });
                        break;
                    }
                    return Err(self.corrupt(o as u64, what));
                }
            };
            match rec.fields.op() {
                Some(op::CHUNK) => match self.chunk_contents(at) {
                    Ok((_, contents)) => {
                        let mut ids: BTreeMap<u32, u64> = BTreeMap::new();
                        for c in contents.connections {
                            let fields: Vec<(String, String)> = c.fields;
                            let info = self.connection_from_text(c.conn, fields, at)?;
                            conns.entry(c.conn).or_insert(info);
                        }
                        let (mut lo, mut hi) = (u64::MAX, 0u64);
                        for m in &contents.messages {
                            lo = lo.min(m.log_time_ns);
                            hi = hi.max(m.log_time_ns);
                            *ids.entry(m.conn).or_default() += 1;
                        }
                        if let Ok(head) = self.chunk_head(buf, at) {
                            self.codecs.insert(head.codec.name());
                        }
                        if !contents.messages.is_empty() {
                            self.units.push(UnitInfo {
                                start_ns: lo,
                                end_ns: hi,
                                offset: at as u64,
                                count: Some(contents.messages.len() as u64),
                                connections: ids.into_iter().collect(),
                            });
                        }
                    }
                    Err(e) if salvage => {
                        self.losses.push(Loss {
                            path: self.path.clone(),
                            place: Place::Byte(at as u64),
                            what: e.to_string(),
                            records: None,
                        });
                    }
                    Err(e) => return Err(e),
                },
                Some(op::CONNECTION) => {
                    let info = self.connection(&rec.fields, rec.data, at)?;
                    conns.entry(info.id).or_insert(info);
                }
                Some(op::INDEX_DATA) | Some(op::CHUNK_INFO) => {}
                Some(other) => {
                    let what = format!(
                        "a chunk, connection, index or chunk info record, found op {other:#04x}"
                    );
                    if salvage {
                        self.losses.push(Loss {
                            path: self.path.clone(),
                            place: Place::Byte(at as u64),
                            what,
                            records: None,
                        });
                    } else {
                        return Err(self.corrupt(at as u64, what));
                    }
                }
                None => return Err(self.corrupt(at as u64, "an `op` field in the record header")),
            }
            at = rec.end;
        }
        self.connections = conns.into_values().collect();
        Ok(())
    }

    fn connection_from_text(
        &self,
        id: u32,
        fields: Vec<(String, String)>,
        at: usize,
    ) -> Result<ConnectionInfo> {
        let mut extra: BTreeMap<String, String> = fields.into_iter().collect();
        let topic = extra
            .remove("topic")
            .ok_or_else(|| self.corrupt(at as u64, "a `topic` field in a connection header"))?;
        let type_text = extra.remove("type").ok_or_else(|| {
            self.corrupt(
                at as u64,
                format!("a `type` field in the connection header of {topic}"),
            )
        })?;
        let type_name = TypeName::parse(&type_text).ok_or_else(|| {
            self.corrupt(
                at as u64,
                format!("a message type `pkg/Name` for {topic}, found `{type_text}`"),
            )
        })?;
        let definition = extra
            .remove("message_definition")
            .map(|t| (t, DefinitionFormat::Msg));
        Ok(ConnectionInfo {
            id,
            topic,
            type_name,
            encoding: Encoding::Ros1,
            dialect: Dialect::Ros1,
            definition,
            extra,
        })
    }
}

impl Container for Bag1Reader {
    fn path(&self) -> &Path {
        &self.path
    }

    fn summary(&self) -> FileSummary {
        FileSummary {
            path: self.path.display().to_string(),
            format: "ros1".into(),
            compression: if self.codecs.is_empty() {
                "none".into()
            } else {
                self.codecs.iter().copied().collect::<Vec<_>>().join("+")
            },
            bytes: self.map.len() as u64,
            notes: self.notes.clone(),
        }
    }

    fn connections(&self) -> &[ConnectionInfo] {
        &self.connections
    }

    fn units(&self) -> &[UnitInfo] {
        &self.units
    }

    fn load_unit(&self, unit: usize) -> Result<UnitData> {
        let pos = self
            .units
            .get(unit)
            .map(|u| u.offset as usize)
            .ok_or_else(|| IngestError::Usage(format!("no unit {unit}")))?;
        let (bytes, contents) = self.chunk_contents(pos).map_err(|e| {
            let topic = self.units[unit]
                .connections
                .iter()
                .filter_map(|&(c, _)| self.topic_of(c))
                .collect::<Vec<_>>();
            let joined = topic.join(", ");
            e.with_topic((!joined.is_empty()).then_some(joined.as_str()))
        })?;
        Ok(UnitData {
            bytes,
            records: contents.messages,
        })
    }

    fn place_of(&self, unit: usize, record_place: u64) -> Place {
        Place::InChunk {
            chunk: self.units.get(unit).map(|u| u.offset).unwrap_or(0),
            offset: record_place,
        }
    }
}
