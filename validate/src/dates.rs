//! Calendar dates as the layouts spell them (KITTI folder names and timestamps, nuScenes logs).

/// Python's `datetime.MINYEAR`: what pykitti's `strptime` accepts.
const MIN_YEAR: u32 = 1;
const MONTHS: u32 = 12;
/// Length of `YYYY?MM?DD`.
pub(crate) const DATE_LEN: usize = 10;

fn is_leap(year: u32) -> bool {
    (year.is_multiple_of(4) && !year.is_multiple_of(100)) || year.is_multiple_of(400)
}

fn days_in_month(year: u32, month: u32) -> u32 {
    match month {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        2 if is_leap(year) => 29,
        2 => 28,
        _ => 0,
    }
}

/// The number spelled by `text`, which must be all ASCII digits (and not empty).
pub(crate) fn digits(text: &str) -> Option<u32> {
    if text.is_empty() || !text.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    text.parse().ok()
}

/// Checks that year, month and day name a real day.
pub(crate) fn check_ymd(year: u32, month: u32, day: u32) -> Result<(), String> {
    if year < MIN_YEAR {
        return Err(format!("year {year}"));
    }
    if !(1..=MONTHS).contains(&month) {
        return Err(format!("month {month}"));
    }
    if day < 1 || day > days_in_month(year, month) {
        return Err(format!("day {day} of month {month}"));
    }
    Ok(())
}

/// Whether `text` has the shape `NNNN<sep>NN<sep>NN` (digits anywhere else).
pub(crate) fn looks_like_date(text: &str, sep: u8) -> bool {
    let b = text.as_bytes();
    b.len() == DATE_LEN
        && b.iter().enumerate().all(|(i, &c)| {
            if i == 4 || i == 7 {
                c == sep
            } else {
                c.is_ascii_digit()
            }
        })
}

/// Parses `YYYY<sep>MM<sep>DD` into a real date.
pub(crate) fn parse_date(text: &str, sep: u8) -> Result<(u32, u32, u32), String> {
    if !looks_like_date(text, sep) {
        let sep = sep as char;
        return Err(format!("not YYYY{sep}MM{sep}DD"));
    }
    let part = |range: std::ops::Range<usize>| text.get(range).and_then(digits);
    match (part(0..4), part(5..7), part(8..10)) {
        (Some(y), Some(m), Some(d)) => check_ymd(y, m, d).map(|()| (y, m, d)),
        _ => Err("not a date".to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(parse_date("2024_02_29", b'_'), Ok((2024, 2, 29)));
        assert!(parse_date("2023_02_29", b'_').is_err());
        assert!(parse_date("2024-13-01", b'-').is_err());
        assert!(parse_date("2024-01-01", b'_').is_err());
        assert!(parse_date("2024-0é-01", b'-').is_err());
    }
}
