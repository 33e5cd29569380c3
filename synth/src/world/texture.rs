//! Procedural, area-averaged surface texture shared by the RGB, thermal and LiDAR looks.
//!
//! Two noise fields drive every class: `detail` (eight value-noise octaves, 2.3 m down to
//! 1.6 cm, each on its own rotated lattice, weighted per class) and `tint` (two coarse
//! octaves). Colour, temperature and reflectivity are all functions of these, so the three
//! modalities show the same structures (what the targetless calibration matches on).
//!
//! The octaves are tabulated once per world instead of being evaluated per pixel: the coarse
//! ones (and the tint) on the world's 65.536 m periodic raster (see `coarse`), sampled
//! bilinearly and faded out once the sample footprint exceeds a quarter of their wavelength;
//! the six fine ones, already weighted per class, on a 4.096 m periodic tile of 4 mm texels
//! with box-filtered mip levels, sampled trilinearly at the footprint. Either way a sample is
//! the area average of the texture over its footprint, so images are free of aliasing at any
//! distance.

use super::coarse::{Coarse, CoarseSample, VALUE_NOISE_RMS};
use super::terrain::{TerrainClass, TerrainClassId, DETAIL_OCTAVES};
use super::tile::{MipCursor, MipTile};
use crate::noise::{mix64, Rotation, TiledOctave};

/// Weights of the tint octaves (unit norm, so the tint has unit RMS).
const TINT_WEIGHTS: [f32; 2] = [0.8, 0.6];
/// Period of the fine-detail tile, metres.
const TILE_PERIOD_M: f32 = 4.096;
/// Texels per side of the fine-detail tile (4 mm texels).
const TILE_TEXELS: usize = 1024;
/// The six fine octaves: lattice rotation and cells per period along each rotated axis
/// (0.41 m down to 1.6 cm, each at its own angle).
const FINE_OCTAVES: [(Rotation, i32); DETAIL_OCTAVES - 2] = [
    (Rotation { a: 3, b: 4, c: 5 }, 2), // 10 cells: 0.41 m
    (
        Rotation {
            a: 15,
            b: -8,
            c: 17,
        },
        1,
    ), // 17 cells: 0.24 m
    (
        Rotation {
            a: 35,
            b: 12,
            c: 37,
        },
        1,
    ), // 37 cells: 0.11 m
    (
        Rotation {
            a: -16,
            b: 63,
            c: 65,
        },
        1,
    ), // 65 cells: 6.3 cm
    (
        Rotation {
            a: 24,
            b: -7,
            c: 25,
        },
        5,
    ), // 125 cells: 3.3 cm
    (
        Rotation {
            a: -12,
            b: 5,
            c: 13,
        },
        20,
    ), // 260 cells: 1.6 cm
];
/// How far the tint noise moves the colour from the middle of `rgb`..`rgb_alt`, per unit.
const TINT_GAIN: f32 = 0.35;
/// At night the thermal texture keeps this fraction of its day contrast.
const NIGHT_TEXTURE_FRACTION: f32 = 0.6;

/// What a point of ground looks like, before a sensor turns it into a reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Terrain class at the point.
    pub class: TerrainClassId,
    /// Detail noise, about unit RMS at full resolution (less when area-averaged).
    pub detail: f32,
    /// Tint noise, about unit RMS at full resolution.
    pub tint: f32,
}

/// Linear fade of an octave of inverse wavelength `inv_wavelength` for a sample of ground
/// footprint `footprint` metres: 1 while well resolved, 0 once the footprint exceeds half the
/// wavelength (an area-averaged zero-mean octave contributes nothing).
#[inline]
fn resolve_weight(footprint: f32, inv_wavelength: f32) -> f32 {
    (2.0 - 4.0 * footprint * inv_wavelength).clamp(0.0, 1.0)
}

/// The texture of one class.
#[derive(Debug)]
pub(crate) struct ClassTexture {
    /// Weights of the two coarse detail octaves.
    coarse_weights: [f32; 2],
    /// The weighted fine octaves.
    fine: MipTile,
}

/// The per-class part of the world texture (the fine tiles and the octave weights).
#[derive(Debug)]
pub(crate) struct Texture {
    inv_tint_wavelengths: [f32; 2],
    inv_coarse_wavelengths: [f32; 2],
    /// Largest footprint at which every coarse octave has weight 1.
    resolved_footprint: f32,
    /// Indexed by class.
    classes: Vec<ClassTexture>,
}

impl Texture {
    /// Tabulates the per-class fine tiles of `seed` over the coarse raster `coarse`.
    pub fn new(seed: u64, classes: &[TerrainClass], coarse: &Coarse) -> Self {
        let s = mix64(seed ^ 0x7e47_u64.rotate_left(24));
        // Per class, weights normalised so the full-resolution detail has unit RMS.
        let weights: Vec<[f32; DETAIL_OCTAVES]> = classes
            .iter()
            .map(|c| {
                let n = c.octave_weights.iter().map(|w| w * w).sum::<f32>().sqrt();
                c.octave_weights.map(|w| w / n.max(1e-6))
            })
            .collect();
        let shortest = coarse
            .tint_wavelengths
            .iter()
            .chain(&coarse.detail_wavelengths)
            .fold(f32::INFINITY, |a, &b| a.min(b));
        Self {
            inv_tint_wavelengths: coarse.tint_wavelengths.map(|w| 1.0 / w),
            inv_coarse_wavelengths: coarse.detail_wavelengths.map(|w| 1.0 / w),
            resolved_footprint: 0.25 * shortest,
            classes: weights
                .iter()
                .zip(fine_tiles(s, &weights))
                .map(|(w, fine)| ClassTexture {
                    coarse_weights: [w[0], w[1]],
                    fine,
                })
                .collect(),
        }
    }

    /// Detail and tint noise of `class` at (x, y), whose coarse raster sample is `coarse`,
    /// averaged over a footprint of `footprint` metres.
    #[inline]
    pub fn sample(
        &self,
        class: TerrainClassId,
        coarse: &CoarseSample,
        cursor: &mut MipCursor,
        x: f32,
        y: f32,
        footprint: f32,
    ) -> (f32, f32) {
        // Every coarse octave is fully resolved below a quarter of the shortest wavelength
        // (the common case, skipped cheaply: the weights would all be exactly 1).
        let [rt0, rt1, rd0, rd1] = if footprint <= self.resolved_footprint {
            [1.0; 4]
        } else {
            let r = |inv_w: f32| resolve_weight(footprint, inv_w);
            [
                r(self.inv_tint_wavelengths[0]),
                r(self.inv_tint_wavelengths[1]),
                r(self.inv_coarse_wavelengths[0]),
                r(self.inv_coarse_wavelengths[1]),
            ]
        };
        let tint = TINT_WEIGHTS[0] * rt0 * coarse.tint[0] + TINT_WEIGHTS[1] * rt1 * coarse.tint[1];
        let Some(c) = self.classes.get(usize::from(class.0)) else {
            return (0.0, tint);
        };
        let detail = c.coarse_weights[0] * rd0 * coarse.detail[0]
            + c.coarse_weights[1] * rd1 * coarse.detail[1]
            + c.fine.sample(cursor, x, y, footprint);
        (detail, tint)
    }
}

/// The fine tile of every class: level 0 = the class-weighted sum of the six fine octaves,
/// less its mean. Sequential: it runs inside the world's `OnceLock` (see `RayTable::new`).
fn fine_tiles(seed: u64, weights: &[[f32; DETAIL_OCTAVES]]) -> Vec<MipTile> {
    let octaves: Vec<TiledOctave> = FINE_OCTAVES
        .iter()
        .enumerate()
        .map(|(k, &(rot, n))| TiledOctave::new(seed, 2000 + k as u64, TILE_PERIOD_M, rot, n))
        .collect();
    let texel = TILE_PERIOD_M / TILE_TEXELS as f32;
    let norm = 1.0 / VALUE_NOISE_RMS;
    let mut values = vec![[0.0f32; DETAIL_OCTAVES - 2]; TILE_TEXELS * TILE_TEXELS];
    for (j, row) in values.chunks_mut(TILE_TEXELS).enumerate() {
        let y = (j as f32 + 0.5) * texel;
        for (i, v) in row.iter_mut().enumerate() {
            let x = (i as f32 + 0.5) * texel;
            for (out, o) in v.iter_mut().zip(&octaves) {
                *out = o.sample(x, y) * norm;
            }
        }
    }
    weights
        .iter()
        .map(|w| {
            let mut level0: Vec<f32> = values
                .iter()
                .map(|v| v.iter().zip(&w[2..]).map(|(a, b)| a * b).sum())
                .collect();
            // Zero mean, so that far (fully averaged) ground shows the class's base colour.
            let mean = level0.iter().map(|&v| f64::from(v)).sum::<f64>() / level0.len() as f64;
            for v in &mut level0 {
                *v -= mean as f32;
            }
            MipTile::new(level0, TILE_TEXELS, texel)
        })
        .collect()
}

impl TerrainClass {
    /// RGB colour (display values, 0..1 at exposure 1) of a surface sample of this class.
    #[inline]
    pub fn albedo(&self, s: &Surface) -> [f32; 3] {
        let b = (0.5 + TINT_GAIN * s.tint).clamp(0.0, 1.0);
        let gain = (1.0 + self.contrast * s.detail).max(0.0);
        std::array::from_fn(|i| (self.rgb[i] + (self.rgb_alt[i] - self.rgb[i]) * b) * gain)
    }

    /// Surface temperature of a sample, degrees Celsius: darker spots absorb more sun and are
    /// warmer by day; at night the texture keeps part of its contrast.
    #[inline]
    pub fn temperature_c(&self, s: &Surface, night: bool) -> f32 {
        let (mean, k) = if night {
            (
                self.temperature_night_c,
                self.temperature_texture_k * NIGHT_TEXTURE_FRACTION,
            )
        } else {
            (self.temperature_day_c, self.temperature_texture_k)
        };
        mean - k * (s.detail + 0.3 * s.tint)
    }

    /// LiDAR reflectivity of a sample, 0..255.
    #[inline]
    pub fn reflectivity_of(&self, s: &Surface) -> f32 {
        (self.reflectivity + self.reflectivity_texture * s.detail).clamp(0.0, 255.0)
    }
}

#[cfg(test)]
mod tests {
    use super::super::terrain::standard_classes;
    use super::*;

    #[test]
    fn detail_has_unit_rms_and_fades_with_footprint() {
        let classes = standard_classes();
        let coarse = Coarse::new(5);
        let tex = Texture::new(5, &classes, &coarse);
        let rms = |footprint: f32| {
            let mut s2 = 0.0;
            let n = 4000;
            for i in 0..n {
                let (x, y) = (i as f32 * 0.237, (i as f32 * 0.0137).sin() * 50.0);
                let c = coarse.sample(x, y);
                let (d, _) = tex.sample(
                    TerrainClassId(2),
                    &c,
                    &mut MipCursor::default(),
                    x,
                    y,
                    footprint,
                );
                s2 += d * d;
            }
            (s2 / n as f32).sqrt()
        };
        let fine = rms(0.001);
        assert!((0.7..1.3).contains(&fine), "rms {fine}");
        assert!(rms(0.2) < 0.8 * fine);
        assert!(rms(10.0) < 0.05 * fine);
    }
}
