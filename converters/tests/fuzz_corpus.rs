//! Replays the committed run.toml fuzz corpus (`fuzz/corpus/run_toml/`) on stable through the
//! function the libFuzzer target calls, so a manifest that once crashed the parser stays fixed.
//!
//! `write_seeds` (ignored) regenerates its seed files (fuzz/README.md):
//! `cargo test -p irispath-converters --test fuzz_corpus -- --ignored write_seeds`.

use irispath_converters::run::fuzzing;
use std::path::{Path, PathBuf};

#[test]
fn run_toml_fuzz_corpus_replays_without_panic() {
    for f in
        irispath_ingest::fuzzing::corpus_files(fuzzing::TARGET).unwrap_or_else(|e| panic!("{e}"))
    {
        let data = std::fs::read(&f).expect("read");
        if std::panic::catch_unwind(|| fuzzing::run_toml(&data)).is_err() {
            panic!("{} panics", f.display());
        }
    }
}

const SEEDS: &[(&str, &str)] = &[
    (
        "readme",
        r#"[run]
id = "2024-03-14-night-r03"
recordings = ["raw/r03.bag"]          # several: one run (split bags, a separate odometry bag)
[metadata]
start_local = 2024-03-14T19:42:10+05:30   # Indian Standard Time, the +05:30 offset is required
driver_id = "D02"
route_id = "R03"
temperature_c = 24.5
weather = "clear"     # clear | cloudy | rain | fog | dust
lighting = "night"    # day | dusk | night | dawn
"#,
    ),
    (
        "absolute-recording",
        r#"[run]
id = "r00"
recordings = ["/"]
[metadata]
start_local = 2024-03-14T10:12:10+05:30
driver_id = "D00"
route_id = "R00"
temperature_c = 31.0
weather = "cloudy"
lighting = "dusk"
"#,
    ),
    (
        "full",
        r#"[run]
id = "r01"
recordings = ["a.bag", "b.mcap"]
[metadata]
start_local = 2024-03-14T10:12:10+05:30
driver_id = "D00"
route_id = "R01"
temperature_c = 31.0
weather = "dust"
lighting = "day"
[topics]
rgb = "/camera/image_raw"
ir = "/thermal/image_raw"
fastlio2 = "/Odometry"
[camera_info]
rgb = "/camera/camera_info"
[calibration]
source = "kitti"
path = "calib"
[calibration.frames]
rgb = "cam02"
velodyne = "velodyne"
[sync]
reference = "ir"
tolerance_ms = 25
partners = ["rgb", "velodyne"]
stamp = "record"
[odometry]
primary = "mine"
max_extrapolation_ms = 50
max_gap_ms = 500
[odometry.frames]
vehicle = "base_link"
[[odometry.files]]
name = "mine"
path = "poses.txt"
format = "kitti"
times = "times.txt"
start_ns = 1710391330000000000
body = "imu_link"
[ground]
z_m = -1.2
"#,
    ),
    (
        "bad-metadata",
        r#"[run]
id = "x"
recordings = []
colour = "red"
[metadata]
start_local = 2024-03-14T10:12:10Z
weather = "sunny"
temperature_c = "warm"
lighting = "noon"
[topics]
laser = "/scan"
"#,
    ),
    ("not-toml", "[run\nid = = 3\n\"unterminated"),
    ("empty", ""),
];

/// Writes the seed files under fuzz/corpus/run_toml (or `FUZZ_SEEDS_OUT`/run_toml).
#[test]
#[ignore = "writes seed files; run by hand (fuzz/README.md)"]
fn write_seeds() {
    let root = std::env::var_os("FUZZ_SEEDS_OUT")
        .map(|p| PathBuf::from(p).join(fuzzing::TARGET))
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../fuzz/corpus")
                .join(fuzzing::TARGET)
        });
    std::fs::create_dir_all(&root).expect("mkdir");
    for (name, text) in SEEDS {
        std::fs::write(root.join(format!("seed-{name}")), text).expect("write");
    }
}
