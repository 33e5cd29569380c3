//! Bilinear resampling of the RGB image through a warp map into the IR pixel grid, RGBA with
//! alpha 0 where a pixel has no source (outside the RGB image, or no surface point).

use super::warp::WarpMap;
use crate::encode::{DecodedImage, PixelFormat};

/// Alpha of pixels with a source.
pub const OPAQUE: u8 = 255;

/// The RGB image (8-bit RGB) warped into the map's grid.
pub fn warp_rgb(map: &WarpMap, rgb: &DecodedImage) -> Result<DecodedImage, String> {
    if rgb.format != PixelFormat::Rgb8 {
        return Err(format!(
            "an 8-bit RGB image to warp, found {:?}",
            rgb.format
        ));
    }
    let (w, h) = (rgb.width as usize, rgb.height as usize);
    let px = |x: usize, y: usize, c: usize| f32::from(rgb.data[(y * w + x) * 3 + c]);
    let mut out = Vec::with_capacity(map.coords.len() * 4);
    for c in &map.coords {
        let sample = c.and_then(|[x, y]| {
            // Pixel centres at integer coordinates: the four neighbours of (x, y).
            let (x0, y0) = (x.floor(), y.floor());
            if x0 < 0.0 || y0 < 0.0 || x0 as usize + 1 >= w || y0 as usize + 1 >= h {
                return None;
            }
            let (fx, fy) = (x - x0, y - y0);
            let (x0, y0) = (x0 as usize, y0 as usize);
            Some([0, 1, 2].map(|ch| {
                let top = px(x0, y0, ch) * (1.0 - fx) + px(x0 + 1, y0, ch) * fx;
                let bottom = px(x0, y0 + 1, ch) * (1.0 - fx) + px(x0 + 1, y0 + 1, ch) * fx;
                (top * (1.0 - fy) + bottom * fy).round().clamp(0.0, 255.0) as u8
            }))
        });
        match sample {
            Some([r, g, b]) => out.extend_from_slice(&[r, g, b, OPAQUE]),
            None => out.extend_from_slice(&[0, 0, 0, 0]),
        }
    }
    Ok(DecodedImage {
        width: map.width,
        height: map.height,
        format: PixelFormat::Rgba8,
        data: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_and_masked() {
        // A 3x2 image with a horizontal ramp in red.
        let data = vec![
            0, 0, 0, 100, 0, 0, 200, 0, 0, 0, 10, 0, 100, 10, 0, 200, 10, 0,
        ];
        let img = DecodedImage {
            width: 3,
            height: 2,
            format: PixelFormat::Rgb8,
            data,
        };
        let map = WarpMap {
            width: 3,
            height: 1,
            coords: vec![Some([0.5, 0.5]), Some([1.25, 0.0]), None],
        };
        let out = warp_rgb(&map, &img).expect("warps");
        assert_eq!(&out.data[0..4], &[50, 5, 0, 255]);
        assert_eq!(&out.data[4..8], &[125, 0, 0, 255]);
        assert_eq!(
            &out.data[8..12],
            &[0, 0, 0, 0],
            "no source: transparent, not black"
        );
        let edge = WarpMap {
            width: 1,
            height: 1,
            coords: vec![Some([2.0, 0.0])],
        };
        assert_eq!(
            warp_rgb(&edge, &img).expect("warps").data[3],
            0,
            "no right neighbour"
        );
    }
}
