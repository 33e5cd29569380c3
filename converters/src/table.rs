//! Parquet tables with the arrow and parquet crates: fixed writer settings (zstd level 3, one
//! row group per 64 Ki rows, a fixed `created_by`) so the same rows give the same bytes, run
//! metadata on the Arrow schema (so pyarrow's `Table.schema.metadata`, pandas and polars see
//! it; it lands in `ARROW:schema`) and in the file's key-value metadata, written atomically.

use crate::output::write_atomic;
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// Rows per row group.
pub const ROW_GROUP_ROWS: usize = 64 * 1024;
/// zstd level of the column chunks.
pub const ZSTD_LEVEL: i32 = 3;

/// Why a table could not be written.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("{0}")]
    Arrow(String),
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
}

/// Writes `columns` (named by `fields`) to `path` with `metadata` on the Arrow schema and as
/// the footer's key-value metadata, both sorted by key (a key given twice keeps its last value).
pub fn write_parquet(
    path: &Path,
    fields: Vec<Field>,
    columns: Vec<ArrayRef>,
    metadata: &[(String, String)],
) -> Result<(), TableError> {
    let arrow = |e: &dyn std::fmt::Display| TableError::Arrow(format!("{}: {e}", path.display()));
    let metadata: BTreeMap<String, String> = metadata.iter().cloned().collect();
    let schema = Arc::new(Schema::new_with_metadata(fields, metadata.clone()));
    let batch = RecordBatch::try_new(schema.clone(), columns).map_err(|e| arrow(&e))?;
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(
            ZstdLevel::try_new(ZSTD_LEVEL).map_err(|e| arrow(&e))?,
        ))
        .set_created_by(format!("irispath {}", env!("CARGO_PKG_VERSION")))
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
        .set_key_value_metadata(Some(
            metadata
                .into_iter()
                .map(|(k, v)| KeyValue::new(k, v))
                .collect(),
        ))
        .build();
    let mut bytes = Vec::new();
    {
        let mut w = ArrowWriter::try_new(&mut bytes, schema, Some(props)).map_err(|e| arrow(&e))?;
        w.write(&batch).map_err(|e| arrow(&e))?;
        w.close().map_err(|e| arrow(&e))?;
    }
    write_atomic(path, &bytes)?;
    Ok(())
}

/// The run metadata as key-value pairs (`run_id`, then every metadata field, strings as they
/// are, numbers as JSON).
pub fn run_metadata_pairs(run_id: &str, metadata: &serde_json::Value) -> Vec<(String, String)> {
    let mut out = vec![("run_id".to_string(), run_id.to_string())];
    if let Some(obj) = metadata.as_object() {
        for (k, v) in obj {
            out.push((
                k.clone(),
                v.as_str()
                    .map(str::to_string)
                    .unwrap_or_else(|| v.to_string()),
            ));
        }
    }
    out
}
