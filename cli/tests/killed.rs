//! Killed and failing conversions (issue 8). `convert` (every layout), `pairs` and `labels` are
//! killed with SIGKILL right after the start, while the images are written and while the tables
//! are written; after each kill every file with a final name must be complete (and the bytes of
//! an uninterrupted run), and a rerun into the same folder must end with exactly the tree of an
//! uninterrupted run. Then the same commands are pointed at outputs they cannot write (a path
//! under a regular file, a read-only mount, a full disk): exit code 1, an error naming the path
//! and the OS reason, no panic, nothing half-written that looks complete.
//!
//! The tables kill is made certain, not lucky: once the first image exists (the leftovers of
//! earlier runs are removed by then), the test puts a FIFO at the temporary name of the table
//! (`<table>.partial`, what `write_atomic` writes to). Opening it for writing blocks until a
//! reader comes, and none does, so the command stops inside the table's write; the test waits
//! until the tree is still, kills it, and replaces the FIFO by what a kill in the middle of that
//! write leaves: the table's first half under the temporary name.

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_irispath");
const PARTIAL: &str = ".partial";
/// Longest any single command may take before the test gives up on it.
const COMMAND_LIMIT: Duration = Duration::from_secs(120);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cmd {
    KittiRaw,
    KittiOdometry,
    Nuscenes,
    Pairs,
    Labels,
}

const ALL: [Cmd; 5] = [
    Cmd::KittiRaw,
    Cmd::KittiOdometry,
    Cmd::Nuscenes,
    Cmd::Pairs,
    Cmd::Labels,
];

impl Cmd {
    /// The arguments that write into the folder `out` (one worker thread: the images are
    /// written one after the other, the test's polling takes the other core).
    fn args(self, manifest: &Path, out: &Path) -> Vec<OsString> {
        let mut a: Vec<OsString> = vec!["--threads".into(), "1".into()];
        let layout = match self {
            Cmd::KittiRaw => Some("kitti-raw"),
            Cmd::KittiOdometry => Some("kitti-odometry"),
            Cmd::Nuscenes => Some("nuscenes"),
            Cmd::Pairs | Cmd::Labels => None,
        };
        match (self, layout) {
            (_, Some(layout)) => a.extend([
                "convert".into(),
                manifest.into(),
                "--to".into(),
                layout.into(),
                "-o".into(),
                out.into(),
            ]),
            (Cmd::Pairs, _) => a.extend(["pairs".into(), manifest.into(), "-o".into(), out.into()]),
            _ => a.extend([
                "labels".into(),
                manifest.into(),
                "--hop-s".into(),
                "0.1".into(),
                "-o".into(),
                out.join("labels.parquet").into(),
            ]),
        }
        a
    }

    /// The end of the name of the table the tables kill stops in; every image is written
    /// before it, and for nuScenes and KITTI raw some tables too.
    fn table(self) -> &'static str {
        match self {
            Cmd::KittiRaw => "oxts/timestamps.txt",
            Cmd::KittiOdometry => "times.txt",
            Cmd::Nuscenes => "sample_data.json",
            Cmd::Pairs => "pairs.parquet",
            Cmd::Labels => "labels.parquet",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Node {
    Dir,
    File(Vec<u8>),
    /// Not a regular file (a FIFO).
    Special,
}

type Tree = BTreeMap<String, Node>;

/// Every entry under `root` by relative path (files with their bytes); empty when it is missing.
fn tree(root: &Path) -> Tree {
    let mut out = Tree::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            let rel = p.strip_prefix(root).expect("prefix").display().to_string();
            let kind = e.file_type().expect("file type");
            let node = if kind.is_dir() {
                stack.push(p.clone());
                Node::Dir
            } else if kind.is_file() {
                Node::File(std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
            } else {
                Node::Special
            };
            out.insert(rel, node);
        }
    }
    out
}

/// Files under `root` by relative path with their sizes (no contents: for polling).
fn listing(root: &Path) -> BTreeMap<String, u64> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            match e.file_type() {
                Ok(t) if t.is_dir() => stack.push(p),
                Ok(_) => {
                    let len = e.metadata().map(|m| m.len()).unwrap_or(0);
                    out.insert(
                        p.strip_prefix(root).expect("prefix").display().to_string(),
                        len,
                    );
                }
                Err(_) => {}
            }
        }
    }
    out
}

/// A file of the message pass (image or point cloud) under its final name.
fn is_image(rel: &str) -> bool {
    !rel.ends_with(PARTIAL)
        && !rel.starts_with("nuscenes/maps/")
        && [".png", ".jpg", ".bin"].iter().any(|e| rel.ends_with(e))
}

fn images_in(root: &Path) -> usize {
    listing(root).keys().filter(|k| is_image(k)).count()
}

fn table_of(cmd: Cmd, reference: &Tree) -> String {
    let want = cmd.table();
    let found: Vec<&String> = reference
        .keys()
        .filter(|k| *k == want || k.ends_with(&format!("/{want}")))
        .collect();
    assert_eq!(found.len(), 1, "{cmd:?}: one {want} in the reference");
    found[0].clone()
}

/// Panics unless `bytes` (the file `path`, named `rel`) is a complete file of its kind.
fn assert_complete(path: &Path, rel: &str, bytes: &[u8], what: &str) {
    let fail = |why: String| -> ! { panic!("{what}: {rel} looks complete but is not: {why}") };
    if rel.ends_with(".png") || rel.ends_with(".jpg") {
        if let Err(e) = image::load_from_memory(bytes) {
            fail(format!("does not decode: {e}"));
        }
    } else if rel.ends_with(".parquet") {
        let n = bytes.len();
        if n < 12 || &bytes[..4] != b"PAR1" || &bytes[n - 4..] != b"PAR1" {
            fail("no PAR1 magic at both ends".into());
        }
        let footer = u32::from_le_bytes(bytes[n - 8..n - 4].try_into().expect("4 bytes")) as usize;
        if footer + 12 > n {
            fail(format!("a footer of {footer} bytes in a file of {n}"));
        }
        let file = std::fs::File::open(path).expect("open");
        let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
            .unwrap_or_else(|e| fail(format!("unreadable: {e}")))
            .build()
            .unwrap_or_else(|e| fail(format!("unreadable: {e}")));
        let mut rows = 0;
        for b in reader {
            rows += b
                .unwrap_or_else(|e| fail(format!("unreadable rows: {e}")))
                .num_rows();
        }
        if rows == 0 {
            fail("no rows".into());
        }
    } else if rel.ends_with(".json") {
        if let Err(e) = serde_json::from_slice::<serde_json::Value>(bytes) {
            fail(format!("not JSON: {e}"));
        }
    } else if rel.ends_with(".pcd.bin") {
        if !bytes.chunks_exact(20).remainder().is_empty() {
            fail(format!("{} bytes, not N x 5 float32", bytes.len()));
        }
    } else if rel.ends_with(".bin") {
        if !bytes.chunks_exact(16).remainder().is_empty() {
            fail(format!("{} bytes, not N x 4 float32", bytes.len()));
        }
    } else if rel.ends_with(".txt") {
        if !bytes.ends_with(b"\n") {
            fail("does not end with a whole line".into());
        }
    } else {
        fail("a file of a kind this test does not know".into());
    }
}

/// Checks what a killed or failed run left in `out`: every entry with a final name is a
/// complete file (or a folder) holding the bytes of the uninterrupted run. Returns the numbers
/// of final files and of temporaries.
fn check_left(out: &Path, reference: &Tree, what: &str) -> (usize, usize) {
    let (mut finals, mut partials) = (0, 0);
    for (rel, node) in tree(out) {
        if rel.ends_with(PARTIAL) {
            partials += 1;
            continue;
        }
        match node {
            Node::Dir => assert_eq!(
                reference.get(&rel),
                Some(&Node::Dir),
                "{what}: a folder {rel} the uninterrupted run does not have"
            ),
            Node::Special => panic!("{what}: {rel} is not a regular file"),
            Node::File(bytes) => {
                assert_complete(&out.join(&rel), &rel, &bytes, what);
                match reference.get(&rel) {
                    Some(Node::File(r)) => assert!(
                        *r == bytes,
                        "{what}: {rel} differs from the uninterrupted run's"
                    ),
                    _ => panic!("{what}: {rel} is no file of the uninterrupted run"),
                }
                finals += 1;
            }
        }
    }
    (finals, partials)
}

fn assert_same_tree(got: &Tree, want: &Tree, what: &str) {
    let missing: Vec<&String> = want.keys().filter(|k| !got.contains_key(*k)).collect();
    let extra: Vec<&String> = got.keys().filter(|k| !want.contains_key(*k)).collect();
    let differ: Vec<&String> = want
        .iter()
        .filter(|(k, v)| got.get(*k).is_some_and(|g| g != *v))
        .map(|(k, _)| k)
        .collect();
    assert!(
        missing.is_empty() && extra.is_empty() && differ.is_empty(),
        "{what}: the tree is not the uninterrupted run's: missing {missing:?}, extra {extra:?}, different bytes {differ:?}"
    );
}

/// A running command, killed and reaped when dropped (a failing test leaves none behind).
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Proc {
    fn running(&mut self) -> bool {
        self.0.try_wait().expect("try_wait").is_none()
    }

    /// SIGKILLs it; whether the kill is what ended it (false: it had exited already).
    fn kill(&mut self) -> bool {
        let _ = self.0.kill();
        let status = self.0.wait().expect("wait");
        status.signal() == Some(9)
    }
}

struct Finished {
    status: ExitStatus,
    stderr: String,
}

/// The synthetic run every test works on, shared while any test uses it (deleted after the
/// last), with the uninterrupted output of each command.
struct Synth {
    dir: tempfile::TempDir,
    manifest: PathBuf,
    references: [OnceLock<Arc<Tree>>; 5],
}

static SHARED: Mutex<(usize, Option<Arc<Synth>>)> = Mutex::new((0, None));

struct Handle(Arc<Synth>);

fn synth() -> Handle {
    let mut g = SHARED.lock().unwrap_or_else(|e| e.into_inner());
    if g.1.is_none() {
        let dir = tempfile::tempdir().expect("tmp");
        let o = Command::new(BIN)
            .arg("synth")
            .arg(dir.path().join("run.bag"))
            .args(["--format", "ros1", "--seconds", "6"])
            .args(["--rgb-size", "320x240", "--seed", "7"])
            .output()
            .expect("runs");
        assert!(
            o.status.success(),
            "synth: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        g.1 = Some(Arc::new(Synth {
            manifest: dir.path().join("run.run.toml"),
            dir,
            references: Default::default(),
        }));
    }
    g.0 += 1;
    Handle(g.1.clone().expect("set"))
}

impl Drop for Handle {
    fn drop(&mut self) {
        let mut g = SHARED.lock().unwrap_or_else(|e| e.into_inner());
        g.0 -= 1;
        if g.0 == 0 {
            g.1 = None;
        }
    }
}

impl Handle {
    fn spawn(&self, cmd: Cmd, out: &Path) -> Proc {
        Proc(
            Command::new(BIN)
                .args(cmd.args(&self.0.manifest, out))
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("spawn"),
        )
    }

    /// Runs `cmd` into `out` to its end (at most COMMAND_LIMIT).
    fn run(&self, cmd: Cmd, out: &Path) -> Finished {
        let log = tempfile::NamedTempFile::new().expect("log");
        let mut p = Proc(
            Command::new(BIN)
                .args(cmd.args(&self.0.manifest, out))
                .stdout(Stdio::null())
                .stderr(log.reopen().expect("log"))
                .spawn()
                .expect("spawn"),
        );
        let start = Instant::now();
        let status = loop {
            if let Some(s) = p.0.try_wait().expect("try_wait") {
                break s;
            }
            assert!(
                start.elapsed() < COMMAND_LIMIT,
                "{cmd:?} into {} did not finish in {COMMAND_LIMIT:?}",
                out.display()
            );
            std::thread::sleep(Duration::from_millis(5));
        };
        Finished {
            status,
            stderr: std::fs::read_to_string(log.path()).expect("log"),
        }
    }

    /// The tree an uninterrupted run of `cmd` writes (computed once).
    fn reference(&self, cmd: Cmd) -> Arc<Tree> {
        self.0.references[cmd as usize]
            .get_or_init(|| {
                let out = self.0.dir.path().join(format!("reference-{cmd:?}"));
                let f = self.run(cmd, &out);
                assert!(f.status.success(), "{cmd:?}: {}", f.stderr);
                let t = tree(&out);
                let (finals, partials) = check_left(&out, &t, "the uninterrupted run");
                assert_eq!(partials, 0, "{cmd:?}: temporaries after a complete run");
                assert!(finals > 0);
                Arc::new(t)
            })
            .clone()
    }

    /// Reruns `cmd` into `out`, which must then hold exactly the uninterrupted tree.
    fn rerun_matches(&self, cmd: Cmd, out: &Path, reference: &Tree, what: &str) {
        let f = self.run(cmd, out);
        assert!(f.status.success(), "{cmd:?} rerun {what}: {}", f.stderr);
        assert_same_tree(&tree(out), reference, &format!("{cmd:?} rerun {what}"));
    }
}

/// Polls `out` (every half millisecond) until `done` holds for its listing or `p` exits;
/// whether it held.
fn poll_until(p: &mut Proc, out: &Path, done: impl Fn(&BTreeMap<String, u64>) -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < COMMAND_LIMIT {
        if done(&listing(out)) {
            return true;
        }
        if !p.running() {
            return false;
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    panic!("{} did not change in {COMMAND_LIMIT:?}", out.display());
}

fn mkfifo(path: &Path) -> bool {
    Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo runs")
        .success()
}

/// Kills `cmd` at the three points and reruns it after each.
fn killed_and_rerun(cmd: Cmd) {
    let started = Instant::now();
    let fx = synth();
    let reference = fx.reference(cmd);
    let table = table_of(cmd, &reference);
    let total = reference.keys().filter(|k| is_image(k)).count();
    assert!(total > 10, "{cmd:?}: {total} images");
    let dir = tempfile::tempdir().expect("tmp");

    // 1. Right after the start.
    let out = dir.path().join("early");
    let mut p = fx.spawn(cmd, &out);
    std::thread::sleep(Duration::from_millis(20));
    assert!(p.kill(), "{cmd:?} finished within 20 ms: no early kill");
    let (finals, partials) = check_left(&out, &reference, "after the early kill");
    eprintln!("{cmd:?}: early kill left {finals} files, {partials} temporaries");
    fx.rerun_matches(cmd, &out, &reference, "after the early kill");

    // 2. While the images are written: some, not all, exist.
    let mut hit = None;
    for attempt in 0..8 {
        let out = dir.path().join(format!("images-{attempt}"));
        let mut p = fx.spawn(cmd, &out);
        let at_least = if attempt < 4 { (total / 3).max(1) } else { 1 };
        let seen = poll_until(&mut p, &out, |l| {
            l.keys().filter(|k| is_image(k)).count() >= at_least
        });
        if !(seen && p.kill()) {
            continue;
        }
        let n = images_in(&out);
        if n < total && !out.join(&table).exists() {
            hit = Some((out, n, attempt));
            break;
        }
    }
    let (out, n, attempt) = hit.unwrap_or_else(|| {
        panic!("{cmd:?}: in 8 tries no kill came while the images were written")
    });
    let (finals, partials) = check_left(&out, &reference, "after the kill among the images");
    eprintln!(
        "{cmd:?}: killed with {n} of {total} images written (try {}), {finals} files, {partials} temporaries",
        attempt + 1
    );
    fx.rerun_matches(cmd, &out, &reference, "after the kill among the images");

    // 3. While the tables are written: stopped inside the write of `table` (see the top).
    let mut done = false;
    for attempt in 0..4 {
        let out = dir.path().join(format!("tables-{attempt}"));
        let mut p = fx.spawn(cmd, &out);
        if !poll_until(&mut p, &out, |l| l.keys().any(|k| is_image(k))) {
            continue;
        }
        let fifo = out.join(format!("{table}{PARTIAL}"));
        std::fs::create_dir_all(fifo.parent().expect("parent")).expect("mkdir");
        if !mkfifo(&fifo) || out.join(&table).exists() {
            continue;
        }
        // Blocked for good once nothing changes any more.
        let mut last = listing(&out);
        let mut still = Instant::now();
        while still.elapsed() < Duration::from_millis(300) {
            assert!(
                p.running(),
                "{cmd:?} exited although its table's temporary name is a FIFO"
            );
            std::thread::sleep(Duration::from_millis(10));
            let now = listing(&out);
            if now != last {
                last = now;
                still = Instant::now();
            }
        }
        assert!(!out.join(&table).exists(), "{cmd:?}: {table} was written");
        assert_eq!(
            images_in(&out),
            total,
            "{cmd:?}: every image is written before {table}"
        );
        assert!(p.kill(), "{cmd:?} ended before the kill");
        std::fs::remove_file(&fifo).expect("rm fifo");
        let Some(Node::File(bytes)) = reference.get(&table) else {
            panic!("{table} is a file")
        };
        std::fs::write(&fifo, &bytes[..bytes.len() / 2]).expect("half a table");
        let tables_before = last
            .keys()
            .filter(|k| !is_image(k) && !k.ends_with(PARTIAL))
            .count();
        let (finals, partials) = check_left(&out, &reference, "after the kill in the tables");
        eprintln!(
            "{cmd:?}: killed inside the write of {table} (try {}), {tables_before} other tables written, {finals} files, {partials} temporaries",
            attempt + 1
        );
        fx.rerun_matches(cmd, &out, &reference, "after the kill in the tables");
        done = true;
        break;
    }
    assert!(done, "{cmd:?}: in 4 tries the tables kill was not reached");
    eprintln!("{cmd:?}: kills and reruns took {:?}", started.elapsed());
}

#[test]
fn killed_convert_kitti_raw_reruns_to_the_same_bytes() {
    killed_and_rerun(Cmd::KittiRaw);
}

#[test]
fn killed_convert_kitti_odometry_reruns_to_the_same_bytes() {
    killed_and_rerun(Cmd::KittiOdometry);
}

#[test]
fn killed_convert_nuscenes_reruns_to_the_same_bytes() {
    killed_and_rerun(Cmd::Nuscenes);
}

#[test]
fn killed_pairs_reruns_to_the_same_bytes() {
    killed_and_rerun(Cmd::Pairs);
}

#[test]
fn killed_labels_reruns_to_the_same_bytes() {
    killed_and_rerun(Cmd::Labels);
}

/// A tmpfs mounted for the test, unmounted when dropped (on failure too).
struct Mounted(PathBuf);

impl Drop for Mounted {
    fn drop(&mut self) {
        let ok = Command::new("umount")
            .arg(&self.0)
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            let _ = Command::new("umount").arg("-l").arg(&self.0).status();
        }
    }
}

/// Mounts a tmpfs with `options` at `dir`; where that is impossible the test is skipped
/// (with the reason printed), except on CI (`CI=true`), where it fails.
fn mount_tmpfs(dir: &Path, options: &str) -> Option<Mounted> {
    std::fs::create_dir_all(dir).expect("mkdir");
    let why = match Command::new("mount")
        .args(["-t", "tmpfs", "-o", options, "tmpfs"])
        .arg(dir)
        .output()
    {
        Ok(o) if o.status.success() => return Some(Mounted(dir.to_path_buf())),
        Ok(o) => String::from_utf8_lossy(&o.stderr).trim().to_string(),
        Err(e) => format!("cannot run mount: {e}"),
    };
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "cannot mount a tmpfs ({options}) at {}: {why}; CI must run this test",
        dir.display()
    );
    eprintln!(
        "SKIPPED: cannot mount a tmpfs ({options}) at {}: {why}",
        dir.display()
    );
    None
}

/// A failure as it must be: exit code 1, no panic, the OS reason (once) and a path of the
/// output named.
fn assert_fails_naming_a_path(cmd: Cmd, f: &Finished, out: &Path, reason: &str, reference: &Tree) {
    let err = &f.stderr;
    assert_eq!(f.status.code(), Some(1), "{cmd:?}: {err}");
    assert!(!err.contains("panicked"), "{cmd:?} panicked: {err}");
    assert_eq!(
        err.matches(reason).count(),
        1,
        "{cmd:?}: `{reason}` once in: {err}"
    );
    let named = reference
        .keys()
        .any(|k| err.contains(&out.join(k).display().to_string()));
    assert!(
        named,
        "{cmd:?}: the error names no file of {}: {err}",
        out.display()
    );
}

#[test]
fn an_output_under_a_regular_file_or_on_a_read_only_mount_fails_naming_the_path() {
    let fx = synth();
    let dir = tempfile::tempdir().expect("tmp");
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"not a folder").expect("write");
    for cmd in ALL {
        let reference = fx.reference(cmd);
        let out = file.join("out");
        let f = fx.run(cmd, &out);
        assert_fails_naming_a_path(cmd, &f, &out, "Not a directory", &reference);
        assert_eq!(std::fs::read(&file).expect("read"), b"not a folder");
    }
    // Permission bits do not stop root: a read-only file system does.
    let ro = dir.path().join("ro");
    let Some(_mounted) = mount_tmpfs(&ro, "ro,size=1m") else {
        return;
    };
    for cmd in ALL {
        let reference = fx.reference(cmd);
        let out = ro.join(format!("{cmd:?}"));
        let f = fx.run(cmd, &out);
        assert_fails_naming_a_path(cmd, &f, &out, "Read-only file system", &reference);
        assert!(tree(&ro).is_empty(), "{cmd:?} wrote on a read-only mount");
    }
}

#[test]
fn a_full_disk_fails_naming_the_path_and_leaves_nothing_half_written() {
    let fx = synth();
    let dir = tempfile::tempdir().expect("tmp");
    for cmd in ALL {
        let reference = fx.reference(cmd);
        let files = reference
            .values()
            .filter(|n| matches!(n, Node::File(_)))
            .count();
        // Half the pages the output needs: the disk fills up in the middle of the run.
        let pages: u64 = reference
            .values()
            .filter_map(|n| match n {
                Node::File(b) => Some((b.len() as u64).div_ceil(4096)),
                _ => None,
            })
            .sum();
        let mnt = dir.path().join(format!("full-{cmd:?}"));
        let Some(mounted) = mount_tmpfs(&mnt, &format!("size={}k", (pages / 2).max(4) * 4)) else {
            return;
        };
        let out = mnt.join("out");
        let f = fx.run(cmd, &out);
        assert_fails_naming_a_path(cmd, &f, &out, "No space left on device", &reference);
        let (finals, partials) = check_left(&out, &reference, "on a full disk");
        assert!(
            finals > 0 && finals < files,
            "{cmd:?}: the disk filled up mid-way ({finals} of {files} files written)"
        );
        assert_eq!(partials, 0, "{cmd:?}: a failed write removes its temporary");
        eprintln!(
            "{cmd:?}: full disk after {finals} of {files} files: {}",
            f.stderr.trim()
        );
        drop(mounted);
    }
}
