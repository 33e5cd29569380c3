//! Edges of a camera image: Gaussian smoothing, Sobel gradient, non-maximum suppression with
//! a sub-pixel position across the edge, and for every pixel the nearest edgel within a
//! radius (multi-source breadth-first growth), for association and the chamfer score.

use crate::image::Gray;
use nalgebra::Vector2;
use std::collections::VecDeque;

/// Share of the pixels whose gradient is too weak to make an edge.
const WEAK_QUANTILE: f64 = 0.75;

/// One edge pixel.
#[derive(Clone, Copy, Debug)]
pub struct Edgel {
    /// Sub-pixel position, image pixels.
    pub pos: Vector2<f64>,
    /// Unit gradient direction.
    pub normal: Vector2<f64>,
    /// Gradient magnitude.
    pub strength: f32,
}

/// The edges of an image and the nearest-edgel map.
#[derive(Clone, Debug)]
pub struct EdgeMap {
    /// Width.
    pub width: usize,
    /// Height.
    pub height: usize,
    /// The edgels.
    pub edgels: Vec<Edgel>,
    /// Nearest edgel per pixel (u32::MAX beyond the radius).
    pub nearest: Vec<u32>,
    /// Gradient magnitude image (for overlays).
    pub magnitude: Vec<f32>,
}

/// Separable Gaussian blur.
pub fn blur(img: &Gray, sigma: f64) -> Gray {
    if sigma < 0.3 {
        return img.clone();
    }
    let r = (3.0 * sigma).ceil() as isize;
    let k: Vec<f32> = (-r..=r)
        .map(|i| (-0.5 * (i as f64 / sigma).powi(2)).exp() as f32)
        .collect();
    let ks: f32 = k.iter().sum();
    let k: Vec<f32> = k.iter().map(|v| v / ks).collect();
    let (w, h) = (img.width, img.height);
    let mut tmp = Gray::zeros(w, h);
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for (j, kv) in k.iter().enumerate() {
                s += kv * img.at(x as isize + j as isize - r, y as isize);
            }
            tmp.data[y * w + x] = s;
        }
    }
    let mut out = Gray::zeros(w, h);
    for y in 0..h {
        for x in 0..w {
            let mut s = 0.0;
            for (j, kv) in k.iter().enumerate() {
                s += kv * tmp.at(x as isize, y as isize + j as isize - r);
            }
            out.data[y * w + x] = s;
        }
    }
    out
}

/// The edge map of `img` smoothed by `sigma`, with nearest edgels within `radius` pixels.
pub fn edge_map(img: &Gray, sigma: f64, radius: usize) -> EdgeMap {
    let s = blur(img, sigma);
    let (w, h) = (s.width, s.height);
    let mut gx = vec![0.0f32; w * h];
    let mut gy = vec![0.0f32; w * h];
    let mut mag = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let a = |dx: isize, dy: isize| s.at(x as isize + dx, y as isize + dy);
            let sx = (a(1, -1) + 2.0 * a(1, 0) + a(1, 1)) - (a(-1, -1) + 2.0 * a(-1, 0) + a(-1, 1));
            let sy = (a(-1, 1) + 2.0 * a(0, 1) + a(1, 1)) - (a(-1, -1) + 2.0 * a(0, -1) + a(1, -1));
            let c = y * w + x;
            gx[c] = sx / 8.0;
            gy[c] = sy / 8.0;
            mag[c] = (gx[c] * gx[c] + gy[c] * gy[c]).sqrt();
        }
    }
    let magnitude = Gray {
        width: w,
        height: h,
        data: mag.clone(),
    };
    let (_, weak) = magnitude.quantiles(0.0, WEAK_QUANTILE);
    let weak = weak.max(1e-4);
    let mut edgels = Vec::new();
    let mut nearest = vec![u32::MAX; w * h];
    let mut queue = VecDeque::new();
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let c = y * w + x;
            let m = mag[c];
            if m <= weak {
                continue;
            }
            let n = Vector2::new(f64::from(gx[c]), f64::from(gy[c])) / f64::from(m);
            let ahead = magnitude
                .sample(x as f64 + n.x, y as f64 + n.y)
                .unwrap_or(0.0);
            let behind = magnitude
                .sample(x as f64 - n.x, y as f64 - n.y)
                .unwrap_or(0.0);
            if m < ahead || m <= behind {
                continue;
            }
            // Parabola through the three samples across the edge.
            let denom = f64::from(ahead - 2.0 * m + behind);
            let offset = if denom.abs() > 1e-9 {
                (0.5 * f64::from(behind - ahead) / denom).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            nearest[c] = edgels.len() as u32;
            queue.push_back((x, y));
            edgels.push(Edgel {
                pos: Vector2::new(x as f64, y as f64) + n * offset,
                normal: n,
                strength: m,
            });
        }
    }
    // Grow the nearest-edgel map outwards.
    let mut dist = vec![0u16; w * h];
    while let Some((x, y)) = queue.pop_front() {
        let c = y * w + x;
        if usize::from(dist[c]) >= radius {
            continue;
        }
        for (dx, dy) in [
            (1i32, 0i32),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ] {
            let (nx, ny) = (x as i32 + dx, y as i32 + dy);
            if nx < 0 || ny < 0 || nx >= w as i32 || ny >= h as i32 {
                continue;
            }
            let n = ny as usize * w + nx as usize;
            if nearest[n] == u32::MAX {
                nearest[n] = nearest[c];
                dist[n] = dist[c] + 1;
                queue.push_back((nx as usize, ny as usize));
            }
        }
    }
    EdgeMap {
        width: w,
        height: h,
        edgels,
        nearest,
        magnitude: mag,
    }
}

impl EdgeMap {
    /// The nearest edgel to a pixel position, if within the radius.
    pub fn nearest_to(&self, x: f64, y: f64) -> Option<&Edgel> {
        let (xi, yi) = (x.round(), y.round());
        if xi < 0.0 || yi < 0.0 || xi >= self.width as f64 || yi >= self.height as f64 {
            return None;
        }
        let i = self.nearest[yi as usize * self.width + xi as usize];
        self.edgels.get(i as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_gives_edgels_on_it_with_the_right_normal() {
        let (w, h) = (40, 30);
        let mut img = Gray::zeros(w, h);
        for y in 0..h {
            for x in 0..w {
                // A vertical step between columns 19 and 20 (edge at x = 19.5).
                img.data[y * w + x] = if x >= 20 { 1.0 } else { 0.0 };
            }
        }
        let map = edge_map(&img, 1.0, 6);
        let inner: Vec<&Edgel> = map
            .edgels
            .iter()
            .filter(|e| e.pos.y > 5.0 && e.pos.y < 25.0)
            .collect();
        assert!(!inner.is_empty());
        for e in inner {
            assert!((e.pos.x - 19.5).abs() < 0.05, "{:?}", e.pos);
            assert!((e.normal.x - 1.0).abs() < 1e-3);
        }
        let near = map.nearest_to(24.0, 15.0).map(|e| e.pos.x);
        assert!(near.is_some_and(|x| (x - 19.5).abs() < 0.05));
        assert!(map.nearest_to(35.0, 15.0).is_none());
    }
}
