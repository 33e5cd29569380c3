//! Point files: N x k little-endian float32 (KITTI .bin with k = 4, nuScenes .pcd.bin with k = 5),
//! read in bounded chunks.

use std::io::Read;

use crate::frames::FrameFiles;
use crate::problem::{rec, Findings};
use crate::tree::{join, Tree};

const FLOAT_BYTES: usize = 4;
/// Points read per chunk: bounded memory whatever the file size.
const POINTS_PER_CHUNK: usize = 16 * 1024;

const CHECK_SIZE: &str = "point file size";
const CHECK_FINITE: &str = "point values finite";
const CHECK_RANGE: &str = "point value range";
const CHECK_READ: &str = "point file readable";

/// A rule on one column of every point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ColumnRule {
    /// 0-based column.
    pub column: usize,
    /// Smallest allowed value.
    pub min: f32,
    /// Largest allowed value.
    pub max: f32,
    /// Whether the value must be a whole number.
    pub whole: bool,
}

/// The layout of a point file.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PointFormat {
    /// Column names; their count is the floats per point.
    pub columns: &'static [&'static str],
    /// Rules on single columns.
    pub rules: &'static [ColumnRule],
    /// How the format is described in problems.
    pub describe: &'static str,
}

/// KITTI velodyne_points (and irispath's mid360_points, hap_points): x y z reflectance in [0, 1].
pub(crate) const KITTI_POINTS: PointFormat = PointFormat {
    columns: &["x", "y", "z", "reflectance"],
    rules: &[ColumnRule {
        column: 3,
        min: 0.0,
        max: 1.0,
        whole: false,
    }],
    describe: "N x 4 float32 (x y z reflectance)",
};

/// The largest ring index accepted in a nuScenes lidar file.
const MAX_RING: f32 = 65535.0;

/// nuScenes lidar `.pcd.bin`: x y z intensity ring, the ring a whole number.
pub(crate) const NUSCENES_LIDAR: PointFormat = PointFormat {
    columns: &["x", "y", "z", "intensity", "ring"],
    rules: &[ColumnRule {
        column: 4,
        min: 0.0,
        max: MAX_RING,
        whole: true,
    }],
    describe: "N x 5 float32 (x y z intensity ring)",
};

impl PointFormat {
    fn point_bytes(&self) -> usize {
        self.columns.len() * FLOAT_BYTES
    }
}

/// First offence against one rule, and how many points offend.
#[derive(Clone, Copy, Debug, Default)]
struct Offence {
    first: Option<(u64, usize, f32)>,
    points: u64,
}

impl Offence {
    fn note(&mut self, point: u64, column: usize, value: f32) {
        if self.first.is_none() {
            self.first = Some((point, column, value));
        }
        self.points += 1;
    }
}

/// Checks the point file `rel`: size, values, column rules (one problem per rule and file).
pub(crate) fn check_point_file(
    tree: &Tree,
    rel: &str,
    format: &PointFormat,
    findings: &mut Findings,
) {
    findings.files_checked += 1;
    let size = match tree.size(rel) {
        Ok(size) => size,
        Err(e) => {
            findings.add(
                CHECK_READ,
                rel,
                None,
                format!("a point file ({})", format.describe),
                e.to_string(),
            );
            return;
        }
    };
    let point_bytes = format.point_bytes() as u64;
    let points = size / point_bytes;
    let rest = size % point_bytes;
    if rest != 0 {
        findings.add(
            CHECK_SIZE,
            rel,
            None,
            format!(
                "a size that is a multiple of {point_bytes} bytes ({})",
                format.describe
            ),
            format!("{size} bytes: {points} whole points and {rest} bytes over"),
        );
    }
    if points == 0 {
        findings.add(
            CHECK_SIZE,
            rel,
            None,
            "at least one point",
            format!("{size} bytes"),
        );
        return;
    }
    if let Err(e) = scan(tree, rel, format, points, findings) {
        findings.add(
            CHECK_READ,
            rel,
            None,
            "a readable point file",
            e.to_string(),
        );
    }
}

/// What reading every whole point of a file found, for the rules of one [`PointFormat`].
#[derive(Clone, Debug)]
pub(crate) struct PointScan {
    points: u64,
    non_finite: Offence,
    offences: Vec<Offence>,
}

/// Reads points of one format from bytes that arrive in pieces of any size; a point split
/// across pieces is put together, bytes after the last whole point are left out.
#[derive(Clone, Debug)]
pub(crate) struct PointScanner {
    format: PointFormat,
    carry: Vec<u8>,
    scan: PointScan,
    values: Vec<f32>,
}

impl PointScanner {
    pub fn new(format: &PointFormat) -> Self {
        PointScanner {
            format: *format,
            carry: Vec::with_capacity(format.point_bytes()),
            scan: PointScan {
                points: 0,
                non_finite: Offence::default(),
                offences: vec![Offence::default(); format.rules.len()],
            },
            values: vec![0f32; format.columns.len()],
        }
    }

    /// Takes the next bytes of the file.
    pub fn feed(&mut self, mut bytes: &[u8]) {
        let point_bytes = self.format.point_bytes();
        if !self.carry.is_empty() {
            let need = point_bytes - self.carry.len();
            let take = need.min(bytes.len());
            self.carry.extend_from_slice(&bytes[..take]);
            bytes = &bytes[take..];
            if self.carry.len() < point_bytes {
                return;
            }
            let point = std::mem::take(&mut self.carry);
            self.points(&point);
            self.carry = point;
            self.carry.clear();
        }
        let whole = bytes.len() / point_bytes * point_bytes;
        self.points(&bytes[..whole]);
        self.carry.extend_from_slice(&bytes[whole..]);
    }

    fn points(&mut self, chunk: &[u8]) {
        let point_bytes = self.format.point_bytes();
        let scan = &mut self.scan;
        for raw in chunk.chunks_exact(point_bytes) {
            let point = scan.points;
            scan.points += 1;
            for (value, bytes) in self.values.iter_mut().zip(raw.chunks_exact(FLOAT_BYTES)) {
                *value = f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]);
            }
            if let Some(column) = self.values.iter().position(|v| !v.is_finite()) {
                scan.non_finite.note(point, column, self.values[column]);
                continue;
            }
            for (rule, offence) in self.format.rules.iter().zip(scan.offences.iter_mut()) {
                let v = self.values[rule.column];
                if v < rule.min || v > rule.max || (rule.whole && v.fract() != 0.0) {
                    offence.note(point, rule.column, v);
                }
            }
        }
    }

    /// The description of the format read.
    pub fn describe(&self) -> &'static str {
        self.format.describe
    }

    /// What the whole points read so far found.
    pub fn finish(self) -> PointScan {
        self.scan
    }
}

/// Reads every whole point from `reader`, in bounded chunks.
pub(crate) fn scan_reader(
    mut reader: impl Read,
    format: &PointFormat,
) -> Result<PointScan, crate::error::ReadError> {
    let mut scanner = PointScanner::new(format);
    let mut buffer = vec![0u8; POINTS_PER_CHUNK * format.point_bytes()];
    loop {
        let n = match reader.read(&mut buffer) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e.into()),
        };
        scanner.feed(&buffer[..n]);
    }
    Ok(scanner.finish())
}

fn scan(
    tree: &Tree,
    rel: &str,
    format: &PointFormat,
    points: u64,
    findings: &mut Findings,
) -> Result<(), crate::error::ReadError> {
    let scan = tree.scan_points(rel, format)?;
    if scan.points < points {
        return Err(crate::error::ReadError::Io(std::io::Error::new(
            std::io::ErrorKind::UnexpectedEof,
            format!("{} of {points} points readable", scan.points),
        )));
    }
    if let Some((point, column, value)) = scan.non_finite.first {
        findings.add(
            CHECK_FINITE,
            rel,
            rec(format!("point {point}")),
            "finite float32 values",
            format!(
                "{} = {value} ({} of {points} points not finite)",
                format.columns[column], scan.non_finite.points
            ),
        );
    }
    for (rule, offence) in format.rules.iter().zip(&scan.offences) {
        if let Some((point, column, value)) = offence.first {
            let whole = if rule.whole { "a whole number " } else { "" };
            findings.add(
                CHECK_RANGE,
                rel,
                rec(format!("point {point}")),
                format!(
                    "{} {whole}in [{}, {}]",
                    format.columns[column], rule.min, rule.max
                ),
                format!("{value} ({} of {points} points outside)", offence.points),
            );
        }
    }
    findings.records_checked += points;
    Ok(())
}

/// Checks every frame file of a points folder, in parallel, reporting in frame order.
pub(crate) fn check_point_frames(
    tree: &Tree,
    dir: &str,
    files: &FrameFiles,
    format: &PointFormat,
    findings: &mut Findings,
) {
    findings.check_each(&files.entries(), |(_, name), part| {
        check_point_file(tree, &join(dir, name), format, part);
    });
}
