//! Key frames: one per sample and channel of its scene, about 2 Hz; a sweep points at the
//! following closest sample of its scene.

use std::collections::{BTreeMap, BTreeSet};

use crate::problem::{rec, Findings};

use super::tables::Tables;

const CHECK_KEY_FRAMES: &str = "nuScenes key frames";
const CHECK_SWEEPS: &str = "nuScenes sweeps";
const CHECK_RATE: &str = "nuScenes key-frame rate";
/// Key frames are about 2 Hz: the mean sample period of a scene must lie in this range (s).
const MIN_SAMPLE_PERIOD_S: f64 = 0.3;
const MAX_SAMPLE_PERIOD_S: f64 = 0.7;
/// The rate is judged only for scenes with more samples than this.
const MIN_SAMPLES_FOR_RATE: usize = 2;
const MICROS_PER_SECOND: f64 = 1e6;

/// Checks key frames, sweeps and the key-frame rate.
pub(crate) fn check_key_frames(t: &Tables, f: &mut Findings) {
    // The samples of each scene, by time.
    let mut scene_samples: BTreeMap<&str, Vec<(i64, &str)>> = BTreeMap::new();
    for s in &t.sample.records {
        if let (Some(token), Some(scene), Some(ts)) =
            (s.token.as_deref(), s.scene_token.as_deref(), s.timestamp)
        {
            scene_samples.entry(scene).or_default().push((ts, token));
        }
    }
    for samples in scene_samples.values_mut() {
        samples.sort();
    }
    let mut channels: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    let mut keys: BTreeMap<(&str, &str), usize> = BTreeMap::new();
    for sd in &t.sample_data.records {
        let (Some(sample), Some(channel)) = (
            t.sample_of(sd),
            t.sensor_of(sd).and_then(|s| s.channel.as_deref()),
        ) else {
            continue;
        };
        let (Some(sample_token), Some(scene)) =
            (sample.token.as_deref(), sample.scene_token.as_deref())
        else {
            continue;
        };
        channels.entry(scene).or_default().insert(channel);
        match sd.is_key_frame {
            Some(true) => *keys.entry((sample_token, channel)).or_default() += 1,
            Some(false) => check_sweep(
                t,
                sd,
                sample_token,
                sample.timestamp,
                scene_samples.get(scene),
                f,
            ),
            None => {}
        }
    }
    for (scene, samples) in &scene_samples {
        for (_, sample) in samples {
            for channel in channels.get(scene).into_iter().flatten() {
                let count = keys.get(&(*sample, *channel)).copied().unwrap_or(0);
                if count != 1 {
                    f.add(
                        CHECK_KEY_FRAMES,
                        &t.sample.path,
                        rec(format!("token {sample}")),
                        format!("exactly one key-frame sample_data of channel {channel} (used in its scene)"),
                        count.to_string(),
                    );
                }
            }
        }
        check_rate(t, scene, samples, f);
    }
}

/// A sweep's sample is the first sample of its scene at or after it (the last one for sweeps
/// after the scene's last sample).
fn check_sweep(
    t: &Tables,
    sd: &super::records::SampleData,
    sample_token: &str,
    sample_time: Option<i64>,
    samples: Option<&Vec<(i64, &str)>>,
    f: &mut Findings,
) {
    let (Some(ts), Some(samples)) = (sd.timestamp, samples) else {
        return;
    };
    // `samples` is sorted by time: the first at or after the sweep, else the scene's last.
    let first_after = samples.partition_point(|(s_ts, _)| *s_ts < ts);
    let following = samples.get(first_after).or(samples.last());
    let Some((expected_ts, expected)) = following else {
        return;
    };
    if *expected != sample_token {
        let found = match sample_time {
            Some(s_ts) => format!("{sample_token} at {s_ts}, sweep at {ts}"),
            None => format!("{sample_token}, sweep at {ts}"),
        };
        f.add(
            CHECK_SWEEPS,
            &t.sample_data.path,
            t.sample_data.field(sd, "sample_token"),
            format!("the following closest sample of its scene ({expected} at {expected_ts})"),
            found,
        );
    }
}

fn check_rate(t: &Tables, scene: &str, samples: &[(i64, &str)], f: &mut Findings) {
    let (Some((first, _)), Some((last, _))) = (samples.first(), samples.last()) else {
        return;
    };
    if samples.len() <= MIN_SAMPLES_FOR_RATE {
        return;
    }
    let mean = (last - first) as f64 / (samples.len() - 1) as f64 / MICROS_PER_SECOND;
    if !(MIN_SAMPLE_PERIOD_S..=MAX_SAMPLE_PERIOD_S).contains(&mean) {
        f.add(
            CHECK_RATE,
            &t.scene.path,
            rec(format!("token {scene}")),
            format!("key frames about 2 Hz (mean sample period in [{MIN_SAMPLE_PERIOD_S}, {MAX_SAMPLE_PERIOD_S}] s)"),
            format!("{mean:.3} s over {} samples", samples.len()),
        );
    }
}
