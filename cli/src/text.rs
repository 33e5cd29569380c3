//! Human-readable renderings of reports.

use irispath_ingest::inspect::InspectReport;
use std::fmt::Write as _;

fn secs(ns: Option<u64>) -> String {
    ns.map(|n| format!("{:.3}", n as f64 * 1e-9))
        .unwrap_or_else(|| "-".into())
}

fn size(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{bytes} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

/// The `inspect` report as text.
pub fn inspect_report(r: &InspectReport) -> String {
    let mut s = String::new();
    for f in &r.files {
        let _ = writeln!(
            s,
            "file {}  {}  compression {}  {}  {} messages  {:.3} s",
            f.path,
            f.format,
            f.compression,
            size(f.bytes),
            f.message_count,
            f.duration_s
        );
        for n in &f.notes {
            let _ = writeln!(s, "  note: {n}");
        }
        for e in &f.integrity_errors {
            let _ = writeln!(s, "  error: {e}");
        }
    }
    let _ = writeln!(
        s,
        "run: {} messages, {} .. {} ({:.3} s)",
        r.message_count,
        secs(r.start_ns),
        secs(r.end_ns),
        r.duration_s
    );
    let width = r
        .topics
        .iter()
        .map(|t| t.topic.len())
        .max()
        .unwrap_or(5)
        .max(5);
    let twidth = r
        .topics
        .iter()
        .map(|t| t.type_name.len())
        .max()
        .unwrap_or(4)
        .max(4);
    let _ = writeln!(
        s,
        "{:width$}  {:twidth$}  {:>8}  {:>9}  {:>10}  {:>12}  role{}",
        "topic",
        "type",
        "count",
        "rate Hz",
        "bytes",
        "first s",
        if r.verified { "  decode errors" } else { "" }
    );
    for t in &r.topics {
        let role = t.role.map(|r| r.name()).unwrap_or("-");
        let errors = t
            .decode_errors
            .map(|e| format!("  {e}"))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "{:width$}  {:twidth$}  {:>8}  {:>9.2}  {:>10}  {:>12}  {role}{errors}",
            t.topic,
            t.type_name,
            t.count,
            t.rate_hz,
            size(t.bytes),
            secs(t.first_ns)
        );
        for e in &t.errors {
            let _ = writeln!(s, "    error: {e}");
        }
    }
    for l in &r.lost {
        let records = l
            .records
            .map(|n| format!("{n} records"))
            .unwrap_or_else(|| "records unknown".into());
        let _ = writeln!(
            s,
            "lost: {}: {}: {} ({records})",
            l.path.display(),
            l.place,
            l.what
        );
    }
    if !r.lost.is_empty() {
        let _ = writeln!(
            s,
            "lost {} damaged part(s), {} records known lost",
            r.lost.len(),
            r.lost_records
        );
    }
    s
}
