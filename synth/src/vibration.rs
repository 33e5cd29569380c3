//! Terrain-induced vibration felt by the IMU: band-limited vertical acceleration and a small
//! roll/pitch jitter, scaled by the vibration strength of the ground under the robot.
//!
//! The vibration is a sensor-level effect (micrometre displacements, sub-degree attitude
//! jitter of the IMU mount); it is not part of the vehicle poses in the truth, which stay
//! level, so cameras and LiDARs are not shaken.

use std::f64::consts::TAU;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Sinusoids in the vertical-acceleration signal.
const ACCEL_COMPONENTS: usize = 16;
/// Band of the vertical acceleration, Hz.
const ACCEL_BAND_HZ: (f64, f64) = (5.0, 60.0);
/// Sinusoids in each of the roll and pitch jitters.
const ANGLE_COMPONENTS: usize = 8;
/// Band of the roll/pitch jitter, Hz.
const ANGLE_BAND_HZ: (f64, f64) = (2.0, 12.0);
/// Relative random spread of the component frequencies.
const FREQUENCY_SPREAD: f64 = 0.03;
/// Speed at which a class shakes with exactly its `vibration_rms`, m/s.
pub const REFERENCE_SPEED: f64 = 1.5;
/// Vibration gain = GAIN_AT_REST + (1 - GAIN_AT_REST) * speed / REFERENCE_SPEED.
const GAIN_AT_REST: f64 = 0.8;
/// RMS roll (and pitch) jitter per m/s^2 of vertical vibration RMS, radians.
const ANGLE_PER_ACCEL: f64 = 0.003;

/// One component: frequency (Hz) and phase (rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Component {
    /// Hz.
    pub frequency_hz: f64,
    /// Radians.
    pub phase: f64,
}

/// Vibration at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VibrationSample {
    /// Vertical acceleration, world z, m/s^2.
    pub accel_z: f64,
    /// Roll jitter of the IMU mount, rad.
    pub roll: f64,
    /// Pitch jitter of the IMU mount, rad.
    pub pitch: f64,
}

/// The seeded vibration signal model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VibrationModel {
    /// Vertical acceleration components (equal amplitudes, unit total RMS).
    pub accel: Vec<Component>,
    /// Roll jitter components.
    pub roll: Vec<Component>,
    /// Pitch jitter components.
    pub pitch: Vec<Component>,
    /// Speed at which the gain is 1, m/s.
    pub reference_speed: f64,
    /// Gain at standstill (grows linearly with speed).
    pub gain_at_rest: f64,
    /// RMS roll/pitch jitter per m/s^2 of vertical RMS, rad.
    pub angle_per_accel: f64,
}

fn components(rng: &mut ChaCha8Rng, n: usize, band: (f64, f64)) -> Vec<Component> {
    (0..n)
        .map(|k| {
            let f = band.0 * (band.1 / band.0).powf(k as f64 / (n - 1) as f64);
            Component {
                frequency_hz: f * (1.0 + rng.random_range(-FREQUENCY_SPREAD..FREQUENCY_SPREAD)),
                phase: rng.random_range(0.0..TAU),
            }
        })
        .collect()
}

/// Sum of equal-amplitude sinusoids with unit total RMS.
fn unit_signal(c: &[Component], t: f64) -> f64 {
    let amp = (2.0 / c.len().max(1) as f64).sqrt();
    c.iter()
        .map(|c| (TAU * c.frequency_hz * t + c.phase).sin())
        .sum::<f64>()
        * amp
}

impl VibrationModel {
    /// The model of `seed`.
    pub fn new(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5b1b_u64.rotate_left(36));
        Self {
            accel: components(&mut rng, ACCEL_COMPONENTS, ACCEL_BAND_HZ),
            roll: components(&mut rng, ANGLE_COMPONENTS, ANGLE_BAND_HZ),
            pitch: components(&mut rng, ANGLE_COMPONENTS, ANGLE_BAND_HZ),
            reference_speed: REFERENCE_SPEED,
            gain_at_rest: GAIN_AT_REST,
            angle_per_accel: ANGLE_PER_ACCEL,
        }
    }

    /// Vertical-acceleration RMS (m/s^2) over ground of strength `rms` at `speed` m/s.
    pub fn amplitude(&self, rms: f64, speed: f64) -> f64 {
        rms * (self.gain_at_rest + (1.0 - self.gain_at_rest) * speed / self.reference_speed)
    }

    /// The vibration at `t` seconds after the run start with RMS `amplitude` (m/s^2).
    pub fn sample(&self, t: f64, amplitude: f64) -> VibrationSample {
        let angle = amplitude * self.angle_per_accel;
        VibrationSample {
            accel_z: amplitude * unit_signal(&self.accel, t),
            roll: angle * unit_signal(&self.roll, t),
            pitch: angle * unit_signal(&self.pitch, t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_signal_has_unit_rms_and_the_band() {
        let m = VibrationModel::new(1);
        let n = 40_000;
        let rms = ((0..n)
            .map(|i| unit_signal(&m.accel, i as f64 / 400.0).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
        assert!((rms - 1.0).abs() < 0.05, "{rms}");
        assert!(m
            .accel
            .iter()
            .all(|c| (4.8..62.0).contains(&c.frequency_hz)));
        assert!(m.amplitude(1.0, 3.0) > m.amplitude(1.0, 0.5));
    }
}
