//! The ResNet stem's max pool (kernel 3, stride 2, padding 1) as the maximum over the nine
//! shifted strided views of the padded input: pad, narrow and reshape differentiate in candle,
//! its max_pool2d does not when kernel != stride. Edge padding repeats the border, which never
//! changes a maximum (the border pixel is in every window its copy is in).

use crate::error::Result;
use candle_core::Tensor;

/// Every second row (dim 1) or column (dim 2) of `x` from `start`, `n` of them.
fn every_second(x: &Tensor, dim: usize, start: usize, n: usize) -> Result<Tensor> {
    let v = x.narrow(dim, start, 2 * n)?;
    let mut dims = v.dims().to_vec();
    dims[dim] = n;
    dims.insert(dim + 1, 2);
    Ok(v.reshape(dims)?.narrow(dim + 1, 0, 1)?.squeeze(dim + 1)?)
}

/// Channels-last [B, H, W, C] -> [B, floor((H - 1) / 2) + 1, floor((W - 1) / 2) + 1, C].
pub fn max_pool_3_2_1(x: &Tensor) -> Result<Tensor> {
    let (_, h, w, _) = x.dims4()?;
    let (ho, wo) = ((h - 1) / 2 + 1, (w - 1) / 2 + 1);
    // One extra row and column at the end so every view has 2 * out entries to split.
    let xp = x.pad_with_same(1, 1, 2)?.pad_with_same(2, 1, 2)?;
    let mut out: Option<Tensor> = None;
    for dy in 0..3 {
        let rows = every_second(&xp, 1, dy, ho)?;
        for dx in 0..3 {
            let v = every_second(&rows, 2, dx, wo)?;
            out = Some(match out {
                None => v,
                Some(o) => o.maximum(&v)?,
            });
        }
    }
    // Nine views were taken: never None.
    out.ok_or_else(|| crate::error::ModelError::Options("max pool of nothing".into()))
}
