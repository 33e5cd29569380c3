//! times.txt: seconds since the sequence start, one per line, non-decreasing.

use crate::problem::{line, Findings};
use crate::text::{parse_finite, read_checked, report_line_issues, split_lines};
use crate::tree::Tree;

const CHECK: &str = "kitti-odometry times";
const MAX_TIMES_BYTES: u64 = 256 * 1024 * 1024;

/// Checks times.txt at `rel`; returns its frame count, None when unreadable.
pub(crate) fn check_times(tree: &Tree, rel: &str, findings: &mut Findings) -> Option<usize> {
    let text = read_checked(
        tree,
        rel,
        MAX_TIMES_BYTES,
        CHECK,
        "a times.txt, one time in seconds per frame",
        findings,
    )?;
    let lines = split_lines(&text);
    report_line_issues(findings, CHECK, rel, &lines.issues, false);
    let mut previous: Option<f64> = None;
    for l in &lines.lines {
        findings.records_checked += 1;
        match parse_finite(l.text.trim()) {
            Ok(t) if t < 0.0 => findings.add(
                CHECK,
                rel,
                line(l.number),
                "seconds since the sequence start (>= 0)",
                l.text,
            ),
            Ok(t) => {
                if let Some(before) = previous.filter(|before| t < *before) {
                    findings.add(
                        CHECK,
                        rel,
                        line(l.number),
                        format!("non-decreasing times (after {before})"),
                        l.text,
                    );
                }
                previous = Some(t);
            }
            Err(why) => findings.add(
                CHECK,
                rel,
                line(l.number),
                "one finite number of seconds",
                why,
            ),
        }
    }
    if lines.lines.is_empty() {
        findings.add(CHECK, rel, None, "at least one frame", "no lines");
    }
    Some(lines.lines.len())
}
