//! What the CLI tests share: the `irispath` binary, the peer Python, and a tiny synthetic
//! data folder (`pairs/` and `labels.parquet`) made by the commands a user runs.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `irispath` with one worker thread (the tests' bytes do not depend on the machine).
pub fn irispath(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_irispath"))
        .arg("--threads")
        .arg("1")
        .args(args)
        .output()
        .expect("runs")
}

/// Runs `irispath` in `dir` with the machine's threads (for commands whose bytes do not
/// depend on them).
pub fn irispath_in(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_irispath"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("runs")
}

/// Output bytes as text, invalid UTF-8 replaced.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// An empty folder `group/name` under the tests' temporary folder.
pub fn scratch_in(group: &str, name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch");
    d
}

/// Runs `irispath` and fails the test with its stderr unless it succeeds; returns stdout.
pub fn ok(args: &[&std::ffi::OsStr]) -> String {
    let o = irispath(args);
    assert!(
        o.status.success(),
        "irispath {:?}: {}\n{}",
        args,
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The peer Python (IRISPATH_PYTHON, else the venv under target/peers).
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("IRISPATH_PYTHON") {
        return PathBuf::from(p);
    }
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/peers/venv/bin/python");
    assert!(
        p.is_file(),
        "peer Python not found at {}: set IRISPATH_PYTHON",
        p.display()
    );
    p
}

/// Runs a Python snippet with arguments; returns its stdout.
pub fn run_python(code: &str, args: &[&std::ffi::OsStr]) -> String {
    let o = Command::new(python())
        .arg("-c")
        .arg(code)
        .args(args)
        .output()
        .expect("python");
    assert!(
        o.status.success(),
        "python: {}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A synthetic run of `seconds` at an RGB size of 384x288 (IR 120x96) through `synth`,
/// `pairs` and `labels` into `dir` (`dir/pairs/`, `dir/labels.parquet`); returns the manifest.
pub fn data_folder(dir: &Path, seconds: f64, night: bool) -> PathBuf {
    std::fs::create_dir_all(dir).expect("data folder");
    let bag = dir.join("run.bag");
    let secs = seconds.to_string();
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "synth".as_ref(),
        bag.as_os_str(),
        "--format".as_ref(),
        "ros1".as_ref(),
        "--seconds".as_ref(),
        secs.as_ref(),
        "--rgb-size".as_ref(),
        "384x288".as_ref(),
    ];
    if night {
        args.push("--night".as_ref());
    }
    ok(&args);
    let manifest = dir.join("run.run.toml");
    assert!(manifest.is_file(), "synth writes {}", manifest.display());
    let pairs = dir.join("pairs");
    ok(&[
        "pairs".as_ref(),
        manifest.as_os_str(),
        "-o".as_ref(),
        pairs.as_os_str(),
    ]);
    let labels = dir.join("labels.parquet");
    ok(&[
        "labels".as_ref(),
        manifest.as_os_str(),
        "--hop-s".as_ref(),
        "0.25".as_ref(),
        "-o".as_ref(),
        labels.as_os_str(),
    ]);
    manifest
}
