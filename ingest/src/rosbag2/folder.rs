//! Opening a ROS2 bag folder from its metadata.yaml.

use super::db3::Db3Reader;
use super::metadata::BagMetadata;
use crate::container::OpenedContainers;
use crate::error::{IngestError, Place, Result};
use crate::mcapfile::McapReader;
use std::path::{Path, PathBuf};

/// Opens every storage file a bag folder's metadata.yaml lists, in its order.
pub fn open_folder(dir: &Path, salvage: bool) -> Result<(BagMetadata, OpenedContainers)> {
    let meta_path = dir.join("metadata.yaml");
    let text = std::fs::read_to_string(&meta_path).map_err(|e| IngestError::io(&meta_path, e))?;
    let meta =
        BagMetadata::parse(&text).map_err(|w| IngestError::corrupt(&meta_path, Place::File, w))?;
    if !(1..=9).contains(&meta.version) && meta.version != 0 {
        tracing::warn!(
            "{}: metadata version {} is newer than 9; reading it as 9",
            meta_path.display(),
            meta.version
        );
    }
    let mut paths: Vec<String> = meta.relative_file_paths.clone();
    if paths.is_empty() {
        paths = meta.files.iter().map(|f| f.path.clone()).collect();
    }
    if paths.is_empty() {
        return Err(IngestError::corrupt(
            &meta_path,
            Place::File,
            "relative_file_paths listing the storage files",
        ));
    }
    let mut out: OpenedContainers = Vec::new();
    for rel in &paths {
        let path = resolve(dir, rel).ok_or_else(|| {
            IngestError::corrupt(
                &meta_path,
                Place::File,
                format!("storage file `{rel}` next to metadata.yaml (not found)"),
            )
        })?;
        let storage = meta.storage_identifier.as_str();
        let is_mcap = storage == "mcap" || path.to_string_lossy().ends_with(".mcap");
        if is_mcap {
            if meta.file_compressed() {
                return Err(IngestError::Unsupported {
                    path,
                    what: "zstd FILE compression of mcap storage".into(),
                });
            }
            let (r, losses) = McapReader::open(&path, salvage, true)?;
            out.push((Box::new(r), losses));
        } else if storage == "sqlite3" || storage.is_empty() {
            let r = Db3Reader::open(&path, meta.message_compressed())?;
            out.push((Box::new(r), Vec::new()));
        } else {
            return Err(IngestError::Unsupported {
                path: meta_path.clone(),
                what: format!("storage `{storage}`"),
            });
        }
    }
    Ok((meta, out))
}

/// rosbag2 lists paths relative to the folder; some versions prefix the folder's own name.
fn resolve(dir: &Path, rel: &str) -> Option<PathBuf> {
    let direct = dir.join(rel);
    if direct.is_file() {
        return Some(direct);
    }
    let name = Path::new(rel).file_name()?;
    let flat = dir.join(name);
    if flat.is_file() {
        return Some(flat);
    }
    dir.parent().map(|p| p.join(rel)).filter(|p| p.is_file())
}
