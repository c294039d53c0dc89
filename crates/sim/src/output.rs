//! Run outputs: the time-series column table (one definition, used by the
//! runner, the CSV writer, the figures and `docs/outputs.md`), events,
//! `summary.json`, and the atomic output directory.
//!
//! The output directory is written as a temporary sibling
//! (`.<name>.partial-<pid>`) and renamed into place only when every file has
//! been written, so a failed run leaves no output directory behind.
//!
//! Verified by `crates/sim/tests/outputs.rs` and the CLI tests in
//! `crates/cli/tests/cli.rs`.

use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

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
    MODE: "mode", "-", "control mode: 0 = direct-sensor control, 1 = filter in the loop";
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
/// |v| < 1e-4 or ≥ 1e15 (Rust's plain `{}` never uses an exponent).
pub fn write_f64<W: Write>(w: &mut W, v: f64) -> std::io::Result<()> {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        write!(w, "{v}")
    } else {
        write!(w, "{v:e}")
    }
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
    let sign = if t_ns < 0 { "-" } else { "" };
    let a = t_ns.unsigned_abs();
    let (s, ns) = (a / 1_000_000_000, a % 1_000_000_000);
    if ns == 0 {
        write!(w, "{sign}{s}")
    } else {
        let frac = format!("{ns:09}");
        write!(w, "{sign}{s}.{}", frac.trim_end_matches('0'))
    }
}

/// Preallocated, decimated time series.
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

    /// Write the CSV (header + rows; shortest round-trip float formatting).
    pub fn write_csv<W: Write>(&self, w: &mut W) -> std::io::Result<()> {
        let cols: Vec<usize> = (0..N_COLS).filter(|&i| self.written(i)).collect();
        let header: Vec<&str> = cols.iter().map(|&i| COLUMNS[i].name).collect();
        writeln!(w, "{}", header.join(","))?;
        for r in &self.rows {
            for (k, &i) in cols.iter().enumerate() {
                if k > 0 {
                    w.write_all(b",")?;
                }
                let v = r[i];
                if is_int_col(i) && v.is_finite() {
                    write!(w, "{}", v as i64)?;
                } else if i == Col::T as usize {
                    write_time_s(w, v)?;
                } else {
                    write_f64(w, v)?;
                }
            }
            w.write_all(b"\n")?;
        }
        Ok(())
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

/// Write `events.csv`.
pub fn write_events_csv<W: Write>(events: &[Event], w: &mut W) -> std::io::Result<()> {
    writeln!(w, "t_s,event,value")?;
    for e in events {
        write_time_ns(w, e.t_ns)?;
        write!(w, ",{},", e.kind.name())?;
        write_f64(w, e.value)?;
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// An output directory written atomically: files go to a temporary sibling,
/// which [`OutputDir::commit`] renames to the final path. Dropping it
/// uncommitted removes the temporary directory.
#[derive(Debug)]
pub struct OutputDir {
    final_path: PathBuf,
    tmp_path: PathBuf,
    committed: bool,
}

/// Output-directory errors.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The target exists and does not look like a nadir output directory.
    #[error("output directory `{0}` exists and is not a nadir output directory (no summary.json); refusing to replace it")]
    NotOurs(String),
    /// Filesystem error.
    #[error("cannot write `{path}`: {message}")]
    Io {
        /// Path.
        path: String,
        /// OS message.
        message: String,
    },
    /// Output format not available.
    #[error("{0}")]
    Unsupported(String),
}

fn io_err(p: &Path, e: std::io::Error) -> OutputError {
    OutputError::Io {
        path: p.display().to_string(),
        message: e.to_string(),
    }
}

impl OutputDir {
    /// Check the target and create the temporary sibling.
    pub fn create(final_path: &Path) -> Result<OutputDir, OutputError> {
        if final_path.exists() {
            let ours = final_path.join("summary.json").is_file()
                || std::fs::read_dir(final_path)
                    .map(|mut d| d.next().is_none())
                    .unwrap_or(false);
            if !ours {
                return Err(OutputError::NotOurs(final_path.display().to_string()));
            }
        }
        let name = final_path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "nadir-out".into());
        let parent = match final_path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(|e| io_err(&parent, e))?;
        let tmp_path = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if tmp_path.exists() {
            let _ = std::fs::remove_dir_all(&tmp_path);
        }
        std::fs::create_dir_all(tmp_path.join("figures")).map_err(|e| io_err(&tmp_path, e))?;
        Ok(OutputDir {
            final_path: final_path.to_path_buf(),
            tmp_path,
            committed: false,
        })
    }

    /// Path of a file inside the (temporary) directory.
    pub fn path(&self, rel: &str) -> PathBuf {
        self.tmp_path.join(rel)
    }

    /// Write a whole file.
    pub fn write(&self, rel: &str, bytes: &[u8]) -> Result<(), OutputError> {
        let p = self.path(rel);
        std::fs::write(&p, bytes).map_err(|e| io_err(&p, e))
    }

    /// Write through a buffered writer.
    pub fn write_with(
        &self,
        rel: &str,
        f: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
    ) -> Result<(), OutputError> {
        let p = self.path(rel);
        let file = std::fs::File::create(&p).map_err(|e| io_err(&p, e))?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
        f(&mut w).and_then(|_| w.flush()).map_err(|e| io_err(&p, e))
    }

    /// Rename into place (replacing a previous nadir output directory).
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        if self.final_path.exists() {
            std::fs::remove_dir_all(&self.final_path).map_err(|e| io_err(&self.final_path, e))?;
        }
        std::fs::rename(&self.tmp_path, &self.final_path)
            .map_err(|e| io_err(&self.final_path, e))?;
        self.committed = true;
        Ok(self.final_path.clone())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp_path);
        }
    }
}
