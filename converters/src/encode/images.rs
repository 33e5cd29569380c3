//! Images: decoded from `sensor_msgs/Image` (mono8, mono16, rgb8, bgr8, rgba8, bgra8) or
//! `CompressedImage` (JPEG, PNG); encoded as PNG (fast fdeflate, adaptive filter off: fixed
//! settings) or JPEG (quality 90).

use super::EncodeError;
use irispath_ingest::views::{CompressedImageView, ImageView};

/// JPEG quality of written camera images.
pub const JPEG_QUALITY: u8 = 90;

/// Pixel layout of a decoded image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PixelFormat {
    Gray8,
    /// 16-bit counts, native values (not bytes).
    Gray16,
    Rgb8,
    /// RGB plus alpha (warped images: alpha 0 where there is no source pixel).
    Rgba8,
}

/// An image in memory, rows packed.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodedImage {
    pub width: u32,
    pub height: u32,
    pub format: PixelFormat,
    /// Gray8/Rgb8: bytes; Gray16: big-endian sample pairs (PNG order).
    pub data: Vec<u8>,
}

/// Decodes a raw image message into packed rows.
pub fn decode_image(v: &ImageView<'_>) -> Result<DecodedImage, EncodeError> {
    let (w, h) = (v.width as usize, v.height as usize);
    let step = v.step as usize;
    let rows = |bpp: usize| -> Result<Vec<&[u8]>, EncodeError> {
        (0..h)
            .map(|y| {
                v.data
                    .get(y * step..y * step + w * bpp)
                    .ok_or_else(|| EncodeError::Codec(format!("image row {y} beyond its data")))
            })
            .collect()
    };
    let (format, data) = match v.encoding.as_str() {
        "mono8" | "8UC1" => (PixelFormat::Gray8, rows(1)?.concat()),
        "mono16" | "16UC1" => {
            let mut out = Vec::with_capacity(w * h * 2);
            for r in rows(2)? {
                for px in r.chunks_exact(2) {
                    let value = if v.is_bigendian {
                        u16::from_be_bytes([px[0], px[1]])
                    } else {
                        u16::from_le_bytes([px[0], px[1]])
                    };
                    out.extend_from_slice(&value.to_be_bytes());
                }
            }
            (PixelFormat::Gray16, out)
        }
        "rgb8" => (PixelFormat::Rgb8, rows(3)?.concat()),
        "bgr8" => (
            PixelFormat::Rgb8,
            rows(3)?
                .iter()
                .flat_map(|r| r.chunks_exact(3).flat_map(|p| [p[2], p[1], p[0]]))
                .collect(),
        ),
        "rgba8" => (
            PixelFormat::Rgb8,
            rows(4)?
                .iter()
                .flat_map(|r| r.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]))
                .collect(),
        ),
        "bgra8" => (
            PixelFormat::Rgb8,
            rows(4)?
                .iter()
                .flat_map(|r| r.chunks_exact(4).flat_map(|p| [p[2], p[1], p[0]]))
                .collect(),
        ),
        other => {
            return Err(EncodeError::Unsupported(format!(
                "image encoding `{other}` (mono8, mono16, rgb8, bgr8, rgba8, bgra8 are written)"
            )))
        }
    };
    Ok(DecodedImage {
        width: v.width,
        height: v.height,
        format,
        data,
    })
}

/// Decodes a compressed image (JPEG or PNG) to RGB or gray.
pub fn decode_compressed(v: &CompressedImageView<'_>) -> Result<DecodedImage, EncodeError> {
    let img = image::load_from_memory(v.data)
        .map_err(|e| EncodeError::Codec(format!("compressed image ({}): {e}", v.format)))?;
    Ok(match img {
        image::DynamicImage::ImageLuma8(g) => DecodedImage {
            width: g.width(),
            height: g.height(),
            format: PixelFormat::Gray8,
            data: g.into_raw(),
        },
        image::DynamicImage::ImageLuma16(g) => {
            let (w, h) = (g.width(), g.height());
            DecodedImage {
                width: w,
                height: h,
                format: PixelFormat::Gray16,
                data: g.into_raw().iter().flat_map(|v| v.to_be_bytes()).collect(),
            }
        }
        other => {
            let rgb = other.to_rgb8();
            DecodedImage {
                width: rgb.width(),
                height: rgb.height(),
                format: PixelFormat::Rgb8,
                data: rgb.into_raw(),
            }
        }
    })
}

/// PNG bytes (fast compression, fixed filter: deterministic).
pub fn png(img: &DecodedImage) -> Result<Vec<u8>, EncodeError> {
    let mut out = Vec::with_capacity(img.data.len() / 2 + 1024);
    {
        let mut enc = png::Encoder::new(&mut out, img.width, img.height);
        let (color, depth) = match img.format {
            PixelFormat::Gray8 => (png::ColorType::Grayscale, png::BitDepth::Eight),
            PixelFormat::Gray16 => (png::ColorType::Grayscale, png::BitDepth::Sixteen),
            PixelFormat::Rgb8 => (png::ColorType::Rgb, png::BitDepth::Eight),
            PixelFormat::Rgba8 => (png::ColorType::Rgba, png::BitDepth::Eight),
        };
        enc.set_color(color);
        enc.set_depth(depth);
        enc.set_compression(png::Compression::Fast);
        enc.set_filter(png::Filter::Paeth);
        let mut w = enc
            .write_header()
            .map_err(|e| EncodeError::Codec(format!("PNG: {e}")))?;
        w.write_image_data(&img.data)
            .map_err(|e| EncodeError::Codec(format!("PNG: {e}")))?;
        w.finish()
            .map_err(|e| EncodeError::Codec(format!("PNG: {e}")))?;
    }
    Ok(out)
}

/// JPEG bytes of an 8-bit image.
pub fn jpeg(img: &DecodedImage) -> Result<Vec<u8>, EncodeError> {
    let color = match img.format {
        PixelFormat::Gray8 => image::ExtendedColorType::L8,
        PixelFormat::Rgb8 => image::ExtendedColorType::Rgb8,
        PixelFormat::Gray16 | PixelFormat::Rgba8 => {
            return Err(EncodeError::Unsupported(
                "JPEG of a 16-bit or RGBA image".into(),
            ))
        }
    };
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, JPEG_QUALITY)
        .encode(&img.data, img.width, img.height, color)
        .map_err(|e| EncodeError::Codec(format!("JPEG: {e}")))?;
    Ok(out)
}
