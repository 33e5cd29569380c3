//! The 8-bit rendering of a 16-bit IR image: counts clipped to the image's own low and high
//! percentiles (nearest rank, exact on the 16-bit histogram) and mapped linearly to 0..255,
//! rounded half to even.

use crate::encode::{DecodedImage, PixelFormat};

/// Default clipping percentiles.
pub const LOW_PERCENTILE: f64 = 1.0;
pub const HIGH_PERCENTILE: f64 = 99.0;

/// Nearest-rank percentile of the counts (q in 0..=100).
fn percentile(hist: &[u64], total: u64, q: f64) -> u16 {
    let rank = ((q / 100.0) * total as f64).ceil().max(1.0) as u64;
    let mut seen = 0;
    for (v, n) in hist.iter().enumerate() {
        seen += n;
        if seen >= rank {
            return v as u16;
        }
    }
    u16::MAX
}

/// The rendering, and the (low, high) counts it clipped to.
pub fn render_ir8(
    ir: &DecodedImage,
    low_q: f64,
    high_q: f64,
) -> Result<(DecodedImage, u16, u16), String> {
    if ir.format != PixelFormat::Gray16 {
        return Err(format!("a 16-bit IR image, found {:?}", ir.format));
    }
    let counts: Vec<u16> = ir
        .data
        .chunks_exact(2)
        .map(|b| u16::from_be_bytes([b[0], b[1]]))
        .collect();
    let mut hist = vec![0u64; 65536];
    for &c in &counts {
        hist[c as usize] += 1;
    }
    let total = counts.len() as u64;
    let lo = percentile(&hist, total, low_q);
    let hi = percentile(&hist, total, high_q).max(lo);
    let span = f64::from(hi - lo).max(1.0);
    // Rounded half to even (as numpy rounds).
    let data = counts
        .iter()
        .map(|&c| ((f64::from(c.clamp(lo, hi) - lo) / span) * 255.0).round_ties_even() as u8)
        .collect();
    Ok((
        DecodedImage {
            width: ir.width,
            height: ir.height,
            format: PixelFormat::Gray8,
            data,
        },
        lo,
        hi,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_clipping() {
        let counts: Vec<u16> = (0..100u16).map(|i| 1000 + i * 10).collect();
        let data = counts.iter().flat_map(|c| c.to_be_bytes()).collect();
        let img = DecodedImage {
            width: 10,
            height: 10,
            format: PixelFormat::Gray16,
            data,
        };
        let (out, lo, hi) = render_ir8(&img, 1.0, 99.0).expect("renders");
        assert_eq!((lo, hi), (1000, 1980));
        assert_eq!(out.data[0], 0);
        assert_eq!(out.data[99], 255);
        assert_eq!(out.data[50], ((500.0f64 / 980.0) * 255.0).round() as u8);
    }
}
