//! Where every KITTI file goes, and the timestamp lines.

use chrono::{DateTime, FixedOffset};
use irispath_ingest::role::SensorRole;
use std::path::PathBuf;

/// Which run role goes to which KITTI stream.
#[derive(Clone, Debug, PartialEq)]
pub struct KittiMapping {
    /// `image_00` (and the sync reference of KITTI frames): the IR camera, 16-bit.
    pub image_00: SensorRole,
    /// `image_02`: the RGB camera.
    pub image_02: Option<SensorRole>,
    /// `velodyne_points`: the VLP-32C.
    pub velodyne: SensorRole,
    /// Further point clouds, each in its own folder with the velodyne_points format.
    pub extra_clouds: Vec<(String, SensorRole)>,
}

impl Default for KittiMapping {
    fn default() -> Self {
        KittiMapping {
            image_00: SensorRole::Ir,
            image_02: Some(SensorRole::Rgb),
            velodyne: SensorRole::Velodyne,
            extra_clouds: vec![
                ("mid360_points".into(), SensorRole::Mid360),
                ("hap_points".into(), SensorRole::Hap),
            ],
        }
    }
}

impl KittiMapping {
    /// Every (folder, role) of the drive, cameras first.
    pub fn streams(&self) -> Vec<(String, SensorRole)> {
        let mut v = vec![("image_00".to_string(), self.image_00)];
        if let Some(r) = self.image_02 {
            v.push(("image_02".into(), r));
        }
        v.push(("velodyne_points".into(), self.velodyne));
        v.extend(self.extra_clouds.iter().cloned());
        v
    }
}

/// Paths of a KITTI raw drive.
#[derive(Clone, Debug)]
pub struct KittiRawLayout {
    /// What pykitti.raw takes as base_path.
    pub root: PathBuf,
    /// `YYYY_MM_DD`.
    pub date: String,
    pub drive: u32,
}

impl KittiRawLayout {
    /// `<root>/<date>/`.
    pub fn date_dir(&self) -> PathBuf {
        self.root.join(&self.date)
    }
    /// `<root>/<date>/<date>_drive_<NNNN>_sync/`.
    pub fn drive_dir(&self) -> PathBuf {
        self.date_dir()
            .join(format!("{}_drive_{:04}_sync", self.date, self.drive))
    }
    /// A frame file of a stream (`data/NNNNNNNNNN.<ext>`).
    pub fn frame(&self, stream: &str, index: usize, ext: &str) -> PathBuf {
        self.drive_dir()
            .join(stream)
            .join("data")
            .join(format!("{index:010}.{ext}"))
    }
    /// A stream's timestamps file.
    pub fn timestamps(&self, stream: &str, name: &str) -> PathBuf {
        self.drive_dir().join(stream).join(name)
    }
}

/// Paths of a KITTI odometry sequence.
#[derive(Clone, Debug)]
pub struct KittiOdometryLayout {
    /// Holds `sequences/` and `poses/`.
    pub root: PathBuf,
    pub sequence: u32,
}

impl KittiOdometryLayout {
    /// `sequences/NN/`.
    pub fn sequence_dir(&self) -> PathBuf {
        self.root
            .join("sequences")
            .join(format!("{:02}", self.sequence))
    }
    /// `image_N/NNNNNN.png` or `velodyne/NNNNNN.bin`.
    pub fn frame(&self, folder: &str, index: usize, ext: &str) -> PathBuf {
        self.sequence_dir()
            .join(folder)
            .join(format!("{index:06}.{ext}"))
    }
    /// `poses/NN.txt`, or `poses/NN_<source>.txt` for other sources.
    pub fn poses(&self, source: Option<&str>) -> PathBuf {
        let name = match source {
            None => format!("{:02}.txt", self.sequence),
            Some(s) => format!("{:02}_{s}.txt", self.sequence),
        };
        self.root.join("poses").join(name)
    }
}

/// A KITTI timestamp line (without the newline) in the run's local time (IST):
/// `YYYY-MM-DD HH:MM:SS.fffffffff`.
pub fn local_timestamp(stamp_ns: i64, offset: &FixedOffset) -> String {
    let secs = stamp_ns.div_euclid(1_000_000_000);
    let nanos = stamp_ns.rem_euclid(1_000_000_000) as u32;
    match DateTime::from_timestamp(secs, nanos) {
        Some(t) => t
            .with_timezone(offset)
            .format("%Y-%m-%d %H:%M:%S%.9f")
            .to_string(),
        None => "1970-01-01 00:00:00.000000000".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_are_ist_with_nine_digits() {
        let ist = FixedOffset::east_opt(19800).expect("offset");
        assert_eq!(
            local_timestamp(1_710_391_330_000_000_007, &ist),
            "2024-03-14 10:12:10.000000007"
        );
        let l = KittiRawLayout {
            root: "/o".into(),
            date: "2024_03_14".into(),
            drive: 3,
        };
        assert_eq!(
            l.frame("image_00", 12, "png"),
            PathBuf::from("/o/2024_03_14/2024_03_14_drive_0003_sync/image_00/data/0000000012.png")
        );
        let o = KittiOdometryLayout {
            root: "/k".into(),
            sequence: 7,
        };
        assert_eq!(
            o.frame("velodyne", 5, "bin"),
            PathBuf::from("/k/sequences/07/velodyne/000005.bin")
        );
        assert_eq!(
            o.poses(Some("liosam")),
            PathBuf::from("/k/poses/07_liosam.txt")
        );
    }
}
