//! Writing MCAP with the `mcap` crate: chunked, zstd or lz4 (or none), ROS1 (`ros1msg` +
//! `ros1`) or ROS2 (`ros2msg` + `cdr`) channels. Written under a temporary name, renamed when
//! complete.

use crate::codec::Encoding;
use crate::error::{IngestError, Result};
use crate::msgdef::{ros1_message_definition, ros2_message_definition, Schema};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Chunk compression of a written MCAP file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum McapCompression {
    None,
    Zstd,
    Lz4,
}

/// Streams messages into a new MCAP file.
pub struct McapWriter {
    path: PathBuf,
    tmp: PathBuf,
    inner: mcap::Writer<std::io::BufWriter<std::fs::File>>,
    encoding: Encoding,
    sequences: Vec<u32>,
}

fn mcap_err(path: &Path, e: mcap::McapError) -> IngestError {
    IngestError::io(path, std::io::Error::other(e.to_string()))
}

impl McapWriter {
    /// Creates `path`; `encoding` decides the profile (`ros1` or `ros2`).
    pub fn create(
        path: &Path,
        encoding: Encoding,
        compression: McapCompression,
    ) -> Result<McapWriter> {
        let tmp = path.with_extension("mcap.partial");
        let file = std::fs::File::create(&tmp).map_err(|e| IngestError::io(&tmp, e))?;
        let profile = match encoding {
            Encoding::Ros1 => "ros1",
            Encoding::Cdr => "ros2",
        };
        let options = mcap::WriteOptions::new()
            .profile(profile)
            .library("irispath")
            .compression(match compression {
                McapCompression::None => None,
                McapCompression::Zstd => Some(mcap::Compression::Zstd),
                McapCompression::Lz4 => Some(mcap::Compression::Lz4),
            })
            .chunk_size(Some(4 << 20));
        let inner = options
            .create(std::io::BufWriter::with_capacity(1 << 20, file))
            .map_err(|e| mcap_err(&tmp, e))?;
        Ok(McapWriter {
            path: path.to_path_buf(),
            tmp,
            inner,
            encoding,
            sequences: Vec::new(),
        })
    }

    /// Declares a topic with its schema; `metadata` goes on the channel (rosbag2 puts
    /// `offered_qos_profiles` there). Returns the channel id.
    pub fn add_channel(
        &mut self,
        topic: &str,
        schema: &Schema,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16> {
        let (schema_encoding, text, message_encoding, name) = match self.encoding {
            Encoding::Ros1 => (
                "ros1msg",
                ros1_message_definition(schema),
                "ros1",
                schema.root_name().ros1(),
            ),
            Encoding::Cdr => (
                "ros2msg",
                ros2_message_definition(schema),
                "cdr",
                schema.root_name().to_string(),
            ),
        };
        let schema_id = self
            .inner
            .add_schema(&name, schema_encoding, text.as_bytes())
            .map_err(|e| mcap_err(&self.tmp, e))?;
        let id = self
            .inner
            .add_channel(schema_id, topic, message_encoding, metadata)
            .map_err(|e| mcap_err(&self.tmp, e))?;
        if self.sequences.len() <= id as usize {
            self.sequences.resize(id as usize + 1, 0);
        }
        Ok(id)
    }

    /// Appends one message; log and publish time are both `time_ns`.
    pub fn write(&mut self, channel: u16, time_ns: u64, data: &[u8]) -> Result<()> {
        let seq = self
            .sequences
            .get_mut(channel as usize)
            .ok_or_else(|| IngestError::Usage(format!("channel {channel} was never added")))?;
        *seq += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: *seq,
            log_time: time_ns,
            publish_time: time_ns,
        };
        self.inner
            .write_to_known_channel(&header, data)
            .map_err(|e| mcap_err(&self.tmp, e))
    }

    /// Writes the summary and renames the file to its final name.
    pub fn finish(mut self) -> Result<PathBuf> {
        self.inner.finish().map_err(|e| mcap_err(&self.tmp, e))?;
        let mut buf = self.inner.into_inner();
        use std::io::Write;
        buf.flush().map_err(|e| IngestError::io(&self.tmp, e))?;
        buf.get_ref()
            .sync_all()
            .map_err(|e| IngestError::io(&self.tmp, e))?;
        drop(buf);
        std::fs::rename(&self.tmp, &self.path).map_err(|e| IngestError::io(&self.path, e))?;
        Ok(self.path)
    }
}
