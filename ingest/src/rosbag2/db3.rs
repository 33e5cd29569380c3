//! rosbag2 sqlite3 storage files: the `topics` table (with `message_definitions` since Iron),
//! `messages` read in blocks of rows, message-mode zstd decompression.

use crate::codec::Encoding;
use crate::compression::{decompress, Codec};
use crate::container::{
    ConnectionInfo, Container, FileSummary, RecordRef, SharedBytes, UnitData, UnitInfo,
};
use crate::error::{IngestError, Place, Result};
use crate::msgdef::{DefinitionFormat, Dialect, TypeName};
use rusqlite::{Connection, OpenFlags};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// A block of rows is closed at this many payload bytes or rows.
const BLOCK_BYTES: u64 = 8 << 20;
const BLOCK_ROWS: usize = 20_000;
/// A `.db3.zstd` may expand to this many times its size (sqlite pages of sensor data compress
/// by 2-10x; a zstd bomb by millions)...
const MAX_FILE_EXPANSION: u64 = 1000;
/// ...or to this many bytes, whichever is more.
const MIN_FILE_EXPANSION_BYTES: u64 = 1 << 30;

/// A run of consecutive `messages` rows read as one unit while indexing.
struct Block {
    first_id: i64,
    last_id: i64,
    start_ns: u64,
    end_ns: u64,
    rows: usize,
    bytes: u64,
    /// Rows per topic id.
    connections: BTreeMap<u32, u64>,
}

/// One `.db3` file, indexed by row blocks.
pub struct Db3Reader {
    path: PathBuf,
    /// The file sqlite reads (a decompressed temporary for `.db3.zstd`).
    db_path: PathBuf,
    _temp: Option<tempfile::TempPath>,
    message_compressed: bool,
    connections: Vec<ConnectionInfo>,
    units: Vec<UnitInfo>,
    /// (first id, last id) of each unit.
    ranges: Vec<(i64, i64)>,
    pool: Mutex<Vec<Connection>>,
    bytes: u64,
    file_compressed: bool,
    notes: Vec<String>,
}

fn uri(path: &Path) -> String {
    let mut s = String::from("file:");
    for b in path.to_string_lossy().bytes() {
        match b {
            b'%' | b'?' | b'#' | b' ' => s.push_str(&format!("%{b:02X}")),
            b if b.is_ascii() => s.push(b as char),
            b => s.push_str(&format!("%{b:02X}")),
        }
    }
    s.push_str("?immutable=1");
    s
}

impl Db3Reader {
    /// Opens `path`; `.zstd` files (rosbag2 FILE compression) are decompressed to a temporary
    /// file first. `message_compressed`: every payload is a zstd frame.
    pub fn open(path: &Path, message_compressed: bool) -> Result<Db3Reader> {
        let bytes = std::fs::metadata(path)
            .map_err(|e| IngestError::io(path, e))?
            .len();
        let file_compressed = path.extension().is_some_and(|e| e == "zstd");
        let (db_path, temp) = if file_compressed {
            let (p, t) = decompress_to_temp(path)?;
            (p, Some(t))
        } else {
            (path.to_path_buf(), None)
        };
        let mut reader = Db3Reader {
            path: path.to_path_buf(),
            db_path,
            _temp: temp,
            message_compressed,
            connections: Vec::new(),
            units: Vec::new(),
            ranges: Vec::new(),
            pool: Mutex::new(Vec::new()),
            bytes,
            file_compressed,
            notes: Vec::new(),
        };
        let conn = reader.connect()?;
        reader.read_topics(&conn)?;
        reader.index(&conn)?;
        reader.give_back(conn);
        Ok(reader)
    }

    fn sql(&self, e: rusqlite::Error) -> IngestError {
        IngestError::Sqlite {
            path: self.path.clone(),
            source: e,
        }
    }

    fn connect(&self) -> Result<Connection> {
        if let Some(c) = self.pool.lock().ok().and_then(|mut p| p.pop()) {
            return Ok(c);
        }
        let mut head = [0u8; 16];
        use std::io::Read;
        let mut f =
            std::fs::File::open(&self.db_path).map_err(|e| IngestError::io(&self.path, e))?;
        let n = f
            .read(&mut head)
            .map_err(|e| IngestError::io(&self.path, e))?;
        if n < 16 || &head != b"SQLite format 3\0" {
            return Err(IngestError::corrupt(
                &self.path,
                Place::Byte(0),
                "the sqlite3 header `SQLite format 3`",
            ));
        }
        Connection::open_with_flags(
            uri(&self.db_path),
            OpenFlags::SQLITE_OPEN_READ_ONLY
                | OpenFlags::SQLITE_OPEN_URI
                | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(|e| self.sql(e))
    }

    fn give_back(&self, c: Connection) {
        if let Ok(mut p) = self.pool.lock() {
            p.push(c);
        }
    }

    fn read_topics(&mut self, conn: &Connection) -> Result<()> {
        let tables: BTreeSet<String> = conn
            .prepare("SELECT name FROM sqlite_master WHERE type = 'table'")
            .and_then(|mut s| s.query_map([], |r| r.get::<_, String>(0))?.collect())
            .map_err(|e| self.sql(e))?;
        for needed in ["topics", "messages"] {
            if !tables.contains(needed) {
                return Err(IngestError::corrupt(
                    &self.path,
                    Place::File,
                    format!("a `{needed}` table (a rosbag2 sqlite3 file)"),
                ));
            }
        }
        let mut definitions: HashMap<String, (String, String)> = HashMap::new();
        if tables.contains("message_definitions") {
            let mut s = conn
                .prepare("SELECT topic_type, encoding, encoded_message_definition FROM message_definitions")
                .map_err(|e| self.sql(e))?;
            let rows = s
                .query_map([], |r| {
                    Ok((
                        r.get::<_, String>(0)?,
                        r.get::<_, String>(1)?,
                        r.get::<_, String>(2)?,
                    ))
                })
                .map_err(|e| self.sql(e))?;
            for row in rows {
                let (t, enc, text) = row.map_err(|e| self.sql(e))?;
                definitions.insert(t, (enc, text));
            }
        }
        let columns: BTreeSet<String> = conn
            .prepare("SELECT name FROM pragma_table_info('topics')")
            .and_then(|mut s| s.query_map([], |r| r.get::<_, String>(0))?.collect())
            .map_err(|e| self.sql(e))?;
        let qos = if columns.contains("offered_qos_profiles") {
            "offered_qos_profiles"
        } else {
            "''"
        };
        let mut s = conn
            .prepare(&format!(
                "SELECT id, name, type, serialization_format, {qos} FROM topics ORDER BY id"
            ))
            .map_err(|e| self.sql(e))?;
        let rows = s
            .query_map([], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, String>(3)?,
                    r.get::<_, Option<String>>(4)?,
                ))
            })
            .map_err(|e| self.sql(e))?;
        for row in rows {
            let (id, name, type_text, format, qos) = row.map_err(|e| self.sql(e))?;
            let type_name = TypeName::parse(&type_text).ok_or_else(|| {
                IngestError::corrupt(
                    &self.path,
                    Place::Row {
                        table: "topics",
                        id,
                    },
                    format!("a message type for {name}, found `{type_text}`"),
                )
            })?;
            let (encoding, dialect) = match format.as_str() {
                "cdr" => (Encoding::Cdr, Dialect::Ros2),
                "ros1" => (Encoding::Ros1, Dialect::Ros1),
                other => {
                    self.notes.push(format!(
                        "topic {name}: serialization format `{other}` is not decoded"
                    ));
                    (Encoding::Cdr, Dialect::Ros2)
                }
            };
            // Services are stored under `pkg/srv/Name`, their event topics typed `Name_Event`.
            let definition = definitions
                .get(&type_text)
                .or_else(|| {
                    type_text
                        .strip_suffix("_Event")
                        .and_then(|t| definitions.get(t))
                })
                .and_then(|(enc, text)| match enc.as_str() {
                    "ros2msg" => Some((text.clone(), DefinitionFormat::Msg)),
                    "ros2idl" => Some((text.clone(), DefinitionFormat::Idl)),
                    _ => None,
                });
            let mut extra = BTreeMap::new();
            extra.insert("serialization_format".into(), format);
            if let Some(q) = qos.filter(|q| !q.is_empty()) {
                extra.insert("offered_qos_profiles".into(), q);
            }
            let id = u32::try_from(id).map_err(|_| {
                IngestError::corrupt(
                    &self.path,
                    Place::Row {
                        table: "topics",
                        id,
                    },
                    "a topic id in 0..2^32",
                )
            })?;
            self.connections.push(ConnectionInfo {
                id,
                topic: name,
                type_name,
                encoding,
                dialect,
                definition,
                extra,
            });
        }
        Ok(())
    }

    fn index(&mut self, conn: &Connection) -> Result<()> {
        let mut s = conn
            .prepare("SELECT id, timestamp, topic_id, length(data) FROM messages ORDER BY id")
            .map_err(|e| self.sql(e))?;
        let mut rows = s.query([]).map_err(|e| self.sql(e))?;
        let mut block: Option<Block> = None;
        let mut units = Vec::new();
        let mut ranges = Vec::new();
        let close = |b: Block, units: &mut Vec<UnitInfo>, ranges: &mut Vec<(i64, i64)>| {
            units.push(UnitInfo {
                start_ns: b.start_ns,
                end_ns: b.end_ns,
                offset: b.first_id as u64,
                count: Some(b.rows as u64),
                connections: b.connections.into_iter().collect(),
            });
            ranges.push((b.first_id, b.last_id));
        };
        while let Some(row) = rows.next().map_err(|e| self.sql(e))? {
            let id: i64 = row.get(0).map_err(|e| self.sql(e))?;
            let ts: i64 = row.get(1).map_err(|e| self.sql(e))?;
            let topic: i64 = row.get(2).map_err(|e| self.sql(e))?;
            let len: Option<i64> = row.get(3).map_err(|e| self.sql(e))?;
            let ts = u64::try_from(ts).map_err(|_| {
                IngestError::corrupt(
                    &self.path,
                    Place::Row {
                        table: "messages",
                        id,
                    },
                    format!("a non-negative timestamp, found {ts}"),
                )
            })?;
            let topic = u32::try_from(topic).unwrap_or(u32::MAX);
            let len = len.unwrap_or(0).max(0) as u64;
            let b = block.get_or_insert_with(|| Block {
                first_id: id,
                last_id: id,
                start_ns: ts,
                end_ns: ts,
                rows: 0,
                bytes: 0,
                connections: BTreeMap::new(),
            });
            b.last_id = id;
            b.start_ns = b.start_ns.min(ts);
            b.end_ns = b.end_ns.max(ts);
            b.rows += 1;
            b.bytes += len;
            *b.connections.entry(topic).or_default() += 1;
            if b.bytes >= BLOCK_BYTES || b.rows >= BLOCK_ROWS {
                if let Some(full) = block.take() {
                    close(full, &mut units, &mut ranges);
                }
            }
        }
        if let Some(b) = block.take() {
            close(b, &mut units, &mut ranges);
        }
        self.units = units;
        self.ranges = ranges;
        Ok(())
    }

    fn read_block(&self, conn: &Connection, unit: usize) -> Result<UnitData> {
        let (first, last) = self.ranges[unit];
        let mut s = conn
            .prepare_cached("SELECT id, topic_id, timestamp, data FROM messages WHERE id >= ?1 AND id <= ?2 ORDER BY id")
            .map_err(|e| self.sql(e))?;
        let mut rows = s.query([first, last]).map_err(|e| self.sql(e))?;
        let mut bytes = Vec::new();
        let mut records = Vec::new();
        while let Some(row) = rows.next().map_err(|e| self.sql(e))? {
            let id: i64 = row.get(0).map_err(|e| self.sql(e))?;
            let topic: i64 = row.get(1).map_err(|e| self.sql(e))?;
            let ts: i64 = row.get(2).map_err(|e| self.sql(e))?;
            let data = row.get_ref(3).map_err(|e| self.sql(e))?;
            let data = data
                .as_blob_or_null()
                .map_err(|e| self.sql(e.into()))?
                .unwrap_or_default();
            let start = bytes.len();
            if self.message_compressed {
                let out = decompress(Codec::Zstd, data, None).map_err(|w| {
                    IngestError::corrupt(
                        &self.path,
                        Place::Row {
                            table: "messages",
                            id,
                        },
                        w,
                    )
                })?;
                bytes.extend_from_slice(&out);
            } else {
                bytes.extend_from_slice(data);
            }
            records.push(RecordRef {
                conn: u32::try_from(topic).unwrap_or(u32::MAX),
                log_time_ns: u64::try_from(ts).unwrap_or(0),
                start,
                len: bytes.len() - start,
                place: id as u64,
            });
        }
        Ok(UnitData {
            bytes: SharedBytes::Owned(Arc::new(bytes)),
            records,
        })
    }
}

fn decompress_to_temp(path: &Path) -> Result<(PathBuf, tempfile::TempPath)> {
    let compressed = std::fs::metadata(path)
        .map_err(|e| IngestError::io(path, e))?
        .len();
    let cap = compressed
        .saturating_mul(MAX_FILE_EXPANSION)
        .max(MIN_FILE_EXPANSION_BYTES);
    decompress_to_temp_capped(path, cap)
}

/// Decompresses `path` into a temporary file, refusing output beyond `cap` bytes (the file is
/// removed with its handle).
fn decompress_to_temp_capped(path: &Path, cap: u64) -> Result<(PathBuf, tempfile::TempPath)> {
    use std::io::Read;
    let src = std::fs::File::open(path).map_err(|e| IngestError::io(path, e))?;
    let dec = zstd::stream::read::Decoder::new(src).map_err(|e| IngestError::io(path, e))?;
    let mut tmp = tempfile::Builder::new()
        .prefix("irispath-db3-")
        .suffix(".db3")
        .tempfile()
        .map_err(|e| IngestError::io(path, e))?;
    let written =
        std::io::copy(&mut dec.take(cap.saturating_add(1)), tmp.as_file_mut()).map_err(|e| {
            IngestError::corrupt(
                path,
                Place::File,
                format!("a zstd-compressed sqlite3 file ({e})"),
            )
        })?;
    if written > cap {
        return Err(IngestError::corrupt(
            path,
            Place::File,
            format!(
                "a zstd-compressed sqlite3 file of at most {cap} bytes decompressed \
                 (1000 times its size, or 1 GiB); it expands further: refused as a \
                 decompression bomb"
            ),
        ));
    }
    let temp = tmp.into_temp_path();
    Ok((temp.to_path_buf(), temp))
}

impl Container for Db3Reader {
    fn path(&self) -> &Path {
        &self.path
    }

    fn summary(&self) -> FileSummary {
        FileSummary {
            path: self.path.display().to_string(),
            format: "ros2-db3".into(),
            compression: if self.file_compressed {
                "zstd (file)".into()
            } else if self.message_compressed {
                "zstd (message)".into()
            } else {
                "none".into()
            },
            bytes: self.bytes,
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
        if unit >= self.units.len() {
            return Err(IngestError::Usage(format!("no unit {unit}")));
        }
        let conn = self.connect()?;
        let out = self.read_block(&conn, unit);
        self.give_back(conn);
        out
    }

    fn verify_integrity(&self) -> Vec<String> {
        let check = self.connect().and_then(|c| {
            let rows: std::result::Result<Vec<String>, _> = c
                .prepare("PRAGMA quick_check")
                .and_then(|mut s| s.query_map([], |r| r.get::<_, String>(0))?.collect());
            self.give_back(c);
            rows.map_err(|e| self.sql(e))
        });
        match check {
            Ok(rows) if rows.len() == 1 && rows[0] == "ok" => Vec::new(),
            Ok(rows) => rows
                .into_iter()
                .map(|r| format!("{}: sqlite3 integrity check: {r}", self.path.display()))
                .collect(),
            Err(e) => vec![e.to_string()],
        }
    }

    fn place_of(&self, _unit: usize, record_place: u64) -> Place {
        Place::Row {
            table: "messages",
            id: record_place as i64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_compression_beyond_the_cap_is_refused_as_a_bomb() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bag_0.db3.zstd");
        let payload = vec![0u8; 1 << 20];
        std::fs::write(&path, zstd::bulk::compress(&payload, 19).unwrap()).unwrap();
        let (db, _temp) = decompress_to_temp_capped(&path, 1 << 20).unwrap();
        assert_eq!(std::fs::metadata(&db).unwrap().len(), 1 << 20);
        let e = decompress_to_temp_capped(&path, (1 << 20) - 1).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("bag_0.db3.zstd"), "{text}");
        assert!(text.contains("at most 1048575 bytes"), "{text}");
        assert!(text.contains("decompression bomb"), "{text}");
    }
}
