//! Checksums of files: one read pass feeding SHA-256 and (for bag payloads) SHA-512, with the
//! `sha2` crate's accelerated paths (SHA-NI, AVX2, assembly).

use crate::error::ReleaseError;
use sha2::{Digest, Sha256, Sha512};
use std::io::Read;
use std::path::Path;

/// Bytes read at a time.
const CHUNK: usize = 1 << 20;

/// Size and checksums of one file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Digests {
    pub bytes: u64,
    /// Lower-case hex.
    pub sha256: String,
    /// Lower-case hex; empty when not asked for.
    pub sha512: String,
}

/// Lower-case hex of `bytes`.
pub fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        s.push(DIGITS[usize::from(b >> 4)] as char);
        s.push(DIGITS[usize::from(b & 15)] as char);
    }
    s
}

/// SHA-256 of bytes in memory, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// Reads `path` once: its size, SHA-256 and, when `sha512`, SHA-512.
pub fn digest_file(path: &Path, sha512: bool) -> Result<Digests, ReleaseError> {
    let mut f = std::fs::File::open(path).map_err(ReleaseError::io(path))?;
    let mut a = Sha256::new();
    let mut b = sha512.then(Sha512::new);
    let mut buf = vec![0u8; CHUNK];
    let mut bytes = 0u64;
    loop {
        let n = f.read(&mut buf).map_err(ReleaseError::io(path))?;
        if n == 0 {
            break;
        }
        bytes += n as u64;
        a.update(&buf[..n]);
        if let Some(b) = &mut b {
            b.update(&buf[..n]);
        }
    }
    Ok(Digests {
        bytes,
        sha256: hex(&a.finalize()),
        sha512: b.map(|b| hex(&b.finalize())).unwrap_or_default(),
    })
}

/// Digests of bytes in memory (both algorithms).
pub fn digest_bytes(bytes: &[u8]) -> Digests {
    Digests {
        bytes: bytes.len() as u64,
        sha256: hex(&Sha256::digest(bytes)),
        sha512: hex(&Sha512::digest(bytes)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_answers() {
        let d = digest_bytes(b"abc");
        assert_eq!(
            d.sha256,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert!(d.sha512.starts_with("ddaf35a193617aba"));
        let dir = tempfile::tempdir().expect("tmp");
        let p = dir.path().join("abc");
        std::fs::write(&p, b"abc").expect("write");
        assert_eq!(digest_file(&p, true).expect("digest"), d);
    }
}
