//! # Time: absolute epoch and integer simulation time
//!
//! * Inputs: the scenario epoch (a [`hifitime::Epoch`], normally parsed from an
//!   ISO-8601 UTC string) and the simulation time `t_ns` (i64 nanoseconds since
//!   that epoch).
//! * Outputs: the absolute epoch at `t_ns`; the Julian date in UTC split into a
//!   whole part (…​.5, 0 h UTC) and a day fraction, for a GMST that keeps
//!   sub-microsecond precision; the Julian date in TT for the Sun.
//! * Equations: `epoch(t) = epoch0(TAI) + t_ns` (arithmetic in TAI, so a leap
//!   second inside a run is handled by hifitime when converting back to UTC);
//!   `JD(UTC) = JD(0 h UTC of the civil date) + seconds_of_day / 86400`;
//!   `JD(TT)` from hifitime (TT = TAI + 32.184 s).
//! * Assumptions: UT1 = UTC (docs/model.md#conventions). On a leap-second day the UTC day fraction
//!   is computed with 86 400 s (the 61st second maps past 1.0; harmless for the
//!   UT1 = UTC approximation, which is itself good only to 0.9 s).
//! * References: hifitime 4 documentation; Meeus, *Astronomical Algorithms*,
//!   ch. 7 (Julian day).
//! * Tests: `time::tests::*` (JD of J2000, split vs hifitime's single float,
//!   TAI arithmetic across the 2005-12-31 leap second, parse errors) and
//!   `tests/val_world.rs::val_erfa_gmst82` (the split JD feeds ERFA-checked GMST).

use hifitime::{Duration, Epoch, TimeScale};

/// Error parsing an epoch string.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum TimeError {
    /// The string is not a valid ISO-8601 / RFC-3339 date-time.
    #[error("cannot parse epoch {input:?} as an ISO-8601 UTC date-time (e.g. \"2002-01-01T03:50:00Z\"): {reason}")]
    Parse {
        /// The offending input.
        input: String,
        /// hifitime's explanation.
        reason: String,
    },
}

/// Parse an ISO-8601 date-time (UTC unless a time scale suffix is given),
/// e.g. `"2002-01-01T03:50:00Z"` or `"2002-01-01 03:50:00 UTC"`.
pub fn parse_epoch_utc(s: &str) -> Result<Epoch, TimeError> {
    Epoch::from_gregorian_str(s.trim()).map_err(|e| TimeError::Parse {
        input: s.to_string(),
        reason: e.to_string(),
    })
}

/// Simulation seconds (f64) of integer nanoseconds.
#[inline]
pub fn ns_to_s(t_ns: i64) -> f64 {
    // i64 → f64 is exact below 2^53 ns (104 days); the division is correctly rounded.
    t_ns as f64 / 1e9
}

/// Integer nanoseconds of simulation seconds (rounded to the nearest ns).
#[inline]
pub fn s_to_ns(t_s: f64) -> i64 {
    (t_s * 1e9).round() as i64
}

/// Absolute epoch at simulation time `t_ns` (arithmetic in TAI), returned in TAI.
pub fn epoch_at(epoch0: &Epoch, t_ns: i64) -> Epoch {
    epoch0.to_time_scale(TimeScale::TAI) + Duration::from_truncated_nanoseconds(t_ns)
}

/// Julian date (UTC) of an epoch split as `(whole, fraction)`: `whole` is the
/// JD of 0 h UTC of the civil date (ends in .5), `fraction` ∈ [0, 1) the UTC
/// seconds of day / 86 400.
pub fn jd_utc_split(epoch: &Epoch) -> (f64, f64) {
    let (y, m, d, hh, mm, ss, ns) = epoch.to_gregorian_utc();
    let whole = jd_0h_gregorian(y, m as i32, d as i32);
    let sod = hh as f64 * 3600.0 + mm as f64 * 60.0 + ss as f64 + ns as f64 * 1e-9;
    (whole, sod / 86_400.0)
}

/// JD at 0 h of a Gregorian calendar date (Fliegel & Van Flandern integer form).
fn jd_0h_gregorian(y: i32, m: i32, d: i32) -> f64 {
    let a = (14 - m) / 12;
    let yy = y as i64 + 4800 - a as i64;
    let mm = (m + 12 * a - 3) as i64;
    let jdn = d as i64 + (153 * mm + 2) / 5 + 365 * yy + yy / 4 - yy / 100 + yy / 400 - 32045;
    jdn as f64 - 0.5
}

/// Julian date in TT of an epoch (days; f64 resolution ~40 µs, fine for the Sun).
pub fn jd_tt(epoch: &Epoch) -> f64 {
    epoch.to_jde_tt_days()
}

/// Julian date in UTC (single float; prefer [`jd_utc_split`] for GMST).
pub fn jd_utc(epoch: &Epoch) -> f64 {
    let (w, f) = jd_utc_split(epoch);
    w + f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_jd_of_j2000_and_table1_epoch() {
        let e = parse_epoch_utc("2000-01-01T12:00:00Z").unwrap();
        let (w, f) = jd_utc_split(&e);
        assert_eq!(w, 2_451_544.5);
        assert!((f - 0.5).abs() < 1e-15);
        // Table 1 epoch: 2002-01-01 03:50 UTC = JD 2452275.5 + 13800/86400.
        let e = parse_epoch_utc("2002-01-01T03:50:00Z").unwrap();
        let (w, f) = jd_utc_split(&e);
        assert_eq!(w, 2_452_275.5);
        assert!((f - 13_800.0 / 86_400.0).abs() < 1e-15);
        // hifitime's own single-float JD agrees to its resolution.
        assert!(((w + f) - e.to_jde_utc_days()).abs() < 1e-8);
        // TT - UTC = 32 (leap seconds in 2002) + 32.184 s.
        let dt_s = (jd_tt(&e) - (w + f)) * 86_400.0;
        assert!((dt_s - 64.184).abs() < 1e-3, "TT-UTC {dt_s}");
    }

    #[test]
    fn tai_arithmetic_across_a_leap_second() {
        // 2005-12-31T23:59:59 UTC + 2 s (TAI) = 2006-01-01T00:00:00 UTC
        // because 23:59:60 was inserted.
        let e0 = parse_epoch_utc("2005-12-31T23:59:59Z").unwrap();
        let e = epoch_at(&e0, 2_000_000_000);
        let (y, m, d, hh, mm, ss, _) = e.to_gregorian_utc();
        assert_eq!((y, m, d, hh, mm, ss), (2006, 1, 1, 0, 0, 0));
    }

    #[test]
    fn parse_error_is_typed() {
        let err = parse_epoch_utc("2002-13-45 nonsense").unwrap_err();
        let TimeError::Parse { input, .. } = &err;
        assert_eq!(input, "2002-13-45 nonsense");
        assert!(err.to_string().contains("2002-13-45"));
    }

    #[test]
    fn ns_seconds_round_trip() {
        assert!((ns_to_s(91_213_900_000_001) - 91_213.900_000_001).abs() < 1e-11);
        assert_eq!(s_to_ns(0.032768), 32_768_000);
        assert_eq!(ns_to_s(-1), -1e-9);
    }
}
