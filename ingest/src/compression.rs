//! Bounded decompression shared by the readers: the output may never exceed the size the file
//! claims, and that claim is capped, so corrupt sizes cannot exhaust memory.

use std::io::Read;

/// The largest unit (chunk, message) any reader will decompress.
pub const MAX_DECOMPRESSED: u64 = 4 << 30;

/// Compression codecs found in recordings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Codec {
    None,
    Bz2,
    /// LZ4 frame format (roslz4 and MCAP both use frames).
    Lz4,
    Zstd,
}

impl Codec {
    /// The name as recordings spell it.
    pub fn name(self) -> &'static str {
        match self {
            Codec::None => "none",
            Codec::Bz2 => "bz2",
            Codec::Lz4 => "lz4",
            Codec::Zstd => "zstd",
        }
    }
}

/// Decompresses `data`, which must expand to exactly `size` bytes (`None`: unknown size,
/// capped at [`MAX_DECOMPRESSED`]). The buffer grows with the real output, never to the claim
/// up front.
pub fn decompress(codec: Codec, data: &[u8], size: Option<u64>) -> Result<Vec<u8>, String> {
    let limit = size.unwrap_or(MAX_DECOMPRESSED);
    if limit > MAX_DECOMPRESSED {
        return Err(format!(
            "an uncompressed size below {MAX_DECOMPRESSED} bytes, found {limit}"
        ));
    }
    // Start from a modest guess; growth follows what actually decompresses.
    let guess = (data.len() as u64)
        .saturating_mul(4)
        .min(limit)
        .min(64 << 20) as usize;
    let mut out = Vec::with_capacity(guess);
    let read = |r: &mut dyn Read, out: &mut Vec<u8>| -> Result<(), String> {
        r.take(limit + 1)
            .read_to_end(out)
            .map(|_| ())
            .map_err(|e| format!("valid {} data ({e})", codec.name()))
    };
    match codec {
        Codec::None => out.extend_from_slice(data),
        Codec::Bz2 => read(&mut bzip2::read::BzDecoder::new(data), &mut out)?,
        Codec::Lz4 => read(&mut lz4_flex::frame::FrameDecoder::new(data), &mut out)?,
        Codec::Zstd => {
            let mut dec = zstd::stream::read::Decoder::with_buffer(data)
                .map_err(|e| format!("valid zstd data ({e})"))?;
            read(&mut dec, &mut out)?
        }
    }
    if let Some(size) = size {
        if out.len() as u64 != size {
            return Err(format!(
                "{} data that expands to {size} bytes, found {}{}",
                codec.name(),
                out.len().min(limit as usize),
                if out.len() as u64 > size {
                    " or more"
                } else {
                    ""
                }
            ));
        }
    }
    if out.len() as u64 > limit {
        return Err(format!("at most {limit} bytes after decompression"));
    }
    Ok(out)
}

/// Compresses with fixed settings (deterministic output).
pub fn compress(codec: Codec, data: &[u8]) -> std::io::Result<Vec<u8>> {
    use std::io::Write;
    Ok(match codec {
        Codec::None => data.to_vec(),
        Codec::Bz2 => {
            let mut enc = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::new(9));
            enc.write_all(data)?;
            enc.finish()?
        }
        Codec::Lz4 => {
            let mut enc = lz4_flex::frame::FrameEncoder::new(Vec::new());
            enc.write_all(data)?;
            enc.finish().map_err(std::io::Error::other)?
        }
        Codec::Zstd => zstd::bulk::compress(data, 3)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roundtrip_and_size_checks() {
        let data: Vec<u8> = (0..10_000u32)
            .flat_map(|i| (i % 251).to_le_bytes())
            .collect();
        for codec in [Codec::None, Codec::Bz2, Codec::Lz4, Codec::Zstd] {
            let packed = compress(codec, &data).expect("compresses");
            assert_eq!(
                decompress(codec, &packed, Some(data.len() as u64)).expect("ok"),
                data
            );
            let err = decompress(codec, &packed, Some(10)).expect_err("too big");
            assert!(err.contains("expands to 10 bytes"), "{codec:?}: {err}");
            if codec != Codec::None {
                let mut bad = packed.clone();
                let mid = bad.len() / 2;
                bad[mid] ^= 0xff;
                bad.truncate(bad.len() - 3);
                assert!(
                    decompress(codec, &bad, Some(data.len() as u64)).is_err(),
                    "{codec:?}"
                );
            }
        }
        assert!(decompress(Codec::Zstd, b"x", Some(MAX_DECOMPRESSED + 1)).is_err());
    }
}
