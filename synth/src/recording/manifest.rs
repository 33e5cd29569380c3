//! The run manifest (`run.toml`) of a synthetic run, so the run stages can work on it directly.

use super::RecordingError;
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};

/// Ambient temperatures of the synthetic day and night sessions, Celsius.
const DAY_TEMPERATURE_C: f64 = 31.0;
const NIGHT_TEMPERATURE_C: f64 = 24.5;

/// The manifest path of a recording: `run.bag` -> `run.run.toml`, folder `run` -> `run.run.toml`.
pub fn manifest_path(recording: &Path) -> PathBuf {
    super::sidecar(recording, "run.toml")
}

/// The manifest text for `recording` (named relative to the manifest's folder).
pub fn manifest_text(scenario: &Scenario, recording_name: &str, run_id: &str) -> String {
    let night = scenario.config().night;
    format!(
        "# A synthetic Copernicus run written by `irispath synth` (seed {seed}); its ground truth is\n\
         # in the .truth.json beside it. Topics, frames and calibration come from the recording.\n\
         [run]\n\
         id = \"{run_id}\"\n\
         recordings = [\"{recording_name}\"]\n\
         \n\
         [metadata]\n\
         start_local = {start}\n\
         driver_id = \"D00\"\n\
         route_id = \"SYNTH\"\n\
         temperature_c = {temp:.1}\n\
         weather = \"clear\"\n\
         lighting = \"{lighting}\"\n\
         notes = \"synthetic run, {seconds} s\"\n\
         \n\
         [ground]\n\
         z_m = {ground:.3}\n",
        seed = scenario.config().seed,
        start = crate::time::start_iso_ist(night),
        temp = if night { NIGHT_TEMPERATURE_C } else { DAY_TEMPERATURE_C },
        lighting = if night { "night" } else { "day" },
        seconds = scenario.config().seconds,
        ground = -crate::rig::BASE_HEIGHT_M,
    )
}

/// Writes the manifest beside `recording`; returns its path.
pub fn write_run_manifest(
    scenario: &Scenario,
    recording: &Path,
    run_id: &str,
) -> Result<PathBuf, RecordingError> {
    let path = manifest_path(recording);
    let name = recording
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("run");
    std::fs::write(&path, manifest_text(scenario, name, run_id)).map_err(|e| {
        RecordingError::Io {
            path: path.clone(),
            source: e,
        }
    })?;
    Ok(path)
}
