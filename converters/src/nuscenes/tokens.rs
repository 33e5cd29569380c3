//! Tokens derived from content: the MD5 of the record's identity (table, run, channel, stamp),
//! so reruns and runs converted on different machines give the same tokens and can be merged.

use md5::{Digest, Md5};

/// A 32-hex token of `parts`, joined by `|` after an `irispath` prefix.
pub fn token(parts: &[&str]) -> String {
    let mut h = Md5::new();
    h.update(b"irispath");
    for p in parts {
        h.update(b"|");
        h.update(p.as_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stable_and_distinct() {
        let a = token(&["sample_data", "run", "CAM_FRONT", "1"]);
        assert_eq!(a.len(), 32);
        assert!(a
            .bytes()
            .all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase()));
        assert_eq!(a, token(&["sample_data", "run", "CAM_FRONT", "1"]));
        assert_ne!(a, token(&["sample_data", "run", "CAM_FRONT", "2"]));
        // Field boundaries matter: ("ab", "c") differs from ("a", "bc").
        assert_ne!(token(&["ab", "c"]), token(&["a", "bc"]));
    }
}
