//! The extrinsic graph: composition, inversion, shortest paths, replacement, errors.

mod common;

use common::pose;
use irispath_calib::{CalibError, ExtrinsicGraph};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

fn assert_close(a: &Isometry3<f64>, b: &Isometry3<f64>, tolerance: f64) {
    let d = a.inverse() * b;
    assert!(
        d.translation.vector.norm() < tolerance && d.rotation.angle() < tolerance,
        "{a:?} vs {b:?}"
    );
}

/// base_link -> imu; base_link -> cam_link -> cam_optical; velodyne -> base_link (reversed).
fn rig() -> ExtrinsicGraph {
    let mut g = ExtrinsicGraph::new();
    g.insert("base_link", "imu", pose([0.05, 0.0, 0.12], [0.0, 0.0, 0.0]));
    g.insert(
        "base_link",
        "cam_link",
        pose([0.45, -0.18, 0.7], [0.0, 12.0, 0.0]),
    );
    g.insert(
        "cam_link",
        "cam_optical",
        pose([0.0, 0.0, 0.0], [-90.0, 0.0, -90.0]),
    );
    g.insert(
        "velodyne",
        "base_link",
        pose([0.0, 0.0, -1.1], [0.0, 0.0, 3.0]),
    );
    g
}

#[test]
fn composes_along_a_chain() {
    let g = rig();
    let want = pose([0.45, -0.18, 0.7], [0.0, 12.0, 0.0]) * pose([0.0; 3], [-90.0, 0.0, -90.0]);
    let got = g.pose("cam_optical", "base_link").expect("pose");
    assert_close(&got, &want, 1e-15);
    // A point on the optical axis 1 m ahead lands in front of the camera, below it.
    let p = got * Point3::new(0.0, 0.0, 1.0);
    assert!(p.x > 1.0 && p.z < 0.7);
    // Through an edge walked child -> parent.
    let velo = g.pose("cam_optical", "velodyne").expect("pose");
    let want = pose([0.0, 0.0, -1.1], [0.0, 0.0, 3.0]) * want;
    assert_close(&velo, &want, 1e-15);
}

#[test]
fn every_pose_times_its_reverse_is_the_identity() {
    let g = rig();
    let frames = g.frames();
    for a in &frames {
        for b in &frames {
            let ab = g.pose(a, b).expect("ab");
            let ba = g.pose(b, a).expect("ba");
            let id = ab * ba;
            assert!(
                id.translation.vector.norm() < 1e-12 && id.rotation.angle() < 1e-12,
                "{a} {b}"
            );
        }
        assert_eq!(g.pose(a, a).expect("self"), Isometry3::identity());
    }
}

#[test]
fn frames_are_sorted() {
    assert_eq!(
        rig().frames(),
        ["base_link", "cam_link", "cam_optical", "imu", "velodyne"]
    );
}

#[test]
fn the_shortest_path_is_taken() {
    // a - b - c - d, plus a direct a - d edge that disagrees with the chain.
    let mut g = ExtrinsicGraph::new();
    let step = pose([1.0, 0.0, 0.0], [0.0, 0.0, 10.0]);
    g.insert("a", "b", step);
    g.insert("b", "c", step);
    g.insert("c", "d", step);
    let direct = pose([5.0, 5.0, 5.0], [0.0, 0.0, 0.0]);
    g.insert("a", "d", direct);
    assert_close(&g.pose("d", "a").expect("pose"), &direct, 1e-15);
    assert_close(&g.pose("c", "a").expect("pose"), &(step * step), 1e-15);
}

#[test]
fn ties_are_broken_by_name_not_insertion_order() {
    // Two equally short paths a -> x -> z and a -> y -> z that disagree.
    let build = |order: &[usize]| {
        let edges = [
            ("a", "x", pose([1.0, 0.0, 0.0], [0.0; 3])),
            ("x", "z", pose([1.0, 0.0, 0.0], [0.0; 3])),
            ("a", "y", pose([0.0, 3.0, 0.0], [0.0; 3])),
            ("y", "z", pose([0.0, 3.0, 0.0], [0.0; 3])),
        ];
        let mut g = ExtrinsicGraph::new();
        for &i in order {
            g.insert(edges[i].0, edges[i].1, edges[i].2);
        }
        g
    };
    let p1 = build(&[0, 1, 2, 3]).pose("z", "a").expect("pose");
    let p2 = build(&[3, 2, 1, 0]).pose("z", "a").expect("pose");
    assert_eq!(p1, p2);
    // From `a`, neighbour `x` sorts before `y`.
    assert_close(&p1, &pose([2.0, 0.0, 0.0], [0.0; 3]), 1e-15);
}

#[test]
fn a_second_edge_between_two_frames_replaces_the_first() {
    let mut g = ExtrinsicGraph::new();
    g.insert("a", "b", pose([1.0, 0.0, 0.0], [0.0; 3]));
    g.insert("b", "c", pose([0.0, 1.0, 0.0], [0.0; 3]));
    // Same pair, other direction: replaces edge 0 in place.
    let newer = pose([0.0, 0.0, 7.0], [0.0, 0.0, 45.0]);
    g.insert("b", "a", newer);
    assert_eq!(g.edges().len(), 2);
    assert_eq!(
        (g.edges()[0].parent.as_str(), g.edges()[0].child.as_str()),
        ("b", "a")
    );
    assert_eq!(g.edges()[1].child, "c");
    assert_close(&g.pose("a", "b").expect("pose"), &newer, 1e-15);
}

#[test]
fn self_and_non_finite_transforms_are_refused() {
    let mut g = ExtrinsicGraph::new();
    assert_eq!(
        g.try_insert("a", "a", Isometry3::identity()),
        Err(CalibError::SelfEdge { frame: "a".into() })
    );
    let bad = Isometry3::from_parts(
        Translation3::from(Vector3::new(f64::NAN, 0.0, 0.0)),
        UnitQuaternion::identity(),
    );
    assert!(matches!(
        g.try_insert("a", "b", bad),
        Err(CalibError::NonFinitePose { .. })
    ));
    g.insert("a", "a", Isometry3::identity());
    assert!(g.edges().is_empty());
}

#[test]
fn no_link_names_both_frames_and_their_groups() {
    let mut g = ExtrinsicGraph::new();
    g.insert("base_link", "ir_camera_optical", Isometry3::identity());
    g.insert("base_link", "rgb_camera_optical", Isometry3::identity());
    g.insert("velodyne_mount", "velodyne", Isometry3::identity());
    let err = g
        .pose("ir_camera_optical", "velodyne")
        .expect_err("no link");
    assert_eq!(
        err.to_string(),
        "no chain of transforms from `ir_camera_optical` to `velodyne`: `ir_camera_optical` is \
         connected to [base_link, ir_camera_optical, rgb_camera_optical], `velodyne` to \
         [velodyne, velodyne_mount]; add a transform between the two groups"
    );
    assert!(matches!(err, CalibError::NoLink { .. }));
}

#[test]
fn unknown_frame_lists_the_known_frames() {
    let err = rig().pose("lidar", "base_link").expect_err("unknown");
    assert_eq!(
        err.to_string(),
        "unknown frame `lidar`; known frames: [base_link, cam_link, cam_optical, imu, velodyne]"
    );
    let err = rig()
        .pose("base_link", "map")
        .expect_err("unknown reference");
    assert!(matches!(err, CalibError::UnknownFrame { frame, .. } if frame == "map"));
}
