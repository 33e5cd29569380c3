//! Label windows: the Welch PSD of the vertical acceleration over each window, its band area,
//! the vehicle speed at the window centre from the primary odometry, and the cost.

use super::imu::VerticalSample;
use super::psd::{band_area, welch, WelchOptions};
use super::LabelOptions;
use crate::convert::ConvertError;
use crate::odometry::Trajectory;

/// Half the window of the central difference giving the speed.
pub const SPEED_HALF_WINDOW_NS: i64 = 50_000_000;
/// A window needs at least this many IMU samples.
pub const MIN_SAMPLES: usize = 8;

/// One label window.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CostWindow {
    /// Window centre.
    pub stamp_ns: i64,
    /// Samples with window_start_ns <= stamp < window_end_ns.
    pub window_start_ns: i64,
    pub window_end_ns: i64,
    pub samples: usize,
    /// (samples - 1) / (last - first stamp).
    pub imu_rate_hz: f64,
    pub psd_area: f64,
    pub speed_mps: f64,
    /// Vehicle-frame velocity (x forward, y left).
    pub vx_mps: f64,
    pub vy_mps: f64,
    pub cost: f64,
}

/// Windows left out, counted by reason.
pub type LeftOut = Vec<(String, usize)>;

/// Every window with its cost; windows left out are counted by reason.
pub fn label_windows(
    series: &[VerticalSample],
    primary: &Trajectory,
    bounds: (i64, i64),
    opts: &LabelOptions,
) -> Result<(Vec<CostWindow>, LeftOut), ConvertError> {
    let (ext, gap) = bounds;
    let (Some(first), Some(last)) = (series.first(), series.last()) else {
        return Err(ConvertError::Data("no IMU samples".into()));
    };
    let window = (opts.window_s * 1e9) as i64;
    let hop = (opts.hop_s * 1e9) as i64;
    if window <= 0 || hop <= 0 {
        return Err(ConvertError::Data(
            "window_s and hop_s must be positive".into(),
        ));
    }
    let mut out = Vec::new();
    let (mut no_pose, mut sparse) = (0usize, 0usize);
    let mut start = first.stamp_ns;
    while start + window <= last.stamp_ns + 1 {
        let end = start + window;
        let lo = series.partition_point(|s| s.stamp_ns < start);
        let hi = series.partition_point(|s| s.stamp_ns < end);
        let w = &series[lo..hi];
        let centre = start + window / 2;
        start += hop;
        if w.len() < MIN_SAMPLES.max(2) {
            sparse += 1;
            continue;
        }
        let span = (w[w.len() - 1].stamp_ns - w[0].stamp_ns) as f64 * 1e-9;
        let rate = (w.len() - 1) as f64 / span;
        let x: Vec<f64> = w.iter().map(|s| s.accel).collect();
        let mut o = WelchOptions::new(rate, opts.nperseg);
        o.noverlap = Some(opts.noverlap);
        o.window = opts.window;
        o.detrend = opts.detrend;
        let psd = welch(&x, &o)
            .map_err(|e| ConvertError::Data(format!("PSD of the window at {centre} ns: {e}")))?;
        let area =
            band_area(&psd, opts.band_lo_hz, opts.band_hi_hz, opts.integration).map_err(|e| {
                ConvertError::Data(format!("PSD band of the window at {centre} ns: {e}"))
            })?;
        let Some(v) = vehicle_velocity(primary, centre, (ext, gap)) else {
            no_pose += 1;
            continue;
        };
        let speed = v.x.hypot(v.y);
        out.push(CostWindow {
            stamp_ns: centre,
            window_start_ns: end - window,
            window_end_ns: end,
            samples: w.len(),
            imu_rate_hz: rate,
            psd_area: area,
            speed_mps: speed,
            vx_mps: v.x,
            vy_mps: v.y,
            cost: area / (speed + opts.cost_offset),
        });
    }
    let mut left = Vec::new();
    if no_pose > 0 {
        left.push((
            format!("no {} pose around the window centre", primary.name),
            no_pose,
        ));
    }
    if sparse > 0 {
        left.push((format!("fewer than {MIN_SAMPLES} IMU samples"), sparse));
    }
    Ok((out, left))
}

/// The vehicle-frame velocity at `t` (x forward, y left): the central difference of the
/// positions SPEED_HALF_WINDOW_NS either side, rotated into the vehicle frame at `t`; None
/// where the trajectory has no pose.
pub fn vehicle_velocity(
    primary: &Trajectory,
    t: i64,
    (ext, gap): (i64, i64),
) -> Option<nalgebra::Vector3<f64>> {
    let before = primary.at(t - SPEED_HALF_WINDOW_NS, ext, gap).ok()?;
    let here = primary.at(t, ext, gap).ok()?;
    let after = primary.at(t + SPEED_HALF_WINDOW_NS, ext, gap).ok()?;
    let v_world = (after.translation.vector - before.translation.vector)
        / (2.0 * SPEED_HALF_WINDOW_NS as f64 * 1e-9);
    Some(here.rotation.inverse() * v_world)
}
