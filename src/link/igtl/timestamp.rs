//! The 64-bit OpenIGTLink timestamp.

use std::time::{SystemTime, UNIX_EPOCH};

/// 2^32 as `f64`, the scale of the fraction field.
const FRACTION_SCALE: f64 = 4_294_967_296.0;

/// OpenIGTLink timestamp: the high 32 bits are whole seconds since
/// 1970-01-01 UTC, the low 32 bits the fraction of a second times 2^32.
/// Zero means "no timestamp".
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Timestamp(pub u64);

impl Timestamp {
    /// The "unused" timestamp.
    pub const ZERO: Timestamp = Timestamp(0);

    /// Builds a timestamp from whole seconds and a fraction (units of 2^-32 s).
    pub fn new(seconds: u32, fraction: u32) -> Self {
        Timestamp((u64::from(seconds) << 32) | u64::from(fraction))
    }

    /// Whole seconds since the Unix epoch (high 32 bits).
    pub fn seconds(&self) -> u32 {
        (self.0 >> 32) as u32
    }

    /// Fraction of a second in units of 2^-32 s (low 32 bits).
    pub fn fraction(&self) -> u32 {
        (self.0 & 0xFFFF_FFFF) as u32
    }

    /// Converts seconds since the Unix epoch. The fraction is rounded to the
    /// nearest 2^-32 s; negative or NaN input gives zero, and values past
    /// the 32-bit seconds range saturate to the largest timestamp.
    pub fn from_secs_f64(secs: f64) -> Self {
        if secs.is_nan() || secs <= 0.0 {
            return Timestamp::ZERO;
        }
        if secs >= FRACTION_SCALE {
            return Timestamp(u64::MAX);
        }
        let whole = secs.floor();
        let frac = ((secs - whole) * FRACTION_SCALE).round();
        // `as` casts from f64 saturate; both values are in range here anyway.
        let (whole, frac) = if frac >= FRACTION_SCALE {
            (whole + 1.0, 0.0)
        } else {
            (whole, frac)
        };
        if whole >= FRACTION_SCALE {
            return Timestamp(u64::MAX);
        }
        Timestamp::new(whole as u32, frac as u32)
    }

    /// Seconds since the Unix epoch as a float (about 0.2 µs resolution for
    /// present-day dates).
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.seconds()) + f64::from(self.fraction()) / FRACTION_SCALE
    }

    /// Whether this is the "unused" zero timestamp.
    pub fn is_zero(&self) -> bool {
        self.0 == 0
    }

    /// The current system time (zero if the clock is before 1970).
    pub fn now() -> Self {
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| Timestamp::from_secs_f64(d.as_secs_f64()))
            .unwrap_or(Timestamp::ZERO)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_fields() {
        let t = Timestamp::new(1_700_000_000, 0x4000_0000);
        assert_eq!(t.0, (1_700_000_000u64 << 32) | 0x4000_0000);
        assert_eq!(t.seconds(), 1_700_000_000);
        assert_eq!(t.fraction(), 0x4000_0000);
        assert_eq!(t.as_secs_f64(), 1_700_000_000.25);
    }

    #[test]
    fn from_secs_round_trip() {
        let t = Timestamp::from_secs_f64(1_700_000_000.25);
        assert_eq!(t, Timestamp::new(1_700_000_000, 0x4000_0000));
        let t = Timestamp::from_secs_f64(12.5);
        assert_eq!((t.seconds(), t.fraction()), (12, 0x8000_0000));
        let x = 1_712_345_678.123_456;
        assert!((Timestamp::from_secs_f64(x).as_secs_f64() - x).abs() < 1e-6);
    }

    #[test]
    fn edge_cases_do_not_panic() {
        assert!(Timestamp::from_secs_f64(f64::NAN).is_zero());
        assert!(Timestamp::from_secs_f64(-3.0).is_zero());
        assert!(Timestamp::from_secs_f64(0.0).is_zero());
        assert_eq!(Timestamp::from_secs_f64(f64::INFINITY).0, u64::MAX);
        assert_eq!(Timestamp::from_secs_f64(1e300).0, u64::MAX);
        // A fraction that rounds up to a whole second carries.
        let t = Timestamp::from_secs_f64(5.0 + (1.0 - 1e-12));
        assert_eq!((t.seconds(), t.fraction()), (6, 0));
        assert!(!Timestamp::now().is_zero());
    }
}
