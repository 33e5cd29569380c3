//! A streaming reader of POSIX tar (ustar headers, pax extended headers, GNU long names), written
//! from POSIX.1-2017 `pax` and checking every header it parses: checksum, numeric fields, pax
//! records, pax size against ustar size, truncation, the end-of-archive blocks and what follows
//! them. It never writes anything anywhere; entry data is handed out in pieces.

use std::io::{self, Read};

/// Tar block size.
pub const BLOCK: usize = 512;
/// The most bytes of a pax extended header or a GNU long name that are read.
pub const MAX_EXTENDED_HEADER_BYTES: u64 = 1 << 20;

/// What an entry is, from its type flag.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EntryType {
    /// '0', NUL or '7'.
    File,
    /// '5'.
    Dir,
    /// '1'.
    HardLink,
    /// '2'.
    SymLink,
    /// '3'.
    CharDevice,
    /// '4'.
    BlockDevice,
    /// '6'.
    Fifo,
    /// Anything else.
    Other(u8),
}

impl EntryType {
    fn of(flag: u8) -> Self {
        match flag {
            b'0' | 0 | b'7' => EntryType::File,
            b'5' => EntryType::Dir,
            b'1' => EntryType::HardLink,
            b'2' => EntryType::SymLink,
            b'3' => EntryType::CharDevice,
            b'4' => EntryType::BlockDevice,
            b'6' => EntryType::Fifo,
            other => EntryType::Other(other),
        }
    }

    /// In words.
    pub fn describe(&self) -> String {
        match self {
            EntryType::File => "a regular file".into(),
            EntryType::Dir => "a folder".into(),
            EntryType::HardLink => "a hard link".into(),
            EntryType::SymLink => "a symbolic link".into(),
            EntryType::CharDevice => "a character device".into(),
            EntryType::BlockDevice => "a block device".into(),
            EntryType::Fifo => "a FIFO".into(),
            EntryType::Other(flag) => format!("an entry of type flag {:?}", *flag as char),
        }
    }
}

/// One entry's header, pax records applied.
#[derive(Clone, Debug)]
pub struct TarEntry {
    /// The name (pax `path`, GNU long name, or ustar prefix + name).
    pub name: String,
    /// What it is.
    pub kind: EntryType,
    /// Bytes of data.
    pub size: u64,
    /// Where its header starts in the (decompressed) stream.
    pub offset: u64,
    /// The link target of a link.
    pub link: Option<String>,
}

/// Why the stream cannot be read on (each names the entry and the byte offset).
#[derive(Debug, thiserror::Error)]
pub enum TarError {
    /// Reading failed.
    #[error("read error at byte {offset}: {source}")]
    Io {
        /// Where.
        offset: u64,
        /// Why.
        source: io::Error,
    },
    /// The stream ended inside a header or an entry's data, or before the end-of-archive blocks.
    #[error("truncated at byte {offset}: {what}")]
    Truncated {
        /// Where it ended.
        offset: u64,
        /// What was being read.
        what: String,
    },
    /// A header whose checksum does not match its bytes.
    #[error(
        "header at byte {offset}: checksum field says {stored}, the header sums to {computed}"
    )]
    Checksum {
        /// Header offset.
        offset: u64,
        /// What the field holds (as text).
        stored: String,
        /// The unsigned byte sum.
        computed: u64,
    },
    /// A header field that is not what the format allows.
    #[error("header at byte {offset}: {why}")]
    Header {
        /// Header offset.
        offset: u64,
        /// What is wrong.
        why: String,
    },
    /// Bytes other than zeros after the end-of-archive blocks.
    #[error("{count} non-zero bytes after the end-of-archive blocks, the first at byte {offset}")]
    TrailingGarbage {
        /// First non-zero byte.
        offset: u64,
        /// How many non-zero bytes (counted up to the end of the stream).
        count: u64,
    },
}

/// Pax records that apply to the next entry.
#[derive(Debug, Default)]
struct Pending {
    path: Option<String>,
    link: Option<String>,
    size: Option<u64>,
}

/// Reads entries one after the other from a tar stream.
pub struct TarStream<R: Read> {
    inner: R,
    offset: u64,
    /// Data bytes of the current entry not yet handed out.
    remaining: u64,
    /// Padding after the current entry's data.
    padding: u64,
    /// The current entry's name, for errors.
    current: String,
    ended: bool,
}

impl<R: Read> TarStream<R> {
    /// Reads from `inner`, which starts at the first header.
    pub fn new(inner: R) -> Self {
        TarStream {
            inner,
            offset: 0,
            remaining: 0,
            padding: 0,
            current: String::new(),
            ended: false,
        }
    }

    /// Bytes consumed so far.
    pub fn offset(&self) -> u64 {
        self.offset
    }

    /// Reads some data of the current entry into `buf`; 0 at its end.
    pub fn read_data(&mut self, buf: &mut [u8]) -> Result<usize, TarError> {
        if self.remaining == 0 {
            return Ok(0);
        }
        let want = (buf.len() as u64).min(self.remaining) as usize;
        let n = self.read_some(&mut buf[..want])?;
        if n == 0 {
            return Err(TarError::Truncated {
                offset: self.offset,
                what: format!(
                    "{} more data bytes of {}",
                    self.remaining,
                    quote_name(&self.current)
                ),
            });
        }
        self.remaining -= n as u64;
        Ok(n)
    }

    /// The next entry, after skipping what is left of the current one; None after the
    /// end-of-archive blocks (and the check that only zeros follow them).
    pub fn next_entry(&mut self) -> Result<Option<TarEntry>, TarError> {
        if self.ended {
            return Ok(None);
        }
        self.skip_rest()?;
        let mut pending = Pending::default();
        loop {
            let offset = self.offset;
            let mut block = [0u8; BLOCK];
            if !self.read_block(&mut block)? {
                return Err(TarError::Truncated {
                    offset,
                    what: "a header or the end-of-archive blocks".into(),
                });
            }
            if block.iter().all(|&b| b == 0) {
                let mut second = [0u8; BLOCK];
                let second_offset = self.offset;
                if !self.read_block(&mut second)? {
                    return Err(TarError::Truncated {
                        offset: second_offset,
                        what: "the second end-of-archive block".into(),
                    });
                }
                if second.iter().any(|&b| b != 0) {
                    return Err(TarError::Header {
                        offset,
                        why: "a lone zero block followed by a header".into(),
                    });
                }
                self.ended = true;
                self.check_trailing()?;
                return Ok(None);
            }
            let header = parse_header(&block, offset)?;
            match header.flag {
                b'x' | b'g' | b'L' | b'K' => {
                    let size = header.size;
                    if size > MAX_EXTENDED_HEADER_BYTES {
                        return Err(TarError::Header {
                            offset,
                            why: format!(
                                "an extended header of {size} bytes, over the {MAX_EXTENDED_HEADER_BYTES}-byte limit"
                            ),
                        });
                    }
                    self.current = format!("extended header at byte {offset}");
                    self.remaining = size;
                    self.padding = pad(size);
                    let mut data = vec![0u8; size as usize];
                    let mut filled = 0;
                    while filled < data.len() {
                        filled += self.read_data(&mut data[filled..])?;
                    }
                    self.skip_rest()?;
                    match header.flag {
                        b'x' => apply_pax(&data, offset, &mut pending)?,
                        b'g' => {
                            // Global records: checked for syntax, applied to nothing.
                            apply_pax(&data, offset, &mut Pending::default())?
                        }
                        b'L' => pending.path = Some(gnu_name(&data, offset)?),
                        _ => pending.link = Some(gnu_name(&data, offset)?),
                    }
                }
                flag => {
                    let mut size = header.size;
                    if let Some(pax_size) = pending.size {
                        if header.size != 0 && header.size != pax_size {
                            return Err(TarError::Header {
                                offset,
                                why: format!(
                                    "pax size {pax_size} but ustar size {} for {}",
                                    header.size,
                                    quote_name(&pending.path.clone().unwrap_or(header.name))
                                ),
                            });
                        }
                        size = pax_size;
                    }
                    let name = pending.path.take().unwrap_or(header.name);
                    let link = pending.link.take().or(header.link);
                    let kind = EntryType::of(flag);
                    // Links, devices and FIFOs carry no data whatever their size field says
                    // (POSIX: hard links may; the size is honoured to stay in step).
                    self.remaining = size;
                    self.padding = pad(size);
                    self.current = name.clone();
                    return Ok(Some(TarEntry {
                        name,
                        kind,
                        size,
                        offset,
                        link,
                    }));
                }
            }
        }
    }

    fn skip_rest(&mut self) -> Result<(), TarError> {
        let mut sink = [0u8; 64 * 1024];
        while self.remaining > 0 {
            let n = (sink.len() as u64).min(self.remaining) as usize;
            self.read_data(&mut sink[..n])?;
        }
        while self.padding > 0 {
            let n = (sink.len() as u64).min(self.padding) as usize;
            let got = self.read_some(&mut sink[..n])?;
            if got == 0 {
                return Err(TarError::Truncated {
                    offset: self.offset,
                    what: format!("the padding after {}", quote_name(&self.current)),
                });
            }
            self.padding -= got as u64;
        }
        Ok(())
    }

    fn check_trailing(&mut self) -> Result<(), TarError> {
        let mut buf = [0u8; 64 * 1024];
        let mut first = None;
        let mut count = 0u64;
        loop {
            let start = self.offset;
            let n = self.read_some(&mut buf)?;
            if n == 0 {
                break;
            }
            for (i, &b) in buf[..n].iter().enumerate() {
                if b != 0 {
                    count += 1;
                    first.get_or_insert(start + i as u64);
                }
            }
        }
        match first {
            Some(offset) => Err(TarError::TrailingGarbage { offset, count }),
            None => Ok(()),
        }
    }

    /// Reads a whole block; false at a clean end of stream, an error when it ends inside one.
    fn read_block(&mut self, block: &mut [u8; BLOCK]) -> Result<bool, TarError> {
        let mut filled = 0;
        while filled < BLOCK {
            let n = self.read_some(&mut block[filled..])?;
            if n == 0 {
                if filled == 0 {
                    return Ok(false);
                }
                return Err(TarError::Truncated {
                    offset: self.offset,
                    what: format!("a header block ({filled} of {BLOCK} bytes)"),
                });
            }
            filled += n;
        }
        Ok(true)
    }

    fn read_some(&mut self, buf: &mut [u8]) -> Result<usize, TarError> {
        loop {
            match self.inner.read(buf) {
                Ok(n) => {
                    self.offset += n as u64;
                    return Ok(n);
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(source) => {
                    return Err(TarError::Io {
                        offset: self.offset,
                        source,
                    })
                }
            }
        }
    }
}

fn pad(size: u64) -> u64 {
    (BLOCK as u64 - size % BLOCK as u64) % BLOCK as u64
}

/// A name as shown in messages.
pub fn quote_name(name: &str) -> String {
    format!("{name:?}")
}

struct Header {
    name: String,
    link: Option<String>,
    size: u64,
    flag: u8,
}

fn parse_header(block: &[u8; BLOCK], offset: u64) -> Result<Header, TarError> {
    let bad = |why: String| TarError::Header { offset, why };
    let stored_field = &block[148..156];
    let computed: u64 = block
        .iter()
        .enumerate()
        .map(|(i, &b)| {
            if (148..156).contains(&i) {
                32
            } else {
                u64::from(b)
            }
        })
        .sum();
    let signed: i64 = block
        .iter()
        .enumerate()
        .map(|(i, &b)| {
            if (148..156).contains(&i) {
                32
            } else {
                i64::from(b as i8)
            }
        })
        .sum();
    let stored = parse_octal(stored_field);
    match stored {
        Some(s) if s == computed || i64::try_from(s).is_ok_and(|s| s == signed) => {}
        _ => {
            return Err(TarError::Checksum {
                offset,
                stored: String::from_utf8_lossy(stored_field)
                    .trim_matches(char::from(0))
                    .trim()
                    .to_string(),
                computed,
            })
        }
    }
    let magic = &block[257..263];
    let ustar = magic == b"ustar\0";
    let gnu = magic == b"ustar ";
    if !ustar && !gnu {
        return Err(bad(format!(
            "magic {:?}, not ustar",
            String::from_utf8_lossy(magic)
        )));
    }
    let size = parse_number(&block[124..136]).ok_or_else(|| {
        bad(format!(
            "size field {:?} is not a number",
            field_text(&block[124..136])
        ))
    })?;
    for (field, range) in [
        ("mode", 100..108),
        ("uid", 108..116),
        ("gid", 116..124),
        ("mtime", 136..148),
    ] {
        if parse_number(&block[range.clone()]).is_none() {
            return Err(bad(format!(
                "{field} field {:?} is not a number",
                field_text(&block[range])
            )));
        }
    }
    let flag = block[156];
    let name = c_string(&block[0..100], offset, "name")?;
    let prefix = if ustar {
        c_string(&block[345..500], offset, "prefix")?
    } else {
        String::new()
    };
    let name = if prefix.is_empty() {
        name
    } else {
        format!("{prefix}/{name}")
    };
    let link = c_string(&block[157..257], offset, "linkname")?;
    Ok(Header {
        name,
        link: (!link.is_empty()).then_some(link),
        size,
        flag,
    })
}

fn field_text(field: &[u8]) -> String {
    String::from_utf8_lossy(field).into_owned()
}

fn c_string(field: &[u8], offset: u64, what: &str) -> Result<String, TarError> {
    let end = field.iter().position(|&b| b == 0).unwrap_or(field.len());
    String::from_utf8(field[..end].to_vec()).map_err(|_| TarError::Header {
        offset,
        why: format!("{what} field is not UTF-8"),
    })
}

/// An octal field: optional leading spaces, octal digits, then NULs or spaces to the end.
fn parse_octal(field: &[u8]) -> Option<u64> {
    let mut i = 0;
    while i < field.len() && field[i] == b' ' {
        i += 1;
    }
    let mut value: u64 = 0;
    let mut digits = 0;
    while i < field.len() && (b'0'..=b'7').contains(&field[i]) {
        value = value
            .checked_mul(8)?
            .checked_add(u64::from(field[i] - b'0'))?;
        digits += 1;
        i += 1;
    }
    if field[i..].iter().any(|&b| b != 0 && b != b' ') {
        return None;
    }
    // An all-blank field is zero (some writers leave unused fields blank).
    let _ = digits;
    Some(value)
}

/// An octal field, or GNU base-256 (first byte 0x80, big-endian after it).
fn parse_number(field: &[u8]) -> Option<u64> {
    if field.first() == Some(&0x80) {
        let mut value: u64 = 0;
        for &b in &field[1..] {
            value = value.checked_mul(256)?.checked_add(u64::from(b))?;
        }
        return Some(value);
    }
    parse_octal(field)
}

fn gnu_name(data: &[u8], offset: u64) -> Result<String, TarError> {
    let end = data.iter().position(|&b| b == 0).unwrap_or(data.len());
    String::from_utf8(data[..end].to_vec()).map_err(|_| TarError::Header {
        offset,
        why: "GNU long name is not UTF-8".into(),
    })
}

/// Applies the records `<length> <key>=<value>\n` of a pax extended header.
fn apply_pax(data: &[u8], offset: u64, pending: &mut Pending) -> Result<(), TarError> {
    let bad = |why: String| TarError::Header { offset, why };
    let mut rest = data;
    while !rest.is_empty() {
        let space = rest
            .iter()
            .position(|&b| b == b' ')
            .ok_or_else(|| bad("pax record without a length".into()))?;
        let length: usize = std::str::from_utf8(&rest[..space])
            .ok()
            .filter(|t| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()))
            .and_then(|t| t.parse().ok())
            .ok_or_else(|| bad("pax record length is not a decimal number".into()))?;
        if length <= space + 1 || length > rest.len() || rest[length - 1] != b'\n' {
            return Err(bad(format!(
                "pax record length {length} does not end at a newline"
            )));
        }
        let record = &rest[space + 1..length - 1];
        let eq = record
            .iter()
            .position(|&b| b == b'=')
            .ok_or_else(|| bad("pax record without '='".into()))?;
        let key = std::str::from_utf8(&record[..eq])
            .map_err(|_| bad("pax record key is not UTF-8".into()))?;
        let value = &record[eq + 1..];
        let text = || {
            String::from_utf8(value.to_vec())
                .map_err(|_| bad(format!("pax record {key} is not UTF-8")))
        };
        match key {
            "path" => pending.path = Some(text()?),
            "linkpath" => pending.link = Some(text()?),
            "size" => {
                let t = text()?;
                let size = t
                    .parse::<u64>()
                    .ok()
                    .filter(|_| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()))
                    .ok_or_else(|| bad(format!("pax size {t:?} is not a decimal number")))?;
                pending.size = Some(size);
            }
            _ => {}
        }
        rest = &rest[length..];
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A ustar header with its checksum (also used by the archive reader's tests).
    pub(crate) fn header(name: &str, size: u64, flag: u8) -> [u8; BLOCK] {
        let mut b = [0u8; BLOCK];
        b[..name.len()].copy_from_slice(name.as_bytes());
        b[100..107].copy_from_slice(b"0000644");
        b[108..115].copy_from_slice(b"0000000");
        b[116..123].copy_from_slice(b"0000000");
        b[124..135].copy_from_slice(format!("{size:011o}").as_bytes());
        b[136..147].copy_from_slice(b"00000000000");
        b[156] = flag;
        b[257..263].copy_from_slice(b"ustar\0");
        b[263..265].copy_from_slice(b"00");
        let sum: u64 = b
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                if (148..156).contains(&i) {
                    32
                } else {
                    u64::from(x)
                }
            })
            .sum();
        b[148..155].copy_from_slice(format!("{sum:06o}\0").as_bytes());
        b[155] = b' ';
        b
    }

    fn archive(entries: &[([u8; BLOCK], &[u8])]) -> Vec<u8> {
        let mut out = Vec::new();
        for (h, data) in entries {
            out.extend_from_slice(h);
            out.extend_from_slice(data);
            out.resize(out.len() + pad(data.len() as u64) as usize, 0);
        }
        out.resize(out.len() + 2 * BLOCK, 0);
        out
    }

    #[test]
    fn reads_entries_and_data() {
        let bytes = archive(&[(header("a/b.txt", 5, b'0'), b"hello")]);
        let mut t = TarStream::new(&bytes[..]);
        let e = t.next_entry().unwrap().unwrap();
        assert_eq!(
            (e.name.as_str(), e.size, e.kind),
            ("a/b.txt", 5, EntryType::File)
        );
        let mut buf = [0u8; 16];
        assert_eq!(t.read_data(&mut buf).unwrap(), 5);
        assert!(t.next_entry().unwrap().is_none());
    }

    #[test]
    fn refuses_bad_checksum_truncation_and_garbage() {
        let mut h = header("a", 0, b'0');
        h[0] = b'b';
        let bytes = archive(&[(h, b"")]);
        assert!(matches!(
            TarStream::new(&bytes[..]).next_entry(),
            Err(TarError::Checksum { .. })
        ));
        let bytes = archive(&[(header("a", 600, b'0'), &[1u8; 600])]);
        let cut = &bytes[..BLOCK + 100];
        let mut t = TarStream::new(cut);
        t.next_entry().unwrap();
        assert!(matches!(t.next_entry(), Err(TarError::Truncated { .. })));
        let mut bytes = archive(&[(header("a", 1, b'0'), b"x")]);
        bytes.extend_from_slice(b"junk");
        let mut t = TarStream::new(&bytes[..]);
        t.next_entry().unwrap();
        assert!(matches!(
            t.next_entry(),
            Err(TarError::TrailingGarbage { .. })
        ));
    }

    #[test]
    fn pax_size_must_agree_with_ustar_size() {
        let records = b"12 size=100\n";
        let pax = header("PaxHeader", records.len() as u64, b'x');
        let bytes = archive(&[(pax, records), (header("a", 7, b'0'), &[0u8; 100])]);
        assert!(matches!(
            TarStream::new(&bytes[..]).next_entry(),
            Err(TarError::Header { .. })
        ));
    }
}
