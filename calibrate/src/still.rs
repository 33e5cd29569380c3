//! The still segment: the longest stretch of camera frames that differ from the stretch's
//! first frame by no more than sensor noise.

/// Mean absolute thumbnail difference, as a fraction of the thumbnail's value spread, below
/// which a frame counts as taken from the same place as the first frame of its stretch.
pub const STILL_DIFFERENCE: f32 = 0.01;
/// Fewest frames of a still segment.
pub const MIN_STILL_FRAMES: usize = 3;
/// Shortest still segment, seconds (a slow drive has a few near-identical frames).
pub const MIN_STILL_SECONDS: f64 = 0.5;

/// A stretch of the run, stamps in Unix nanoseconds, both ends included.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Segment {
    /// First stamp.
    pub start_ns: u64,
    /// Last stamp.
    pub end_ns: u64,
}

fn spread(t: &[f32]) -> f32 {
    let (lo, hi) = t
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    (hi - lo).max(1e-6)
}

/// The segment asked for (seconds from the first frame) or the longest still stretch of the
/// (stamp, thumbnail) frames; the error says what was found.
pub fn find_still(
    frames: &[(u64, Vec<f32>)],
    asked: Option<(f64, f64)>,
) -> Result<Segment, String> {
    let first = frames
        .first()
        .map(|f| f.0)
        .ok_or_else(|| "no camera frames".to_owned())?;
    if let Some((s, e)) = asked {
        let seg = Segment {
            start_ns: first + (s * 1e9).round() as u64,
            end_ns: first + (e * 1e9).round() as u64,
        };
        let inside = frames
            .iter()
            .filter(|f| f.0 >= seg.start_ns && f.0 <= seg.end_ns)
            .count();
        if inside == 0 {
            return Err(format!(
                "no camera frame in the segment {s}..{e} s (the frames span {:.2} s)",
                (frames[frames.len() - 1].0 - first) as f64 * 1e-9
            ));
        }
        return Ok(seg);
    }
    let mut best: Option<(usize, usize)> = None;
    let mut run_start = 0usize;
    for i in 1..=frames.len() {
        let still = i < frames.len() && {
            // Against the stretch's first frame: slow motion adds up.
            let (a, b) = (&frames[run_start].1, &frames[i].1);
            let d =
                a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f32>() / a.len().max(1) as f32;
            let rel = d / spread(a);
            rel <= STILL_DIFFERENCE
        };
        if !still {
            if best.is_none_or(|(s, e)| e - s < i - 1 - run_start) {
                best = Some((run_start, i - 1));
            }
            run_start = i;
        }
    }
    match best {
        Some((s, e))
            if e + 1 - s >= MIN_STILL_FRAMES
                && (frames[e].0 - frames[s].0) as f64 * 1e-9 >= MIN_STILL_SECONDS =>
        {
            Ok(Segment {
            start_ns: frames[s].0,
            end_ns: frames[e].0,
            })
        }
        _ => Err(format!(
            "no still segment: no {MIN_STILL_FRAMES} or more camera frames over {MIN_STILL_SECONDS} s \
             differ from the first of them by less than {:.0}% of its spread (the rig moves; give \
             --segment S..E to use a stretch anyway)",
            STILL_DIFFERENCE * 100.0
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frame `i`, a quarter second after the one before.
    fn frame(i: u64, shift: f32) -> (u64, Vec<f32>) {
        (
            i * 250_000_000,
            (0..16).map(|i| i as f32 * 10.0 + shift).collect(),
        )
    }

    #[test]
    fn the_longest_still_stretch_is_found() {
        let frames = vec![
            frame(0, 0.0),
            frame(1, 30.0),
            frame(2, 30.1),
            frame(3, 30.0),
            frame(4, 30.2),
            frame(5, 80.0),
            frame(6, 80.1),
        ];
        assert_eq!(
            find_still(&frames, None),
            Ok(Segment {
                start_ns: 250_000_000,
                end_ns: 1_000_000_000
            })
        );
        // Three near-identical frames within a tenth of a second are no still segment.
        let brief: Vec<_> = (0..6)
            .map(|i| {
                (
                    i * 40_000_000,
                    frame(0, if i < 3 { 0.0 } else { 50.0 * i as f32 }).1,
                )
            })
            .collect();
        assert!(find_still(&brief, None).is_err_and(|e| e.contains("no still segment")));
        // Slow motion adds up against the stretch's first frame.
        let creeping: Vec<_> = (0..10).map(|i| frame(i, i as f32)).collect();
        assert!(find_still(&creeping, None).is_err_and(|e| e.contains("no still segment")));
        let moving: Vec<_> = (0..10).map(|i| frame(i, i as f32 * 20.0)).collect();
        assert!(find_still(&moving, None).is_err_and(|e| e.contains("no still segment")));
        assert_eq!(
            find_still(&moving, Some((0.0, 1.0))),
            Ok(Segment {
                start_ns: 0,
                end_ns: 1_000_000_000
            })
        );
    }
}
