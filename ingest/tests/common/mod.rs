//! Helpers shared by the ingest tests.

use irispath_ingest::msgdef::{Dialect, Registry, Schema, TypeName};

/// The bundled definition of `name`, compiled for dialect `d`.
pub fn schema(name: &str, d: Dialect) -> Schema {
    Schema::compile(
        &TypeName::parse(name).expect("name"),
        &[],
        &Registry::bundled(),
        d,
    )
    .expect("compiles")
}
