//! Writing dataset files atomically: every file goes to `<name>.partial` and is renamed when
//! complete, so a killed conversion never leaves a file that looks whole; a rerun removes the
//! leftovers and, outputs being deterministic, ends with the same bytes.

use std::path::{Path, PathBuf};

/// Suffix of files being written.
pub const PARTIAL_SUFFIX: &str = ".partial";

/// A file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {source}")]
pub struct OutputError {
    pub path: PathBuf,
    #[source]
    pub source: std::io::Error,
}

/// Writes `bytes` to `path` through a temporary name; creates parent folders.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let err = |source| OutputError {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    let tmp = partial_path(path);
    // A write that fails (a full disk) removes its temporary: nothing is left behind.
    let written = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written.map_err(err)
}

/// The temporary name `path` is written under.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(PARTIAL_SUFFIX);
    PathBuf::from(tmp)
}

/// Removes the temporary of `path` a killed run left; whether there was one.
pub fn remove_partial_of(path: &Path) -> Result<bool, OutputError> {
    let tmp = partial_path(path);
    if tmp.symlink_metadata().is_err() {
        return Ok(false);
    }
    std::fs::remove_file(&tmp)
        .map(|()| true)
        .map_err(|source| OutputError { path: tmp, source })
}

/// Removes `*.partial` files a killed run left under `dir`.
pub fn remove_partials(dir: &Path) -> Result<usize, OutputError> {
    let mut removed = 0;
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(0);
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            removed += remove_partials(&p)?;
        } else if p.to_string_lossy().ends_with(PARTIAL_SUFFIX) {
            std::fs::remove_file(&p).map_err(|source| OutputError {
                path: p.clone(),
                source,
            })?;
            removed += 1;
        }
    }
    Ok(removed)
}
