//! The coarse noise of the world (patch-border warp, tint, coarse detail octaves), tabulated
//! once on a periodic raster so that a sample costs one bilinear lookup.

use super::tile::{FieldCursor, PeriodicField};
use crate::noise::{mix64, Rotation, TiledOctave};

/// Channels of the coarse raster: warp x, warp y, tint a, tint b, detail 0, detail 1.
const CHANNELS: usize = 6;
/// Cache of the raster cell last sampled.
pub(crate) type CoarseCursor = FieldCursor<CHANNELS>;

/// RMS of smoothstep value noise with lattice values uniform in [-1, 1]
/// (sqrt((2 * 13/35)^2 / 3)).
pub(crate) const VALUE_NOISE_RMS: f32 = 0.4289;
/// Period of the raster, metres (the coarse noise repeats every 65.5 m).
pub const COARSE_PERIOD_M: f32 = 65.536;
/// Texels per side (12.8 cm texels).
const COARSE_TEXELS: usize = 512;
/// Amplitude of the domain warp that makes patch borders wiggle, metres.
pub const WARP_AMPLITUDE_M: f32 = 0.6;
/// An octave: lattice rotation and cells per period along each rotated axis (n c).
type OctaveSpec = (Rotation, i32);
/// The two warp octaves: 20 cells (3.28 m), at 53 and -37 degrees.
const WARP_OCTAVES: [OctaveSpec; 2] = [
    (Rotation { a: 3, b: 4, c: 5 }, 4),
    (Rotation { a: 4, b: -3, c: 5 }, 4),
];
/// The two tint octaves: 50 cells (1.31 m) and 119 cells (0.55 m).
const TINT_OCTAVES: [OctaveSpec; 2] = [
    (Rotation { a: 7, b: 24, c: 25 }, 2),
    (
        Rotation {
            a: 15,
            b: -8,
            c: 17,
        },
        7,
    ),
];
/// The two coarse detail octaves: 29 cells (2.26 m) and 65 cells (1.01 m).
const DETAIL_OCTAVES: [OctaveSpec; 2] = [
    (
        Rotation {
            a: 21,
            b: 20,
            c: 29,
        },
        1,
    ),
    (
        Rotation {
            a: -33,
            b: 56,
            c: 65,
        },
        1,
    ),
];

/// One lookup of the coarse raster.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CoarseSample {
    /// The warped point the patch layout is evaluated at.
    pub warped: (f32, f32),
    /// The tint octaves (unit RMS).
    pub tint: [f32; 2],
    /// The coarse detail octaves (unit RMS).
    pub detail: [f32; 2],
}

/// The tabulated coarse noise.
#[derive(Debug)]
pub(crate) struct Coarse {
    field: PeriodicField<CHANNELS>,
    /// Wavelengths of the tint octaves, metres.
    pub tint_wavelengths: [f32; 2],
    /// Wavelengths of the coarse detail octaves, metres.
    pub detail_wavelengths: [f32; 2],
    /// Wavelength of the warp, metres.
    pub warp_wavelength: f32,
}

impl Coarse {
    /// The raster of `seed`.
    pub fn new(seed: u64) -> Self {
        let warp_seed = mix64(seed ^ 0x1a70_u64.rotate_left(40));
        let tex_seed = mix64(seed ^ 0x7e47_u64.rotate_left(24));
        let octave =
            |s: u64, i: u64, (rot, n): OctaveSpec| TiledOctave::new(s, i, COARSE_PERIOD_M, rot, n);
        let warp = [
            octave(warp_seed, 1, WARP_OCTAVES[0]),
            octave(warp_seed, 2, WARP_OCTAVES[1]),
        ];
        let tint = [
            octave(tex_seed, 1001, TINT_OCTAVES[0]),
            octave(tex_seed, 1002, TINT_OCTAVES[1]),
        ];
        let detail = [
            octave(tex_seed, 1, DETAIL_OCTAVES[0]),
            octave(tex_seed, 2, DETAIL_OCTAVES[1]),
        ];
        let norm = 1.0 / VALUE_NOISE_RMS;
        let texel = COARSE_PERIOD_M / COARSE_TEXELS as f32;
        let field = PeriodicField::build(COARSE_TEXELS, texel, |x, y| {
            [
                WARP_AMPLITUDE_M * warp[0].sample(x, y),
                WARP_AMPLITUDE_M * warp[1].sample(x, y),
                tint[0].sample(x, y) * norm,
                tint[1].sample(x, y) * norm,
                detail[0].sample(x, y) * norm,
                detail[1].sample(x, y) * norm,
            ]
        });
        Self {
            field,
            tint_wavelengths: [tint[0].wavelength(), tint[1].wavelength()],
            detail_wavelengths: [detail[0].wavelength(), detail[1].wavelength()],
            warp_wavelength: warp[0].wavelength(),
        }
    }

    /// The coarse noise at (x, y).
    #[inline]
    pub fn sample(&self, x: f32, y: f32) -> CoarseSample {
        Self::unpack(x, y, self.field.sample(x, y))
    }

    /// [`Coarse::sample`] reusing the raster cell cached in `cursor` (same result).
    #[inline]
    pub fn sample_cached(&self, cursor: &mut CoarseCursor, x: f32, y: f32) -> CoarseSample {
        Self::unpack(x, y, self.field.sample_cached(cursor, x, y))
    }

    #[inline]
    fn unpack(x: f32, y: f32, [wx, wy, ta, tb, d0, d1]: [f32; CHANNELS]) -> CoarseSample {
        CoarseSample {
            warped: (x + wx, y + wy),
            tint: [ta, tb],
            detail: [d0, d1],
        }
    }
}
