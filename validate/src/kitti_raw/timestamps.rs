//! `timestamps.txt`: one `YYYY-MM-DD HH:MM:SS.fffffffff` line per frame, each ending in "\n"
//! (pykitti cuts the last 4 characters of each line before parsing).

use crate::dates::{check_ymd, digits};
use crate::problem::{line, Findings};
use crate::text::{quote, read_checked, report_line_issues, split_lines};
use crate::tree::Tree;

const CHECK: &str = "kitti-raw timestamps";
/// The most bytes a timestamps file may have (over 9 million frames).
const MAX_TIMESTAMPS_BYTES: u64 = 256 * 1024 * 1024;
const TIMESTAMP_LEN: usize = 29;
const FRACTION_START: usize = 20;
const FRACTION_DIGITS: usize = 9;
const HOURS: u32 = 24;
const MINUTES: u32 = 60;
const SECONDS: u32 = 60;

/// The parsed lines of one timestamps file.
#[derive(Clone, Debug, Default)]
pub(crate) struct Timestamps {
    /// One entry per non-blank line: (line number, text) when well formed.
    pub values: Vec<Option<(usize, String)>>,
}

impl Timestamps {
    /// Number of frames (non-blank lines).
    pub fn len(&self) -> usize {
        self.values.len()
    }
}

/// Checks the timestamps file `rel`; None when it cannot be read.
pub(crate) fn check_timestamps(
    tree: &Tree,
    rel: &str,
    findings: &mut Findings,
) -> Option<Timestamps> {
    let text = read_checked(
        tree,
        rel,
        MAX_TIMESTAMPS_BYTES,
        CHECK,
        "a timestamps file, one line per frame",
        findings,
    )?;
    let lines = split_lines(&text);
    report_line_issues(findings, CHECK, rel, &lines.issues, true);
    let mut stamps = Timestamps::default();
    let mut previous: Option<&str> = None;
    for l in &lines.lines {
        findings.records_checked += 1;
        match parse_timestamp(l.text) {
            Ok(()) => {
                if let Some(before) = previous.filter(|before| l.text < *before) {
                    findings.add(
                        CHECK,
                        rel,
                        line(l.number),
                        format!("non-decreasing times (after {before})"),
                        l.text,
                    );
                }
                previous = Some(l.text);
                stamps.values.push(Some((l.number, l.text.to_string())));
            }
            Err(why) => {
                findings.add(
                    CHECK,
                    rel,
                    line(l.number),
                    "YYYY-MM-DD HH:MM:SS.fffffffff (9 fractional digits)",
                    format!("{} ({why})", quote(l.text)),
                );
                stamps.values.push(None);
            }
        }
    }
    Some(stamps)
}

/// Checks one `YYYY-MM-DD HH:MM:SS.fffffffff` value.
pub(crate) fn parse_timestamp(text: &str) -> Result<(), String> {
    if !text.is_ascii() {
        return Err("not ASCII".to_string());
    }
    if let Some((_, fraction)) = text.split_once('.') {
        if fraction.len() != FRACTION_DIGITS {
            return Err(format!("{} fractional digits", fraction.len()));
        }
    }
    let b = text.as_bytes();
    let shape_ok = b.len() == TIMESTAMP_LEN
        && b.iter().enumerate().all(|(i, &c)| match i {
            4 | 7 => c == b'-',
            10 => c == b' ',
            13 | 16 => c == b':',
            19 => c == b'.',
            _ => c.is_ascii_digit(),
        });
    if !shape_ok {
        return Err("not that shape".to_string());
    }
    let num = |from: usize, to: usize| text.get(from..to).and_then(digits).unwrap_or(u32::MAX);
    check_ymd(num(0, 4), num(5, 7), num(8, 10))?;
    let (hour, minute, second) = (num(11, 13), num(14, 16), num(17, 19));
    if hour >= HOURS || minute >= MINUTES || second >= SECONDS {
        return Err(format!("time {hour:02}:{minute:02}:{second:02}"));
    }
    debug_assert_eq!(TIMESTAMP_LEN - FRACTION_START, FRACTION_DIGITS);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::parse_timestamp;

    #[test]
    fn timestamps() {
        assert!(parse_timestamp("2024-03-14 10:00:00.123456789").is_ok());
        assert_eq!(
            parse_timestamp("2024-03-14 10:00:00.12345678"),
            Err("8 fractional digits".to_string())
        );
        assert!(parse_timestamp("2024-02-30 10:00:00.123456789").is_err());
        assert!(parse_timestamp("2024-03-14 24:00:00.123456789").is_err());
        assert!(parse_timestamp("2024-03-14T10:00:00.123456789").is_err());
        assert!(parse_timestamp("2024-03-14 10:00:0é.12345678").is_err());
    }
}
