//! SHA-256 (FIPS 180-4) on the SHA extensions: the message schedule with `sha256msg1/2`, four
//! rounds per pair of `sha256rnds2`. The state is held as the instructions want it: ABEF and
//! CDGH in two vectors.

use std::arch::x86_64::{
    __m128i, _mm_add_epi32, _mm_alignr_epi8, _mm_blend_epi16, _mm_loadu_si128, _mm_set_epi64x,
    _mm_setzero_si128, _mm_sha256msg1_epu32, _mm_sha256msg2_epu32, _mm_sha256rnds2_epu32,
    _mm_shuffle_epi32, _mm_shuffle_epi8, _mm_storeu_si128,
};

/// The round constants.
pub const K256: [u32; 64] = [
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2,
];

/// The state as the SHA extensions hold it.
#[derive(Clone, Copy)]
pub struct State256 {
    /// A, B, E, F.
    pub abef: __m128i,
    /// C, D, G, H.
    pub cdgh: __m128i,
}

/// The state words A..H in the instructions' layout.
///
/// # Safety
/// The CPU must have SSE4.1.
#[inline]
#[target_feature(enable = "sse4.1,ssse3")]
pub unsafe fn load(state: &[u32; 8]) -> State256 {
    // SAFETY: both loads read 16 bytes inside the 32 of `state`.
    let (dcba, hgfe) = unsafe {
        (
            _mm_loadu_si128(state.as_ptr().cast()),
            _mm_loadu_si128(state.as_ptr().add(4).cast()),
        )
    };
    let cdab = _mm_shuffle_epi32(dcba, 0xB1);
    let efgh = _mm_shuffle_epi32(hgfe, 0x1B);
    State256 {
        abef: _mm_alignr_epi8(cdab, efgh, 8),
        cdgh: _mm_blend_epi16(efgh, cdab, 0xF0),
    }
}

/// Back to the words A..H.
///
/// # Safety
/// The CPU must have SSE4.1.
#[inline]
#[target_feature(enable = "sse4.1,ssse3")]
pub unsafe fn store(s: State256, state: &mut [u32; 8]) {
    let feba = _mm_shuffle_epi32(s.abef, 0x1B);
    let dchg = _mm_shuffle_epi32(s.cdgh, 0xB1);
    let dcba = _mm_blend_epi16(feba, dchg, 0xF0);
    let hgfe = _mm_alignr_epi8(dchg, feba, 8);
    // SAFETY: both stores write 16 bytes inside the 32 of `state`.
    unsafe {
        _mm_storeu_si128(state.as_mut_ptr().cast(), dcba);
        _mm_storeu_si128(state.as_mut_ptr().add(4).cast(), hgfe);
    }
}

/// The 64 message words plus round constants of one 64-byte block, four per vector.
///
/// # Safety
/// The CPU must have the SHA extensions and SSSE3.
#[inline]
#[target_feature(enable = "sha,sse4.1,ssse3")]
pub unsafe fn schedule(block: &[u8; 64]) -> [__m128i; 16] {
    let big_endian = _mm_set_epi64x(0x0c0d_0e0f_0809_0a0b, 0x0405_0607_0001_0203);
    let mut w = [_mm_setzero_si128(); 16];
    for (i, word) in w.iter_mut().take(4).enumerate() {
        // SAFETY: reads bytes 16 i .. 16 i + 16 of the 64-byte block.
        let v = unsafe { _mm_loadu_si128(block.as_ptr().add(16 * i).cast()) };
        *word = _mm_shuffle_epi8(v, big_endian);
    }
    for k in 0..12 {
        let x = _mm_sha256msg1_epu32(w[k], w[k + 1]);
        let x = _mm_add_epi32(x, _mm_alignr_epi8(w[k + 3], w[k + 2], 4));
        w[k + 4] = _mm_sha256msg2_epu32(x, w[k + 3]);
    }
    for (g, word) in w.iter_mut().enumerate() {
        // SAFETY: reads constants 4 g .. 4 g + 4 of the 64.
        let k = unsafe { _mm_loadu_si128(K256.as_ptr().add(4 * g).cast()) };
        *word = _mm_add_epi32(*word, k);
    }
    w
}

/// Four rounds with `wk` (message words plus constants).
///
/// # Safety
/// The CPU must have the SHA extensions.
#[inline]
#[target_feature(enable = "sha,sse4.1,ssse3")]
pub unsafe fn four_rounds(s: &mut State256, wk: __m128i) {
    s.cdgh = _mm_sha256rnds2_epu32(s.cdgh, s.abef, wk);
    s.abef = _mm_sha256rnds2_epu32(s.abef, s.cdgh, _mm_shuffle_epi32(wk, 0x0E));
}

/// Adds the state at the start of a block (the feed-forward).
///
/// # Safety
/// The CPU must have SSE2 (every x86_64 has).
#[inline]
#[target_feature(enable = "sse4.1,ssse3")]
pub unsafe fn feed_forward(s: &mut State256, start: State256) {
    s.abef = _mm_add_epi32(s.abef, start.abef);
    s.cdgh = _mm_add_epi32(s.cdgh, start.cdgh);
}

/// Compresses whole 64-byte blocks.
///
/// # Safety
/// The CPU must have the SHA extensions, SSE4.1 and SSSE3.
#[target_feature(enable = "sha,sse4.1,ssse3")]
pub unsafe fn compress(state: &mut [u32; 8], blocks: &[[u8; 64]]) {
    // SAFETY: the caller guarantees the CPU features every call below needs.
    unsafe {
        let mut s = load(state);
        for block in blocks {
            let start = s;
            let wk = schedule(block);
            for v in wk {
                four_rounds(&mut s, v);
            }
            feed_forward(&mut s, start);
        }
        store(s, state);
    }
}
