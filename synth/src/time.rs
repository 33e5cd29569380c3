//! Run start times (the real morning and evening sessions, Indian Standard Time).

/// Nanoseconds per second.
pub const NS_PER_S: u64 = 1_000_000_000;

/// Day run start, 2024-03-14T10:12:10+05:30, in Unix seconds.
pub const DAY_START_UNIX_S: u64 = 1_710_391_330;
/// Night run start, 2024-03-14T19:42:10+05:30, in Unix seconds.
pub const NIGHT_START_UNIX_S: u64 = 1_710_425_530;

/// Start of the run in Unix nanoseconds.
pub fn start_unix_ns(night: bool) -> u64 {
    let s = if night {
        NIGHT_START_UNIX_S
    } else {
        DAY_START_UNIX_S
    };
    s * NS_PER_S
}

/// Start of the run as an ISO 8601 local time with the IST offset.
pub fn start_iso_ist(night: bool) -> &'static str {
    if night {
        "2024-03-14T19:42:10+05:30"
    } else {
        "2024-03-14T10:12:10+05:30"
    }
}

/// Seconds between two Unix-nanosecond instants (`t - t0`, negative when `t < t0`).
pub fn seconds_between(t0_ns: u64, t_ns: u64) -> f64 {
    if t_ns >= t0_ns {
        (t_ns - t0_ns) as f64 * 1e-9
    } else {
        -((t0_ns - t_ns) as f64 * 1e-9)
    }
}

/// `t0 + seconds` in Unix nanoseconds, saturating at zero.
pub fn add_seconds(t0_ns: u64, seconds: f64) -> u64 {
    let d = (seconds * 1e9).round();
    if d >= 0.0 {
        t0_ns.saturating_add(d as u64)
    } else {
        t0_ns.saturating_sub((-d) as u64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Offset of Indian Standard Time from UTC, in seconds.
    const IST_OFFSET_S: i64 = 5 * 3600 + 30 * 60;

    /// Days from 1970-01-01 to a proleptic Gregorian date (Howard Hinnant's algorithm).
    fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
        let y = if m <= 2 { y - 1 } else { y };
        let era = y.div_euclid(400);
        let yoe = y - era * 400;
        let mp = (m + 9) % 12;
        let doy = (153 * mp + 2) / 5 + d - 1;
        let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
        era * 146_097 + doe - 719_468
    }

    #[test]
    fn start_times_are_the_ist_session_times() {
        let unix = |h: i64, m: i64, s: i64| {
            days_from_civil(2024, 3, 14) * 86_400 + h * 3600 + m * 60 + s - IST_OFFSET_S
        };
        assert_eq!(unix(10, 12, 10), DAY_START_UNIX_S as i64);
        assert_eq!(unix(19, 42, 10), NIGHT_START_UNIX_S as i64);
        assert_eq!(start_unix_ns(false), DAY_START_UNIX_S * NS_PER_S);
    }

    #[test]
    fn second_arithmetic_round_trips() {
        let t0 = start_unix_ns(false);
        assert_eq!(add_seconds(t0, 1.5), t0 + 1_500_000_000);
        assert_eq!(add_seconds(t0, -0.25), t0 - 250_000_000);
        assert!((seconds_between(t0, t0 + 2_000_000_000) - 2.0).abs() < 1e-12);
        assert!((seconds_between(t0 + 1_000, t0) + 1e-6).abs() < 1e-15);
    }
}
