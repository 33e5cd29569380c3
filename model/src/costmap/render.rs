//! The costmap's images: the 16-bit PNG of round(cost * png_scale) and the viridis overlay
//! on the 8-bit IR.

use super::viridis::VIRIDIS;
use crate::config::Normalisation;
use crate::error::{ModelError, Result};

/// The 16-bit PNG value of a NaN cell (no cost); finite costs are clamped to 0..NODATA - 1.
pub const PNG_NODATA: u16 = u16::MAX;
/// How strongly the overlay's colour covers the IR (0: IR only, 1: colour only).
pub const OVERLAY_ALPHA: f32 = 0.5;

/// The scale of the 16-bit PNG: the largest power of ten that keeps cost_mean + 10 cost_std
/// (the training costs and far beyond) below PNG_NODATA.
pub fn png_scale(n: &Normalisation) -> f64 {
    let top = (n.cost_mean as f64 + 10.0 * n.cost_std as f64).max(1e-12);
    10f64.powf((f64::from(PNG_NODATA - 1) / top).log10().floor())
}

/// The range of the overlay's colour scale: the training costs' mean +- 2 standard deviations
/// (at least 0), the same for every frame of a model.
pub fn overlay_range(n: &Normalisation) -> (f32, f32) {
    let lo = (n.cost_mean - 2.0 * n.cost_std).max(0.0);
    let hi = (n.cost_mean + 2.0 * n.cost_std).max(lo + 1e-6);
    (lo, hi)
}

fn encode(
    width: usize,
    height: usize,
    color: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(color);
        enc.set_depth(depth);
        // fdeflate's PNG-tuned compression: the default (miniz_oxide, balanced) took 3/4 of the
        // writing, 5 % of a `costmap` run, for overlays 30 % smaller (the whole output 6 %).
        enc.set_compression(png::Compression::Fast);
        let fmt = |e: png::EncodingError| ModelError::Options(format!("PNG encoding: {e}"));
        let mut w = enc.write_header().map_err(fmt)?;
        w.write_image_data(data).map_err(fmt)?;
    }
    Ok(out)
}

/// The 16-bit grey PNG of a rows x cols costmap.
pub fn costmap_png(costs: &[f32], rows: usize, cols: usize, scale: f64) -> Result<Vec<u8>> {
    let mut data = Vec::with_capacity(2 * costs.len());
    for c in costs {
        let v = if c.is_finite() {
            (*c as f64 * scale)
                .round()
                .clamp(0.0, f64::from(PNG_NODATA - 1)) as u16
        } else {
            PNG_NODATA
        };
        data.extend_from_slice(&v.to_be_bytes());
    }
    encode(
        cols,
        rows,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &data,
    )
}

/// The viridis colour of a cost in `range`.
pub fn colour(cost: f32, (lo, hi): (f32, f32)) -> [u8; 3] {
    let t = ((cost - lo) / (hi - lo)).clamp(0.0, 1.0);
    VIRIDIS[(t * 255.0).round() as usize]
}

/// The RGB overlay: each pixel's cost (`pixel_costs`) in viridis over the 8-bit IR, the IR
/// alone where no patch holds the pixel.
pub fn overlay_png(
    ir8: &[u8],
    pixel_costs: &[f32],
    width: usize,
    height: usize,
    range: (f32, f32),
) -> Result<Vec<u8>> {
    let mut data = Vec::with_capacity(3 * width * height);
    for (g, c) in ir8.iter().zip(pixel_costs) {
        if c.is_finite() {
            for v in colour(*c, range) {
                let mixed = (1.0 - OVERLAY_ALPHA) * f32::from(*g) + OVERLAY_ALPHA * f32::from(v);
                data.push(mixed.round() as u8);
            }
        } else {
            data.extend_from_slice(&[*g, *g, *g]);
        }
    }
    encode(
        width,
        height,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &data,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_png_scale_is_a_power_of_ten_that_keeps_the_costs_below_nodata() {
        let n = Normalisation {
            cost_mean: 2.0,
            cost_std: 0.5,
            ..Normalisation::default()
        };
        // top 7: 65534 / 7 = 9362 -> 1000.
        assert_eq!(png_scale(&n), 1000.0);
        let png = costmap_png(&[0.0, 1.2345, f32::NAN, 1e9], 2, 2, 1000.0).expect("png");
        let dec = png::Decoder::new(std::io::Cursor::new(png));
        let mut r = dec.read_info().expect("info");
        let mut buf = vec![0; r.output_buffer_size().expect("size")];
        r.next_frame(&mut buf).expect("frame");
        let v: Vec<u16> = buf
            .chunks(2)
            .map(|c| u16::from_be_bytes([c[0], c[1]]))
            .collect();
        assert_eq!(v, vec![0, 1235, PNG_NODATA, PNG_NODATA - 1]);
    }

    #[test]
    fn the_colour_scale_runs_from_purple_to_yellow() {
        assert_eq!(colour(-1.0, (0.0, 1.0)), VIRIDIS[0]);
        assert_eq!(colour(1.0, (0.0, 1.0)), VIRIDIS[255]);
        assert_eq!(colour(0.5, (0.0, 1.0)), VIRIDIS[128]);
    }
}
