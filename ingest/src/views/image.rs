//! Camera messages.

use super::{header, Header, MessageView, StructRef, ViewError};
use crate::codec::Value;
use crate::msgdef::Schema;

/// `sensor_msgs/Image`: the pixels borrow the payload.
#[derive(Clone, Debug)]
pub struct ImageView<'a> {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub encoding: String,
    pub is_bigendian: bool,
    pub step: u32,
    pub data: &'a [u8],
}

impl<'a> MessageView<'a> for ImageView<'a> {
    const TYPE: &'static str = "sensor_msgs/Image";
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError> {
        let s = StructRef::root(schema, value, Self::TYPE)?;
        let v = ImageView {
            header: header(&s)?,
            height: s.u32(&["height"])?,
            width: s.u32(&["width"])?,
            encoding: s.string(&["encoding"])?,
            is_bigendian: s.bool(&["is_bigendian"])?,
            step: s.u32(&["step"])?,
            data: s.bytes(&["data"])?,
        };
        let need = u64::from(v.step) * u64::from(v.height);
        if (v.data.len() as u64) < need {
            return Err(ViewError::Field {
                type_name: Self::TYPE.into(),
                field: "data".into(),
                what: format!("step x height = {need} bytes, found {}", v.data.len()),
            });
        }
        Ok(v)
    }
}

impl ImageView<'_> {
    /// Bytes per pixel of the encoding, when it is a plain one.
    pub fn bytes_per_pixel(&self) -> Option<u32> {
        Some(match self.encoding.as_str() {
            "mono8" | "8UC1" | "bayer_rggb8" | "bayer_bggr8" | "bayer_gbrg8" | "bayer_grbg8" => 1,
            "mono16" | "16UC1" | "16SC1" => 2,
            "rgb8" | "bgr8" | "8UC3" => 3,
            "rgba8" | "bgra8" | "8UC4" | "32FC1" => 4,
            "rgb16" | "bgr16" | "16UC3" => 6,
            _ => return None,
        })
    }

    /// Row `y` of the image (width x bytes per pixel, without row padding).
    pub fn row(&self, y: u32) -> Option<&[u8]> {
        let bpp = self.bytes_per_pixel()? as usize;
        let start = y as usize * self.step as usize;
        self.data.get(start..start + self.width as usize * bpp)
    }
}

/// `sensor_msgs/CompressedImage`: the compressed bytes borrow the payload.
#[derive(Clone, Debug)]
pub struct CompressedImageView<'a> {
    pub header: Header,
    pub format: String,
    pub data: &'a [u8],
}

impl<'a> MessageView<'a> for CompressedImageView<'a> {
    const TYPE: &'static str = "sensor_msgs/CompressedImage";
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError> {
        let s = StructRef::root(schema, value, Self::TYPE)?;
        Ok(CompressedImageView {
            header: header(&s)?,
            format: s.string(&["format"])?,
            data: s.bytes(&["data"])?,
        })
    }
}

/// `sensor_msgs/CameraInfo` (ROS1 `D K R P` or ROS2 `d k r p`).
#[derive(Clone, Debug, PartialEq)]
pub struct CameraInfoView {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub distortion_model: String,
    pub d: Vec<f64>,
    pub k: [f64; 9],
    pub r: [f64; 9],
    pub p: [f64; 12],
}

impl<'a> MessageView<'a> for CameraInfoView {
    const TYPE: &'static str = "sensor_msgs/CameraInfo";
    fn from_value(schema: &Schema, value: &Value<'a>) -> Result<Self, ViewError> {
        let s = StructRef::root(schema, value, Self::TYPE)?;
        Ok(CameraInfoView {
            header: header(&s)?,
            height: s.u32(&["height"])?,
            width: s.u32(&["width"])?,
            distortion_model: s.string(&["distortion_model"])?,
            d: s.f64_vec(&["d", "D"])?,
            k: s.f64s(&["k", "K"])?,
            r: s.f64s(&["r", "R"])?,
            p: s.f64s(&["p", "P"])?,
        })
    }
}
