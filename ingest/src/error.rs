//! Errors of the readers and writers: each names the file, the place in it and what was
//! expected there.

use crate::codec::DecodeError;
use std::fmt;
use std::path::PathBuf;

/// Where in a file a problem is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Place {
    /// A byte offset in the file.
    Byte(u64),
    /// The chunk record that starts at this byte.
    Chunk(u64),
    /// A byte offset inside the (decompressed) data of the chunk that starts at `chunk`.
    InChunk { chunk: u64, offset: u64 },
    /// A row of a sqlite3 table.
    Row { table: &'static str, id: i64 },
    /// A line of a text file.
    Line(usize),
    /// The file as a whole.
    File,
}

impl fmt::Display for Place {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Place::Byte(b) => write!(f, "byte {b}"),
            Place::Chunk(b) => write!(f, "chunk at byte {b}"),
            Place::InChunk { chunk, offset } => {
                write!(f, "chunk at byte {chunk}, byte {offset} of its data")
            }
            Place::Row { table, id } => write!(f, "{table} row {id}"),
            Place::Line(l) => write!(f, "line {l}"),
            Place::File => write!(f, "file"),
        }
    }
}

fn topic_suffix(topic: &Option<String>) -> String {
    match topic {
        Some(t) => format!(" (topic {t})"),
        None => String::new(),
    }
}

/// Everything that can go wrong reading or writing a recording.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    /// The operating system refused.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The bytes are not what the format requires.
    #[error("{path}: {place}{}: expected {what}", topic_suffix(.topic))]
    Corrupt {
        path: PathBuf,
        place: Place,
        topic: Option<String>,
        what: String,
    },
    /// A message does not decode against its definition.
    #[error("{path}: {place} (topic {topic}): {source}")]
    Decode {
        path: PathBuf,
        place: Place,
        topic: String,
        /// Boxed: the decoder's error is large, and every `Result` of this crate carries it.
        #[source]
        source: Box<DecodeError>,
    },
    /// A valid file using something this reader does not handle.
    #[error("{path}: unsupported: {what}")]
    Unsupported { path: PathBuf, what: String },
    /// The sqlite3 layer failed.
    #[error("{path}: sqlite3: {source}")]
    Sqlite {
        path: PathBuf,
        #[source]
        source: rusqlite::Error,
    },
    /// Bad arguments (no such topic, nothing to read).
    #[error("{0}")]
    Usage(String),
}

impl IngestError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> IngestError {
        IngestError::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn corrupt(
        path: impl Into<PathBuf>,
        place: Place,
        what: impl Into<String>,
    ) -> IngestError {
        IngestError::Corrupt {
            path: path.into(),
            place,
            topic: None,
            what: what.into(),
        }
    }

    /// Attaches the topic a structural problem concerns.
    pub(crate) fn with_topic(mut self, t: Option<&str>) -> IngestError {
        if let IngestError::Corrupt { topic, .. } = &mut self {
            if topic.is_none() {
                *topic = t.map(str::to_string);
            }
        }
        self
    }
}

/// Result alias of this crate.
pub type Result<T, E = IngestError> = std::result::Result<T, E>;
