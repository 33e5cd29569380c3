//! Frames on the reference stamps, each with the nearest partner sample within the tolerance.

use super::report::{partner_stats, stream_stats, SyncReport};
use super::stamps::{Sample, Stream};
use irispath_ingest::role::SensorRole;
use std::collections::BTreeMap;

/// How to synchronise.
#[derive(Clone, Debug)]
pub struct SyncOptions {
    pub reference: SensorRole,
    pub partners: Vec<SensorRole>,
    pub tolerance_ns: i64,
}

/// One synchronised frame.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Frame {
    /// 0-based position among the reference samples.
    pub index: usize,
    pub reference: Sample,
    /// The nearest sample of each partner within the tolerance (None: none was).
    pub partners: BTreeMap<SensorRole, Option<Sample>>,
}

impl Frame {
    /// Whether every partner has a sample.
    pub fn complete(&self) -> bool {
        self.partners.values().all(Option::is_some)
    }

    /// The partner's offset from the reference (partner - reference), ns.
    pub fn offset_ns(&self, role: SensorRole) -> Option<i64> {
        self.partners
            .get(&role)
            .copied()
            .flatten()
            .map(|s| s.stamp_ns - self.reference.stamp_ns)
    }
}

/// Frames and their statistics.
#[derive(Clone, Debug)]
pub struct Synced {
    pub frames: Vec<Frame>,
    pub report: SyncReport,
}

/// The nearest sample to `t` (ties: the earlier), by binary search over sorted stamps.
fn nearest(samples: &[Sample], t: i64) -> Option<&Sample> {
    let i = samples.partition_point(|s| s.stamp_ns < t);
    let after = samples.get(i);
    let before = i.checked_sub(1).and_then(|j| samples.get(j));
    match (before, after) {
        (Some(b), Some(a)) => Some(if t - b.stamp_ns <= a.stamp_ns - t {
            b
        } else {
            a
        }),
        (b, a) => b.or(a),
    }
}

/// Builds frames on the reference stream; partners farther than the tolerance are left out of
/// the frame for that partner, never paired.
pub fn synchronise(streams: &BTreeMap<SensorRole, Stream>, opts: &SyncOptions) -> Synced {
    let empty = Vec::new();
    let reference = streams
        .get(&opts.reference)
        .map(|s| &s.samples)
        .unwrap_or(&empty);
    let frames: Vec<Frame> = reference
        .iter()
        .enumerate()
        .map(|(index, r)| {
            let partners = opts
                .partners
                .iter()
                .map(|&p| {
                    let found = streams
                        .get(&p)
                        .and_then(|s| nearest(&s.samples, r.stamp_ns))
                        .filter(|s| (s.stamp_ns - r.stamp_ns).abs() <= opts.tolerance_ns)
                        .copied();
                    (p, found)
                })
                .collect();
            Frame {
                index,
                reference: *r,
                partners,
            }
        })
        .collect();
    let report = SyncReport {
        reference: opts.reference,
        tolerance_ms: opts.tolerance_ns as f64 * 1e-6,
        frames: frames.len(),
        complete_frames: frames.iter().filter(|f| f.complete()).count(),
        streams: streams.values().map(stream_stats).collect(),
        partners: opts
            .partners
            .iter()
            .map(|&p| partner_stats(p, &frames))
            .collect(),
    };
    Synced { frames, report }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stream(role: SensorRole, stamps: &[i64]) -> Stream {
        Stream {
            role,
            topic: role.name().into(),
            samples: stamps
                .iter()
                .enumerate()
                .map(|(i, &t)| Sample {
                    ordinal: i,
                    conn: 0,
                    log_time_ns: t as u64,
                    stamp_ns: t,
                    from_header: true,
                })
                .collect(),
            header_fallbacks: 0,
        }
    }

    #[test]
    fn nearest_within_tolerance_only() {
        let ms = 1_000_000;
        let mut streams = BTreeMap::new();
        streams.insert(
            SensorRole::Ir,
            stream(SensorRole::Ir, &[0, 33 * ms, 66 * ms, 100 * ms]),
        );
        streams.insert(
            SensorRole::Rgb,
            stream(SensorRole::Rgb, &[5 * ms, 105 * ms]),
        );
        let s = synchronise(
            &streams,
            &SyncOptions {
                reference: SensorRole::Ir,
                partners: vec![SensorRole::Rgb],
                tolerance_ns: 25 * ms,
            },
        );
        let offs: Vec<Option<i64>> = s
            .frames
            .iter()
            .map(|f| f.offset_ns(SensorRole::Rgb))
            .collect();
        assert_eq!(offs, vec![Some(5 * ms), None, None, Some(5 * ms)]);
        let p = &s.report.partners[0];
        assert_eq!((p.kept, p.dropped), (2, 2));
        assert_eq!(s.report.complete_frames, 2);
        // At exactly the tolerance the partner is kept; one nanosecond beyond it is not.
        let mut streams = BTreeMap::new();
        streams.insert(SensorRole::Ir, stream(SensorRole::Ir, &[0, 1000 * ms]));
        streams.insert(
            SensorRole::Rgb,
            stream(SensorRole::Rgb, &[25 * ms, 1000 * ms + 25 * ms + 1]),
        );
        let s = synchronise(
            &streams,
            &SyncOptions {
                reference: SensorRole::Ir,
                partners: vec![SensorRole::Rgb],
                tolerance_ns: 25 * ms,
            },
        );
        assert!(s.frames[0].partners[&SensorRole::Rgb].is_some());
        assert!(s.frames[1].partners[&SensorRole::Rgb].is_none());
    }
}
