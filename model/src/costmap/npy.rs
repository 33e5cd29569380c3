//! NumPy `.npy` files of little-endian float32 arrays (written as format 1.0).

use crate::error::{ModelError, Result};
use std::path::Path;

/// Most elements [`read_f32`] takes (a costmap or a bird's-eye grid is far smaller).
pub const MAX_ELEMENTS: usize = 1 << 26;

/// The bytes of a C-order float32 array of `shape`.
pub fn npy_f32(shape: &[usize], values: &[f32]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape_text}, }}");
    // Magic (6) + version (2) + length (2) + header + newline: a multiple of 64.
    while !(10 + header.len() + 1).is_multiple_of(64) {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 4 * values.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// A C-order little-endian float32 array (format 1.0, 2.0 or 3.0): its shape and values.
pub fn read_f32(path: &Path) -> Result<(Vec<usize>, Vec<f32>)> {
    let bytes = std::fs::read(path).map_err(|e| ModelError::io(path, e))?;
    let bad = |what: String| ModelError::Format {
        path: path.to_path_buf(),
        what,
    };
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("a .npy file (magic \\x93NUMPY)".into()));
    }
    let (len, start): (usize, usize) = match bytes[6] {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(bad(format!(".npy format 1, 2 or 3, found {v}"))),
    };
    let header = bytes
        .get(start..start.saturating_add(len))
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(|| bad(format!("a header of {len} bytes at byte {start}")))?;
    if !header.contains("'descr': '<f4'") || !header.contains("'fortran_order': False") {
        return Err(bad(format!(
            "a C-order little-endian float32 array ('<f4'), found the header {}",
            header.trim()
        )));
    }
    let shape: Vec<usize> = header
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .ok_or_else(|| bad("a shape in the header".into()))?
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| bad(format!("a shape of whole numbers: {e}")))?;
    let n = shape
        .iter()
        .try_fold(1usize, |a, d| a.checked_mul(*d))
        .filter(|n| *n <= MAX_ELEMENTS)
        .ok_or_else(|| {
            bad(format!(
                "at most {MAX_ELEMENTS} elements, found the shape {shape:?}"
            ))
        })?;
    let data = &bytes[start + len..];
    if data.len() != 4 * n {
        return Err(bad(format!(
            "{} bytes of data for the shape {shape:?}, found {}",
            4 * n,
            data.len()
        )));
    }
    let values = data
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok((shape, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_is_written_reads_back_and_damage_is_named() {
        let dir = tempfile::tempdir().expect("tmp");
        let p = dir.path().join("a.npy");
        let values = [1.5f32, f32::NAN, -2.0, 0.0, 7.25, 1e-30];
        std::fs::write(&p, npy_f32(&[2, 3], &values)).expect("write");
        let (shape, got) = read_f32(&p).expect("read");
        assert_eq!(shape, vec![2, 3]);
        assert_eq!(
            got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            values.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        let mut bytes = npy_f32(&[2, 3], &values);
        bytes.pop();
        std::fs::write(&p, &bytes).expect("write");
        let e = read_f32(&p).expect_err("short").to_string();
        assert!(e.contains("a.npy") && e.contains("24 bytes of data"), "{e}");
        // The header with one piece of text replaced by another of the same length.
        let edited = |from: &str, to: &str| {
            let mut b = npy_f32(&[2, 3], &values);
            let at = b
                .windows(from.len())
                .position(|w| w == from.as_bytes())
                .expect("in the header");
            b.splice(at..at + from.len(), to.bytes());
            b
        };
        std::fs::write(&p, edited("<f4", "<f8")).expect("write");
        let e = read_f32(&p).expect_err("f8").to_string();
        assert!(e.contains("float32"), "{e}");
        std::fs::write(&p, b"not npy").expect("write");
        assert!(read_f32(&p)
            .expect_err("magic")
            .to_string()
            .contains("magic"));
        std::fs::write(&p, edited("(2, 3), }      ", "(99999, 99999)}")).expect("write");
        assert!(read_f32(&p)
            .expect_err("huge")
            .to_string()
            .contains("at most"));
    }

    #[test]
    fn the_header_is_aligned_and_names_the_shape() {
        let b = npy_f32(&[2, 3], &[0.0; 6]);
        let len = u16::from_le_bytes([b[8], b[9]]) as usize;
        assert_eq!((10 + len) % 64, 0);
        let h = std::str::from_utf8(&b[10..10 + len]).expect("ascii");
        assert!(h.contains("'shape': (2, 3)"), "{h}");
        assert!(h.ends_with('\n'));
        assert_eq!(b.len(), 10 + len + 24);
    }
}
