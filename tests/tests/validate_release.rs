//! `validate release` against an independent producer: bags made by bagit-python (sha256 +
//! sha512) around a converted synthetic run, tarred by Python's tarfile (pax), compressed by
//! python-zstandard; a mutation corpus where each case must give its finding (check + path);
//! bagit-python agreeing on the folder cases; junitparser reading the JUnit report.

use irispath_converters::convert::{convert, ConvertOptions, Silent, Target};
use irispath_converters::Run;
use irispath_e2e::{peer, synth_run};
use irispath_ingest::writer::OutputFormat;
use irispath_ingest::OpenOptions;
use irispath_testdirs::SharedDir;
use irispath_validate::release::{
    check, to_junit, validate_release, ReleaseOptions, ReleaseProblem, ReleaseReport,
};
use std::ffi::OsStr;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const NAME: &str = "irispath-test-1.0.0";
const PEER: &str = "validate_release_peer.py";

struct Fixture {
    _dir: SharedDir,
    /// run.toml of the synthetic run.
    manifest: PathBuf,
    bag: PathBuf,
    tar: PathBuf,
    zst: PathBuf,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = SharedDir::new().expect("tmp");
        let (_, w) = synth_run(dir.path(), 2.0, (64, 48), OutputFormat::Ros1);
        let out = dir.path().join("out");
        let run = Run::open(&w.manifest, &OpenOptions::default()).expect("open");
        let targets = vec![Target::KittiRaw, Target::KittiOdometry, Target::Nuscenes];
        convert(&run, &ConvertOptions::new(out.clone(), targets), &Silent).expect("convert");
        let bag = dir.path().join(NAME);
        py(&[
            "make".as_ref(),
            out.as_os_str(),
            bag.as_os_str(),
            NAME.as_ref(),
        ]);
        let tar = dir.path().join(format!("{NAME}.tar"));
        let zst = dir.path().join(format!("{NAME}.tar.zst"));
        py(&["tar".as_ref(), bag.as_os_str(), tar.as_os_str()]);
        py(&[
            "tar".as_ref(),
            bag.as_os_str(),
            zst.as_os_str(),
            "zstd".as_ref(),
        ]);
        Fixture {
            _dir: dir,
            manifest: w.manifest,
            bag,
            tar,
            zst,
        }
    })
}

fn py(args: &[&OsStr]) -> String {
    peer(PEER, args)
}

fn validate(paths: &[&Path]) -> ReleaseReport {
    let paths: Vec<PathBuf> = paths.iter().map(|p| p.to_path_buf()).collect();
    validate_release(&paths, &ReleaseOptions::default()).expect("validation runs")
}

fn shown(report: &ReleaseReport) -> String {
    report.to_string()
}

/// The report has a problem of `check` at `path`.
fn assert_finding(report: &ReleaseReport, check: &str, path: &str, case: &str) {
    assert!(
        report
            .problems
            .iter()
            .any(|p| p.check == check && p.path == path),
        "{case}: expected a [{check}] problem at {path}, got:\n{}",
        shown(report)
    );
}

fn bagit_py_valid(bag: &Path) -> bool {
    py(&["validate".as_ref(), bag.as_os_str()]).trim() == "valid"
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

/// A copy of the valid bag folder to mutate.
fn bag_copy() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("tmp");
    let bag = dir.path().join(NAME);
    copy_dir(&fixture().bag, &bag);
    (dir, bag)
}

#[test]
fn valid_bag_folder_tar_and_tar_zst_pass() {
    let f = fixture();
    for path in [&f.bag, &f.tar, &f.zst] {
        let report = validate(&[path]);
        assert!(report.valid, "{}", shown(&report));
        let part = &report.parts[0];
        assert_eq!(part.bag.as_deref(), Some(NAME));
        for layout in ["kitti-raw", "kitti-odometry", "nuscenes"] {
            let name = format!("{}{layout}", check::LAYOUT_PREFIX);
            assert!(part.checks.contains(&name), "{name} run on {path:?}");
        }
        assert!(part.payload_files > 10);
    }
    assert!(
        bagit_py_valid(&f.bag),
        "bagit-python agrees the folder is valid"
    );
    let fast = validate_release(
        std::slice::from_ref(&f.zst),
        &ReleaseOptions {
            fast: true,
            ..ReleaseOptions::default()
        },
    )
    .expect("fast");
    assert!(fast.valid && fast.parts[0].fast, "{}", shown(&fast));
}

#[test]
fn folder_mutations_give_their_findings_and_bagit_py_agrees() {
    let payload = "data/runs/r1/run.json";
    type Mutate = fn(&Path);
    let cases: [(&str, Mutate, &str, &str); 5] = [
        (
            "flipped byte",
            |bag| {
                let p = bag.join("data/runs/r1/run.json");
                let mut b = fs::read(&p).expect("read");
                b[2] ^= 0x01;
                fs::write(p, b).expect("write");
            },
            check::CHECKSUMS,
            payload,
        ),
        (
            "deleted file",
            |bag| fs::remove_file(bag.join("data/runs/r1/run.json")).expect("rm"),
            check::COMPLETENESS,
            payload,
        ),
        (
            "extra file",
            |bag| fs::write(bag.join("data/extra.txt"), "extra\n").expect("write"),
            check::COMPLETENESS,
            "data/extra.txt",
        ),
        (
            "manifest line removed",
            |bag| {
                let p = bag.join("manifest-sha256.txt");
                let text = fs::read_to_string(&p).expect("read");
                let kept: String = text
                    .lines()
                    .filter(|l| !l.ends_with("data/runs/r1/run.json"))
                    .map(|l| format!("{l}\n"))
                    .collect();
                assert_ne!(kept.len(), text.len());
                fs::write(p, kept).expect("write");
            },
            check::COMPLETENESS,
            payload,
        ),
        (
            "wrong Payload-Oxum",
            |bag| {
                let p = bag.join("bag-info.txt");
                let text = fs::read_to_string(&p).expect("read");
                let changed: String = text
                    .lines()
                    .map(|l| {
                        if l.starts_with("Payload-Oxum:") {
                            "Payload-Oxum: 12.3\n".to_string()
                        } else {
                            format!("{l}\n")
                        }
                    })
                    .collect();
                fs::write(p, changed).expect("write");
            },
            check::PAYLOAD_OXUM,
            "bag-info.txt",
        ),
    ];
    for (case, mutate, check, path) in cases {
        let (_dir, bag) = bag_copy();
        mutate(&bag);
        let report = validate(&[&bag]);
        assert!(!report.valid, "{case}");
        assert_finding(&report, check, path, case);
        assert!(
            !bagit_py_valid(&bag),
            "{case}: bagit-python also finds it invalid"
        );
        // Every problem is one JUnit failure, and junitparser counts them.
        let xml = bag.parent().expect("parent").join("report.xml");
        fs::write(&xml, to_junit(&report)).expect("junit");
        let counted: serde_json::Value =
            serde_json::from_str(&py(&["junit".as_ref(), xml.as_os_str()])).expect("json");
        assert_eq!(
            counted["failures"].as_u64(),
            Some(report.problems.len() as u64),
            "{case}: {}",
            shown(&report)
        );
    }
}

#[test]
fn hostile_archive_entries_are_refused_by_name() {
    let f = fixture();
    let dir = tempfile::tempdir().expect("tmp");
    let cases = [
        ("traversal", format!("{NAME}/../evil.txt")),
        ("symlink", format!("{NAME}/data/link")),
        ("hardlink", format!("{NAME}/data/hard")),
        ("device", format!("{NAME}/data/null")),
        ("fifo", format!("{NAME}/data/pipe")),
        ("duplicate", format!("{NAME}/data/runs/r1/run.json")),
    ];
    for (case, entry) in cases {
        let out = dir.path().join(format!("{NAME}.tar"));
        py(&[
            "evil".as_ref(),
            f.tar.as_os_str(),
            out.as_os_str(),
            case.as_ref(),
        ]);
        let report = validate(&[&out]);
        assert_finding(&report, check::ENTRIES, &entry, case);
    }
}

/// The report has an archive problem whose message contains `wants`.
fn assert_archive_problem(report: &ReleaseReport, wants: &str, case: &str) {
    assert!(
        report
            .problems
            .iter()
            .any(|p| p.check == check::ARCHIVE && p.message.contains(wants)),
        "{case}: expected an archive problem with {wants:?}, got:\n{}",
        shown(report)
    );
    // A stream that cannot be read to its end is not checked as a bag: no follow-on problems.
    assert!(
        report.problems.iter().all(|p| p.check == check::ARCHIVE),
        "{case}: only archive problems, got:\n{}",
        shown(report)
    );
}

#[test]
fn damaged_tar_streams_are_refused() {
    let bytes = fs::read(&fixture().tar).expect("tar");
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join(format!("{NAME}.tar"));
    let truncated = bytes[..bytes.len() / 2 + 100].to_vec();
    let mut garbage = bytes.clone();
    garbage.extend_from_slice(b"not a tar block");
    let mut bad_header = bytes.clone();
    // A size field that no longer matches the header's checksum.
    bad_header[first_file_header(&bytes) + 124] = b'7';
    for (case, damaged, wants) in [
        ("truncated mid-entry", truncated, "truncated"),
        ("trailing garbage", garbage, "trailing garbage"),
        ("header checksum", bad_header, "header checksum"),
    ] {
        fs::write(&out, &damaged).expect("write");
        assert_archive_problem(&validate(&[&out]), wants, case);
    }
}

/// Offset of the first ustar header of a regular file ('0').
fn first_file_header(tar: &[u8]) -> usize {
    (0..tar.len() / 512)
        .map(|i| i * 512)
        .find(|&o| &tar[o + 257..o + 262] == b"ustar" && tar[o + 156] == b'0')
        .expect("a file header")
}

#[test]
fn zstd_bombs_and_huge_windows_are_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    for (case, wants) in [
        ("pre-info", "before bag-info.txt"),
        ("post-oxum", "Payload-Oxum plus room"),
        ("window", "window"),
    ] {
        let out = dir.path().join("bomb.tar.zst");
        py(&["bomb".as_ref(), out.as_os_str(), case.as_ref()]);
        assert_archive_problem(&validate(&[&out]), wants, case);
    }
}

fn layout_problems(report: &ReleaseReport) -> Vec<(String, String, String)> {
    report
        .problems
        .iter()
        .filter(|p: &&ReleaseProblem| p.check.starts_with(check::LAYOUT_PREFIX))
        .map(|p| (p.check.clone(), p.path.clone(), p.message.clone()))
        .collect()
}

#[test]
fn corrupted_nuscenes_table_gives_the_same_finding_in_the_archive() {
    let (dir, bag) = bag_copy();
    let table = "data/nuscenes/v1.0-trainval/sample.json";
    let p = bag.join(table);
    let text = fs::read_to_string(&p).expect("sample.json");
    fs::write(&p, &text[..text.len() / 2]).expect("write");
    let tar = dir.path().join(format!("{NAME}.tar"));
    let zst = dir.path().join(format!("{NAME}.tar.zst"));
    py(&["tar".as_ref(), bag.as_os_str(), tar.as_os_str()]);
    py(&[
        "tar".as_ref(),
        bag.as_os_str(),
        zst.as_os_str(),
        "zstd".as_ref(),
    ]);
    let on_folder = validate(&[&bag]);
    assert_finding(&on_folder, "layout nuscenes", table, "folder");
    assert_finding(&on_folder, check::CHECKSUMS, table, "folder");
    let folder_layout = layout_problems(&on_folder);
    for archive in [&tar, &zst] {
        let report = validate(&[archive]);
        assert_eq!(layout_problems(&report), folder_layout, "{archive:?}");
        assert_finding(&report, check::CHECKSUMS, table, "archive");
    }
}

#[test]
fn json_document_has_the_documented_shape() {
    let (_dir, bag) = bag_copy();
    fs::write(bag.join("data/extra.txt"), "x").expect("write");
    let report = validate(&[&bag]);
    let v = serde_json::to_value(&report).expect("json");
    assert_eq!(v["valid"], serde_json::Value::Bool(false));
    assert!(v["parts"].is_array());
    let first = &v["problems"][0];
    for key in ["part", "check", "path", "message"] {
        assert!(first[key].is_string(), "{key} in {first}");
    }
}

#[test]
fn split_release_parts_are_checked_together() {
    let dir = tempfile::tempdir().expect("tmp");
    let parts: Vec<PathBuf> = (1..=2)
        .map(|k| {
            let bag = dir.path().join(format!("{NAME}-part{k}"));
            copy_dir(&fixture().bag, &bag);
            let count = format!("{k} of 2");
            py(&[
                "info".as_ref(),
                bag.as_os_str(),
                "Bag-Group-Identifier".as_ref(),
                NAME.as_ref(),
                "Bag-Count".as_ref(),
                count.as_ref(),
            ]);
            bag
        })
        .collect();
    let both = validate(&[&parts[0], &parts[1]]);
    assert!(both.valid, "{}", shown(&both));
    assert_eq!(both.parts.len(), 2);
    // Part 2 claims to be part 1 too: two parts numbered 1, none numbered 2.
    py(&[
        "info".as_ref(),
        parts[1].as_os_str(),
        "Bag-Count".as_ref(),
        "1 of 2".as_ref(),
    ]);
    let clash = validate(&[&parts[0], &parts[1]]);
    for wants in [
        format!("part 2 of 2 of {NAME} not given"),
        "part 1 of the release is duplicated".to_string(),
    ] {
        assert!(
            clash
                .problems
                .iter()
                .any(|p| p.check == check::SPLIT && p.message.contains(&wants)),
            "{wants}: {}",
            shown(&clash)
        );
    }
}

/// The release builder's own output (`irispath release build`, crate irispath-release) passes:
/// the folder, its `.tar.zst`, and one part of a release split by layout.
#[test]
fn the_release_builders_output_is_valid() {
    use irispath_release::{build, BuildOptions, Quiet};
    let f = fixture();
    let dir = tempfile::tempdir().expect("tmp");
    for (name, archive) in [
        ("whole", "split = \"none\"\ncompression = \"zstd\""),
        ("split", "split = \"layout\"\ncompression = \"none\""),
    ] {
        let toml = dir.path().join(format!("{name}.toml"));
        let text = format!(
            "runs = [{:?}]\n\n[release]\nname = \"built-{name}\"\nversion = \"1.0.0\"\ndescription = \"one synthetic run\"\nlicense = \"CC-BY-4.0\"\nurl = \"https://example.org/irispath\"\ncreators = [{{ name = \"A. Maintainer\", affiliation = \"Some Lab\" }}]\ndate_published = 2026-12-16\ncitation = \"test\"\n\n[archive]\n{archive}\n",
            f.manifest.display().to_string()
        );
        fs::write(&toml, text).expect("release.toml");
        let dist = dir.path().join(format!("dist-{name}"));
        let summary = build(&BuildOptions::new(toml, dist), &Quiet).expect("release build");
        let mut archives = Vec::new();
        for part in &summary.parts {
            for path in [&part.bag, &part.archive] {
                let report =
                    if name == "split" {
                        // One part alone: the others are missing, unless validated on purpose.
                        let alone = validate(&[path]);
                        assert!(
                        alone.problems.iter().any(|p| p.check == check::SPLIT
                            && p.message.contains("not given")),
                        "{name}: {}",
                        shown(&alone)
                    );
                        let options = ReleaseOptions {
                            part_only: true,
                            ..ReleaseOptions::default()
                        };
                        let report =
                            validate_release(std::slice::from_ref(path), &options).expect("runs");
                        assert!(
                            !report.notes.is_empty(),
                            "{name}: no note of the other parts"
                        );
                        report
                    } else {
                        validate(&[path])
                    };
                assert!(report.valid, "{name}: {}", shown(&report));
                assert!(report.parts[0].payload_files > 0);
                if name == "whole" {
                    let layouts = report.parts[0]
                        .checks
                        .iter()
                        .filter(|c| c.starts_with(check::LAYOUT_PREFIX))
                        .count();
                    assert_eq!(layouts, 3, "{:?}", report.parts[0].checks);
                }
            }
            archives.push(part.archive.clone());
        }
        let all: Vec<&Path> = archives.iter().map(PathBuf::as_path).collect();
        let report = validate(&all);
        assert!(report.valid, "{name}, all parts: {}", shown(&report));
    }
}
