//! Lines of the small text files the layouts use, and how to show a value in a problem.

use crate::problem::{line, Findings};
use crate::tree::Tree;

/// Longest excerpt of a value shown in a problem.
const MAX_SHOWN_CHARS: usize = 80;

/// One non-blank line of a text file.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Line<'a> {
    /// 1-based line number.
    pub number: usize,
    /// The line without its ending.
    pub text: &'a str,
}

/// Something wrong with the line structure itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum LineIssue {
    /// A line holding nothing but whitespace.
    Blank(usize),
    /// A line ending in "\r\n".
    CarriageReturn(usize),
    /// The last line has no "\n".
    NoFinalNewline(usize),
}

/// A text file cut into lines.
#[derive(Debug, Default)]
pub(crate) struct Lines<'a> {
    /// The non-blank lines, in order.
    pub lines: Vec<Line<'a>>,
    /// What is wrong with the line structure.
    pub issues: Vec<LineIssue>,
}

/// Reads the text file `rel` (at most `limit` bytes) for `check` and counts it as checked; when
/// it cannot be read (missing, too large, not UTF-8) records a problem expecting `expected`.
pub(crate) fn read_checked(
    tree: &Tree,
    rel: &str,
    limit: u64,
    check: &'static str,
    expected: &str,
    findings: &mut Findings,
) -> Option<String> {
    match tree.read_text(rel, limit) {
        Ok(text) => {
            findings.files_checked += 1;
            Some(text)
        }
        Err(e) => {
            findings.add(check, rel, None, expected, e.to_string());
            None
        }
    }
}

/// Cuts `text` into lines ending in "\n"; blank lines are left out and reported.
pub(crate) fn split_lines(text: &str) -> Lines<'_> {
    let mut out = Lines::default();
    if text.is_empty() {
        return out;
    }
    let (body, final_newline) = match text.strip_suffix('\n') {
        Some(body) => (body, true),
        None => (text, false),
    };
    let mut last = 0;
    for (i, raw) in body.split('\n').enumerate() {
        let number = i + 1;
        last = number;
        let text = match raw.strip_suffix('\r') {
            Some(stripped) => {
                out.issues.push(LineIssue::CarriageReturn(number));
                stripped
            }
            None => raw,
        };
        if text.trim().is_empty() {
            out.issues.push(LineIssue::Blank(number));
        } else {
            out.lines.push(Line { number, text });
        }
    }
    if !final_newline {
        out.issues.push(LineIssue::NoFinalNewline(last));
    }
    out
}

/// Reports the line-structure issues of `path`; a missing final "\n" only when `need_final_newline`.
pub(crate) fn report_line_issues(
    findings: &mut Findings,
    check: &'static str,
    path: &str,
    issues: &[LineIssue],
    need_final_newline: bool,
) {
    for issue in issues {
        match *issue {
            LineIssue::Blank(n) => {
                findings.add(check, path, line(n), "no blank lines", "a blank line")
            }
            LineIssue::CarriageReturn(n) => findings.add(
                check,
                path,
                line(n),
                "lines ending in \"\\n\"",
                "\"\\r\\n\"",
            ),
            LineIssue::NoFinalNewline(n) if need_final_newline => findings.add(
                check,
                path,
                line(n),
                "every line ending in \"\\n\"",
                "no \"\\n\" at the end of the file",
            ),
            LineIssue::NoFinalNewline(_) => {}
        }
    }
}

/// `text` quoted for a problem, cut to a readable length.
pub(crate) fn quote(text: &str) -> String {
    let mut shown: String = text.chars().take(MAX_SHOWN_CHARS).collect();
    if shown.len() < text.len() {
        shown.push('…');
    }
    format!("'{shown}'")
}

/// Parses one number that must be finite.
pub(crate) fn parse_finite(token: &str) -> Result<f64, String> {
    match token.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{} is not finite", quote(token))),
        Err(_) => Err(format!("{} is not a number", quote(token))),
    }
}

/// Parses whitespace-separated finite numbers.
pub(crate) fn parse_numbers(text: &str) -> Result<Vec<f64>, String> {
    text.split_whitespace().map(parse_finite).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splits_and_reports() {
        let lines = split_lines("a\n\nb\r\nc");
        assert_eq!(lines.lines.len(), 3);
        assert_eq!(
            lines.issues,
            vec![
                LineIssue::Blank(2),
                LineIssue::CarriageReturn(3),
                LineIssue::NoFinalNewline(4)
            ]
        );
        assert!(split_lines("").lines.is_empty());
        assert_eq!(split_lines("\n").issues, vec![LineIssue::Blank(1)]);
    }

    #[test]
    fn numbers() {
        assert_eq!(parse_numbers("1 -2.5e1"), Ok(vec![1.0, -25.0]));
        assert!(parse_numbers("1 nan").is_err());
        assert!(parse_numbers("1 x").is_err());
        assert_eq!(quote(&"é".repeat(100)).chars().count(), MAX_SHOWN_CHARS + 3);
    }
}
