//! `irispath validate release` as CI runs it: exit codes (0 valid, 4 problems, 1 could not run),
//! the `--json` document, the `--junit` file (read by junitparser), `--fast`, the tables beside
//! the layouts, and the parts of a split release (`--part-only`). The releases are made by the
//! binary itself (`synth`, then `release build`) from two short synthetic runs.

use irispath_testdirs::SharedDir;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use serde_json::Value;

struct Fixture {
    _dir: SharedDir,
    /// The whole release: its bag folder and its tar.
    bag: PathBuf,
    tar: PathBuf,
    /// The release split by run: (bag folder, tar) of each part, in part order.
    parts: Vec<(PathBuf, PathBuf)>,
    /// The run ids, from release.json.
    runs: Vec<String>,
}

fn irispath(args: &[&Path]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_irispath"))
        .args(args)
        .output()
        .expect("runs")
}

fn p(s: &str) -> &Path {
    Path::new(s)
}

fn text(o: &Output) -> String {
    format!(
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn release_toml(dir: &Path, name: &str, split: &str) -> PathBuf {
    let toml = dir.join(format!("{name}.toml"));
    let body = format!(
        "runs = [\"runs/day/run.run.toml\", \"runs/night/run.run.toml\"]\n\n[release]\nname = \"{name}\"\nversion = \"1.0.0\"\ndescription = \"two synthetic runs\"\nlicense = \"CC-BY-4.0\"\nurl = \"https://example.org/irispath\"\ncreators = [{{ name = \"A. Maintainer\", affiliation = \"Some Lab\" }}]\ndate_published = 2026-12-16\ncitation = \"test\"\n\n[archive]\nsplit = \"{split}\"\ncompression = \"none\"\n"
    );
    fs::write(&toml, body).expect("release.toml");
    toml
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = SharedDir::new().expect("tmp");
        for (name, night) in [("day", false), ("night", true)] {
            let run = dir.path().join("runs").join(name);
            fs::create_dir_all(&run).expect("mkdir");
            let bag = run.join("run.bag");
            let mut args = vec![
                p("synth"),
                bag.as_path(),
                p("--format"),
                p("ros1"),
                p("--seconds"),
                p("2"),
                p("--rgb-size"),
                p("64x48"),
            ];
            if night {
                args.push(p("--night"));
            }
            let o = irispath(&args);
            assert_eq!(o.status.code(), Some(0), "synth: {}", text(&o));
        }
        let dist = dir.path().join("dist");
        for (name, split) in [("whole", "none"), ("parts", "run")] {
            let toml = release_toml(dir.path(), name, split);
            let o = irispath(&[p("release"), p("build"), &toml, p("-o"), &dist]);
            assert_eq!(o.status.code(), Some(0), "release build: {}", text(&o));
        }
        let bag = dist.join("whole-1.0.0");
        let release: Value =
            serde_json::from_slice(&fs::read(bag.join("release.json")).expect("release.json"))
                .expect("JSON");
        let runs: Vec<String> = release["runs"]
            .as_array()
            .expect("runs")
            .iter()
            .map(|r| r["id"].as_str().expect("id").to_string())
            .collect();
        assert_eq!(runs.len(), 2);
        let parts = runs
            .iter()
            .map(|id| {
                let name = format!("parts-1.0.0-{id}");
                (dist.join(&name), dist.join(format!("{name}.tar")))
            })
            .collect::<Vec<_>>();
        for (bag, tar) in &parts {
            assert!(
                bag.is_dir() && tar.is_file(),
                "{} and its tar",
                bag.display()
            );
        }
        Fixture {
            tar: dist.join("whole-1.0.0.tar"),
            bag,
            parts,
            runs,
            _dir: dir,
        }
    })
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).expect("mkdir");
    for entry in fs::read_dir(from).expect("read_dir") {
        let entry = entry.expect("entry");
        let target = to.join(entry.file_name());
        if entry.file_type().expect("type").is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            fs::copy(entry.path(), &target).expect("copy");
        }
    }
}

/// A copy of `bag` (same folder name) to mutate.
fn bag_copy(bag: &Path) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("tmp");
    let copy = dir.path().join(bag.file_name().expect("name"));
    copy_dir(bag, &copy);
    (dir, copy)
}

/// `validate release --json ARGS`: the exit code and the document.
fn validate_json(args: &[&Path]) -> (Option<i32>, Value) {
    let mut all = vec![p("validate"), p("release"), p("--json")];
    all.extend_from_slice(args);
    let o = irispath(&all);
    let doc = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(&o)));
    (o.status.code(), doc)
}

fn problems(doc: &Value) -> &Vec<Value> {
    doc["problems"].as_array().expect("problems")
}

/// The document has a problem of `check` at `path` whose message contains `wants`.
fn assert_problem(doc: &Value, check: &str, path: &str, wants: &str) {
    assert!(
        problems(doc).iter().any(|x| x["check"] == check
            && x["path"] == path
            && x["message"].as_str().is_some_and(|m| m.contains(wants))),
        "expected [{check}] {path}: ...{wants}..., got {:#}",
        doc["problems"]
    );
}

/// Flips one byte in the middle of `file`, keeping its size.
fn flip_byte(file: &Path) {
    let mut bytes = fs::read(file).expect("read");
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xff;
    fs::write(file, bytes).expect("write");
}

/// The largest payload file of `bag` (a path relative to the bag).
fn largest_payload_file(bag: &Path) -> String {
    let manifest = fs::read_to_string(bag.join("manifest-sha256.txt")).expect("manifest");
    manifest
        .lines()
        .filter_map(|l| l.split_once("  ").map(|(_, f)| f.to_string()))
        .max_by_key(|f| fs::metadata(bag.join(f)).map(|m| m.len()).unwrap_or(0))
        .expect("a payload file")
}

#[test]
fn a_valid_release_exits_zero_as_folder_and_tar() {
    let f = fixture();
    for path in [&f.bag, &f.tar] {
        let o = irispath(&[p("validate"), p("release"), path]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("release valid"));
    }
    let (code, doc) = validate_json(&[&f.tar]);
    assert_eq!(code, Some(0));
    assert_eq!(doc["valid"], true);
    assert_eq!(problems(&doc).len(), 0);
    let part = &doc["parts"][0];
    assert_eq!(part["kind"], "tar");
    assert_eq!(part["bag"], "whole-1.0.0");
    let checks: Vec<&str> = part["checks"]
        .as_array()
        .expect("checks")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    for wanted in [
        "checksums",
        "croissant",
        "tables",
        "split",
        "layout kitti-raw",
        "layout kitti-odometry",
        "layout nuscenes",
    ] {
        assert!(checks.contains(&wanted), "{wanted} not run: {checks:?}");
    }
}

#[test]
fn a_missing_path_exits_one_naming_it() {
    let o = irispath(&[p("validate"), p("release"), p("/no/such/release.tar")]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("/no/such/release.tar: no such file"),
        "{}",
        text(&o)
    );
}

#[test]
fn problems_exit_four_with_json_and_junit_agreeing() {
    let f = fixture();
    let (_dir, bag) = bag_copy(&f.bag);
    fs::write(bag.join("data/extra.txt"), "not in the manifests").expect("write");
    let victim = largest_payload_file(&bag);
    flip_byte(&bag.join(&victim));
    let junit = bag.with_extension("junit.xml");
    let (code, doc) = validate_json(&[&bag, p("--junit"), &junit]);
    assert_eq!(code, Some(4), "{doc:#}");
    assert_eq!(doc["valid"], false);
    assert_eq!(doc["parts"].as_array().map(Vec::len), Some(1));
    for problem in problems(&doc) {
        for key in ["part", "check", "path", "message"] {
            assert!(problem[key].is_string(), "{key} in {problem}");
        }
        assert_eq!(problem["part"], bag.display().to_string());
    }
    assert_problem(&doc, "completeness", "data/extra.txt", "");
    assert_problem(&doc, "checksums", &victim, "sha256");
    assert_problem(&doc, "checksums", &victim, "sha512");
    let count = problems(&doc).len();
    let xml = fs::read_to_string(&junit).expect("junit written");
    assert_eq!(xml.matches("<failure").count(), count, "{xml}");
    // junitparser (what GitLab and Jenkins plugins resemble) reads the same failures.
    let python = std::env::var("IRISPATH_PYTHON").unwrap_or_else(|_| "python3".into());
    let code = "import sys, junitparser\nx = junitparser.JUnitXml.fromfile(sys.argv[1])\nsuites = [x] if isinstance(x, junitparser.TestSuite) else list(x)\nprint(sum(1 for s in suites for c in s for r in c.result if isinstance(r, junitparser.Failure)))";
    match Command::new(&python)
        .args(["-c", code])
        .arg(&junit)
        .output()
    {
        Ok(o) if o.status.success() => {
            let read: usize = String::from_utf8_lossy(&o.stdout)
                .trim()
                .parse()
                .expect("a count");
            assert_eq!(read, count, "junitparser's failures against the problems");
        }
        other if std::env::var_os("CI").is_some() => {
            panic!("junitparser is required under CI (IRISPATH_PYTHON={python}): {other:?}")
        }
        _ => eprintln!("junitparser not available at {python}: its half of the check skipped"),
    }
}

#[test]
fn fast_checks_completeness_and_sizes_only() {
    let f = fixture();
    let (_dir, bag) = bag_copy(&f.bag);
    let victim = largest_payload_file(&bag);
    flip_byte(&bag.join(&victim));
    // A flipped byte keeps the size: --fast does not see it, a full run does.
    let (code, doc) = validate_json(&[p("--fast"), &bag]);
    assert_eq!(code, Some(0), "{doc:#}");
    assert_eq!(doc["parts"][0]["fast"], true);
    let (code, doc) = validate_json(&[&bag]);
    assert_eq!(code, Some(4));
    assert_problem(&doc, "checksums", &victim, "sha256");
    // A file removed is a completeness problem, --fast or not.
    fs::remove_file(bag.join(&victim)).expect("rm");
    let (code, doc) = validate_json(&[p("--fast"), &bag]);
    assert_eq!(code, Some(4), "{doc:#}");
    assert_problem(&doc, "completeness", &victim, "");
}

#[test]
fn tables_beside_the_layouts_are_checked_against_release_json() {
    let f = fixture();
    let (a, b) = (&f.runs[0], &f.runs[1]);
    let (_dir, bag) = bag_copy(&f.bag);
    // Run a's labels moved into run b's partition (b's own removed): a has no partition, and
    // b's partition holds rows of a.
    let labels = |id: &str| bag.join(format!("data/labels/run_id={id}/part-0.parquet"));
    fs::rename(labels(a), labels(b)).expect("move");
    // Run b's run.json names another run.
    let run_json = bag.join(format!("data/runs/{b}/run.json"));
    let mut doc: Value = serde_json::from_slice(&fs::read(&run_json).expect("read")).expect("json");
    doc["run_id"] = Value::String(a.clone());
    fs::write(&run_json, serde_json::to_vec(&doc).expect("json")).expect("write");
    // A table outside any partition.
    fs::write(bag.join("data/pairs/stray.parquet"), b"x").expect("write");
    let (code, doc) = validate_json(&[&bag]);
    assert_eq!(code, Some(4));
    assert_problem(
        &doc,
        "tables",
        &format!("data/labels/run_id={a}/part-0.parquet"),
        "has no labels partition",
    );
    assert_problem(
        &doc,
        "tables",
        &format!("data/labels/run_id={b}/part-0.parquet"),
        &format!("run_id column holds {a:?}, expected {b:?}"),
    );
    assert_problem(
        &doc,
        "tables",
        &format!("data/runs/{b}/run.json"),
        &format!("run_id {a:?}, expected {b:?}"),
    );
    assert_problem(
        &doc,
        "tables",
        "data/pairs/stray.parquet",
        "outside a Hive partition",
    );
}

#[test]
fn split_parts_are_checked_for_completeness_as_a_set() {
    let f = fixture();
    let (tar1, tar2) = (&f.parts[0].1, &f.parts[1].1);
    let group = "parts-1.0.0";
    let (code, doc) = validate_json(&[tar1, tar2]);
    assert_eq!(code, Some(0), "{doc:#}");
    assert_eq!(doc["parts"].as_array().map(Vec::len), Some(2));
    // One part alone: the other is missing.
    let (code, doc) = validate_json(&[tar1]);
    assert_eq!(code, Some(4));
    assert_problem(
        &doc,
        "split",
        "bag-info.txt",
        &format!("part 2 of 2 of {group} not given"),
    );
    assert_eq!(problems(&doc).len(), 1, "{doc:#}");
    // ... unless validated on purpose: then a note.
    let (code, doc) = validate_json(&[p("--part-only"), tar2]);
    assert_eq!(code, Some(0), "{doc:#}");
    let notes = doc["notes"].as_array().expect("notes");
    assert!(
        notes.iter().any(|n| n["check"] == "split"
            && n["message"]
                .as_str()
                .is_some_and(|m| m.contains(&format!("part 1 of 2 of {group} not given")))),
        "{notes:?}"
    );
    // The same part twice: duplicated, and part 2 missing.
    let (code, doc) = validate_json(&[tar1, tar1]);
    assert_eq!(code, Some(4));
    assert_problem(
        &doc,
        "split",
        "bag-info.txt",
        "part 1 of the release is duplicated",
    );
    assert_problem(&doc, "split", "bag-info.txt", "part 2 of 2");
    // A part of another group, and a part that counts three parts.
    let (_dir, other) = bag_copy(&f.parts[1].0);
    let info = other.join("bag-info.txt");
    let original = fs::read_to_string(&info).expect("bag-info");
    assert!(original.contains("Bag-Count: 2 of 2"), "{original}");
    fs::write(
        &info,
        original.replace(
            &format!("Bag-Group-Identifier: {group}"),
            "Bag-Group-Identifier: another-1.0.0",
        ),
    )
    .expect("write");
    let (code, doc) = validate_json(&[tar1, &other]);
    assert_eq!(code, Some(4));
    assert_problem(&doc, "split", "bag-info.txt", "2 different groups");
    fs::write(
        &info,
        original.replace("Bag-Count: 2 of 2", "Bag-Count: 2 of 3"),
    )
    .expect("write");
    let (code, doc) = validate_json(&[tar1, &other]);
    assert_eq!(code, Some(4));
    assert_problem(&doc, "split", "bag-info.txt", "inconsistent Bag-Count");
}
