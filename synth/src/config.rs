//! Run configuration and its validation.

use serde::{Deserialize, Serialize};

/// Seed used by [`SynthConfig::new`].
pub const DEFAULT_SEED: u64 = 0x1215_2024_0314_0001;

/// Longest run a config may ask for, in seconds.
pub const MAX_SECONDS: f64 = 3600.0;
/// Smallest accepted image side, in pixels.
pub const MIN_IMAGE_SIDE: u32 = 16;
/// Largest accepted image side, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 8192;

/// RGB size of the real BlackFly S stream; every size-dependent quantity scales from it.
pub const REFERENCE_RGB_SIZE: (u32, u32) = (2048, 1536);
/// IR size of the real Hadron stream when the RGB stream has [`REFERENCE_RGB_SIZE`].
pub const REFERENCE_IR_SIZE: (u32, u32) = (640, 512);
/// Smallest IR side produced by [`SynthConfig::ir_size`].
const MIN_IR_SIDE: u32 = 8;

/// What to synthesise: duration, lighting, image size and seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SynthConfig {
    /// Run length in seconds (0 < seconds <= 3600).
    pub seconds: f64,
    /// Night run (dark RGB, night temperatures, evening start time) instead of a day run.
    pub night: bool,
    /// RGB image size (width, height); the IR size, intrinsics and LiDAR densities follow it.
    pub rgb_size: (u32, u32),
    /// Seed of every random choice (route, layout, noise).
    pub seed: u64,
}

/// Why a config or truth file cannot be turned into a scenario.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SynthError {
    /// The duration is not finite, not positive or longer than [`MAX_SECONDS`].
    #[error("run length must be in (0, {max}] seconds, got {seconds}")]
    BadDuration {
        /// The rejected duration.
        seconds: f64,
        /// The largest accepted duration.
        max: f64,
    },
    /// An image side is outside [`MIN_IMAGE_SIDE`]..=[`MAX_IMAGE_SIDE`].
    #[error("RGB image size {width}x{height} outside {min}..={max} pixels per side")]
    BadImageSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// Smallest accepted side.
        min: u32,
        /// Largest accepted side.
        max: u32,
    },
    /// No terrain layout variant made the route cross every class for long enough.
    #[error("no terrain layout among {attempts} tries lets the route cross every class")]
    LayoutUnsatisfiable {
        /// How many layout variants were tried.
        attempts: u32,
    },
    /// A lab scene option is out of range.
    #[error("lab scene: {what}")]
    BadLab {
        /// What is wrong.
        what: String,
    },
    /// A truth file does not describe a scenario this code can rebuild.
    #[error("truth does not match this generator: {what}")]
    TruthMismatch {
        /// What differs.
        what: String,
    },
}

impl SynthConfig {
    /// A config with the fixed [`DEFAULT_SEED`].
    pub fn new(seconds: f64, night: bool, rgb_size: (u32, u32)) -> Self {
        Self {
            seconds,
            night,
            rgb_size,
            seed: DEFAULT_SEED,
        }
    }

    /// IR image size: 640x512 for a 2048x1536 RGB stream, each side scaled by the RGB side's
    /// factor otherwise, rounded to an even number and at least 8.
    pub fn ir_size(&self) -> (u32, u32) {
        let side = |rgb: u32, rgb_ref: u32, ir_ref: u32| -> u32 {
            let scaled = f64::from(rgb) * f64::from(ir_ref) / f64::from(rgb_ref);
            let even = 2 * (scaled / 2.0).round() as u32;
            even.max(MIN_IR_SIDE)
        };
        (
            side(self.rgb_size.0, REFERENCE_RGB_SIZE.0, REFERENCE_IR_SIZE.0),
            side(self.rgb_size.1, REFERENCE_RGB_SIZE.1, REFERENCE_IR_SIZE.1),
        )
    }

    /// Density factor of size-dependent sampling (LiDAR columns and points): RGB width over
    /// 2048, at most 1.
    pub fn density_scale(&self) -> f64 {
        (f64::from(self.rgb_size.0) / f64::from(REFERENCE_RGB_SIZE.0)).min(1.0)
    }

    /// Run length in nanoseconds (rounded).
    pub fn duration_ns(&self) -> u64 {
        (self.seconds * 1e9).round() as u64
    }

    /// Checks the ranges documented on [`SynthError`].
    pub fn validate(&self) -> Result<(), SynthError> {
        if !self.seconds.is_finite() || self.seconds <= 0.0 || self.seconds > MAX_SECONDS {
            return Err(SynthError::BadDuration {
                seconds: self.seconds,
                max: MAX_SECONDS,
            });
        }
        let (w, h) = self.rgb_size;
        let ok = |s: u32| (MIN_IMAGE_SIDE..=MAX_IMAGE_SIDE).contains(&s);
        if !ok(w) || !ok(h) {
            return Err(SynthError::BadImageSize {
                width: w,
                height: h,
                min: MIN_IMAGE_SIDE,
                max: MAX_IMAGE_SIDE,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ir_size_follows_rgb_size() {
        let ir = |w, h| SynthConfig::new(1.0, false, (w, h)).ir_size();
        assert_eq!(ir(2048, 1536), (640, 512));
        assert_eq!(ir(1024, 768), (320, 256));
        assert_eq!(ir(256, 192), (80, 64));
        assert_eq!(ir(64, 48), (20, 16));
        assert_eq!(ir(16, 16), (8, 8));
        let (w, h) = ir(333, 251);
        assert!(w % 2 == 0 && h % 2 == 0);
    }

    #[test]
    fn validation_rejects_bad_configs() {
        let bad = |seconds, size| SynthConfig::new(seconds, false, size).validate();
        assert!(bad(1.0, (64, 48)).is_ok());
        assert!(bad(3600.0, (8192, 16)).is_ok());
        for s in [0.0, -1.0, 3600.5, f64::NAN, f64::INFINITY] {
            assert!(
                matches!(bad(s, (64, 48)), Err(SynthError::BadDuration { .. })),
                "{s}"
            );
        }
        for size in [(15, 48), (64, 15), (8193, 48), (64, 9000), (0, 0)] {
            assert!(
                matches!(bad(1.0, size), Err(SynthError::BadImageSize { .. })),
                "{size:?}"
            );
        }
    }
}
