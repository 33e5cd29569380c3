//! `run check`: a good synthetic run passes; bad manifests and metadata give every problem at
//! once, each with its key and what was expected.

mod common;

use common::{base_manifest, fixture, manifest};
use irispath_converters::run::check;
use irispath_converters::{Run, RunError};
use irispath_ingest::role::SensorRole;
use irispath_ingest::OpenOptions;

fn problems_of(text: &str, name: &str) -> Vec<String> {
    match Run::open(&manifest(name, text), &OpenOptions::default()) {
        Err(RunError::Manifest { problems, .. }) => {
            problems.iter().map(|p| p.to_string()).collect()
        }
        Err(e) => panic!("unexpected error: {e}"),
        Ok(run) => check(&run).iter().map(|p| p.to_string()).collect(),
    }
}

#[test]
fn the_synthetic_run_is_complete() {
    let run = Run::open(&fixture().written.manifest, &OpenOptions::default()).expect("opens");
    assert_eq!(check(&run), vec![], "no problems");
    assert_eq!(run.roles[&SensorRole::Ir].topic, "/thermal/image_raw");
    assert_eq!(run.roles[&SensorRole::Fastlio2].topic, "/Odometry");
    assert_eq!(
        run.manifest.metadata.start_unix_ns(),
        1_710_391_330_000_000_000
    );
    assert_eq!(run.manifest.metadata.lighting.name(), "day");
}

#[test]
fn metadata_problems_are_all_reported() {
    let text = base_manifest()
        .replace(
            "start_local = 2024-03-14T10:12:10+05:30",
            "start_local = 2024-03-14T10:12:10Z",
        )
        .replace("weather = \"clear\"", "weather = \"sunny\"")
        .replace("temperature_c = 31.0", "temperature_c = \"warm\"")
        .replace("driver_id = \"D00\"\n", "");
    let p = problems_of(&text, "bad-metadata.toml");
    let joined = p.join("\n");
    assert!(
        p.iter().any(|x| x.starts_with("metadata.start_local:")),
        "{joined}"
    );
    assert!(
        p.iter()
            .any(|x| x.starts_with("metadata.weather:") && x.contains("\"sunny\"")),
        "{joined}"
    );
    assert!(
        p.iter()
            .any(|x| x.starts_with("metadata.temperature_c:") && x.contains("number")),
        "{joined}"
    );
    assert!(
        p.iter()
            .any(|x| x.starts_with("metadata:") && x.contains("driver_id")),
        "{joined}"
    );
    assert_eq!(p.len(), 4, "{joined}");
}

/// The `run_toml` fuzz crash (`fuzz/corpus/run_toml/crash-start-beyond-2262`): a start in 4048
/// overflowed the nanoseconds since 1970 (a multiply overflow panic); it is a problem now.
#[test]
fn crash_start_beyond_2262_is_a_metadata_problem() {
    let text = base_manifest().replace(
        "start_local = 2024-03-14T10:12:10+05:30",
        "start_local = 4048-03-14T10:12:10+05:30",
    );
    let p = problems_of(&text, "start-4048.toml");
    assert!(
        p.iter().any(|x| x
            == "metadata.start_local: a time from 1677-09-21 to 2262-04-11 (nanoseconds since 1970 in 64 bits), found 4048-03-14T10:12:10+05:30"),
        "{p:?}"
    );
}

#[test]
fn manifest_problems_are_all_reported() {
    let text = base_manifest().replace("[run]\n", "[run]\ncolour = \"red\"\n").replace("recordings = [\"run.bag\"]", "recordings = [\"missing.bag\"]")
        + "\n[topics]\nsonar = \"/sonar\"\n\n[sync]\ntolerance_ms = -5\n\n[calibration]\nsource = \"yaml\"\n";
    let p = problems_of(&text, "bad-manifest.toml");
    let joined = p.join("\n");
    assert!(
        p.iter()
            .any(|x| x.starts_with("run:") && x.contains("colour")),
        "{joined}"
    );
    assert!(
        p.iter()
            .any(|x| x.starts_with("topics") && x.contains("sonar")),
        "{joined}"
    );
    assert!(
        p.iter().any(|x| x.starts_with("sync.tolerance_ms:")),
        "{joined}"
    );
    assert!(
        p.iter()
            .any(|x| x.starts_with("calibration:") && x.contains("path")),
        "{joined}"
    );
    // Files are checked once the document itself is valid.
    let p = problems_of(
        &base_manifest().replace(
            "recordings = [\"run.bag\"]",
            "recordings = [\"missing.bag\"]",
        ),
        "missing.toml",
    );
    assert!(
        p.iter()
            .any(|x| x.starts_with("run.recordings[0]:") && x.contains("missing.bag")),
        "{p:?}"
    );
    let p = problems_of("[run\nid = 3", "syntax.toml");
    assert!(
        p[0].starts_with("line 1:") && p[0].contains("valid TOML"),
        "{p:?}"
    );
}

#[test]
fn roles_without_data_and_absent_topics() {
    let text =
        base_manifest() + "\n[topics]\nir = \"/flir/image\"\n\n[odometry]\nprimary = \"vicon\"\n";
    let p = problems_of(&text, "absent.toml");
    assert!(
        p.iter()
            .any(|x| x.starts_with("odometry.primary:") && x.contains("vicon")),
        "{p:?}"
    );
    let text = base_manifest() + "\n[topics]\nir = \"/flir/image\"\n";
    let p = problems_of(&text, "absent2.toml");
    let joined = p.join("\n");
    assert!(
        p.iter()
            .any(|x| x.starts_with("topics.ir:") && x.contains("/flir/image")),
        "{joined}"
    );
    assert!(
        p.iter()
            .any(|x| x.starts_with("role ir:") && x.contains("sync.reference")),
        "{joined}"
    );
}
