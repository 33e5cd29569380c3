//! The shared folders are gone once their process has ended: on success, on a failed test
//! (libtest exits 101) and, by the next process, after a kill.
//!
//! Each case runs this test binary again as a child, which takes the `child` test below.

use irispath_testdirs::SharedDir;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const MODE: &str = "IRISPATH_TESTDIRS_CHILD";
const BASE: &str = "IRISPATH_TESTDIRS_BASE";

/// What the child does when this binary is run as one: makes a shared folder in the base it is
/// given, writes a file in it, prints its path, then ends as `MODE` says.
#[test]
fn child() {
    let Ok(mode) = std::env::var(MODE) else {
        return;
    };
    let base = PathBuf::from(std::env::var(BASE).expect("base"));
    let dir = SharedDir::new_in(&base).expect("shared dir");
    std::fs::write(dir.path().join("fixture.bin"), [7u8; 4096]).expect("write");
    println!("DIR {}", dir.path().display());
    match mode.as_str() {
        "pass" => {}
        "fail" => panic!("the child fails on purpose"),
        // Long enough to be killed; short enough not to linger if the parent fails first.
        _ => std::thread::sleep(std::time::Duration::from_secs(60)),
    }
}

fn child_command(mode: &str, base: &Path) -> Command {
    let mut c = Command::new(std::env::current_exe().expect("exe"));
    c.args(["--exact", "child", "--nocapture", "--test-threads", "1"])
        .env(MODE, mode)
        .env(BASE, base)
        .stdout(Stdio::piped())
        .stderr(Stdio::null());
    c
}

/// The path the child printed.
fn printed_dir(out: impl std::io::Read) -> PathBuf {
    for line in BufReader::new(out).lines() {
        let line = line.expect("line");
        // libtest prints the test's name first, on the same line.
        if let Some((_, p)) = line.split_once("DIR ") {
            return PathBuf::from(p);
        }
    }
    panic!("the child printed no folder");
}

fn ended_child(mode: &str) -> (PathBuf, Option<i32>) {
    let base = tempfile::tempdir().expect("tmp");
    let out = child_command(mode, base.path()).output().expect("child");
    let dir = printed_dir(&out.stdout[..]);
    assert!(dir.starts_with(base.path()), "{}", dir.display());
    assert!(!dir.exists(), "{mode}: {} was left behind", dir.display());
    (dir, out.status.code())
}

#[test]
fn the_folder_is_removed_when_the_tests_pass() {
    let (_, code) = ended_child("pass");
    assert_eq!(code, Some(0));
}

#[test]
fn the_folder_is_removed_when_a_test_fails() {
    let (_, code) = ended_child("fail");
    assert_eq!(code, Some(101));
}

#[cfg(target_os = "linux")]
#[test]
fn a_killed_processs_folder_is_removed_by_the_next_one() {
    let base = tempfile::tempdir().expect("tmp");
    let mut child = child_command("hang", base.path()).spawn().expect("child");
    let dir = printed_dir(child.stdout.take().expect("stdout"));
    assert!(dir.join("fixture.bin").is_file());
    child.kill().expect("kill");
    child.wait().expect("wait");
    assert!(dir.exists(), "a killed process runs no handler");
    // A folder of another name in the same base is not touched.
    let other = base.path().join("irispath-test-notapid-x");
    std::fs::create_dir(&other).expect("other");
    let mine = SharedDir::new_in(base.path()).expect("shared dir");
    assert!(
        !dir.exists(),
        "{} outlived its killed process",
        dir.display()
    );
    assert!(other.is_dir() && mine.path().is_dir());
}
