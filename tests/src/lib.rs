//! Helpers of the end-to-end tests: where the peer tools live, running them, and comparing
//! what they decode with what irispath decodes.

pub mod ranking;

use irispath_ingest::codec::{decode, value_json};
use irispath_ingest::{OpenOptions, Recording};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// The recordings written by other tools (read-only, beside the repository).
pub fn corpus() -> PathBuf {
    std::env::var_os("IRISPATH_CORPUS")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("../shared/corpus/real"))
}

/// The Python of the peer virtual environment that `.ci/run` (scripts/peers.sh) creates.
/// Tests that need it fail loudly when it is missing: a skipped judge is no judge.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("IRISPATH_PYTHON") {
        return PathBuf::from(p);
    }
    let p = repo().join("target/peers/venv/bin/python");
    assert!(
        p.is_file(),
        "peer Python not found at {}: run scripts/peers.sh (or set IRISPATH_PYTHON)",
        p.display()
    );
    p
}

/// Runs a peer script from tests/peers with arguments; returns stdout, or stderr when it fails.
pub fn try_peer(script: &str, args: &[&std::ffi::OsStr]) -> Result<String, String> {
    let out = Command::new(python())
        .arg(repo().join("tests/peers").join(script))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {script}: {e}"));
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

/// Runs a peer script that must succeed.
pub fn peer(script: &str, args: &[&std::ffi::OsStr]) -> String {
    try_peer(script, args).unwrap_or_else(|e| panic!("{script} failed: {e}"))
}

/// A synthetic day run of `seconds` at `rgb_size` written as `dir/run.*` in `format`.
pub fn synth_run(
    dir: &Path,
    seconds: f64,
    rgb_size: (u32, u32),
    format: irispath_ingest::writer::OutputFormat,
) -> (
    irispath_synth::Scenario,
    irispath_synth::recording::WrittenRun,
) {
    synth_run_at(dir, seconds, false, rgb_size, format)
}

/// [`synth_run`] by day or at `night`.
pub fn synth_run_at(
    dir: &Path,
    seconds: f64,
    night: bool,
    rgb_size: (u32, u32),
    format: irispath_ingest::writer::OutputFormat,
) -> (
    irispath_synth::Scenario,
    irispath_synth::recording::WrittenRun,
) {
    use irispath_synth::recording::{write_recording, RecordingOptions};
    let scenario =
        irispath_synth::Scenario::new(&irispath_synth::SynthConfig::new(seconds, night, rgb_size))
            .expect("scenario");
    let name = if format.is_folder() {
        "run"
    } else if format == irispath_ingest::writer::OutputFormat::Mcap {
        "run.mcap"
    } else {
        "run.bag"
    };
    let written = write_recording(
        &scenario,
        &dir.join(name),
        &RecordingOptions {
            format,
            rgb_jpeg: false,
        },
        &|_, _| {},
    )
    .expect("synthetic run");
    (scenario, written)
}

/// One decoded message as both sides print it.
#[derive(Clone, Debug)]
pub struct Dumped {
    pub topic: String,
    pub log_time_ns: u64,
    /// The message, or the error text.
    pub msg: Result<Value, String>,
}

fn parse_lines(text: &str) -> Vec<Dumped> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Value = serde_json::from_str(l)
                .unwrap_or_else(|e| panic!("peer printed bad JSON ({e}): {l}"));
            Dumped {
                topic: v["topic"].as_str().unwrap_or_default().to_string(),
                log_time_ns: v["log_time_ns"].as_u64().unwrap_or_default(),
                msg: match v.get("error") {
                    Some(e) => Err(e.as_str().unwrap_or_default().to_string()),
                    None => Ok(v["msg"].clone()),
                },
            }
        })
        .collect()
}

/// What rosbags decodes from `paths`.
pub fn rosbags_dump(paths: &[PathBuf]) -> Vec<Dumped> {
    try_rosbags_dump(paths).unwrap_or_else(|e| panic!("rosbags cannot read {paths:?}: {e}"))
}

/// What rosbags decodes from `paths`, or why it cannot open them.
pub fn try_rosbags_dump(paths: &[PathBuf]) -> Result<Vec<Dumped>, String> {
    let args: Vec<&std::ffi::OsStr> = paths.iter().map(|p| p.as_os_str()).collect();
    try_peer("rosbags_dump.py", &args).map(|t| parse_lines(&t))
}

/// What irispath decodes from `paths`.
pub fn our_dump(paths: &[PathBuf]) -> Vec<Dumped> {
    let rec = Recording::open(paths, &OpenOptions::default())
        .unwrap_or_else(|e| panic!("irispath cannot open {paths:?}: {e}"));
    let mut out = Vec::new();
    for m in rec.messages(None) {
        let m = m.unwrap_or_else(|e| panic!("irispath read error: {e}"));
        let c = m.connection;
        let msg = match &c.schema {
            Err(e) => Err(e.clone()),
            Ok(s) => decode(s, &m.data, c.info.encoding)
                .map_err(|e| e.to_string())
                .and_then(|v| value_json(s, &v).map_err(|e| e.to_string())),
        };
        out.push(Dumped {
            topic: c.info.topic.clone(),
            log_time_ns: m.log_time_ns,
            msg,
        });
    }
    out
}

/// Numbers equal, or (float32 printed by one side at double precision) within 1e-6 relative.
fn same_number(a: &Value, b: &Value) -> bool {
    match (a.as_i64(), b.as_i64(), a.as_u64(), b.as_u64()) {
        (Some(x), Some(y), _, _) => return x == y,
        (_, _, Some(x), Some(y)) => return x == y,
        _ => {}
    }
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y || (x - y).abs() <= 1e-6 * x.abs().max(y.abs()),
        _ => false,
    }
}

/// Compares two decoded values; returns the first difference as `path: ours vs theirs`.
pub fn diff(path: &str, ours: &Value, theirs: &Value) -> Option<String> {
    match (ours, theirs) {
        (Value::Object(a), Value::Object(b)) => {
            if a.len() != b.len() || a.keys().zip(b.keys()).any(|(x, y)| x != y) {
                let ka: Vec<_> = a.keys().collect();
                let kb: Vec<_> = b.keys().collect();
                return Some(format!("{path}: fields {ka:?} vs {kb:?}"));
            }
            a.iter()
                .find_map(|(k, v)| diff(&format!("{path}.{k}"), v, &b[k]))
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                return Some(format!("{path}: {} elements vs {}", a.len(), b.len()));
            }
            a.iter()
                .zip(b)
                .enumerate()
                .find_map(|(i, (x, y))| diff(&format!("{path}[{i}]"), x, y))
        }
        (Value::Number(_), Value::Number(_)) => {
            (!same_number(ours, theirs)).then(|| format!("{path}: {ours} vs {theirs}"))
        }
        // ROS1 `char` arrays and the like: rosbags may print bytes as a list.
        (Value::String(s), Value::Array(items)) | (Value::Array(items), Value::String(s)) => {
            use base64_like::decode_b64;
            match decode_b64(s) {
                Some(bytes)
                    if bytes.len() == items.len()
                        && bytes
                            .iter()
                            .zip(items)
                            .all(|(b, v)| v.as_u64() == Some(u64::from(*b))) =>
                {
                    None
                }
                _ => Some(format!("{path}: {ours} vs {theirs}")),
            }
        }
        _ => (ours != theirs).then(|| format!("{path}: {ours} vs {theirs}")),
    }
}

mod base64_like {
    /// Minimal standard-alphabet base64 decoding for comparisons.
    pub fn decode_b64(s: &str) -> Option<Vec<u8>> {
        let mut out = Vec::with_capacity(s.len() * 3 / 4);
        let mut acc = 0u32;
        let mut bits = 0;
        for c in s.bytes() {
            let v = match c {
                b'A'..=b'Z' => c - b'A',
                b'a'..=b'z' => c - b'a' + 26,
                b'0'..=b'9' => c - b'0' + 52,
                b'+' => 62,
                b'/' => 63,
                b'=' => break,
                _ => return None,
            };
            acc = (acc << 6) | u32::from(v);
            bits += 6;
            if bits >= 8 {
                bits -= 8;
                out.push((acc >> bits) as u8);
            }
        }
        Some(out)
    }
}

/// The outcome of comparing both readers on one recording.
#[derive(Debug, Default)]
pub struct Agreement {
    /// Messages both decoded and found equal.
    pub equal: usize,
    /// Messages rosbags could not decode (not judged).
    pub peer_failed: usize,
    /// Topics rosbags did not deliver at all (not judged).
    pub topics_unread_by_peer: Vec<String>,
    pub problems: Vec<String>,
}

/// Compares per topic, in order: counts, record times and every decoded field.
pub fn compare(ours: &[Dumped], theirs: &[Dumped]) -> Agreement {
    let group = |d: &[Dumped]| {
        let mut m: BTreeMap<String, Vec<Dumped>> = BTreeMap::new();
        for x in d {
            m.entry(x.topic.clone()).or_default().push(x.clone());
        }
        m
    };
    let (a, b) = (group(ours), group(theirs));
    let mut out = Agreement::default();
    for (topic, mine) in &a {
        let Some(peer) = b.get(topic) else {
            out.topics_unread_by_peer.push(topic.clone());
            continue;
        };
        if mine.len() != peer.len() {
            out.problems.push(format!(
                "{topic}: {} messages vs {}",
                mine.len(),
                peer.len()
            ));
            continue;
        }
        for (i, (x, y)) in mine.iter().zip(peer).enumerate() {
            if x.log_time_ns != y.log_time_ns {
                out.problems.push(format!(
                    "{topic}[{i}]: log time {} vs {}",
                    x.log_time_ns, y.log_time_ns
                ));
                break;
            }
            match (&x.msg, &y.msg) {
                (_, Err(_)) => out.peer_failed += 1,
                (Err(e), Ok(_)) => out.problems.push(format!(
                    "{topic}[{i}]: irispath failed ({e}) where rosbags decoded"
                )),
                (Ok(v), Ok(w)) => match diff(topic, v, w) {
                    Some(d) => out.problems.push(format!("[{i}] {d}")),
                    None => out.equal += 1,
                },
            }
        }
    }
    for topic in b.keys() {
        if !a.contains_key(topic) {
            out.problems
                .push(format!("{topic}: rosbags read it, irispath did not"));
        }
    }
    out
}
