//! The wall clock as recordings and the teaching history write it: Unix seconds, and their
//! civil UTC date (no time-zone database: UTC only).

/// Now, Unix seconds (0 if the clock is before 1970).
pub fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// `[year, month, day, hour, minute, second]` in UTC of a Unix time (civil-from-days, Howard
/// Hinnant's algorithm).
pub fn civil_utc(unix: u64) -> [i64; 6] {
    let days = (unix / 86_400) as i64;
    let secs = (unix % 86_400) as i64;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    [y, m, d, secs / 3600, secs / 60 % 60, secs % 60]
}

#[cfg(test)]
mod tests {
    #[test]
    fn known_dates() {
        assert_eq!(super::civil_utc(0), [1970, 1, 1, 0, 0, 0]);
        assert_eq!(super::civil_utc(1_700_000_000), [2023, 11, 14, 22, 13, 20]);
        assert_eq!(super::civil_utc(951_782_400), [2000, 2, 29, 0, 0, 0]);
    }
}
