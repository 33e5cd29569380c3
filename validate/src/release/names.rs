//! Entry names a release never holds: escaping or absolute names, duplicates, names equal but
//! for case (they collide on case-insensitive file systems).

use std::collections::{HashMap, HashSet};

use super::report::{check, Problems};

/// Why `name` (an archive entry's name, '/'-separated) cannot be a path inside the bag.
pub fn unsafe_name(name: &str) -> Option<&'static str> {
    if name.is_empty() {
        Some("an empty name")
    } else if name.starts_with('/') {
        Some("an absolute name")
    } else if name.split('/').any(|c| c == "..") {
        Some("a '..' component (it escapes the folder it is unpacked into)")
    } else if name.contains('\\') {
        Some("a '\\' in the name (a separator on Windows)")
    } else if name.bytes().any(|b| b < 0x20 || b == 0x7f) {
        Some("a control character in the name")
    } else {
        None
    }
}

/// Remembers the names seen, reporting duplicates and case twins.
#[derive(Debug, Default)]
pub struct NameChecks {
    seen: HashSet<String>,
    folded: HashMap<String, String>,
}

impl NameChecks {
    /// Notes `path`; false when it was seen before (a duplicate).
    pub fn note(&mut self, path: &str, p: &mut Problems) -> bool {
        if !self.seen.insert(path.to_string()) {
            p.add(
                check::ENTRIES,
                path,
                "a duplicate entry (unpacking would overwrite the first with the second)",
            );
            return false;
        }
        let folded = path.to_lowercase();
        match self.folded.get(&folded) {
            Some(first) => p.add(
                check::ENTRIES,
                path,
                format!("equal but for case to {first:?} (they collide on case-insensitive file systems)"),
            ),
            None => {
                self.folded.insert(folded, path.to_string());
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicates_and_case_twins_are_reported() {
        let mut p = Problems::new("t");
        let mut names = NameChecks::default();
        assert!(names.note("bag/data/A.txt", &mut p));
        assert!(names.note("bag/data/a.txt", &mut p));
        assert!(!names.note("bag/data/A.txt", &mut p));
        let problems = p.into_vec();
        assert_eq!(problems.len(), 2);
        assert!(problems[0].message.contains("case"));
        assert!(problems[1].message.contains("duplicate"));
        assert!(unsafe_name("bag/../x").is_some());
        assert!(unsafe_name("/etc/passwd").is_some());
        assert!(unsafe_name("bag/data/x").is_none());
    }
}
