//! Which message of which role goes to which files.

use super::{ConvertOptions, Target};
use crate::odometry::Trajectory;
use crate::run::Run;
use irispath_calib::Calibration;
use irispath_ingest::role::SensorRole;
use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

/// What a conversion works from.
pub(crate) struct Context<'a> {
    pub run: &'a Run,
    pub cal: &'a Calibration,
    /// The frame id of each role.
    pub frames: &'a BTreeMap<SensorRole, String>,
    /// The primary odometry, anchored.
    pub primary: &'a Trajectory,
    /// Every loaded source, anchored.
    pub sources: &'a [Trajectory],
    pub opts: &'a ConvertOptions,
    pub sync_tolerance_ns: i64,
}

impl Context<'_> {
    /// The frame id of a role, or an error naming it.
    pub fn frame(&self, role: SensorRole) -> Result<&str, super::ConvertError> {
        self.frames.get(&role).map(String::as_str).ok_or_else(|| {
            super::ConvertError::Data(format!(
                "no frame id for role {} (no messages, or set [calibration.frames])",
                role.name()
            ))
        })
    }

    /// The root folder of a target.
    pub fn root(&self, t: Target) -> PathBuf {
        self.opts.out.join(t.name())
    }

    /// Interpolation bounds of the manifest.
    pub fn bounds(&self) -> (i64, i64) {
        self.run.manifest.odometry.bounds_ns()
    }
}

/// How a file is encoded from its message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum FileKind {
    /// PNG of the image (16-bit for mono16, 8-bit RGB for colour).
    Png,
    /// JPEG (a compressed JPEG message is written as it is).
    Jpeg,
    /// KITTI velodyne `.bin`.
    KittiBin,
    /// nuScenes `.pcd.bin`.
    PcdBin,
}

/// One file to write from a message.
#[derive(Clone, Debug)]
pub(crate) struct Output {
    pub target: Target,
    pub kind: FileKind,
    pub path: PathBuf,
}

/// Every file of the message pass, by (role, ordinal of the message in its role's stream).
#[derive(Default)]
pub(crate) struct Plan {
    pub wants: HashMap<(SensorRole, usize), Vec<Output>>,
}

impl Plan {
    /// Adds a file for a message.
    pub fn add(&mut self, role: SensorRole, ordinal: usize, output: Output) {
        self.wants.entry((role, ordinal)).or_default().push(output);
    }

    /// The roles whose messages are needed.
    pub fn roles(&self) -> Vec<SensorRole> {
        let mut r: Vec<SensorRole> = self.wants.keys().map(|k| k.0).collect();
        r.sort();
        r.dedup();
        r
    }

    /// How many files a target gets from the pass.
    pub fn files_of(&self, t: Target) -> u64 {
        self.wants
            .values()
            .flatten()
            .filter(|o| o.target == t)
            .count() as u64
    }
}
