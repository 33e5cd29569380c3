//! A run: the manifest, its recordings opened as one stream, the topic of each sensor role and
//! the calibration.

mod calibration;
mod check;
#[doc(hidden)]
pub mod fuzzing;
pub mod manifest;
pub mod metadata;
mod roles;
pub mod schema;

pub use calibration::{
    calibration_source, load_calibration, role_frames, CalibrationError, REFERENCE_SOURCE,
};
pub use check::{check, default_partners};
pub use manifest::RunManifest;
pub use metadata::RunMetadata;
pub use roles::{resolve_roles, RoleTopic};

use crate::problem::Problem;
use irispath_ingest::role::SensorRole;
use irispath_ingest::{IngestError, OpenOptions, Recording};
use std::collections::BTreeMap;
use std::path::Path;

/// Why a run could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{path}: the run manifest has problems:\n{}", crate::problem::list(.problems))]
    Manifest {
        path: String,
        problems: Vec<Problem>,
    },
    #[error(transparent)]
    Ingest(#[from] IngestError),
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    #[error("{0}")]
    Data(String),
}

/// An opened run.
pub struct Run {
    pub manifest: RunManifest,
    pub recording: Recording,
    /// Topic of each role present (overrides first, then guesses from types and names).
    pub roles: BTreeMap<SensorRole, RoleTopic>,
    /// Notes from role resolution (ambiguous guesses and the like).
    pub notes: Vec<String>,
}

impl Run {
    /// Opens the run described by `manifest` (a run.toml).
    pub fn open(manifest: &Path, options: &OpenOptions) -> Result<Run, RunError> {
        let manifest = RunManifest::load(manifest).map_err(|problems| RunError::Manifest {
            path: manifest.display().to_string(),
            problems,
        })?;
        let recording = Recording::open(&manifest.recordings, options)?;
        let (roles, notes) = resolve_roles(&recording, &manifest);
        Ok(Run {
            manifest,
            recording,
            roles,
            notes,
        })
    }

    /// The run id.
    pub fn id(&self) -> &str {
        &self.manifest.id
    }

    /// The topic of a role, or an error naming the role and the topics there are.
    pub fn role(&self, role: SensorRole) -> Result<&RoleTopic, RunError> {
        self.roles.get(&role).ok_or_else(|| {
            RunError::Data(format!(
                "{}: no topic for role {} (give it in [topics] as {} = \"/topic\")",
                self.manifest.path.display(),
                role.name(),
                role.name()
            ))
        })
    }
}
