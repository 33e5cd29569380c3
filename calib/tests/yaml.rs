//! The calibration YAML: round trips, the example manifest, precise errors.

use irispath_calib::{read_yaml, write_yaml, CalibError, Calibration, CameraModel, Distortion};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

const EXAMPLE: &str = include_str!("../../manifests/example-calibration.yaml");

/// A small deterministic generator (64-bit LCG) for awkward numbers.
struct Numbers(u64);

impl Numbers {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let unit = (self.0 >> 11) as f64 / (1u64 << 53) as f64;
        // Mix magnitudes from 1e-9 to 1e3, both signs.
        let exponent = ((self.0 >> 3) % 13) as i32 - 9;
        (unit - 0.5) * 10f64.powi(exponent)
    }
}

fn awkward_calibration() -> Calibration {
    let mut n = Numbers(7);
    let mut cal = Calibration::new("rig with \"quotes\", spaces: and colons");
    let frames = [
        "base_link",
        "yes",
        "1.5",
        "cam optical",
        "/slashed",
        "ünïcode",
        "null",
        "tab\tnew\nline\u{85}",
        "- dash",
        "#hash",
    ];
    for pair in frames.windows(2) {
        let q = Quaternion::new(n.next(), n.next(), n.next(), n.next());
        let pose = Isometry3::from_parts(
            Translation3::new(n.next(), n.next(), n.next()),
            UnitQuaternion::from_quaternion(q),
        );
        cal.graph.insert(pair[0], pair[1], pose);
    }
    let k = |n: &mut Numbers| {
        [
            600.0 + n.next().abs(),
            n.next(),
            320.0 + n.next(),
            0.0,
            600.0 + n.next().abs(),
            240.0 + n.next(),
            0.0,
            0.0,
            1.0,
        ]
    };
    let distortions = [
        Distortion::PlumbBob {
            k1: n.next(),
            k2: n.next(),
            p1: n.next(),
            p2: n.next(),
            k3: n.next(),
        },
        Distortion::Equidistant {
            k1: n.next(),
            k2: n.next(),
            k3: n.next(),
            k4: n.next(),
        },
        Distortion::None,
    ];
    for (i, d) in distortions.into_iter().enumerate() {
        let frame = ["cam optical", "yes", "true"][i];
        let camera = CameraModel::from_k(640 + i as u32, 480, &k(&mut n), d).expect("camera");
        cal.cameras.insert(frame.to_owned(), camera);
    }
    cal
}

#[test]
fn round_trip_keeps_every_number() {
    let cal = awkward_calibration();
    let text = write_yaml(&cal);
    let back = read_yaml(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert!(back.approx_eq(&cal, 1e-12), "{text}");
    // Numbers are written in their shortest exact form: a second trip is byte-identical.
    assert_eq!(write_yaml(&back), text);
}

#[test]
fn an_empty_calibration_round_trips() {
    let cal = Calibration::new("empty");
    let text = write_yaml(&cal);
    assert!(
        text.contains("transforms: []") && text.contains("cameras: {}"),
        "{text}"
    );
    assert_eq!(read_yaml(&text).expect("read"), cal);
}

#[test]
fn the_example_manifest_reads_and_composes() {
    let cal = read_yaml(EXAMPLE).expect("example");
    assert_eq!(cal.source, "copernicus-synthetic");
    assert_eq!(
        cal.cameras.keys().collect::<Vec<_>>(),
        ["ir_camera_optical", "rgb_camera_optical"]
    );
    // The RGB camera: pitched 28 degrees down, then optical axes (z forward, x right, y down).
    let rgb = cal
        .graph
        .pose("rgb_camera_optical", "base_link")
        .expect("rgb in base_link");
    let forward = rgb.rotation * Vector3::z();
    let pitch = 28f64.to_radians();
    assert!((forward - Vector3::new(pitch.cos(), 0.0, -pitch.sin())).norm() < 1e-12);
    assert!((rgb.rotation * Vector3::x() + Vector3::y()).norm() < 1e-12);
    // Both spellings of the optical rotation agree.
    let ir_link = cal
        .graph
        .pose("ir_camera_optical", "ir_camera_link")
        .expect("ir");
    let rgb_link = cal
        .graph
        .pose("rgb_camera_optical", "rgb_camera_link")
        .expect("rgb");
    assert!(ir_link.rotation.angle_to(&rgb_link.rotation) < 1e-12);
    // The paper's RGB-IR offset (x 7 cm, y 36 cm, z -13 cm in base_link axes).
    let ir = cal
        .graph
        .pose("ir_camera_optical", "base_link")
        .expect("ir");
    let offset = rgb.translation.vector - ir.translation.vector;
    assert!((offset - Vector3::new(0.07, 0.36, -0.13)).norm() < 1e-12);
}

#[test]
fn rpy_is_roll_about_x_then_pitch_about_y_then_yaw_about_z() {
    let text = "rig: r\ntransforms:\n  - {parent: a, child: b, translation: [0, 0, 0], rpy_deg: [0, 0, 90]}\n";
    let cal = read_yaml(text).expect("read");
    let r = cal.graph.pose("b", "a").expect("pose").rotation;
    assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-12);
}

fn yaml_error(text: &str) -> String {
    match read_yaml(text) {
        Err(e @ CalibError::Yaml { .. }) => e.to_string(),
        other => panic!("expected a YAML error, got {other:?}"),
    }
}

const GOOD_TRANSFORM: &str =
    "  - {parent: a, child: b, translation: [0, 0, 0], rotation: [0, 0, 0, 1]}\n";

#[test]
fn a_missing_key_is_named() {
    let text = format!(
        "rig: r\ntransforms:\n{GOOD_TRANSFORM}  - {{parent: b, translation: [0, 0, 0], rotation: [0, 0, 0, 1]}}\n"
    );
    assert_eq!(
        yaml_error(&text),
        "calibration YAML: transforms[1].child: missing; expected the child frame name"
    );
    assert_eq!(
        yaml_error("transforms: []\n"),
        "calibration YAML: rig: missing; expected the rig name (a string)"
    );
    let text = "rig: r\ntransforms: []\ncameras:\n  c: {width: 10, height: 10, model: plumb_bob, K: [1, 0, 5, 0, 1, 5, 0, 0, 1]}\n";
    assert_eq!(
        yaml_error(text),
        "calibration YAML: cameras.c.D: missing; expected 5 numbers (k1 k2 p1 p2 k3)"
    );
}

#[test]
fn a_wrong_length_rotation_is_named() {
    let text = format!(
        "rig: r\ntransforms:\n{GOOD_TRANSFORM}  - {{parent: b, child: c, translation: [0, 0, 0], rotation: [0, 0, 1, 0]}}\n  - {{parent: c, child: d, translation: [0, 0, 0], rotation: [0, 0, 1]}}\n"
    );
    assert_eq!(
        yaml_error(&text),
        "calibration YAML: transforms[2].rotation: expected 4 numbers (x y z w), found 3"
    );
}

#[test]
fn a_non_unit_quaternion_is_refused_and_a_nearly_unit_one_normalised() {
    let text = "rig: r\ntransforms:\n  - {parent: a, child: b, translation: [0, 0, 0], rotation: [0, 0, 0, 1.1]}\n";
    let e = yaml_error(text);
    assert!(
        e.starts_with("calibration YAML: transforms[0].rotation: expected a unit quaternion (x y z w), found norm 1.1"),
        "{e}"
    );
    let text = "rig: r\ntransforms:\n  - {parent: a, child: b, translation: [0, 0, 0], rotation: [0, 0, 0.6, 0.8004]}\n";
    let cal = read_yaml(text).expect("within 1e-3");
    let q = cal.graph.edges()[0].child_in_parent.rotation;
    assert!((q.coords.norm() - 1.0).abs() < 1e-12);
}

#[test]
fn an_unknown_camera_model_is_named() {
    let text = "rig: r\ntransforms: []\ncameras:\n  ir:\n    width: 640\n    height: 512\n    model: kannala_brandt\n    K: [1, 0, 5, 0, 1, 5, 0, 0, 1]\n    D: [0, 0, 0, 0]\n";
    assert_eq!(
        yaml_error(text),
        "calibration YAML: cameras.ir.model: unknown camera model `kannala_brandt`; expected \
         plumb_bob, equidistant or none"
    );
}

#[test]
fn other_mistakes_are_named() {
    let cases = [
        (
            "rig: r\ntransforms:\n  - {parent: a, child: b, translation: [0, 0, 0], rotaton: [0, 0, 0, 1]}\n",
            "transforms[0].rotaton: unknown key",
        ),
        (
            "rig: r\ntransforms:\n  - {parent: a, child: b, translation: [0, 0, 0], rotation: [0, 0, 0, 1], rpy_deg: [0, 0, 0]}\n",
            "transforms[0]: give either rotation or rpy_deg, not both",
        ),
        (
            "rig: r\ntransforms:\n  - {parent: a, child: b, translation: [0, 0, 0]}\n",
            "transforms[0].rotation: missing",
        ),
        (
            "rig: r\ntransforms:\n  - {parent: a, child: b, translation: [0, 0, 0], rotation: [0, 0, 0, 1]}\n  - {parent: b, child: a, translation: [0, 0, 0], rotation: [0, 0, 0, 1]}\n",
            "transforms[1]: a transform between `b` and `a` is already given at transforms[0]",
        ),
        (
            "rig: r\ntransforms:\n  - {parent: a, child: a, translation: [0, 0, 0], rotation: [0, 0, 0, 1]}\n",
            "transforms[0]: parent and child are both `a`",
        ),
        (
            "rig: r\ntransforms:\n  - {parent: a, child: b, translation: [0, x, 0], rotation: [0, 0, 0, 1]}\n",
            "transforms[0].translation: expected 3 numbers (x y z, metres), item 1 is a string",
        ),
        (
            "rig: r\nversion: 2\ntransforms: []\n",
            "version: unsupported version",
        ),
        (
            "rig: r\ntransforms: []\ncameras:\n  c: {width: 10.5, height: 10, model: none, K: [1, 0, 5, 0, 1, 5, 0, 0, 1]}\n",
            "cameras.c.width: expected the image width in pixels (a whole number from 1 to 4294967295), found 10.5",
        ),
        (
            "rig: r\ntransforms: []\ncameras:\n  c: {width: 10, height: 10, model: none, K: [1, 0, 5, 0, 1, 5, 0, 0, 2]}\n",
            "cameras.c.K: bad intrinsics: K[8] must be 1",
        ),
        (
            "rig: r\ntransforms: []\ncameras:\n  c: {width: 10, height: 10, model: equidistant, K: [1, 0, 5, 0, 1, 5, 0, 0, 1], D: [0, 0, 0, 0, 0]}\n",
            "cameras.c.D: expected 4 numbers (k1 k2 k3 k4), found 5",
        ),
        ("- just\n- a list\n", "(top level): expected a mapping"),
    ];
    for (text, want) in cases {
        let e = yaml_error(text);
        assert!(e.contains(want), "{e}\n  should contain: {want}");
    }
}

#[test]
fn broken_yaml_is_a_syntax_error_with_a_location() {
    match read_yaml("rig: [unclosed\n") {
        Err(CalibError::YamlSyntax { message }) => assert!(message.contains("line"), "{message}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn truncated_files_give_errors_not_panics() {
    let text = write_yaml(&awkward_calibration());
    for end in (0..text.len()).filter(|&i| text.is_char_boundary(i)) {
        let _ = read_yaml(&text[..end]);
    }
    for end in (0..EXAMPLE.len()).filter(|&i| EXAMPLE.is_char_boundary(i)) {
        let _ = read_yaml(&EXAMPLE[..end]);
    }
}
