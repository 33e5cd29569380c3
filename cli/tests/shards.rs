//! Sharded releases through the CLI. `release plan --json`; a shard build killed with SIGKILL
//! leaves no part (and an older part whole), and a rerun completes it; and the whole thing on a
//! real Slurm cluster (one node on localhost, started by the test): `scripts/slurm/submit.sh`
//! submits three shards as an array job and a merge waiting on it; one shard is killed, which
//! leaves the merge waiting and no DIST; `submit.sh --array=1` rebuilds that shard, cancels the
//! waiting merge and merges into the bytes `release build` writes on one machine.
//!
//! The Slurm test needs root (apt installs slurmctld, slurmd, slurm-client and munge when they
//! are missing). It is skipped where Slurm cannot start, except with CI=true, where that fails.

#[path = "shards/slurm_cluster.rs"]
mod slurm_cluster;

use serde_json::Value;
use slurm_cluster::Cluster;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_irispath");

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("repo")
        .to_path_buf()
}

fn irispath(args: &[&str], dir: &Path) -> (i32, String, String) {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("irispath runs");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// Three synthetic runs (two day runs of one date, one night run) and a release.toml over them.
fn release(dir: &Path) -> PathBuf {
    for (name, seed, night) in [("a", "1", false), ("b", "2", true), ("c", "3", false)] {
        let d = dir.join("runs").join(name);
        std::fs::create_dir_all(&d).expect("mkdir");
        let mut args = vec!["synth", "run.bag", "--format", "ros1", "--seconds", "2"];
        args.extend(["--rgb-size", "320x240", "--seed", seed]);
        if night {
            args.push("--night");
        }
        let (code, _, err) = irispath(&args, &d);
        assert_eq!(code, 0, "synth: {err}");
        // Ids unique in the release: the synthetic ids name only day and night.
        let toml = d.join("run.run.toml");
        let text = std::fs::read_to_string(&toml).expect("run.toml");
        let text = text.replacen("id = \"synth-", &format!("id = \"{name}-synth-"), 1);
        std::fs::write(&toml, text).expect("write");
    }
    let manifest = dir.join("release.toml");
    std::fs::write(
        &manifest,
        "runs = [\"runs/*/run.run.toml\"]\n\n[release]\nname = \"slurm-test\"\nversion = \"1.0.0\"\n\
         description = \"Three synthetic drives built as shards\"\nlicense = \"CC-BY-4.0\"\n\
         url = \"https://example.org/irispath\"\ncreators = [{ name = \"A. Maintainer\", affiliation = \"Some Lab\" }]\n\
         date_published = 2026-12-16\n",
    )
    .expect("release.toml");
    manifest
}

/// Every file under `dir` with its bytes.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(d: &Path, base: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in std::fs::read_dir(d).expect("read_dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                walk(&p, base, out);
            } else {
                let rel = p.strip_prefix(base).expect("prefix").display().to_string();
                out.insert(rel, std::fs::read(&p).expect("read"));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

fn assert_same_tree(one: &Path, other: &Path) {
    let (a, b) = (tree(one), tree(other));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (k, v) in &a {
        assert!(v == &b[k], "{k} differs from the one-machine build");
    }
    assert!(a.contains_key("SHA256SUMS"), "{:?}", a.keys());
}

#[test]
fn plan_json_assigns_every_run_once_and_gives_empty_shards_beyond_the_runs() {
    let dir = tempfile::tempdir().expect("tmp");
    let manifest = release(dir.path());
    let m = manifest.display().to_string();
    let (code, out, err) = irispath(
        &["release", "plan", &m, "--shards", "5", "--json"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).expect("json");
    let shards = v["shards"].as_array().expect("shards");
    assert_eq!(shards.len(), 5);
    let mut ids = Vec::new();
    for (k, s) in shards.iter().enumerate() {
        assert_eq!(s["index"], k);
        let runs = s["runs"].as_array().expect("runs");
        let sum: u64 = runs
            .iter()
            .map(|r| r["bytes"].as_u64().expect("bytes"))
            .sum();
        assert_eq!(s["bytes"].as_u64(), Some(sum));
        for r in runs {
            let toml = r["run_toml"].as_str().expect("run_toml");
            let bag = dir.path().join(toml).with_file_name("run.bag");
            assert_eq!(
                r["bytes"].as_u64(),
                Some(std::fs::metadata(&bag).expect("bag").len())
            );
            ids.push(r["id"].as_str().expect("id").to_string());
        }
    }
    ids.sort();
    assert_eq!(ids, ["a-synth-day", "b-synth-night", "c-synth-day"]);
    assert_eq!(
        shards
            .iter()
            .filter(|s| s["runs"].as_array().is_some_and(Vec::is_empty))
            .count(),
        2
    );
    let (code, out, _) = irispath(&["release", "plan", &m, "--shards", "0"], dir.path());
    assert_eq!(code, 4);
    assert!(out.contains("--shards") && out.contains("from 1"), "{out}");
}

/// Waits for `cond` (polling every 2 ms) up to `limit`.
fn poll(limit: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let start = std::time::Instant::now();
    while start.elapsed() < limit {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    false
}

#[test]
fn a_killed_shard_build_leaves_no_part_and_a_rerun_completes_it() {
    let dir = tempfile::tempdir().expect("tmp");
    let w = dir.path();
    let m = release(w).display().to_string();
    let one = w.join("one");
    let (code, _, err) = irispath(
        &["release", "build", &m, "-o", &one.display().to_string()],
        w,
    );
    assert_eq!(code, 0, "{err}");
    let parts = w.join("dist.parts");
    let part = |k: usize| parts.join(format!("shard-{k}"));
    for k in 0..2 {
        let (code, _, err) = irispath(
            &[
                "release",
                "build",
                &m,
                "--shard",
                &format!("{k}/2"),
                "-o",
                &part(k).display().to_string(),
            ],
            w,
        );
        assert_eq!(code, 0, "{err}");
    }
    let old_record = std::fs::read(part(0).join("part.json")).expect("part.json");
    // Rebuild shard 0 over the complete part and kill it just before its part.json is written:
    // a FIFO at that name blocks the write (no reader comes), so the kill lands there for sure.
    let building = parts.join(".shard-0.building");
    let mut child = Command::new(BIN)
        .args([
            "--threads",
            "1",
            "release",
            "build",
            &m,
            "--shard",
            "0/2",
            "-o",
        ])
        .arg(part(0))
        .current_dir(w)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawn");
    let fifo = building.join("part.json");
    assert!(
        poll(Duration::from_secs(60), || building.join("runs").is_dir()),
        "the build stages its runs under {}",
        building.display()
    );
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success(), "mkfifo before the build reaches part.json");
    // The build blocks opening the FIFO once the runs are staged (the folder is still then).
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        child.try_wait().expect("wait").is_none(),
        "blocked at part.json"
    );
    child.kill().expect("kill");
    child.wait().expect("reaped");
    std::fs::remove_file(&fifo).expect("rm fifo");
    // The older part is untouched, and nothing but the building folder was added.
    assert_eq!(
        std::fs::read(part(0).join("part.json")).expect("old part"),
        old_record
    );
    assert!(building.is_dir() && !building.join("part.json").exists());
    // A merge given the building folder refuses it as no part.
    let b = building.display().to_string();
    let dist = w.join("dist").display().to_string();
    let (code, out, _) = irispath(
        &[
            "release",
            "merge",
            &b,
            &part(1).display().to_string(),
            "-o",
            &dist,
        ],
        w,
    );
    assert_eq!(code, 4, "{out}");
    assert!(out.contains("has no part.json"), "{out}");
    assert!(!w.join("dist/SHA256SUMS").exists());
    // A rerun completes it, leaves no building folder, and the merge gives the one-machine bytes.
    let (code, _, err) = irispath(
        &[
            "release",
            "build",
            &m,
            "--shard",
            "0/2",
            "-o",
            &part(0).display().to_string(),
        ],
        w,
    );
    assert_eq!(code, 0, "{err}");
    assert!(!building.exists());
    let (code, _, err) = irispath(
        &[
            "release",
            "merge",
            &part(0).display().to_string(),
            &part(1).display().to_string(),
            "-o",
            &dist,
        ],
        w,
    );
    assert_eq!(code, 0, "{err}");
    assert_same_tree(&one, &w.join("dist"));
}

#[test]
fn shards_on_slurm_merge_to_the_one_machine_release() {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let mut cluster = match Cluster::start() {
        Ok(c) => c,
        Err(why) if ci => panic!("CI=true: Slurm must start here: {why}"),
        Err(why) => {
            eprintln!("skipped: Slurm cannot start here: {why}");
            return;
        }
    };
    let work = tempfile::tempdir().expect("tmp");
    let w = work.path();
    let manifest = release(w);
    let m = manifest.display().to_string();

    let one = w.join("one");
    let (code, _, err) = irispath(
        &["release", "build", &m, "-o", &one.display().to_string()],
        w,
    );
    assert_eq!(code, 0, "one-machine build: {err}");

    // The binary the jobs run: it kills itself as shard 1 while the flag file exists.
    let flag = w.join("kill-shard-1");
    std::fs::write(&flag, "").expect("flag");
    // Shard 0 waits while this file exists: the array is certainly still running while the
    // test submits again.
    let hold = w.join("hold-shard-0");
    std::fs::write(&hold, "").expect("hold");
    let wrapper = w.join("irispath-flaky");
    std::fs::write(
        &wrapper,
        format!(
            "#!/bin/bash\nfor a in \"$@\"; do\n  if [ \"$a\" = 1/3 ] && [ -e '{}' ]; then echo 'shard 1 killed on purpose' >&2; kill -9 $$; fi\n  if [ \"$a\" = 0/3 ]; then while [ -e '{}' ]; do sleep 0.1; done; fi\ndone\nexec '{BIN}' \"$@\"\n",
            flag.display(),
            hold.display()
        ),
    )
    .expect("wrapper");
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    }
    let submit_sh = repo().join("scripts/slurm/submit.sh");
    let dist = w.join("out/dist");
    let parts = w.join("out/dist.parts");
    // Run from another folder: submit.sh makes every path absolute.
    let elsewhere = w.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).expect("mkdir");
    let conf = cluster.conf.clone();
    let submit = |extra: &[&str]| -> std::process::Output {
        Command::new("bash")
            .env("SLURM_CONF", &conf)
            .arg(&submit_sh)
            .args(["../release.toml", "3", "../out/dist"])
            .args(extra)
            .env("IRISPATH", &wrapper)
            .current_dir(&elsewhere)
            .output()
            .expect("submit.sh")
    };
    let submit_with = |extra: &[&str]| -> String {
        let o = submit(extra);
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            o.status.success(),
            "submit.sh: {out}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        out
    };
    let job = |out: &str, what: &str| -> String {
        let tail = out
            .split(what)
            .nth(1)
            .unwrap_or_else(|| panic!("{what} in {out}"));
        tail.split_whitespace()
            .next()
            .expect("id")
            .trim_end_matches(',')
            .to_string()
    };

    let first = submit_with(&[]);
    let merge1 = job(&first, "merge: job");
    // A second submission while the array runs would build shards twice at once: refused.
    let again = submit(&["--array=1"]);
    assert_eq!(again.status.code(), Some(3));
    let why = String::from_utf8_lossy(&again.stderr);
    assert!(why.contains("still has shards queued or running"), "{why}");
    std::fs::remove_file(&hold).expect("rm hold");
    // Shards 0 and 2 finish, shard 1 is killed: the merge waits on a dependency that can never
    // be satisfied, and nothing that looks like a release exists.
    cluster
        .wait("the shards to end", Duration::from_secs(300), |c| {
            let q = c.queue();
            q.len() == 1 && q[0].contains("DependencyNeverSatisfied")
        })
        .unwrap_or_else(|e| panic!("{e}\nqueue: {:?}", cluster.queue()));
    assert_eq!(cluster.job_state(&merge1), "PENDING");
    assert!(
        !dist.join("SHA256SUMS").exists(),
        "no DIST that looks complete"
    );
    for k in [0, 2] {
        assert!(
            parts.join(format!("shard-{k}/part.json")).is_file(),
            "part {k}"
        );
    }
    assert!(!parts.join("shard-1").exists());
    let logs: Vec<String> = std::fs::read_dir(parts.join("logs"))
        .expect("logs")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        logs.iter().filter(|l| l.starts_with("shard-")).count(),
        3,
        "{logs:?}"
    );
    let killed_log = logs
        .iter()
        .find(|l| l.starts_with("shard-1-"))
        .expect("log of shard 1");
    let text = std::fs::read_to_string(parts.join("logs").join(killed_log)).expect("log");
    assert!(text.contains("killed on purpose"), "{text}");

    // By hand, a merge of what is there is refused, naming the missing shard.
    let p = |k: usize| parts.join(format!("shard-{k}")).display().to_string();
    let tmp_dist = w.join("by-hand").display().to_string();
    let (code, out, _) = irispath(&["release", "merge", &p(0), &p(2), "-o", &tmp_dist], w);
    assert_eq!(code, 4, "{out}");
    assert!(out.contains("shard 1/3 is not given"), "{out}");

    // Resubmitting shard 1 completes the release and cancels the merge left waiting.
    std::fs::remove_file(&flag).expect("rm flag");
    let second = submit_with(&["--array=1"]);
    assert!(
        second.contains(&format!("cancelled merge job {merge1}")),
        "{second}"
    );
    let merge2 = job(&second, "merge: job");
    cluster
        .wait(
            "the resubmitted shard and merge",
            Duration::from_secs(300),
            |c| c.queue().is_empty(),
        )
        .unwrap_or_else(|e| panic!("{e}\nqueue: {:?}", cluster.queue()));
    assert_eq!(cluster.job_state(&merge1), "CANCELLED");
    assert_eq!(
        cluster.job_state(&merge2),
        "COMPLETED",
        "{}",
        std::fs::read_to_string(parts.join(format!("logs/merge-{merge2}.out"))).unwrap_or_default()
    );
    assert_same_tree(&one, &dist);
    let sums = Command::new("sha256sum")
        .args(["-c", "SHA256SUMS"])
        .current_dir(&dist)
        .output()
        .expect("sha256sum");
    assert!(sums.status.success());
}
