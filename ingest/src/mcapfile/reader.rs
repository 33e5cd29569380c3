//! Reading MCAP.

use super::MAGIC;
use crate::codec::Encoding;
use crate::compression::{decompress, Codec};
use crate::container::{
    map_file, ConnectionInfo, Container, FileSummary, RecordRef, SharedBytes, UnitData, UnitInfo,
};
use crate::error::{IngestError, Place, Result};
use crate::msgdef::{DefinitionFormat, Dialect, TypeName};
use crate::recording::Loss;
use mcap::records::{op, Record};
use memmap2::Mmap;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Top-level messages are grouped into units of about this many bytes.
const TOP_LEVEL_UNIT_BYTES: usize = 8 << 20;
/// Bytes of a message record before its data.
const MESSAGE_HEADER_LEN: usize = 2 + 4 + 8 + 8;

#[derive(Clone, Debug)]
enum UnitKind {
    Chunk,
    /// Top-level message records at these file offsets.
    TopLevel(Vec<usize>),
}

/// An indexed, memory-mapped MCAP file.
pub struct McapReader {
    path: PathBuf,
    map: Arc<Mmap>,
    ros2_storage: bool,
    connections: Vec<ConnectionInfo>,
    units: Vec<UnitInfo>,
    kinds: Vec<UnitKind>,
    codecs: BTreeSet<String>,
    notes: Vec<String>,
    profile: String,
    /// Offset and saved CRC of the data-end record.
    data_end: Option<(usize, u32)>,
    /// Footer offset, summary start and saved summary CRC.
    footer: Option<(usize, u64, u32)>,
}

struct Schema {
    name: String,
    encoding: String,
    data: Vec<u8>,
}

/// One record framed at the top level or in a chunk: opcode and body range.
fn frame(buf: &[u8], at: usize) -> std::result::Result<(u8, usize, usize), String> {
    let head = buf.get(at..at + 9).ok_or_else(|| {
        format!(
            "a 9-byte record header (opcode, length), {} bytes left",
            buf.len() - at.min(buf.len())
        )
    })?;
    let opcode = head[0];
    let mut len = [0u8; 8];
    len.copy_from_slice(&head[1..9]);
    let len = u64::from_le_bytes(len);
    let start = at + 9;
    let left = (buf.len() - start) as u64;
    if len > left {
        return Err(format!(
            "a record (op {opcode:#04x}) of {len} bytes, {left} left"
        ));
    }
    Ok((opcode, start, start + len as usize))
}

/// One field of a record body, for [`check_lengths`].
#[derive(Clone, Copy)]
enum Field {
    Fixed(usize),
    /// A u32 byte length and that many bytes.
    Str,
    /// A u32 byte length, then string pairs.
    Map,
}

/// Checks that every length-prefixed string of a record body fits in the body. The `mcap`
/// crate reserves a string's claimed length before reading it, so a corrupt length would
/// allocate up to 4 GiB; here the claim is refused first, naming where it is.
fn check_lengths(opcode: u8, body: &[u8]) -> std::result::Result<(), String> {
    use Field::{Fixed, Map, Str};
    let layout: &[Field] = match opcode {
        op::HEADER => &[Str, Str],
        op::SCHEMA => &[Fixed(2), Str, Str],
        op::CHANNEL => &[Fixed(2), Fixed(2), Str, Str, Map],
        op::CHUNK => &[Fixed(8), Fixed(8), Fixed(8), Fixed(4), Str],
        _ => return Ok(()),
    };
    let u32_at = |p: usize| -> Option<usize> {
        let b = body.get(p..p.checked_add(4)?)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    // A string at `p`: its end, None when the body ends first (the parser reports that).
    let string = |p: usize| -> std::result::Result<Option<usize>, String> {
        let Some(len) = u32_at(p) else {
            return Ok(None);
        };
        let left = body.len() - (p + 4);
        if len > left {
            return Err(format!(
                "a string of at most {left} bytes at byte {p} of the record (op {opcode:#04x}), found a length of {len}"
            ));
        }
        Ok(Some(p + 4 + len))
    };
    let mut p = 0usize;
    for f in layout {
        p = match *f {
            Fixed(n) => p + n,
            Str => match string(p)? {
                Some(e) => e,
                None => return Ok(()),
            },
            Map => {
                let Some(len) = u32_at(p) else {
                    return Ok(());
                };
                let start = p + 4;
                let mut q = start;
                while q - start < len {
                    let Some(key_end) = string(q)? else {
                        return Ok(());
                    };
                    let Some(value_end) = string(key_end)? else {
                        return Ok(());
                    };
                    q = value_end;
                }
                q
            }
        };
        if p > body.len() {
            return Ok(());
        }
    }
    Ok(())
}

/// `mcap::read::parse_record` after [`check_lengths`]; the error as text.
fn parse_record(opcode: u8, body: &[u8]) -> std::result::Result<Record<'_>, String> {
    check_lengths(opcode, body)?;
    mcap::read::parse_record(opcode, body).map_err(|e| e.to_string())
}

/// Parses a message record body: (channel id, log time, data range relative to body start).
fn message_header(body: &[u8]) -> Option<(u16, u64)> {
    if body.len() < MESSAGE_HEADER_LEN {
        return None;
    }
    let channel = u16::from_le_bytes([body[0], body[1]]);
    let mut t = [0u8; 8];
    t.copy_from_slice(&body[6..14]);
    Some((channel, u64::from_le_bytes(t)))
}

/// The reference to the Message record whose body is `buf[s..e]`, found at `place`; None when
/// the body is shorter than a message header.
fn message_ref(buf: &[u8], s: usize, e: usize, place: u64) -> Option<RecordRef> {
    let (ch, t) = message_header(&buf[s..e])?;
    Some(RecordRef {
        conn: u32::from(ch),
        log_time_ns: t,
        start: s + MESSAGE_HEADER_LEN,
        len: e - s - MESSAGE_HEADER_LEN,
        place,
    })
}

impl McapReader {
    /// Opens and indexes an MCAP file; `ros2_storage` when it is a ROS2 bag's storage file.
    pub fn open(path: &Path, salvage: bool, ros2_storage: bool) -> Result<(McapReader, Vec<Loss>)> {
        let map = map_file(path)?;
        let mut r = McapReader {
            path: path.to_path_buf(),
            map: map.clone(),
            ros2_storage,
            connections: Vec::new(),
            units: Vec::new(),
            kinds: Vec::new(),
            codecs: BTreeSet::new(),
            notes: Vec::new(),
            profile: String::new(),
            data_end: None,
            footer: None,
        };
        let buf: &[u8] = &map;
        if !buf.starts_with(MAGIC) {
            return Err(r.corrupt(0, "the MCAP magic `\\x89MCAP0\\r\\n`"));
        }
        let mut losses = Vec::new();
        let mut schemas: BTreeMap<u16, Schema> = BTreeMap::new();
        let mut channels: BTreeMap<u16, mcap::records::Channel> = BTreeMap::new();
        let mut top_level: Vec<(usize, u16, u64)> = Vec::new();
        let mut at = MAGIC.len();
        let mut closed = false;
        while at < buf.len() {
            let (opcode, start, end) = match frame(buf, at) {
                Ok(f) => f,
                Err(w) => {
                    let what = format!("{w} (the file ends inside a record: truncated?)");
                    if salvage {
                        losses.push(Loss {
                            path: r.path.clone(),
                            place: Place::Byte(at as u64),
                            what,
                            records: None,
                        });
                        break;
                    }
                    return Err(r.corrupt(at as u64, what));
                }
            };
            let body = &buf[start..end];
            match opcode {
                op::HEADER => {
                    if let Ok(Record::Header(h)) = parse_record(opcode, body) {
                        r.profile = h.profile;
                    }
                }
                op::SCHEMA | op::CHANNEL => {
                    r.declare(opcode, body, at, &mut schemas, &mut channels)?;
                }
                op::MESSAGE => {
                    let (ch, t) = message_header(body).ok_or_else(|| {
                        r.corrupt(at as u64, "a message record of at least 22 bytes")
                    })?;
                    top_level.push((at, ch, t));
                }
                op::CHUNK => {
                    let header = match parse_record(opcode, body) {
                        Ok(Record::Chunk { header, .. }) => header,
                        Ok(_) => return Err(r.corrupt(at as u64, "a chunk record header")),
                        Err(e) => {
                            return Err(r.corrupt(at as u64, format!("a chunk record header ({e})")))
                        }
                    };
                    r.codecs.insert(if header.compression.is_empty() {
                        "none".into()
                    } else {
                        header.compression.clone()
                    });
                    r.units.push(UnitInfo {
                        start_ns: header.message_start_time,
                        end_ns: header.message_end_time,
                        offset: at as u64,
                        count: None,
                        connections: Vec::new(),
                    });
                    r.kinds.push(UnitKind::Chunk);
                }
                op::MESSAGE_INDEX => {
                    // Follows its chunk: names a channel with records in it, and how many.
                    if let (Some(u), Ok(Record::MessageIndex(mi))) =
                        (r.units.last_mut(), parse_record(opcode, body))
                    {
                        u.connections
                            .push((u32::from(mi.channel_id), mi.records.len() as u64));
                        *u.count.get_or_insert(0) += mi.records.len() as u64;
                    }
                }
                op::DATA_END => {
                    if let Ok(Record::DataEnd(d)) = parse_record(opcode, body) {
                        r.data_end = Some((at, d.data_section_crc));
                    }
                }
                op::FOOTER => {
                    if let Ok(Record::Footer(f)) = parse_record(opcode, body) {
                        r.footer = Some((at, f.summary_start, f.summary_crc));
                    }
                    closed = buf[end..].starts_with(MAGIC);
                    if !closed {
                        r.notes
                            .push(format!("no closing magic after the footer at byte {at}"));
                    }
                    break;
                }
                _ => {}
            }
            at = end;
        }
        if !closed && losses.is_empty() {
            r.notes
                .push("no footer (the file was not closed): indexed by walking its records".into());
        }
        r.group_top_level(&top_level);
        // Channels declared only inside chunks (no summary): read the chunks to find them.
        let known: BTreeSet<u16> = channels.keys().copied().collect();
        let needed = r
            .units
            .iter()
            .flat_map(|u| u.connections.iter())
            .any(|&(c, _)| !known.contains(&(c as u16)));
        if (channels.is_empty() && !r.units.is_empty()) || needed {
            for ui in 0..r.units.len() {
                if !matches!(r.kinds[ui], UnitKind::Chunk) {
                    continue;
                }
                let offset = r.units[ui].offset as usize;
                match r.chunk_data(offset) {
                    Ok(data) => {
                        let mut p = 0usize;
                        while let Ok((opcode, s, e)) = frame(&data, p) {
                            if opcode == op::SCHEMA || opcode == op::CHANNEL {
                                r.declare(
                                    opcode,
                                    &data[s..e],
                                    offset,
                                    &mut schemas,
                                    &mut channels,
                                )?;
                            }
                            p = e;
                        }
                    }
                    Err(e) if salvage => losses.push(Loss {
                        path: r.path.clone(),
                        place: Place::Byte(offset as u64),
                        what: e.to_string(),
                        records: None,
                    }),
                    Err(e) => return Err(e),
                }
            }
        }
        for (id, ch) in &channels {
            r.connections.push(r.connection(*id, ch, &schemas)?);
        }
        Ok((r, losses))
    }

    fn chunk_corrupt(&self, at: u64, what: impl Into<String>) -> IngestError {
        IngestError::corrupt(&self.path, Place::Chunk(at), what)
    }

    fn corrupt(&self, at: u64, what: impl Into<String>) -> IngestError {
        IngestError::corrupt(&self.path, Place::Byte(at), what)
    }

    fn declare(
        &self,
        opcode: u8,
        body: &[u8],
        at: usize,
        schemas: &mut BTreeMap<u16, Schema>,
        channels: &mut BTreeMap<u16, mcap::records::Channel>,
    ) -> Result<()> {
        match parse_record(opcode, body) {
            Ok(Record::Schema { header, data }) => {
                schemas.entry(header.id).or_insert(Schema {
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                });
            }
            Ok(Record::Channel(ch)) => {
                channels.entry(ch.id).or_insert(ch);
            }
            Ok(_) => {}
            Err(e) => {
                return Err(self.corrupt(
                    at as u64,
                    format!(
                        "a valid {} record ({e})",
                        if opcode == op::SCHEMA {
                            "schema"
                        } else {
                            "channel"
                        }
                    ),
                ))
            }
        }
        Ok(())
    }

    fn connection(
        &self,
        id: u16,
        ch: &mcap::records::Channel,
        schemas: &BTreeMap<u16, Schema>,
    ) -> Result<ConnectionInfo> {
        let schema = schemas.get(&ch.schema_id);
        let type_text = schema.map(|s| s.name.clone()).unwrap_or_default();
        let type_name =
            TypeName::parse(&type_text).unwrap_or_else(|| TypeName::new("unknown", "Unknown"));
        let (encoding, dialect) = match ch.message_encoding.as_str() {
            "ros1" => (Encoding::Ros1, Dialect::Ros1),
            _ => (Encoding::Cdr, Dialect::Ros2),
        };
        let definition = schema.and_then(|s| {
            let format = match s.encoding.as_str() {
                "ros1msg" | "ros2msg" => DefinitionFormat::Msg,
                "ros2idl" => DefinitionFormat::Idl,
                _ => return None,
            };
            Some((String::from_utf8_lossy(&s.data).into_owned(), format))
        });
        let mut extra: BTreeMap<String, String> = ch.metadata.clone();
        extra.insert("message_encoding".into(), ch.message_encoding.clone());
        if let Some(s) = schema {
            extra.insert("schema_encoding".into(), s.encoding.clone());
        }
        if !matches!(ch.message_encoding.as_str(), "ros1" | "cdr") {
            extra.insert(
                "unsupported".into(),
                format!("message encoding `{}`", ch.message_encoding),
            );
        }
        Ok(ConnectionInfo {
            id: u32::from(id),
            topic: ch.topic.clone(),
            type_name,
            encoding,
            dialect,
            definition,
            extra,
        })
    }

    fn group_top_level(&mut self, top_level: &[(usize, u16, u64)]) {
        let mut begin = 0usize;
        let mut bytes = 0usize;
        for (i, &(at, _, _)) in top_level.iter().enumerate() {
            bytes += frame(&self.map, at).map(|(_, s, e)| e - s).unwrap_or(0);
            if bytes >= TOP_LEVEL_UNIT_BYTES || i + 1 == top_level.len() {
                let group = &top_level[begin..=i];
                let lo = group.iter().map(|g| g.2).min().unwrap_or(0);
                let hi = group.iter().map(|g| g.2).max().unwrap_or(0);
                let mut conns: BTreeMap<u32, u64> = BTreeMap::new();
                for g in group {
                    *conns.entry(u32::from(g.1)).or_default() += 1;
                }
                self.units.push(UnitInfo {
                    start_ns: lo,
                    end_ns: hi,
                    offset: group[0].0 as u64,
                    count: Some(group.len() as u64),
                    connections: conns.into_iter().collect(),
                });
                self.kinds
                    .push(UnitKind::TopLevel(group.iter().map(|g| g.0).collect()));
                begin = i + 1;
                bytes = 0;
            }
        }
    }

    /// The decompressed, CRC-checked records of the chunk at `offset`.
    fn chunk_data(&self, offset: usize) -> Result<SharedBytes> {
        let buf: &[u8] = &self.map;
        let (_, start, end) =
            frame(buf, offset).map_err(|w| self.chunk_corrupt(offset as u64, w))?;
        let (header, data) = match parse_record(op::CHUNK, &buf[start..end]) {
            Ok(Record::Chunk { header, data }) => (header, data),
            _ => return Err(self.chunk_corrupt(offset as u64, "a chunk record")),
        };
        let codec = match header.compression.as_str() {
            "" | "none" => Codec::None,
            "zstd" => Codec::Zstd,
            "lz4" => Codec::Lz4,
            other => {
                return Err(IngestError::Unsupported {
                    path: self.path.clone(),
                    what: format!("chunk compression `{other}` at byte {offset}"),
                })
            }
        };
        let bytes = match codec {
            Codec::None => {
                let data_start = end - data.len();
                if data.len() as u64 != header.uncompressed_size {
                    return Err(self.chunk_corrupt(
                        offset as u64,
                        format!(
                            "an uncompressed chunk of {} bytes, found {}",
                            header.uncompressed_size,
                            data.len()
                        ),
                    ));
                }
                SharedBytes::Mapped {
                    map: self.map.clone(),
                    start: data_start,
                    len: data.len(),
                }
            }
            c => SharedBytes::Owned(Arc::new(
                decompress(c, &data, Some(header.uncompressed_size))
                    .map_err(|w| self.chunk_corrupt(offset as u64, w))?,
            )),
        };
        if header.uncompressed_crc != 0 {
            let crc = crc32fast::hash(&bytes);
            if crc != header.uncompressed_crc {
                return Err(self.chunk_corrupt(
                    offset as u64,
                    format!(
                        "chunk CRC {:#010x}, computed {crc:#010x} (the chunk is damaged)",
                        header.uncompressed_crc
                    ),
                ));
            }
        }
        Ok(bytes)
    }

    fn topics_of(&self, unit: usize) -> Option<String> {
        let names: Vec<&str> = self.units[unit]
            .connections
            .iter()
            .filter_map(|&(c, _)| {
                self.connections
                    .iter()
                    .find(|x| x.id == c)
                    .map(|x| x.topic.as_str())
            })
            .collect();
        (!names.is_empty()).then(|| names.join(", "))
    }
}

/// CRC-32 of a large buffer, pieces hashed in parallel and combined in order.
fn parallel_crc32(bytes: &[u8]) -> u32 {
    use rayon::prelude::*;
    const PIECE: usize = 8 << 20;
    let parts: Vec<crc32fast::Hasher> = bytes
        .par_chunks(PIECE)
        .map(|c| {
            let mut h = crc32fast::Hasher::new();
            h.update(c);
            h
        })
        .collect();
    let mut total = crc32fast::Hasher::new();
    for p in &parts {
        total.combine(p);
    }
    total.finalize()
}

impl Container for McapReader {
    fn path(&self) -> &Path {
        &self.path
    }

    fn summary(&self) -> FileSummary {
        FileSummary {
            path: self.path.display().to_string(),
            format: if self.ros2_storage {
                "ros2-mcap".into()
            } else {
                "mcap".into()
            },
            compression: if self.codecs.is_empty() {
                "none".into()
            } else {
                self.codecs.iter().cloned().collect::<Vec<_>>().join("+")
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
        let info = self
            .units
            .get(unit)
            .ok_or_else(|| IngestError::Usage(format!("no unit {unit}")))?;
        match &self.kinds[unit] {
            UnitKind::Chunk => {
                let offset = info.offset as usize;
                let bytes = self
                    .chunk_data(offset)
                    .map_err(|e| e.with_topic(self.topics_of(unit).as_deref()))?;
                let mut records = Vec::new();
                let mut p = 0usize;
                while p < bytes.len() {
                    let (opcode, s, e) = frame(&bytes, p).map_err(|w| IngestError::Corrupt {
                        path: self.path.clone(),
                        place: Place::InChunk {
                            chunk: offset as u64,
                            offset: p as u64,
                        },
                        topic: self.topics_of(unit),
                        what: w,
                    })?;
                    if opcode == op::MESSAGE {
                        let r = message_ref(&bytes, s, e, p as u64).ok_or_else(|| {
                            IngestError::Corrupt {
                                path: self.path.clone(),
                                place: Place::InChunk {
                                    chunk: offset as u64,
                                    offset: p as u64,
                                },
                                topic: None,
                                what: "a message record of at least 22 bytes".into(),
                            }
                        })?;
                        records.push(r);
                    }
                    p = e;
                }
                Ok(UnitData { bytes, records })
            }
            UnitKind::TopLevel(offsets) => {
                let buf: &[u8] = &self.map;
                let mut records = Vec::with_capacity(offsets.len());
                for &at in offsets {
                    let (_, s, e) = frame(buf, at).map_err(|w| self.corrupt(at as u64, w))?;
                    let r = message_ref(buf, s, e, at as u64).ok_or_else(|| {
                        self.corrupt(at as u64, "a message record of at least 22 bytes")
                    })?;
                    records.push(r);
                }
                Ok(UnitData {
                    bytes: SharedBytes::Mapped {
                        map: self.map.clone(),
                        start: 0,
                        len: buf.len(),
                    },
                    records,
                })
            }
        }
    }

    fn verify_integrity(&self) -> Vec<String> {
        let buf: &[u8] = &self.map;
        let mut problems = Vec::new();
        if let Some((at, saved)) = self.data_end {
            let computed = parallel_crc32(&buf[..at]);
            if saved != 0 && saved != computed {
                problems.push(format!(
                    "{}: data end record at byte {at}: expected data section CRC {saved:#010x}, computed {computed:#010x}",
                    self.path.display()
                ));
            }
        }
        if let Some((at, start, saved)) = self.footer {
            // From the summary start through the footer's summary_offset_start field.
            let end = at + 9 + 16;
            if saved != 0 && (start as usize) < end && end <= buf.len() && start != 0 {
                let computed = crc32fast::hash(&buf[start as usize..end]);
                if computed != saved {
                    problems.push(format!(
                        "{}: footer at byte {at}: expected summary section CRC {saved:#010x}, computed {computed:#010x}",
                        self.path.display()
                    ));
                }
            }
        }
        problems
    }

    fn place_of(&self, unit: usize, record_place: u64) -> Place {
        match self.kinds.get(unit) {
            Some(UnitKind::Chunk) => Place::InChunk {
                chunk: self.units[unit].offset,
                offset: record_place,
            },
            _ => Place::Byte(record_place),
        }
    }
}
