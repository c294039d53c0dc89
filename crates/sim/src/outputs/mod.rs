//! Run outputs: the time-series column table (one definition, used by the
//! runner, the CSV writer, the figures and `docs/outputs.md`), events and
//! their CSV writers. The output folder itself is [`crate::outputs::outdir`].
//!
//! The CSV files are written by [`CsvRowWriter`] and [`EventCsvWriter`], a
//! row / an event at a time; the stored-data writers
//! [`TimeSeries::write_csv`] and [`write_events_csv`] are the same writers
//! over a slice, so a streamed file and a stored one are the same bytes.
//! [`sink`] has the [`RecordSink`] the runner streams into (collect, tee,
//! files).
//!
//! Verified by `crates/sim/tests/outputs.rs` and the CLI tests in
//! `crates/cli/tests/cli.rs`.

use serde::Serialize;
use std::io::Write;

pub mod bars;
pub mod figures;
pub mod outdir;
pub mod parquet;
pub mod report;
pub mod sink;
pub use sink::{
    create_stream, create_stream_named, NamedFile, RecordSink, Recorded, Tee, STREAM_BUF,
};

/// Three significant digits, plain from 1e-3 up, else with an exponent
/// (the budget's terminal table and its figure's value labels).
pub fn sig3(x: f64) -> String {
    if !x.is_finite() {
        return "-".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    if x.abs() >= 1e-3 {
        let d = (2 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.d$}")
    } else {
        format!("{x:.2e}")
    }
}

/// One time-series column: name (with its unit), unit, description.
#[derive(Clone, Copy, Debug)]
pub struct ColumnDef {
    /// CSV header.
    pub name: &'static str,
    /// Unit ("-" for dimensionless, "0/1" for flags).
    pub unit: &'static str,
    /// What it is.
    pub description: &'static str,
}

macro_rules! columns {
    ($( $id:ident : $name:literal, $unit:literal, $desc:literal ;)*) => {
        /// Column indices into a [`Row`], in CSV order.
        #[allow(non_camel_case_types, missing_docs)]
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(usize)]
        pub enum Col { $($id,)* }
        /// Every column, in CSV order.
        pub const COLUMNS: &[ColumnDef] = &[ $(ColumnDef { name: $name, unit: $unit, description: $desc },)* ];
    };
}

columns! {
    T: "t_s", "s", "simulation time since the scenario epoch";
    MODE: "mode", "-", "control mode: 0 = direct-sensor control, 1 = filter in the loop, 2 = FDIR safe mode";
    R_X: "r_eci_x_m", "m", "true position, ECI x";
    R_Y: "r_eci_y_m", "m", "true position, ECI y";
    R_Z: "r_eci_z_m", "m", "true position, ECI z";
    V_X: "v_eci_x_m_s", "m/s", "true velocity, ECI x";
    V_Y: "v_eci_y_m_s", "m/s", "true velocity, ECI y";
    V_Z: "v_eci_z_m_s", "m/s", "true velocity, ECI z";
    SUN_X: "sun_eci_x", "-", "unit vector Earth → Sun, ECI x";
    SUN_Y: "sun_eci_y", "-", "unit vector Earth → Sun, ECI y";
    SUN_Z: "sun_eci_z", "-", "unit vector Earth → Sun, ECI z";
    ECLIPSE: "eclipse", "0/1", "1 when the spacecraft is in umbra or penumbra";
    LAT: "lat_deg", "deg", "geodetic latitude of the sub-satellite point (WGS-84)";
    LON: "lon_deg", "deg", "longitude of the sub-satellite point, (−180, 180]";
    ROLL_TRUE: "roll_true_deg", "deg", "true roll of the body w.r.t. the true orbit frame (= pointing error)";
    PITCH_TRUE: "pitch_true_deg", "deg", "true pitch w.r.t. the true orbit frame";
    YAW_TRUE: "yaw_true_deg", "deg", "true yaw w.r.t. the true orbit frame";
    ROLL_EST: "roll_est_deg", "deg", "filter estimate of roll (telemetry att_est)";
    PITCH_EST: "pitch_est_deg", "deg", "filter estimate of pitch";
    YAW_EST: "yaw_est_deg", "deg", "filter estimate of yaw";
    ROLL_ERR: "roll_err_deg", "deg", "estimation error, x: rotation vector of the rotation from the true to the estimated body, body axes (≈ est − true)";
    PITCH_ERR: "pitch_err_deg", "deg", "estimation error, y";
    YAW_ERR: "yaw_err_deg", "deg", "estimation error, z";
    RATE_X: "rate_x_deg_s", "deg/s", "true body rate w.r.t. the true orbit frame, body x (drift rate)";
    RATE_Y: "rate_y_deg_s", "deg/s", "true body rate w.r.t. the orbit frame, body y";
    RATE_Z: "rate_z_deg_s", "deg/s", "true body rate w.r.t. the orbit frame, body z";
    DRIFT_TRUE_X: "drift_true_x_deg_h", "deg/h", "true gyro drift the filter should estimate (true drift − uplinked compensation), x";
    DRIFT_TRUE_Y: "drift_true_y_deg_h", "deg/h", "true residual gyro drift, y";
    DRIFT_TRUE_Z: "drift_true_z_deg_h", "deg/h", "true residual gyro drift, z";
    DRIFT_EST_X: "drift_est_x_deg_h", "deg/h", "filter drift estimate, x";
    DRIFT_EST_Y: "drift_est_y_deg_h", "deg/h", "filter drift estimate, y";
    DRIFT_EST_Z: "drift_est_z_deg_h", "deg/h", "filter drift estimate, z";
    DRIFT_RES_X: "drift_residual_x_deg_h", "deg/h", "residual drift = estimate − truth, x";
    DRIFT_RES_Y: "drift_residual_y_deg_h", "deg/h", "residual drift, y";
    DRIFT_RES_Z: "drift_residual_z_deg_h", "deg/h", "residual drift, z";
    ES_ROLL_MEAS: "es_roll_meas_deg", "deg", "latest earth-sensor roll output (NaN before the first / when invalid)";
    ES_PITCH_MEAS: "es_pitch_meas_deg", "deg", "latest earth-sensor pitch output";
    ES_ROLL_SYS_TRUE: "es_roll_sys_true_deg", "deg", "true earth-sensor roll systematic error (model truth)";
    ES_ROLL_SYS_EST: "es_roll_sys_est_deg", "deg", "filter estimate of the roll systematic error";
    ES_PITCH_SYS_TRUE: "es_pitch_sys_true_deg", "deg", "true earth-sensor pitch systematic error";
    ES_PITCH_SYS_EST: "es_pitch_sys_est_deg", "deg", "filter estimate of the pitch systematic error";
    OR_VAR_TRUE: "orbit_rate_var_true_rad_s", "rad/s", "true pitch orbit-rate variation h/r² − ω0 (truth orbit, ω0 = 2π/nodal period)";
    OR_VAR_EST: "orbit_rate_var_est_rad_s", "rad/s", "filter estimate ω0E";
    OR_VAR_SPS: "orbit_rate_var_sps_rad_s", "rad/s", "pitch orbit-rate variation from SPS: −sps_orbit_rate_y − ω0";
    SPS_OR_X: "sps_orbit_rate_x_rad_s", "rad/s", "orbit-frame rate w.r.t. ECI from SPS, orbit x (telemetry)";
    SPS_OR_Y: "sps_orbit_rate_y_rad_s", "rad/s", "orbit-frame rate from SPS, orbit y (≈ −ω0)";
    SPS_OR_Z: "sps_orbit_rate_z_rad_s", "rad/s", "orbit-frame rate from SPS, orbit z (J2 term)";
    WHEEL_H_X: "wheel_h_x_nms", "N m s", "momentum of wheel 1 (roll axis)";
    WHEEL_H_Y: "wheel_h_y_nms", "N m s", "momentum of wheel 2 (pitch axis)";
    WHEEL_H_Z: "wheel_h_z_nms", "N m s", "momentum of wheel 3 (yaw axis)";
    WHEEL_H_S: "wheel_h_s_nms", "N m s", "momentum of wheel 4 (skew; only written when wheels.count = 4)";
    TAU_GG_X: "tau_gg_x_nm", "N m", "true gravity-gradient torque on the body, body x";
    TAU_GG_Y: "tau_gg_y_nm", "N m", "true gravity-gradient torque, body y";
    TAU_GG_Z: "tau_gg_z_nm", "N m", "true gravity-gradient torque, body z";
    TAU_DIST_X: "tau_dist_x_nm", "N m", "true disturbance torque on the body (constant + residual dipole + drag + solar pressure; 0 when all are off), body x";
    TAU_DIST_Y: "tau_dist_y_nm", "N m", "true disturbance torque, body y";
    TAU_DIST_Z: "tau_dist_z_nm", "N m", "true disturbance torque, body z";
    NEES: "nees", "-", "NEES of attitude + drift error (6 dof) at this row";
    ES_NIS: "es_nis", "-", "NIS of the latest earth-sensor update (2 dof)";
    DSS_NIS: "dss_nis", "-", "NIS of the latest sun-sensor update (1 dof as a yaw measurement, the default; 2 dof as two angles)";
    SIG_ROLL: "sigma_roll_deg", "deg", "filter 1σ, roll";
    SIG_PITCH: "sigma_pitch_deg", "deg", "filter 1σ, pitch";
    SIG_YAW: "sigma_yaw_deg", "deg", "filter 1σ, yaw";
    SIG_DRIFT_X: "sigma_drift_x_deg_h", "deg/h", "filter 1σ, drift x";
    SIG_DRIFT_Y: "sigma_drift_y_deg_h", "deg/h", "filter 1σ, drift y";
    SIG_DRIFT_Z: "sigma_drift_z_deg_h", "deg/h", "filter 1σ, drift z";
    SIG_W0E: "sigma_omega0e_rad_s", "rad/s", "filter 1σ, ω0E";
    SIG_W0E_DOT: "sigma_omega0e_dot_rad_s2", "rad/s²", "filter 1σ, dω0E/dt";
    SIG_ES_ROLL: "sigma_es_roll_sys_deg", "deg", "filter 1σ, ES roll systematic error";
    SIG_ES_ROLL_DOT: "sigma_es_roll_sys_rate_deg_s", "deg/s", "filter 1σ, its rate";
    SIG_ES_PITCH: "sigma_es_pitch_sys_deg", "deg", "filter 1σ, ES pitch systematic error";
    SIG_ES_PITCH_DOT: "sigma_es_pitch_sys_rate_deg_s", "deg/s", "filter 1σ, its rate";
}

/// Number of columns.
pub const N_COLS: usize = COLUMNS.len();

/// One time-series row.
pub type Row = [f64; N_COLS];

/// Columns written as integers.
fn is_int_col(i: usize) -> bool {
    i == Col::MODE as usize || i == Col::ECLIPSE as usize
}

/// Write a float: shortest round-trip decimal, in scientific notation when
/// |v| < 1e-4 or ≥ 1e15 (Rust's plain `{}` never uses an exponent). The same
/// text as `format!("{v}")` / `format!("{v:e}")` except in an exact tie
/// between two shortest decimals (last digit even here, rounded up there;
/// both round-trip; test `write_f64_matches_core_fmt`), from [`fmt_f64`].
pub fn write_f64<W: Write>(w: &mut W, v: f64) -> std::io::Result<()> {
    let mut buf = [0u8; F64_BUF];
    let n = fmt_f64(v, &mut buf);
    w.write_all(&buf[..n])
}

/// Room for any [`fmt_f64`] output (the longest is a 17-digit mantissa with
/// sign, point and a 4-character exponent, or `0.0000` plus 17 digits).
pub const F64_BUF: usize = 32;

/// [`write_f64`] into a stack buffer, returning the length. The digits are
/// `ryu`'s (shortest round-trip, the closer decimal when several: core's
/// Grisu/Dragon digits but for exact ties, at a fraction of the instructions
/// of the whole `fmt::write` path); this function only re-lays them out as `{}` / `{:e}`
/// would: `0.000123`, `12.5`, `7200000`, `1.5e-18`, `1e20`. Zero, NaN and
/// infinities go through `core::fmt` (rare).
pub fn fmt_f64(v: f64, out: &mut [u8; F64_BUF]) -> usize {
    if v == 0.0 || !v.is_finite() {
        let mut c = std::io::Cursor::new(&mut out[..]);
        let _ = write!(c, "{v}");
        return c.position() as usize;
    }
    let mut rb = ryu::Buffer::new();
    let s = rb.format_finite(v).as_bytes();
    // ryu writes plain decimals for 1e-5 ≤ |v| < 1e16 ("123.0" for
    // integers) and otherwise `d.ddde±x`, core's `{:e}` layout; only the
    // decades [1e-5, 1e-4) and [1e15, 1e16) need re-laying out below. (A
    // double below 1e-4 cannot print as ≥ 1e-4, the shortest decimal lying
    // in its own rounding interval; likewise at 1e-5, 1e15, 1e16.)
    let a = v.abs();
    if (1e-4..1e15).contains(&a) {
        let n = if s.ends_with(b".0") {
            s.len() - 2
        } else {
            s.len()
        };
        out[..n].copy_from_slice(&s[..n]);
        return n;
    }
    if !(1e-5..1e16).contains(&a) {
        out[..s.len()].copy_from_slice(s);
        return s.len();
    }
    // Decompose ryu's text ("-123.45", "0.00123", "1.5e-7", "1e30") into the
    // significant digits d1…dn and kk with v = 0.d1…dn · 10^kk.
    let (neg, s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, s),
    };
    let (mant, e10) = match s.iter().position(|&c| c == b'e') {
        Some(i) => {
            let (m, e) = (&s[..i], &s[i + 1..]);
            let (eneg, e) = match e.split_first() {
                Some((b'-', rest)) => (true, rest),
                _ => (false, e),
            };
            let mag = e.iter().fold(0i32, |a, &c| a * 10 + (c - b'0') as i32);
            (m, if eneg { -mag } else { mag })
        }
        None => (s, 0),
    };
    // Digits before the point (all of them when there is none); leading
    // zeros ("0.00123") are significant-digit shifts: each lowers kk by one.
    let int_len = mant.iter().position(|&c| c == b'.').unwrap_or(mant.len()) as i32;
    let mut digits = [0u8; 24];
    let mut n = 0usize;
    let mut leading_zeros = 0i32;
    for &c in mant {
        if c == b'.' {
            continue;
        }
        if n == 0 && c == b'0' {
            leading_zeros += 1;
        } else {
            digits[n] = c;
            n += 1;
        }
    }
    while n > 1 && digits[n - 1] == b'0' {
        n -= 1;
    }
    let kk = int_len - leading_zeros + e10;
    let mut k = 0usize;
    let mut put = |c: u8| {
        out[k] = c;
        k += 1;
    };
    if neg {
        put(b'-');
    }
    if (1e-4..1e15).contains(&a) {
        if kk <= 0 {
            put(b'0');
            put(b'.');
            for _ in 0..(-kk) {
                put(b'0');
            }
            for &d in &digits[..n] {
                put(d);
            }
        } else {
            let kk = kk as usize;
            for (i, &d) in digits[..n].iter().enumerate() {
                if i == kk {
                    put(b'.');
                }
                put(d);
            }
            for _ in n..kk {
                put(b'0');
            }
        }
    } else {
        put(digits[0]);
        if n > 1 {
            put(b'.');
            for &d in &digits[1..n] {
                put(d);
            }
        }
        put(b'e');
        let mut e = kk - 1;
        if e < 0 {
            put(b'-');
            e = -e;
        }
        let e = e as u32;
        if e >= 100 {
            put(b'0' + (e / 100) as u8);
        }
        if e >= 10 {
            put(b'0' + (e / 10 % 10) as u8);
        }
        put(b'0' + (e % 10) as u8);
    }
    k
}

/// Write a time in seconds rounded to the nanosecond, without trailing zeros.
pub fn write_time_s<W: Write>(w: &mut W, t_s: f64) -> std::io::Result<()> {
    if !t_s.is_finite() {
        return write!(w, "{t_s}");
    }
    write_time_ns(w, (t_s * 1e9).round() as i64)
}

/// Write integer nanoseconds as seconds (exact decimal, no trailing zeros).
pub fn write_time_ns<W: Write>(w: &mut W, t_ns: i64) -> std::io::Result<()> {
    let mut buf = [0u8; 32];
    let n = fmt_time_ns(t_ns, &mut buf);
    w.write_all(&buf[..n])
}

/// [`write_time_ns`] into a stack buffer (no allocation), returning the length.
fn fmt_time_ns(t_ns: i64, out: &mut [u8; 32]) -> usize {
    let a = t_ns.unsigned_abs();
    let (s, mut ns) = (a / 1_000_000_000, a % 1_000_000_000);
    let mut k = 0;
    if t_ns < 0 {
        out[0] = b'-';
        k = 1;
    }
    k += fmt_u64(s, &mut out[k..]);
    if ns != 0 {
        out[k] = b'.';
        k += 1;
        let mut width = 9;
        while ns % 10 == 0 {
            ns /= 10;
            width -= 1;
        }
        for i in (0..width).rev() {
            out[k + i] = b'0' + (ns % 10) as u8;
            ns /= 10;
        }
        k += width;
    }
    k
}

/// Decimal digits of `v` into `out` (≤ 20 bytes), returning the length.
fn fmt_u64(mut v: u64, out: &mut [u8]) -> usize {
    let mut tmp = [0u8; 20];
    let mut i = tmp.len();
    loop {
        i -= 1;
        tmp[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    let n = tmp.len() - i;
    out[..n].copy_from_slice(&tmp[i..]);
    n
}

/// Time-series rows in memory (a [`Recorded`] run, or the figures' decimated copy).
#[derive(Clone, Debug, Default)]
pub struct TimeSeries {
    /// Rows in time order.
    pub rows: Vec<Row>,
    /// Number of wheels (wheel columns beyond it are not written).
    pub n_wheels: usize,
}

impl TimeSeries {
    /// With room for `capacity` rows.
    pub fn with_capacity(capacity: usize, n_wheels: usize) -> Self {
        TimeSeries {
            rows: Vec::with_capacity(capacity),
            n_wheels,
        }
    }

    /// Whether column `i` is written for this run.
    pub fn written(&self, i: usize) -> bool {
        let w0 = Col::WHEEL_H_X as usize;
        !(w0..w0 + 4).contains(&i) || i - w0 < self.n_wheels
    }

    /// Column values (copied).
    pub fn column(&self, c: Col) -> Vec<f64> {
        self.rows.iter().map(|r| r[c as usize]).collect()
    }

    /// Write the CSV (header + rows; shortest round-trip float formatting,
    /// [`write_f64`]) through a [`CsvRowWriter`], the one row formatter of
    /// both this and the streamed `timeseries.csv`.
    pub fn write_csv<W: Write>(&self, w: &mut W) -> std::io::Result<()> {
        let mut csv = CsvRowWriter::new(w, self.n_wheels)?;
        for r in &self.rows {
            csv.write_row(r)?;
        }
        Ok(())
    }
}

/// Writes `timeseries.csv` a row at a time: the header when created, then
/// one line per [`Self::write_row`]. Each row is formatted into one reused
/// line buffer and handed to the writer in one `write_all` (no allocation
/// per row or value). [`TimeSeries::write_csv`] is this writer over the
/// stored rows, so the streamed and the stored file are the same bytes.
#[derive(Debug)]
pub struct CsvRowWriter<W: Write> {
    w: W,
    /// The columns written (the wheel columns of the wheels that exist).
    cols: Vec<usize>,
    line: Vec<u8>,
}

impl<W: Write> CsvRowWriter<W> {
    /// Write the header for a run with `n_wheels` wheels.
    pub fn new(mut w: W, n_wheels: usize) -> std::io::Result<Self> {
        let probe = TimeSeries {
            rows: Vec::new(),
            n_wheels,
        };
        let cols: Vec<usize> = (0..N_COLS).filter(|&i| probe.written(i)).collect();
        let header: Vec<&str> = cols.iter().map(|&i| COLUMNS[i].name).collect();
        writeln!(w, "{}", header.join(","))?;
        let line = Vec::with_capacity(cols.len() * (F64_BUF + 1) + 1);
        Ok(CsvRowWriter { w, cols, line })
    }

    /// Write one row: integers for `mode` and `eclipse`, `t_s` exact to
    /// the nanosecond, every other value by [`fmt_f64`].
    pub fn write_row(&mut self, r: &Row) -> std::io::Result<()> {
        let line = &mut self.line;
        line.clear();
        let mut num = [0u8; F64_BUF];
        let mut tbuf = [0u8; 32];
        for (k, &i) in self.cols.iter().enumerate() {
            if k > 0 {
                line.push(b',');
            }
            let v = r[i];
            if is_int_col(i) && v.is_finite() {
                let x = v as i64;
                if x < 0 {
                    line.push(b'-');
                }
                let n = fmt_u64(x.unsigned_abs(), &mut tbuf);
                line.extend_from_slice(&tbuf[..n]);
            } else if i == Col::T as usize && v.is_finite() {
                let n = fmt_time_ns((v * 1e9).round() as i64, &mut tbuf);
                line.extend_from_slice(&tbuf[..n]);
            } else {
                let n = fmt_f64(v, &mut num);
                line.extend_from_slice(&num[..n]);
            }
        }
        line.push(b'\n');
        self.w.write_all(line)
    }

    /// Flush the writer.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}

/// Kinds of logged event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Entered umbra/penumbra.
    EclipseEntry,
    /// Left it.
    EclipseExit,
    /// The filter applied a sun-sensor (yaw) update.
    DssUpdate,
    /// The control mode changed.
    ModeChange,
    /// A scheduled SPS outage began.
    SpsOutageStart,
    /// It ended.
    SpsOutageEnd,
    /// An earth-sensor sample was rejected by the filter's gate.
    EsGated,
    /// A sun-sensor sample was rejected by the filter's gate.
    DssGated,
    /// The filter repaired its covariance.
    CovarianceReset,
    /// FDIR raised an alarm (value: its bit index, `nadir_fsw::fdir::alarm::NAMES`).
    FdirAlarm,
    /// FDIR cleared an alarm (value: its bit index).
    FdirAlarmCleared,
    /// FDIR re-initialised the filter from the sensors.
    FdirFilterReinit,
    /// A fault-injection command was executed (value: its code).
    FdirInjection,
    /// The six-channel gyro's parity test isolated a channel (value: the channel).
    GyroChannelIsolated,
    /// Its parity test found a fault it cannot isolate (four channels left).
    GyroParityAlarm,
    /// That alarm cleared.
    GyroParityAlarmCleared,
    /// The controller's tachometer monitor declared a wheel failed (value: its index).
    FdirWheelFailed,
}

impl EventKind {
    /// Name written in `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::EclipseEntry => "eclipse_entry",
            EventKind::EclipseExit => "eclipse_exit",
            EventKind::DssUpdate => "dss_update",
            EventKind::ModeChange => "mode_change",
            EventKind::SpsOutageStart => "sps_outage_start",
            EventKind::SpsOutageEnd => "sps_outage_end",
            EventKind::EsGated => "es_gated",
            EventKind::DssGated => "dss_gated",
            EventKind::CovarianceReset => "covariance_reset",
            EventKind::FdirAlarm => "fdir_alarm",
            EventKind::FdirAlarmCleared => "fdir_alarm_cleared",
            EventKind::FdirFilterReinit => "fdir_filter_reinit",
            EventKind::FdirInjection => "fdir_injection",
            EventKind::GyroChannelIsolated => "gyro_channel_isolated",
            EventKind::GyroParityAlarm => "gyro_parity_alarm",
            EventKind::GyroParityAlarmCleared => "gyro_parity_alarm_cleared",
            EventKind::FdirWheelFailed => "fdir_wheel_failed",
        }
    }
}

/// One event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    /// Time, ns since epoch.
    pub t_ns: i64,
    /// What happened.
    pub kind: EventKind,
    /// A value that goes with it (mode code, NIS, …; NaN when none).
    pub value: f64,
}

/// Write `events.csv` (through an [`EventCsvWriter`]).
pub fn write_events_csv<W: Write>(events: &[Event], w: &mut W) -> std::io::Result<()> {
    let mut csv = EventCsvWriter::new(w)?;
    for e in events {
        csv.write_event(e)?;
    }
    Ok(())
}

/// Writes `events.csv` an event at a time: the header when created, then
/// `t_s,event,value` per event ([`write_events_csv`] is this writer over a
/// slice, so the streamed and the stored file are the same bytes).
#[derive(Debug)]
pub struct EventCsvWriter<W: Write> {
    w: W,
}

impl<W: Write> EventCsvWriter<W> {
    /// Write the header.
    pub fn new(mut w: W) -> std::io::Result<Self> {
        writeln!(w, "t_s,event,value")?;
        Ok(EventCsvWriter { w })
    }

    /// Write one event.
    pub fn write_event(&mut self, e: &Event) -> std::io::Result<()> {
        write_time_ns(&mut self.w, e.t_ns)?;
        write!(self.w, ",{},", e.kind.name())?;
        write_f64(&mut self.w, e.value)?;
        self.w.write_all(b"\n")
    }

    /// Flush the writer.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.w.flush()
    }
}
