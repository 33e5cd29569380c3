//! One writer over every output format, for synthetic runs and conversions: topics declared by
//! type (definitions from the bundled set, in the format's dialect), messages given as
//! [`Value`] trees and serialised by the format's encoding.

use crate::bag1::{Bag1Compression, Bag1Writer};
use crate::codec::{encode, Encoding, Value};
use crate::error::{IngestError, Result};
use crate::mcapfile::{McapCompression, McapWriter};
use crate::msgdef::{Dialect, Registry, Schema, TypeName};
use crate::rosbag2::{Rosbag2Storage, Rosbag2Writer};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The recording formats irispath writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OutputFormat {
    /// ROS1 bag, uncompressed chunks.
    Ros1,
    /// ROS1 bag, bz2 chunks.
    Ros1Bz2,
    /// ROS1 bag, lz4 chunks.
    Ros1Lz4,
    /// ROS2 bag folder, sqlite3 storage.
    Ros2Db3,
    /// ROS2 bag folder, MCAP storage (uncompressed chunks, rosbag2's default).
    Ros2Mcap,
    /// A plain MCAP file, ROS2 (CDR) messages, zstd chunks.
    Mcap,
}

impl OutputFormat {
    /// Every format, in the order of the command line's list.
    pub const ALL: [OutputFormat; 6] = [
        OutputFormat::Ros1,
        OutputFormat::Ros1Bz2,
        OutputFormat::Ros1Lz4,
        OutputFormat::Ros2Db3,
        OutputFormat::Ros2Mcap,
        OutputFormat::Mcap,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            OutputFormat::Ros1 => "ros1",
            OutputFormat::Ros1Bz2 => "ros1-bz2",
            OutputFormat::Ros1Lz4 => "ros1-lz4",
            OutputFormat::Ros2Db3 => "ros2-db3",
            OutputFormat::Ros2Mcap => "ros2-mcap",
            OutputFormat::Mcap => "mcap",
        }
    }

    /// Parses a command-line name.
    pub fn parse(s: &str) -> Option<OutputFormat> {
        OutputFormat::ALL.into_iter().find(|f| f.name() == s)
    }

    /// ROS generation of its messages.
    pub fn dialect(self) -> Dialect {
        match self {
            OutputFormat::Ros1 | OutputFormat::Ros1Bz2 | OutputFormat::Ros1Lz4 => Dialect::Ros1,
            _ => Dialect::Ros2,
        }
    }

    /// Serialisation of its messages.
    pub fn encoding(self) -> Encoding {
        match self.dialect() {
            Dialect::Ros1 => Encoding::Ros1,
            Dialect::Ros2 => Encoding::Cdr,
        }
    }

    /// Whether the output is a folder (ROS2 bags) rather than one file.
    pub fn is_folder(self) -> bool {
        matches!(self, OutputFormat::Ros2Db3 | OutputFormat::Ros2Mcap)
    }
}

enum Inner {
    Bag1(Bag1Writer),
    Rosbag2(Rosbag2Writer),
    /// Boxed: an MCAP writer is much larger than the others.
    Mcap(Box<McapWriter>),
}

/// A declared topic.
#[derive(Clone, Debug)]
pub struct Topic {
    pub name: String,
    pub schema: Arc<Schema>,
    pub encoding: Encoding,
    id: u32,
}

impl Topic {
    /// Serialises a message of this topic (pure; safe to call from worker threads).
    pub fn serialise(&self, value: &Value<'_>) -> Result<Vec<u8>> {
        encode(&self.schema, value, self.encoding)
            .map_err(|e| IngestError::Usage(format!("topic {}: {e}", self.name)))
    }
}

/// Writes a recording in any [`OutputFormat`].
pub struct RecordingWriter {
    format: OutputFormat,
    inner: Inner,
    registry: Registry,
    topics: Vec<Topic>,
}

impl RecordingWriter {
    /// Creates the output (a file, or a folder for ROS2 bags); written under a temporary name.
    pub fn create(path: &Path, format: OutputFormat) -> Result<RecordingWriter> {
        let inner = match format {
            OutputFormat::Ros1 => Inner::Bag1(Bag1Writer::create(path, Bag1Compression::None)?),
            OutputFormat::Ros1Bz2 => Inner::Bag1(Bag1Writer::create(path, Bag1Compression::Bz2)?),
            OutputFormat::Ros1Lz4 => Inner::Bag1(Bag1Writer::create(path, Bag1Compression::Lz4)?),
            OutputFormat::Ros2Db3 => {
                Inner::Rosbag2(Rosbag2Writer::create(path, Rosbag2Storage::Sqlite3)?)
            }
            OutputFormat::Ros2Mcap => Inner::Rosbag2(Rosbag2Writer::create(
                path,
                Rosbag2Storage::Mcap(McapCompression::None),
            )?),
            OutputFormat::Mcap => Inner::Mcap(Box::new(McapWriter::create(
                path,
                Encoding::Cdr,
                McapCompression::Zstd,
            )?)),
        };
        Ok(RecordingWriter {
            format,
            inner,
            registry: Registry::bundled(),
            topics: Vec::new(),
        })
    }

    /// The format being written.
    pub fn format(&self) -> OutputFormat {
        self.format
    }

    /// Declares a topic of a bundled type; `latched` for static data such as /tf_static.
    pub fn add_topic(&mut self, topic: &str, type_name: &TypeName, latched: bool) -> Result<Topic> {
        let schema = Schema::compile(type_name, &[], &self.registry, self.format.dialect())
            .map_err(|e| IngestError::Usage(format!("topic {topic}: {e}")))?;
        let id = match &mut self.inner {
            Inner::Bag1(w) => w.add_connection(topic, &schema, "/irispath", latched),
            Inner::Rosbag2(w) => w.add_topic(topic, &schema, latched)?,
            Inner::Mcap(w) => u32::from(w.add_channel(topic, &schema, &BTreeMap::new())?),
        };
        let t = Topic {
            name: topic.to_string(),
            schema: Arc::new(schema),
            encoding: self.format.encoding(),
            id,
        };
        self.topics.push(t.clone());
        Ok(t)
    }

    /// Appends an already serialised message.
    pub fn write_raw(&mut self, topic: &Topic, time_ns: u64, data: &[u8]) -> Result<()> {
        match &mut self.inner {
            Inner::Bag1(w) => w.write(topic.id, time_ns, data),
            Inner::Rosbag2(w) => w.write(topic.id, time_ns, data),
            Inner::Mcap(w) => w.write(topic.id as u16, time_ns, data),
        }
    }

    /// Serialises and appends a message.
    pub fn write(&mut self, topic: &Topic, time_ns: u64, value: &Value<'_>) -> Result<()> {
        let data = topic.serialise(value)?;
        self.write_raw(topic, time_ns, &data)
    }

    /// Completes the output and gives it its final name.
    pub fn finish(self) -> Result<PathBuf> {
        match self.inner {
            Inner::Bag1(w) => w.finish(),
            Inner::Rosbag2(w) => w.finish(),
            Inner::Mcap(w) => w.finish(),
        }
    }
}
