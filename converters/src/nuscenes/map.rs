//! The map mask of a log: a PNG at 0.1 m per pixel, 255 where the vehicle drove (within a
//! corridor of its path), 0 elsewhere, covering the path with a margin wide enough for the
//! devkit's ego-centric map rendering.

use nalgebra::Vector2;

/// Metres per pixel (the devkit's MapMask default).
pub const MAP_RESOLUTION_M: f64 = 0.1;
/// Half width of the drivable corridor around the driven path.
pub const CORRIDOR_HALF_WIDTH_M: f64 = 2.0;
/// Margin around the path: the devkit crops axes_limit * sqrt(2) (40 m * 1.42) around ego.
pub const MARGIN_M: f64 = 60.0;

/// How world coordinates map to the global (map) frame: global = world + offset, so that the
/// map image's lower-left corner is the global origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapFrame {
    pub offset: Vector2<f64>,
    pub width_px: u32,
    pub height_px: u32,
}

impl MapFrame {
    /// The frame covering `path` (world x, y) with the margin.
    pub fn around(path: &[Vector2<f64>]) -> MapFrame {
        let (mut lo, mut hi) = (Vector2::new(0.0, 0.0), Vector2::new(0.0, 0.0));
        if let Some(first) = path.first() {
            lo = *first;
            hi = *first;
        }
        for p in path {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let offset = Vector2::new(MARGIN_M - lo.x, MARGIN_M - lo.y);
        let size = (hi - lo).add_scalar(2.0 * MARGIN_M) / MAP_RESOLUTION_M;
        MapFrame {
            offset,
            width_px: size.x.ceil() as u32,
            height_px: size.y.ceil() as u32,
        }
    }
}

/// The mask PNG (8-bit gray) of `path` in `frame`.
pub fn map_png(frame: &MapFrame, path: &[Vector2<f64>]) -> Result<Vec<u8>, String> {
    let (w, h) = (frame.width_px as usize, frame.height_px as usize);
    let mut px = vec![0u8; w * h];
    let r = (CORRIDOR_HALF_WIDTH_M / MAP_RESOLUTION_M).ceil() as i64;
    // Dense samples along the path, every half pixel.
    let mut samples = Vec::new();
    for seg in path.windows(2) {
        let d = (seg[1] - seg[0]).norm();
        let n = ((d / (MAP_RESOLUTION_M * 0.5)).ceil() as usize).max(1);
        for i in 0..=n {
            samples.push(seg[0] + (seg[1] - seg[0]) * (i as f64 / n as f64));
        }
    }
    if path.len() == 1 {
        samples.push(path[0]);
    }
    for s in samples {
        let g = s + frame.offset;
        let (cx, cy) = (
            (g.x / MAP_RESOLUTION_M) as i64,
            h as i64 - (g.y / MAP_RESOLUTION_M) as i64,
        );
        for dy in -r..=r {
            for dx in -r..=r {
                if dx * dx + dy * dy > r * r {
                    continue;
                }
                let (x, y) = (cx + dx, cy + dy);
                if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                    px[y as usize * w + x as usize] = 255;
                }
            }
        }
    }
    let img = crate::encode::DecodedImage {
        width: frame.width_px,
        height: frame.height_px,
        format: crate::encode::PixelFormat::Gray8,
        data: px,
    };
    crate::encode::png(&img).map_err(|e| e.to_string())
}
