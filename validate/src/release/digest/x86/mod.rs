//! SHA-256 and SHA-512 of the same bytes in one pass on x86_64 CPUs with the SHA extensions
//! and AVX-512: SHA-256 runs on the SHA units while SHA-512 runs on the integer ALUs, so
//! interleaving the two keeps both busy (BENCHMARKS.md, `validate release`: the pair costs
//! less than either library's two digests one after the other).

mod sha256_ni;
mod sha512_avx512;

use std::arch::x86_64::_mm256_zeroupper;
use std::sync::OnceLock;

use sha512_avx512::{at4, Rounds512, Schedule4};

/// Bytes that [`compress_both`] takes at a time: two SHA-256 blocks per SHA-512 block, four
/// SHA-512 blocks per schedule.
pub const GROUP_BYTES: usize = 512;

/// Whether this CPU runs the code of this module (checked once).
pub fn available() -> bool {
    static AVAILABLE: OnceLock<bool> = OnceLock::new();
    *AVAILABLE.get_or_init(|| {
        std::is_x86_feature_detected!("sha")
            && std::is_x86_feature_detected!("sse4.1")
            && std::is_x86_feature_detected!("ssse3")
            && std::is_x86_feature_detected!("bmi2")
            && std::is_x86_feature_detected!("avx512f")
            && std::is_x86_feature_detected!("avx512vl")
            && std::is_x86_feature_detected!("avx512bw")
            && std::is_x86_feature_detected!("avx512dq")
    })
}

/// Both compressions over whole [`GROUP_BYTES`] groups.
///
/// # Safety
/// [`available`] must have returned true.
#[target_feature(enable = "sha,sse4.1,ssse3,bmi2,avx512f,avx512vl,avx512bw,avx512dq")]
unsafe fn compress_both_groups(state256: &mut [u32; 8], state512: &mut [u64; 8], bytes: &[u8]) {
    let mut wk: Schedule4 = [0; 320];
    // SAFETY: the caller checked every feature these calls need.
    unsafe {
        let mut s256 = sha256_ni::load(state256);
        for chunk in bytes.chunks_exact(GROUP_BYTES) {
            let Ok(group) = <&[u8; GROUP_BYTES]>::try_from(chunk) else {
                continue;
            };
            sha512_avx512::schedule4(group, &mut wk);
            // The SHA extensions are legacy-SSE instructions: dirty upper halves of the AVX-512
            // registers would make each of them wait for a merge.
            _mm256_zeroupper();
            for j in 0..4 {
                let block = |half: usize| -> &[u8; 64] {
                    let start = 128 * j + 64 * half;
                    <&[u8; 64]>::try_from(&group[start..start + 64]).unwrap_or(&[0; 64])
                };
                let first = sha256_ni::schedule(block(0));
                let second = sha256_ni::schedule(block(1));
                let word = |t: usize| wk[at4(j & 3, t)];
                let mut r = Rounds512::start(state512);
                let mut start = s256;
                // Eight SHA-512 rounds a turn with a SHA-256 group (four rounds) after each
                // pair, the fourth group in every fifth turn only: 16 groups, one SHA-256
                // block, in five turns. A loop, not 80 rounds written out: the body stays in
                // the µop cache (2.10 against 2.15 CPU s/GiB here).
                let mut q = 0usize;
                for turn in 0..10 {
                    let t = 8 * turn;
                    let m = if turn < 5 { &first } else { &second };
                    r.two_0(t, word);
                    sha256_ni::four_rounds(&mut s256, m[q % 16]);
                    r.two_2(t + 2, word);
                    sha256_ni::four_rounds(&mut s256, m[(q + 1) % 16]);
                    r.two_4(t + 4, word);
                    sha256_ni::four_rounds(&mut s256, m[(q + 2) % 16]);
                    r.two_6(t + 6, word);
                    q += 3;
                    if turn % 5 == 4 {
                        sha256_ni::four_rounds(&mut s256, m[q % 16]);
                        q += 1;
                        sha256_ni::feed_forward(&mut s256, start);
                        start = s256;
                    }
                }
                r.finish(state512);
            }
        }
        sha256_ni::store(s256, state256);
    }
}

/// Both compressions over the whole [`GROUP_BYTES`] groups of `bytes` (a multiple of it).
/// Returns false, having done nothing, where the CPU lacks the features.
pub fn compress_both(state256: &mut [u32; 8], state512: &mut [u64; 8], bytes: &[u8]) -> bool {
    if !available() || !bytes.len().is_multiple_of(GROUP_BYTES) {
        return false;
    }
    // SAFETY: `available` checked every feature the function enables.
    unsafe { compress_both_groups(state256, state512, bytes) };
    true
}

/// SHA-256 over whole 64-byte blocks; false where the CPU lacks the features.
pub fn compress256(state: &mut [u32; 8], blocks: &[[u8; 64]]) -> bool {
    if !available() {
        return false;
    }
    // SAFETY: `available` checked the SHA extensions, SSE4.1 and SSSE3.
    unsafe { sha256_ni::compress(state, blocks) };
    true
}

/// SHA-512 over whole 128-byte blocks; false where the CPU lacks the features.
pub fn compress512(state: &mut [u64; 8], blocks: &[[u8; 128]]) -> bool {
    if !available() {
        return false;
    }
    // SAFETY: `available` checked BMI2.
    unsafe { sha512_avx512::compress1(state, blocks) };
    true
}
