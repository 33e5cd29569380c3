//! Entry point of the `run_toml` fuzz target (`fuzz/`, libFuzzer) and of the stable test that
//! replays its corpus (`tests/fuzz_corpus.rs`): arbitrary bytes parsed as a run manifest the
//! way `irispath run check` loads one. Any panic or hang is a bug; errors are ignored.
//!
//! Not part of the API.

use super::manifest::RunManifest;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The corpus folder name of the target.
pub const TARGET: &str = "run_toml";

/// Where the fuzzed manifest pretends to live (a folder of this process that holds nothing, so
/// relative recording paths resolve to nothing).
fn manifest_path() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        std::env::temp_dir()
            .join(format!("irispath-fuzz-run-{}", std::process::id()))
            .join("run.toml")
    })
}

/// Parses `data` (lossily as UTF-8) as a run.toml, with every check it goes through.
pub fn run_toml(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    match RunManifest::parse(&text, manifest_path()) {
        Ok(m) => {
            let _ = m.odometry.bounds_ns();
            let _ = m.metadata.start_unix_ns();
            let _ = m.metadata.to_json();
            let _ = m.base();
        }
        Err(problems) => {
            let _ = crate::problem::list(&problems);
        }
    }
}
