//! SHA-512 (FIPS 180-4): the message schedule of four 128-byte blocks at once in AVX-512
//! registers (two words of each block per 128-bit lane, `vprorq` and `vpternlogq` for the sigma
//! functions), the rounds in scalar registers with BMI2 rotates. A lone block (the end of a
//! message) takes a scalar schedule.

use std::arch::x86_64::{
    __m128i, __m512i, _mm512_add_epi64, _mm512_alignr_epi8, _mm512_broadcast_i32x4,
    _mm512_broadcast_i64x2, _mm512_castsi128_si512, _mm512_inserti64x2, _mm512_ror_epi64,
    _mm512_setzero_si512, _mm512_shuffle_epi8, _mm512_srli_epi64, _mm512_storeu_si512,
    _mm512_ternarylogic_epi64, _mm_loadu_si128, _mm_set_epi64x,
};

/// The round constants.
pub const K512: [u64; 80] = [
    0x428a2f98d728ae22,
    0x7137449123ef65cd,
    0xb5c0fbcfec4d3b2f,
    0xe9b5dba58189dbbc,
    0x3956c25bf348b538,
    0x59f111f1b605d019,
    0x923f82a4af194f9b,
    0xab1c5ed5da6d8118,
    0xd807aa98a3030242,
    0x12835b0145706fbe,
    0x243185be4ee4b28c,
    0x550c7dc3d5ffb4e2,
    0x72be5d74f27b896f,
    0x80deb1fe3b1696b1,
    0x9bdc06a725c71235,
    0xc19bf174cf692694,
    0xe49b69c19ef14ad2,
    0xefbe4786384f25e3,
    0x0fc19dc68b8cd5b5,
    0x240ca1cc77ac9c65,
    0x2de92c6f592b0275,
    0x4a7484aa6ea6e483,
    0x5cb0a9dcbd41fbd4,
    0x76f988da831153b5,
    0x983e5152ee66dfab,
    0xa831c66d2db43210,
    0xb00327c898fb213f,
    0xbf597fc7beef0ee4,
    0xc6e00bf33da88fc2,
    0xd5a79147930aa725,
    0x06ca6351e003826f,
    0x142929670a0e6e70,
    0x27b70a8546d22ffc,
    0x2e1b21385c26c926,
    0x4d2c6dfc5ac42aed,
    0x53380d139d95b3df,
    0x650a73548baf63de,
    0x766a0abb3c77b2a8,
    0x81c2c92e47edaee6,
    0x92722c851482353b,
    0xa2bfe8a14cf10364,
    0xa81a664bbc423001,
    0xc24b8b70d0f89791,
    0xc76c51a30654be30,
    0xd192e819d6ef5218,
    0xd69906245565a910,
    0xf40e35855771202a,
    0x106aa07032bbd1b8,
    0x19a4c116b8d2d0c8,
    0x1e376c085141ab53,
    0x2748774cdf8eeb99,
    0x34b0bcb5e19b48a8,
    0x391c0cb3c5c95a63,
    0x4ed8aa4ae3418acb,
    0x5b9cca4f7763e373,
    0x682e6ff3d6b2b8a3,
    0x748f82ee5defb2fc,
    0x78a5636f43172f60,
    0x84c87814a1f0ab72,
    0x8cc702081a6439ec,
    0x90befffa23631e28,
    0xa4506cebde82bde9,
    0xbef9a3f7b2c67915,
    0xc67178f2e372532b,
    0xca273eceea26619c,
    0xd186b8c721c0c207,
    0xeada7dd6cde0eb1e,
    0xf57d4f7fee6ed178,
    0x06f067aa72176fba,
    0x0a637dc5a2c898a6,
    0x113f9804bef90dae,
    0x1b710b35131c471b,
    0x28db77f523047d84,
    0x32caab7b40c72493,
    0x3c9ebe0a15c9bebc,
    0x431d67c49c100d4c,
    0x4cc5d4becb3e42b6,
    0x597f299cfc657e2a,
    0x5fcb6fab3ad6faec,
    0x6c44198c4a475817,
];

/// Message words plus constants of four blocks: word `t` of block `j` at
/// `(t / 2) * 8 + 2 j + t % 2`, as the four 128-bit lanes of each 512-bit register hold them.
pub type Schedule4 = [u64; 320];

/// Where word `t` of block `j` lies in a [`Schedule4`].
#[inline(always)]
pub const fn at4(j: usize, t: usize) -> usize {
    (t / 2) * 8 + 2 * j + t % 2
}

#[inline(always)]
unsafe fn small_sigma0(x: __m512i) -> __m512i {
    _mm512_ternarylogic_epi64(
        _mm512_ror_epi64(x, 1),
        _mm512_ror_epi64(x, 8),
        _mm512_srli_epi64(x, 7),
        0x96,
    )
}

#[inline(always)]
unsafe fn small_sigma1(x: __m512i) -> __m512i {
    _mm512_ternarylogic_epi64(
        _mm512_ror_epi64(x, 19),
        _mm512_ror_epi64(x, 61),
        _mm512_srli_epi64(x, 6),
        0x96,
    )
}

/// The schedules of four consecutive blocks.
///
/// # Safety
/// The CPU must have AVX-512 F, VL, BW and DQ. The caller clears the upper register halves
/// (`vzeroupper`) before legacy-SSE code such as the SHA extensions.
#[inline]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq")]
pub unsafe fn schedule4(blocks: &[u8; 512], wk: &mut Schedule4) {
    let big_endian =
        _mm512_broadcast_i32x4(_mm_set_epi64x(0x0809_0a0b_0c0d_0e0f, 0x0001_0203_0405_0607));
    let p = blocks.as_ptr();
    let lane = |offset: usize| -> __m128i {
        // SAFETY: every offset below is at most 384 + 112, so 16 bytes stay inside the 512.
        unsafe { _mm_loadu_si128(p.add(offset).cast()) }
    };
    let mut x = [_mm512_setzero_si512(); 40];
    for (k, v) in x.iter_mut().take(8).enumerate() {
        let mut words = _mm512_castsi128_si512(lane(16 * k));
        words = _mm512_inserti64x2(words, lane(128 + 16 * k), 1);
        words = _mm512_inserti64x2(words, lane(256 + 16 * k), 2);
        words = _mm512_inserti64x2(words, lane(384 + 16 * k), 3);
        *v = _mm512_shuffle_epi8(words, big_endian);
    }
    for k in 8..40 {
        let w15 = _mm512_alignr_epi8(x[k - 7], x[k - 8], 8);
        let w7 = _mm512_alignr_epi8(x[k - 3], x[k - 4], 8);
        x[k] = _mm512_add_epi64(
            _mm512_add_epi64(x[k - 8], small_sigma0(w15)),
            _mm512_add_epi64(w7, small_sigma1(x[k - 1])),
        );
    }
    for (k, v) in x.iter().enumerate() {
        // SAFETY: constants 2 k, 2 k + 1 of the 80; the store writes wk[8 k .. 8 k + 8] of 320.
        unsafe {
            let constants =
                _mm512_broadcast_i64x2(_mm_loadu_si128(K512.as_ptr().add(2 * k).cast()));
            _mm512_storeu_si512(
                wk.as_mut_ptr().add(8 * k).cast(),
                _mm512_add_epi64(*v, constants),
            );
        }
    }
}

/// The message words plus constants of one block, in order.
pub fn schedule1(block: &[u8; 128]) -> [u64; 80] {
    let mut w = [0u64; 80];
    for (t, bytes) in block.chunks_exact(8).enumerate() {
        let mut word = [0u8; 8];
        word.copy_from_slice(bytes);
        w[t] = u64::from_be_bytes(word);
    }
    for t in 16..80 {
        let s0 = w[t - 15].rotate_right(1) ^ w[t - 15].rotate_right(8) ^ (w[t - 15] >> 7);
        let s1 = w[t - 2].rotate_right(19) ^ w[t - 2].rotate_right(61) ^ (w[t - 2] >> 6);
        w[t] = w[t - 16]
            .wrapping_add(s0)
            .wrapping_add(w[t - 7])
            .wrapping_add(s1);
    }
    for (word, k) in w.iter_mut().zip(K512) {
        *word = word.wrapping_add(k);
    }
    w
}

/// The eight working variables of a block in progress, and `b ^ c` carried for the majority.
pub struct Rounds512 {
    v: [u64; 8],
    b_xor_c: u64,
}

/// One round on the working variables named in their roles of this round: only `d` and `h`
/// change (the roles rotate instead of the values).
macro_rules! round {
    ($s:ident, $a:literal, $b:literal, $c:literal, $d:literal, $e:literal, $f:literal, $g:literal,
     $h:literal, $wk:expr) => {{
        let v = &mut $s.v;
        let e = v[$e];
        let a = v[$a];
        let choose = v[$g] ^ (e & (v[$f] ^ v[$g]));
        let sigma1 = e.rotate_right(14) ^ e.rotate_right(18) ^ e.rotate_right(41);
        let t1 = v[$h]
            .wrapping_add($wk)
            .wrapping_add(choose)
            .wrapping_add(sigma1);
        let a_xor_b = a ^ v[$b];
        let majority = v[$b] ^ (a_xor_b & $s.b_xor_c);
        $s.b_xor_c = a_xor_b;
        let sigma0 = a.rotate_right(28) ^ a.rotate_right(34) ^ a.rotate_right(39);
        v[$d] = v[$d].wrapping_add(t1);
        v[$h] = t1.wrapping_add(sigma0.wrapping_add(majority));
    }};
}

impl Rounds512 {
    /// Starts a block from the state.
    #[inline(always)]
    pub fn start(state: &[u64; 8]) -> Self {
        Rounds512 {
            v: *state,
            b_xor_c: state[1] ^ state[2],
        }
    }

    /// Rounds `t, t + 1`, `t % 8 == 0` (the roles of the variables repeat every 8 rounds).
    #[inline(always)]
    pub fn two_0(&mut self, t: usize, wk: impl Fn(usize) -> u64) {
        round!(self, 0, 1, 2, 3, 4, 5, 6, 7, wk(t));
        round!(self, 7, 0, 1, 2, 3, 4, 5, 6, wk(t + 1));
    }

    /// Rounds `t, t + 1`, `t % 8 == 2`.
    #[inline(always)]
    pub fn two_2(&mut self, t: usize, wk: impl Fn(usize) -> u64) {
        round!(self, 6, 7, 0, 1, 2, 3, 4, 5, wk(t));
        round!(self, 5, 6, 7, 0, 1, 2, 3, 4, wk(t + 1));
    }

    /// Rounds `t, t + 1`, `t % 8 == 4`.
    #[inline(always)]
    pub fn two_4(&mut self, t: usize, wk: impl Fn(usize) -> u64) {
        round!(self, 4, 5, 6, 7, 0, 1, 2, 3, wk(t));
        round!(self, 3, 4, 5, 6, 7, 0, 1, 2, wk(t + 1));
    }

    /// Rounds `t, t + 1`, `t % 8 == 6`.
    #[inline(always)]
    pub fn two_6(&mut self, t: usize, wk: impl Fn(usize) -> u64) {
        round!(self, 2, 3, 4, 5, 6, 7, 0, 1, wk(t));
        round!(self, 1, 2, 3, 4, 5, 6, 7, 0, wk(t + 1));
    }

    /// Rounds `8 i .. 8 i + 8`.
    #[inline(always)]
    pub fn eight(&mut self, i: usize, wk: impl Fn(usize) -> u64 + Copy) {
        let t = 8 * i;
        self.two_0(t, wk);
        self.two_2(t + 2, wk);
        self.two_4(t + 4, wk);
        self.two_6(t + 6, wk);
    }

    /// Adds the block's result to the state (after all 80 rounds).
    #[inline(always)]
    pub fn finish(self, state: &mut [u64; 8]) {
        for (s, v) in state.iter_mut().zip(self.v) {
            *s = s.wrapping_add(v);
        }
    }
}

/// Compresses whole 128-byte blocks one at a time (the end of a message).
///
/// # Safety
/// The CPU must have BMI2.
#[target_feature(enable = "bmi2")]
pub unsafe fn compress1(state: &mut [u64; 8], blocks: &[[u8; 128]]) {
    for block in blocks {
        let wk = schedule1(block);
        let mut r = Rounds512::start(state);
        for i in 0..10 {
            r.eight(i, |t| wk[t]);
        }
        r.finish(state);
    }
}
