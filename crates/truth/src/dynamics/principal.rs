//! # The attitude step's fast path: principal inertia, wheels on the body axes
//!
//! [`super::Gyrostat::step`] for the default spacecraft (principal-axes
//! inertia `I = diag(I_x, I_y, I_z)`, the three wheels on the body axes so
//! `A = I₃`, no disturbances): the equations of the generic path (midpoint
//! gravity gradient, RK4 on ω, Magnus on q; see the parent module) written
//! out, in two copies that give the same bits:
//! * [`step_scalar`]: plain `f64` scalars (every target);
//! * `avx2::step_body` (x86-64 CPUs with AVX2, detected at run time): the
//!   same operations with x, y, z in lanes 0–2 of one 256-bit register.
//!   Lane for lane it performs the scalar copy's operations in the scalar
//!   copy's order (no FMA: Rust never contracts `a·b + c`), and the three
//!   reductions (`|q|²`, `|Θ|²`, `Θ·q_v`) are written in both in the order the
//!   vector code sums them. `tests::avx2_path_matches_scalar_bit_for_bit`
//!   (25 000 random and sequential steps) and
//!   `world::tests::vector_and_scalar_worlds_agree_bit_for_bit` (20 000 world
//!   steps) check every bit. It is reached two ways: from
//!   [`Gyrostat::step`] through `avx2::step_avx2`, and inlined into the AVX2
//!   copy of `World::advance_to` through `Gyrostat::step_avx2_inline`, so that
//!   the orbit positions and the state pass in registers. Its loads and
//!   stores are matched (see the `avx2` module): a load that spans several
//!   earlier stores is not forwarded from them, and on the step's chain that
//!   had cost about a fifth of the world step (72 → 58 ns).
//!   `World::set_vector_path(false)` / `Gyrostat::set_vector_path(false)`
//!   select the scalar copy (for tests and benchmarks).
//!
//! The Euler-equation stages are expanded so that each stage's dependency
//! chain on ω is four operations long (it was six: `I∘u + b`, the cross
//! product, `T −`, `J∘`, and the stage's scaling and sum); the constants of
//! the expansion depend only on the wheels and the torque, not on ω, and are
//! formed off that chain.
//!
//! ## Equations, in the order evaluated
//! With `p_yzx(v) = (v_y, v_z, v_x)` and `p_zxy(v) = (v_z, v_x, v_y)`, so
//! `a × b = p_yzx(a)∘p_zxy(b) − p_zxy(a)∘p_yzx(b)` (`∘`: per component):
//! ```text
//! gravity gradient (mid-step):  v = r0 + r1,  u = 2 q_v × v,
//!   n0 = (v + q_w u) + q_v × u            (= R(q) v)
//!   n  = n0 − (ω0 × n0) h/2               (attitude predicted to mid-step)
//!   τ_gg = (d k)∘(p_yzx(n)∘p_zxy(n)),  d = (I_z−I_y, I_x−I_z, I_y−I_x),
//!   k = ¾ μ im⁵ (v = −2 n̂/im to O(Δθ²), im = mean of 1/|r0|, 1/|r1|)
//! net torque  T = τ_gg − τ_w
//! stages  g = (h/2) f(u),  f(u) = J∘(T − u × (I∘u + b(s))),  J = I⁻¹, expanded
//!   so that each stage's dependency chain is four operations long:
//!   g(u) = (A + β1∘p_zxy(u)) − p_yzx(u)∘(α∘p_zxy(u) + β2)
//!   c = (h/2) J,  A = c∘T,  α = c∘d,  β1 = c∘p_yzx(b),  β2 = c∘p_zxy(b),
//!   b(s) = h_w0 + τ_w s  for s = 0, h/2, h
//! RK4   g1 = g(ω0; 0), g2 = g(ω0 + g1; h/2), g3 = g(ω0 + g2; h/2),
//!       g4 = g(ω0 + (g3 + g3); h),  ω1 = ω0 + ((g1 + 2(g2 + g3)) + g4)/3
//! ∫ω dt = (ω0 + ω1) h/2 + (g1 − g4) h/6        (cubic Hermite; = (h²/12)(k1 − k4))
//! Θ     = ∫ω dt + (ω0 × ω1) h²/12               (4th-order Magnus)
//! q1    = (c', −s' Θ) ⊗ q0:  q1_w = c' q_w + s' (Θ·q_v),
//!         q1_v = q_v c' − (Θ q_w + Θ × q_v) s',
//!   c' = cos(|Θ|/2) ν, s' = sin(|Θ|/2)/|Θ| · ν, ν = (3 − |q0|²)/2 (first-order
//!   renormalisation of q0, folded into c' and s')
//! h_w1  = h_w0 + τ_w h
//! ```
//! The generic path ([`Gyrostat::rk4_diag`](super::Gyrostat) and
//! `finish_step`) computes the same quantities in another order; the two
//! agree to rounding (`super::tests::principal_fast_path_matches_generic`).

use super::{half_angle_cos_sinc, AttitudeState, Gyrostat, OrbitContext};
use crate::{Quat, Vec3};
use nadir_geometry::consts::MU_EARTH_M3_S2;
use nadir_geometry::Quaternion;
use nadir_interfaces::MAX_WHEELS;

/// The constants of the fast path, in the order used.
#[derive(Clone, Copy, Debug)]
pub(super) struct Principal {
    /// `1/I_x, 1/I_y, 1/I_z`.
    pub(super) j: [f64; 3],
    /// `I_z − I_y, I_x − I_z, I_y − I_x`.
    pub(super) d: [f64; 3],
    /// Gravity-gradient torque on.
    pub(super) gg: bool,
    /// Take the AVX2 copy (the CPU has AVX2, and it is not switched off).
    pub(super) avx2: bool,
}

impl Principal {
    /// The CPU this runs on can take the AVX2 copy.
    pub(super) fn avx2_available() -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            std::arch::is_x86_feature_detected!("avx2")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    }
}

/// The fast path (AVX2 copy when available). Returns `∫ω dt` over the step.
#[inline(always)]
pub(super) fn step(
    g: &Gyrostat,
    p: &Principal,
    st: &mut AttitudeState,
    h: f64,
    cmd_nm: &[f64; MAX_WHEELS],
    ctx: Option<&OrbitContext>,
) -> Vec3 {
    #[cfg(target_arch = "x86_64")]
    if p.avx2 {
        // SAFETY: `p.avx2` is only set when the running CPU reports AVX2
        // (`Principal::avx2_available`), the one feature `step_avx2` enables.
        return unsafe { avx2::step_avx2(g, p, st, h, cmd_nm, ctx) };
    }
    step_scalar(g, p, st, h, cmd_nm, ctx)
}

/// The wheel torques actually applied ([`Gyrostat::limit_torque`]), and
/// whether no wheel can reach its momentum limit within the step
/// (`|h| + |τ| Δt < h_max` for the three wheels).
#[inline(always)]
fn wheel_torques(
    g: &Gyrostat,
    hw: &[f64; MAX_WHEELS],
    cmd: &[f64; MAX_WHEELS],
    h: f64,
) -> ([f64; MAX_WHEELS], bool) {
    // [`Gyrostat::limit_torque`] for the three wheels, without its loop over
    // the wheel count (32 instructions per step).
    let tau_w = [g.limited(cmd[0]), g.limited(cmd[1]), g.limited(cmd[2]), 0.0];
    let no_split = hw[0].abs() + tau_w[0].abs() * h < g.h_max
        && hw[1].abs() + tau_w[1].abs() * h < g.h_max
        && hw[2].abs() + tau_w[2].abs() * h < g.h_max;
    (tau_w, no_split)
}

/// `k = ¾ μ im⁵` of the chord form of the gravity gradient.
#[inline(always)]
fn gg_k(c: &OrbitContext) -> f64 {
    let im = c.inv_r_mid();
    let im2 = im * im;
    (0.75 * MU_EARTH_M3_S2) * (im2 * im2 * im)
}

/// `(c', s')` of the quaternion update from `|Θ|²` and `|q0|²`.
#[inline(always)]
fn rotation_terms(phi2: f64, n2: f64) -> (f64, f64) {
    let cn = if (n2 - 1.0).abs() < 1e-6 {
        0.5 * (3.0 - n2)
    } else {
        1.0 / n2.sqrt()
    };
    let (c, so) = half_angle_cos_sinc(phi2);
    (c * cn, so * cn)
}

const THIRD: f64 = 1.0 / 3.0;

/// The fast path (the equations of the module doc). Returns `∫ω dt` over
/// the step; a step in which a wheel may reach its momentum limit goes to
/// [`Gyrostat::step_split`] (the generic split loop).
#[inline(always)]
pub(super) fn step_scalar(
    g: &Gyrostat,
    p: &Principal,
    st: &mut AttitudeState,
    h: f64,
    cmd_nm: &[f64; MAX_WHEELS],
    ctx: Option<&OrbitContext>,
) -> Vec3 {
    let hh = 0.5 * h;
    let q = st.q_body_from_eci.into_inner();
    let (qw, qx, qy, qz) = (q.w, q.i, q.j, q.k);
    let w0 = st.omega_body_wrt_eci_rad_s;
    let (wx, wy, wz) = (w0.x, w0.y, w0.z);
    let (mut tx, mut ty, mut tz) = (0.0, 0.0, 0.0);
    if let (true, Some(c)) = (p.gg, ctx) {
        let vx = c.r0_eci_m.x + c.r1_eci_m.x;
        let vy = c.r0_eci_m.y + c.r1_eci_m.y;
        let vz = c.r0_eci_m.z + c.r1_eci_m.z;
        let ux = 2.0 * (qy * vz - qz * vy);
        let uy = 2.0 * (qz * vx - qx * vz);
        let uz = 2.0 * (qx * vy - qy * vx);
        let n0x = (vx + qw * ux) + (qy * uz - qz * uy);
        let n0y = (vy + qw * uy) + (qz * ux - qx * uz);
        let n0z = (vz + qw * uz) + (qx * uy - qy * ux);
        let nx = n0x - (wy * n0z - wz * n0y) * hh;
        let ny = n0y - (wz * n0x - wx * n0z) * hh;
        let nz = n0z - (wx * n0y - wy * n0x) * hh;
        let k = gg_k(c);
        tx = (p.d[0] * k) * (ny * nz);
        ty = (p.d[1] * k) * (nz * nx);
        tz = (p.d[2] * k) * (nx * ny);
    }
    let hw = st.wheel_h_nms;
    let (tau_w, no_split) = wheel_torques(g, &hw, cmd_nm, h);
    if !no_split {
        return g.step_split(st, h, tau_w, ctx, None);
    }
    let (tx, ty, tz) = (tx - tau_w[0], ty - tau_w[1], tz - tau_w[2]);
    let (c0, c1, c2) = (p.j[0] * hh, p.j[1] * hh, p.j[2] * hh);
    let a = (c0 * tx, c1 * ty, c2 * tz);
    let al = (c0 * p.d[0], c1 * p.d[1], c2 * p.d[2]);
    let beta = |b: (f64, f64, f64)| {
        (
            (c0 * b.1, c1 * b.2, c2 * b.0),
            (c0 * b.2, c1 * b.0, c2 * b.1),
        )
    };
    let (b1s, b2s) = beta((hw[0], hw[1], hw[2]));
    let (b1m, b2m) = beta((
        hw[0] + tau_w[0] * hh,
        hw[1] + tau_w[1] * hh,
        hw[2] + tau_w[2] * hh,
    ));
    let (b1e, b2e) = beta((
        hw[0] + tau_w[0] * h,
        hw[1] + tau_w[1] * h,
        hw[2] + tau_w[2] * h,
    ));
    type T3 = (f64, f64, f64);
    #[inline(always)]
    fn stage(u: T3, a: T3, al: T3, b1: T3, b2: T3) -> T3 {
        (
            (a.0 + b1.0 * u.2) - u.1 * (al.0 * u.2 + b2.0),
            (a.1 + b1.1 * u.0) - u.2 * (al.1 * u.0 + b2.1),
            (a.2 + b1.2 * u.1) - u.0 * (al.2 * u.1 + b2.2),
        )
    }
    let g1 = stage((wx, wy, wz), a, al, b1s, b2s);
    let g2 = stage((wx + g1.0, wy + g1.1, wz + g1.2), a, al, b1m, b2m);
    let g3 = stage((wx + g2.0, wy + g2.1, wz + g2.2), a, al, b1m, b2m);
    let g4 = stage(
        (wx + (g3.0 + g3.0), wy + (g3.1 + g3.1), wz + (g3.2 + g3.2)),
        a,
        al,
        b1e,
        b2e,
    );
    let h6 = h * (1.0 / 6.0);
    let h2_12 = h * h * (1.0 / 12.0);
    let w1x = wx + ((g1.0 + 2.0 * (g2.0 + g3.0)) + g4.0) * THIRD;
    let w1y = wy + ((g1.1 + 2.0 * (g2.1 + g3.1)) + g4.1) * THIRD;
    let w1z = wz + ((g1.2 + 2.0 * (g2.2 + g3.2)) + g4.2) * THIRD;
    st.omega_body_wrt_eci_rad_s = Vec3::new(w1x, w1y, w1z);
    let ix = (wx + w1x) * hh + (g1.0 - g4.0) * h6;
    let iy = (wy + w1y) * hh + (g1.1 - g4.1) * h6;
    let iz = (wz + w1z) * hh + (g1.2 - g4.2) * h6;
    let thx = ix + (wy * w1z - wz * w1y) * h2_12;
    let thy = iy + (wz * w1x - wx * w1z) * h2_12;
    let thz = iz + (wx * w1y - wy * w1x) * h2_12;
    let n2 = (qx * qx + qz * qz) + (qy * qy + qw * qw);
    let phi2 = (thx * thx + thz * thz) + thy * thy;
    let (c, so) = rotation_terms(phi2, n2);
    let tq = (thx * qx + thz * qz) + thy * qy;
    let mx = thx * qw + (thy * qz - thz * qy);
    let my = thy * qw + (thz * qx - thx * qz);
    let mz = thz * qw + (thx * qy - thy * qx);
    st.q_body_from_eci = Quat::new_unchecked(Quaternion::new(
        c * qw + so * tq,
        qx * c - mx * so,
        qy * c - my * so,
        qz * c - mz * so,
    ));
    let hw1 = &mut st.wheel_h_nms;
    hw1[0] = hw[0] + tau_w[0] * h;
    hw1[1] = hw[1] + tau_w[1] * h;
    hw1[2] = hw[2] + tau_w[2] * h;
    Vec3::new(ix, iy, iz)
}

#[cfg(target_arch = "x86_64")]
pub(super) mod avx2 {
    // The helpers are `unsafe fn`s inlined into AVX2 code (see `step_body`).
    #![allow(unsafe_op_in_unsafe_fn, unused_unsafe)]
    //! The AVX2 copy of [`super::step_scalar`]: x, y, z in lanes 0–2 of a
    //! `__m256d` (lane 3 is carried along and never read into lanes 0–2).
    //!
    //! Loads and stores of the state are written out so that each load
    //! reads exactly what one earlier store wrote (the quaternion and the
    //! wheel momenta 32 bytes at a time, the rate 16 + 8 bytes, the orbit
    //! positions 8 bytes at a time whatever wrote them): a load that spans
    //! several stores is not forwarded from them and waits, and on the
    //! step's dependency chain that cost about a fifth of the world step.
    use super::*;
    use core::arch::x86_64::*;

    /// `p_yzx(v)`: lanes (1, 2, 0, 3).
    macro_rules! yzx {
        ($v:expr) => {
            _mm256_permute4x64_pd::<0b11_00_10_01>($v)
        };
    }
    /// `p_zxy(v)`: lanes (2, 0, 1, 3).
    macro_rules! zxy {
        ($v:expr) => {
            _mm256_permute4x64_pd::<0b11_01_00_10>($v)
        };
    }
    macro_rules! mul {
        ($a:expr, $b:expr) => {
            _mm256_mul_pd($a, $b)
        };
    }
    macro_rules! add {
        ($a:expr, $b:expr) => {
            _mm256_add_pd($a, $b)
        };
    }
    macro_rules! sub {
        ($a:expr, $b:expr) => {
            _mm256_sub_pd($a, $b)
        };
    }
    /// `a × b` from the permuted `a` and `b`.
    macro_rules! cross {
        ($a_yzx:expr, $a_zxy:expr, $b:expr) => {{
            let b = $b;
            sub!(mul!($a_yzx, zxy!(b)), mul!($a_zxy, yzx!(b)))
        }};
    }

    /// A vector written by this module: 16 + 8-byte loads (lane 3 = 0).
    #[inline(always)]
    unsafe fn load_own(v: &Vec3) -> __m256d {
        let p = v.as_ptr();
        // SAFETY: a `Vec3` is three contiguous f64 (nalgebra array storage):
        // bytes 0–15 are x, y and bytes 16–23 are z.
        unsafe {
            let lo = _mm_loadu_pd(p);
            let hi = _mm_load_sd(p.add(2));
            _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(lo), hi)
        }
    }

    /// The counterpart of [`load_own`]: 16 + 8-byte stores.
    #[inline(always)]
    unsafe fn store_own(v: &mut Vec3, x: __m256d) {
        let p = v.as_mut_ptr();
        // SAFETY: as in `load_own`, 24 writable bytes.
        unsafe {
            _mm_storeu_pd(p, _mm256_castpd256_pd128(x));
            _mm_store_sd(p.add(2), _mm256_extractf128_pd::<1>(x));
        }
    }

    /// A vector written elsewhere (the orbit positions): three 8-byte loads,
    /// each forwarded from whatever store wrote its component (lane 3 = 0).
    /// They are volatile so that the compiler does not merge them into one
    /// wider load (which would span the writer's separate stores).
    #[inline(always)]
    unsafe fn load_foreign(v: &Vec3) -> __m256d {
        // SAFETY: each pointer comes from a reference to an initialised f64.
        let (x, y, z) = unsafe {
            (
                core::ptr::read_volatile(&v.x),
                core::ptr::read_volatile(&v.y),
                core::ptr::read_volatile(&v.z),
            )
        };
        _mm256_set_pd(0.0, z, y, x)
    }

    /// Four f64 at `p` (32 bytes, unaligned).
    #[inline(always)]
    unsafe fn load4(p: &[f64; 4]) -> __m256d {
        // SAFETY: `p` is four contiguous f64.
        unsafe { _mm256_loadu_pd(p.as_ptr()) }
    }

    /// Store four f64 at `p` (32 bytes, unaligned).
    #[inline(always)]
    unsafe fn store4(p: &mut [f64; 4], x: __m256d) {
        // SAFETY: `p` is four contiguous, writable f64.
        unsafe { _mm256_storeu_pd(p.as_mut_ptr(), x) }
    }

    /// The lanes of `v`.
    #[inline(always)]
    unsafe fn lanes(v: __m256d) -> [f64; 4] {
        let mut out = [0.0; 4];
        store4(&mut out, v);
        out
    }

    /// `(v_x + v_z) + v_y` (the reductions' order).
    #[inline(always)]
    unsafe fn sum_xzy(v: __m256d) -> f64 {
        let lo = _mm256_castpd256_pd128(v);
        let s = _mm_add_sd(lo, _mm256_extractf128_pd::<1>(v));
        _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(lo, lo)))
    }

    /// [`super::step_scalar`] compiled for AVX2 (the entry of
    /// [`Gyrostat::step`](super::super::Gyrostat::step) on an AVX2 CPU).
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) fn step_avx2(
        g: &Gyrostat,
        p: &Principal,
        st: &mut AttitudeState,
        h: f64,
        cmd_nm: &[f64; MAX_WHEELS],
        ctx: Option<&OrbitContext>,
    ) -> Vec3 {
        // SAFETY: this function runs with AVX2 enabled.
        unsafe { step_body(g, p, st, h, cmd_nm, ctx) }
    }

    /// [`super::step_scalar`], lane for lane, inlined into its caller.
    ///
    /// # Safety
    /// The caller must run with AVX2 enabled (`#[target_feature(enable =
    /// "avx2")]`, on a CPU that has it): the intrinsics here are inlined into
    /// it and compiled with its features.
    #[inline(always)]
    pub(crate) unsafe fn step_body(
        g: &Gyrostat,
        p: &Principal,
        st: &mut AttitudeState,
        h: f64,
        cmd_nm: &[f64; MAX_WHEELS],
        ctx: Option<&OrbitContext>,
    ) -> Vec3 {
        let hh = 0.5 * h;
        // q = (x, y, z, w): nalgebra's quaternion coordinates are i, j, k, w.
        let qv = load4(
            st.q_body_from_eci
                .as_ref()
                .coords
                .as_slice()
                .try_into()
                .expect("four coordinates"),
        );
        let qw = _mm256_permute4x64_pd::<0b11_11_11_11>(qv);
        let (q_yzx, q_zxy) = (yzx!(qv), zxy!(qv));
        let w = load_own(&st.omega_body_wrt_eci_rad_s);
        let (w_yzx, w_zxy) = (yzx!(w), zxy!(w));
        let vhh = _mm256_set1_pd(hh);
        let mut tau = _mm256_setzero_pd();
        if let (true, Some(c)) = (p.gg, ctx) {
            let v = add!(load_foreign(&c.r0_eci_m), load_foreign(&c.r1_eci_m));
            let u = mul!(_mm256_set1_pd(2.0), cross!(q_yzx, q_zxy, v));
            let n0 = add!(add!(v, mul!(qw, u)), cross!(q_yzx, q_zxy, u));
            let n = sub!(n0, mul!(cross!(w_yzx, w_zxy, n0), vhh));
            let k = _mm256_set1_pd(gg_k(c));
            let dk = mul!(_mm256_set_pd(0.0, p.d[2], p.d[1], p.d[0]), k);
            tau = mul!(dk, mul!(yzx!(n), zxy!(n)));
        }
        let hwv = load4(&st.wheel_h_nms);
        let (tau_w, no_split) = wheel_torques(g, &st.wheel_h_nms, cmd_nm, h);
        if !no_split {
            return g.step_split(st, h, tau_w, ctx, None);
        }
        let tw = load4(&tau_w);
        let t = sub!(tau, tw);
        let c = mul!(_mm256_set_pd(0.0, p.j[2], p.j[1], p.j[0]), vhh);
        let a = mul!(c, t);
        let al = mul!(c, _mm256_set_pd(0.0, p.d[2], p.d[1], p.d[0]));
        let beta = |b: __m256d| (mul!(c, yzx!(b)), mul!(c, zxy!(b)));
        let (b1s, b2s) = beta(hwv);
        let (b1m, b2m) = beta(add!(hwv, mul!(tw, vhh)));
        let vh = _mm256_set1_pd(h);
        let (b1e, b2e) = beta(add!(hwv, mul!(tw, vh)));
        let stage = |u: __m256d, b1: __m256d, b2: __m256d| {
            let (u_yzx, u_zxy) = (yzx!(u), zxy!(u));
            sub!(
                add!(a, mul!(b1, u_zxy)),
                mul!(u_yzx, add!(mul!(al, u_zxy), b2))
            )
        };
        let g1 = stage(w, b1s, b2s);
        let g2 = stage(add!(w, g1), b1m, b2m);
        let g3 = stage(add!(w, g2), b1m, b2m);
        let g4 = stage(add!(w, add!(g3, g3)), b1e, b2e);
        let h6 = _mm256_set1_pd(h * (1.0 / 6.0));
        let h2_12 = _mm256_set1_pd(h * h * (1.0 / 12.0));
        let two = _mm256_set1_pd(2.0);
        let w1 = add!(
            w,
            mul!(
                add!(add!(g1, mul!(two, add!(g2, g3))), g4),
                _mm256_set1_pd(THIRD)
            )
        );
        let iw = add!(mul!(add!(w, w1), vhh), mul!(sub!(g1, g4), h6));
        let th = add!(iw, mul!(cross!(w_yzx, w_zxy, w1), h2_12));
        let qq = lanes(mul!(qv, qv));
        let n2 = (qq[0] + qq[2]) + (qq[1] + qq[3]);
        let phi2 = sum_xzy(mul!(th, th));
        let (cc, so) = rotation_terms(phi2, n2);
        let tq = sum_xzy(mul!(th, qv));
        let m = add!(mul!(th, qw), cross!(yzx!(th), zxy!(th), qv));
        let q1v = sub!(mul!(qv, _mm256_set1_pd(cc)), mul!(m, _mm256_set1_pd(so)));
        let qw1 = cc * _mm256_cvtsd_f64(qw) + so * tq;
        let q1 = _mm256_blend_pd::<0b1000>(q1v, _mm256_set1_pd(qw1));
        // `as_mut_unchecked` skips the unit-norm check: q1 is unit to
        // rounding (see the module doc).
        let coords: &mut [f64; 4] = st
            .q_body_from_eci
            .as_mut_unchecked()
            .coords
            .as_mut_slice()
            .try_into()
            .expect("four coordinates");
        store4(coords, q1);
        store_own(&mut st.omega_body_wrt_eci_rad_s, w1);
        store4(&mut st.wheel_h_nms, add!(hwv, mul!(tw, vh)));
        let mut out = Vec3::zeros();
        store_own(&mut out, iw);
        out
    }
}
