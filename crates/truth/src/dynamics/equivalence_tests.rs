//! The step contract, tested: every copy of the attitude step ([`StepPath`])
//! against the general one, one step at a time, over random spacecraft
//! (principal and rotated inertias, three orthogonal and four pyramid
//! wheels), torque models (gravity gradient on and off, each disturbance on
//! and off), states, wheel commands, orbit chords and step lengths.
//!
//! ## Tolerances
//! The four copies are one discretisation (RK4 stages on ω with `h_w(t)` in
//! closed form, the 4th-order Magnus update of q, the torque held at its
//! mid-step value), written in different orders. Their O(h⁵) truncation
//! errors are therefore the same in exact arithmetic and cancel in the
//! difference; what is left is rounding, plus one modelling difference:
//! * **Rounding.** With `ε` = `f64::EPSILON`, `W` a bound on |ω| over the
//!   step and
//!   `F = ‖I⁻¹‖ (|τ_ext| + 3μ/r³ ‖I‖ + |A τ_w| + W (‖I‖ W + |A h_w| + h |A τ_w|))`
//!   a bound on the magnitude of every term that enters a
//!   stage derivative (Frobenius norms, so bounds on the spectral ones; the
//!   `3μ/r³ ‖I‖` is the size of the gravity gradient's terms before they
//!   cancel), each path's rounding in `ω1 = ω0 + (h/6) Σ k` is a small
//!   multiple of `ε (|ω0| + h F)`: `ω1` needs ~ 20 operations per component,
//!   each with a relative error ≤ ε/2, on terms of those sizes. Allowed:
//!   `C ε (|ω0| + h F)` for ω, `C ε h (|ω0| + h F)` for `∫ω dt`, and
//!   `C ε + |δ∫ω|` for q (a unit quaternion: `|δq| ≤ ½|δΘ|` plus its own
//!   rounding), with `C = 64` — about three times the operation count,
//!   since the paths' roundings do not cancel; the largest measured ratio of
//!   difference to allowance is printed (`--nocapture`). A step split at a
//!   wheel's momentum limit is up to `MAX_WHEELS + 1` sub-steps: their
//!   allowances add.
//! * **The fast path's gravity-gradient chord.** The principal path takes
//!   the mid-step nadir from the chord `r0 + r1` scaled by `im = ½(1/|r0| +
//!   1/|r1|)`, the others from `½(n̂0 + n̂1)`; the two unit-size vectors
//!   differ by `δ = ½ |(im|r0| − 1) n̂0 + (im|r1| − 1) n̂1| ≈ (Δr/4r) Δθ`
//!   (zero for a chord of constant radius), computed for each case. `τ_gg`
//!   is quadratic in that vector, so it moves by `≤ 3μ/r³ ‖I‖ (2δ + δ²)
//!   (1 + hW)²`, held over the step: `h ‖I⁻¹‖` times that on ω, `h²` times
//!   it on `∫ω dt`.
//!
//! Bit for bit: the wheel momenta (the same `h_w + τ_w h` in every path) and
//! the two principal copies (scalar and AVX2, lane for lane the same
//! operations; the AVX2 one only where the CPU has it, else the test says
//! so on the terminal).

use super::*;

/// SplitMix64 draws for reproducible inputs.
struct Draw(u64);

impl Draw {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [−1, 1).
    fn sym(&mut self) -> f64 {
        self.unit() * 2.0 - 1.0
    }
    fn vec(&mut self) -> Vec3 {
        Vec3::new(self.sym(), self.sym(), self.sym())
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = self.vec();
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
    /// Log-uniform in [lo, hi].
    fn log(&mut self, lo: f64, hi: f64) -> f64 {
        lo * (hi / lo).powf(self.unit())
    }
}

/// A random valid spacecraft: inertia principal or rotated, wheels three
/// orthogonal or a pyramid, and the torque terms chosen by `torques`
/// (bit 0: gravity gradient, 1: constant torque, 2: dipole, 3: drag,
/// 4: solar pressure).
fn spacecraft(r: &mut Draw, principal: bool, pyramid: bool, torques: u32) -> SpacecraftConfig {
    let inertia = loop {
        let m = [
            r.log(300.0, 3000.0),
            r.log(300.0, 3000.0),
            r.log(300.0, 3000.0),
        ];
        let mut i = Inertia {
            xx: m[0],
            yy: m[1],
            zz: m[2],
            xy: 0.0,
            xz: 0.0,
            yz: 0.0,
        };
        if !principal {
            let c = Quat::from_scaled_axis(r.vec() * 3.0).to_rotation_matrix();
            let t = c.matrix() * Mat3::from_diagonal(&Vec3::from(m)) * c.matrix().transpose();
            i = Inertia {
                xx: t[(0, 0)],
                yy: t[(1, 1)],
                zz: t[(2, 2)],
                xy: t[(0, 1)],
                xz: t[(0, 2)],
                yz: t[(1, 2)],
            };
        }
        if i.validate().is_ok() {
            break i;
        }
    };
    let wheels = WheelConfig {
        layout: if pyramid {
            WheelLayout::Pyramid4 {
                elevation_rad: 0.3 + 0.9 * r.unit(),
            }
        } else {
            WheelLayout::ThreeOrthogonal
        },
        h_max_nms: r.log(1.0, 20.0),
        tau_max_nm: r.log(0.01, 0.2),
    };
    let mut d = Disturbances::default();
    if torques & 2 != 0 {
        d.constant_body_torque_nm = (r.vec() * 1e-4).into();
    }
    if torques & 4 != 0 {
        d.residual_dipole_body_am2 = (r.vec() * 3.0).into();
    }
    d.aerodynamic = torques & 8 != 0;
    d.solar_pressure = torques & 16 != 0;
    if d.aerodynamic || d.solar_pressure {
        d.n_plates = 1 + (r.next() % 6) as usize;
        for p in d.plates.iter_mut().take(d.n_plates) {
            *p = Plate {
                area_m2: r.log(0.5, 8.0),
                normal_body: r.dir().into(),
                centre_body_m: (r.vec() * 2.0).into(),
                specular: 0.4 * r.unit(),
                diffuse: 0.4 * r.unit(),
            };
        }
    }
    let cfg = SpacecraftConfig {
        inertia,
        wheels,
        gravity_gradient: torques & 1 != 0,
        disturbances: d,
    };
    cfg.validate().expect("valid random spacecraft");
    cfg
}

/// One case's inputs besides the spacecraft.
struct Inputs {
    st: AttitudeState,
    h: f64,
    cmd: [f64; MAX_WHEELS],
    ctx: OrbitContext,
    env: DisturbanceEnv,
}

fn inputs(r: &mut Draw, g: &Gyrostat, case: usize) -> Inputs {
    let n = g.n_wheels();
    let mut hw = [0.0; MAX_WHEELS];
    let mut cmd = [0.0; MAX_WHEELS];
    for k in 0..n {
        hw[k] = 0.9 * g.h_max_nms() * r.sym();
        cmd[k] = 1.3 * g.tau_max_nm() * r.sym();
    }
    // Some steps meet a momentum limit (split) or start at one; some
    // commands are not finite.
    if case.is_multiple_of(5) {
        let k = (r.next() as usize) % n;
        let s = if r.sym() < 0.0 { -1.0 } else { 1.0 };
        hw[k] = s * g.h_max_nms() * (1.0 - 1e-4 * r.unit());
        cmd[k] = s * g.tau_max_nm();
        if case.is_multiple_of(15) {
            hw[k] = s * g.h_max_nms();
        }
    }
    if case.is_multiple_of(97) {
        cmd[(r.next() as usize) % n] = f64::NAN;
    }
    let st = AttitudeState {
        q_body_from_eci: Quat::from_scaled_axis(r.vec() * 3.0),
        omega_body_wrt_eci_rad_s: r.dir() * r.log(1e-6, 0.5),
        wheel_h_nms: hw,
    };
    let h = 0.032_768 * (0.25 + 1.5 * r.unit());
    // A chord of a near-circular orbit: rotated by v h / r, the radius
    // changed by up to e v h (e ≤ 0.05).
    let rad = 6.6e6 + 1.5e6 * r.unit();
    let r0 = r.dir() * rad;
    let axis = r0.cross(&r.dir()).normalize();
    let dth = 7.5e3 * h / rad;
    let r1 = (Quat::from_scaled_axis(axis * dth) * r0) * (1.0 + 0.05 * 7.5e3 * h * r.sym() / rad);
    let ctx = OrbitContext::from_positions(&r0, &r1);
    let env = DisturbanceEnv {
        v_eci_m_s: axis.cross(&r0).normalize() * 7.5e3,
        sun_dir_eci: r.dir(),
        sun_dist_m: 1.496e11 * (1.0 + 0.017 * r.sym()),
        sun_visible_fraction: [1.0, 1.0, 0.4, 0.0][case % 4],
    };
    Inputs {
        st,
        h,
        cmd,
        ctx,
        env,
    }
}

/// One step as the world takes it: with the environment when a term needs it.
fn step(g: &Gyrostat, x: &Inputs) -> (AttitudeState, Vec3) {
    let mut st = x.st;
    let i = if g.torques().needs_env() {
        g.step_env(&mut st, x.h, &x.cmd, Some(&x.ctx), Some(&x.env))
    } else {
        g.step(&mut st, x.h, &x.cmd, Some(&x.ctx))
    };
    (st, i)
}

/// The allowances of the module docs for one step.
struct Allowance {
    w: f64,
    int: f64,
    q: f64,
}

fn allowance(g: &Gyrostat, x: &Inputs, fast_path: bool) -> Allowance {
    const C: f64 = 64.0;
    let eps = f64::EPSILON;
    let (h, w0) = (x.h, x.st.omega_body_wrt_eci_rad_s.norm());
    let (i_n, j_n) = (g.i.norm(), g.i_inv.norm());
    let tau_w = g.limit_torque(&x.cmd);
    let hw: f64 = x.st.wheel_h_nms.iter().map(|v| v.abs()).sum();
    let tw: f64 = tau_w.iter().map(|v| v.abs()).sum();
    let inv_r = x.ctx.inv_r0.max(x.ctx.inv_r1);
    let k_gg = 3.0 * MU_EARTH_M3_S2 * inv_r * inv_r * inv_r;
    let tau = g
        .external_torque_body(&x.st, Some(&x.ctx), Some(&x.env))
        .norm();
    let f_of = |w: f64| j_n * (tau + k_gg * i_n + tw + w * (i_n * w + hw + h * tw));
    let w_max = w0 + h * f_of(w0);
    let f = f_of(w_max);
    let no_split =
        (0..MAX_WHEELS).all(|k| x.st.wheel_h_nms[k].abs() + tau_w[k].abs() * h < g.h_max);
    let subs = if no_split {
        1.0
    } else {
        (MAX_WHEELS + 1) as f64
    };
    let mut w = subs * C * eps * (w0 + h * f);
    let mut int = subs * C * eps * h * (w0 + h * f);
    if fast_path && g.torques().gravity_gradient() {
        let c = &x.ctx;
        let (n0, n1) = (c.nadir0_eci(), c.nadir1_eci());
        let im = c.inv_r_mid();
        let r0 = c.r0_eci_m.norm();
        let r1 = c.r1_eci_m.norm();
        let delta = 0.5 * (n0 * (im * r0 - 1.0) + n1 * (im * r1 - 1.0)).norm();
        let d_tau = k_gg * i_n * (2.0 * delta + delta * delta) * (1.0 + h * w_max).powi(2);
        w += h * j_n * d_tau;
        int += h * h * j_n * d_tau;
    }
    Allowance {
        w,
        int,
        q: C * eps + int,
    }
}

/// Bits of everything a step produces.
fn bits(st: &AttitudeState, i: &Vec3) -> Vec<u64> {
    let q = st.q_body_from_eci.into_inner();
    let w = &st.omega_body_wrt_eci_rad_s;
    let mut v = vec![q.w, q.i, q.j, q.k, w.x, w.y, w.z, i.x, i.y, i.z];
    v.extend_from_slice(&st.wheel_h_nms);
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn every_step_path_matches_the_general_one() {
    let mut r = Draw(0x5EED_0FA7_7170_D3A1);
    let avx2 = avx2_or_report_skip("every_step_path_matches_the_general_one (PrincipalAvx2)");
    // Per path: cases run, and the largest ratio of difference to allowance
    // (ω, ∫ω, q).
    let paths = [
        StepPath::General,
        StepPath::Diagonal,
        StepPath::PrincipalScalar,
        StepPath::PrincipalAvx2,
    ];
    let mut runs = [0usize; 4];
    let mut worst = [[0.0f64; 3]; 4];
    let n_cases = 12_000;
    for case in 0..n_cases {
        let principal = case % 2 == 0;
        let pyramid = case % 3 == 0;
        // Half the cases have no term but the gravity gradient (on or off),
        // the rest every combination of the disturbances.
        let torques = if case % 4 < 2 {
            u32::from(case % 8 != 1)
        } else {
            (r.next() % 32) as u32
        };
        let cfg = spacecraft(&mut r, principal, pyramid, torques);
        let built = Gyrostat::new(&cfg).unwrap();
        // The structural property: the fast path exactly when the inertia is
        // principal, the wheels are on the body axes and no torque but the
        // gravity gradient is on.
        let fast_ok = principal && !pyramid && torques & !1 == 0;
        let expect = match (fast_ok, principal) {
            (true, _) if avx2 => StepPath::PrincipalAvx2,
            (true, _) => StepPath::PrincipalScalar,
            (false, true) => StepPath::Diagonal,
            (false, false) => StepPath::General,
        };
        assert_eq!(built.step_path(), expect, "case {case}: {cfg:?}");
        let x = inputs(&mut r, &built, case);
        let mut general = built.clone();
        assert_eq!(general.restrict_path(StepPath::General), StepPath::General);
        let (sg, ig) = step(&general, &x);
        let mut scalar_bits = None;
        for (p, path) in paths.iter().enumerate() {
            let mut g = built.clone();
            if g.restrict_path(*path) != *path {
                continue;
            }
            runs[p] += 1;
            let (s, i) = step(&g, &x);
            let a = allowance(&built, &x, p >= 2);
            let dw = (s.omega_body_wrt_eci_rad_s - sg.omega_body_wrt_eci_rad_s).norm();
            let di = (i - ig).norm();
            let dq = (s.q_body_from_eci.into_inner() - sg.q_body_from_eci.into_inner()).norm();
            for (k, (d, t)) in [(dw, a.w), (di, a.int), (dq, a.q)].iter().enumerate() {
                assert!(
                    d <= t,
                    "case {case}, {path:?}: difference {d:e} over the allowance {t:e} \
                     (ω, ∫ω, q: {dw:e}, {di:e}, {dq:e}); {cfg:?}"
                );
                worst[p][k] = worst[p][k].max(d / t);
            }
            assert_eq!(
                s.wheel_h_nms, sg.wheel_h_nms,
                "case {case}, {path:?}: wheels"
            );
            match path {
                StepPath::PrincipalScalar => scalar_bits = Some(bits(&s, &i)),
                StepPath::PrincipalAvx2 => {
                    assert_eq!(
                        Some(bits(&s, &i)),
                        scalar_bits,
                        "case {case}: AVX2 vs scalar"
                    )
                }
                _ => {}
            }
        }
    }
    for (p, path) in paths.iter().enumerate() {
        eprintln!(
            "{path:?}: {} of {n_cases} cases; largest difference / allowance: ω {:.3}, ∫ω {:.3}, q {:.3}",
            runs[p], worst[p][0], worst[p][1], worst[p][2]
        );
    }
    // Every path ran on a good share of the cases (the AVX2 copy where the
    // CPU has it).
    assert!(runs[0] == n_cases && runs[1] > n_cases / 3 && runs[2] > n_cases / 10);
    assert_eq!(runs[3] > 0, avx2);
}
