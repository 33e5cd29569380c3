//! `irispath calib`: show and convert, the notes on what a format cannot carry, pykitti on
//! the KITTI files written, and the exact errors of bad input.

use irispath_calib::formats::convert::read;
use irispath_calib::{reference, Format};
use std::path::PathBuf;
use std::process::Command;

mod common;

use common::{irispath_in as irispath, text};

fn scratch(name: &str) -> PathBuf {
    common::scratch_in("cli-calib", name)
}

#[test]
fn show_prints_the_bundled_tree_from_any_folder() {
    let dir = scratch("show");
    let o = irispath(&["calib", "show"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    for line in [
        "calibration: copernicus-reference (13 frames, 12 transforms, 4 cameras)\nbase_link\n",
        "\n  livox_mid360: xyz [0.32 0 0.52] m, rpy [0 30 0] deg\n",
        "\n    ir_camera_optical: xyz [0 0 0] m, rpy [-90 0 -90] deg\n      (optical frame convention (REP 103), 2024-03-01; sigma xyz [0 0 0] m, rpy [0 0 0] deg)\n",
        "\n  rgb_camera_optical: 2048x1536 plumb_bob fx 1462.4 fy 1462.4 cx 1031.2 cy 761.9 D [-0.085 0.062 0.0006 -0.0004 -0.011]\n",
        "\n  zed_right_camera_optical: 1280x720 none fx 528.4 fy 528.4 cx 638.7 cy 359.9\n",
    ] {
        assert!(out.contains(line), "{line:?} not in\n{out}");
    }
}

#[test]
fn convert_to_every_format_and_back() {
    let dir = scratch("convert");
    let cal = reference().expect("reference");
    for (format, out) in [
        ("yaml", "cal.yaml"),
        ("kitti", "kitti"),
        ("kalibr", "camchain.yaml"),
        ("ros", "ros"),
        ("urdf", "rig.urdf"),
    ] {
        let o = irispath(
            &["calib", "convert", "reference", "-o", out, "--to", format],
            &dir,
        );
        assert_eq!(o.status.code(), Some(0), "{format}: {}", text(&o.stderr));
        let notes = text(&o.stderr);
        match format {
            "yaml" => assert_eq!(notes, ""),
            "urdf" => assert!(
                notes.contains("note: urdf: the intrinsics of 4 cameras"),
                "{notes}"
            ),
            "kitti" => assert!(
                notes.contains("note: kitti: frame names are not carried"),
                "{notes}"
            ),
            "kalibr" => assert!(
                notes.contains("note: kalibr: k3 = -0.02 of `ir_camera_optical`"),
                "{notes}"
            ),
            _ => assert!(
                notes.contains("note: ros: the provenance of 12 transforms"),
                "{notes}"
            ),
        }
        // Back to our YAML, the format detected.
        let back = format!("{format}-back.yaml");
        let o = irispath(
            &["calib", "convert", out, "-o", &back, "--to", "yaml"],
            &dir,
        );
        assert_eq!(
            o.status.code(),
            Some(0),
            "{format} back: {}",
            text(&o.stderr)
        );
        let b = read(&dir.join(&back), Format::Yaml).expect("back");
        // Frames that kept their names keep their poses.
        let p = b.graph.frames();
        for x in &p {
            for y in &p {
                if let (Ok(a), Ok(c)) = (cal.graph.pose(x, y), b.graph.pose(x, y)) {
                    assert!(
                        (a.translation.vector - c.translation.vector).norm() < 1e-9,
                        "{format}: {x} in {y}"
                    );
                    assert!(
                        a.rotation.angle_to(&c.rotation) < 1e-9,
                        "{format}: {x} in {y}"
                    );
                }
            }
        }
    }
    assert!(dir.join("ros/static_transforms.yaml").is_file());
    assert!(dir.join("ros/rgb_camera_optical.yaml").is_file());
    assert!(dir.join("kitti/calib_imu_to_velo.txt").is_file());
}

/// pykitti's own loader (`raw._load_calib`, what `pykitti.raw` runs) reads the files we
/// write: cam00's K, T_cam0_velo and T_velo_imu are the reference's.
#[test]
fn pykitti_reads_the_kitti_files() {
    let dir = scratch("pykitti");
    let o = irispath(
        &[
            "calib",
            "convert",
            "reference",
            "-o",
            "kitti",
            "--to",
            "kitti",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let script = "import sys, json, pykitti\n\
        d = pykitti.raw.__new__(pykitti.raw)\n\
        d.calib_path = sys.argv[1]\n\
        d._load_calib()\n\
        c = d.calib\n\
        print(json.dumps({'K_cam0': c.K_cam0.tolist(), 'T_cam0_velo': c.T_cam0_velo.tolist(), 'T_velo_imu': c.T_velo_imu.tolist()}))\n";
    let out = Command::new(common::python())
        .args(["-c", script])
        .arg(dir.join("kitti"))
        .output()
        .expect("python");
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let cal = reference().expect("reference");
    let m = |key: &str, r: usize, c: usize| v[key][r][c].as_f64().expect("number");
    let k = cal.cameras["ir_camera_optical"].k();
    let velo = cal
        .graph
        .pose("velodyne", "ir_camera_optical")
        .expect("pose")
        .to_homogeneous();
    let imu = cal
        .graph
        .pose("imu_link", "velodyne")
        .expect("pose")
        .to_homogeneous();
    for r in 0..3 {
        for c in 0..3 {
            assert!((m("K_cam0", r, c) - k[(r, c)]).abs() < 1e-9, "K {r} {c}");
        }
        for c in 0..4 {
            assert!(
                (m("T_cam0_velo", r, c) - velo[(r, c)]).abs() < 1e-9,
                "T_cam0_velo {r} {c}"
            );
            assert!(
                (m("T_velo_imu", r, c) - imu[(r, c)]).abs() < 1e-9,
                "T_velo_imu {r} {c}"
            );
        }
    }
}

#[test]
fn bad_input_is_named() {
    let dir = scratch("errors");
    let run = |args: &[&str]| {
        let o = irispath(args, &dir);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        text(&o.stderr)
    };
    assert_eq!(
        run(&["calib", "show", "absent.yaml"]),
        "error: absent.yaml: No such file or directory (os error 2)\n"
    );
    std::fs::write(dir.join("odd.yaml"), "hello: world\n").expect("write");
    assert_eq!(
        run(&["calib", "show", "odd.yaml"]),
        "error: odd.yaml: cannot tell the calibration format (no key of a known format at the top level); give --from\n"
    );
    assert_eq!(
        run(&["calib", "show", "odd.yaml", "--from", "yaml"]),
        "error: odd.yaml: calibration YAML: 3 problems:\n  (top level): \"rig\" is a required property\n  (top level): \"transforms\" is a required property\n  (top level): Additional properties are not allowed ('hello' was unexpected)\n"
    );
    std::fs::write(dir.join("camchain.yaml"), "cam0:\n  camera_model: omni\n").expect("write");
    assert_eq!(
        run(&["calib", "convert", "camchain.yaml", "-o", "x.yaml", "--to", "yaml"]),
        "error: camchain.yaml: Kalibr camchain: cam0.camera_model: unsupported camera model `omni`; expected pinhole\n"
    );
    // URDF cannot be written to KITTI: it has no cameras.
    std::fs::write(dir.join("r.urdf"), "<robot name=\"r\"><joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"velodyne\"/></joint></robot>\n").expect("write");
    assert_eq!(
        run(&["calib", "convert", "r.urdf", "-o", "k", "--to", "kitti"]),
        "error: converting r.urdf to kitti: cannot write KITTI calibration: no camera (KITTI's cam00 is the reference of every pose)\n"
    );
}
