//! JUnit XML of a release report: one testsuite per part, one testcase per check and layout,
//! one failure per problem (what GitLab, Jenkins and junitparser read).

use std::fmt::Write as _;

use super::report::ReleaseReport;

/// The report as JUnit XML.
pub fn to_junit(report: &ReleaseReport) -> String {
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let total: usize = report.parts.iter().map(|p| p.checks.len()).sum();
    let _ = writeln!(
        out,
        "<testsuites name=\"irispath validate release\" tests=\"{total}\" failures=\"{}\" errors=\"0\">",
        report.problems.len()
    );
    for part in &report.parts {
        let problems: Vec<_> = report
            .problems
            .iter()
            .filter(|p| p.part == part.part)
            .collect();
        let _ = writeln!(
            out,
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"0\" skipped=\"0\" time=\"0\">",
            escape(&part.part),
            part.checks.len(),
            problems.len()
        );
        for name in &part.checks {
            let _ = write!(
                out,
                "    <testcase name=\"{}\" classname=\"{}\" time=\"0\"",
                escape(name),
                escape(&part.part)
            );
            let failures: Vec<_> = problems.iter().filter(|p| &p.check == name).collect();
            if failures.is_empty() {
                out.push_str("/>\n");
                continue;
            }
            out.push_str(">\n");
            for f in failures {
                let _ = writeln!(
                    out,
                    "      <failure type=\"{}\" message=\"{}: {}\">{}: {}</failure>",
                    escape(name),
                    escape(&f.path),
                    escape(&f.message),
                    escape(&f.path),
                    escape(&f.message)
                );
            }
            out.push_str("    </testcase>\n");
        }
        out.push_str("  </testsuite>\n");
    }
    out.push_str("</testsuites>\n");
    out
}

/// Escapes text for XML attributes and content; characters XML 1.0 cannot hold become U+FFFD.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\t' | '\r' => out.push(' '),
            c if (c as u32) < 0x20 => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
}
