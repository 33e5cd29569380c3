//! [`Sha2Pair`]: SHA-256 and SHA-512 of the same bytes, in one pass where the CPU allows.

use super::{Sha256, Sha512};

/// Bytes fed to one digest, then the other, when the two run one after the other: the second
/// reads them from L1/L2.
const SLICE_BYTES: usize = 32 << 10;

/// SHA-256 and SHA-512 of the same bytes.
pub struct Sha2Pair(State);

enum State {
    #[cfg(target_arch = "x86_64")]
    Interleaved(Box<interleaved::Interleaved>),
    Separate(Box<(Sha256, Sha512)>),
}

impl Default for Sha2Pair {
    fn default() -> Self {
        Sha2Pair::new()
    }
}

impl Sha2Pair {
    /// Over no bytes yet: interleaved where the CPU has the features, else `ring`'s two.
    pub fn new() -> Self {
        #[cfg(target_arch = "x86_64")]
        if let Some(both) = interleaved::Interleaved::new() {
            return Sha2Pair(State::Interleaved(Box::new(both)));
        }
        Sha2Pair::separate()
    }

    /// `ring`'s two digests one after the other, whatever the CPU.
    pub fn separate() -> Self {
        Sha2Pair(State::Separate(Box::new((Sha256::new(), Sha512::new()))))
    }

    /// Whether this pair runs interleaved.
    pub fn is_interleaved(&self) -> bool {
        !matches!(self.0, State::Separate(..))
    }

    /// Feeds `bytes` to both.
    pub fn update(&mut self, bytes: &[u8]) {
        match &mut self.0 {
            #[cfg(target_arch = "x86_64")]
            State::Interleaved(both) => both.update(bytes),
            State::Separate(pair) => {
                let (sha256, sha512) = &mut **pair;
                for slice in bytes.chunks(SLICE_BYTES) {
                    sha256.update(slice);
                    sha512.update(slice);
                }
            }
        }
    }

    /// The two digests of everything fed.
    pub fn finalize(self) -> ([u8; 32], [u8; 64]) {
        match self.0 {
            #[cfg(target_arch = "x86_64")]
            State::Interleaved(both) => both.finalize(),
            State::Separate(pair) => (pair.0.finalize(), pair.1.finalize()),
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod interleaved {
    use super::super::x86::{self, GROUP_BYTES};

    const INITIAL256: [u32; 8] = [
        0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab,
        0x5be0cd19,
    ];
    const INITIAL512: [u64; 8] = [
        0x6a09e667f3bcc908,
        0xbb67ae8584caa73b,
        0x3c6ef372fe94f82b,
        0xa54ff53a5f1d36f1,
        0x510e527fade682d1,
        0x9b05688c2b3e6c1f,
        0x1f83d9abfb41bd6b,
        0x5be0cd19137e2179,
    ];

    /// The two states, the bytes short of a whole group, and the length so far.
    pub struct Interleaved {
        state256: [u32; 8],
        state512: [u64; 8],
        pending: [u8; GROUP_BYTES],
        used: usize,
        total: u64,
    }

    impl Interleaved {
        /// None where the CPU lacks the features.
        pub fn new() -> Option<Self> {
            x86::available().then_some(Interleaved {
                state256: INITIAL256,
                state512: INITIAL512,
                pending: [0; GROUP_BYTES],
                used: 0,
                total: 0,
            })
        }

        pub fn update(&mut self, mut bytes: &[u8]) {
            self.total = self.total.wrapping_add(bytes.len() as u64);
            if self.used > 0 {
                let take = (GROUP_BYTES - self.used).min(bytes.len());
                self.pending[self.used..self.used + take].copy_from_slice(&bytes[..take]);
                self.used += take;
                bytes = &bytes[take..];
                if self.used < GROUP_BYTES {
                    return;
                }
                x86::compress_both(&mut self.state256, &mut self.state512, &self.pending);
                self.used = 0;
            }
            let whole = bytes.len() - bytes.len() % GROUP_BYTES;
            x86::compress_both(&mut self.state256, &mut self.state512, &bytes[..whole]);
            let rest = &bytes[whole..];
            self.pending[..rest.len()].copy_from_slice(rest);
            self.used = rest.len();
        }

        pub fn finalize(mut self) -> ([u8; 32], [u8; 64]) {
            let bits = u128::from(self.total) * 8;
            let tail = &self.pending[..self.used];
            let blocks256: Vec<[u8; 64]> = padded::<64>(tail, &(bits as u64).to_be_bytes());
            let blocks512: Vec<[u8; 128]> = padded::<128>(tail, &bits.to_be_bytes());
            x86::compress256(&mut self.state256, &blocks256);
            x86::compress512(&mut self.state512, &blocks512);
            let mut sha256 = [0u8; 32];
            for (out, word) in sha256.chunks_exact_mut(4).zip(self.state256) {
                out.copy_from_slice(&word.to_be_bytes());
            }
            let mut sha512 = [0u8; 64];
            for (out, word) in sha512.chunks_exact_mut(8).zip(self.state512) {
                out.copy_from_slice(&word.to_be_bytes());
            }
            (sha256, sha512)
        }
    }

    /// `tail`, the 0x80 byte, zeros and the big-endian bit length `length`, as whole blocks.
    fn padded<const N: usize>(tail: &[u8], length: &[u8]) -> Vec<[u8; N]> {
        let mut bytes = tail.to_vec();
        bytes.push(0x80);
        while !(bytes.len() + length.len()).is_multiple_of(N) {
            bytes.push(0);
        }
        bytes.extend_from_slice(length);
        bytes
            .chunks_exact(N)
            .map(|c| {
                let mut block = [0u8; N];
                block.copy_from_slice(c);
                block
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(b: &[u8]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    /// Deterministic bytes (xorshift).
    fn bytes(n: usize, seed: u64) -> Vec<u8> {
        let mut x = seed | 1;
        (0..n)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 24) as u8
            })
            .collect()
    }

    fn both(parts: &[&[u8]], mut pair: Sha2Pair) -> (String, String) {
        for p in parts {
            pair.update(p);
        }
        let (a, b) = pair.finalize();
        (hex(&a), hex(&b))
    }

    #[test]
    fn fips_180_vectors_both_ways() {
        let cases: [(&[u8], &str, &str); 3] = [
            (
                b"",
                "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855",
                "cf83e1357eefb8bdf1542850d66d8007d620e4050b5715dc83f4a921d36ce9ce\
                 47d0d13c5d85f2b0ff8318d2877eec2f63b931bd47417a81a538327af927da3e",
            ),
            (
                b"abc",
                "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad",
                "ddaf35a193617abacc417349ae20413112e6fa4e89a97ea20a9eeee64b55d39a\
                 2192992a274fc1a836ba3c23a3feebbd454d4423643ce80e2a9ac94fa54ca49f",
            ),
            (
                b"abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmno\
                  ijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu",
                "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1",
                "8e959b75dae313da8cf4f72814fc143f8f7779c6eb9f7fa17299aeadb6889018\
                 501d289e4900f7e4331b99dec4b5433ac7d329eeb6dd26545e96e55b874be909",
            ),
        ];
        for (input, sha256, sha512) in cases {
            for pair in [Sha2Pair::new(), Sha2Pair::separate()] {
                assert_eq!(both(&[input], pair), (sha256.into(), sha512.into()));
            }
        }
    }

    #[test]
    fn interleaved_equals_ring_at_every_length_and_split() {
        if !Sha2Pair::new().is_interleaved() {
            eprintln!("this CPU lacks SHA-NI or AVX-512: Sha2Pair is ring's two digests");
            return;
        }
        // Every length around the group (512), block (64, 128) and padding boundaries, fed
        // whole and in uneven pieces.
        let data = bytes(4 * 512 + 300, 7);
        for n in (0..1200).chain([1535, 1536, 1537, 2047, 2048, 2049, data.len()]) {
            let input = &data[..n];
            let reference = both(&[input], Sha2Pair::separate());
            assert_eq!(both(&[input], Sha2Pair::new()), reference, "length {n}");
            let cut = [n / 3, n / 3 + (n % 7), n];
            let (a, rest) = input.split_at(cut[0].min(n));
            let (b, c) = rest.split_at((cut[1] - cut[0]).min(rest.len()));
            assert_eq!(
                both(&[a, b, c], Sha2Pair::new()),
                reference,
                "length {n} in 3"
            );
        }
        // A few MiB fed in pieces that never align with a group.
        let big = bytes((3 << 20) + 777, 11);
        let pieces: Vec<&[u8]> = big.chunks(100_003).collect();
        assert_eq!(
            both(&pieces, Sha2Pair::new()),
            both(&[&big], Sha2Pair::separate())
        );
    }
}
