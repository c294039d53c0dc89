//! # Truth-side fault injection
//!
//! Hardware faults of the as-flown spacecraft, scheduled in simulation time
//! (keys `[faults]`, docs/model.md#faults). A fault changes what a truth
//! sensor puts on the bus or what an actuator does — never the flight
//! software: it sees only the bus messages that result. No `[faults]`
//! section: no [`Faults`] is built and the runner runs exactly the code it
//! ran before.
//!
//! | fault | model |
//! |---|---|
//! | earth-sensor head failed (`es_head_failed`), `"dead"` | from t₀ the head's chord is flagged invalid (its width and phase are 0: a dead detector produces no pulse) |
//! | earth-sensor head failed, `"stuck"` | from t₀ the head repeats the last chord it output before t₀, with the validity it had (a frozen output register); invalid if it had output none |
//! | sun sensor absent (`dss_absent`) | on [t₀, t₀ + T) the unit puts no message on the bus (powered off or its bus link lost) |
//! | gyro channel failed (`gyro_channel_failed`, six-channel layout), `"dead"` | from t₀ the channel outputs zero counts (no rate) |
//! | gyro channel failed, `"stuck"` | from t₀ the channel repeats its last count increment before t₀ (a frozen rate) |
//! | gyro channel failed, `"spiking"` | from t₀, one interval in every `spike_period_s` carries `spike_counts` extra counts (alternating in sign), the rest are sound |
//! | reaction wheel failed (`wheel_failed`), `"zero_torque"` | from t₀ the wheel's motor gives no torque; the truth's wheels have no bearing friction (ḣ = τ, docs/model.md#dynamics), so its momentum stays at its value at t₀: a wheel whose speed is stuck is the same fault here |
//!
//! The SPS outage is the receiver's own model (`sps.outages_s`,
//! [`crate::sensors::sps`]).
//!
//! Timing: a sensor fault acts on the samples taken at or after t₀; the
//! wheel fault on every attitude step that ends at or after t₀ (the runner's
//! events are at most one 32.768 ms cycle apart).
//!
//! Verified by the unit tests here and `crates/sim/tests/faults.rs`.

use nadir_interfaces::{
    EarthSensorOutput, GyroPacket, ScanChord, SunSensorAngles, WheelCommand, MAX_WHEELS,
};

/// How an earth-sensor head fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EsHeadFailure {
    /// Invalid from t₀.
    Dead,
    /// Repeats its last chord before t₀ (with its validity).
    Stuck,
}

/// One failed earth-sensor head (conical model).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EsHeadFault {
    /// Head index, 0 or 1.
    pub head: usize,
    /// Failure time, ns since the epoch.
    pub t_start_ns: i64,
    /// Failure mode.
    pub mode: EsHeadFailure,
}

/// The sun sensor absent from the bus over `[t_start_ns, t_end_ns)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DssAbsence {
    /// Start, ns since the epoch.
    pub t_start_ns: i64,
    /// End, ns since the epoch (exclusive).
    pub t_end_ns: i64,
}

/// How a gyro channel fails.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GyroChannelFailure {
    /// Zero counts from t₀.
    Dead,
    /// Its last count increment before t₀, repeated.
    Stuck,
    /// `counts` extra (alternating in sign) in one interval every `period_ns`.
    Spiking {
        /// Spike size, counts.
        counts: i32,
        /// Spike period, ns.
        period_ns: i64,
    },
}

/// One failed gyro channel (six-channel layout: channels 0–2 on the primary packet, 3–5 on
/// the redundant one).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GyroChannelFault {
    /// Channel, 0 … 5.
    pub channel: usize,
    /// Failure time, ns since the epoch.
    pub t_start_ns: i64,
    /// Failure mode.
    pub mode: GyroChannelFailure,
}

/// One failed reaction wheel: no motor torque from `t_start_ns`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WheelFault {
    /// Wheel index (0 … count − 1).
    pub wheel: usize,
    /// Failure time, ns since the epoch.
    pub t_start_ns: i64,
}

/// The faults of a run (each `None`: that fault is not injected).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultConfig {
    /// `[faults.es_head_failed]`.
    pub es_head: Option<EsHeadFault>,
    /// `[faults.dss_absent]`.
    pub dss_absent: Option<DssAbsence>,
    /// `[faults.wheel_failed]`.
    pub wheel: Option<WheelFault>,
    /// `[faults.gyro_channel_failed]`.
    pub gyro_channel: Option<GyroChannelFault>,
}

impl FaultConfig {
    /// No fault configured.
    pub fn is_empty(&self) -> bool {
        *self == FaultConfig::default()
    }
}

/// The fault injector of a run. No allocation.
#[derive(Clone, Copy, Debug)]
pub struct Faults {
    cfg: FaultConfig,
    /// The failed head's last chord before t₀ (stuck mode).
    held: Option<ScanChord>,
    /// The failed gyro channel's last count increment before t₀ (stuck mode).
    gyro_held: i32,
    /// The next spike's time and the number of spikes so far (spiking mode).
    next_spike: (i64, u32),
}

impl Faults {
    /// The injector for `cfg`.
    pub fn new(cfg: FaultConfig) -> Self {
        let next_spike = (cfg.gyro_channel.map_or(i64::MAX, |g| g.t_start_ns), 0);
        Self {
            cfg,
            held: None,
            gyro_held: 0,
            next_spike,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &FaultConfig {
        &self.cfg
    }

    /// The earth-sensor message as the faulty unit outputs it.
    pub fn earth_sensor(&mut self, mut msg: EarthSensorOutput) -> EarthSensorOutput {
        let (Some(f), EarthSensorOutput::Chords(c)) = (self.cfg.es_head, &mut msg) else {
            return msg;
        };
        let h = &mut c.heads[f.head];
        if c.t_ns < f.t_start_ns {
            self.held = Some(*h);
            return msg;
        }
        *h = match (f.mode, self.held) {
            (EsHeadFailure::Stuck, Some(held)) => held,
            (EsHeadFailure::Stuck, None) | (EsHeadFailure::Dead, _) => ScanChord::default(),
        };
        msg
    }

    /// The gyro packets as the faulty package outputs them (channels 0–2 in `a`, 3–5 in `b`).
    pub fn gyro(&mut self, a: &mut GyroPacket, b: Option<&mut GyroPacket>) {
        let Some(f) = self.cfg.gyro_channel else {
            return;
        };
        let pkt = match (f.channel, b) {
            (0..=2, _) => a,
            (3..=5, Some(b)) => b,
            _ => return,
        };
        let c = &mut pkt.delta_counts[f.channel % 3];
        if pkt.t_ns < f.t_start_ns {
            self.gyro_held = *c;
            return;
        }
        match f.mode {
            GyroChannelFailure::Dead => *c = 0,
            GyroChannelFailure::Stuck => *c = self.gyro_held,
            GyroChannelFailure::Spiking { counts, period_ns } => {
                let (next, n) = self.next_spike;
                if pkt.t_ns >= next {
                    let sign = if n % 2 == 0 { 1 } else { -1 };
                    *c = c.saturating_add(sign * counts);
                    self.next_spike = (next + period_ns.max(1), n + 1);
                }
            }
        }
    }

    /// The sun-sensor message, `None` while the unit is absent from the bus.
    pub fn sun_sensor(&self, msg: SunSensorAngles) -> Option<SunSensorAngles> {
        match self.cfg.dss_absent {
            Some(a) if (a.t_start_ns..a.t_end_ns).contains(&msg.t_ns) => None,
            _ => Some(msg),
        }
    }

    /// The torque the wheels apply over the step ending at `t_ns`.
    #[inline]
    pub fn wheel_torque(&self, t_ns: i64, mut applied: WheelCommand) -> WheelCommand {
        if let Some(w) = self.cfg.wheel {
            if t_ns >= w.t_start_ns && w.wheel < MAX_WHEELS {
                applied.torque_nm[w.wheel] = 0.0;
            }
        }
        applied
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nadir_interfaces::EarthSensorChords;

    fn chords(t_ns: i64, w: f64) -> EarthSensorOutput {
        let ch = ScanChord {
            width_rad: w,
            mid_phase_rad: 0.01 * w,
            valid: true,
        };
        EarthSensorOutput::Chords(EarthSensorChords {
            t_ns,
            heads: [ch, ch],
            n_heads: 2,
        })
    }

    fn head(m: EarthSensorOutput, i: usize) -> ScanChord {
        match m {
            EarthSensorOutput::Chords(c) => c.heads[i],
            _ => unreachable!(),
        }
    }

    #[test]
    fn a_dead_head_is_invalid_from_its_failure_time_and_the_other_is_untouched() {
        let mut f = Faults::new(FaultConfig {
            es_head: Some(EsHeadFault {
                head: 1,
                t_start_ns: 500,
                mode: EsHeadFailure::Dead,
            }),
            ..Default::default()
        });
        assert!(head(f.earth_sensor(chords(250, 1.7)), 1).valid);
        let m = f.earth_sensor(chords(500, 1.8));
        assert!(!head(m, 1).valid);
        assert_eq!(head(m, 0), head(chords(500, 1.8), 0));
    }

    #[test]
    fn a_stuck_head_repeats_its_last_chord() {
        let mut f = Faults::new(FaultConfig {
            es_head: Some(EsHeadFault {
                head: 0,
                t_start_ns: 500,
                mode: EsHeadFailure::Stuck,
            }),
            ..Default::default()
        });
        f.earth_sensor(chords(250, 1.7));
        for t in [500, 750, 1000] {
            assert_eq!(
                head(f.earth_sensor(chords(t, 1.9)), 0),
                head(chords(0, 1.7), 0)
            );
        }
    }

    #[test]
    fn the_sun_sensor_is_absent_only_inside_its_window() {
        let f = Faults::new(FaultConfig {
            dss_absent: Some(DssAbsence {
                t_start_ns: 10,
                t_end_ns: 20,
            }),
            ..Default::default()
        });
        let m = |t_ns| SunSensorAngles {
            t_ns,
            ..Default::default()
        };
        assert!(f.sun_sensor(m(9)).is_some());
        assert!(f.sun_sensor(m(10)).is_none() && f.sun_sensor(m(19)).is_none());
        assert!(f.sun_sensor(m(20)).is_some());
    }

    #[test]
    fn a_failed_wheel_applies_no_torque_from_its_failure_time() {
        let f = Faults::new(FaultConfig {
            wheel: Some(WheelFault {
                wheel: 2,
                t_start_ns: 100,
            }),
            ..Default::default()
        });
        let c = WheelCommand {
            torque_nm: [0.01, 0.02, 0.03, 0.04],
        };
        assert_eq!(f.wheel_torque(99, c), c);
        assert_eq!(f.wheel_torque(100, c).torque_nm, [0.01, 0.02, 0.0, 0.04]);
    }
}
