//! Fuzz-target bodies (`fuzz/fuzz_targets/*.rs` are one-line wrappers), shared with the
//! stable-toolchain test that replays the committed corpus (`crates/sim/tests/fuzz_corpus.rs`).
//! Not an API: each function decodes arbitrary bytes, exercises the code and panics on a
//! broken invariant. See `docs/fuzzing.md`.
//!
//! * [`scenario`]: TOML text and `--set` overrides through [`crate::scenario::build`].
//! * [`fsw_bus`]: arbitrary bus packets through [`nadir_fsw::FlightSoftware::step`] cycles,
//!   from a fresh and from warmed-up flight software.

use crate::run as runner;
use crate::scenario::{self, Scenario};
use nadir_fsw::{FlightSoftware, FswOutputs};
use nadir_interfaces::{
    EarthSensorAngles, EarthSensorChords, EarthSensorOutput, FswInputs, GyroPacket, ScanChord,
    SpsFix, SunSensorAngles, WheelTach,
};
use std::sync::OnceLock;

/// Largest accepted length of a scenario error's message, in characters.
pub const MAX_ERROR_CHARS: usize = 4096;

/// Separator between the TOML text and the `--set` arguments in a [`scenario`] input (never
/// part of UTF-8 text).
pub const SEPARATOR: u8 = 0xFF;

/// At most this many `--set` arguments are taken from a [`scenario`] input.
const MAX_OVERRIDES: usize = 8;

// ---------------------------------------------------------------------------
// Target `scenario`.
// ---------------------------------------------------------------------------

/// Fuzz target `scenario`: the bytes up to the first [`SEPARATOR`] are the TOML text (invalid
/// UTF-8 replaced), each later chunk one `--set` argument. Asserts: no panic; an error's message
/// is at most [`MAX_ERROR_CHARS`] characters; an accepted scenario has finite numbers, positive
/// periods, and its effective TOML builds again to the same scenario text.
pub fn scenario(data: &[u8]) {
    let mut chunks = data.split(|b| *b == SEPARATOR);
    let text = String::from_utf8_lossy(chunks.next().unwrap_or_default());
    let overrides: Vec<String> = chunks
        .take(MAX_OVERRIDES)
        .map(|c| String::from_utf8_lossy(c).into_owned())
        .collect();
    match scenario::build(Some((&text, "fuzz.toml")), &overrides) {
        Err(e) => check_error(&e),
        Ok(scn) => {
            check_scenario(&scn);
            // The effective scenario (what `nadir scenario` prints and `summary.json` records)
            // must build again, to itself.
            match scenario::build(Some((&scn.effective_toml, "effective.toml")), &[]) {
                Ok(again) => assert_eq!(
                    again.effective_toml, scn.effective_toml,
                    "the effective scenario does not rebuild to itself"
                ),
                Err(e) => panic!("the effective scenario does not build again: {e}"),
            }
        }
    }
}

fn check_error(e: &scenario::ScenarioError) {
    let msg = e.to_string();
    let n = msg.chars().count();
    assert!(
        n <= MAX_ERROR_CHARS,
        "error message of {n} characters (limit {MAX_ERROR_CHARS}): {}…",
        msg.chars().take(300).collect::<String>()
    );
}

fn finite(what: &str, v: &[f64]) {
    assert!(v.iter().all(|x| x.is_finite()), "{what}: {v:?} not finite");
}

/// What an accepted scenario must satisfy (the runner relies on it).
fn check_scenario(s: &Scenario) {
    assert!(s.duration_ns > 0, "duration {} ns", s.duration_ns);
    assert!(
        s.output_interval_ns > 0,
        "interval {}",
        s.output_interval_ns
    );
    assert!((0..s.duration_ns).contains(&s.steady_state_start_ns));
    let (o, el) = (&s.orbit, &s.orbit.elements);
    finite(
        "orbit",
        &[
            el.a_m,
            el.e,
            el.i_rad,
            el.raan_rad,
            el.argp_rad,
            el.mean_anomaly_rad,
            o.nodal_period_s,
        ],
    );
    assert!(el.a_m > 0.0 && o.nodal_period_s > 0.0);
    let sc = &s.spacecraft;
    finite("inertia", &sc.inertia_kg_m2);
    finite("initial attitude", &sc.initial_attitude_rad);
    finite("initial rate", &sc.initial_rate_body_wrt_orbit_rad_s);
    let w = &s.wheels;
    finite("wheels", &[w.h_max_nms, w.torque_max_nm]);
    finite("wheel momenta", &w.initial_h_nms);
    let g = &s.gyro;
    assert!(g.period_ns > 0, "gyro period {}", g.period_ns);
    finite("gyro", &[g.quantization_rad, g.max_rate_rad_s]);
    finite("gyro scale factor", &g.scale_factor);
    finite("gyro misalignment", &g.misalignment_rad);
    finite("gyro drift", &g.fixed_drift_rad_s);
    let es = &s.earth_sensor;
    assert!(es.period_ns > 0, "earth-sensor period {}", es.period_ns);
    finite("earth-sensor noise", &es.noise_sigma_rad);
    finite("earth-sensor", &[es.orbit_period_s, es.lock_range_rad]);
    for a in &es.systematic {
        finite(
            "earth-sensor systematic",
            &[
                a.amp_2w0_rad,
                a.phase_2w0_rad,
                a.amp_1w0_rad,
                a.phase_1w0_rad,
                a.bias_rad,
            ],
        );
    }
    for gl in &es.glitches {
        finite("glitch", &[gl.t_start_s, gl.t_end_s]);
        finite("glitch offset", &gl.offset_rad);
    }
    if let Some(c) = &s.conical_earth_sensor {
        assert!(c.period_ns > 0, "conical period {}", c.period_ns);
    }
    let ss = &s.sun_sensor;
    assert!(ss.period_ns > 0, "sun-sensor period {}", ss.period_ns);
    finite(
        "sun sensor",
        &[ss.fov_half_angle_rad, ss.noise_sigma_rad, ss.lsb_rad],
    );
    let sp = &s.sps;
    assert!(sp.period_ns > 0, "SPS period {}", sp.period_ns);
    assert!(sp.latency_ns >= 0, "SPS latency {}", sp.latency_ns);
    finite("SPS", &[sp.position_noise_m, sp.velocity_noise_m_s]);
    for w in &sp.outages_s {
        finite("SPS outage", w);
    }
    finite("control", &[s.control.filter_in_loop_after_s]);
    // The flight software's and the world's parameters: numbers only (no NaN anywhere; an
    // infinity only where a parameter means "no limit", which the Debug text would show).
    for (what, text) in [
        ("flight-software parameters", format!("{:?}", s.fsw)),
        ("world", format!("{:?}", s.world)),
    ] {
        assert!(!text.contains("NaN"), "{what} hold a NaN: {text}");
    }
}

// ---------------------------------------------------------------------------
// Target `fsw_bus`.
// ---------------------------------------------------------------------------

/// A flight-software state to start cycles from, with the nominal bus messages that followed
/// it in its closed-loop run (the base the decoded cycles mutate).
struct Base {
    name: &'static str,
    fsw: FlightSoftware,
    /// Nominal inputs of the cycles after the snapshot.
    nominal: Vec<FswInputs>,
    /// One nominal message of each kind (from the run), used when a cycle adds a message its
    /// nominal cycle does not have.
    gyro: GyroPacket,
    es: EarthSensorOutput,
    dss: SunSensorAngles,
    sps: SpsFix,
    wheels: WheelTach,
    /// Torque limit per wheel, N m.
    torque_max_nm: f64,
}

/// Nominal cycles kept after each snapshot.
const CONTINUATION: usize = 128;

/// Most decoded cycles per input.
const MAX_CYCLES: usize = 64;

/// Nominal cycles run after the decoded ones (does the flight software keep flying?).
const TAIL_CYCLES: usize = 4;

fn bases() -> &'static [Base] {
    static BASES: OnceLock<Vec<Base>> = OnceLock::new();
    BASES.get_or_init(build_bases)
}

/// Closed-loop runs of 0.3 orbit (≈ 1800 s; handover at 900 s, blended over 300 s) of the
/// paper's scenario with an SPS outage over 1200–1350 s, of the conical earth sensor and
/// without orbit-rate compensation; each run's bus is replayed into a fresh flight software
/// and snapshots taken at a few times (fresh, direct-sensor mode, blend, SPS denied,
/// filter in the loop with Sun-sensor samples).
fn build_bases() -> Vec<Base> {
    let common = [
        "duration.orbits=0.3",
        "control.filter_in_loop_after_s=900",
        "control.handover_blend_s=300",
        "output.steady_state_start_s=0",
        "sps.outages_s=[[1200.0, 1350.0]]",
    ];
    // (extra --set, [(snapshot name, time s)]) per run.
    type Run = (&'static [&'static str], &'static [(&'static str, i64)]);
    let runs: [Run; 3] = [
        (
            &[],
            &[
                ("paper fresh", 0),
                ("paper 300 s (direct)", 300),
                ("paper 1000 s (blend)", 1000),
                ("paper 1300 s (SPS denied)", 1300),
                ("paper 1500 s (filter, DSS)", 1500),
            ],
        ),
        (
            &["earth_sensor.model=conical"],
            &[
                ("conical fresh", 0),
                ("conical 300 s", 300),
                ("conical 1500 s", 1500),
            ],
        ),
        (
            &["control.orbit_rate_compensation=false"],
            &[
                ("no compensation 300 s", 300),
                ("no compensation 1500 s", 1500),
            ],
        ),
    ];
    let mut out = Vec::new();
    for (extra, snaps) in runs {
        let sets: Vec<String> = common
            .iter()
            .chain(extra.iter())
            .map(|s| s.to_string())
            .collect();
        let scn =
            crate::run::ground::prepare(&scenario::build(None, &sets).expect("fuzz base scenario"))
                .expect("fuzz base ground stage");
        let mut bus: Vec<FswInputs> = Vec::new();
        runner::run_observed(&scn, false, &mut runner::quiet, &mut |inp, _| {
            bus.push(*inp)
        })
        .expect("fuzz base run");
        let first = |f: &dyn Fn(&FswInputs) -> bool| bus.iter().find(|b| f(b)).copied();
        let gyro = first(&|b| b.gyro.is_some()).and_then(|b| b.gyro).unwrap();
        let es = first(&|b| b.earth_sensor.is_some())
            .and_then(|b| b.earth_sensor)
            .unwrap();
        let dss = first(&|b| b.sun_sensor.is_some())
            .and_then(|b| b.sun_sensor)
            .unwrap();
        let sps = first(&|b| b.sps.is_some()).and_then(|b| b.sps).unwrap();
        let wheels = first(&|b| b.wheels.is_some())
            .and_then(|b| b.wheels)
            .unwrap();
        let mut fsw = FlightSoftware::new(scn.fsw).expect("fuzz base flight software");
        let mut k = 0;
        for &(name, t_s) in snaps {
            let t_ns = t_s * 1_000_000_000;
            while k < bus.len() && bus[k].t_ns < t_ns {
                fsw.step(&bus[k]);
                k += 1;
            }
            out.push(Base {
                name,
                fsw: fsw.clone(),
                nominal: bus[k..(k + CONTINUATION).min(bus.len())].to_vec(),
                gyro,
                es,
                dss,
                sps,
                wheels,
                torque_max_nm: scn.fsw.control.wheel_torque_max_nm,
            });
        }
    }
    out
}

/// The names of the [`fsw_bus`] start states, in selector order.
pub fn fsw_bus_base_names() -> Vec<&'static str> {
    bases().iter().map(|b| b.name).collect()
}

/// Reads the fuzz input; once it is exhausted every read gives `None` (the nominal value).
struct Reader<'a> {
    data: &'a [u8],
}

impl Reader<'_> {
    fn byte(&mut self) -> Option<u8> {
        let (b, rest) = self.data.split_first()?;
        self.data = rest;
        Some(*b)
    }

    fn array<const N: usize>(&mut self) -> [u8; N] {
        let mut a = [0u8; N];
        for x in a.iter_mut() {
            *x = self.byte().unwrap_or(0);
        }
        a
    }

    fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// A float field: nominal (half of the tags), raw bits, a special value, nominal plus a
    /// delta of any scale, or nominal with one bit flipped.
    fn f64(&mut self, nominal: f64) -> f64 {
        const SPECIAL: [f64; 16] = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            1.0,
            -1.0,
            1e300,
            -1e300,
            core::f64::consts::PI,
        ];
        let Some(tag) = self.byte() else {
            return nominal;
        };
        match tag % 8 {
            0..=3 => nominal,
            4 => f64::from_bits(u64::from_le_bytes(self.array())),
            5 => SPECIAL[usize::from(tag >> 4)],
            6 => {
                let [a, b, e] = self.array();
                let m = f64::from(i16::from_le_bytes([a, b])) / 32768.0;
                nominal + m * 10f64.powi(i32::from(e % 40) - 20)
            }
            _ => f64::from_bits(nominal.to_bits() ^ (1u64 << (tag >> 2))),
        }
    }

    /// A time tag: nominal, raw, a special value, nominal plus a delta (ns or whole cycles).
    fn i64(&mut self, nominal: i64) -> i64 {
        const SPECIAL: [i64; 8] = [
            i64::MIN,
            i64::MAX,
            0,
            -1,
            1,
            i64::MIN + 1,
            i64::MAX - 1,
            -32_768_000,
        ];
        let Some(tag) = self.byte() else {
            return nominal;
        };
        match tag % 8 {
            0..=3 => nominal,
            4 => i64::from_le_bytes(self.array()),
            5 => SPECIAL[usize::from(tag >> 5)],
            6 => nominal.wrapping_add(i64::from(i32::from_le_bytes(self.array()))),
            _ => nominal.wrapping_add(i64::from(i8::from_le_bytes(self.array())) * 32_768_000),
        }
    }

    /// A count: nominal, raw, a special value, nominal plus a small delta.
    fn i32(&mut self, nominal: i32) -> i32 {
        const SPECIAL: [i32; 4] = [i32::MIN, i32::MAX, 0, -1];
        let Some(tag) = self.byte() else {
            return nominal;
        };
        match tag % 8 {
            0..=3 => nominal,
            4 => i32::from_le_bytes(self.array()),
            5 => SPECIAL[usize::from(tag >> 6)],
            _ => nominal.wrapping_add(i32::from(i8::from_le_bytes(self.array()))),
        }
    }

    /// A flag: nominal, false or true.
    fn flag(&mut self, nominal: bool) -> bool {
        match self.byte().map(|t| t % 4) {
            Some(2) => false,
            Some(3) => true,
            _ => nominal,
        }
    }

    /// A message's presence: 0 as nominal, 1 absent, 2–3 present (`template` if the nominal
    /// cycle has none).
    fn presence<T: Copy>(&mut self, code: u8, nominal: Option<T>, template: T) -> Option<T> {
        match code & 3 {
            0 => nominal,
            1 => None,
            _ => Some(nominal.unwrap_or(template)),
        }
    }
}

fn decode_cycle(r: &mut Reader<'_>, base: &Base, n: &FswInputs) -> FswInputs {
    let [c1, c2] = r.array();
    let gyro = r.presence(c1, n.gyro, base.gyro).map(|g| GyroPacket {
        t_ns: r.i64(g.t_ns),
        delta_counts: g.delta_counts.map(|c| r.i32(c)),
        saturated: g.saturated.map(|s| r.flag(s)),
    });
    let es = r.presence(c1 >> 2, n.earth_sensor, base.es).map(|e| {
        // Bit 2 of the second byte switches the variant (zero angles or chords at its time).
        let e = match (e, c2 & 4 != 0) {
            (EarthSensorOutput::Angles(a), true) => EarthSensorOutput::Chords(EarthSensorChords {
                t_ns: a.t_ns,
                heads: [ScanChord::default(); 2],
                n_heads: 2,
            }),
            (EarthSensorOutput::Chords(c), true) => EarthSensorOutput::Angles(EarthSensorAngles {
                t_ns: c.t_ns,
                ..Default::default()
            }),
            (e, false) => e,
        };
        match e {
            EarthSensorOutput::Angles(a) => EarthSensorOutput::Angles(EarthSensorAngles {
                t_ns: r.i64(a.t_ns),
                roll_rad: r.f64(a.roll_rad),
                pitch_rad: r.f64(a.pitch_rad),
                valid: r.flag(a.valid),
            }),
            EarthSensorOutput::Chords(c) => chords(r, &c),
        }
    });
    let sun_sensor = r
        .presence(c1 >> 4, n.sun_sensor, base.dss)
        .map(|s| SunSensorAngles {
            t_ns: r.i64(s.t_ns),
            alpha_rad: r.f64(s.alpha_rad),
            beta_rad: r.f64(s.beta_rad),
            valid: r.flag(s.valid),
        });
    let sps = r.presence(c1 >> 6, n.sps, base.sps).map(|s| SpsFix {
        t_ns: r.i64(s.t_ns),
        r_ecef_m: s.r_ecef_m.map(|x| r.f64(x)),
        v_ecef_m_s: s.v_ecef_m_s.map(|x| r.f64(x)),
        valid: r.flag(s.valid),
    });
    let wheels = r.presence(c2, n.wheels, base.wheels).map(|w| WheelTach {
        t_ns: r.i64(w.t_ns),
        h_nms: w.h_nms.map(|x| r.f64(x)),
    });
    FswInputs {
        t_ns: r.i64(n.t_ns),
        gyro,
        // Passed through as the nominal cycle has it (no bytes read: the corpus keeps its
        // meaning).
        gyro_redundant: n.gyro_redundant,
        earth_sensor: es,
        sun_sensor,
        sps,
        wheels,
    }
}

fn chords(r: &mut Reader<'_>, c: &EarthSensorChords) -> EarthSensorOutput {
    EarthSensorOutput::Chords(EarthSensorChords {
        t_ns: r.i64(c.t_ns),
        heads: c.heads.map(|h| ScanChord {
            width_rad: r.f64(h.width_rad),
            mid_phase_rad: r.f64(h.mid_phase_rad),
            valid: r.flag(h.valid),
        }),
        n_heads: match r.byte() {
            Some(b) if b % 4 == 3 => b >> 2,
            _ => c.n_heads,
        },
    })
}

/// Every float of the outputs, in a fixed order.
fn output_floats(o: &FswOutputs) -> impl Iterator<Item = f64> + '_ {
    let t = &o.telemetry;
    o.wheel_command
        .torque_nm
        .iter()
        .chain(&t.att_est_rad)
        .chain(&t.att_control_rad)
        .chain(&t.rate_est_rad_s)
        .chain(&t.drift_est_rad_s)
        .chain([&t.omega0e_est_rad_s, &t.omega0e_dot_est_rad_s2])
        .chain(&t.es_sys_est_rad)
        .chain(&t.sigma)
        .chain(t.cov_att_drift.iter().flatten())
        .chain(&t.sps_orbit_rate_rad_s)
        .chain(&t.wheel_torque_cmd_nm)
        .chain(&t.es_innovation_rad)
        .chain([&t.es_nis, &t.dss_nis])
        .copied()
}

/// The outputs of the two cycle paths are the same (bit for bit; any NaN equals any NaN).
fn same_outputs(a: &FswOutputs, b: &FswOutputs) -> bool {
    let (ta, tb) = (&a.telemetry, &b.telemetry);
    let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
    output_floats(a)
        .zip(output_floats(b))
        .all(|(x, y)| same(x, y))
        && (ta.t_ns, ta.mode, ta.orbit_source) == (tb.t_ns, tb.mode, tb.orbit_source)
        && (ta.es_updated, ta.es_gated, ta.dss_updated, ta.dss_gated)
            == (tb.es_updated, tb.es_gated, tb.dss_updated, tb.dss_gated)
        && (
            ta.n_es_updates,
            ta.n_es_gated,
            ta.n_dss_updates,
            ta.n_dss_gated,
        ) == (
            tb.n_es_updates,
            tb.n_es_gated,
            tb.n_dss_updates,
            tb.n_dss_gated,
        )
        && (ta.covariance_reset, ta.n_covariance_reopened)
            == (tb.covariance_reset, tb.n_covariance_reopened)
}

/// What every cycle's outputs must satisfy, whatever the inputs.
fn check_outputs(base: &Base, inp: &FswInputs, o: &FswOutputs, k: usize) {
    let ctx = || format!("base `{}`, cycle {k}, inputs {inp:?}", base.name);
    let tau = &o.wheel_command.torque_nm;
    assert!(
        tau.iter()
            .all(|t| t.is_finite() && t.abs() <= base.torque_max_nm * (1.0 + 1e-12)),
        "wheel command {tau:?} not finite or over the limit {}: {}",
        base.torque_max_nm,
        ctx()
    );
    assert_eq!(
        o.telemetry.wheel_torque_cmd_nm,
        *tau,
        "telemetry's wheel torque is not the command: {}",
        ctx()
    );
    assert_eq!(o.telemetry.t_ns, inp.t_ns, "telemetry time: {}", ctx());
    // Every estimate, covariance, innovation and NIS is finite, unless the flight software
    // flagged this cycle's covariance as repaired.
    assert!(
        output_floats(o).all(f64::is_finite) || o.telemetry.covariance_reset,
        "non-finite telemetry without a flag: {}\n{:?}",
        ctx(),
        o.telemetry
    );
}

/// Fuzz target `fsw_bus`: the first byte selects the start state (fresh or warmed-up flight
/// software, see [`fsw_bus_base_names`]); then each cycle is two presence bytes (per message:
/// as nominal, absent, present) and one tag (plus payload) per field of every present message,
/// applied to the nominal cycle at that point of the closed-loop run: nominal, raw bits,
/// special values (NaN, ±∞, subnormal, extremes), deltas of any scale, bit flips; time tags
/// and counts likewise (i64::MIN/MAX, non-monotonic). Up to [`MAX_CYCLES`] decoded cycles, then
/// [`TAIL_CYCLES`] nominal ones. Each cycle is run on the normal path ([`FlightSoftware::step`])
/// and on the general path only; asserts: no panic, the same outputs from both, a finite wheel
/// command within the torque limit, the telemetry's time and command those of the cycle, and
/// every float of the telemetry finite unless the cycle flags a covariance repair.
pub fn fsw_bus(data: &[u8]) {
    fsw_bus_observed(data, &mut |_, _, _| {});
}

/// [`fsw_bus`], calling `observer` with the start state's name, each cycle's inputs and the
/// normal path's outputs (after the checks).
pub fn fsw_bus_observed(data: &[u8], observer: &mut dyn FnMut(&str, &FswInputs, &FswOutputs)) {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let bases = bases();
    let base = &bases[usize::from(sel) % bases.len()];
    let mut r = Reader { data: rest };
    let mut a = base.fsw.clone();
    let mut b = base.fsw.clone();
    let nominal = |k: usize| base.nominal[k % base.nominal.len()];
    let mut k = 0;
    while k < MAX_CYCLES && !r.is_empty() {
        let inp = decode_cycle(&mut r, base, &nominal(k));
        run_cycle(base, &mut a, &mut b, &inp, k, observer);
        k += 1;
    }
    for _ in 0..TAIL_CYCLES {
        run_cycle(base, &mut a, &mut b, &nominal(k), k, observer);
        k += 1;
    }
}

fn run_cycle(
    base: &Base,
    a: &mut FlightSoftware,
    b: &mut FlightSoftware,
    inp: &FswInputs,
    k: usize,
    observer: &mut dyn FnMut(&str, &FswInputs, &FswOutputs),
) {
    let oa = a.step(inp);
    check_outputs(base, inp, oa, k);
    let ob = b.step_general_path_only(inp);
    assert!(
        same_outputs(oa, ob),
        "the quiet and the general cycle path differ: base `{}`, cycle {k}, inputs {inp:?}\n\
         step: {oa:?}\ngeneral: {ob:?}",
        base.name
    );
    observer(base.name, inp, oa);
}
