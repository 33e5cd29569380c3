//! Deterministic hash-based randomness: integer mixing, lattice value noise, Gaussian draws.
//!
//! Everything here is a pure function of its integer inputs, so any sample can be rendered on
//! any thread in any order and still give the same bytes.

/// SplitMix64 finaliser: a well-mixed 64-bit hash of one word.
#[inline]
pub(crate) const fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Hash of a seed and two words.
#[inline]
pub(crate) const fn hash3(seed: u64, a: u64, b: u64) -> u64 {
    mix64(seed ^ mix64(a.wrapping_add(0x9e37_79b9_7f4a_7c15) ^ mix64(b).rotate_left(17)))
}

/// Uniform in [0, 1) from the top 53 bits of a hash.
#[inline]
pub(crate) fn unit_f64(h: u64) -> f64 {
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Standard normal draw (Box-Muller) from a hash.
pub(crate) fn gaussian(h: u64) -> f64 {
    let u1 = unit_f64(mix64(h ^ 0x2545_f491_4f6c_dd1d)).max(1e-300);
    let u2 = unit_f64(mix64(h.wrapping_add(0x1405_7b7e_f767_814f)));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Three independent standard normal draws from a hash.
pub(crate) fn gaussian3(h: u64) -> [f64; 3] {
    [gaussian(h), gaussian(mix64(h ^ 1)), gaussian(mix64(h ^ 2))]
}

/// Cheap, nearly normal draw (Irwin-Hall sum of four 16-bit uniforms, unit variance, bounded
/// at +-3.46): for per-pixel sensor noise where a logarithm per pixel would cost too much.
#[inline]
pub(crate) fn gaussian_fast(h: u64) -> f32 {
    const SCALE: f32 = 1.0 / 65536.0;
    let s = (h & 0xffff) + ((h >> 16) & 0xffff) + ((h >> 32) & 0xffff) + (h >> 48);
    // Sum of four U(0,1): mean 2, variance 1/3.
    (s as f32 * SCALE - 2.0) * 1.732_050_8
}

/// Uniform draw of zero mean and unit variance from the 16 bits of `h` at bit `shift`: the
/// cheapest per-channel pixel noise (read noise of about a digital number is not told apart
/// from Gaussian after quantisation).
#[inline]
pub(crate) fn uniform_bits(h: u64, shift: u32) -> f32 {
    const SCALE: f32 = 1.0 / 65536.0;
    (((h >> shift) & 0xffff) as f32 * SCALE - 0.5) * 3.464_101_6
}

/// 32-bit lattice hash for value noise and the terrain layout (cheaper than [`hash3`]).
#[inline]
pub(crate) fn lattice_hash(seed: u32, ix: i32, iy: i32) -> u32 {
    let mut h =
        seed ^ (ix as u32).wrapping_mul(0x9e37_79b1) ^ (iy as u32).wrapping_mul(0x85eb_ca77);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2c1b_3c6d);
    h ^= h >> 12;
    h = h.wrapping_mul(0x297a_2d39);
    h ^ (h >> 15)
}

/// Lattice value in [-1, 1).
#[inline]
fn lattice_value(seed: u32, ix: i32, iy: i32) -> f32 {
    (lattice_hash(seed, ix, iy) >> 8) as f32 * (2.0 / 16_777_216.0) - 1.0
}

/// Floor as an integer, cheaply: the baseline x86-64 target has no SSE4.1 `roundss`, so
/// `f32::floor` is a libm call and `as i32` carries saturation checks. Adding 1.5 * 2^23
/// rounds to the nearest integer, which then sits in the low mantissa bits; one comparison
/// turns rounding into flooring. Exact for |x| < 2^22; larger (or NaN) inputs take the
/// ordinary path.
#[inline]
pub(crate) fn floor_i32(x: f32) -> i32 {
    const MAGIC: f32 = 12_582_912.0;
    const MAGIC_BITS: i32 = 0x4b40_0000;
    const FAST_LIMIT: f32 = 4_194_304.0;
    if x.abs() < FAST_LIMIT {
        let r = ((x + MAGIC).to_bits() as i32).wrapping_sub(MAGIC_BITS);
        r - i32::from(r as f32 > x)
    } else {
        x.floor() as i32
    }
}

/// Round to the nearest integer (ties to even) by the same trick as [`floor_i32`], for pixel
/// values (|x| < 2^22; larger inputs take the ordinary path).
#[inline]
pub(crate) fn round_i32(x: f32) -> i32 {
    const MAGIC: f32 = 12_582_912.0;
    const MAGIC_BITS: i32 = 0x4b40_0000;
    const FAST_LIMIT: f32 = 4_194_304.0;
    if x.abs() < FAST_LIMIT {
        ((x + MAGIC).to_bits() as i32).wrapping_sub(MAGIC_BITS)
    } else {
        x.round_ties_even() as i32
    }
}

/// A lattice rotation by a Pythagorean triple: direction (a, b) / c with a^2 + b^2 = c^2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Rotation {
    /// Cosine numerator.
    pub a: i32,
    /// Sine numerator.
    pub b: i32,
    /// Common denominator, sqrt(a^2 + b^2).
    pub c: i32,
}

/// A value-noise octave on a rotated lattice that still tiles a square of side `period_m`.
///
/// Lattice coordinates are u = (a x + b y) n / P and v = (-b x + a y) n / P, so shifting by a
/// period moves (u, v) by integers; the lattice values are made periodic by reducing each
/// lattice point modulo the sublattice of those shifts (vectors (a n, -b n) and (b n, a n))
/// before hashing. Rotating every octave differently hides the grid that axis-aligned value
/// noise shows. The values over one period are tabulated, so a sample is four table reads.
/// Spacing: P / (n c).
#[derive(Clone, Debug)]
pub(crate) struct TiledOctave {
    rot: Rotation,
    /// n / P.
    scale: f32,
    period: f32,
    origin: (i32, i32),
    width: usize,
    table: Vec<f32>,
}

impl TiledOctave {
    /// Octave `index` of `seed`, rotated by `rot`, with `n * rot.c` lattice cells per period
    /// `period_m`.
    pub fn new(seed: u64, index: u64, period_m: f32, rot: Rotation, n: i32) -> Self {
        let hash_seed = (hash3(seed, index, 0x000c_7ae5) >> 32) as u32;
        let (a, b) = (rot.a, rot.b);
        // Lattice coordinates of the period's corners bound the indices a sample can touch.
        let us = [0, a * n, b * n, (a + b) * n];
        let vs = [0, -b * n, a * n, (a - b) * n];
        let lo = us.iter().chain(&vs).copied().min().unwrap_or(0) - 1;
        let hi = us.iter().chain(&vs).copied().max().unwrap_or(0) + 2;
        let width = (hi - lo + 1) as usize;
        let d = i64::from(n) * i64::from(rot.c) * i64::from(rot.c);
        let (a64, b64, n64) = (i64::from(a), i64::from(b), i64::from(n));
        let mut table = Vec::with_capacity(width * width);
        for j in lo..=hi {
            for i in lo..=hi {
                let (i, j) = (i64::from(i), i64::from(j));
                let s = (a64 * i - b64 * j).div_euclid(d);
                let t = (b64 * i + a64 * j).div_euclid(d);
                let ri = i - s * a64 * n64 - t * b64 * n64;
                let rj = j + s * b64 * n64 - t * a64 * n64;
                table.push(lattice_value(hash_seed, ri as i32, rj as i32));
            }
        }
        Self {
            rot,
            scale: n as f32 / period_m,
            period: period_m,
            origin: (lo, lo),
            width,
            table,
        }
    }

    /// Lattice spacing, metres.
    pub fn wavelength(&self) -> f32 {
        1.0 / (self.scale * self.rot.c as f32)
    }

    /// Noise in [-1, 1] at (x, y) metres (any point; reduced to the first period).
    #[inline]
    pub fn sample(&self, x: f32, y: f32) -> f32 {
        let (x, y) = (x.rem_euclid(self.period), y.rem_euclid(self.period));
        let (a, b) = (self.rot.a as f32, self.rot.b as f32);
        let u = (a * x + b * y) * self.scale;
        let v = (a * y - b * x) * self.scale;
        let (iu, iv) = (floor_i32(u), floor_i32(v));
        let (fu, fv) = (u - iu as f32, v - iv as f32);
        let su = fu * fu * (3.0 - 2.0 * fu);
        let sv = fv * fv * (3.0 - 2.0 * fv);
        let at = |i: i32, j: i32| {
            let (ti, tj) = ((i - self.origin.0) as usize, (j - self.origin.1) as usize);
            self.table.get(tj * self.width + ti).copied().unwrap_or(0.0)
        };
        let top = at(iu, iv) + (at(iu + 1, iv) - at(iu, iv)) * su;
        let bottom = at(iu, iv + 1) + (at(iu + 1, iv + 1) - at(iu, iv + 1)) * su;
        top + (bottom - top) * sv
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_matches_the_library() {
        for x in [
            0.0f32,
            -0.0,
            0.5,
            1.5,
            2.5,
            -0.5,
            -1.5,
            2.7,
            -2.3,
            3.999_999_8,
            -4.000_000_5,
            1e6 + 0.5,
            -4_194_303.5,
            4_194_304.0,
            -5e6,
            3e9,
            f32::NAN,
        ] {
            assert_eq!(floor_i32(x), x.floor() as i32, "{x}");
        }
        for i in -20_000..20_000 {
            let x = i as f32 * 0.013_7;
            assert_eq!(floor_i32(x), x.floor() as i32, "{x}");
        }
    }

    #[test]
    fn round_matches_the_library() {
        for x in [
            0.0f32, 0.49, 0.5, 1.5, 2.5, -0.5, -1.5, 254.6, 65535.4, 5e6, -7e6,
        ] {
            assert_eq!(round_i32(x), x.round_ties_even() as i32, "{x}");
        }
    }

    #[test]
    fn gaussians_have_unit_variance() {
        let n = 20_000u64;
        let (mut s, mut s2, mut f, mut f2) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let g = gaussian(mix64(i));
            s += g;
            s2 += g * g;
            let q = f64::from(gaussian_fast(mix64(i + n)));
            f += q;
            f2 += q * q;
        }
        let n = n as f64;
        assert!((s / n).abs() < 0.03 && (s2 / n - 1.0).abs() < 0.05);
        assert!((f / n).abs() < 0.03 && (f2 / n - 1.0).abs() < 0.05);
    }

    #[test]
    fn tiled_noise_is_continuous_bounded_and_periodic() {
        let rot = Rotation {
            a: -12,
            b: 5,
            c: 13,
        };
        let o = TiledOctave::new(7, 0, 4.0, rot, 2);
        assert!((o.wavelength() - 4.0 / 26.0).abs() < 1e-6);
        let mut prev = o.sample(0.0, 0.0);
        // 5 m along a line: across the period's edges too.
        for i in 1..10_000 {
            let x = i as f32 * 0.0005;
            let v = o.sample(x, 0.3 * x);
            assert!((-1.0..=1.0).contains(&v));
            assert!((v - prev).abs() < 0.015, "jump at {x}");
            prev = v;
            assert!((o.sample(x + 4.0, 0.3 * x - 8.0) - v).abs() < 1e-3);
        }
    }
}
