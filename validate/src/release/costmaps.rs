//! The costmaps layout of a release, from its description in schemas/costmaps.schema.json:
//! `data/costmaps/run_id=<id>/part-0.parquet` indexes each run's costmaps (its columns, the
//! files its rows name, which must be in the partition) and `data/costmaps/model/` holds the
//! model that made them, whose weights' SHA-256 every row's `model_sha256` must be.

use std::collections::BTreeSet;

use arrow_array::{Array, LargeStringArray, StringArray, StringViewArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ProjectionMask;

use super::bagit::Bag;
use super::report::{check, Problems};
use super::tables::{Summaries, Summary};

/// The layout's folder.
pub const FOLDER: &str = "data/costmaps/";
/// The model's folder.
pub const MODEL: &str = "data/costmaps/model/";
/// The files the model folder must hold.
const MODEL_FILES: [&str; 2] = ["model.safetensors", "config.json"];
/// The weights, whose SHA-256 the rows name.
const WEIGHTS: &str = "data/costmaps/model/model.safetensors";
/// The columns of a costmaps table (schemas/costmaps.schema.json `required`).
pub const COLUMNS: [&str; 20] = [
    "run_id",
    "ir_stamp_ns",
    "npy_path",
    "png_path",
    "overlay_path",
    "bev_path",
    "rows",
    "cols",
    "patch_px",
    "stride",
    "speed_mps",
    "png_scale",
    "bev_cell_m",
    "bev_x_min_m",
    "bev_y_min_m",
    "model_sha256",
    "variant",
    "min",
    "max",
    "mean",
];
/// The columns naming a file of the partition.
const FILE_COLUMNS: [&str; 4] = ["npy_path", "png_path", "overlay_path", "bev_path"];
/// The most distinct `model_sha256` values kept of one table (one is expected).
const MAX_SHAS: usize = 16;

/// What is kept of a costmaps table beyond its columns: the model hashes and the files named.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CostmapColumns {
    pub model_sha256: BTreeSet<String>,
    /// Every value of the file columns, relative to the table's folder.
    pub files: Vec<String>,
}

/// Whether `rel` (relative to the bag) is a costmaps table.
pub fn is_table(rel: &str) -> bool {
    rel.starts_with(FOLDER) && !rel.starts_with(MODEL) && rel.ends_with(".parquet")
}

fn strings(column: &dyn Array, out: &mut dyn FnMut(Option<&str>)) -> Result<(), String> {
    if let Some(a) = column.as_any().downcast_ref::<StringArray>() {
        a.iter().for_each(out);
    } else if let Some(a) = column.as_any().downcast_ref::<LargeStringArray>() {
        a.iter().for_each(out);
    } else if let Some(a) = column.as_any().downcast_ref::<StringViewArray>() {
        a.iter().for_each(out);
    } else {
        return Err(format!("of type {}, expected a string", column.data_type()));
    }
    Ok(())
}

/// Reads the model hashes and file names of a costmaps table (`Ok(None)` when a column is
/// missing: the column check names it).
pub fn read_columns(bytes: &[u8]) -> Result<Option<CostmapColumns>, String> {
    let builder = ParquetRecordBatchReaderBuilder::try_new(bytes::Bytes::copy_from_slice(bytes))
        .map_err(|e| e.to_string())?;
    let schema = builder.parquet_schema();
    let names: Vec<&str> = schema
        .root_schema()
        .get_fields()
        .iter()
        .map(|f| f.name())
        .collect();
    let mut wanted = vec!["model_sha256"];
    wanted.extend(FILE_COLUMNS);
    let mut indices = Vec::new();
    for w in &wanted {
        match names.iter().position(|n| n == w) {
            Some(i) => indices.push(i),
            None => return Ok(None),
        }
    }
    let mask = ProjectionMask::roots(schema, indices.iter().copied());
    let reader = builder
        .with_projection(mask)
        .build()
        .map_err(|e| e.to_string())?;
    let mut out = CostmapColumns::default();
    for batch in reader {
        let batch = batch.map_err(|e| e.to_string())?;
        for w in &wanted {
            let column = batch
                .column_by_name(w)
                .ok_or_else(|| format!("column {w} missing from a batch"))?;
            let mut bad_null = false;
            if *w == "model_sha256" {
                strings(column.as_ref(), &mut |v| match v {
                    Some(v) if out.model_sha256.len() < MAX_SHAS => {
                        out.model_sha256.insert(v.to_string());
                    }
                    Some(_) => {}
                    None => bad_null = true,
                })
            } else {
                strings(column.as_ref(), &mut |v| match v {
                    Some(v) => out.files.push(v.to_string()),
                    None => bad_null = true,
                })
            }
            .map_err(|e| format!("column {w} {e}"))?;
            if bad_null {
                return Err(format!(
                    "column {w} holds nulls, expected a value in every row"
                ));
            }
        }
    }
    Ok(Some(out))
}

/// Checks the costmaps layout of `bag`: the model folder, each table's columns, model hashes
/// (with checksums, not with `fast`) and the files its rows name. `held`: release.json says the
/// part holds the layout (None: it says nothing, the folder's presence decides).
pub fn check_costmaps(
    bag: &Bag,
    summaries: &Summaries,
    held: Option<bool>,
    fast: bool,
    p: &mut Problems,
) {
    let any = bag.files.keys().any(|f| f.starts_with(FOLDER));
    if !held.unwrap_or(any) {
        return;
    }
    for f in MODEL_FILES {
        let want = format!("{MODEL}{f}");
        if !bag.files.contains_key(&want) {
            p.add(
                check::TABLES,
                &want,
                "the costmaps' model file (a release with costmaps carries the model that made them)",
            );
        }
    }
    let weights = bag
        .files
        .get(WEIGHTS)
        .and_then(|f| f.digests.as_ref())
        .map(|d| hex(&d.sha256));
    if fast {
        return;
    }
    let tables: Vec<&String> = bag.files.keys().filter(|f| is_table(f)).collect();
    for table in tables {
        let folder = table.rsplit_once('/').map_or("", |(dir, _)| dir);
        let Some(Summary::Parquet(Ok(summary))) = summaries.get(table.as_str()) else {
            // Unreadable tables are reported by the partition checks.
            continue;
        };
        let missing: Vec<&str> = COLUMNS
            .iter()
            .copied()
            .filter(|c| !summary.columns.iter().any(|s| s == c))
            .collect();
        if !missing.is_empty() {
            p.add(
                check::TABLES,
                table,
                format!(
                    "the columns of schemas/costmaps.schema.json, missing: {}",
                    missing.join(", ")
                ),
            );
        }
        match &summary.costmaps {
            Some(Ok(cols)) => {
                if let Some(w) = &weights {
                    let other: Vec<&str> = cols
                        .model_sha256
                        .iter()
                        .map(String::as_str)
                        .filter(|s| s != w)
                        .collect();
                    if !other.is_empty() {
                        p.add(
                            check::TABLES,
                            table,
                            format!(
                                "model_sha256 {}, expected {w} (the SHA-256 of {WEIGHTS}) in every row",
                                other.join(", ")
                            ),
                        );
                    }
                }
                let absent: Vec<&String> = cols
                    .files
                    .iter()
                    .filter(|f| {
                        f.contains("..")
                            || f.starts_with('/')
                            || !bag.files.contains_key(&format!("{folder}/{f}"))
                    })
                    .collect();
                if let Some(first) = absent.first() {
                    p.add(
                        check::TABLES,
                        table,
                        format!(
                            "{} of the files its rows name are not in {folder}/ (first: {first})",
                            absent.len()
                        ),
                    );
                }
            }
            Some(Err(why)) => p.add(check::TABLES, table, why.clone()),
            None => {}
        }
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_columns_are_the_schemas() {
        let schema: serde_json::Value =
            serde_json::from_str(include_str!("../../../schemas/costmaps.schema.json"))
                .expect("schema");
        let required: Vec<&str> = schema["required"]
            .as_array()
            .expect("required")
            .iter()
            .filter_map(|v| v.as_str())
            .collect();
        assert_eq!(required, COLUMNS);
        assert!(is_table("data/costmaps/run_id=a/part-0.parquet"));
        assert!(!is_table("data/costmaps/model/x.parquet"));
        assert!(read_columns(b"PAR1 not really").is_err());
    }
}
