//! The top-level column names of a Parquet file held in memory, from its footer.

use parquet::file::reader::{FileReader, SerializedFileReader};

/// The column names of the Parquet file `bytes`, or why it cannot be read.
pub fn parquet_columns(bytes: &[u8]) -> Result<Vec<String>, String> {
    let reader = SerializedFileReader::new(bytes::Bytes::copy_from_slice(bytes))
        .map_err(|e| e.to_string())?;
    let schema = reader.metadata().file_metadata().schema_descr();
    Ok(schema
        .root_schema()
        .get_fields()
        .iter()
        .map(|f| f.name().to_string())
        .collect())
}
