//! Statistics of a synchronisation: offsets per partner (p50, p99, max), frames kept and
//! dropped, and gaps in every stream.

use super::matcher::Frame;
use super::stamps::Stream;
use irispath_ingest::role::SensorRole;

/// An interval is a gap when longer than this many median periods.
pub const GAP_FACTOR: f64 = 2.5;

/// A hole in a stream.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Gap {
    pub after_ns: i64,
    pub before_ns: i64,
    pub seconds: f64,
}

/// One stream's regularity.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StreamStats {
    pub role: SensorRole,
    pub topic: String,
    pub count: usize,
    pub rate_hz: f64,
    pub median_period_ms: f64,
    pub gaps: Vec<Gap>,
    pub header_fallbacks: usize,
}

/// One partner against the reference.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PartnerStats {
    pub role: SensorRole,
    /// Frames with a sample of this partner within the tolerance.
    pub kept: usize,
    /// Frames without one.
    pub dropped: usize,
    /// Absolute offsets |partner - reference| of the kept frames, ms (nearest-rank percentiles).
    pub offset_p50_ms: Option<f64>,
    pub offset_p99_ms: Option<f64>,
    pub offset_max_ms: Option<f64>,
    /// Mean signed offset (partner - reference), ms: a constant delay shows here.
    pub offset_mean_ms: Option<f64>,
}

/// The report `irispath sync` prints.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SyncReport {
    pub reference: SensorRole,
    pub tolerance_ms: f64,
    pub frames: usize,
    /// Frames with every partner.
    pub complete_frames: usize,
    pub streams: Vec<StreamStats>,
    pub partners: Vec<PartnerStats>,
}

/// Nearest-rank percentile (`q` in 0..=100) of sorted values.
pub fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((q / 100.0) * sorted.len() as f64).ceil().max(1.0) as usize;
    sorted.get(rank.min(sorted.len()) - 1).copied()
}

pub(super) fn stream_stats(s: &Stream) -> StreamStats {
    let mut periods: Vec<i64> = s
        .samples
        .windows(2)
        .map(|w| w[1].stamp_ns - w[0].stamp_ns)
        .collect();
    let gaps_source: Vec<(i64, i64)> = s
        .samples
        .windows(2)
        .map(|w| (w[0].stamp_ns, w[1].stamp_ns))
        .collect();
    periods.sort_unstable();
    let median = if periods.is_empty() {
        0
    } else {
        periods[periods.len() / 2]
    };
    let gaps = if median > 0 {
        gaps_source
            .iter()
            .filter(|(a, b)| (b - a) as f64 > GAP_FACTOR * median as f64)
            .map(|&(a, b)| Gap {
                after_ns: a,
                before_ns: b,
                seconds: (b - a) as f64 * 1e-9,
            })
            .collect()
    } else {
        Vec::new()
    };
    let span = match (s.samples.first(), s.samples.last()) {
        (Some(a), Some(b)) if b.stamp_ns > a.stamp_ns => (b.stamp_ns - a.stamp_ns) as f64 * 1e-9,
        _ => 0.0,
    };
    StreamStats {
        role: s.role,
        topic: s.topic.clone(),
        count: s.samples.len(),
        rate_hz: if span > 0.0 {
            (s.samples.len() - 1) as f64 / span
        } else {
            0.0
        },
        median_period_ms: median as f64 * 1e-6,
        gaps,
        header_fallbacks: s.header_fallbacks,
    }
}

pub(super) fn partner_stats(role: SensorRole, frames: &[Frame]) -> PartnerStats {
    let offsets: Vec<i64> = frames.iter().filter_map(|f| f.offset_ns(role)).collect();
    let mut abs: Vec<f64> = offsets
        .iter()
        .map(|o| o.unsigned_abs() as f64 * 1e-6)
        .collect();
    abs.sort_by(f64::total_cmp);
    let mean = (!offsets.is_empty())
        .then(|| offsets.iter().map(|&o| o as f64).sum::<f64>() / offsets.len() as f64 * 1e-6);
    PartnerStats {
        role,
        kept: offsets.len(),
        dropped: frames.len() - offsets.len(),
        offset_p50_ms: percentile(&abs, 50.0),
        offset_p99_ms: percentile(&abs, 99.0),
        offset_max_ms: abs.last().copied(),
        offset_mean_ms: mean,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), Some(50.0));
        assert_eq!(percentile(&v, 99.0), Some(99.0));
        assert_eq!(percentile(&v, 100.0), Some(100.0));
        assert_eq!(percentile(&[3.0], 99.0), Some(3.0));
        assert_eq!(percentile(&[], 50.0), None);
    }
}
