//! # nadir-fsw — the flight software
//!
//! The attitude reference and pointing control of the paper (§2.4–§3), as a
//! deterministic `step(inputs) -> outputs` per 32.768 ms cycle.
//!
//! Modules in pipeline order:
//! * [`gyro`] — counts → incremental angles; drift, scale-factor and
//!   misalignment correction with uplinked parameters (paper §2.4).
//! * [`sidereal`] — onboard Greenwich sidereal angle (flight copy, not truth's).
//! * [`orbit_frame`] — SPS fix → ECI r, v → `q_orbit_from_eci`, orbit rate
//!   (with the J2 yaw term), extrapolation between fixes, SPS-denied fallback.
//! * [`sun_ephemeris`] — onboard low-precision Sun direction.
//! * [`kf`] — the paper's 12-state Kalman filter (state layout, discrete
//!   model, Joseph-form sequential updates, gating, observability).
//! * [`control`] — attitude/rate feedback to the wheels, modes.
//! * [`fdir`] — fault detection, isolation and recovery: persistence on gated innovations,
//!   windowed NIS and bias tests, covariance health, re-initialisation, mode fallback, and
//!   the fault-injection port's commands.
//!
//! **Architecture invariant:** depends only on `nadir-geometry`,
//! `nadir-interfaces`, `nalgebra` (no default features) and `libm`;
//! `#![no_std]` without the `std` feature; no allocation, clock, RNG or I/O;
//! `step` never panics — it raises flags in its telemetry and keeps flying.
#![cfg_attr(not(feature = "std"), no_std)]

pub mod control;
pub mod earth_sensor;
pub mod fdir;
pub mod gyro;
pub mod gyro_redundancy;
pub mod kf;
pub mod orbit_frame;
pub mod sidereal;
pub mod sun_ephemeris;
pub mod telemetry;

pub use telemetry::{Mode, OrbitSource, Telemetry};

mod flight;
pub use flight::{FlightSoftware, SunSensorParams};

/// `√x`, correctly rounded (IEEE 754) either way, so the result is the same bits with and
/// without `std`: with `std` the compiler's square-root instruction, without it `libm`'s. (The
/// `libm` crate's x86 `sqrt` is inline-asm legacy-SSE `sqrtsd`; built with AVX enabled, e.g.
/// `-C target-cpu=x86-64-v3`, it stalls on the SSE/AVX transition: the default loop took 1.44 s
/// instead of 0.90 s. With this, such a build is 9 % faster than the default one, bit-identical.)
#[inline(always)]
pub(crate) fn sqrt(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sqrt()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sqrt(x)
    }
}

/// Test data for the unit tests: a xorshift64 stream (seeded) and its uniform draws in [−1, 1).
#[cfg(test)]
pub(crate) mod test_rng {
    /// The next xorshift64 state.
    pub(crate) fn next(st: &mut u64) -> u64 {
        *st ^= *st << 13;
        *st ^= *st >> 7;
        *st ^= *st << 17;
        *st
    }

    /// Uniform draws in [−1, 1) from the xorshift64 stream seeded with `seed`.
    pub(crate) fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || (next(&mut seed) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

use nadir_interfaces::WheelCommand;

/// Everything the flight software is configured with (SI units). Built once
/// by the ground (the runner) and validated by [`FlightSoftware::new`].
#[derive(Clone, Copy, Debug)]
pub struct FswParams {
    /// Julian date (UTC) of the onboard time origin, split into a whole part
    /// and a fraction for precision: `jd = epoch_jd_utc.0 + epoch_jd_utc.1`.
    pub epoch_jd_utc: (f64, f64),
    /// Gyro processing (uplinked calibration).
    pub gyro: gyro::GyroProcessingParams,
    /// Orbit frame from SPS.
    pub orbit: orbit_frame::OrbitFrameParams,
    /// Kalman filter tuning.
    pub filter: kf::FilterParams,
    /// Controller and mode logic.
    pub control: control::ControlParams,
    /// Sun-sensor mounting as the flight software knows it.
    pub sun_sensor: SunSensorParams,
    /// Conical-scan earth-sensor processing (used when the sensor sends chords).
    pub earth_sensor: earth_sensor::ConicalProcessingParams,
    /// TT − UTC for the onboard Sun ephemeris, s (64.184 s in 2002).
    pub tt_minus_utc_s: f64,
    /// Fault detection, isolation and recovery.
    pub fdir: fdir::FdirParams,
}

impl FswParams {
    /// The paper's Table 1 configuration for an onboard time origin at `epoch_jd_utc`.
    pub fn table1(epoch_jd_utc: (f64, f64)) -> Self {
        let omega0 = 2.0 * core::f64::consts::PI / 6080.929;
        let gyro = gyro::GyroProcessingParams::default();
        let orbit = orbit_frame::OrbitFrameParams {
            epoch_jd_utc,
            omega0_rad_s: omega0,
            ..Default::default()
        };
        FswParams {
            epoch_jd_utc,
            filter: kf::FilterParams::table1(omega0, gyro.interval_s),
            gyro,
            orbit,
            control: control::ControlParams::table1(),
            sun_sensor: SunSensorParams::default(),
            earth_sensor: earth_sensor::ConicalProcessingParams::default_two_head(),
            tt_minus_utc_s: 64.184,
            fdir: fdir::FdirParams::default(),
        }
    }
}

/// What one cycle produces.
#[derive(Clone, Copy, Debug, Default)]
pub struct FswOutputs {
    /// Wheel torque command, latched until the next cycle.
    pub wheel_command: WheelCommand,
    /// Telemetry of this cycle.
    pub telemetry: Telemetry,
}

/// Configuration errors raised by [`FlightSoftware::new`]; each names the
/// parameter, its value and the allowed range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FswConfigError {
    /// Parameter path, e.g. `"filter.es_noise_rad"`.
    pub field: &'static str,
    /// The rejected value.
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: &'static str,
}

impl FswConfigError {
    /// `Ok` when `v` is finite and > 0.
    pub fn positive(field: &'static str, v: f64) -> Result<(), FswConfigError> {
        Self::require(v > 0.0 && v.is_finite(), field, v, "finite and > 0")
    }

    /// `Ok` when `v` is finite and >= 0.
    pub fn non_negative(field: &'static str, v: f64) -> Result<(), FswConfigError> {
        Self::require(v >= 0.0 && v.is_finite(), field, v, "finite and >= 0")
    }

    /// `Ok` when `ok` holds, else the error naming `field`, `value` and the `allowed` range.
    pub fn require(
        ok: bool,
        field: &'static str,
        value: f64,
        allowed: &'static str,
    ) -> Result<(), FswConfigError> {
        if ok {
            Ok(())
        } else {
            Err(FswConfigError {
                field,
                value,
                allowed,
            })
        }
    }

    /// [`FswConfigError::require`] that also rejects a non-finite `value`: the one parameter
    /// check the modules use.
    pub fn check(
        field: &'static str,
        value: f64,
        ok: bool,
        allowed: &'static str,
    ) -> Result<(), FswConfigError> {
        Self::require(ok && value.is_finite(), field, value, allowed)
    }
}

impl core::fmt::Display for FswConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "flight-software parameter `{}` = {} is invalid (allowed: {})",
            self.field, self.value, self.allowed
        )
    }
}

#[cfg(feature = "std")]
impl std::error::Error for FswConfigError {}
