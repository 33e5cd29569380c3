//! The rows training and inference read from `pairs/pairs.parquet` and `labels.parquet`.

use crate::error::{ModelError, Result};
use arrow_array::{Array, Float64Array, Int64Array, RecordBatch, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::Path;

/// One row of pairs.parquet.
#[derive(Clone, Debug, PartialEq)]
pub struct PairEntry {
    pub run_id: String,
    pub ir_stamp_ns: i64,
    /// Relative to the pairs folder.
    pub ir_path: String,
    /// The 8-bit rendering of the IR.
    pub ir8_path: String,
    pub rgb_path: String,
    pub speed_mps: Option<f64>,
}

/// One IR row of labels.parquet that saw its footprint.
#[derive(Clone, Debug, PartialEq)]
pub struct IrLabel {
    pub stamp_ns: i64,
    pub window_start_ns: i64,
    pub window_end_ns: i64,
    pub speed_mps: f64,
    pub cost: f64,
    pub image_stamp_ns: i64,
    pub patch_u: f64,
    pub patch_v: f64,
}

fn batches(path: &Path) -> Result<Vec<RecordBatch>> {
    let f = std::fs::File::open(path).map_err(|e| ModelError::io(path, e))?;
    let fmt = |e: &dyn std::fmt::Display| ModelError::Format {
        path: path.to_path_buf(),
        what: format!("a Parquet table: {e}"),
    };
    let reader = ParquetRecordBatchReaderBuilder::try_new(f)
        .map_err(|e| fmt(&e))?
        .build()
        .map_err(|e| fmt(&e))?;
    reader
        .map(|b| b.map_err(|e| fmt(&e)))
        .collect::<Result<Vec<_>>>()
}

fn column<'a, T: 'static>(
    path: &Path,
    b: &'a RecordBatch,
    name: &str,
    kind: &str,
) -> Result<&'a T> {
    b.column_by_name(name)
        .and_then(|c| c.as_any().downcast_ref::<T>())
        .ok_or_else(|| ModelError::Format {
            path: path.to_path_buf(),
            what: format!("a column `{name}` of {kind}"),
        })
}

/// Every pair.
pub fn read_pairs(path: &Path) -> Result<Vec<PairEntry>> {
    let mut out = Vec::new();
    for b in batches(path)? {
        let run = column::<StringArray>(path, &b, "run_id", "strings")?;
        let stamp = column::<Int64Array>(path, &b, "ir_stamp_ns", "int64")?;
        let ir = column::<StringArray>(path, &b, "ir_path", "strings")?;
        let ir8 = column::<StringArray>(path, &b, "ir8_path", "strings")?;
        let rgb = column::<StringArray>(path, &b, "rgb_path", "strings")?;
        // Tables written before pairs carried the speed have none: inference then needs --speed.
        let speed = b
            .column_by_name("speed_mps")
            .and_then(|c| c.as_any().downcast_ref::<Float64Array>());
        for i in 0..b.num_rows() {
            out.push(PairEntry {
                run_id: run.value(i).to_string(),
                ir_stamp_ns: stamp.value(i),
                ir_path: ir.value(i).to_string(),
                ir8_path: ir8.value(i).to_string(),
                rgb_path: rgb.value(i).to_string(),
                speed_mps: speed.and_then(|s| (!s.is_null(i)).then(|| s.value(i))),
            });
        }
    }
    Ok(out)
}

/// The IR rows with a patch.
pub fn read_ir_labels(path: &Path) -> Result<Vec<IrLabel>> {
    let mut out = Vec::new();
    for b in batches(path)? {
        let camera = column::<StringArray>(path, &b, "camera", "strings")?;
        let i64s = |n: &str| column::<Int64Array>(path, &b, n, "int64");
        let f64s = |n: &str| column::<Float64Array>(path, &b, n, "float64");
        let (stamp, start, end, image) = (
            i64s("stamp_ns")?,
            i64s("window_start_ns")?,
            i64s("window_end_ns")?,
            i64s("image_stamp_ns")?,
        );
        let (speed, cost, u, v) = (
            f64s("speed_mps")?,
            f64s("cost")?,
            f64s("patch_u")?,
            f64s("patch_v")?,
        );
        for i in 0..b.num_rows() {
            if camera.value(i) != "ir" || image.is_null(i) || u.is_null(i) || v.is_null(i) {
                continue;
            }
            out.push(IrLabel {
                stamp_ns: stamp.value(i),
                window_start_ns: start.value(i),
                window_end_ns: end.value(i),
                speed_mps: speed.value(i),
                cost: cost.value(i),
                image_stamp_ns: image.value(i),
                patch_u: u.value(i),
                patch_v: v.value(i),
            });
        }
    }
    Ok(out)
}
