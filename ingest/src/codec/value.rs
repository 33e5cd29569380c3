//! Decoded messages as a tree that borrows the payload: strings and arrays of primitives are
//! slices of it, arrays of fixed-layout structs (point arrays) stay packed until read.

use super::cursor::{Cursor, Wire};
use super::decode::{decode_packed_element, DecodeError};
use crate::msgdef::{Prim, Schema};
use std::borrow::Cow;

/// One decoded value. Struct fields are in definition order (names live in the schema).
#[derive(Clone, Debug, PartialEq)]
pub enum Value<'a> {
    Bool(bool),
    I8(i8),
    U8(u8),
    I16(i16),
    U16(u16),
    I32(i32),
    U32(u32),
    I64(i64),
    U64(u64),
    F32(f32),
    F64(f64),
    /// ROS1 `time`.
    Time {
        sec: u32,
        nsec: u32,
    },
    /// ROS1 `duration`.
    Duration {
        sec: i32,
        nsec: i32,
    },
    String(Cow<'a, str>),
    Struct(Vec<Value<'a>>),
    Array(Vec<Value<'a>>),
    /// An array of primitives, still in wire bytes.
    Prims(PrimSlice<'a>),
    /// An array of fixed-layout structs, still in wire bytes.
    Packed(PackedSlice<'a>),
}

/// A zero-copy array of primitives.
#[derive(Clone, Debug, PartialEq)]
pub struct PrimSlice<'a> {
    pub prim: Prim,
    pub count: usize,
    /// `count * prim.size()` bytes.
    pub bytes: Cow<'a, [u8]>,
    pub big_endian: bool,
}

/// A zero-copy array of structs whose elements all share one layout.
#[derive(Clone, Debug, PartialEq)]
pub struct PackedSlice<'a> {
    /// Index of the element type in the schema.
    pub ty: usize,
    pub count: usize,
    pub stride: usize,
    pub bytes: &'a [u8],
    /// CDR phase (offset mod 8) of the first element.
    pub phase: usize,
    pub wire: Wire,
}

macro_rules! prim_getter {
    ($name:ident, $t:ty, $variant:ident) => {
        /// Element `i` (None when out of range or another primitive).
        pub fn $name(&self, i: usize) -> Option<$t> {
            if self.prim != Prim::$variant || i >= self.count {
                return None;
            }
            const N: usize = std::mem::size_of::<$t>();
            let mut arr = [0u8; N];
            arr.copy_from_slice(&self.bytes[i * N..(i + 1) * N]);
            Some(if self.big_endian {
                <$t>::from_be_bytes(arr)
            } else {
                <$t>::from_le_bytes(arr)
            })
        }
    };
}

impl<'a> PrimSlice<'a> {
    /// Little-endian bytes of `values`, owned (for writers).
    pub fn from_f64s(values: &[f64]) -> PrimSlice<'static> {
        PrimSlice {
            prim: Prim::F64,
            count: values.len(),
            bytes: Cow::Owned(values.iter().flat_map(|v| v.to_le_bytes()).collect()),
            big_endian: false,
        }
    }

    /// Owned bytes as a uint8 array (for writers).
    pub fn from_u8_vec(values: Vec<u8>) -> PrimSlice<'static> {
        PrimSlice {
            prim: Prim::U8,
            count: values.len(),
            bytes: Cow::Owned(values),
            big_endian: false,
        }
    }

    /// Borrowed bytes as a uint8 array (for writers).
    pub fn from_u8s(values: &'a [u8]) -> PrimSlice<'a> {
        PrimSlice {
            prim: Prim::U8,
            count: values.len(),
            bytes: Cow::Borrowed(values),
            big_endian: false,
        }
    }

    prim_getter!(u16, u16, U16);
    prim_getter!(i32, i32, I32);
    prim_getter!(u32, u32, U32);
    prim_getter!(f32, f32, F32);
    prim_getter!(f64, f64, F64);

    /// Element `i` as a [`Value`].
    pub fn get(&self, i: usize) -> Option<Value<'static>> {
        if i >= self.count {
            return None;
        }
        let size = self.prim.size();
        let mut c = Cursor::new(
            &self.bytes[i * size..(i + 1) * size],
            0,
            0,
            Wire::Cdr {
                big_endian: self.big_endian,
                max_align: 1,
            },
        );
        read_prim(&mut c, self.prim).ok()
    }

    /// Every element widened to f64 (numeric primitives only).
    pub fn to_f64_vec(&self) -> Option<Vec<f64>> {
        (0..self.count)
            .map(|i| self.get(i).and_then(|v| v.as_f64()))
            .collect()
    }
}

impl<'a> PackedSlice<'a> {
    /// Decodes element `i`.
    pub fn get(&self, schema: &Schema, i: usize) -> Result<Value<'a>, DecodeError> {
        decode_packed_element(schema, self, i)
    }
}

/// Reads one primitive.
pub(crate) fn read_prim(c: &mut Cursor<'_>, p: Prim) -> Result<Value<'static>, DecodeError> {
    Ok(match p {
        Prim::Bool => Value::Bool(c.u8()? != 0),
        Prim::I8 => Value::I8(c.u8()? as i8),
        Prim::U8 => Value::U8(c.u8()?),
        Prim::I16 => Value::I16(c.i16()?),
        Prim::U16 => Value::U16(c.u16()?),
        Prim::I32 => Value::I32(c.i32()?),
        Prim::U32 => Value::U32(c.u32()?),
        Prim::I64 => Value::I64(c.i64()?),
        Prim::U64 => Value::U64(c.u64()?),
        Prim::F32 => Value::F32(c.f32()?),
        Prim::F64 => Value::F64(c.f64()?),
        Prim::Time => Value::Time {
            sec: c.u32()?,
            nsec: c.u32()?,
        },
        Prim::Duration => Value::Duration {
            sec: c.i32()?,
            nsec: c.i32()?,
        },
    })
}

impl<'a> Value<'a> {
    /// A numeric value widened to f64.
    pub fn as_f64(&self) -> Option<f64> {
        Some(match *self {
            Value::Bool(b) => f64::from(u8::from(b)),
            Value::I8(v) => v.into(),
            Value::U8(v) => v.into(),
            Value::I16(v) => v.into(),
            Value::U16(v) => v.into(),
            Value::I32(v) => v.into(),
            Value::U32(v) => v.into(),
            Value::I64(v) => v as f64,
            Value::U64(v) => v as f64,
            Value::F32(v) => v.into(),
            Value::F64(v) => v,
            _ => return None,
        })
    }

    /// An integer value widened to i128 (no floats).
    pub fn as_int(&self) -> Option<i128> {
        Some(match *self {
            Value::Bool(b) => i128::from(b),
            Value::I8(v) => v.into(),
            Value::U8(v) => v.into(),
            Value::I16(v) => v.into(),
            Value::U16(v) => v.into(),
            Value::I32(v) => v.into(),
            Value::U32(v) => v.into(),
            Value::I64(v) => v.into(),
            Value::U64(v) => v.into(),
            _ => return None,
        })
    }

    /// A string's text.
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::String(s) => Some(s),
            _ => None,
        }
    }

    /// The bytes of a uint8 (or int8) array.
    pub fn as_bytes(&self) -> Option<&[u8]> {
        match self {
            Value::Prims(p) if matches!(p.prim, Prim::U8 | Prim::I8 | Prim::Bool) => Some(&p.bytes),
            _ => None,
        }
    }

    /// The bytes of a uint8 (or int8) array when they borrow the payload (always the case for
    /// decoded messages), with the payload's lifetime.
    pub fn payload_bytes(&self) -> Option<&'a [u8]> {
        match self {
            Value::Prims(PrimSlice {
                prim: Prim::U8 | Prim::I8 | Prim::Bool,
                bytes: Cow::Borrowed(b),
                ..
            }) => Some(b),
            _ => None,
        }
    }

    /// The fields of a struct.
    pub fn as_struct(&self) -> Option<&[Value<'a>]> {
        match self {
            Value::Struct(f) => Some(f),
            _ => None,
        }
    }
}
