//! The one error type of the crate.

use thiserror::Error;

/// Everything that can go wrong building, querying, reading or writing a calibration.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibError {
    /// A frame that is in no edge of the graph.
    #[error("unknown frame `{frame}`; known frames: [{}]", .known.join(", "))]
    UnknownFrame {
        /// The frame asked for.
        frame: String,
        /// Every frame of the graph, sorted.
        known: Vec<String>,
    },
    /// Two known frames with no chain of transforms between them.
    #[error(
        "no chain of transforms from `{from}` to `{to}`: `{from}` is connected to [{}], `{to}` to [{}]; add a transform between the two groups",
        .from_group.join(", "),
        .to_group.join(", ")
    )]
    NoLink {
        /// The frame whose pose was asked for.
        from: String,
        /// The reference frame.
        to: String,
        /// Every frame connected to `from` (itself included), sorted.
        from_group: Vec<String>,
        /// Every frame connected to `to` (itself included), sorted.
        to_group: Vec<String>,
    },
    /// A transform from a frame to itself.
    #[error("transform from `{frame}` to itself")]
    SelfEdge {
        /// The frame.
        frame: String,
    },
    /// A transform with a NaN or infinite component.
    #[error("transform `{parent}` -> `{child}` has a non-finite component")]
    NonFinitePose {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
    },
    /// A distortion model name this crate does not know.
    #[error("unknown distortion model `{model}`; expected one of {expected}")]
    UnknownDistortionModel {
        /// The name found.
        model: String,
        /// The names accepted, for the message.
        expected: &'static str,
    },
    /// Distortion coefficients of the wrong count or with unsupported terms set.
    #[error("distortion model `{model}`: expected {expected}, found {found}")]
    BadDistortion {
        /// The model name.
        model: String,
        /// What was expected, in words.
        expected: &'static str,
        /// What was found, in words.
        found: String,
    },
    /// A camera matrix or image size that cannot describe a camera.
    #[error("bad intrinsics: {reason}")]
    BadIntrinsics {
        /// What is wrong.
        reason: String,
    },
    /// A camera_info entry that could not be used.
    #[error("camera_info of frame `{frame}`: {source}")]
    CameraInfo {
        /// The camera_info frame_id.
        frame: String,
        /// What is wrong with it.
        #[source]
        source: Box<CalibError>,
    },
    /// Two camera_info entries for one frame that disagree.
    #[error("camera_info of frame `{frame}` given twice with different values")]
    ConflictingCameraInfo {
        /// The frame_id.
        frame: String,
    },
    /// A YAML text that is not YAML at all.
    #[error("calibration YAML: {message}")]
    YamlSyntax {
        /// The parser's message (with line and column).
        message: String,
    },
    /// A YAML calibration with a missing, unexpected or malformed entry.
    #[error("calibration YAML: {path}: {message}")]
    Yaml {
        /// Key path of the entry, e.g. `transforms[2].rotation`.
        path: String,
        /// What was expected and what was found.
        message: String,
    },
    /// A KITTI calibration file with a missing or malformed entry.
    #[error("{file}{}{}: {message}", line_part(.line), key_part(.key))]
    Kitti {
        /// File name, e.g. `calib_cam_to_cam.txt`.
        file: String,
        /// 1-based line, where the problem is on one line.
        line: Option<usize>,
        /// The key concerned (empty when none is).
        key: String,
        /// What was expected and what was found.
        message: String,
    },
    /// A KITTI frame name map that cannot be used.
    #[error("KITTI frame names: {reason}")]
    KittiNames {
        /// Why.
        reason: String,
    },
    /// Frames that cannot be renamed as asked.
    #[error("renaming frames: {reason}")]
    Rename {
        /// Why.
        reason: String,
    },
    /// A calibration YAML that breaks its schema (schemas/calibration.schema.json): every
    /// problem at once, each with its key path.
    #[error("calibration YAML: {} problem{}:\n{}", .problems.len(), if .problems.len() == 1 { "" } else { "s" }, .problems.iter().map(|p| format!("  {p}")).collect::<Vec<_>>().join("\n"))]
    Schema {
        /// `key: what was expected`, one per problem, sorted.
        problems: Vec<String>,
    },
    /// A problem with a file: its name, then the problem.
    #[error("{file}: {source}")]
    File {
        /// The file (or folder).
        file: String,
        /// What is wrong with it.
        #[source]
        source: Box<CalibError>,
    },
    /// A file that could not be read or written.
    #[error("{file}: {message}")]
    Io {
        /// The file.
        file: String,
        /// The system's message.
        message: String,
    },
    /// A calibration file in one of the exchange formats (ROS camera_info, Kalibr, URDF) with
    /// a missing or malformed entry.
    #[error("{format}{}: {key}: {message}", line_part(.line))]
    Format {
        /// The format, e.g. `Kalibr camchain`.
        format: &'static str,
        /// 1-based line, where known.
        line: Option<usize>,
        /// Key path or element of the entry.
        key: String,
        /// What was expected and what was found.
        message: String,
    },
    /// A calibration that a format cannot express at all.
    #[error("cannot write {format}: {reason}")]
    Export {
        /// The format.
        format: &'static str,
        /// Why.
        reason: String,
    },
    /// A calibration that the KITTI files cannot express.
    #[error("cannot write KITTI calibration: {reason}")]
    KittiExport {
        /// Why.
        reason: String,
    },
}

fn line_part(line: &Option<usize>) -> String {
    match line {
        Some(n) => format!(" line {n}"),
        None => String::new(),
    }
}

fn key_part(key: &str) -> String {
    if key.is_empty() {
        String::new()
    } else {
        format!(" ({key})")
    }
}
