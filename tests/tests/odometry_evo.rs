//! The trajectory comparison of the run report agrees with `evo` (APE after rigid alignment,
//! RPE over 1 m segments) on the same poses.

use irispath_converters::assemble::{odometry_report, synchronise_run};
use irispath_converters::odometry::{absolute_error, relative_error_per_metre, write_tum};
use irispath_converters::run::load_calibration;
use irispath_converters::Run;
use irispath_e2e::{peer, synth_run};
use irispath_ingest::writer::OutputFormat;
use irispath_ingest::OpenOptions;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()).max(1e-12)
}

#[test]
fn ate_and_rpe_match_evo() {
    let dir = tempfile::tempdir().expect("tmp");
    let (_, w) = synth_run(dir.path(), 6.0, (96, 72), OutputFormat::Ros1Lz4);
    let run = Run::open(&w.manifest, &OpenOptions::default()).expect("open");
    let cal = load_calibration(&run).expect("calibration");
    let synced = synchronise_run(&run).expect("sync");
    let (report, trajectories, _) = odometry_report(&run, &cal, &synced).expect("odometry");
    let reference = trajectories
        .iter()
        .find(|t| t.name == "fastlio2")
        .expect("fastlio2");
    let mut checked = 0;
    for estimate in trajectories.iter().filter(|t| t.name != "fastlio2") {
        // Both at the reference stamps, exactly as the report compares them.
        let (stamps, pairs): (Vec<i64>, Vec<_>) = reference
            .stamps
            .iter()
            .zip(&reference.poses)
            .filter_map(|(t, p)| {
                estimate
                    .at(*t, 50_000_000, 500_000_000)
                    .ok()
                    .map(|q| (*t, (*p, q)))
            })
            .unzip();
        let (r, e): (Vec<_>, Vec<_>) = pairs.into_iter().unzip();
        let rf = dir.path().join("ref.tum");
        let ef = dir.path().join(format!("{}.tum", estimate.name));
        std::fs::write(&rf, write_tum(&stamps, &r)).expect("write");
        std::fs::write(&ef, write_tum(&stamps, &e)).expect("write");
        // Compare what was written (TUM rounds to 1e-9), not the in-memory poses.
        let rt = irispath_converters::odometry::read_tum(
            &std::fs::read_to_string(&rf).expect("r"),
            "ref",
            "r",
            "w",
            "b",
        )
        .expect("tum");
        let et = irispath_converters::odometry::read_tum(
            &std::fs::read_to_string(&ef).expect("r"),
            "est",
            "e",
            "w",
            "b",
        )
        .expect("tum");
        let ate = absolute_error(&rt.poses, &et.poses).expect("ate");
        let rpe = relative_error_per_metre(&rt.poses, &et.poses, 1.0).expect("rpe");
        let evo: serde_json::Value =
            serde_json::from_str(&peer("evo_compare.py", &[rf.as_os_str(), ef.as_os_str()]))
                .expect("json");
        assert_eq!(evo["pairs"].as_u64(), Some(stamps.len() as u64));
        for (ours, key) in [
            (ate.rmse, "rmse"),
            (ate.mean, "mean"),
            (ate.median, "median"),
            (ate.std, "std"),
            (ate.max, "max"),
            (ate.min, "min"),
        ] {
            let theirs = evo["ape"][key].as_f64().expect(key);
            assert!(
                close(ours, theirs),
                "{} APE {key}: {ours} vs evo {theirs}",
                estimate.name
            );
        }
        assert_eq!(
            evo["rpe_segments"].as_u64(),
            Some(rpe.count as u64),
            "{}",
            estimate.name
        );
        for (ours, key) in [(rpe.rmse, "rmse"), (rpe.mean, "mean"), (rpe.max, "max")] {
            // evo reports the error of a 1 m segment in metres; ours is per metre (the same).
            let theirs = evo["rpe"][key].as_f64().expect(key);
            assert!(
                close(ours, theirs),
                "{} RPE {key}: {ours} vs evo {theirs}",
                estimate.name
            );
        }
        let in_report = report
            .comparisons
            .iter()
            .find(|c| c.estimate == estimate.name)
            .expect("in the report");
        assert!(
            close(in_report.ate_m.as_ref().expect("ate").rmse, ate.rmse)
                || (in_report.ate_m.as_ref().expect("ate").rmse - ate.rmse).abs() < 1e-6
        );
        checked += 1;
    }
    assert_eq!(checked, 3, "liosam, wheel and gnss against fastlio2");
}
