//! The lab: the rig standing still in a room each seed lays out anew, for targetless
//! calibration. Boxes and posters at 1.5-5 m (some low, some high), RGB with shading, noise and
//! lens distortion, Mid360 reflectivity with gains of its own (some faces inverted against the
//! albedo, an incidence term, range noise, mixed returns at silhouettes), a thermal field that
//! shares only some boundaries and has features of its own, noise and fixed pattern; /tf_static
//! holds the camera extrinsics perturbed by the asked angle and distance (directions drawn
//! from the seed), the truth goes to the sidecar.

mod appearance;
mod geometry;
mod imaging;
mod layout;
mod pattern;
mod recording;
mod scan;
mod truth;

pub use layout::{SolidKind, SolidRecord, OBJECT_RANGE_M};
pub use recording::write_lab_recording;
pub use truth::{perturbation, rows, LabFrames, LabTruth, Matrix4Rows};

use crate::config::{SynthConfig, SynthError};
use crate::rig::{Frame, Rig};
use nalgebra::Isometry3;

/// Largest accepted perturbation, degrees.
pub const MAX_PERTURB_DEG: f64 = 20.0;
/// Largest accepted perturbation, centimetres.
pub const MAX_PERTURB_CM: f64 = 50.0;
/// Longest lab run, seconds.
pub const MAX_LAB_SECONDS: f64 = 60.0;
/// Camera frame rate of the lab run, Hz.
pub const LAB_CAMERA_HZ: f64 = 5.0;

/// What lab run to write.
#[derive(Clone, Debug, PartialEq)]
pub struct LabConfig {
    /// Seed of the layout, the perturbation directions and the noise.
    pub seed: u64,
    /// Rotation of each camera's /tf_static away from the truth, degrees.
    pub perturb_deg: f64,
    /// Translation of each camera's /tf_static away from the truth, centimetres.
    pub perturb_cm: f64,
    /// RGB size (the IR size follows it as in the drive runs).
    pub rgb_size: (u32, u32),
    /// Length of the (still) run, seconds.
    pub seconds: f64,
}

impl LabConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), SynthError> {
        SynthConfig::new(self.seconds.min(1.0), false, self.rgb_size).validate()?;
        let bad = |what: String| Err(SynthError::BadLab { what });
        if !(0.0..=MAX_PERTURB_DEG).contains(&self.perturb_deg) {
            return bad(format!(
                "perturbation of {} deg outside 0..={MAX_PERTURB_DEG}",
                self.perturb_deg
            ));
        }
        if !(0.0..=MAX_PERTURB_CM).contains(&self.perturb_cm) {
            return bad(format!(
                "perturbation of {} cm outside 0..={MAX_PERTURB_CM}",
                self.perturb_cm
            ));
        }
        if !(self.seconds > 0.0 && self.seconds <= MAX_LAB_SECONDS) {
            return bad(format!(
                "run length {} s outside (0, {MAX_LAB_SECONDS}]",
                self.seconds
            ));
        }
        Ok(())
    }

    /// The synth config giving the rig (intrinsics, LiDAR density) at this size.
    fn synth_config(&self) -> SynthConfig {
        let mut c = SynthConfig::new(self.seconds, false, self.rgb_size);
        c.seed = self.seed;
        c
    }
}

/// The rig of a lab run: true extrinsics and the perturbed ones written to /tf_static.
#[derive(Clone, Debug)]
pub struct LabRig {
    /// The true rig.
    pub rig: Rig,
    /// Pose of the RGB optical frame in base_link as /tf_static has it.
    pub rgb_guess: Isometry3<f64>,
    /// Pose of the IR optical frame in base_link as /tf_static has it.
    pub ir_guess: Isometry3<f64>,
}

impl LabRig {
    /// The rig for `cfg`: each camera's transform from the Mid360 moved by its own
    /// perturbation (x_cam_guess = P x_cam_true).
    pub fn new(cfg: &LabConfig) -> LabRig {
        let rig = Rig::new(&cfg.synth_config());
        let guess = |frame: Frame, salt: u64| {
            let p = perturbation(cfg.seed, salt, cfg.perturb_deg, cfg.perturb_cm);
            rig.extrinsic(frame) * p.inverse()
        };
        LabRig {
            rgb_guess: guess(Frame::RgbCameraOptical, 1),
            ir_guess: guess(Frame::IrCameraOptical, 2),
            rig,
        }
    }

    /// x_camera = T x_mid360 for a camera pose in base_link.
    pub fn camera_from_mid360(&self, camera_in_base: &Isometry3<f64>) -> Isometry3<f64> {
        camera_in_base.inverse() * self.rig.livox_mid360
    }
}
