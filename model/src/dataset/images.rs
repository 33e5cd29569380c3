//! The images of a pair: the IR as recorded (16-bit grey PNG) and the warped RGB (RGBA PNG,
//! alpha 0 where no RGB pixel maps), both in the IR pixel grid.

use crate::error::{ModelError, Result};
use std::path::Path;

/// Images larger than this are refused (no allocation from a header's claim).
pub const MAX_PIXELS: u64 = 1 << 26;

/// An IR image: raw counts, row-major.
pub struct IrImage {
    pub width: usize,
    pub height: usize,
    pub counts: Vec<u16>,
}

/// A warped RGB image: RGBA, row-major.
pub struct RgbaImage {
    pub width: usize,
    pub height: usize,
    pub rgba: Vec<u8>,
}

fn open(path: &Path) -> Result<(png::OutputInfo, Vec<u8>)> {
    let fmt = |what: String| ModelError::Format {
        path: path.to_path_buf(),
        what,
    };
    let f = std::fs::File::open(path).map_err(|e| ModelError::io(path, e))?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(f));
    dec.set_transformations(png::Transformations::IDENTITY);
    let mut reader = dec
        .read_info()
        .map_err(|e| fmt(format!("a PNG image: {e}")))?;
    let info = reader.info();
    if info.width as u64 * info.height as u64 > MAX_PIXELS {
        return Err(fmt(format!(
            "an image of at most {MAX_PIXELS} pixels, found {}x{}",
            info.width, info.height
        )));
    }
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| fmt("a PNG whose size fits in memory".into()))?;
    let mut buf = vec![0; size];
    let out = reader
        .next_frame(&mut buf)
        .map_err(|e| fmt(format!("a PNG image: {e}")))?;
    buf.truncate(out.buffer_size());
    Ok((out, buf))
}

/// Reads a 16-bit (or 8-bit) grey IR PNG.
pub fn read_ir(path: &Path) -> Result<IrImage> {
    let (info, buf) = open(path)?;
    let counts = match (info.color_type, info.bit_depth) {
        (png::ColorType::Grayscale, png::BitDepth::Sixteen) => buf
            .chunks_exact(2)
            .map(|c| u16::from_be_bytes([c[0], c[1]]))
            .collect(),
        (png::ColorType::Grayscale, png::BitDepth::Eight) => {
            buf.iter().map(|v| *v as u16).collect()
        }
        (c, d) => {
            return Err(ModelError::Format {
                path: path.to_path_buf(),
                what: format!("a grey 8- or 16-bit IR image, found {c:?} {d:?}"),
            })
        }
    };
    Ok(IrImage {
        width: info.width as usize,
        height: info.height as usize,
        counts,
    })
}

/// Reads an 8-bit RGBA PNG (the warped RGB).
pub fn read_rgba(path: &Path) -> Result<RgbaImage> {
    let (info, buf) = open(path)?;
    if info.color_type != png::ColorType::Rgba || info.bit_depth != png::BitDepth::Eight {
        return Err(ModelError::Format {
            path: path.to_path_buf(),
            what: format!(
                "an 8-bit RGBA warped RGB image, found {:?} {:?}",
                info.color_type, info.bit_depth
            ),
        });
    }
    Ok(RgbaImage {
        width: info.width as usize,
        height: info.height as usize,
        rgba: buf,
    })
}

/// The IR frame and the warped RGB of one pair (paths relative to the pairs folder), which
/// must be of one size.
pub fn read_pair(
    pairs_dir: &Path,
    ir_path: impl AsRef<Path>,
    rgb_path: impl AsRef<Path>,
) -> Result<(IrImage, RgbaImage)> {
    let ir = read_ir(&pairs_dir.join(&ir_path))?;
    let rgb = read_rgba(&pairs_dir.join(&rgb_path))?;
    if (rgb.width, rgb.height) != (ir.width, ir.height) {
        return Err(ModelError::Format {
            path: pairs_dir.join(rgb_path),
            what: format!(
                "a warped RGB of the IR's {}x{}, found {}x{}",
                ir.width, ir.height, rgb.width, rgb.height
            ),
        });
    }
    Ok((ir, rgb))
}
