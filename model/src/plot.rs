//! `loss.png`: the training and validation loss per epoch (blue and orange lines on a white
//! plot, y from 0 to the largest loss), drawn without a plotting library.

use crate::error::{ModelError, Result};
use crate::train::EpochLoss;

const W: usize = 480;
const H: usize = 320;
const MARGIN: usize = 30;
const TRAIN: [u8; 3] = [31, 119, 180];
const VAL: [u8; 3] = [255, 127, 14];

fn line(img: &mut [u8], (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: [u8; 3]) {
    let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
    for i in 0..=n {
        let t = i as f64 / n as f64;
        let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
        for (dx, dy) in [(0i64, 0i64), (1, 0), (0, 1)] {
            let (px, py) = (x.round() as i64 + dx, y.round() as i64 + dy);
            if px >= 0 && py >= 0 && (px as usize) < W && (py as usize) < H {
                let o = (py as usize * W + px as usize) * 3;
                img[o..o + 3].copy_from_slice(&c);
            }
        }
    }
}

/// The PNG bytes of the plot.
pub fn loss_png(epochs: &[EpochLoss]) -> Result<Vec<u8>> {
    let mut img = vec![255u8; W * H * 3];
    let (l, r, t, b) = (MARGIN as f64, (W - 10) as f64, 10.0, (H - MARGIN) as f64);
    for (p, q) in [((l, b), (r, b)), ((l, t), (l, b))] {
        line(&mut img, p, q, [0, 0, 0]);
    }
    let top = epochs
        .iter()
        .flat_map(|e| [Some(e.train_loss), e.val_loss])
        .flatten()
        .filter(|v| v.is_finite())
        .fold(0f64, f64::max)
        .max(1e-12);
    let n = epochs.len().max(2) - 1;
    let at = |i: usize, v: f64| {
        (
            l + (r - l) * i as f64 / n as f64,
            b - (b - t) * (v / top).clamp(0.0, 1.0),
        )
    };
    for (get, c) in [
        (
            &(|e: &EpochLoss| Some(e.train_loss)) as &dyn Fn(&EpochLoss) -> Option<f64>,
            TRAIN,
        ),
        (&|e: &EpochLoss| e.val_loss, VAL),
    ] {
        let pts: Vec<(f64, f64)> = epochs
            .iter()
            .enumerate()
            .filter_map(|(i, e)| get(e).filter(|v| v.is_finite()).map(|v| at(i, v)))
            .collect();
        for w in pts.windows(2) {
            line(&mut img, w[0], w[1], c);
        }
        if let [p] = pts.as_slice() {
            line(&mut img, *p, (p.0 + 2.0, p.1), c);
        }
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, W as u32, H as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let fmt = |e: png::EncodingError| ModelError::Options(format!("loss.png: {e}"));
        let mut w = enc.write_header().map_err(fmt)?;
        w.write_image_data(&img).map_err(fmt)?;
    }
    Ok(out)
}
