//! `release build`: two synthetic runs built into one BagIt bag with a Croissant card and
//! deterministic pax archives, judged by bagit-python (folder and tar extracted by Python's
//! tarfile with filter="data"), bdbag, mlcroissant (validate and load), DuckDB (Hive-partitioned
//! Parquet), nuscenes-devkit (the merged dataroot) and pykitti (each drive and sequence); byte
//! identical with 1 and 2 threads; split by run (zstd) and by layout; refused builds name the
//! problem; shards built apart and merged give the one-machine bytes, and merges of parts that
//! are not one whole sharded build are refused naming the problem.

use irispath_e2e::{peer, python, synth_run, synth_run_at};
use irispath_ingest::writer::OutputFormat;
use irispath_release::{
    build, build_shard, merge, BuildOptions, BuildSummary, Quiet, ReleaseError,
};
use irispath_testdirs::SharedDir;
use serde_json::Value;
use std::collections::BTreeMap;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// Image size and length of the synthetic runs: small, so the whole file stays fast.
const RGB_SIZE: (u32, u32) = (384, 288);
const SECONDS: f64 = 3.0;
const BAG: &str = "irispath-test-1.0.0";

struct Runs {
    dir: SharedDir,
    /// run.toml of the day run (the night run is found by the release's glob).
    day: PathBuf,
}

fn runs() -> &'static Runs {
    static R: OnceLock<Runs> = OnceLock::new();
    R.get_or_init(|| {
        let dir = SharedDir::new().expect("tmp");
        let mut manifests = Vec::new();
        for (name, night) in [("day", false), ("night", true)] {
            let d = dir.path().join("runs").join(name);
            manifests.push(synth_bag(&d, SECONDS, night, RGB_SIZE));
        }
        Runs {
            day: manifests[0].clone(),
            dir,
        }
    })
}

/// A synthetic ROS1 run `dir/run.bag` (raw RGB); its run.toml.
fn synth_bag(dir: &Path, seconds: f64, night: bool, rgb_size: (u32, u32)) -> PathBuf {
    std::fs::create_dir_all(dir).expect("mkdir");
    synth_run_at(dir, seconds, night, rgb_size, OutputFormat::Ros1)
        .1
        .manifest
}

/// Writes a release.toml in the runs' folder; `extra` is appended.
fn release_toml(name: &str, runs_list: &str, extra: &str) -> PathBuf {
    let r = runs();
    let path = r.dir.path().join(name);
    let text = format!(
        "runs = {runs_list}\n\n[release]\nname = \"irispath-test\"\nversion = \"1.0.0\"\ndescription = \"Two synthetic Copernicus drives, day and night\"\nlicense = \"CC-BY-4.0\"\nurl = \"https://example.org/irispath\"\ncreators = [{{ name = \"A. Maintainer\", affiliation = \"Some Lab\" }}]\ndate_published = 2026-12-16\ncitation = \"irispath test release\"\n{extra}"
    );
    std::fs::write(&path, text).expect("release.toml");
    path
}

fn build_with(manifest: &Path, out: &Path, threads: usize) -> Result<BuildSummary, ReleaseError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    pool.install(|| build(&BuildOptions::new(manifest, out), &Quiet))
}

/// The unsplit, uncompressed release built with one thread (and, for determinism, with two).
struct Built {
    dist: PathBuf,
    summary: BuildSummary,
}

const BOTH_RUNS: &str = r#"["runs/day/run.run.toml", "runs/night/*.toml"]"#;

/// Every layout, the costmaps of a tiny model trained on the release's own runs among them.
const COSTMAPS: &str = "[layouts]\ninclude = [\"kitti-raw\", \"kitti-odometry\", \"nuscenes\", \"pairs\", \"labels\", \"costmaps\"]\n\n[costmaps]\nstride = 16\nepochs = 2\nbatch = 4\npatch_px = 32\nencoder_width = 8\nfourier_m = 4\npatience = 2\nval_block_s = 0.5\nseed = 3\n";

fn built(threads: usize) -> &'static Built {
    static ONE: OnceLock<Built> = OnceLock::new();
    static TWO: OnceLock<Built> = OnceLock::new();
    let cell = if threads == 1 { &ONE } else { &TWO };
    cell.get_or_init(|| {
        let manifest = release_toml("release.toml", BOTH_RUNS, COSTMAPS);
        let dist = runs().dir.path().join(format!("dist-{threads}"));
        if threads == 2 {
            // What a killed build leaves: a staging folder with a partial file. A rerun starts
            // from a clean one and leaves none behind.
            let stale = dist.join(format!(".{BAG}.building/run-0000/convert/kitti-raw"));
            std::fs::create_dir_all(&stale).expect("stale staging");
            std::fs::write(stale.join("x.png.partial"), b"half").expect("partial");
        }
        let summary = build_with(&manifest, &dist, threads).expect("release build");
        Built { dist, summary }
    })
}

fn os(p: &Path) -> &OsStr {
    p.as_os_str()
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("peer printed bad JSON ({e}): {text}"))
}

/// Every file under `dir` with its bytes, by relative path.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(d: &Path, base: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).expect("read_dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                walk(&p, base, out);
            } else {
                let rel = p
                    .strip_prefix(base)
                    .expect("prefix")
                    .to_string_lossy()
                    .into_owned();
                out.insert(rel, std::fs::read(&p).expect("read"));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// `sha256sum -c SHA256SUMS` passes in `dist`.
fn assert_sha256sums(dist: &Path) {
    let check = Command::new("sha256sum")
        .arg("-c")
        .arg("SHA256SUMS")
        .current_dir(dist)
        .output()
        .expect("sha256sum");
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stdout)
    );
}

fn venv_tool(name: &str) -> PathBuf {
    python().parent().expect("venv bin").join(name)
}

#[test]
fn the_bag_is_valid_for_bagit_python_and_lists_every_file() {
    let b = built(1);
    let bag = b.dist.join(BAG);
    let out = json(&peer("release_check.py", &["bagit".as_ref(), os(&bag)]));
    assert_eq!(out["valid"], true, "{out}");
    assert_eq!(out["algorithms"], serde_json::json!(["sha256", "sha512"]));
    let info = &out["info"];
    assert_eq!(info["Bagging-Date"], "2026-12-16");
    assert_eq!(info["External-Identifier"], BAG);
    assert_eq!(info["Source-Organization"], "Some Lab");
    assert!(info["Bag-Software-Agent"]
        .as_str()
        .unwrap_or("")
        .starts_with("irispath "));
    assert!(
        info.get("Bag-Count").is_none(),
        "an unsplit release is no group"
    );
    // Every payload file is in both manifests, sorted by bytes, LF only.
    let files = tree(&bag.join("data"));
    for m in ["manifest-sha256.txt", "manifest-sha512.txt"] {
        let text = std::fs::read_to_string(bag.join(m)).expect("manifest");
        assert!(!text.contains('\r'));
        let names: Vec<&str> = text
            .lines()
            .map(|l| l.split_once("  ").expect("line").1)
            .collect();
        let mut sorted = names.clone();
        sorted.sort();
        assert_eq!(names, sorted, "{m} sorted by bytes");
        assert_eq!(names.len(), files.len(), "{m} lists every payload file");
    }
    let tags = std::fs::read_to_string(bag.join("tagmanifest-sha256.txt")).expect("tagmanifest");
    for t in [
        "bag-info.txt",
        "bagit.txt",
        "croissant.json",
        "manifest-sha256.txt",
        "manifest-sha512.txt",
        "release.json",
    ] {
        assert!(
            tags.lines().any(|l| l.ends_with(&format!("  {t}"))),
            "{t} in the tagmanifest"
        );
    }
    // The layouts are merged: one nuScenes dataroot, a drive and a sequence per run, partitions.
    for p in [
        "nuscenes/v1.0-trainval/scene.json",
        "kitti-raw/2024_03_14/calib_cam_to_cam.txt",
        "kitti-raw/2024_03_14/2024_03_14_drive_0001_sync/image_00/timestamps.txt",
        "kitti-raw/2024_03_14/2024_03_14_drive_0002_sync/image_00/timestamps.txt",
        "kitti-odometry/sequences/00/times.txt",
        "kitti-odometry/sequences/01/times.txt",
        "labels/run_id=synth-day/part-0.parquet",
        "labels/run_id=synth-night/part-0.parquet",
        "pairs/run_id=synth-day/part-0.parquet",
        "pairs/run_id=synth-night/part-0.parquet",
        "runs/synth-day/run.json",
        "runs/synth-night/run.json",
    ] {
        assert!(files.contains_key(p), "data/{p} missing");
    }
    let release: Value =
        serde_json::from_slice(&std::fs::read(bag.join("release.json")).expect("release.json"))
            .expect("json");
    assert_eq!(release["runs"][0]["id"], "synth-day");
    assert_eq!(release["runs"][1]["kitti_drive"], 2);
    let rec = &release["runs"][0]["recordings"][0];
    assert_eq!(rec["path"], "runs/day/run.bag");
    assert_eq!(
        rec["bytes"].as_u64(),
        std::fs::metadata(runs().day.with_file_name("run.bag"))
            .map(|m| m.len())
            .ok()
    );
    assert_eq!(release["options_sha256"].as_str().map(str::len), Some(64));
    assert!(release["runs"][1]["counts"]["labels"]["rows"].as_u64() > Some(0));
}

#[test]
fn the_tar_extracted_with_the_data_filter_is_a_valid_bag_with_fixed_metadata() {
    let b = built(1);
    let tar = b.dist.join(format!("{BAG}.tar"));
    let dest = tempfile::tempdir().expect("tmp");
    let out = json(&peer(
        "release_check.py",
        &["extract".as_ref(), os(&tar), os(dest.path())],
    ));
    assert_eq!(
        out["extracted"],
        serde_json::json!([BAG]),
        "one top folder named like the bag"
    );
    let v = json(&peer(
        "release_check.py",
        &["bagit".as_ref(), os(&dest.path().join(BAG))],
    ));
    assert_eq!(v["valid"], true, "{v}");
    let info = json(&peer("release_check.py", &["tarinfo".as_ref(), os(&tar)]));
    let members = info["members"].as_array().expect("members");
    let names: Vec<&str> = members
        .iter()
        .map(|m| m["name"].as_str().unwrap_or(""))
        .collect();
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(names, sorted, "entries sorted by name bytes");
    for m in members {
        assert_eq!(m["mtime"], 1_797_379_200, "{m}");
        assert_eq!((m["uid"].as_u64(), m["gid"].as_u64()), (Some(0), Some(0)));
        assert_eq!(
            (m["uname"].as_str(), m["gname"].as_str()),
            (Some(""), Some(""))
        );
        match m["type"].as_str() {
            Some("5") => assert_eq!(m["mode"], 0o755),
            Some("0") => assert_eq!(m["mode"], 0o644),
            t => panic!("only files and folders, found {t:?}: {m}"),
        }
        let pax = m["pax"].as_object().expect("pax");
        assert!(
            !pax.contains_key("atime") && !pax.contains_key("ctime"),
            "{m}"
        );
    }
    // SHA256SUMS in `sha256sum -c` format.
    assert_sha256sums(&b.dist);
    // bdbag validates the archived bag too.
    let bd = Command::new(venv_tool("bdbag"))
        .args(["--validate", "full"])
        .arg(&tar)
        .output()
        .expect("bdbag");
    assert!(
        bd.status.success(),
        "bdbag: {}",
        String::from_utf8_lossy(&bd.stderr)
    );
}

#[test]
fn croissant_validates_and_loads_the_labels_rows() {
    let b = built(1);
    let card = b.dist.join(BAG).join("croissant.json");
    let cache = tempfile::tempdir().expect("cache");
    let v = Command::new(venv_tool("mlcroissant"))
        .args(["validate", "--jsonld"])
        .arg(&card)
        .env("CROISSANT_CACHE", cache.path())
        .output()
        .expect("mlcroissant");
    assert!(
        v.status.success(),
        "mlcroissant validate: {}{}",
        String::from_utf8_lossy(&v.stdout),
        String::from_utf8_lossy(&v.stderr)
    );
    let out = Command::new(python())
        .arg(irispath_e2e::repo().join("tests/peers/release_check.py"))
        .arg("croissant")
        .arg(&card)
        .env("CROISSANT_CACHE", cache.path())
        .output()
        .expect("release_check");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = json(&text);
    assert_eq!(out["equal"], true, "{out}");
    assert!(out["parquet_rows"].as_u64() > Some(0));
    // Only the nullable integer columns go through pandas' float64 (see release_check.py).
    for c in out["compared_as_float64"].as_array().expect("list") {
        assert!(
            ["image_stamp_ns", "patch_size"].contains(&c.as_str().unwrap_or("")),
            "{out}"
        );
    }
    assert_eq!(out["runs"], serde_json::json!(["synth-day", "synth-night"]));
    let costmaps: usize = b
        .summary
        .runs
        .iter()
        .map(|(_, c)| c.costmaps.as_ref().expect("costmaps").costmaps)
        .sum();
    assert!(costmaps > 0);
    assert_eq!(out["costmaps"]["equal"], true, "{out}");
    assert_eq!(
        out["costmaps"]["parquet_rows"].as_u64(),
        Some(costmaps as u64),
        "{out}"
    );
}

#[test]
fn duckdb_reads_every_runs_rows_from_the_hive_partitions() {
    let b = built(1);
    let out = json(&peer(
        "release_check.py",
        &["duckdb".as_ref(), os(&b.dist.join(BAG).join("data"))],
    ));
    for (id, counts) in &b.summary.runs {
        let labels = counts.labels.as_ref().expect("labels").rows as u64;
        let pairs = counts.pairs.as_ref().expect("pairs").pairs as u64;
        assert_eq!(out["labels"][id].as_u64(), Some(labels), "{out}");
        assert_eq!(out["pairs"][id].as_u64(), Some(pairs), "{out}");
        let costmaps = counts.costmaps.as_ref().expect("costmaps").costmaps as u64;
        assert_eq!(out["costmaps"][id].as_u64(), Some(costmaps), "{out}");
    }
}

#[test]
fn nuscenes_devkit_loads_every_scene_and_pykitti_every_drive() {
    let b = built(1);
    let data = b.dist.join(BAG).join("data");
    let out = json(&peer(
        "release_check.py",
        &["nuscenes".as_ref(), os(&data.join("nuscenes"))],
    ));
    let logs: Vec<&str> = out["scenes"]
        .as_array()
        .expect("scenes")
        .iter()
        .map(|s| s["log"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(logs, ["synth-day", "synth-night"], "{out}");
    let (mut samples, mut sample_data) = (0, 0);
    for (_, c) in &b.summary.runs {
        let c = c.convert.as_ref().expect("convert");
        samples += c.nuscenes_samples;
        sample_data += c.nuscenes_sample_data;
    }
    assert_eq!(out["samples"].as_u64(), Some(samples as u64));
    assert_eq!(out["sample_data"].as_u64(), Some(sample_data as u64));
    assert_eq!(out["maps"], 2);
    for s in out["scenes"].as_array().expect("scenes") {
        assert_eq!(s["samples"], s["nbr_samples"], "{s}");
    }
    let raw = data.join("kitti-raw");
    for (i, (_, c)) in b.summary.runs.iter().enumerate() {
        let frames = c.convert.as_ref().expect("convert").kitti_frames as u64;
        let drive = format!("{:04}", i + 1);
        let k = json(&peer(
            "kitti_check.py",
            &[
                "raw".as_ref(),
                os(&raw),
                "2024_03_14".as_ref(),
                drive.as_ref(),
            ],
        ));
        assert_eq!(k["frames"].as_u64(), Some(frames), "drive {drive}");
        let seq = format!("{i:02}");
        let o = json(&peer(
            "kitti_check.py",
            &[
                "odometry".as_ref(),
                os(&data.join("kitti-odometry")),
                seq.as_ref(),
            ],
        ));
        assert_eq!(o["frames"].as_u64(), Some(frames), "sequence {seq}");
    }
}

#[test]
fn the_costmaps_layout_carries_the_model_and_every_runs_costmaps() {
    let b = built(1);
    let bag = b.dist.join(BAG);
    let data = bag.join("data");
    let model = data.join("costmaps/model");
    let weights = std::fs::read(model.join("model.safetensors")).expect("weights");
    let sha = irispath_model::checkpoint::sha256_hex(&weights);
    // The training report as the release carries it: the release's names for the tables,
    // nothing that varies from machine to machine.
    let report = json(&std::fs::read_to_string(model.join("training.json")).expect("report"));
    assert_eq!(report["model_sha256"], sha.as_str());
    assert_eq!(
        report["data"],
        serde_json::json!([
            "data/pairs/run_id=synth-day",
            "data/pairs/run_id=synth-night"
        ])
    );
    for key in ["seconds", "samples_per_second", "threads"] {
        assert!(report.get(key).is_none(), "{key} in {report}");
    }
    let inputs = report["load"]["inputs"].as_object().expect("inputs");
    assert!(
        inputs.contains_key("data/labels/run_id=synth-night/part-0.parquet"),
        "{report}"
    );
    assert!(model.join("config.json").is_file() && model.join("loss.png").is_file());
    // pyarrow and NumPy read every costmap, one model made them all.
    let out = json(&peer("release_check.py", &["costmaps".as_ref(), os(&data)]));
    for (id, counts) in &b.summary.runs {
        let c = counts.costmaps.as_ref().expect("costmaps");
        assert_eq!(c.model_sha256, sha);
        assert_eq!(
            out["runs"][id]["rows"].as_u64(),
            Some(c.costmaps as u64),
            "{out}"
        );
        assert_eq!(
            out["runs"][id]["model_sha256"],
            serde_json::json!([sha]),
            "{out}"
        );
        assert!(out["runs"][id]["finite_cells"].as_u64() > Some(0), "{out}");
    }
    // `validate release` accepts the bag, and names what a damaged copy lacks.
    use irispath_validate::release::{validate_release, ReleaseOptions};
    let report = validate_release(std::slice::from_ref(&bag), &ReleaseOptions::default())
        .expect("validation runs");
    assert!(report.valid, "{report}");
    let dir = tempfile::tempdir().expect("tmp");
    let damaged = dir.path().join(BAG);
    copy_tree(&bag, &damaged);
    let part = damaged.join("data/costmaps/run_id=synth-day");
    let npy = std::fs::read_dir(&part)
        .expect("partition")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .find(|p| p.extension() == Some(OsStr::new("npy")))
        .expect("a costmap");
    std::fs::remove_file(&npy).expect("rm");
    let weights_path = damaged.join("data/costmaps/model/model.safetensors");
    let mut other = weights.clone();
    other[weights.len() - 1] ^= 1;
    std::fs::write(&weights_path, other).expect("write");
    let report = validate_release(std::slice::from_ref(&damaged), &ReleaseOptions::default())
        .expect("validation runs");
    assert!(!report.valid);
    let part_name = damaged.display().to_string();
    let tables: Vec<String> = report
        .problems_of(&part_name, "tables")
        .map(|p| format!("{}: {}", p.path, p.message))
        .collect();
    assert!(
        tables.iter().any(
            |t| t.starts_with("data/costmaps/run_id=synth-day/part-0.parquet")
                && t.contains("not in data/costmaps/run_id=synth-day/")
        ),
        "{tables:?}"
    );
    assert!(
        tables
            .iter()
            .any(|t| t.contains(&format!("model_sha256 {sha}, expected"))),
        "{tables:?}"
    );
}

#[test]
fn builds_with_one_and_two_threads_are_byte_identical() {
    let (a, b) = (built(1), built(2));
    let (ta, tb) = (tree(&a.dist), tree(&b.dist));
    assert_eq!(ta.keys().collect::<Vec<_>>(), tb.keys().collect::<Vec<_>>());
    for (k, v) in &ta {
        assert!(v == &tb[k], "{k} differs between 1 and 2 threads");
    }
    assert!(ta.contains_key("SHA256SUMS"));
    assert!(
        !ta.keys().any(|k| k.contains(".building")),
        "no staging left behind"
    );
}

#[test]
fn split_by_run_gives_one_zstd_bag_per_run_in_a_group() {
    let manifest = release_toml(
        "release-run.toml",
        BOTH_RUNS,
        &format!("{COSTMAPS}\n[archive]\nsplit = \"run\"\ncompression = \"zstd\"\n"),
    );
    let out = tempfile::tempdir().expect("tmp");
    let dist = out.path().join("dist-run");
    let s = build_with(&manifest, &dist, 2).expect("build");
    let names: Vec<&str> = s.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [format!("{BAG}-synth-day"), format!("{BAG}-synth-night")]
    );
    let sums = std::fs::read_to_string(dist.join("SHA256SUMS")).expect("sums");
    assert_eq!(sums.lines().count(), 2);
    for (k, p) in s.parts.iter().enumerate() {
        assert!(p.archive.to_string_lossy().ends_with(".tar.zst"));
        let v = json(&peer("release_check.py", &["bagit".as_ref(), os(&p.bag)]));
        assert_eq!(v["valid"], true, "{v}");
        assert_eq!(v["info"]["Bag-Group-Identifier"], BAG);
        assert_eq!(v["info"]["Bag-Count"], format!("{} of 2", k + 1));
        let dest = tempfile::tempdir().expect("tmp");
        peer(
            "release_check.py",
            &["extract".as_ref(), os(&p.archive), os(dest.path())],
        );
        let v = json(&peer(
            "release_check.py",
            &["bagit".as_ref(), os(&dest.path().join(&p.name))],
        ));
        assert_eq!(v["valid"], true, "extracted {}: {v}", p.name);
        // The part holds its own run only; its drive keeps its release number.
        let data = p.bag.join("data");
        assert!(data
            .join(format!(
                "runs/{}/run.json",
                if k == 0 { "synth-day" } else { "synth-night" }
            ))
            .is_file());
        assert!(data
            .join(format!(
                "kitti-raw/2024_03_14/2024_03_14_drive_000{}_sync",
                k + 1
            ))
            .is_dir());
        let scenes: Value = serde_json::from_slice(
            &std::fs::read(data.join("nuscenes/v1.0-trainval/scene.json")).expect("scene"),
        )
        .expect("json");
        assert_eq!(scenes.as_array().map(Vec::len), Some(1));
        // Its run's costmaps, and the one model of the release in every part.
        let mut costmaps: Vec<String> = std::fs::read_dir(data.join("costmaps"))
            .expect("costmaps")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        costmaps.sort();
        let id = if k == 0 { "synth-day" } else { "synth-night" };
        assert_eq!(costmaps, ["model".to_string(), format!("run_id={id}")]);
        let weights = std::fs::read(data.join("costmaps/model/model.safetensors")).expect("model");
        let first = std::fs::read(s.parts[0].bag.join("data/costmaps/model/model.safetensors"))
            .expect("model");
        assert!(weights == first, "one model in every part");
    }
    assert_sha256sums(&dist);
    // zstd frames are written by one thread: the archives do not depend on the thread count.
    let again = out.path().join("dist-run-1");
    let s1 = build_with(&manifest, &again, 1).expect("build");
    for (a, b) in s.parts.iter().zip(&s1.parts) {
        assert!(
            std::fs::read(&a.archive).ok() == std::fs::read(&b.archive).ok(),
            "{} differs between 2 and 1 threads",
            a.name
        );
    }
}

#[test]
fn split_by_layout_gives_one_bag_per_layout() {
    let manifest = release_toml(
        "release-layout.toml",
        BOTH_RUNS,
        "[layouts]\ninclude = [\"labels\", \"kitti-odometry\"]\n[archive]\nsplit = \"layout\"\n",
    );
    let out = tempfile::tempdir().expect("tmp");
    let dist = out.path().join("dist-layout");
    let s = build_with(&manifest, &dist, 2).expect("build");
    let names: Vec<&str> = s.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [format!("{BAG}-kitti-odometry"), format!("{BAG}-labels")]
    );
    for p in &s.parts {
        let v = json(&peer("release_check.py", &["bagit".as_ref(), os(&p.bag)]));
        assert_eq!(v["valid"], true, "{v}");
        let top: Vec<String> = std::fs::read_dir(p.bag.join("data"))
            .expect("data")
            .map(|e| e.expect("e").file_name().to_string_lossy().into_owned())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let layout = p.name.trim_start_matches(&format!("{BAG}-")).to_string();
        assert_eq!(top, [layout, "runs".to_string()], "{}", p.name);
    }
}

fn refused(manifest: &Path) -> Vec<irispath_converters::Problem> {
    let dist = manifest.with_extension("dist");
    match build_with(manifest, &dist, 2) {
        Err(ReleaseError::Refused { problems, .. }) => {
            assert!(
                !dist.join("SHA256SUMS").exists(),
                "a refused build leaves nothing that looks complete"
            );
            problems
        }
        Err(e) => panic!("refused expected, failed: {e}"),
        Ok(_) => panic!("refused expected, built"),
    }
}

#[test]
fn names_equal_but_for_case_are_refused_naming_the_path() {
    let r = runs();
    let text = std::fs::read_to_string(&r.day)
        .expect("run.toml")
        .replace("id = \"synth-day\"", "id = \"SYNTH-DAY\"");
    std::fs::write(r.day.with_file_name("upper.run.toml"), text).expect("write");
    let manifest = release_toml(
        "release-case.toml",
        r#"["runs/day/run.run.toml", "runs/day/upper.run.toml"]"#,
        "",
    );
    let problems = refused(&manifest);
    assert!(
        problems
            .iter()
            .any(|p| p.key == "data/runs/SYNTH-DAY" && p.message.contains("data/runs/synth-day")),
        "{problems:?}"
    );
}

#[test]
fn a_bad_release_toml_is_refused_with_every_problem() {
    let path = runs().dir.path().join("bad-release.toml");
    std::fs::write(
        &path,
        "runs = [\"nothing/*.toml\"]\n[release]\nname = \"x y\"\nversion = \"1\"\n",
    )
    .expect("write");
    let problems = refused(&path);
    let keys: Vec<&str> = problems.iter().map(|p| p.key.as_str()).collect();
    assert!(
        keys.contains(&"release.name") && keys.contains(&"release"),
        "{problems:?}"
    );
    let ok_schema = release_toml("release-nomatch.toml", r#"["nothing/*.toml"]"#, "");
    let problems = refused(&ok_schema);
    assert_eq!(problems[0].key, "runs[0]", "{problems:?}");
}

#[test]
fn runs_of_one_date_with_different_calibrations_are_refused_naming_both() {
    let r = runs();
    // The same rig with a smaller RGB image: other intrinsics, same date.
    let d = r.dir.path().join("runs/other");
    std::fs::create_dir_all(&d).expect("mkdir");
    let (_, w) = synth_run(&d, SECONDS, (320, 240), OutputFormat::Ros1);
    let text = std::fs::read_to_string(&w.manifest)
        .expect("run.toml")
        .replace("id = \"synth-day\"", "id = \"synth-day-small\"");
    std::fs::write(&w.manifest, text).expect("write");
    let manifest = release_toml(
        "release-calib.toml",
        r#"["runs/day/run.run.toml", "runs/other/run.run.toml"]"#,
        "[layouts]\ninclude = [\"kitti-raw\"]\n",
    );
    let problems = refused(&manifest);
    assert!(
        problems
            .iter()
            .any(|p| p.key.starts_with("data/kitti-raw/2024_03_14/calib_")
                && p.message.contains("`synth-day`")
                && p.message.contains("`synth-day-small`")),
        "{problems:?}"
    );
}

/// Builds every shard of `manifest` as a part under `parts/shard-K` (threads: 1, as a Slurm
/// task with one CPU would).
fn build_parts(manifest: &Path, parts: &Path, n: usize, model: Option<&Path>) -> Vec<PathBuf> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    (0..n)
        .map(|k| {
            let out = parts.join(format!("shard-{k}"));
            let s = pool
                .install(|| {
                    build_shard(
                        &BuildOptions {
                            model: model.map(Path::to_path_buf),
                            ..BuildOptions::new(manifest, &out)
                        },
                        k,
                        n,
                        &Quiet,
                    )
                })
                .unwrap_or_else(|e| panic!("shard {k}/{n}: {e}"));
            assert_eq!((s.shard, s.shards), (k, n));
            assert!(out.join("part.json").is_file());
            out
        })
        .collect()
}

fn assert_same_tree(a: &Path, b: &Path, what: &str) {
    let (ta, tb) = (tree(a), tree(b));
    assert_eq!(
        ta.keys().collect::<Vec<_>>(),
        tb.keys().collect::<Vec<_>>(),
        "{what}: the same files"
    );
    for (k, v) in &ta {
        assert!(
            v == &tb[k],
            "{what}: {k} differs from the one-machine build"
        );
    }
}

#[test]
fn shards_merged_are_byte_identical_to_the_one_machine_build() {
    let manifest = runs().dir.path().join("release.toml");
    let one = built(1);
    // A shard holds only its runs: it takes the model the one-machine build trained on all of
    // them (and carries in its bag), and without one it is refused.
    let model = one.dist.join(BAG).join("data/costmaps/model");
    let out = tempfile::tempdir().expect("tmp");
    let refused = build_shard(
        &BuildOptions::new(&manifest, out.path().join("sharded-refused")),
        0,
        2,
        &Quiet,
    );
    match refused {
        Err(ReleaseError::Refused { problems, .. }) => {
            assert_eq!(problems[0].key, "costmaps.model", "{problems:?}");
            assert!(problems[0].message.contains("sharded"), "{problems:?}");
        }
        other => panic!("a shard without a model must be refused: {other:?}"),
    }
    for n in [1usize, 3] {
        // Each build's outputs are removed before the next (the tests share a disk).
        let out = tempfile::tempdir().expect("tmp");
        let root = out.path().join(format!("sharded-{n}"));
        let parts = build_parts(&manifest, &root.join("dist.parts"), n, Some(&model));
        // Three shards of two runs of equal size: the first two get one run each, the last none
        // (an empty part is valid).
        let counts: Vec<usize> = parts
            .iter()
            .map(|p| {
                let v: Value =
                    serde_json::from_slice(&std::fs::read(p.join("part.json")).expect("part"))
                        .expect("json");
                v["runs"].as_array().map(Vec::len).unwrap_or(99)
            })
            .collect();
        assert_eq!(counts.iter().sum::<usize>(), 2, "{counts:?}");
        if n == 3 {
            assert!(counts.contains(&0), "{counts:?}");
        }
        let mut reversed = parts.clone();
        reversed.reverse();
        let dist = root.join("dist");
        let s = merge(&reversed, &dist, &Quiet).expect("merge");
        assert_eq!(s.parts.len(), 1);
        assert_same_tree(&one.dist, &dist, &format!("{n} shards merged"));
        // The parts are left whole: a second merge gives the same bytes again.
        let again = root.join("dist-again");
        merge(&parts, &again, &Quiet).expect("second merge");
        assert_same_tree(&one.dist, &again, &format!("{n} shards merged again"));
    }
}

#[test]
fn a_split_zstd_release_merges_to_the_same_bytes() {
    let manifest = release_toml(
        "release-run-sharded.toml",
        BOTH_RUNS,
        "[archive]\nsplit = \"run\"\ncompression = \"zstd\"\n",
    );
    let out = tempfile::tempdir().expect("tmp");
    let root = out.path().join("sharded-split");
    let one = root.join("one");
    build_with(&manifest, &one, 2).expect("one-machine build");
    let parts = build_parts(&manifest, &root.join("dist.parts"), 2, None);
    let dist = root.join("dist");
    let s = merge(&parts, &dist, &Quiet).expect("merge");
    assert_eq!(s.parts.len(), 2);
    assert_same_tree(&one, &dist, "split by run, 2 shards");
}

fn merge_refused(parts: &[PathBuf], dist: &Path) -> Vec<String> {
    match merge(parts, dist, &Quiet) {
        Err(ReleaseError::Parts { problems }) => {
            assert!(
                !dist.join("SHA256SUMS").exists(),
                "a refused merge leaves nothing that looks complete"
            );
            problems.iter().map(|p| p.to_string()).collect()
        }
        Err(e) => panic!("a refused merge expected, failed: {e}"),
        Ok(_) => panic!("a refused merge expected, merged {parts:?}"),
    }
}

#[test]
fn merges_of_parts_that_are_not_one_whole_build_are_refused() {
    let manifest = runs().dir.path().join("release.toml");
    let model = built(1).dist.join(BAG).join("data/costmaps/model");
    let out = tempfile::tempdir().expect("tmp");
    let root = out.path().join("refused-merges");
    let parts = build_parts(&manifest, &root.join("dist.parts"), 2, Some(&model));
    let dist = root.join("dist");
    let one = |text: &[String], what: &str| {
        assert_eq!(text.len(), 1, "{what}: {text:?}");
        text[0].clone()
    };

    let missing = one(&merge_refused(&parts[..1], &dist), "missing");
    assert!(
        missing.contains("shard 1/2 is not given") && missing.contains("synth-night"),
        "{missing}"
    );

    let twice = one(
        &merge_refused(
            &[parts[0].clone(), parts[1].clone(), parts[1].clone()],
            &dist,
        ),
        "twice",
    );
    assert!(twice.contains("given twice (shard 1/2)"), "{twice}");

    // A copy of shard 1 under another name: the same shard twice.
    let copy = root.join("copy-of-1");
    copy_tree(&parts[1], &copy);
    let dup = one(
        &merge_refused(&[parts[0].clone(), parts[1].clone(), copy.clone()], &dist),
        "duplicate",
    );
    assert!(dup.contains("shard 1/2 is also"), "{dup}");

    // Shard 1 of another release (another version) and shard 1 of a plan of 3.
    let other = release_toml("release-other.toml", BOTH_RUNS, "");
    let text = std::fs::read_to_string(&other)
        .expect("toml")
        .replace("version = \"1.0.0\"", "version = \"1.0.1\"");
    std::fs::write(&other, text).expect("write");
    let foreign = build_parts(&other, &root.join("other.parts"), 2, Some(&model));
    let f = one(
        &merge_refused(&[parts[0].clone(), foreign[1].clone()], &dist),
        "foreign",
    );
    assert!(
        f.contains("a part of the same release") && f.contains("irispath-test-1.0.1"),
        "{f}"
    );
    let three = build_parts(&manifest, &root.join("three.parts"), 3, Some(&model));
    let t = one(
        &merge_refused(&[parts[0].clone(), three[1].clone()], &dist),
        "other plan",
    );
    assert!(
        t.contains("a plan of 2 shards") && t.contains("shard 1/3"),
        "{t}"
    );

    // Shard 1 built with another model folder: the costmaps of one release are of one model.
    let other_model = root.join("other-model");
    copy_tree(&model, &other_model);
    let report = other_model.join("training.json");
    let mut text = std::fs::read(&report).expect("training.json");
    text.extend_from_slice(b"\n");
    std::fs::write(&report, text).expect("write");
    let mixed = build_parts(&manifest, &root.join("mixed.parts"), 2, Some(&other_model));
    match merge(
        &[parts[0].clone(), mixed[1].clone()],
        &root.join("mixed"),
        &Quiet,
    ) {
        Err(ReleaseError::Refused { problems, .. }) => {
            assert_eq!(problems.len(), 1, "{problems:?}");
            assert_eq!(problems[0].key, "data/costmaps/model/training.json");
            assert!(
                problems[0].message.contains("of one model")
                    && problems[0].message.contains("synth-night"),
                "{problems:?}"
            );
        }
        other => panic!("a merge of two models' costmaps must be refused: {other:?}"),
    }

    // What a killed shard build leaves: its folder without part.json.
    let killed = root.join("killed");
    copy_tree(&parts[1], &killed);
    std::fs::remove_file(killed.join("part.json")).expect("rm");
    let k = one(&merge_refused(&[parts[0].clone(), killed], &dist), "killed");
    assert!(k.contains("has no part.json"), "{k}");

    // A part that lost a file after it was built.
    let damaged = root.join("damaged");
    copy_tree(&parts[0], &damaged);
    let gone = damaged.join("runs/run-0000/labels/part-0.parquet");
    std::fs::remove_file(&gone).expect("rm");
    let d = one(
        &merge_refused(&[damaged, parts[1].clone()], &dist),
        "damaged",
    );
    assert!(
        d.contains(&gone.display().to_string()) && d.contains("missing"),
        "{d}"
    );

    // A forged part.json: a shard count that would size an allocation, a run id naming a path.
    let forge = |name: &str, from: &str, to: &str| -> String {
        let forged = root.join(name);
        copy_tree(&parts[1], &forged);
        let record = forged.join("part.json");
        let text = std::fs::read_to_string(&record).expect("part.json");
        assert!(text.contains(from), "{from} in part.json");
        std::fs::write(&record, text.replace(from, to)).expect("write");
        one(&merge_refused(&[parts[0].clone(), forged], &dist), name)
    };
    let huge = forge(
        "forged-shards",
        "\"shards\": 2",
        "\"shards\": 1000000000000000",
    );
    assert!(
        huge.contains("a consistent part.json: shard K of N with 0 <= K < N <= 100000"),
        "{huge}"
    );
    let evil = forge(
        "forged-id",
        "\"id\": \"synth-night\"",
        "\"id\": \"../synth-night\"",
    );
    assert!(
        evil.contains("run ids as run.toml allows them, found `../synth-night`"),
        "{evil}"
    );

    // After all of these, the right parts still merge.
    merge(&parts, &dist, &Quiet).expect("merge");
    assert_same_tree(&built(1).dist, &dist, "after refused merges");
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for e in std::fs::read_dir(from).expect("read_dir") {
        let e = e.expect("entry");
        let dest = to.join(e.file_name());
        if e.path().is_dir() {
            copy_tree(&e.path(), &dest);
        } else {
            std::fs::copy(e.path(), &dest).expect("copy");
        }
    }
}

/// A run so short and small that no label window is seen by a camera: its labels have no
/// images, and the card must not describe an image FileSet that matches nothing (Croissant
/// readers and `validate release` refuse an empty one).
#[test]
fn a_run_whose_labels_have_no_images_gets_no_empty_file_set() {
    let dir = tempfile::tempdir().expect("tmp");
    synth_bag(&dir.path().join("runs/tiny"), 1.0, false, (64, 48));
    let manifest = dir.path().join("release.toml");
    std::fs::write(
        &manifest,
        "runs = [\"runs/tiny/run.run.toml\"]\n[release]\nname = \"tiny\"\nversion = \"1\"\ndescription = \"d\"\nlicense = \"CC0-1.0\"\nurl = \"https://example.org\"\ncreators = [{ name = \"n\" }]\ndate_published = 2026-12-16\n",
    )
    .expect("release.toml");
    let dist = dir.path().join("dist");
    let s = build_with(&manifest, &dist, 2).expect("build");
    let bag = &s.parts[0].bag;
    let has_images = tree(&bag.join("data"))
        .keys()
        .any(|k| k.starts_with("labels/") && k.contains("/images/"));
    let card: Value =
        serde_json::from_slice(&std::fs::read(bag.join("croissant.json")).expect("card"))
            .expect("json");
    let sets: Vec<&str> = card["distribution"]
        .as_array()
        .expect("distribution")
        .iter()
        .filter(|d| d["@type"] == "cr:FileSet")
        .filter_map(|d| d["@id"].as_str())
        .collect();
    assert!(!has_images, "the premise: no label images in this run");
    assert!(!sets.contains(&"labels-images"), "{sets:?}");
    assert!(sets.contains(&"labels-tables"), "{sets:?}");
    for path in [bag.clone(), s.parts[0].archive.clone()] {
        let report = irispath_validate::release::validate_release(
            std::slice::from_ref(&path),
            &irispath_validate::release::ReleaseOptions::default(),
        )
        .expect("validates");
        assert!(report.valid, "{}: {report}", path.display());
    }
}
