//! Periodic rasters: the precomputed noise fields the world samples instead of evaluating
//! noise octaves per pixel (bilinear fields, and mip pyramids for true area averaging).

use rayon::prelude::*;

/// A square raster of `C` channels repeating every `size * texel_m` metres in x and y.
/// Texel (i, j) holds the value at its centre ((i + 0.5) * texel_m, (j + 0.5) * texel_m).
#[derive(Clone)]
pub(crate) struct PeriodicField<const C: usize> {
    size: usize,
    inv_texel: f32,
    texels: Vec<[f32; C]>,
}

impl<const C: usize> std::fmt::Debug for PeriodicField<C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PeriodicField")
            .field("size", &self.size)
            .field("channels", &C)
            .field("texel_m", &(1.0 / self.inv_texel))
            .finish_non_exhaustive()
    }
}

impl<const C: usize> PeriodicField<C> {
    /// Samples `f(x, y)` at every texel centre (`size` must be a power of two).
    pub fn build(size: usize, texel_m: f32, f: impl Fn(f32, f32) -> [f32; C] + Sync) -> Self {
        let mut texels = vec![[0.0; C]; size * size];
        texels
            .par_chunks_mut(size)
            .enumerate()
            .for_each(|(j, row)| {
                let y = (j as f32 + 0.5) * texel_m;
                for (i, t) in row.iter_mut().enumerate() {
                    *t = f((i as f32 + 0.5) * texel_m, y);
                }
            });
        Self {
            size,
            inv_texel: 1.0 / texel_m,
            texels,
        }
    }

    /// The four texels around cell (i0, j0) (wrapped).
    #[inline]
    fn corners(&self, i0: i32, j0: i32) -> [[f32; C]; 4] {
        let m = (self.size - 1) as i32;
        let (i1, j1) = ((i0 + 1) & m, (j0 + 1) & m);
        let (i0, j0) = (i0 & m, j0 & m);
        let at = |i: i32, j: i32| self.texels[j as usize * self.size + i as usize];
        [at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1)]
    }

    /// Bilinear sample at (x, y) metres.
    #[inline]
    pub fn sample(&self, x: f32, y: f32) -> [f32; C] {
        let (i0, j0, fx, fy) = cell(x * self.inv_texel - 0.5, y * self.inv_texel - 0.5);
        blend(&self.corners(i0, j0), fx, fy)
    }

    /// [`PeriodicField::sample`] keeping the last cell's texels in `cursor` (same result:
    /// a point whose offset from the cached cell origin lies in [0, 1)^2 has that cell as its
    /// floor, and the offset is the same exact subtraction).
    #[inline]
    pub fn sample_cached(&self, cursor: &mut FieldCursor<C>, x: f32, y: f32) -> [f32; C] {
        let (u, v) = (x * self.inv_texel - 0.5, y * self.inv_texel - 0.5);
        let (fx, fy) = (u - cursor.origin.0, v - cursor.origin.1);
        if (0.0..1.0).contains(&fx) && (0.0..1.0).contains(&fy) {
            return blend(&cursor.corners, fx, fy);
        }
        let (i0, j0, fx, fy) = cell(u, v);
        cursor.origin = (i0 as f32, j0 as f32);
        cursor.corners = self.corners(i0, j0);
        blend(&cursor.corners, fx, fy)
    }
}

/// The texels of the raster cell used last.
#[derive(Clone, Debug)]
pub(crate) struct FieldCursor<const C: usize> {
    /// Raster coordinates of the cell's first texel (NaN: none cached).
    origin: (f32, f32),
    corners: [[f32; C]; 4],
}

impl<const C: usize> Default for FieldCursor<C> {
    fn default() -> Self {
        Self {
            origin: (f32::NAN, f32::NAN),
            corners: [[0.0; C]; 4],
        }
    }
}

/// Texels of one level of a mip tile around one cell.
#[derive(Clone, Debug)]
struct MipSlot {
    /// (tile address, level).
    key: (usize, usize),
    /// Raster coordinates (at that level) of the cell's first texel.
    origin: (f32, f32),
    corners: [[f32; 1]; 4],
}

/// The texels sampled last, one slot per level parity (a trilinear sample reads two
/// consecutive levels).
#[derive(Clone, Debug)]
pub(crate) struct MipCursor {
    slots: [MipSlot; 2],
}

impl Default for MipCursor {
    fn default() -> Self {
        let slot = MipSlot {
            key: (0, usize::MAX),
            origin: (f32::NAN, f32::NAN),
            corners: [[0.0]; 4],
        };
        Self {
            slots: [slot.clone(), slot],
        }
    }
}

/// Bilinear blend of four corner texels (x0y0, x1y0, x0y1, x1y1).
#[inline]
fn blend<const C: usize>(t: &[[f32; C]; 4], fx: f32, fy: f32) -> [f32; C] {
    std::array::from_fn(|k| {
        let top = t[0][k] + (t[1][k] - t[0][k]) * fx;
        let bottom = t[2][k] + (t[3][k] - t[2][k]) * fx;
        top + (bottom - top) * fy
    })
}

/// Integer cell and fraction of raster coordinates (u, v).
#[inline]
fn cell(u: f32, v: f32) -> (i32, i32, f32, f32) {
    let (i, j) = (crate::noise::floor_i32(u), crate::noise::floor_i32(v));
    (i, j, u - i as f32, v - j as f32)
}

/// Fast log2 for positive normal floats (piecewise linear in the mantissa, error < 0.09).
#[inline]
fn fast_log2(x: f32) -> f32 {
    let bits = x.to_bits();
    let exponent = ((bits >> 23) & 0xff) as i32 - 127;
    let mantissa = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    exponent as f32 + (mantissa - 1.0)
}

/// Quantisation step of stored mip texels (values are kept as i16 multiples of it, so a
/// level-0 tile of 1024^2 texels takes 2 MB and stays in cache).
const TEXEL_STEP: f32 = 1.0 / 4096.0;

/// One mip level.
#[derive(Clone)]
struct Level {
    data: Vec<i16>,
    side: usize,
    mask: i32,
    /// Level-0 raster units to this level's units.
    scale: f32,
}

/// One channel repeating every `size * texel_m` metres, with its box-filtered mip levels:
/// sampling at a footprint returns the average over about that footprint (trilinear).
#[derive(Clone)]
pub(crate) struct MipTile {
    inv_texel: f32,
    /// Level l has side `size >> l`; the last level is 1x1 (the mean).
    levels: Vec<Level>,
}

impl std::fmt::Debug for MipTile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MipTile")
            .field("size", &self.levels.first().map_or(0, |l| l.side))
            .field("levels", &self.levels.len())
            .field("texel_m", &(1.0 / self.inv_texel))
            .finish_non_exhaustive()
    }
}

impl MipTile {
    /// Builds the pyramid over `level0` (row-major, side a power of two).
    pub fn new(level0: Vec<f32>, size: usize, texel_m: f32) -> Self {
        let level = |data: &[f32], side: usize| Level {
            data: data
                .iter()
                .map(|v| (v / TEXEL_STEP).round().clamp(-32767.0, 32767.0) as i16)
                .collect(),
            side,
            mask: (side - 1) as i32,
            scale: side as f32 / size as f32,
        };
        let mut levels = vec![level(&level0, size)];
        let (mut side, mut prev) = (size, level0);
        while side > 1 {
            let half = side / 2;
            let next: Vec<f32> = (0..half * half)
                .map(|k| {
                    let (i, j) = (2 * (k % half), 2 * (k / half));
                    let v = |i: usize, j: usize| prev[j * side + i];
                    0.25 * (v(i, j) + v(i + 1, j) + v(i, j + 1) + v(i + 1, j + 1))
                })
                .collect();
            levels.push(level(&next, half));
            (side, prev) = (half, next);
        }
        Self {
            inv_texel: 1.0 / texel_m,
            levels,
        }
    }

    /// The four texels of level `l` around its cell (i0, j0) (wrapped).
    #[inline]
    fn corners(&self, l: usize, i0: i32, j0: i32) -> [[f32; 1]; 4] {
        let Level {
            data, side, mask, ..
        } = &self.levels[l];
        let (i1, j1) = ((i0 + 1) & mask, (j0 + 1) & mask);
        let (i0, j0) = (i0 & mask, j0 & mask);
        let at = |i: i32, j: i32| [f32::from(data[j as usize * side + i as usize]) * TEXEL_STEP];
        [at(i0, j0), at(i1, j0), at(i0, j1), at(i1, j1)]
    }

    /// Bilinear sample of level `l` at raster coordinates of level 0 (u0, v0), keeping the
    /// texels in the cursor slot of the level's parity.
    #[inline]
    fn bilinear(&self, cursor: &mut MipCursor, l: usize, u0: f32, v0: f32) -> f32 {
        let scale = self.levels[l].scale;
        let (u, v) = (u0 * scale - 0.5, v0 * scale - 0.5);
        let slot = &mut cursor.slots[l & 1];
        let key = (self as *const Self as usize, l);
        let (fx, fy) = (u - slot.origin.0, v - slot.origin.1);
        if key == slot.key && (0.0..1.0).contains(&fx) && (0.0..1.0).contains(&fy) {
            return blend(&slot.corners, fx, fy)[0];
        }
        let (i0, j0, fx, fy) = cell(u, v);
        slot.key = key;
        slot.origin = (i0 as f32, j0 as f32);
        slot.corners = self.corners(l, i0, j0);
        blend(&slot.corners, fx, fy)[0]
    }

    /// Average over a footprint of `footprint` metres around (x, y); `cursor` keeps the
    /// texels last used (samples next to each other share them; results are the same).
    #[inline]
    pub fn sample(&self, cursor: &mut MipCursor, x: f32, y: f32, footprint: f32) -> f32 {
        let (u0, v0) = (x * self.inv_texel, y * self.inv_texel);
        let last = self.levels.len() - 1;
        let level = fast_log2((footprint * self.inv_texel).max(1e-6));
        if level <= 0.0 {
            return self.bilinear(cursor, 0, u0, v0);
        }
        if level >= last as f32 {
            return f32::from(self.levels[last].data[0]) * TEXEL_STEP;
        }
        let l = level as usize;
        let t = level - l as f32;
        let a = self.bilinear(cursor, l, u0, v0);
        let b = self.bilinear(cursor, l + 1, u0, v0);
        a + (b - a) * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_interpolates_and_wraps() {
        let f = PeriodicField::<1>::build(8, 0.5, |x, y| [x + 10.0 * y]);
        let [v] = f.sample(1.25, 0.75);
        assert!((v - (1.25 + 7.5)).abs() < 1e-5);
        let [w] = f.sample(1.25 + 4.0, 0.75 - 8.0);
        assert!((w - v).abs() < 1e-5);
    }

    #[test]
    fn mips_average() {
        let size = 64;
        let level0: Vec<f32> = (0..size * size)
            .map(|k| {
                if (k % size + k / size) % 2 == 0 {
                    1.0
                } else {
                    -1.0
                }
            })
            .collect();
        let tile = MipTile::new(level0, size, 0.01);
        let mut c = MipCursor::default();
        assert!((tile.sample(&mut c, 0.105, 0.105, 0.001).abs() - 1.0).abs() < 1e-5);
        let a = tile.sample(&mut c, 0.1051, 0.1049, 0.001);
        assert_eq!(
            a,
            tile.sample(&mut MipCursor::default(), 0.1051, 0.1049, 0.001)
        );
        assert!(
            tile.sample(&mut c, 0.1, 0.1, 0.08).abs() < 1e-5,
            "a checkerboard averages to 0"
        );
        assert_eq!(tile.levels.len(), 7);
    }

    #[test]
    fn fast_log2_is_close() {
        for x in [0.3f32, 1.0, 2.0, 3.0, 100.0, 1e-3] {
            assert!((fast_log2(x) - x.log2()).abs() < 0.09, "{x}");
        }
    }
}
