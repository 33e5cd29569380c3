//! The calibration file of the project's `manifests/` folder: human-editable YAML.
//!
//! ```yaml
//! version: 1                      # optional; 1 is the only version
//! rig: copernicus                 # becomes Calibration::source
//! transforms:                     # pose of child in parent (x_parent = T x_child)
//!   - parent: base_link
//!     child: velodyne
//!     translation: [0.0, 0.0, 1.1]          # metres
//!     rotation: [0.0, 0.0, 0.0, 1.0]        # unit quaternion x y z w
//!   - parent: base_link
//!     child: ir_camera_link
//!     translation: [0.45, -0.18, 0.7]
//!     rpy_deg: [0.0, 12.0, 0.0]             # or roll pitch yaw in degrees (R = Rz Ry Rx)
//! cameras:                        # keyed by optical frame (z forward, x right, y down)
//!   ir_camera_optical:
//!     width: 640
//!     height: 512
//!     model: plumb_bob                      # plumb_bob | equidistant | none
//!     K: [686.3, 0.0, 321.3, 0.0, 686.3, 253.4, 0.0, 0.0, 1.0]
//!     D: [-0.12, 0.09, -0.0008, 0.0005, -0.02]  # 5 for plumb_bob, 4 for equidistant
//! ```
//!
//! Unknown keys are errors (a typo must not pass silently); so are two transforms between the
//! same two frames. The full description is in `calib/README.md`.

mod node;
mod read;
mod schema;
pub(crate) mod write;

pub use read::read_yaml;
pub use schema::{check_yaml, load_yaml, CALIBRATION_SCHEMA};
pub use write::write_yaml;

/// The format version this crate reads and writes.
pub const FORMAT_VERSION: u64 = 1;
/// How far a quaternion's norm may be from 1 before it is refused (within it, normalised).
pub const QUATERNION_TOLERANCE: f64 = 1.0e-3;
/// `model:` of the radial-tangential model.
pub const MODEL_PLUMB_BOB: &str = "plumb_bob";
/// `model:` of the Kannala-Brandt fisheye model.
pub const MODEL_EQUIDISTANT: &str = "equidistant";
/// `model:` of a distortion-free pinhole.
pub const MODEL_NONE: &str = "none";
