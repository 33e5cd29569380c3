//! A bounds-checked reader over one payload, aware of CDR alignment.

use super::decode::DecodeError;

/// The wire rules of the payload being read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wire {
    /// ROS1: little-endian, no padding.
    Ros1,
    /// CDR: primitives aligned to their size up to `max_align` (8 for XCDR1, 4 for XCDR2).
    Cdr { big_endian: bool, max_align: u8 },
}

/// Reads primitives from a byte slice; every read checks the bounds first.
#[derive(Clone, Debug)]
pub struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
    /// Added to `pos` before aligning: CDR alignment counts from after the encapsulation
    /// header (shift = 8 - 4 keeps `pos + shift` a multiple of 8 at the origin).
    shift: usize,
    wire: Wire,
    /// Array elements read so far that take no bytes (see [`Cursor::spend_empty`]).
    empty_spent: usize,
}

macro_rules! read_num {
    ($name:ident, $t:ty) => {
        /// Reads one value (aligned in CDR).
        #[inline]
        pub fn $name(&mut self) -> Result<$t, DecodeError> {
            const N: usize = std::mem::size_of::<$t>();
            self.align(N)?;
            let bytes = self.take(N)?;
            let mut arr = [0u8; N];
            arr.copy_from_slice(bytes);
            Ok(if self.big_endian() {
                <$t>::from_be_bytes(arr)
            } else {
                <$t>::from_le_bytes(arr)
            })
        }
    };
}

impl<'a> Cursor<'a> {
    /// A cursor at `pos` of `buf`; `shift` makes CDR alignment relative to the origin.
    pub fn new(buf: &'a [u8], pos: usize, shift: usize, wire: Wire) -> Cursor<'a> {
        Cursor {
            buf,
            pos,
            shift,
            wire,
            empty_spent: 0,
        }
    }

    /// The wire rules.
    pub fn wire(&self) -> Wire {
        self.wire
    }

    /// Whether multi-byte values are big-endian.
    #[inline]
    pub fn big_endian(&self) -> bool {
        matches!(
            self.wire,
            Wire::Cdr {
                big_endian: true,
                ..
            }
        )
    }

    /// Offset in the payload.
    pub fn pos(&self) -> usize {
        self.pos
    }

    /// Bytes left.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// The offset modulo 8 as CDR alignment sees it.
    pub fn phase(&self) -> usize {
        (self.pos + self.shift) % 8
    }

    /// The shift that gives `pos` this cursor's phase, for sub-cursors over a sub-slice.
    pub fn shift(&self) -> usize {
        self.shift
    }

    /// The whole payload.
    pub fn buf(&self) -> &'a [u8] {
        self.buf
    }

    /// Skips CDR padding so that the next read of `size` bytes is aligned.
    #[inline]
    pub fn align(&mut self, size: usize) -> Result<(), DecodeError> {
        if let Wire::Cdr { max_align, .. } = self.wire {
            let a = size.min(max_align as usize);
            if a > 1 {
                let rem = (self.pos + self.shift) % a;
                if rem != 0 {
                    self.take(a - rem)?;
                }
            }
        }
        Ok(())
    }

    /// Counts `n` more array elements that take no bytes (arrays of empty types) and returns
    /// the total so far: the caller bounds it, so nested arrays of them cannot multiply into a
    /// decode without end.
    pub fn spend_empty(&mut self, n: usize) -> usize {
        self.empty_spent = self.empty_spent.saturating_add(n);
        self.empty_spent
    }

    /// Takes `n` raw bytes.
    #[inline]
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        let end = self
            .pos
            .checked_add(n)
            .filter(|&e| e <= self.buf.len())
            .ok_or_else(|| {
                DecodeError::at(
                    self.pos,
                    format!("{n} more bytes, {} left", self.remaining()),
                )
            })?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    read_num!(u16, u16);
    read_num!(i16, i16);
    read_num!(u32, u32);
    read_num!(i32, i32);
    read_num!(u64, u64);
    read_num!(i64, i64);
    read_num!(f32, f32);
    read_num!(f64, f64);

    /// One byte.
    #[inline]
    pub fn u8(&mut self) -> Result<u8, DecodeError> {
        Ok(self.take(1)?[0])
    }

    /// A sequence or string length prefix.
    #[inline]
    pub fn len_prefix(&mut self) -> Result<usize, DecodeError> {
        Ok(self.u32()? as usize)
    }

    /// A string's bytes without terminator (CDR counts and carries a NUL; ROS1 does not).
    pub fn string(&mut self) -> Result<&'a [u8], DecodeError> {
        let at = self.pos;
        let n = self.len_prefix()?;
        if n > self.remaining() {
            return Err(DecodeError::at(
                at,
                format!("a string of {n} bytes, {} left", self.remaining()),
            ));
        }
        let bytes = self.take(n)?;
        Ok(match self.wire {
            Wire::Ros1 => bytes,
            Wire::Cdr { .. } => match bytes.split_last() {
                Some((0, rest)) => rest,
                _ => bytes,
            },
        })
    }
}
