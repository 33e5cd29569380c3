//! A small synthetic run for the tests (written once per test binary).

#![allow(dead_code)]

use irispath_ingest::writer::OutputFormat;
use irispath_synth::recording::{write_recording, RecordingOptions, WrittenRun};
use irispath_synth::{Scenario, SynthConfig};
use irispath_testdirs::SharedDir;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Seconds of the shared synthetic run.
pub const SECONDS: f64 = 3.0;

pub struct Fixture {
    pub dir: SharedDir,
    pub scenario: Scenario,
    pub written: WrittenRun,
}

pub fn config() -> SynthConfig {
    SynthConfig::new(SECONDS, false, (128, 96))
}

/// The shared run (ROS1, uncompressed).
pub fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = SharedDir::new().expect("tmp");
        let scenario = Scenario::new(&config()).expect("scenario");
        let written = write_recording(
            &scenario,
            &dir.path().join("run.bag"),
            &RecordingOptions {
                format: OutputFormat::Ros1,
                rgb_jpeg: false,
            },
            &|_, _| {},
        )
        .expect("written");
        Fixture {
            dir,
            scenario,
            written,
        }
    })
}

/// Writes a manifest `name` beside the shared run with the given text (recordings relative).
pub fn manifest(name: &str, text: &str) -> PathBuf {
    let f = fixture();
    let p = f.dir.path().join(name);
    std::fs::write(&p, text).expect("write manifest");
    p
}

/// The shared run's own manifest text.
pub fn base_manifest() -> String {
    std::fs::read_to_string(&fixture().written.manifest).expect("manifest")
}

pub fn dir() -> &'static Path {
    fixture().dir.path()
}
