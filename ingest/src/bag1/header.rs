//! ROS1 bag records: `header_len, header (len-prefixed name=value fields), data_len, data`.

/// One parsed record, borrowing the bytes it was read from.
#[derive(Debug)]
pub struct Record<'a> {
    pub fields: Fields<'a>,
    pub data: &'a [u8],
    /// Offset just past the record.
    pub end: usize,
}

/// The header fields of a record.
#[derive(Debug, Default)]
pub struct Fields<'a> {
    items: Vec<(&'a [u8], &'a [u8])>,
}

impl<'a> Fields<'a> {
    /// Raw value of a field.
    pub fn get(&self, name: &str) -> Option<&'a [u8]> {
        self.items
            .iter()
            .find(|(k, _)| *k == name.as_bytes())
            .map(|(_, v)| *v)
    }

    /// The opcode (`op` field).
    pub fn op(&self) -> Option<u8> {
        self.get("op").and_then(|v| v.first().copied())
    }

    /// A little-endian u32 field.
    pub fn u32(&self, name: &str) -> Result<u32, String> {
        let v = self
            .get(name)
            .ok_or_else(|| format!("a `{name}` header field"))?;
        let arr: [u8; 4] = v
            .try_into()
            .map_err(|_| format!("4 bytes in field `{name}`, found {}", v.len()))?;
        Ok(u32::from_le_bytes(arr))
    }

    /// A little-endian u64 field.
    pub fn u64(&self, name: &str) -> Result<u64, String> {
        let v = self
            .get(name)
            .ok_or_else(|| format!("a `{name}` header field"))?;
        let arr: [u8; 8] = v
            .try_into()
            .map_err(|_| format!("8 bytes in field `{name}`, found {}", v.len()))?;
        Ok(u64::from_le_bytes(arr))
    }

    /// A ROS time field (u32 sec, u32 nsec) in nanoseconds.
    pub fn time(&self, name: &str) -> Result<u64, String> {
        let v = self
            .get(name)
            .ok_or_else(|| format!("a `{name}` header field"))?;
        time_ns(v).ok_or_else(|| format!("8 bytes in time field `{name}`, found {}", v.len()))
    }

    /// A text field.
    pub fn str(&self, name: &str) -> Result<String, String> {
        let v = self
            .get(name)
            .ok_or_else(|| format!("a `{name}` header field"))?;
        Ok(String::from_utf8_lossy(v).into_owned())
    }

    /// Every field as text (for connection headers).
    pub fn all_text(&self) -> impl Iterator<Item = (String, String)> + '_ {
        self.items.iter().map(|(k, v)| {
            (
                String::from_utf8_lossy(k).into_owned(),
                String::from_utf8_lossy(v).into_owned(),
            )
        })
    }
}

/// Decodes an 8-byte ROS time into nanoseconds.
pub fn time_ns(v: &[u8]) -> Option<u64> {
    let arr: [u8; 8] = v.try_into().ok()?;
    let sec = u32::from_le_bytes([arr[0], arr[1], arr[2], arr[3]]) as u64;
    let nsec = u32::from_le_bytes([arr[4], arr[5], arr[6], arr[7]]) as u64;
    Some(sec * 1_000_000_000 + nsec)
}

fn read_u32(buf: &[u8], at: usize) -> Option<u32> {
    let b = buf.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Parses the header fields of a header block.
pub fn parse_fields(block: &[u8]) -> Result<Fields<'_>, (usize, String)> {
    let mut items = Vec::new();
    let mut at = 0usize;
    while at < block.len() {
        let len = read_u32(block, at)
            .ok_or_else(|| (at, "a 4-byte header field length".to_string()))?
            as usize;
        let start = at + 4;
        let field = start
            .checked_add(len)
            .and_then(|end| block.get(start..end))
            .ok_or_else(|| {
                (
                    at,
                    format!(
                        "a header field of {len} bytes, {} left in the header",
                        block.len() - start
                    ),
                )
            })?;
        let eq = field
            .iter()
            .position(|&b| b == b'=')
            .ok_or_else(|| (at, "`name=value` in a header field".to_string()))?;
        items.push((&field[..eq], &field[eq + 1..]));
        at = start + len;
    }
    Ok(Fields { items })
}

/// Parses the record at `at` of `buf`. Errors carry the offset (relative to `buf`) and what
/// was expected.
pub fn parse_record(buf: &[u8], at: usize) -> Result<Record<'_>, (usize, String)> {
    let left = buf.len().saturating_sub(at);
    let header_len = read_u32(buf, at).ok_or_else(|| {
        (
            at,
            format!("a 4-byte record header length, {left} bytes left"),
        )
    })? as usize;
    let hstart = at + 4;
    let hend = hstart
        .checked_add(header_len)
        .filter(|&e| e <= buf.len())
        .ok_or_else(|| {
            (
                at,
                format!(
                    "a record header of {header_len} bytes, {} left",
                    buf.len() - hstart
                ),
            )
        })?;
    let fields = parse_fields(&buf[hstart..hend]).map_err(|(o, w)| (hstart + o, w))?;
    let data_len = read_u32(buf, hend).ok_or_else(|| {
        (
            hend,
            format!(
                "a 4-byte record data length, {} bytes left",
                buf.len() - hend
            ),
        )
    })? as usize;
    let dstart = hend + 4;
    let dend = dstart
        .checked_add(data_len)
        .filter(|&e| e <= buf.len())
        .ok_or_else(|| {
            (
                hend,
                format!(
                    "record data of {data_len} bytes, {} left",
                    buf.len() - dstart
                ),
            )
        })?;
    Ok(Record {
        fields,
        data: &buf[dstart..dend],
        end: dend,
    })
}

/// Writes a record with the given header fields and data.
pub fn write_record(out: &mut Vec<u8>, fields: &[(&str, &[u8])], data: &[u8]) {
    let header_len: usize = fields.iter().map(|(k, v)| 4 + k.len() + 1 + v.len()).sum();
    out.extend_from_slice(&(header_len as u32).to_le_bytes());
    for (k, v) in fields {
        out.extend_from_slice(&((k.len() + 1 + v.len()) as u32).to_le_bytes());
        out.extend_from_slice(k.as_bytes());
        out.push(b'=');
        out.extend_from_slice(v);
    }
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_roundtrip_and_bounds() {
        let mut buf = Vec::new();
        write_record(
            &mut buf,
            &[("op", &[2]), ("conn", &7u32.to_le_bytes())],
            b"payload",
        );
        let r = parse_record(&buf, 0).expect("parses");
        assert_eq!(r.fields.op(), Some(2));
        assert_eq!(r.fields.u32("conn"), Ok(7));
        assert_eq!(r.data, b"payload");
        assert_eq!(r.end, buf.len());
        // Truncated data: the error points at the data length field.
        let (at, what) = parse_record(&buf[..buf.len() - 3], 0).expect_err("truncated");
        assert_eq!(at, buf.len() - 7 - 4);
        assert!(what.contains("record data of 7 bytes"), "{what}");
        // Absurd header length.
        let mut bad = buf.clone();
        bad[..4].copy_from_slice(&u32::MAX.to_le_bytes());
        let (_, what) = parse_record(&bad, 0).expect_err("absurd");
        assert!(what.contains("record header of 4294967295 bytes"), "{what}");
    }
}
