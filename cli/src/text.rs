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

/// The roles of a run.
pub fn roles(run: &irispath_converters::Run) -> String {
    let mut s = String::new();
    for (role, rt) in &run.roles {
        let _ = writeln!(
            s,
            "{:12} {}{}",
            role.name(),
            rt.topic,
            if rt.guessed { "" } else { "  (manifest)" }
        );
    }
    for n in &run.notes {
        let _ = writeln!(s, "note: {n}");
    }
    s
}

fn ms(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.2}")).unwrap_or_else(|| "-".into())
}

/// The sync report as text.
pub fn sync_report(r: &irispath_converters::sync::SyncReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "sync on {} ({} frames, {} with every partner), tolerance {:.1} ms",
        r.reference.name(),
        r.frames,
        r.complete_frames,
        r.tolerance_ms
    );
    let _ = writeln!(
        s,
        "{:10} {:>7} {:>7} {:>9} {:>9} {:>9} {:>10}",
        "partner", "kept", "dropped", "p50 ms", "p99 ms", "max ms", "mean ms"
    );
    for p in &r.partners {
        let _ = writeln!(
            s,
            "{:10} {:>7} {:>7} {:>9} {:>9} {:>9} {:>10}",
            p.role.name(),
            p.kept,
            p.dropped,
            ms(p.offset_p50_ms),
            ms(p.offset_p99_ms),
            ms(p.offset_max_ms),
            ms(p.offset_mean_ms)
        );
    }
    for st in &r.streams {
        let _ = writeln!(
            s,
            "stream {:10} {} {} samples, {:.2} Hz, {} gap(s){}",
            st.role.name(),
            st.topic,
            st.count,
            st.rate_hz,
            st.gaps.len(),
            if st.header_fallbacks > 0 {
                format!(", {} record-time fallbacks", st.header_fallbacks)
            } else {
                String::new()
            }
        );
        for g in &st.gaps {
            let _ = writeln!(
                s,
                "  gap of {:.3} s after {:.3}",
                g.seconds,
                g.after_ns as f64 * 1e-9
            );
        }
    }
    s
}

/// The odometry report as text.
pub fn odometry_report(r: &irispath_converters::assemble::OdometryReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "odometry (primary {})", r.primary);
    for src in &r.sources {
        let _ = writeln!(
            s,
            "  {:10} {:>6} poses, {:8.2} m",
            src.name, src.poses, src.length_m
        );
    }
    for (name, why) in &r.unavailable {
        let _ = writeln!(s, "  {name:10} unavailable: {why}");
    }
    for c in &r.comparisons {
        let ate = c
            .ate_m
            .as_ref()
            .map(|e| format!("ATE rmse {:.3} m max {:.3} m", e.rmse, e.max))
            .unwrap_or_else(|| "ATE -".into());
        let rpe = c
            .rpe_per_m
            .as_ref()
            .map(|e| format!("RPE {:.3} m/m (rmse, {} segments of 1 m)", e.rmse, e.count))
            .unwrap_or_else(|| "RPE -".into());
        let _ = writeln!(
            s,
            "  {} vs {}: {} pairs, {ate}, {rpe}",
            c.estimate, c.reference, c.pairs
        );
    }
    s
}

/// The conversion summary as text.
pub fn convert_summary(s: &irispath_converters::convert::ConvertSummary) -> String {
    let mut out = String::new();
    for (t, n) in &s.files {
        let _ = writeln!(out, "{t}: {n} files from the recordings");
    }
    if s.kitti_frames > 0 || !s.kitti_left_out.is_empty() {
        let _ = writeln!(out, "KITTI: {} frames", s.kitti_frames);
        for (why, n) in &s.kitti_left_out {
            let _ = writeln!(out, "  left out {n}: {why}");
        }
        for src in &s.kitti_extra_poses {
            let _ = writeln!(out, "  poses of {src} written beside the primary");
        }
        for (src, why) in &s.kitti_extra_poses_left_out {
            let _ = writeln!(out, "  poses of {src} not written: {why}");
        }
    }
    if s.nuscenes_samples > 0 {
        let _ = writeln!(
            out,
            "nuScenes: {} scene(s), {} samples, {} sample_data",
            s.nuscenes_scenes, s.nuscenes_samples, s.nuscenes_sample_data
        );
        for (why, n) in &s.nuscenes_left_out {
            let _ = writeln!(out, "  left out {n}: {why}");
        }
    }
    if s.partials_removed > 0 {
        let _ = writeln!(
            out,
            "removed {} partial files of an earlier, interrupted run",
            s.partials_removed
        );
    }
    out
}

/// The label summary as text: per camera how many windows have a patch, and the cost range.
pub fn label_summary(
    s: &irispath_converters::labels::LabelSummary,
    rows: &[irispath_converters::labels::LabelRow],
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {} windows, {} rows, {} images",
        s.table.display(),
        s.windows,
        s.rows,
        s.images
    );
    for (cam, n) in &s.seen {
        let _ = writeln!(out, "  {cam}: {n} windows with a patch");
    }
    for (why, n) in &s.left_out {
        let _ = writeln!(out, "  left out {n}: {why}");
    }
    let costs: Vec<f64> = rows.iter().map(|r| r.window.cost).collect();
    if let (Some(lo), Some(hi)) = (
        costs.iter().copied().reduce(f64::min),
        costs.iter().copied().reduce(f64::max),
    ) {
        let _ = writeln!(out, "  cost {lo:.4} .. {hi:.4}");
    }
    out
}
