//! Streaming a `<table>.json` list one record at a time: memory is bounded by the largest record,
//! not by the table.

use std::fmt;

use serde::de::{Deserializer as _, SeqAccess, Visitor};
use serde_json::Value;

use crate::error::ReadError;
use crate::tree::Tree;

/// Why a table could not be read through.
#[derive(Debug, thiserror::Error)]
pub(crate) enum TableError {
    /// The file could not be opened.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// Not a JSON list (or broken part-way; the records before the break were visited).
    #[error("{0}")]
    Json(#[from] serde_json::Error),
}

/// Calls `visit(index, record)` for each element of the JSON list in the file `rel` of `tree`;
/// returns the element count.
pub(crate) fn for_each_record(
    tree: &Tree,
    rel: &str,
    mut visit: impl FnMut(usize, Value),
) -> Result<usize, TableError> {
    let reader = tree.reader(rel)?;
    let mut deserializer = serde_json::Deserializer::from_reader(reader);
    let count = (&mut deserializer).deserialize_seq(ListVisitor { visit: &mut visit })?;
    deserializer.end()?;
    Ok(count)
}

struct ListVisitor<'v, F> {
    visit: &'v mut F,
}

impl<'de, F: FnMut(usize, Value)> Visitor<'de> for ListVisitor<'_, F> {
    type Value = usize;

    fn expecting(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        formatter.write_str("a JSON list of records")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<usize, A::Error> {
        let mut count = 0;
        while let Some(record) = seq.next_element::<Value>()? {
            (self.visit)(count, record);
            count += 1;
        }
        Ok(count)
    }
}
