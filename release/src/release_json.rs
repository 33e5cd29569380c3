//! `release.json` (a tag file): the tool and its version, the options and their hash, per
//! input recording its size and SHA-256, and per run what each stage wrote.

use crate::archive::ZSTD_LEVEL;
use crate::error::ReleaseError;
use crate::hash::sha256_hex;
use crate::manifest::{Compression, ReleaseManifest};
use crate::payload::Part;
use crate::stage::{stage_options, StagedRun};
use serde_json::{json, Value};

/// Every option that shapes the bytes of a release: the checked release.toml, the stages'
/// options and the archive settings.
pub fn options(m: &ReleaseManifest) -> Value {
    json!({
        "release_toml": m.document,
        "stages": stage_options(),
        "archive": archive(m),
    })
}

fn archive(m: &ReleaseManifest) -> Value {
    json!({
        "format": "pax",
        "split": m.split.name(),
        "compression": m.compression.name(),
        "zstd_level": (m.compression == Compression::Zstd).then_some(ZSTD_LEVEL),
        "zstd_threads": (m.compression == Compression::Zstd).then_some(1),
        "mtime": format!("{}T00:00:00Z", m.date_published),
        "entry_order": "bytes of the entry names",
    })
}

/// SHA-256 of the options' JSON (keys sorted, compact).
pub fn options_sha256(m: &ReleaseManifest) -> String {
    sha256_hex(options(m).to_string().as_bytes())
}

/// The release.json of one part.
pub fn release_json(
    m: &ReleaseManifest,
    part: &Part,
    runs: &[&StagedRun],
    options_sha256: &str,
) -> Result<Vec<u8>, ReleaseError> {
    let runs: Vec<Value> = runs
        .iter()
        .map(|s| {
            json!({
                "id": s.id,
                "release_index": s.run.index,
                "kitti_drive": s.run.drive(),
                "kitti_sequence": s.run.sequence(),
                "manifest": s.manifest_name,
                "recordings": s.recordings,
                "counts": s.counts,
            })
        })
        .collect();
    let doc = json!({
        "name": m.name,
        "version": m.version,
        "date_published": m.date_published.to_string(),
        "tool": {"name": "irispath", "version": env!("CARGO_PKG_VERSION")},
        "options_sha256": options_sha256,
        "options": options(m),
        "part": {"name": part.name, "label": part.label, "index": part.index, "count": part.count},
        "layouts": part.layouts.iter().map(|l| l.name()).collect::<Vec<_>>(),
        "runs": runs,
    });
    let mut bytes = serde_json::to_vec_pretty(&doc).map_err(|e| ReleaseError::Data {
        path: "release.json".into(),
        message: e.to_string(),
    })?;
    bytes.push(b'\n');
    Ok(bytes)
}
