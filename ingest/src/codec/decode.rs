//! Decoding a payload against a compiled schema.

use super::cursor::{Cursor, Wire};
use super::value::{read_prim, PackedSlice, PrimSlice, Value};
use super::Encoding;
use crate::msgdef::{Arity, CompiledField, Elem, Schema};
use std::borrow::Cow;

/// A payload that does not match its definition: where (byte offset in the payload, field
/// path) and what was expected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}at payload byte {offset}: expected {what}", field_prefix(.path))]
pub struct DecodeError {
    pub offset: usize,
    /// Field path, outermost first (`points[3].x`).
    pub path: Vec<String>,
    pub what: String,
}

fn field_prefix(path: &[String]) -> String {
    if path.is_empty() {
        return String::new();
    }
    let mut s = String::new();
    for p in path {
        if !p.starts_with('[') && !s.is_empty() {
            s.push('.');
        }
        s.push_str(p);
    }
    format!("field {s}: ")
}

impl DecodeError {
    pub(crate) fn at(offset: usize, what: impl Into<String>) -> DecodeError {
        DecodeError {
            offset,
            path: Vec::new(),
            what: what.into(),
        }
    }

    fn within(mut self, segment: impl Into<String>) -> DecodeError {
        self.path.insert(0, segment.into());
        self
    }
}

/// Arrays of zero-size elements are capped (all of them in one message together) so a corrupt
/// length or a definition nesting fixed arrays of empty types cannot spin for ever. 2^16: a
/// 2^20 cap let one message decode a million empty values (1.3 s in the fuzz build, a libFuzzer
/// timeout under load: `ingest/tests/damaged.rs`, `fuzz/corpus/ros1_decode/crash-empty-type-arrays-slow`).
const MAX_EMPTY_ELEMENTS: usize = 1 << 16;

/// Decodes a whole payload. CDR payloads start with their encapsulation header.
pub fn decode<'a>(
    schema: &Schema,
    data: &'a [u8],
    encoding: Encoding,
) -> Result<Value<'a>, DecodeError> {
    let mut cursor = match encoding {
        Encoding::Ros1 => Cursor::new(data, 0, 0, Wire::Ros1),
        Encoding::Cdr => {
            let header = data.get(..4).ok_or_else(|| {
                DecodeError::at(
                    0,
                    format!("a 4-byte CDR encapsulation header, {} bytes", data.len()),
                )
            })?;
            let (big_endian, max_align) = match header[1] {
                0x00 => (true, 8),  // CDR_BE
                0x01 => (false, 8), // CDR_LE
                0x06 => (true, 4),  // PLAIN_CDR2_BE
                0x07 => (false, 4), // PLAIN_CDR2_LE
                other => {
                    return Err(DecodeError::at(
                        1,
                        format!(
                        "a plain CDR encapsulation (0x00, 0x01, 0x06, 0x07), found {other:#04x}"
                    ),
                    ))
                }
            };
            if header[0] != 0 {
                return Err(DecodeError::at(
                    0,
                    format!(
                        "a CDR encapsulation header starting with 0x00, found {:#04x}",
                        header[0]
                    ),
                ));
            }
            Cursor::new(
                data,
                4,
                4,
                Wire::Cdr {
                    big_endian,
                    max_align,
                },
            )
        }
    };
    let value = decode_struct(schema, 0, &mut cursor)?;
    let left = cursor.remaining();
    let allowed = match encoding {
        Encoding::Ros1 => 0,
        // Serialisers may pad the payload to a multiple of 4.
        Encoding::Cdr => 3,
    };
    if left > allowed {
        return Err(DecodeError::at(
            cursor.pos(),
            format!("the end of the message ({left} bytes left over: the definition does not match the payload)"),
        ));
    }
    Ok(value)
}

/// Decodes element `i` of a packed array.
pub fn decode_packed_element<'a>(
    schema: &Schema,
    packed: &PackedSlice<'a>,
    i: usize,
) -> Result<Value<'a>, DecodeError> {
    if i >= packed.count {
        return Err(DecodeError::at(
            0,
            format!("an element index below {}, found {i}", packed.count),
        ));
    }
    // Byte p of the slice sits at CDR phase (phase + p) mod 8.
    let mut c = Cursor::new(packed.bytes, i * packed.stride, packed.phase, packed.wire);
    decode_struct(schema, packed.ty, &mut c)
}

fn decode_struct<'a>(
    schema: &Schema,
    ty: usize,
    c: &mut Cursor<'a>,
) -> Result<Value<'a>, DecodeError> {
    let t = &schema.types[ty];
    let mut fields = Vec::with_capacity(t.fields.len());
    for f in &t.fields {
        let v = decode_field(schema, f, c).map_err(|e| e.within(f.name.clone()))?;
        fields.push(v);
    }
    Ok(Value::Struct(fields))
}

fn decode_field<'a>(
    schema: &Schema,
    f: &CompiledField,
    c: &mut Cursor<'a>,
) -> Result<Value<'a>, DecodeError> {
    let count = match f.arity {
        Arity::Single => return decode_one(schema, f.elem, c),
        Arity::Fixed(n) => n as usize,
        Arity::Dynamic | Arity::Bounded(_) => c.len_prefix()?,
    };
    decode_array(schema, f.elem, count, c)
}

fn decode_one<'a>(
    schema: &Schema,
    elem: Elem,
    c: &mut Cursor<'a>,
) -> Result<Value<'a>, DecodeError> {
    match elem {
        Elem::Prim(p) => read_prim(c, p),
        Elem::String(_) => {
            let bytes = c.string()?;
            Ok(Value::String(String::from_utf8_lossy(bytes)))
        }
        Elem::WString(_) => decode_wstring(c),
        Elem::Struct(i) => decode_struct(schema, i, c),
    }
}

fn decode_wstring<'a>(c: &mut Cursor<'a>) -> Result<Value<'a>, DecodeError> {
    let at = c.pos();
    let n = c.len_prefix()?;
    let bytes_needed = n
        .checked_mul(2)
        .filter(|&b| b <= c.remaining())
        .ok_or_else(|| {
            DecodeError::at(
                at,
                format!(
                    "a wide string of {n} code units, {} bytes left",
                    c.remaining()
                ),
            )
        })?;
    let big = c.big_endian();
    let raw = c.take(bytes_needed)?;
    let units: Vec<u16> = raw
        .chunks_exact(2)
        .map(|b| {
            if big {
                u16::from_be_bytes([b[0], b[1]])
            } else {
                u16::from_le_bytes([b[0], b[1]])
            }
        })
        .collect();
    let units = match units.split_last() {
        Some((0, rest)) => rest,
        _ => &units[..],
    };
    Ok(Value::String(Cow::Owned(String::from_utf16_lossy(units))))
}

fn decode_array<'a>(
    schema: &Schema,
    elem: Elem,
    count: usize,
    c: &mut Cursor<'a>,
) -> Result<Value<'a>, DecodeError> {
    let at = c.pos();
    let min = match elem {
        Elem::Prim(p) => p.size(),
        Elem::String(_) | Elem::WString(_) => 4,
        Elem::Struct(i) => schema.types[i].min_size,
    };
    if min == 0 {
        let spent = c.spend_empty(count);
        if spent > MAX_EMPTY_ELEMENTS {
            return Err(DecodeError::at(
                at,
                format!(
                    "at most {MAX_EMPTY_ELEMENTS} elements of empty types in one message, found an array of {count} after {}",
                    spent - count.min(spent)
                ),
            ));
        }
    }
    let too_long = if min == 0 {
        false
    } else {
        count
            .checked_mul(min)
            .is_none_or(|need| need > c.remaining())
    };
    if too_long {
        return Err(DecodeError::at(
            at,
            format!(
                "an array of at most {} elements here, found a length of {count}",
                c.remaining() / min.max(1)
            ),
        ));
    }
    match elem {
        Elem::Prim(p) => {
            if count > 0 {
                c.align(p.align())?;
            }
            let bytes = c.take(count * p.size())?;
            Ok(Value::Prims(PrimSlice {
                prim: p,
                count,
                bytes: Cow::Borrowed(bytes),
                big_endian: c.big_endian(),
            }))
        }
        Elem::Struct(i) => {
            let t = &schema.types[i];
            let packed_stride = match c.wire() {
                Wire::Ros1 => t.ros1_fixed_size,
                Wire::Cdr { max_align: 8, .. } if count > 0 => {
                    c.align(t.cdr_first_align)?;
                    t.cdr_strides[c.phase()].map(|s| s as usize)
                }
                Wire::Cdr { .. } => None,
            };
            if let Some(stride) = packed_stride.filter(|&s| s > 0) {
                let phase = c.phase();
                let start = c.pos();
                // The last element ends at its size, which may be less than the stride.
                let bytes_len = stride
                    .checked_mul(count)
                    .ok_or_else(|| DecodeError::at(at, "an array length that fits in memory"))?;
                let avail = c.remaining();
                let take = bytes_len.min(avail);
                let bytes = &c.buf()[start..start + take];
                let packed = PackedSlice {
                    ty: i,
                    count,
                    stride,
                    bytes,
                    phase,
                    wire: c.wire(),
                };
                if count > 0 {
                    // Walk the last element to find the true end and validate the length.
                    let last_start = stride * (count - 1);
                    if last_start >= avail {
                        return Err(DecodeError::at(
                            at,
                            format!("{count} elements of {stride} bytes, {avail} bytes left"),
                        ));
                    }
                    let mut last = Cursor::new(&c.buf()[start..], last_start, phase, c.wire());
                    decode_struct(schema, i, &mut last)
                        .map_err(|e| e.within(format!("[{}]", count - 1)))?;
                    c.take(last.pos())?;
                }
                return Ok(Value::Packed(packed));
            }
            let mut items = Vec::with_capacity(count);
            for k in 0..count {
                items.push(decode_struct(schema, i, c).map_err(|e| e.within(format!("[{k}]")))?);
            }
            Ok(Value::Array(items))
        }
        Elem::String(_) | Elem::WString(_) => {
            let mut items = Vec::with_capacity(count);
            for k in 0..count {
                items.push(decode_one(schema, elem, c).map_err(|e| e.within(format!("[{k}]")))?);
            }
            Ok(Value::Array(items))
        }
    }
}
