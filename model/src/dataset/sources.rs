//! Where a data folder's runs are: a folder `pairs` and `labels` wrote (`pairs/pairs.parquet`,
//! `labels.parquet`), or a release's `data/` (or its bag folder), whose tables are Hive
//! partitions: `pairs/run_id=<id>/part-0.parquet` with the images and calibration beside, and
//! `labels/run_id=<id>/part-0.parquet`.

use crate::error::{ModelError, Result};
use std::path::{Path, PathBuf};

/// The table of a partition in a release.
pub const PARTITION_TABLE: &str = "part-0.parquet";
/// The prefix of a partition's folder name.
pub const RUN_PARTITION: &str = "run_id=";

/// One run's tables and the folder its image paths are relative to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DataSource {
    /// The pairs folder (images and calibration.json).
    pub pairs_dir: PathBuf,
    pub pairs_table: PathBuf,
    pub labels_table: PathBuf,
}

/// The run ids of the partitions under `dir`, sorted.
fn partitions(dir: &Path) -> Result<Vec<String>> {
    let mut ids = Vec::new();
    if !dir.is_dir() {
        return Ok(ids);
    }
    for e in std::fs::read_dir(dir).map_err(|e| ModelError::io(dir, e))? {
        let e = e.map_err(|e| ModelError::io(dir, e))?;
        if let Some(id) = e
            .file_name()
            .to_str()
            .and_then(|n| n.strip_prefix(RUN_PARTITION))
        {
            if e.path().is_dir() {
                ids.push(id.to_string());
            }
        }
    }
    ids.sort();
    Ok(ids)
}

/// The pairs partitions of a release's `data/` (or its bag folder) `dir`: run id and folder,
/// sorted by run id; empty when `dir` is not one.
pub fn pairs_partitions(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let data = release_data(dir);
    Ok(partitions(&data.join("pairs"))?
        .into_iter()
        .map(|id| {
            let folder = data.join("pairs").join(format!("{RUN_PARTITION}{id}"));
            (id, folder)
        })
        .collect())
}

/// A release's bag folder holds data/.
fn release_data(dir: &Path) -> PathBuf {
    if dir.join("data").join("pairs").is_dir() {
        dir.join("data")
    } else {
        dir.to_path_buf()
    }
}

/// The runs of the data folder `dir`.
pub fn sources(dir: &Path) -> Result<Vec<DataSource>> {
    let folder = DataSource {
        pairs_dir: dir.join("pairs"),
        pairs_table: dir.join("pairs").join("pairs.parquet"),
        labels_table: dir.join("labels.parquet"),
    };
    if folder.pairs_table.is_file() || folder.labels_table.is_file() {
        return Ok(vec![folder]);
    }
    let data = release_data(dir);
    let ids = partitions(&data.join("pairs"))?;
    if ids.is_empty() {
        // Neither layout: the plain one's names in the error.
        return Ok(vec![folder]);
    }
    ids.into_iter()
        .map(|id| {
            let part = format!("{RUN_PARTITION}{id}");
            let pairs_dir = data.join("pairs").join(&part);
            let labels_table = data.join("labels").join(&part).join(PARTITION_TABLE);
            if !labels_table.is_file() {
                return Err(ModelError::Format {
                    path: labels_table,
                    what: format!(
                        "the labels of run `{id}` beside its pairs (a release holding the pairs and labels layouts)"
                    ),
                });
            }
            Ok(DataSource {
                pairs_table: pairs_dir.join(PARTITION_TABLE),
                pairs_dir,
                labels_table,
            })
        })
        .collect()
}
