//! A deterministic pax (POSIX.1-2001) tar writer: ustar headers with fixed metadata (mtime
//! given, uid/gid 0 with no user or group names, modes 0644 and 0755, no device numbers), a pax
//! extended header only for what ustar cannot hold (long or non-ASCII paths, sizes of 8 GiB and
//! more) and never an atime or ctime; regular files and folders only. The archive ends with two
//! zero blocks, padded with zeros to whole 10240-byte records as GNU tar and Python write it.

use std::io::{self, Read, Write};

/// Bytes of a header or data block.
pub const BLOCK: usize = 512;
/// Bytes of a record (20 blocks): the archive is padded to a multiple of it.
pub const RECORD: u64 = 20 * BLOCK as u64;
/// Mode of files.
pub const FILE_MODE: u32 = 0o644;
/// Mode of folders.
pub const DIR_MODE: u32 = 0o755;
/// Largest size the ustar size field holds (11 octal digits).
const USTAR_MAX_SIZE: u64 = 0o777_7777_7777;

/// Writes entries to `W`, counting the bytes written.
pub struct TarWriter<W: Write> {
    out: W,
    mtime: u64,
    written: u64,
}

fn octal(field: &mut [u8], value: u64) {
    // Zero-padded octal, NUL-terminated, filling the field.
    let digits = field.len() - 1;
    let s = format!("{value:0digits$o}");
    field[..digits].copy_from_slice(&s.as_bytes()[s.len() - digits..]);
    field[digits] = 0;
}

/// Splits `name` into ustar (prefix, name) fields, if it fits.
fn ustar_split(name: &str) -> Option<(&str, &str)> {
    if !name.is_ascii() {
        return None;
    }
    if name.len() <= 100 {
        return Some(("", name));
    }
    // The prefix ends at a '/', which is not stored.
    let bytes = name.as_bytes();
    (0..bytes.len())
        .filter(|&i| bytes[i] == b'/')
        .find(|&i| i <= 155 && bytes.len() - i - 1 <= 100 && i > 0 && i + 1 < bytes.len())
        .map(|i| (&name[..i], &name[i + 1..]))
}

/// One pax record: `"<len> <key>=<value>\n"`, the length counting itself.
fn pax_record(key: &str, value: &str) -> String {
    let body = format!(" {key}={value}\n");
    let mut len = body.len() + 1;
    while len.to_string().len() + body.len() != len {
        len = len.to_string().len() + body.len();
    }
    format!("{len}{body}")
}

impl<W: Write> TarWriter<W> {
    /// A writer whose entries all get `mtime` (seconds since the Unix epoch).
    pub fn new(out: W, mtime: u64) -> TarWriter<W> {
        TarWriter {
            out,
            mtime,
            written: 0,
        }
    }

    fn put(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.out.write_all(bytes)?;
        self.written += bytes.len() as u64;
        Ok(())
    }

    fn pad(&mut self, len: u64) -> io::Result<()> {
        let rem = (len % BLOCK as u64) as usize;
        if rem != 0 {
            self.put(&[0u8; BLOCK][..BLOCK - rem])?;
        }
        Ok(())
    }

    fn header(&mut self, name: &str, size: u64, kind: u8, mode: u32) -> io::Result<()> {
        let mut pax = String::new();
        let (prefix, short) = match ustar_split(name) {
            Some(split) => split,
            None => {
                pax.push_str(&pax_record("path", name));
                // A readable stand-in in the ustar field: the tail of the name, ASCII only.
                ("", "")
            }
        };
        let size_field = if size > USTAR_MAX_SIZE {
            pax.push_str(&pax_record("size", &size.to_string()));
            0
        } else {
            size
        };
        if !pax.is_empty() {
            let base = name.trim_end_matches('/').rsplit('/').next().unwrap_or("");
            let ascii: String = base.chars().filter(char::is_ascii).collect();
            let mut pax_name = format!("PaxHeaders/{ascii}");
            pax_name.truncate(100);
            let block = self.raw_header("", &pax_name, pax.len() as u64, b'x', FILE_MODE);
            self.put(&block)?;
            self.put(pax.as_bytes())?;
            self.pad(pax.len() as u64)?;
        }
        let fallback: String;
        let short = if short.is_empty() {
            let ascii: String = name.chars().filter(char::is_ascii).collect();
            fallback = ascii[ascii.len().saturating_sub(100)..].to_string();
            fallback.as_str()
        } else {
            short
        };
        let block = self.raw_header(prefix, short, size_field, kind, mode);
        self.put(&block)
    }

    fn raw_header(&self, prefix: &str, name: &str, size: u64, kind: u8, mode: u32) -> [u8; BLOCK] {
        let mut h = [0u8; BLOCK];
        h[..name.len()].copy_from_slice(name.as_bytes());
        octal(&mut h[100..108], u64::from(mode));
        octal(&mut h[108..116], 0);
        octal(&mut h[116..124], 0);
        octal(&mut h[124..136], size);
        octal(&mut h[136..148], self.mtime);
        h[156] = kind;
        h[257..263].copy_from_slice(b"ustar\0");
        h[263..265].copy_from_slice(b"00");
        octal(&mut h[329..337], 0);
        octal(&mut h[337..345], 0);
        h[345..345 + prefix.len()].copy_from_slice(prefix.as_bytes());
        // The checksum is computed with its own field as spaces, then written as six octal
        // digits, NUL, space.
        h[148..156].copy_from_slice(b"        ");
        let sum: u32 = h.iter().map(|&b| u32::from(b)).sum();
        let s = format!("{sum:06o}");
        h[148..154].copy_from_slice(s.as_bytes());
        h[154] = 0;
        h[155] = b' ';
        h
    }

    /// A folder (`name` without a trailing `/`: it is added).
    pub fn dir(&mut self, name: &str) -> io::Result<()> {
        self.header(&format!("{name}/"), 0, b'5', DIR_MODE)
    }

    /// A regular file of exactly `size` bytes read from `data`.
    pub fn file(&mut self, name: &str, size: u64, data: &mut dyn Read) -> io::Result<()> {
        self.header(name, size, b'0', FILE_MODE)?;
        let copied = io::copy(&mut data.take(size), &mut self.out)?;
        self.written += copied;
        if copied != size {
            return Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                format!(
                    "{name}: {copied} bytes where {size} were expected (changed while archived?)"
                ),
            ));
        }
        self.pad(size)
    }

    /// Writes the end of the archive and returns the output.
    pub fn finish(mut self) -> io::Result<W> {
        self.put(&[0u8; 2 * BLOCK])?;
        let rem = self.written % RECORD;
        if rem != 0 {
            let zeros = vec![0u8; (RECORD - rem) as usize];
            self.put(&zeros)?;
        }
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pax_record_lengths_count_themselves() {
        let r = pax_record("path", "a");
        assert_eq!(r, "9 path=a\n");
        assert_eq!(r.len(), 9);
        let long = "x".repeat(95);
        let r = pax_record("path", &long);
        assert_eq!(r.len().to_string(), r.split(' ').next().unwrap_or(""));
    }

    #[test]
    fn headers_are_fixed_and_checksummed() {
        let mut w = TarWriter::new(Vec::new(), 1_797_379_200);
        w.dir("bag").expect("dir");
        w.file("bag/a.txt", 3, &mut &b"abc"[..]).expect("file");
        let long = format!("bag/{}/{}", "d".repeat(120), "f".repeat(90));
        w.file(&long, 0, &mut &b""[..]).expect("long");
        let very_long = format!("bag/{}", "e".repeat(300));
        w.file(&very_long, 1, &mut &b"z"[..]).expect("pax");
        let out = w.finish().expect("finish");
        assert_eq!(out.len() as u64 % RECORD, 0);
        let h = &out[..BLOCK];
        assert_eq!(&h[..4], b"bag/");
        assert_eq!(h[156], b'5');
        assert_eq!(&h[100..108], b"0000755\0");
        assert_eq!(&h[136..148], b"15310352200\0");
        assert_eq!(&h[257..265], b"ustar\x0000");
        assert!(
            h[265..329].iter().all(|&b| b == 0),
            "no user or group names"
        );
        let sum: u32 = h
            .iter()
            .enumerate()
            .map(|(i, &b)| {
                if (148..156).contains(&i) {
                    32
                } else {
                    u32::from(b)
                }
            })
            .sum();
        let stored = u32::from_str_radix(std::str::from_utf8(&h[148..154]).expect("ascii"), 8);
        assert_eq!(stored, Ok(sum));
        // The long name fits in prefix + name; the very long one needs a pax header.
        let third = &out[3 * BLOCK..4 * BLOCK];
        assert_eq!(third[156], b'0');
        assert_eq!(&third[345..349], b"bag/");
        let fourth = &out[4 * BLOCK..5 * BLOCK];
        assert_eq!(fourth[156], b'x');
        let records = std::str::from_utf8(&out[5 * BLOCK..5 * BLOCK + 320]).expect("utf8");
        assert!(
            records.contains(&format!(" path={very_long}\n")),
            "{records}"
        );
    }
}
