//! Message payloads to the files datasets hold: PNG images (16-bit IR with raw counts kept,
//! 8-bit RGB), JPEG, and point files (KITTI `.bin`, nuScenes `.pcd.bin`), with fixed encoder
//! settings so the same input always gives the same bytes.

mod clouds;
mod images;

pub use clouds::{cloud_points, kitti_bin, nuscenes_pcd_bin, CloudPoint, CloudSource};
pub use images::{decode_compressed, decode_image, jpeg, png, DecodedImage, PixelFormat};

/// Why a message could not be turned into a file.
#[derive(Debug, thiserror::Error)]
pub enum EncodeError {
    #[error("{0}")]
    Unsupported(String),
    #[error("{0}")]
    Codec(String),
}
