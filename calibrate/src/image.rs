//! Grey images in memory (f32), decoded from camera messages, and their thumbnails.

use irispath_converters::encode::{DecodedImage, PixelFormat};

/// A grey image, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Gray {
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
    /// Values (8-bit scale for RGB, raw counts for thermal).
    pub data: Vec<f32>,
}

/// Thumbnail side, cells (a frame is compared with the next on these block means).
pub const THUMB_W: usize = 32;
/// Thumbnail height, cells.
pub const THUMB_H: usize = 24;

impl Gray {
    /// An image of zeros.
    pub fn zeros(width: usize, height: usize) -> Gray {
        Gray {
            width,
            height,
            data: vec![0.0; width * height],
        }
    }

    /// The grey value of a decoded camera image (luma for colour).
    pub fn from_decoded(img: &DecodedImage) -> Gray {
        let (w, h) = (img.width as usize, img.height as usize);
        let data: Vec<f32> = match img.format {
            PixelFormat::Gray8 => img.data.iter().map(|&v| f32::from(v)).collect(),
            PixelFormat::Gray16 => img
                .data
                .chunks_exact(2)
                .map(|p| f32::from(u16::from_be_bytes([p[0], p[1]])))
                .collect(),
            PixelFormat::Rgb8 => img
                .data
                .chunks_exact(3)
                .map(|p| {
                    0.299 * f32::from(p[0]) + 0.587 * f32::from(p[1]) + 0.114 * f32::from(p[2])
                })
                .collect(),
            PixelFormat::Rgba8 => img
                .data
                .chunks_exact(4)
                .map(|p| {
                    0.299 * f32::from(p[0]) + 0.587 * f32::from(p[1]) + 0.114 * f32::from(p[2])
                })
                .collect(),
        };
        let mut data = data;
        data.resize(w * h, 0.0);
        Gray {
            width: w,
            height: h,
            data,
        }
    }

    /// Value at integer pixel (clamped to the image).
    pub fn at(&self, x: isize, y: isize) -> f32 {
        let x = x.clamp(0, self.width as isize - 1) as usize;
        let y = y.clamp(0, self.height as isize - 1) as usize;
        self.data[y * self.width + x]
    }

    /// Bilinear sample at (x, y); None outside.
    pub fn sample(&self, x: f64, y: f64) -> Option<f32> {
        if x < 0.0 || y < 0.0 || x > (self.width - 1) as f64 || y > (self.height - 1) as f64 {
            return None;
        }
        let (x0, y0) = (x.floor() as isize, y.floor() as isize);
        let (fx, fy) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
        let v = self.at(x0, y0) * (1.0 - fx) * (1.0 - fy)
            + self.at(x0 + 1, y0) * fx * (1.0 - fy)
            + self.at(x0, y0 + 1) * (1.0 - fx) * fy
            + self.at(x0 + 1, y0 + 1) * fx * fy;
        Some(v)
    }

    /// Block means on a [`THUMB_W`] x [`THUMB_H`] grid.
    pub fn thumbnail(&self) -> Vec<f32> {
        let mut sums = vec![0.0f64; THUMB_W * THUMB_H];
        let mut counts = vec![0u32; THUMB_W * THUMB_H];
        for y in 0..self.height {
            let ty = y * THUMB_H / self.height.max(1);
            for x in 0..self.width {
                let tx = x * THUMB_W / self.width.max(1);
                sums[ty * THUMB_W + tx] += f64::from(self.data[y * self.width + x]);
                counts[ty * THUMB_W + tx] += 1;
            }
        }
        sums.iter()
            .zip(&counts)
            .map(|(s, &c)| {
                if c == 0 {
                    0.0
                } else {
                    (s / f64::from(c)) as f32
                }
            })
            .collect()
    }

    /// The values at the `lo` and `hi` quantiles (0..1).
    pub fn quantiles(&self, lo: f64, hi: f64) -> (f32, f32) {
        let mut v = self.data.clone();
        if v.is_empty() {
            return (0.0, 1.0);
        }
        let q = |v: &mut Vec<f32>, p: f64| {
            let k = ((v.len() - 1) as f64 * p).round() as usize;
            *v.select_nth_unstable_by(k, f32::total_cmp).1
        };
        (q(&mut v, lo), q(&mut v, hi))
    }

    /// The image scaled so that the `lo`..`hi` quantiles map to 0..1 (clamped).
    pub fn normalised(&self, lo: f64, hi: f64) -> Gray {
        let (a, b) = self.quantiles(lo, hi);
        let span = (b - a).max(1e-6);
        Gray {
            width: self.width,
            height: self.height,
            data: self
                .data
                .iter()
                .map(|v| ((v - a) / span).clamp(0.0, 1.0))
                .collect(),
        }
    }
}
