//! `costmaps.parquet`: one row per costmap, the files it wrote and what made them.

use crate::error::{ModelError, Result};
use arrow_array::{ArrayRef, Float64Array, Int32Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// The table's name in the output folder.
pub const TABLE_FILE: &str = "costmaps.parquet";

/// Column names, in order.
pub const COSTMAP_COLUMNS: [&str; 20] = [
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

/// One costmap.
#[derive(Clone, Debug, PartialEq)]
pub struct CostmapRow {
    pub run_id: String,
    pub ir_stamp_ns: i64,
    /// Paths relative to the output folder.
    pub npy_path: String,
    pub png_path: String,
    pub overlay_path: String,
    pub bev_path: String,
    pub rows: usize,
    pub cols: usize,
    pub patch_px: usize,
    pub stride: usize,
    pub speed_mps: f64,
    pub png_scale: f64,
    pub bev_cell_m: f64,
    pub bev_x_min_m: f64,
    pub bev_y_min_m: f64,
    pub model_sha256: String,
    pub variant: String,
    /// Over the finite cells; NaN when none is.
    pub min: f64,
    pub max: f64,
    pub mean: f64,
}

/// Writes the rows with `metadata` as the file's key-value metadata.
pub fn write(path: &Path, rows: &[CostmapRow], metadata: &BTreeMap<String, String>) -> Result<()> {
    let fail = |e: &dyn std::fmt::Display| ModelError::Format {
        path: path.to_path_buf(),
        what: format!("a Parquet table could not be written: {e}"),
    };
    let strings = |f: &dyn Fn(&CostmapRow) -> &str| -> ArrayRef {
        Arc::new(StringArray::from(rows.iter().map(f).collect::<Vec<_>>()))
    };
    let f64s = |f: &dyn Fn(&CostmapRow) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from(rows.iter().map(f).collect::<Vec<_>>()))
    };
    let i32s = |f: &dyn Fn(&CostmapRow) -> usize| -> ArrayRef {
        Arc::new(Int32Array::from(
            rows.iter().map(|r| f(r) as i32).collect::<Vec<_>>(),
        ))
    };
    let columns: Vec<ArrayRef> = vec![
        strings(&|r| &r.run_id),
        Arc::new(Int64Array::from(
            rows.iter().map(|r| r.ir_stamp_ns).collect::<Vec<_>>(),
        )),
        strings(&|r| &r.npy_path),
        strings(&|r| &r.png_path),
        strings(&|r| &r.overlay_path),
        strings(&|r| &r.bev_path),
        i32s(&|r| r.rows),
        i32s(&|r| r.cols),
        i32s(&|r| r.patch_px),
        i32s(&|r| r.stride),
        f64s(&|r| r.speed_mps),
        f64s(&|r| r.png_scale),
        f64s(&|r| r.bev_cell_m),
        f64s(&|r| r.bev_x_min_m),
        f64s(&|r| r.bev_y_min_m),
        strings(&|r| &r.model_sha256),
        strings(&|r| &r.variant),
        f64s(&|r| r.min),
        f64s(&|r| r.max),
        f64s(&|r| r.mean),
    ];
    let fields: Vec<Field> = COSTMAP_COLUMNS
        .iter()
        .zip(&columns)
        .map(|(n, c)| Field::new(*n, c.data_type().clone(), false))
        .collect();
    let schema = Arc::new(Schema::new_with_metadata(
        fields,
        metadata
            .clone()
            .into_iter()
            .collect::<std::collections::HashMap<String, String>>(),
    ));
    let batch = RecordBatch::try_new(schema.clone(), columns).map_err(|e| fail(&e))?;
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(
            ZstdLevel::try_new(3).map_err(|e| fail(&e))?,
        ))
        .set_created_by(format!("irispath {}", env!("CARGO_PKG_VERSION")))
        .set_key_value_metadata(Some(
            metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                .collect(),
        ))
        .build();
    let mut bytes = Vec::new();
    {
        let mut w = ArrowWriter::try_new(&mut bytes, schema, Some(props)).map_err(|e| fail(&e))?;
        w.write(&batch).map_err(|e| fail(&e))?;
        w.close().map_err(|e| fail(&e))?;
    }
    crate::checkpoint::write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table's columns are the ones schemas/costmaps.schema.json describes (a release's
    /// Croissant card and `validate release` read that file), in its order.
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
        assert_eq!(required, COSTMAP_COLUMNS);
        let props = schema["properties"].as_object().expect("properties");
        assert_eq!(props.len(), COSTMAP_COLUMNS.len());
    }
}
