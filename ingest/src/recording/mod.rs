//! A recording: one or several files (split bags, a separate odometry bag, every storage file
//! of a ROS2 bag folder) read as one time-ordered stream, each connection with its compiled
//! schema.

mod detect;
mod merge;
mod parallel;

pub use detect::{open_container, FileKind};
pub use merge::{Message, Messages};
pub use parallel::UnitVisit;

use crate::container::{ConnectionInfo, Container};
use crate::error::{IngestError, Place, Result};
use crate::msgdef::{parse_definition, Registry, Schema};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

/// How to open a recording.
#[derive(Clone, Debug, Default)]
pub struct OpenOptions {
    /// Keep every intact chunk of a damaged file and report what was lost, instead of failing.
    pub salvage: bool,
    /// Extra definition folders (`--msg-path`).
    pub msg_paths: Vec<PathBuf>,
}

/// Something salvage skipped: where, why, and how many message records it held when known.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Loss {
    pub path: PathBuf,
    #[serde(serialize_with = "place_text")]
    pub place: Place,
    pub what: String,
    pub records: Option<u64>,
}

fn place_text<S: serde::Serializer>(p: &Place, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(&p.to_string())
}

/// A connection of the recording with its schema (or why it has none).
#[derive(Debug)]
pub struct Connection {
    /// Index of its file in [`Recording::files`].
    pub file: usize,
    pub info: ConnectionInfo,
    pub schema: std::result::Result<Arc<Schema>, String>,
}

/// Several files read as one recording.
pub struct Recording {
    files: Vec<Box<dyn Container>>,
    connections: Vec<Connection>,
    by_file_id: HashMap<(usize, u32), usize>,
    losses: Vec<Loss>,
    salvage: bool,
}

impl Recording {
    /// Opens every path (files, ROS2 bag folders or their metadata.yaml) and indexes them.
    pub fn open(paths: &[PathBuf], options: &OpenOptions) -> Result<Recording> {
        if paths.is_empty() {
            return Err(IngestError::Usage("no recording given".into()));
        }
        let mut registry = Registry::bundled();
        for dir in &options.msg_paths {
            registry
                .add_msg_path(dir)
                .map_err(|e| IngestError::Usage(format!("--msg-path: {e}")))?;
        }
        let mut files: Vec<Box<dyn Container>> = Vec::new();
        let mut losses = Vec::new();
        for path in paths {
            for (container, lost) in detect::open_path(path, options.salvage)? {
                files.push(container);
                losses.extend(lost);
            }
        }
        Ok(Recording::from_containers(
            files,
            losses,
            &registry,
            options.salvage,
        ))
    }

    /// Builds a recording from already opened files.
    pub fn from_containers(
        files: Vec<Box<dyn Container>>,
        losses: Vec<Loss>,
        registry: &Registry,
        salvage: bool,
    ) -> Recording {
        let mut connections = Vec::new();
        let mut by_file_id = HashMap::new();
        let mut cache: HashMap<(String, String, bool), Arc<Schema>> = HashMap::new();
        for (fi, f) in files.iter().enumerate() {
            for info in f.connections() {
                let key = (
                    info.type_name.to_string(),
                    info.definition
                        .as_ref()
                        .map(|d| d.0.clone())
                        .unwrap_or_default(),
                    info.dialect == crate::msgdef::Dialect::Ros1,
                );
                let schema = match cache.get(&key) {
                    Some(s) => Ok(s.clone()),
                    None => compile(info, registry).map(Arc::new).inspect(|s| {
                        cache.insert(key, s.clone());
                    }),
                };
                by_file_id.insert((fi, info.id), connections.len());
                connections.push(Connection {
                    file: fi,
                    info: info.clone(),
                    schema,
                });
            }
        }
        Recording {
            files,
            connections,
            by_file_id,
            losses,
            salvage,
        }
    }

    /// The files, in the order given (folders expanded).
    pub fn files(&self) -> &[Box<dyn Container>] {
        &self.files
    }

    /// Every connection of every file.
    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }

    /// The connection a file's record belongs to.
    pub fn connection_index(&self, file: usize, id: u32) -> Option<usize> {
        self.by_file_id.get(&(file, id)).copied()
    }

    /// Damage skipped while opening (salvage).
    pub fn open_losses(&self) -> &[Loss] {
        &self.losses
    }

    /// Whether damaged units are skipped (and reported) instead of failing.
    pub fn salvage(&self) -> bool {
        self.salvage
    }

    /// Connections of a topic.
    pub fn topic_connections(&self, topic: &str) -> Vec<usize> {
        self.connections
            .iter()
            .enumerate()
            .filter(|(_, c)| c.info.topic == topic)
            .map(|(i, _)| i)
            .collect()
    }

    /// Message count of every connection from the files' indexes, without reading payloads;
    /// None when a file's index does not say (then count with [`Recording::par_visit`]).
    pub fn indexed_counts(&self) -> Option<Vec<u64>> {
        let mut counts = vec![0u64; self.connections.len()];
        for (fi, f) in self.files.iter().enumerate() {
            for u in f.units() {
                if u.connections.is_empty() && u.count != Some(0) {
                    return None;
                }
                for &(id, n) in &u.connections {
                    let ci = self.connection_index(fi, id)?;
                    counts[ci] += n;
                }
            }
        }
        Some(counts)
    }

    /// Messages of the given connections (all when `None`) in record-time order.
    pub fn messages(&self, only: Option<&[usize]>) -> Messages<'_> {
        Messages::new(self, only)
    }
}

fn compile(info: &ConnectionInfo, registry: &Registry) -> std::result::Result<Schema, String> {
    let carried = match &info.definition {
        Some((text, format)) if !text.trim().is_empty() => {
            parse_definition(&info.type_name, text, *format, info.dialect)
                .map_err(|e| e.to_string())?
        }
        _ => Vec::new(),
    };
    Schema::compile(&info.type_name, &carried, registry, info.dialect).map_err(|e| e.to_string())
}
