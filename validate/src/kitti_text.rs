//! KITTI `key: v v v` files (calib_*.txt, calib.txt), read as pykitti's `read_calib_file` does.

use std::collections::BTreeMap;

use crate::problem::{line, rec, Findings};
use crate::text::{parse_numbers, quote, report_line_issues, split_lines};

/// One `key: value` line.
#[derive(Clone, Copy, Debug)]
pub(crate) struct KeyLine<'a> {
    /// 1-based line number.
    pub line: usize,
    /// Everything after the first ':'.
    pub value: &'a str,
}

/// A parsed key file; problems use `check` and `path`.
#[derive(Debug)]
pub(crate) struct KeyFile<'a> {
    check: &'static str,
    path: String,
    keys: BTreeMap<&'a str, KeyLine<'a>>,
}

/// Parses `text`, reporting blank lines, lines without ':' and repeated keys
/// (pykitti 0.3.1 raises on the first two; the third makes the last one silently win).
pub(crate) fn parse_key_file<'a>(
    text: &'a str,
    check: &'static str,
    path: &str,
    findings: &mut Findings,
) -> KeyFile<'a> {
    let lines = split_lines(text);
    report_line_issues(findings, check, path, &lines.issues, false);
    let mut keys = BTreeMap::new();
    for l in &lines.lines {
        findings.records_checked += 1;
        let Some((key, value)) = l.text.split_once(':') else {
            findings.add(
                check,
                path,
                line(l.number),
                "a `key: values` line",
                quote(l.text),
            );
            continue;
        };
        if let Some(first) = keys.get(key).map(|k: &KeyLine<'_>| k.line) {
            findings.add(
                check,
                path,
                rec(key),
                "each key once",
                format!("lines {first} and {}", l.number),
            );
            continue;
        }
        keys.insert(
            key,
            KeyLine {
                line: l.number,
                value,
            },
        );
    }
    KeyFile {
        check,
        path: path.to_string(),
        keys,
    }
}

impl KeyFile<'_> {
    /// The line of `key`, reporting it when missing.
    pub fn require(&self, key: &str, what: &str, findings: &mut Findings) -> Option<KeyLine<'_>> {
        let found = self.keys.get(key).copied();
        if found.is_none() {
            findings.add(
                self.check,
                &self.path,
                rec(key),
                format!("a `{key}:` line ({what})"),
                "missing",
            );
        }
        found
    }

    /// The `count` finite numbers of `key`, reporting what is wrong with them.
    pub fn numbers(&self, key: &str, count: usize, findings: &mut Findings) -> Option<Vec<f64>> {
        let value = self
            .require(key, &format!("{count} numbers"), findings)?
            .value;
        match parse_numbers(value) {
            Ok(values) if values.len() == count => Some(values),
            Ok(values) => {
                findings.add(
                    self.check,
                    &self.path,
                    rec(key),
                    format!("{count} numbers"),
                    format!("{}", values.len()),
                );
                None
            }
            Err(why) => {
                findings.add(
                    self.check,
                    &self.path,
                    rec(key),
                    format!("{count} finite numbers"),
                    why,
                );
                None
            }
        }
    }

    /// Reports a problem about `key`'s values.
    pub fn complain(
        &self,
        key: &str,
        expected: impl Into<String>,
        found: impl Into<String>,
        findings: &mut Findings,
    ) {
        findings.add(self.check, &self.path, rec(key), expected, found);
    }
}
