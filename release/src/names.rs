//! Names BagIt tools mishandle, refused at build time with the offending path: `%` (bagit-python
//! does not percent-encode it), CR and LF (they break manifest lines), leading or trailing
//! spaces in a path component (bagit-python strips them), names that are not UTF-8, and paths
//! equal but for case (they collide on case-insensitive file systems).

use irispath_converters::Problem;
use std::collections::BTreeMap;

/// Why a payload path (relative to the bag, `/`-separated) would be mishandled, if it would.
pub fn unsafe_name(path: &str) -> Option<&'static str> {
    if path.contains('%') {
        return Some("contains `%` (BagIt tools disagree on percent-encoding it)");
    }
    if path.contains('\r') || path.contains('\n') {
        return Some("contains a CR or LF (breaks manifest lines)");
    }
    if path
        .split('/')
        .any(|c| c.starts_with(char::is_whitespace) || c.ends_with(char::is_whitespace))
    {
        return Some(
            "has a component with leading or trailing whitespace (bagit-python strips it)",
        );
    }
    if path
        .split('/')
        .any(|c| c.is_empty() || c == "." || c == "..")
    {
        return Some("has an empty, `.` or `..` component");
    }
    None
}

/// Every pair of paths equal but for case, each pair once (sorted).
pub fn case_twins<'a>(paths: impl IntoIterator<Item = &'a str>) -> Vec<(String, String)> {
    let mut by_folded: BTreeMap<String, Vec<&str>> = BTreeMap::new();
    for p in paths {
        by_folded.entry(p.to_lowercase()).or_default().push(p);
    }
    let mut out = Vec::new();
    for mut group in by_folded.into_values() {
        group.sort_unstable();
        group.dedup();
        for w in group.windows(2) {
            out.push((w[0].to_string(), w[1].to_string()));
        }
    }
    out
}

/// The problems of a set of payload paths: every unsafe name and every case twin, also among
/// the folders the paths imply.
pub fn check_paths<'a>(paths: impl IntoIterator<Item = &'a str> + Clone) -> Vec<Problem> {
    let mut problems = Vec::new();
    for p in paths.clone() {
        if let Some(why) = unsafe_name(p) {
            problems.push(Problem::new(
                p,
                format!("a name BagIt tools keep intact: it {why}"),
            ));
        }
    }
    let mut all: Vec<String> = Vec::new();
    for p in paths {
        let mut prefix = String::new();
        for (i, c) in p.split('/').enumerate() {
            if i > 0 {
                prefix.push('/');
            }
            prefix.push_str(c);
            all.push(prefix.clone());
        }
    }
    all.sort();
    all.dedup();
    for (a, b) in case_twins(all.iter().map(String::as_str)) {
        problems.push(Problem::new(
            a,
            format!("a name unique regardless of case: `{b}` differs only in case"),
        ));
    }
    problems.sort();
    problems
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refused_names_name_the_path_and_why() {
        assert!(unsafe_name("data/a%20b.png").is_some());
        assert!(unsafe_name("data/a\nb").is_some());
        assert!(unsafe_name("data/a\rb").is_some());
        assert!(unsafe_name("data/ lead.txt").is_some());
        assert!(unsafe_name("data/trail /x.txt").is_some());
        assert!(unsafe_name("data/../x").is_some());
        assert!(unsafe_name("data/runs/run_id=a-1/part-0.parquet").is_none());
        let p = check_paths(["data/a%b", "data/ok.txt"]);
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].key, "data/a%b");
    }

    #[test]
    fn case_twins_are_found_in_files_and_folders() {
        let p = check_paths(["data/runs/Day/run.json", "data/runs/day/run.json", "data/x"]);
        let keys: Vec<&str> = p.iter().map(|p| p.key.as_str()).collect();
        assert_eq!(keys, ["data/runs/Day", "data/runs/Day/run.json"], "{p:?}");
        assert!(p[0].message.contains("data/runs/day"));
    }
}
