//! Sync offsets as the synthetic run constructs them, and odometry poses within the source
//! noise of the truth, in the vehicle frame, in a world anchored at the run start.

mod common;

use common::{fixture, manifest, SECONDS};
use irispath_converters::assemble::{odometry_report, poses_at, synchronise_run};
use irispath_converters::odometry::OdometrySource;
use irispath_converters::run::load_calibration;
use irispath_converters::Run;
use irispath_ingest::role::SensorRole;
use irispath_ingest::OpenOptions;
use irispath_synth::SensorId;
use nalgebra::Isometry3;

fn run() -> Run {
    Run::open(&fixture().written.manifest, &OpenOptions::default()).expect("opens")
}

fn stamps(sensor: SensorId) -> Vec<i64> {
    fixture()
        .scenario
        .schedule()
        .iter()
        .filter(|s| s.sensor == sensor)
        .map(|s| s.stamp_ns as i64)
        .collect()
}

#[test]
fn sync_offsets_are_the_constructed_ones() {
    let run = run();
    let synced = synchronise_run(&run).expect("sync");
    let r = &synced.report;
    let ir = stamps(SensorId::Ir);
    let rgb = stamps(SensorId::Rgb);
    assert_eq!(r.frames, ir.len());
    // Independently of the matcher: every RGB frame has exactly one IR frame within 25 ms
    // (the IR period is 33 ms), at the offset the schedule puts it.
    let rgb_stats = r
        .partners
        .iter()
        .find(|p| p.role == SensorRole::Rgb)
        .expect("rgb");
    assert_eq!(rgb_stats.kept, rgb.len());
    assert_eq!(rgb_stats.dropped, ir.len() - rgb.len());
    let expected: Vec<i64> = rgb
        .iter()
        .map(|&t| t - *ir.iter().min_by_key(|&&i| (i - t).abs()).expect("ir"))
        .collect();
    let got: Vec<i64> = synced
        .frames
        .iter()
        .filter_map(|f| f.offset_ns(SensorRole::Rgb))
        .collect();
    assert_eq!(got, expected);
    let max_ms = expected
        .iter()
        .map(|o| o.unsigned_abs())
        .max()
        .expect("some") as f64
        * 1e-6;
    assert!((rgb_stats.offset_max_ms.expect("max") - max_ms).abs() < 1e-9);
    // Nothing farther than the tolerance is ever paired.
    for f in &synced.frames {
        for (role, s) in &f.partners {
            if let Some(s) = s {
                assert!(
                    (s.stamp_ns - f.reference.stamp_ns).abs() <= 25_000_000,
                    "{role:?} at frame {}",
                    f.index
                );
            }
        }
    }
    assert!(
        r.streams
            .iter()
            .all(|s| s.gaps.is_empty() && s.header_fallbacks == 0),
        "{:?}",
        r.streams
    );
}

#[test]
fn a_gap_and_a_tighter_tolerance_show_in_the_report() {
    // Drop the IR frames of one second by syncing with a tolerance below the RGB-IR phase.
    let text = std::fs::read_to_string(&fixture().written.manifest).expect("manifest")
        + "\n[sync]\nreference = \"rgb\"\ntolerance_ms = 2.0\npartners = [\"ir\", \"velodyne\"]\n";
    let run = Run::open(&manifest("tight.toml", &text), &OpenOptions::default()).expect("opens");
    let synced = synchronise_run(&run).expect("sync");
    let ir = synced
        .report
        .partners
        .iter()
        .find(|p| p.role == SensorRole::Ir)
        .expect("ir");
    assert_eq!(ir.kept, 0, "RGB-IR are 3.7 ms apart: nothing within 2 ms");
    assert_eq!(ir.dropped, stamps(SensorId::Rgb).len());
}

fn truth(t: i64) -> Isometry3<f64> {
    fixture().scenario.trajectory().pose_at(t as u64)
}

#[test]
fn every_source_follows_the_truth_within_its_noise() {
    let run = run();
    let cal = load_calibration(&run).expect("calibration");
    let synced = synchronise_run(&run).expect("sync");
    let (report, trajectories, anchor) = odometry_report(&run, &cal, &synced).expect("odometry");
    assert_eq!(report.sources.len(), 4, "{report:?}");
    assert!(report.unavailable.is_empty(), "{:?}", report.unavailable);
    let origin = truth(anchor).inverse();
    // (position tolerance m, rotation tolerance deg) per source: a few sigma of the synthetic
    // noise (twice: the anchor pose is noisy too), plus drift over the run.
    let bounds = [
        ("fastlio2", 0.08, 0.5),
        ("liosam", 0.10, 0.3),
        ("wheel", 0.15, 1.0),
        ("gnss", 0.12, 1.0),
    ];
    for (name, max_m, max_deg) in bounds {
        let t = trajectories.iter().find(|t| t.name == name).expect(name);
        assert_eq!(t.body, "base_link");
        let mut worst = (0.0f64, 0.0f64);
        for (s, p) in t.stamps.iter().zip(&t.poses) {
            let want = origin * truth(*s);
            worst.0 = worst
                .0
                .max((p.translation.vector - want.translation.vector).norm());
            worst.1 = worst
                .1
                .max(p.rotation.angle_to(&want.rotation).to_degrees());
        }
        eprintln!(
            "{name}: worst {:.3} m, {:.3} deg against the truth",
            worst.0, worst.1
        );
        assert!(
            worst.0 < max_m && worst.1 < max_deg,
            "{name}: worst {:.3} m, {:.3} deg",
            worst.0,
            worst.1
        );
    }
    // The sources agree with each other: ATE of a few centimetres over a few metres.
    for c in &report.comparisons {
        let ate = c.ate_m.as_ref().expect("ate");
        assert!(
            ate.rmse < 0.08,
            "{} vs {}: {ate:?}",
            c.estimate,
            c.reference
        );
        assert!(c.pairs > 20, "{c:?}");
    }
    assert!(
        report.sources.iter().all(|s| s.length_m > 0.5 * SECONDS),
        "{:?}",
        report.sources
    );
}

#[test]
fn poses_at_a_role_refuse_to_extrapolate() {
    let run = run();
    let poses = poses_at(&run, &OdometrySource::Fastlio2, SensorRole::Ir).expect("poses");
    assert_eq!(poses.len(), stamps(SensorId::Ir).len());
    // FastLIO2 is stamped at the end of each Mid360 scan (100 ms): the first IR frames come
    // earlier than it by more than the 50 ms bound.
    let lio = stamps(SensorId::FastLio2);
    let (first_pose, last_pose) = (lio[0], lio[lio.len() - 1]);
    assert_eq!(
        first_pose,
        stamps(SensorId::Mid360)[0] + 100_000_000,
        "stamped at the scan end"
    );
    let mut refused = 0;
    for (t, p) in &poses {
        if *t < first_pose - 50_000_000 || *t > last_pose + 50_000_000 {
            refused += 1;
            assert!(
                p.as_ref()
                    .is_err_and(|e| e.contains("extrapolates at most")),
                "{t}: {p:?}"
            );
        } else {
            assert!(p.is_ok(), "{t}: {p:?}");
        }
    }
    assert!(refused >= 2, "both ends refuse: {refused}");
}
