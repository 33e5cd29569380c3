//! SHA-256 and SHA-512. One digest alone comes from `ring` (BoringSSL's assembly: SHA-NI for
//! SHA-256, AVX for SHA-512), which hashed 17 % (SHA-256) to 25 % (SHA-512) faster than
//! RustCrypto's `sha2` with its asm backend on the development machine. Both digests of the same
//! bytes ([`Sha2Pair`]) come from one interleaved pass where the CPU has the SHA extensions and
//! AVX-512 ([`x86`]), else from `ring` (BENCHMARKS.md, `validate release`).

mod pair;
#[cfg(target_arch = "x86_64")]
mod x86;

pub use pair::Sha2Pair;

use ring::digest::{Context, SHA256, SHA512};

/// An incremental SHA-256.
pub struct Sha256(Context);

/// An incremental SHA-512.
pub struct Sha512(Context);

macro_rules! hasher {
    ($name:ident, $alg:expr, $len:expr) => {
        impl Default for $name {
            fn default() -> Self {
                $name::new()
            }
        }

        impl $name {
            /// A hasher over no bytes yet.
            pub fn new() -> Self {
                $name(Context::new(&$alg))
            }

            /// Feeds `bytes`.
            pub fn update(&mut self, bytes: &[u8]) {
                self.0.update(bytes);
            }

            /// The digest of everything fed.
            pub fn finalize(self) -> [u8; $len] {
                let mut out = [0u8; $len];
                out.copy_from_slice(self.0.finish().as_ref());
                out
            }
        }
    };
}

hasher!(Sha256, SHA256, 32);
hasher!(Sha512, SHA512, 64);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_digests() {
        // FIPS 180-2 test vector "abc".
        let hex = |b: &[u8]| b.iter().map(|x| format!("{x:02x}")).collect::<String>();
        let mut h = Sha256::new();
        h.update(b"abc");
        assert_eq!(
            hex(&h.finalize()),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        let mut h = Sha512::new();
        h.update(b"a");
        h.update(b"bc");
        assert_eq!(
            hex(&h.finalize()),
            "ddaf35a193617abacc417349ae20413112e6fa4e89a97ea20a9eeee64b55d39a\
             2192992a274fc1a836ba3c23a3feebbd454d4423643ce80e2a9ac94fa54ca49f"
        );
    }
}
