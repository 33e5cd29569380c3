//! `irispath run check`: everything wrong with a run at once: the manifest and metadata (at
//! load), topics that do not exist, and roles the run needs that have no data.

use super::calibration::load_calibration;
use super::manifest::CalibrationSource;
use super::roles::camera_info_topic;
use super::Run;
use crate::problem::Problem;
use irispath_ingest::role::SensorRole;

/// The roles sync pairs with the reference when the manifest names none: every camera and
/// LiDAR present.
pub fn default_partners(run: &Run, reference: SensorRole) -> Vec<SensorRole> {
    [
        SensorRole::Rgb,
        SensorRole::Ir,
        SensorRole::Velodyne,
        SensorRole::Mid360,
        SensorRole::Hap,
    ]
    .into_iter()
    .filter(|r| *r != reference && run.roles.contains_key(r))
    .collect()
}

/// Message count per recording connection (from the indexes when they say, else by reading).
fn counts(run: &Run) -> Vec<u64> {
    if let Some(c) = run.recording.indexed_counts() {
        return c;
    }
    let n = run.recording.connections().len();
    run.recording
        .par_visit(
            || vec![0u64; n],
            |acc: &mut Vec<u64>, v| {
                if let Some(c) = v.conn_index {
                    acc[c] += 1;
                }
            },
            |a, b| a.iter().zip(&b).map(|(x, y)| x + y).collect(),
        )
        .map(|(c, _)| c)
        .unwrap_or_else(|_| vec![0; n])
}

/// Every problem of the run (empty: ready to convert).
pub fn check(run: &Run) -> Vec<Problem> {
    let mut problems = Vec::new();
    let counts = counts(run);
    let topic_count = |topic: &str| -> u64 {
        run.recording
            .topic_connections(topic)
            .iter()
            .map(|&c| counts[c])
            .sum()
    };
    for (role, topic) in &run.manifest.topics {
        if run.recording.topic_connections(topic).is_empty() {
            problems.push(Problem::new(
                format!("topics.{}", role.name()),
                format!("a topic of the recordings, `{topic}` is not in them"),
            ));
        }
    }
    let mut needed: Vec<(SensorRole, String)> = Vec::new();
    let sync = &run.manifest.sync;
    if let Some(reference) = SensorRole::parse(&sync.reference) {
        needed.push((reference, "sync.reference".into()));
        let partners: Vec<SensorRole> = match &sync.partners {
            Some(p) => p.iter().filter_map(|r| SensorRole::parse(r)).collect(),
            None => default_partners(run, reference),
        };
        for (i, p) in partners.into_iter().enumerate() {
            needed.push((p, format!("sync.partners[{i}]")));
        }
    }
    match run.manifest.odometry.primary.as_str() {
        "fastlio2" => needed.push((SensorRole::Fastlio2, "odometry.primary".into())),
        "liosam" => needed.push((SensorRole::Liosam, "odometry.primary".into())),
        "wheel" => needed.push((SensorRole::Wheel, "odometry.primary".into())),
        "gnss" => {
            needed.push((SensorRole::Gnss, "odometry.primary".into()));
            needed.push((SensorRole::Imu, "odometry.primary (GNSS heading)".into()));
        }
        _ => {}
    }
    for (role, why) in needed {
        match run.roles.get(&role) {
            None => problems.push(Problem::new(
                format!("role {}", role.name()),
                format!(
                    "a topic with data (needed by {why}); none looks like it: name it in [topics]"
                ),
            )),
            Some(rt) => {
                if topic_count(&rt.topic) == 0 {
                    problems.push(Problem::new(
                        format!("role {}", role.name()),
                        format!("messages on {} (needed by {why}), found none", rt.topic),
                    ));
                }
            }
        }
    }
    if super::calibration::calibration_source(run) == CalibrationSource::Recording {
        for role in [SensorRole::Rgb, SensorRole::Ir] {
            if let Some(rt) = run.roles.get(&role) {
                match camera_info_topic(&run.recording, &run.manifest, role, &rt.topic) {
                    None => problems.push(Problem::new(
                        format!("camera_info.{}", role.name()),
                        format!(
                            "a CameraInfo topic beside {} (or name it in [camera_info])",
                            rt.topic
                        ),
                    )),
                    Some(t) if topic_count(&t) == 0 => problems.push(Problem::new(
                        format!("camera_info.{}", role.name()),
                        format!("messages on {t}, found none"),
                    )),
                    Some(_) => {}
                }
            }
        }
    }
    if let Err(e) = load_calibration(run) {
        problems.push(Problem::new(
            "calibration",
            format!("a usable calibration: {e}"),
        ));
    }
    problems.sort();
    problems
}
