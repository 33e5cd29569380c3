//! One stream folder of a drive: `data/` frame files and their `timestamps.txt`.

use image::ColorType;

use crate::frames::{check_sequence, list_frames, FrameFiles, FrameNaming};
use crate::image_stream::{check_png_frames, PixelRule};
use crate::points::{check_point_frames, KITTI_POINTS};
use crate::problem::{line, Findings};
use crate::tree::{join, Tree};

use super::oxts::{check_dataformat, check_oxts_frames};
use super::timestamps::{check_timestamps, Timestamps};

const CHECK_FRAMES: &str = "kitti-raw frame files";
const CHECK_TIMESTAMP_FILES: &str = "kitti-raw timestamp files";

const FRAME_DIGITS: usize = 10;
const DATA: &str = "data";
const TIMESTAMPS: &str = "timestamps.txt";
/// Optional for point streams: when each scan started and ended.
const SCAN_TIMESTAMPS: [&str; 2] = ["timestamps_start.txt", "timestamps_end.txt"];

/// What a stream holds.
#[derive(Clone, Copy, Debug)]
pub(crate) enum StreamKind {
    /// Camera image_0X, X = the index.
    Camera(usize),
    /// N x 4 float32 point files.
    Points,
    /// One oxts line per frame.
    Oxts,
}

/// A stream a drive may have.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StreamSpec {
    /// Folder name.
    pub name: &'static str,
    /// What it holds.
    pub kind: StreamKind,
    /// Whether every drive must have it.
    pub required: bool,
    /// Why (for a problem).
    pub why: &'static str,
}

/// Every stream irispath writes, the sync reference (image_00) first.
pub(crate) const STREAMS: [StreamSpec; 8] = [
    StreamSpec {
        name: "image_00",
        kind: StreamKind::Camera(0),
        required: true,
        why: "the sync reference",
    },
    StreamSpec {
        name: "image_01",
        kind: StreamKind::Camera(1),
        required: false,
        why: "",
    },
    StreamSpec {
        name: "image_02",
        kind: StreamKind::Camera(2),
        required: false,
        why: "",
    },
    StreamSpec {
        name: "image_03",
        kind: StreamKind::Camera(3),
        required: false,
        why: "",
    },
    StreamSpec {
        name: "velodyne_points",
        kind: StreamKind::Points,
        required: false,
        why: "",
    },
    StreamSpec {
        name: "mid360_points",
        kind: StreamKind::Points,
        required: false,
        why: "",
    },
    StreamSpec {
        name: "hap_points",
        kind: StreamKind::Points,
        required: false,
        why: "",
    },
    StreamSpec {
        name: "oxts",
        kind: StreamKind::Oxts,
        required: true,
        why: "pykitti takes the frame count from oxts/timestamps.txt",
    },
];

/// Pixel formats of image_00..image_03: irispath's IR camera is image_00 (16-bit), the RGB one
/// image_02; image_01 / image_03 as in KITTI.
const CAMERA_PIXELS: [PixelRule; 4] = [
    PixelRule::Exactly(ColorType::L16, "image_00 is irispath's raw IR camera"),
    PixelRule::Exactly(ColorType::L8, "image_01 is gray in KITTI"),
    PixelRule::Exactly(ColorType::Rgb8, "image_02 is irispath's RGB camera"),
    PixelRule::Exactly(ColorType::Rgb8, "image_03 is colour in KITTI"),
];

/// What the drive needs to know about a stream.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct StreamSummary {
    /// Frame count (timestamps.txt lines, else frame files).
    pub frames: Option<usize>,
    /// Size of the first image of a camera stream.
    pub image_size: Option<(u32, u32)>,
}

fn naming(kind: StreamKind) -> FrameNaming {
    let extension = match kind {
        StreamKind::Camera(_) => ".png",
        StreamKind::Points => ".bin",
        StreamKind::Oxts => ".txt",
    };
    FrameNaming {
        digits: FRAME_DIGITS,
        extension,
    }
}

/// Checks the stream folder `dir` as `spec` describes it.
pub(crate) fn check_stream(
    tree: &Tree,
    dir: &str,
    spec: &StreamSpec,
    findings: &mut Findings,
) -> StreamSummary {
    let stamps_rel = join(dir, TIMESTAMPS);
    let stamps = check_timestamps(tree, &stamps_rel, findings);
    let naming = naming(spec.kind);
    let data = join(dir, DATA);
    let files = list_frames(tree, &data, &naming, CHECK_FRAMES, findings);
    let frames = stamps
        .as_ref()
        .map(Timestamps::len)
        .or(files.as_ref().map(FrameFiles::len));
    if let Some(files) = &files {
        match &stamps {
            Some(s) => check_sequence(
                files,
                s.len() as u64,
                &data,
                &naming,
                &stamps_rel,
                CHECK_FRAMES,
                findings,
            ),
            None => check_sequence(
                files,
                files.end(),
                &data,
                &naming,
                "the highest frame number",
                CHECK_FRAMES,
                findings,
            ),
        }
    }
    if frames == Some(0) {
        findings.add(CHECK_FRAMES, dir, None, "at least one frame", "0 frames");
    }
    let mut summary = StreamSummary {
        frames,
        image_size: None,
    };
    match (spec.kind, &files) {
        (StreamKind::Camera(camera), Some(files)) => {
            summary.image_size =
                check_png_frames(tree, &data, files, CAMERA_PIXELS[camera], findings);
        }
        (StreamKind::Points, files) => {
            if let Some(files) = files {
                check_point_frames(tree, &data, files, &KITTI_POINTS, findings);
            }
            check_scan_timestamps(tree, dir, stamps.as_ref(), findings);
        }
        (StreamKind::Oxts, files) => {
            if let Some(files) = files {
                check_oxts_frames(tree, &data, files, findings);
            }
            check_dataformat(tree, dir, findings);
        }
        (StreamKind::Camera(_), None) => {}
    }
    summary
}

/// timestamps_start.txt / timestamps_end.txt, when there: same format and count, start <= end.
fn check_scan_timestamps(
    tree: &Tree,
    dir: &str,
    main: Option<&Timestamps>,
    findings: &mut Findings,
) {
    let mut parsed = Vec::new();
    for name in SCAN_TIMESTAMPS {
        let rel = join(dir, name);
        if tree.kind(&rel).is_none() {
            parsed.push(None);
            continue;
        }
        let stamps = check_timestamps(tree, &rel, findings);
        if let (Some(stamps), Some(main)) = (&stamps, main) {
            if stamps.len() != main.len() {
                findings.add(
                    CHECK_TIMESTAMP_FILES,
                    &rel,
                    None,
                    format!("{} lines, as {TIMESTAMPS}", main.len()),
                    format!("{} lines", stamps.len()),
                );
            }
        }
        parsed.push(stamps.map(|s| (rel, s)));
    }
    if let [Some((_, start)), Some((end_rel, end))] = parsed.as_slice() {
        for (i, (s, e)) in start.values.iter().zip(&end.values).enumerate() {
            if let (Some((_, s)), Some((number, e))) = (s, e) {
                if e < s {
                    findings.add(
                        CHECK_TIMESTAMP_FILES,
                        end_rel,
                        line(*number),
                        format!("a scan end no earlier than its start ({s})"),
                        format!("{e} (frame {i})"),
                    );
                }
            }
        }
    }
}
