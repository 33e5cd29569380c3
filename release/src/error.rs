//! Why a release build stopped: refused (the release as asked cannot be built: its manifest,
//! names BagIt tools mishandle, calibrations that disagree), or failed (a run, a file).

use irispath_converters::Problem;
use std::path::PathBuf;

/// Why a release could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ReleaseError {
    /// The release as asked cannot be built; every problem, each with its key or path.
    #[error("{path}: the release is refused:\n{}", irispath_converters::problem::list(.problems))]
    Refused {
        /// The release manifest.
        path: PathBuf,
        problems: Vec<Problem>,
    },
    /// The parts given to a merge are not the whole of one sharded build; every problem.
    #[error("the parts cannot be merged:\n{}", irispath_converters::problem::list(.problems))]
    Parts { problems: Vec<Problem> },
    /// A run could not be built.
    #[error("run `{run}`: {source}")]
    Run {
        run: String,
        #[source]
        source: Box<irispath_converters::convert::ConvertError>,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The costmaps' model could not be trained, loaded or run.
    #[error("{what}: {source}")]
    Model {
        what: String,
        #[source]
        source: Box<irispath_model::ModelError>,
    },
    /// Data that does not fit together (a nuScenes table that does not parse, two different
    /// records under one token).
    #[error("{path}: {message}")]
    Data { path: PathBuf, message: String },
}

impl ReleaseError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> ReleaseError {
        let path = path.into();
        move |source| ReleaseError::Io { path, source }
    }

    /// Whether the build was refused (exit code 4 in the CLI) rather than failed.
    pub fn is_refused(&self) -> bool {
        matches!(
            self,
            ReleaseError::Refused { .. } | ReleaseError::Parts { .. }
        )
    }
}
