//! `[duration]`, `[output]`, `[epoch]` and the duration-dependent times:
//! the run's length, the time-series interval, the metric window, the
//! filter-in-loop time (each a number or `"auto"`, [`auto_times`]) and the
//! epoch. Integer nanoseconds from here on ([`s_to_ns`]).

use super::error::{check, range_err, short_limit, short_number, ScenarioError};
use super::file::{ScenarioFile, TimeKey};
use super::OrbitSi;
use nadir_geometry::consts::NS_PER_S;

/// Which duration-dependent times were `"auto"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AutoTimes {
    /// `output.steady_state_start_s`.
    pub steady_state_start: bool,
    /// `control.filter_in_loop_after_s`.
    pub filter_in_loop_after: bool,
}

/// The paper's run: 15 nodal orbits of Table 1, s.
pub const PAPER_DURATION_S: f64 = 15.0 * 6080.929;
/// The paper's filter-in-the-loop time, s.
pub const PAPER_FILTER_IN_LOOP_S: f64 = 30_000.0;
/// The paper's steady-state window start, s.
pub const PAPER_STEADY_STATE_S: f64 = 40_000.0;

/// The `"auto"` times for a run of `duration_s`: the paper's 30 000 s
/// (filter in the loop) and 40 000 s (steady-state window start) for runs
/// as long as the paper's 15 orbits or longer, scaled down in proportion
/// for shorter runs, rounded to the second: 3 orbits give 6000 s and
/// 8000 s, one orbit 2000 s and 2667 s. Returns (filter in loop, window start).
pub fn auto_times(duration_s: f64) -> (f64, f64) {
    let frac = (duration_s / PAPER_DURATION_S).min(1.0);
    (
        (PAPER_FILTER_IN_LOOP_S * frac).round(),
        (PAPER_STEADY_STATE_S * frac).round(),
    )
}

/// The run's times, validated (s).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Times {
    /// Duration, s.
    pub duration_s: f64,
    /// Time-series interval, s.
    pub interval_s: f64,
    /// Metric window start, s.
    pub steady_state_start_s: f64,
    /// Filter in the loop after, s.
    pub filter_in_loop_after_s: f64,
    /// Which were `"auto"`.
    pub auto: AutoTimes,
}

/// Validate the run's times against the orbit's period.
pub(crate) fn times(f: &ScenarioFile, orbit: &OrbitSi) -> Result<Times, ScenarioError> {
    // At least one second, and at most 1000 orbits.
    let min_orbits = 1.0 / orbit.nodal_period_s;
    let orbits = f.duration.orbits;
    if !(orbits.is_finite() && (min_orbits..=1000.0).contains(&orbits)) {
        return Err(range_err(
            "duration.orbits",
            orbits,
            &format!(
                "{} ..= 1000 (at least one second of orbit.nodal_period_s = {} s)",
                short_limit(min_orbits),
                short_number(orbit.nodal_period_s)
            ),
        ));
    }
    let duration_s = orbits * orbit.nodal_period_s;
    let interval_s = f.output.interval_s;
    if !(interval_s.is_finite() && interval_s > 0.0 && interval_s <= duration_s) {
        return Err(range_err(
            "output.interval_s",
            interval_s,
            &format!(
                "> 0 and at most the run's duration, {} s (duration.orbits = {})",
                short_number(duration_s),
                short_number(orbits)
            ),
        ));
    }
    let (auto_filter_s, auto_ss_s) = auto_times(duration_s);
    let steady_state_start_s = match f.output.steady_state_start_s {
        TimeKey::Auto => auto_ss_s,
        TimeKey::Seconds(v) => {
            let v = check("output.steady_state_start_s", v, 0.0, 1.0e9)?;
            if v >= duration_s {
                return Err(range_err(
                    "output.steady_state_start_s",
                    v,
                    &format!(
                        "0 ..< the run's end, {} s (duration.orbits = {}); set it below \
                         that, or to \"auto\" ({auto_ss_s} s for this duration)",
                        short_number(duration_s),
                        short_number(orbits)
                    ),
                ));
            }
            v
        }
    };
    let filter_in_loop_after_s = match f.control.filter_in_loop_after_s {
        TimeKey::Auto => auto_filter_s,
        TimeKey::Seconds(v) => check("control.filter_in_loop_after_s", v, 0.0, 1.0e9)?,
    };
    Ok(Times {
        duration_s,
        interval_s,
        steady_state_start_s,
        filter_in_loop_after_s,
        auto: AutoTimes {
            steady_state_start: f.output.steady_state_start_s == TimeKey::Auto,
            filter_in_loop_after: f.control.filter_in_loop_after_s == TimeKey::Auto,
        },
    })
}

/// `[epoch]`: an ISO 8601 UTC date-time within the ephemerides' years.
pub(crate) fn epoch(f: &ScenarioFile) -> Result<hifitime::Epoch, ScenarioError> {
    let utc = f.epoch.utc.trim();
    let with_scale = if utc.ends_with("UTC") {
        utc.to_string()
    } else {
        format!("{utc} UTC")
    };
    let epoch =
        hifitime::Epoch::from_gregorian_str(&with_scale).map_err(|e| ScenarioError::Type {
            key: "epoch.utc".into(),
            message: format!(
                "`{}` is not an ISO 8601 UTC date-time like 2002-01-01T03:50:00 ({e})",
                f.epoch.utc
            ),
        })?;
    if !(1980..=2100).contains(&epoch.year()) {
        return Err(range_err(
            "epoch.utc",
            &f.epoch.utc,
            "years 1980 ..= 2100 (analytic ephemerides)",
        ));
    }
    Ok(epoch)
}

/// Seconds to integer nanoseconds (rounded).
pub(crate) fn s_to_ns(s: f64) -> i64 {
    (s * NS_PER_S as f64).round() as i64
}

/// Julian date (UTC) of `epoch` split into a whole and a fractional part.
pub fn split_jd_utc(epoch: &hifitime::Epoch) -> (f64, f64) {
    let d = epoch.to_jde_utc_duration();
    let days = d.to_unit(hifitime::Unit::Day).floor();
    let frac = (d - hifitime::Unit::Day * days).to_unit(hifitime::Unit::Day);
    (days, frac)
}

/// TT − UTC at `epoch`, s (32.184 s + TAI − UTC).
pub fn tt_minus_utc_s(epoch: &hifitime::Epoch) -> f64 {
    32.184 + (epoch.to_tai_seconds() - epoch.to_utc_seconds())
}

/// Validate `[budget]`: 1 to 4 RPE windows and the PDE window, each from
/// one flight-software cycle to 1e5 s, and the PDE separation, at least
/// one PDE window, in (0, 100] orbits. An index whose window does not fit
/// in the run's steady state is reported empty (n = 0), not refused, so
/// that short runs keep working with the defaults.
pub(crate) fn budget(
    b: &crate::scenario::file::BudgetFile,
    t: &Times,
    orbit: &super::OrbitSi,
    cycle_ns: i64,
) -> Result<super::BudgetSi, ScenarioError> {
    use super::error::{check, range_err};
    let h = cycle_ns as f64 * 1e-9;
    let n_win = b.rpe_windows_s.len();
    let list = || {
        let v: Vec<String> = b.rpe_windows_s.iter().map(|w| short_number(*w)).collect();
        format!("[{}]", v.join(", "))
    };
    if n_win == 0 || n_win > crate::metrics::windowed::MAX_RPE_WINDOWS {
        return Err(range_err("budget.rpe_windows_s", list(), "1 to 4 windows"));
    }
    let cycles = |key: &str, w: f64| -> Result<usize, ScenarioError> {
        let w = check(key, w, h, 1e5)?;
        Ok(((w / h).round() as usize).max(1))
    };
    let mut rpe = Vec::with_capacity(n_win);
    for &w in &b.rpe_windows_s {
        let n = cycles("budget.rpe_windows_s", w)?;
        if rpe.contains(&n) {
            return Err(range_err(
                "budget.rpe_windows_s",
                list(),
                &format!(
                    "windows of different lengths: {} s is {n} cycles of {} ms, as an earlier one",
                    short_number(w),
                    short_number(cycle_ns as f64 * 1e-6)
                ),
            ));
        }
        rpe.push(n);
    }
    let pde_block = cycles("budget.pde_window_s", b.pde_window_s)?;
    let block_s = pde_block as f64 * h;
    let sep_s = check(
        "budget.pde_separation_orbits",
        b.pde_separation_orbits,
        block_s / orbit.nodal_period_s,
        100.0,
    )? * orbit.nodal_period_s;
    Ok(super::BudgetSi {
        windowed: false,
        rpe_windows_s: b.rpe_windows_s.clone(),
        cycles: crate::metrics::windowed::WindowCycles {
            rpe,
            pde_block,
            pde_lag_blocks: ((sep_s / block_s).round() as usize).max(1),
            max_cycles: ((t.duration_s / h).ceil() as usize) + 1,
        },
    })
}
