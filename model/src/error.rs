//! The errors of the model crate.

use std::path::PathBuf;

/// What can go wrong building, training, saving or loading a model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// A tensor operation failed (a shape mismatch is a bug or a bad weights file).
    #[error("tensor operation: {0}")]
    Tensor(#[from] candle_core::Error),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A weights file lacks a tensor or holds one of the wrong shape.
    #[error("{path}: tensor `{name}`: expected {expected}, found {found}")]
    Weights {
        path: PathBuf,
        name: String,
        expected: String,
        found: String,
    },
    /// A file is not what it should be.
    #[error("{path}: {what}")]
    Format { path: PathBuf, what: String },
    /// Options that cannot work together.
    #[error("{0}")]
    Options(String),
}

impl ModelError {
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> ModelError {
        ModelError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// The crate's result.
pub type Result<T> = std::result::Result<T, ModelError>;
