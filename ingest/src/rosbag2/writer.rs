//! Writing ROS2 bag folders (metadata.yaml version 8) with one storage file: sqlite3 (schema
//! 4, with message definitions) or MCAP. The folder is written under a temporary name and
//! renamed when complete.

use super::metadata::{
    BagMetadata, Duration, FileInformation, MetadataFile, StartingTime, TopicMetadata,
    TopicWithCount,
};
use crate::codec::Encoding;
use crate::error::{IngestError, Result};
use crate::mcapfile::{McapCompression, McapWriter};
use crate::msgdef::{ros2_message_definition, Schema};
use rusqlite::Connection;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The storage of a written bag folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rosbag2Storage {
    Sqlite3,
    Mcap(McapCompression),
}

/// rosbag2's default QoS for a reliable, volatile publisher (as `ros2 bag record` stores it).
const QOS_VOLATILE: &str = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false";

enum Store {
    Sqlite(Connection),
    Mcap(Box<McapWriter>),
}

struct Topic {
    name: String,
    type_name: String,
    qos: String,
    count: u64,
    channel: u16,
}

/// Streams messages into a new ROS2 bag folder.
pub struct Rosbag2Writer {
    dir: PathBuf,
    tmp_dir: PathBuf,
    file_name: String,
    store: Store,
    topics: Vec<Topic>,
    definitions: BTreeMap<String, String>,
    start: Option<u64>,
    end: u64,
    pending: usize,
}

const SQLITE_SCHEMA: &str = "
PRAGMA journal_mode = OFF;
PRAGMA synchronous = OFF;
CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, type_description_hash TEXT NOT NULL);
CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL, encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL, type_description_hash TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
INSERT INTO schema(schema_version, ros_distro) VALUES (4, 'irispath');
BEGIN;
";

/// Messages per sqlite transaction.
const BATCH: usize = 2000;

impl Rosbag2Writer {
    /// Creates the folder `dir` (which must not exist).
    pub fn create(dir: &Path, storage: Rosbag2Storage) -> Result<Rosbag2Writer> {
        if dir.exists() {
            return Err(IngestError::Usage(format!(
                "{}: already exists",
                dir.display()
            )));
        }
        let name = dir
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("bag")
            .to_string();
        let tmp_dir = dir.with_file_name(format!("{name}.partial"));
        if tmp_dir.exists() {
            std::fs::remove_dir_all(&tmp_dir).map_err(|e| IngestError::io(&tmp_dir, e))?;
        }
        std::fs::create_dir_all(&tmp_dir).map_err(|e| IngestError::io(&tmp_dir, e))?;
        let (file_name, store) = match storage {
            Rosbag2Storage::Sqlite3 => {
                let file_name = format!("{name}_0.db3");
                let path = tmp_dir.join(&file_name);
                let conn = Connection::open(&path).map_err(|e| IngestError::Sqlite {
                    path: path.clone(),
                    source: e,
                })?;
                conn.execute_batch(SQLITE_SCHEMA)
                    .map_err(|e| IngestError::Sqlite {
                        path: path.clone(),
                        source: e,
                    })?;
                (file_name, Store::Sqlite(conn))
            }
            Rosbag2Storage::Mcap(c) => {
                let file_name = format!("{name}_0.mcap");
                (
                    file_name.clone(),
                    Store::Mcap(Box::new(McapWriter::create(
                        &tmp_dir.join(&file_name),
                        Encoding::Cdr,
                        c,
                    )?)),
                )
            }
        };
        Ok(Rosbag2Writer {
            dir: dir.to_path_buf(),
            tmp_dir,
            file_name,
            store,
            topics: Vec::new(),
            definitions: BTreeMap::new(),
            start: None,
            end: 0,
            pending: 0,
        })
    }

    fn db_path(&self) -> PathBuf {
        self.tmp_dir.join(&self.file_name)
    }

    /// Declares a topic (CDR); `transient_local` for latched topics such as /tf_static.
    pub fn add_topic(
        &mut self,
        topic: &str,
        schema: &Schema,
        transient_local: bool,
    ) -> Result<u32> {
        let type_name = schema.root_name().to_string();
        let qos = if transient_local {
            QOS_VOLATILE.replacen("durability: 2", "durability: 1", 1)
        } else {
            QOS_VOLATILE.to_string()
        };
        let id = self.topics.len() as u32;
        let definition = ros2_message_definition(schema);
        let channel = match &mut self.store {
            Store::Sqlite(conn) => {
                conn.execute(
                    "INSERT INTO topics(id, name, type, serialization_format, offered_qos_profiles, type_description_hash) VALUES (?1, ?2, ?3, 'cdr', ?4, '')",
                    rusqlite::params![id + 1, topic, type_name, qos],
                )
                .map_err(|e| IngestError::Sqlite { path: self.tmp_dir.join(&self.file_name), source: e })?;
                if !self.definitions.contains_key(&type_name) {
                    conn.execute(
                        "INSERT INTO message_definitions(topic_type, encoding, encoded_message_definition, type_description_hash) VALUES (?1, 'ros2msg', ?2, '')",
                        rusqlite::params![type_name, definition],
                    )
                    .map_err(|e| IngestError::Sqlite { path: self.tmp_dir.join(&self.file_name), source: e })?;
                }
                0
            }
            Store::Mcap(w) => {
                let mut meta = BTreeMap::new();
                meta.insert("offered_qos_profiles".to_string(), qos.clone());
                w.add_channel(topic, schema, &meta)?
            }
        };
        self.definitions.insert(type_name.clone(), definition);
        self.topics.push(Topic {
            name: topic.to_string(),
            type_name,
            qos,
            count: 0,
            channel,
        });
        Ok(id)
    }

    /// Appends one CDR message.
    pub fn write(&mut self, topic: u32, time_ns: u64, data: &[u8]) -> Result<()> {
        let t = self
            .topics
            .get_mut(topic as usize)
            .ok_or_else(|| IngestError::Usage(format!("topic {topic} was never added")))?;
        t.count += 1;
        let channel = t.channel;
        self.start = Some(self.start.map_or(time_ns, |s| s.min(time_ns)));
        self.end = self.end.max(time_ns);
        match &mut self.store {
            Store::Sqlite(conn) => {
                let stamp = i64::try_from(time_ns)
                    .map_err(|_| IngestError::Usage("a time below 2^63 ns".into()))?;
                let r = conn
                    .prepare_cached(
                        "INSERT INTO messages(topic_id, timestamp, data) VALUES (?1, ?2, ?3)",
                    )
                    .and_then(|mut s| s.execute(rusqlite::params![topic + 1, stamp, data]));
                r.map_err(|e| IngestError::Sqlite {
                    path: self.tmp_dir.join(&self.file_name),
                    source: e,
                })?;
                self.pending += 1;
                if self.pending >= BATCH {
                    conn.execute_batch("COMMIT; BEGIN;")
                        .map_err(|e| IngestError::Sqlite {
                            path: self.tmp_dir.join(&self.file_name),
                            source: e,
                        })?;
                    self.pending = 0;
                }
                Ok(())
            }
            Store::Mcap(w) => w.write(channel, time_ns, data),
        }
    }

    fn metadata(&self) -> BagMetadata {
        let start = self.start.unwrap_or(0);
        let duration = self.end.saturating_sub(start) as i64;
        let count = self.topics.iter().map(|t| t.count).sum();
        BagMetadata {
            version: 8,
            storage_identifier: match self.store {
                Store::Sqlite(_) => "sqlite3".into(),
                Store::Mcap(_) => "mcap".into(),
            },
            relative_file_paths: vec![self.file_name.clone()],
            duration: Duration {
                nanoseconds: duration,
            },
            starting_time: StartingTime {
                nanoseconds_since_epoch: start as i64,
            },
            message_count: count,
            topics_with_message_count: self
                .topics
                .iter()
                .map(|t| TopicWithCount {
                    topic_metadata: TopicMetadata {
                        name: t.name.clone(),
                        type_name: t.type_name.clone(),
                        serialization_format: "cdr".into(),
                        offered_qos_profiles: serde_yaml::Value::String(t.qos.clone()),
                        type_description_hash: Some(String::new()),
                    },
                    message_count: t.count,
                })
                .collect(),
            compression_format: Some(String::new()),
            compression_mode: Some(String::new()),
            files: vec![FileInformation {
                path: self.file_name.clone(),
                starting_time: StartingTime {
                    nanoseconds_since_epoch: start as i64,
                },
                duration: Duration {
                    nanoseconds: duration,
                },
                message_count: count,
            }],
            custom_data: None,
            ros_distro: Some("irispath".into()),
        }
    }

    /// Writes metadata.yaml, closes the storage file and renames the folder.
    pub fn finish(self) -> Result<PathBuf> {
        let meta = self.metadata();
        let yaml = serde_yaml::to_string(&MetadataFile {
            rosbag2_bagfile_information: meta,
        })
        .map_err(|e| IngestError::Usage(format!("metadata.yaml: {e}")))?;
        let db_path = self.db_path();
        match self.store {
            Store::Sqlite(conn) => {
                let sql = |e| IngestError::Sqlite {
                    path: db_path.clone(),
                    source: e,
                };
                conn.execute(
                    "INSERT INTO metadata(metadata_version, metadata) VALUES (8, ?1)",
                    [yaml.trim_end()],
                )
                .map_err(sql)?;
                conn.execute_batch("COMMIT;").map_err(sql)?;
                conn.close().map_err(|(_, e)| sql(e))?;
            }
            Store::Mcap(w) => {
                w.finish()?;
            }
        }
        let meta_path = self.tmp_dir.join("metadata.yaml");
        std::fs::write(&meta_path, yaml).map_err(|e| IngestError::io(&meta_path, e))?;
        std::fs::rename(&self.tmp_dir, &self.dir).map_err(|e| IngestError::io(&self.dir, e))?;
        Ok(self.dir)
    }
}
