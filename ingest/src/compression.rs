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

/// A claimed size is allocated up front (one exact buffer, no copies) only when it is at most
/// this many times the compressed size; beyond, the buffer grows with the real output.
const UPFRONT_RATIO: u64 = 32;
/// ... or at most this many bytes, whatever the ratio.
const UPFRONT_MIN: u64 = 1 << 20;

/// Data of unknown uncompressed size may expand to this many times its size...
const UNKNOWN_SIZE_RATIO: u64 = 1000;
/// ...or to this many bytes, whichever is more (a blank image compresses by far more than the
/// ratio, and no single message of a recording is near this size).
const UNKNOWN_SIZE_MIN: u64 = 256 << 20;

/// The most bytes data of `compressed` bytes and unknown uncompressed size may expand to.
fn unknown_size_limit(compressed: usize) -> u64 {
    (compressed as u64)
        .saturating_mul(UNKNOWN_SIZE_RATIO)
        .clamp(UNKNOWN_SIZE_MIN, MAX_DECOMPRESSED)
}

/// Decompresses `data`, which must expand to exactly `size` bytes (`None`: unknown size,
/// capped at 1000 times the compressed size or 256 MiB, whichever is more, and at
/// [`MAX_DECOMPRESSED`]). The buffer grows with the real output, never to the claim up front.
pub fn decompress(codec: Codec, data: &[u8], size: Option<u64>) -> Result<Vec<u8>, String> {
    decompress_within(
        codec,
        data,
        size,
        size.unwrap_or_else(|| unknown_size_limit(data.len())),
    )
}

/// [`decompress`] with the output capped at `limit` bytes.
fn decompress_within(
    codec: Codec,
    data: &[u8],
    size: Option<u64>,
    limit: u64,
) -> Result<Vec<u8>, String> {
    if limit > MAX_DECOMPRESSED {
        return Err(format!(
            "an uncompressed size below {MAX_DECOMPRESSED} bytes, found {limit}"
        ));
    }
    // A plausible claimed size is allocated up front: one exact buffer, no copies.
    let upfront = size.filter(|&size| {
        size <= (data.len() as u64)
            .saturating_mul(UPFRONT_RATIO)
            .max(UPFRONT_MIN)
    });
    if let (Codec::Zstd, Some(size)) = (codec, upfront) {
        // zstd refuses to write past the buffer.
        let out = zstd::bulk::decompress(data, size as usize)
            .map_err(|e| format!("zstd data that expands to {size} bytes ({e})"))?;
        if out.len() as u64 != size {
            return Err(format!(
                "zstd data that expands to {size} bytes, found {}",
                out.len()
            ));
        }
        return Ok(out);
    }
    // Start no larger than the input (or the plausible claim); growth follows what actually
    // decompresses.
    let guess = upfront.unwrap_or((data.len() as u64).min(limit)) as usize;
    let mut out = Vec::with_capacity(guess);
    let read = |r: &mut dyn Read, out: &mut Vec<u8>| -> Result<(), String> {
        read_bounded(r, out, limit).map_err(|e| format!("valid {} data ({e})", codec.name()))
    };
    match codec {
        Codec::None => out.extend_from_slice(data),
        Codec::Bz2 => bz2_bounded(data, &mut out, limit)?,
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

/// The most capacity a bounded output may take: `limit + 1` bytes, so one byte past the limit
/// shows that the data expands beyond it.
fn capacity_limit(limit: u64) -> usize {
    usize::try_from(limit.saturating_add(1)).unwrap_or(usize::MAX)
}

/// When `out` is full, doubles its capacity (at least 8 KiB, at most `cap_limit`); false when
/// it is full at `cap_limit` already.
fn grow_if_full(out: &mut Vec<u8>, cap_limit: usize) -> bool {
    if out.len() == out.capacity() {
        if out.len() >= cap_limit {
            return false;
        }
        let want = (out.capacity().max(4096) * 2).min(cap_limit);
        out.reserve_exact(want - out.len());
    }
    true
}

/// Reads to the end, growing `out` by doubling but never past `limit + 1` bytes of capacity
/// (`read_to_end` would double past a claimed size).
fn read_bounded(r: &mut dyn Read, out: &mut Vec<u8>, limit: u64) -> std::io::Result<()> {
    let cap_limit = capacity_limit(limit);
    loop {
        if !grow_if_full(out, cap_limit) {
            return Ok(());
        }
        let len = out.len();
        let spare = out.capacity() - len;
        out.resize(len + spare, 0);
        match r.read(&mut out[len..]) {
            Ok(0) => {
                out.truncate(len);
                return Ok(());
            }
            Ok(n) => out.truncate(len + n),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => out.truncate(len),
            Err(e) => {
                out.truncate(len);
                return Err(e);
            }
        }
    }
}

/// Decompresses one bz2 stream straight into `out`'s spare capacity (no intermediate buffer,
/// no zero-filling), growing it by doubling but never past `limit + 1` bytes of capacity.
fn bz2_bounded(data: &[u8], out: &mut Vec<u8>, limit: u64) -> Result<(), String> {
    let cap_limit = capacity_limit(limit);
    let mut d = bzip2::Decompress::new(false);
    loop {
        if !grow_if_full(out, cap_limit) {
            // More output than the limit allows: the caller reports the size.
            return Ok(());
        }
        let (read, written) = (d.total_in(), out.len());
        let rest = data.get(read as usize..).unwrap_or_default();
        match d.decompress_vec(rest, out) {
            Ok(bzip2::Status::StreamEnd) => return Ok(()),
            Ok(_) if d.total_in() == read && out.len() == written => {
                return Err(format!(
                "valid bz2 data (the stream ends after {read} of {} bytes without its end marker)",
                data.len()
            ))
            }
            Ok(_) => {}
            Err(e) => return Err(format!("valid bz2 data ({e})")),
        }
    }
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
            // With a content checksum, so damage inside a chunk is detected by every reader.
            let info = lz4_flex::frame::FrameInfo::new().content_checksum(true);
            let mut enc = lz4_flex::frame::FrameEncoder::with_frame_info(info, Vec::new());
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
                bad.truncate(bad.len() * 3 / 4);
                assert!(
                    decompress(codec, &bad, Some(data.len() as u64)).is_err(),
                    "{codec:?}"
                );
            }
        }
        assert!(decompress(Codec::Zstd, b"x", Some(MAX_DECOMPRESSED + 1)).is_err());
        // A bz2 stream cut short, with the size known and unknown.
        let packed = compress(Codec::Bz2, &data).expect("compresses");
        for size in [Some(data.len() as u64), None] {
            let err = decompress(Codec::Bz2, &packed[..packed.len() - 20], size).expect_err("cut");
            assert!(err.contains("without its end marker"), "{err}");
        }
    }

    #[test]
    fn unknown_sizes_are_capped_by_the_ratio_or_the_floor() {
        assert_eq!(unknown_size_limit(10), UNKNOWN_SIZE_MIN);
        assert_eq!(unknown_size_limit(1 << 20), 1000 << 20);
        assert_eq!(unknown_size_limit(usize::MAX), MAX_DECOMPRESSED);
        // A frame of unknown size that expands past its cap is refused at the cap.
        let zeros = vec![0u8; 1 << 20];
        let packed = compress(Codec::Zstd, &zeros).expect("compresses");
        let err = decompress_within(Codec::Zstd, &packed, None, 4096).expect_err("bomb");
        assert!(err.contains("at most 4096 bytes"), "{err}");
        let out = decompress_within(Codec::Zstd, &packed, None, 1 << 20).expect("fits");
        assert_eq!(out.len(), 1 << 20);
    }
}
