//! The calibration of seeded lab scenes against their truth: each camera's /tf_static is off
//! by 3 deg and 10 cm; the estimates must land within a few millimetres and tenths of a degree,
//! RGB-IR through the LiDAR too, and the calibration YAML must load as a run's calibration.

use irispath_calibrate::{
    calibrate, write_calibration_yaml, CalibrateOptions, CameraRole, PairSpec,
};
use irispath_converters::Run;
use irispath_ingest::writer::OutputFormat;
use irispath_ingest::OpenOptions;
use irispath_synth::lab::{write_lab_recording, LabConfig, LabTruth};
use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};
use std::path::{Path, PathBuf};

/// The benchmark's size (BENCHMARKS.md): 1024x768 RGB, 320x256 IR; smaller IR images
/// calibrate worse.
const RGB_SIZE: (u32, u32) = (1024, 768);

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("calibrate-lab")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch");
    d
}

fn iso(rows: &[[f64; 4]; 4]) -> Isometry3<f64> {
    let m = Matrix4::from_fn(|r, c| rows[r][c]);
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

/// The error of est against truth per axis of the camera frame, as the sigmas are given:
/// (translation m, rotation deg) of d with est = d truth.
fn axis_errors(est: &Isometry3<f64>, truth: &Isometry3<f64>) -> ([f64; 3], [f64; 3]) {
    let d = est * truth.inverse();
    let (t, w) = (d.translation.vector, d.rotation.scaled_axis());
    (
        [t.x, t.y, t.z],
        [w.x.to_degrees(), w.y.to_degrees(), w.z.to_degrees()],
    )
}

/// (cm, deg) of est against truth.
fn error(est: &Isometry3<f64>, truth: &Isometry3<f64>) -> (f64, f64) {
    let d = est * truth.inverse();
    (
        d.translation.vector.norm() * 100.0,
        d.rotation.angle().to_degrees(),
    )
}

fn lab_run(dir: &Path, seed: u64) -> (Run, LabTruth) {
    let cfg = LabConfig {
        seed,
        perturb_deg: 3.0,
        perturb_cm: 10.0,
        rgb_size: RGB_SIZE,
        seconds: 4.0,
    };
    let w = write_lab_recording(&cfg, &dir.join("lab.mcap"), OutputFormat::Mcap, &|_, _| {})
        .expect("lab run");
    let truth: LabTruth =
        serde_json::from_slice(&std::fs::read(&w.truth).expect("truth")).expect("truth json");
    (
        Run::open(&w.manifest, &OpenOptions::default()).expect("run"),
        truth,
    )
}

fn all_pairs() -> Vec<PairSpec> {
    ["ir:mid360", "rgb:mid360", "rgb:ir"]
        .iter()
        .map(|p| PairSpec::parse(p).expect("pair"))
        .collect()
}

#[test]
fn seeded_lab_scenes_calibrate_within_tolerance() {
    // The first seeds of the benchmark's 20 (no choosing), four-second runs as there.
    for seed in [1u64, 2] {
        let dir = scratch(&format!("seed{seed}"));
        let (run, truth) = lab_run(&dir, seed);
        let opts = CalibrateOptions {
            pairs: all_pairs(),
            ..CalibrateOptions::default()
        };
        let out = calibrate(&run, &opts, &|_, _| {}).expect("calibrates");
        assert_eq!(out.pairs.len(), 2);
        for p in &out.pairs {
            let (true_t, guess_t) = match p.camera {
                CameraRole::Rgb => (&truth.rgb_from_mid360, &truth.guess_rgb_from_mid360),
                CameraRole::Ir => (&truth.ir_from_mid360, &truth.guess_ir_from_mid360),
            };
            let (gt, gr) = error(&p.guess, &iso(true_t));
            assert!(
                (gt - 10.0).abs() < 1e-6 && (gr - 3.0).abs() < 1e-6,
                "guess off by {gt} cm {gr} deg"
            );
            let (dt, dr) = error(&p.guess, &iso(guess_t));
            assert!(
                dt < 1e-6 && dr < 1e-6,
                "the guess is not /tf_static's: {dt} cm {dr} deg"
            );
            let (t, r) = error(&p.estimate, &iso(true_t));
            assert!(
                t < 1.5 && r < 0.3,
                "seed {seed} {}: {t:.2} cm {r:.3} deg",
                p.camera.name()
            );
            assert!(p.residual_px < 1.5, "{}", p.residual_px);
            // The sigmas carry the rival basins' distance where the edges support one nearly
            // as well; on these scenes none does, and the sigmas are centimetres that cover the
            // error on every axis.
            assert!(
                p.sigma_t_m().iter().all(|s| *s > 0.0 && *s < 0.05),
                "{:?}",
                p.sigma_t_m()
            );
            let (et, er) = axis_errors(&p.estimate, &iso(true_t));
            for a in 0..3 {
                assert!(
                    et[a].abs() <= 3.0 * p.sigma_t_m()[a]
                        && er[a].abs() <= 3.0 * p.sigma_r_deg()[a],
                    "seed {seed} {} axis {a}: {et:?} m {er:?} deg against {:?} m {:?} deg",
                    p.camera.name(),
                    p.sigma_t_m(),
                    p.sigma_r_deg()
                );
            }
        }
        let (t, r) = error(
            &out.rgb_from_ir.expect("rgb from ir"),
            &iso(&truth.rgb_from_ir),
        );
        // The IR estimate is polished against the RGB image's edges carried by the LiDAR's
        // depth: the two cameras agree more closely than each does with the LiDAR.
        assert!(
            t < 1.0 && r < 0.25,
            "seed {seed} rgb-ir: {t:.2} cm {r:.3} deg"
        );

        // The YAML is a run calibration: the same estimates come back through it.
        let yaml = dir.join("calib.yaml");
        write_calibration_yaml(&out, &yaml).expect("yaml");
        let cal = irispath_calib::load_yaml(&std::fs::read_to_string(&yaml).expect("read"))
            .expect("valid yaml");
        for p in &out.pairs {
            let back = cal
                .graph
                .pose(&p.lidar_frame, &p.camera_frame)
                .expect("pose");
            let (t, r) = error(&back, &p.estimate);
            assert!(t < 1e-6 && r < 1e-6, "{t} {r}");
            assert!(cal.provenance[&p.camera_frame]
                .method
                .contains("targetless"));
        }
    }
}

#[test]
fn the_same_run_gives_the_same_bytes_whatever_the_threads() {
    let dir = scratch("determinism");
    let (run, _) = lab_run(&dir, 5);
    // Both cameras: their candidates are chosen together, their later levels run side by
    // side, and the IR estimate is polished with the RGB one's edges.
    let opts = CalibrateOptions {
        pairs: all_pairs(),
        ..CalibrateOptions::default()
    };
    let json = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            calibrate(&run, &opts, &|_, _| {})
                .expect("calibrates")
                .json()
                .to_string()
        })
    };
    assert_eq!(json(1), json(2));
}
