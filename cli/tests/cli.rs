//! The `irispath` binary: output shapes, exit codes and error messages.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/corpus/real")
}

fn irispath(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_irispath"))
        .args(args)
        .output()
        .expect("runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn inspect_json_has_the_documented_shape() {
    let bag = corpus().join("rosbag.js/example.bag");
    let o = irispath(&["inspect", "--json", "--verify", bag.to_str().expect("utf8")]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    let topics = v["topics"].as_array().expect("topics");
    assert_eq!(topics.len(), 9);
    let tf = topics
        .iter()
        .find(|t| t["topic"] == "/tf_static")
        .expect("/tf_static");
    for key in [
        "topic",
        "type",
        "count",
        "first_ns",
        "last_ns",
        "bytes",
        "rate_hz",
        "role",
        "decode_errors",
    ] {
        assert!(tf.get(key).is_some(), "missing {key}: {tf}");
    }
    assert_eq!(
        tf["type"], "tf2_msgs/msg/TFMessage",
        "types are written the ROS2 way"
    );
    assert_eq!(tf["role"], "tf");
    assert_eq!(tf["decode_errors"], 0);
    let pose = topics
        .iter()
        .find(|t| t["topic"] == "/turtle1/pose")
        .expect("pose");
    assert_eq!(pose["count"], 1344);
    let rate = pose["rate_hz"].as_f64().expect("rate");
    assert!((rate - 62.5).abs() < 0.1, "{rate}");
    assert_eq!(v["start_ns"], 1_396_293_887_844_783_943u64);
    assert_eq!(v["files"][0]["format"], "ros1");
}

#[test]
fn cat_prints_json_lines_with_base64_and_times() {
    let bag = corpus().join("fiducials/aruco_detect/test/aruco_marker.bag");
    let o = irispath(&[
        "cat",
        bag.to_str().expect("utf8"),
        "--topic",
        "/raspicam_node/image/compressed",
        "--limit",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1);
    let m: serde_json::Value = serde_json::from_str(lines[0]).expect("JSON");
    assert_eq!(m["format"], "jpg");
    let data = m["data"].as_str().expect("uint8[] as base64");
    assert!(
        data.starts_with("/9j/"),
        "a JPEG starts with FF D8 FF: {}",
        &data[..8]
    );
    assert!(m["header"]["stamp"]["sec"].is_u64() && m["header"]["stamp"]["nanosec"].is_u64());
    assert!(m["log_time_ns"].is_u64());
    // Field order is the definition's.
    let keys: Vec<&str> = lines[0]
        .trim_start_matches('{')
        .split("\":")
        .map(|k| k.rsplit('"').next().unwrap_or(""))
        .take(3)
        .collect();
    assert_eq!(keys[0], "header", "{keys:?}");
}

#[test]
fn unknown_topic_and_bad_arguments() {
    let bag = corpus().join("rosbag.js/example.bag");
    let o = irispath(&["cat", bag.to_str().expect("utf8"), "--topic", "/nope"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no topic `/nope`") && stderr(&o).contains("/turtle1/pose"),
        "{}",
        stderr(&o)
    );
    let o = irispath(&["inspect"]);
    assert_eq!(o.status.code(), Some(2), "clap's usage error");
    let o = irispath(&["synth", "x.bag", "--format", "ros3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("ros1-bz2"), "{}", stderr(&o));
}

#[test]
fn missing_file_and_damage_give_errors_and_salvage_exit_code() {
    let o = irispath(&["inspect", "/nonexistent/run.bag"]);
    assert_eq!(o.status.code(), Some(1));
    // The path and the operating system's reason, once.
    assert_eq!(
        stderr(&o).trim_end(),
        "error: /nonexistent/run.bag: No such file or directory (os error 2)"
    );

    let dir = tempfile::tempdir().expect("tmp");
    let bytes = std::fs::read(corpus().join("rosbag.js/example.bag")).expect("read");
    let cut = dir.path().join("cut.bag");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    let o = irispath(&["inspect", "--verify", cut.to_str().expect("utf8")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("cut.bag: byte") && stderr(&o).contains("truncated"),
        "{}",
        stderr(&o)
    );
    let o = irispath(&[
        "inspect",
        "--verify",
        "--salvage",
        cut.to_str().expect("utf8"),
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("lost 1 damaged part(s)"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn verify_failures_exit_with_four() {
    // The db3 without definitions holds a custom type irispath has no definition for.
    let db3 =
        corpus().join("fiducials/fiducial_slam/test/aruco_transforms_db3/aruco_transforms.db3");
    let o = irispath(&["inspect", "--verify", db3.to_str().expect("utf8")]);
    assert_eq!(o.status.code(), Some(4), "{}", stdout(&o));
    assert!(
        stdout(&o).contains("no definition for fiducial_msgs/msg/FiducialTransformArray"),
        "{}",
        stdout(&o)
    );
    // Without --verify nothing is decoded, so nothing fails.
    let o = irispath(&["inspect", db3.to_str().expect("utf8")]);
    assert_eq!(o.status.code(), Some(0));
}

#[test]
fn msg_path_supplies_missing_definitions() {
    let dir = tempfile::tempdir().expect("tmp");
    let pkg = dir.path().join("fiducial_msgs/msg");
    std::fs::create_dir_all(&pkg).expect("mkdir");
    std::fs::write(
        pkg.join("FiducialTransformArray.msg"),
        "std_msgs/Header header\nint32 image_seq\nFiducialTransform[] transforms\n",
    )
    .expect("write");
    std::fs::write(
        pkg.join("FiducialTransform.msg"),
        "int32 fiducial_id\ngeometry_msgs/Transform transform\nfloat64 image_error\nfloat64 object_error\nfloat64 fiducial_area\n",
    )
    .expect("write");
    let db3 =
        corpus().join("fiducials/fiducial_slam/test/aruco_transforms_db3/aruco_transforms.db3");
    let o = irispath(&[
        "inspect",
        "--verify",
        "--msg-path",
        dir.path().to_str().expect("utf8"),
        db3.to_str().expect("utf8"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
}

#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_the_output_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    // `irispath calib show | head -0`: the reader is gone before the first line is written.
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_irispath"))
        .args(["calib", "show"])
        .stdout(writer)
        .output()
        .expect("irispath runs");
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    // Killed by SIGPIPE (13 on Linux and the BSDs), as `cat` or `grep` would be.
    assert_eq!(out.status.signal(), Some(13), "{:?} {err}", out.status);
}
