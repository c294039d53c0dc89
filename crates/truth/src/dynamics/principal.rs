//! # The attitude step's fast path: principal inertia, wheels on the body axes
//!
//! [`super::Gyrostat::step`] for the default spacecraft (principal-axes
//! inertia `I = diag(I_x, I_y, I_z)`, the three wheels on the body axes so
//! `A = I₃`, no torque but the gravity gradient — the torque model's
//! `GravityGradientOnly` proof, without which [`Principal::new`] cannot be
//! called; see the parent module's step contract): the equations of the
//! generic path (midpoint gravity gradient, RK4 on ω, Magnus on q; see the
//! parent module) written out, in two copies that give the same bits:
//! * [`step_scalar`]: plain `f64` scalars (every target), in four parts
//!   ([`torque_term`], [`stages`], [`rate_integrals`], [`rotate`]);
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
//! ## Written for short dependency chains
//! The step's time is set by its longest dependency chain, not by its
//! arithmetic: from the loads of `q0` and `ω0` through the gravity gradient,
//! the four stages and the quaternion update to the stores of `q1` and `ω1`.
//! Before this rearrangement one world step took 88 ns alone (an `lfence`
//! between steps, ≈ 300 cycles at the machine's 3.41 GHz) and 59 ns in a
//! loop, where `llvm-mca` (Ice Lake server model) puts its port-pressure bound
//! at 91 cycles (27 ns). So the equations are rearranged, exactly in real
//! arithmetic, to move work off that chain (ns per world step,
//! `examples/truth_step.rs`, medians of one set of 25 interleaved runs):
//! * the stages are expanded about `ω0`: everything that depends only on `ω0`,
//!   the wheels and the torque is formed beside the chain, and each stage's
//!   chain is five operations on the previous stage's increment (seven
//!   before; 59.6 → 57.2);
//! * `∫ω dt` does not depend on `g4` (`ω0 h + (g1 + g2 + g3) h/3`), and the
//!   Magnus term is split so that only `w' × g4` waits for the last stage
//!   (→ 55.7);
//! * `|Θ|²` and `Θ·q_v` are summed in every lane, and ν is folded into the
//!   half-angle series, so the update needs no broadcast on the chain (→ 55.5);
//! * the gravity gradient forms the permutations of `n0` and `n` directly
//!   (`p_yzx(a × b) = p_zxy(a)∘b − a∘p_zxy(b)`,
//!   `p_zxy(a × b) = a∘p_yzx(b) − p_yzx(a)∘b`: the same products, so the same
//!   bits as permuting), folds `2` into `v`, `h/2` into `ω0` and `c` into
//!   `d k` (→ 54.6);
//! * the world evaluates the orbit one step ahead (`World`'s `OrbitAhead`,
//!   → 51.3).
//!
//! Each rearrangement changes the rounding, not the method: the torque-free
//! and conservation tests and the generic-path comparison pass with the same
//! tolerances.
//!
//! ## Equations, in the order evaluated
//! With `p_yzx(v) = (v_y, v_z, v_x)` and `p_zxy(v) = (v_z, v_x, v_y)`, so
//! `a × b = p_yzx(a)∘p_zxy(b) − p_zxy(a)∘p_yzx(b)` (`∘`: per component):
//! ```text
//! wheel torques τ_w (limited); a step in which a wheel may saturate → step_split
//! c = (h/2) J,  J = I⁻¹,  d = (I_z−I_y, I_x−I_z, I_y−I_x),  α = c∘d
//! gravity gradient (mid-step):  v = r0 + r1,  u = q_v × (2v)   (= 2 q_v × v)
//!   n0 = (v + q_w u) + q_v × u                  (= R(q) v)
//!   n  = n0 − ω' × n0,  ω' = ω0 h/2             (attitude predicted to mid-step)
//!   k = ¾ μ im⁵ (v = −2 n̂/im to O(Δθ²), im = mean of 1/|r0|, 1/|r1|)
//! A = (c∘(d k))∘(p_yzx(n)∘p_zxy(n)) − c∘τ_w     (= c∘(τ_gg − τ_w); 0 − c∘τ_w without it)
//! stages  g = (h/2) f(u),  f(u) = J∘(T − u × (I∘u + b(s))),  T = τ_gg − τ_w:
//!   g(u) = (A + β1∘p_zxy(u)) − p_yzx(u)∘(α∘p_zxy(u) + β2),
//!   β1 = c∘p_yzx(b),  β2 = c∘p_zxy(b),  b(s) = h_w0 + τ_w s  for s = 0, h/2, h;
//!   about ω0, with u = ω0 + δ:
//!   g = (G + P∘p_zxy(δ)) − p_yzx(δ)∘(K + α∘p_zxy(δ)),
//!   K = α∘p_zxy(ω0) + β2,  G = A + (β1∘p_zxy(ω0) − p_yzx(ω0)∘K),  P = β1 − α∘p_yzx(ω0)
//! RK4   g1 = G(0),  g2 = g(δ = g1; h/2),  g3 = g(δ = g2; h/2),  g4 = g(δ = g3 + g3; h)
//!       S = g1 + 2(g2 + g3),  ω1 = ω0 + (S + g4)/3
//! ∫ω dt = ω0 h + ((g1 + g2) + g3) h/3     (= (ω0 + ω1) h/2 + (g1 − g4) h/6, the cubic Hermite)
//! Θ     = (∫ω dt + w' × S) + w' × g4,  w' = ω0 h²/36   (= ∫ω dt + (ω0 × ω1) h²/12, 4th-order Magnus)
//! q1    = (c', −s' Θ) ⊗ q0:  q1_w = c' q_w + s' (Θ·q_v),
//!         q1_v = q_v c' − (Θ q_w + Θ × q_v) s',
//!   ν = (3 − |q0|²)/2 (first-order renormalisation of q0), and for |Θ|² < 1e-4
//!   c' = (ν − |Θ|² ν/8) + |Θ|⁴ ν/384 = ν cos(|Θ|/2),
//!   s' = (ν/2 − |Θ|² ν/48) + |Θ|⁴ ν/3840 = ν sin(|Θ|/2)/|Θ|  (to < 2e-17)
//! h_w1  = h_w0 + τ_w h
//! ```
//! The generic path ([`Gyrostat::rk4_diag`](super::Gyrostat) and
//! `finish_step`) computes the same quantities in another order; the two
//! agree to rounding (`super::tests::principal_fast_path_matches_generic`).

use super::torque::GravityGradientOnly;
use super::{half_angle_cos_sinc, AttitudeState, Gyrostat, Inertia, OrbitContext};
use super::{WheelConfig, WheelLayout};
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
    /// The torque model's proof that it has no term but the gravity
    /// gradient: the only external torque this path evaluates.
    pub(super) torques: GravityGradientOnly,
    /// Take the AVX2 copy (the CPU has AVX2, and it is not switched off).
    pub(super) avx2: bool,
}

impl Principal {
    /// The fast path's constants, for a principal-axes inertia with the
    /// three wheels on the body axes (else `None`); `torques` is the torque
    /// model's proof that it has no term but the gravity gradient
    /// ([`super::TorqueModel`]), without which the path cannot be built.
    pub(super) fn new(
        inertia: &Inertia,
        wheels: &WheelConfig,
        torques: GravityGradientOnly,
    ) -> Option<Principal> {
        match wheels.layout {
            WheelLayout::ThreeOrthogonal => {}
            WheelLayout::Pyramid4 { .. } => return None,
        }
        let Inertia {
            xx,
            yy,
            zz,
            xy,
            xz,
            yz,
        } = *inertia;
        if xy != 0.0 || xz != 0.0 || yz != 0.0 {
            return None;
        }
        Some(Principal {
            j: [1.0 / xx, 1.0 / yy, 1.0 / zz],
            d: [zz - yy, xx - zz, yy - xx],
            torques,
            avx2: Principal::avx2_available(),
        })
    }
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

/// `(c', s')` of the quaternion update from `|Θ|²` and ν
/// ([`renormalisation`]): below `φ² = 1e-4` the three-term half-angle series
/// (`nadir_geometry::series::half_angle_cos_sinc`, `N = 3`) written in powers
/// of `φ²` so that ν folds into its coefficients
/// (`c' = (ν − φ² ν/8) + φ⁴ ν/384`, `s' = (ν/2 − φ² ν/48) + φ⁴ ν/3840`) and
/// is off the chain from φ² — the fast path's own arithmetic, lane for lane
/// in both copies (truncation < 2e-17 there); above it the library's
/// [`half_angle_cos_sinc`] (the five-term series up to 0.1 rad, `sin_cos`
/// beyond) times ν.
#[inline(always)]
fn rotation_terms(phi2: f64, cn: f64) -> (f64, f64) {
    if phi2 < 1e-4 {
        let pp = phi2 * phi2;
        (
            (cn * 1.0 - phi2 * (cn * 0.125)) + pp * (cn * (1.0 / 384.0)),
            (cn * 0.5 - phi2 * (cn * (1.0 / 48.0))) + pp * (cn * (1.0 / 3840.0)),
        )
    } else {
        let (c, so) = half_angle_cos_sinc(phi2);
        (c * cn, so * cn)
    }
}

/// ν, the factor that renormalises `q0` (`|q0|² = n2`): `(3 − n2)/2` to first
/// order near 1, `1/√n2` otherwise.
#[inline(always)]
fn renormalisation(n2: f64) -> f64 {
    if (n2 - 1.0).abs() < 1e-6 {
        0.5 * (3.0 - n2)
    } else {
        1.0 / n2.sqrt()
    }
}

const THIRD: f64 = 1.0 / 3.0;

/// Three components, x, y, z.
type T3 = (f64, f64, f64);
/// Quaternion coordinates, (w, x, y, z).
type Q4 = (f64, f64, f64, f64);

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
    let q = (q.w, q.i, q.j, q.k);
    let w0 = st.omega_body_wrt_eci_rad_s;
    let w = (w0.x, w0.y, w0.z);
    let hw = st.wheel_h_nms;
    let (tau_w, no_split) = wheel_torques(g, &hw, cmd_nm, h);
    if !no_split {
        return g.step_split(st, h, tau_w, ctx, None);
    }
    let c = (p.j[0] * hh, p.j[1] * hh, p.j[2] * hh);
    let a = torque_term(p, c, &tau_w, q, w, hh, ctx);
    let al = (c.0 * p.d[0], c.1 * p.d[1], c.2 * p.d[2]);
    let [g1, g2, g3, g4] = stages(c, al, a, &hw, &tau_w, w, h, hh);
    let sum = (
        g1.0 + 2.0 * (g2.0 + g3.0),
        g1.1 + 2.0 * (g2.1 + g3.1),
        g1.2 + 2.0 * (g2.2 + g3.2),
    );
    st.omega_body_wrt_eci_rad_s = Vec3::new(
        w.0 + (sum.0 + g4.0) * THIRD,
        w.1 + (sum.1 + g4.1) * THIRD,
        w.2 + (sum.2 + g4.2) * THIRD,
    );
    let (iw, th) = rate_integrals(w, [g1, g2, g3, g4], sum, h);
    st.q_body_from_eci = rotate(q, th);
    let hw1 = &mut st.wheel_h_nms;
    hw1[0] = hw[0] + tau_w[0] * h;
    hw1[1] = hw[1] + tau_w[1] * h;
    hw1[2] = hw[2] + tau_w[2] * h;
    Vec3::new(iw.0, iw.1, iw.2)
}

/// `A = (c∘(d k))∘(p_yzx(n)∘p_zxy(n)) − c∘τ_w` (`c∘(τ_gg − τ_w)`; `0 − c∘τ_w`
/// without the gravity gradient or an orbit), with `n` the mid-step nadir
/// chord in the body axes predicted to mid-step (module doc).
#[inline(always)]
fn torque_term(
    p: &Principal,
    c: T3,
    tau_w: &[f64; MAX_WHEELS],
    q: Q4,
    w: T3,
    hh: f64,
    ctx: Option<&OrbitContext>,
) -> T3 {
    let (c0, c1, c2) = c;
    let ctw = (c0 * tau_w[0], c1 * tau_w[1], c2 * tau_w[2]);
    let (true, Some(cx)) = (p.torques.gravity_gradient(), ctx) else {
        return (0.0 - ctw.0, 0.0 - ctw.1, 0.0 - ctw.2);
    };
    let (qw, qx, qy, qz) = q;
    let (wx, wy, wz) = w;
    let vx = cx.r0_eci_m.x + cx.r1_eci_m.x;
    let vy = cx.r0_eci_m.y + cx.r1_eci_m.y;
    let vz = cx.r0_eci_m.z + cx.r1_eci_m.z;
    let (v2x, v2y, v2z) = (vx + vx, vy + vy, vz + vz);
    let ux = qy * v2z - qz * v2y;
    let uy = qz * v2x - qx * v2z;
    let uz = qx * v2y - qy * v2x;
    let n0x = (vx + qw * ux) + (qy * uz - qz * uy);
    let n0y = (vy + qw * uy) + (qz * ux - qx * uz);
    let n0z = (vz + qw * uz) + (qx * uy - qy * ux);
    let (wpx, wpy, wpz) = (wx * hh, wy * hh, wz * hh);
    let nx = n0x - (wpy * n0z - wpz * n0y);
    let ny = n0y - (wpz * n0x - wpx * n0z);
    let nz = n0z - (wpx * n0y - wpy * n0x);
    let k = gg_k(cx);
    let cdk = (c0 * (p.d[0] * k), c1 * (p.d[1] * k), c2 * (p.d[2] * k));
    (
        cdk.0 * (ny * nz) - ctw.0,
        cdk.1 * (nz * nx) - ctw.1,
        cdk.2 * (nx * ny) - ctw.2,
    )
}

/// The four RK4 stages `g1 … g4` (module doc), expanded about `ω0`: the
/// stage constants `(G, P, K)` for the wheel momenta at `s = 0, h/2, h`,
/// then each stage from the previous one's increment.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn stages(
    c: T3,
    al: T3,
    a: T3,
    hw: &[f64; MAX_WHEELS],
    tau_w: &[f64; MAX_WHEELS],
    w: T3,
    h: f64,
    hh: f64,
) -> [T3; 4] {
    let (c0, c1, c2) = c;
    let (wx, wy, wz) = w;
    // The stage constants about ω0 for the wheel momenta b (β1 = c∘p_yzx(b),
    // β2 = c∘p_zxy(b)): (G, P, K).
    let consts = |b: T3| -> (T3, T3, T3) {
        let (b1, b2) = (
            (c0 * b.1, c1 * b.2, c2 * b.0),
            (c0 * b.2, c1 * b.0, c2 * b.1),
        );
        let k = (al.0 * wz + b2.0, al.1 * wx + b2.1, al.2 * wy + b2.2);
        (
            (
                a.0 + (b1.0 * wz - wy * k.0),
                a.1 + (b1.1 * wx - wz * k.1),
                a.2 + (b1.2 * wy - wx * k.2),
            ),
            (b1.0 - al.0 * wy, b1.1 - al.1 * wz, b1.2 - al.2 * wx),
            k,
        )
    };
    let (gs, _, _) = consts((hw[0], hw[1], hw[2]));
    let (gm, pm, km) = consts((
        hw[0] + tau_w[0] * hh,
        hw[1] + tau_w[1] * hh,
        hw[2] + tau_w[2] * hh,
    ));
    let (ge, pe, ke) = consts((
        hw[0] + tau_w[0] * h,
        hw[1] + tau_w[1] * h,
        hw[2] + tau_w[2] * h,
    ));
    #[inline(always)]
    fn stage(d: T3, g: T3, p: T3, k: T3, al: T3) -> T3 {
        (
            (g.0 + p.0 * d.2) - d.1 * (k.0 + al.0 * d.2),
            (g.1 + p.1 * d.0) - d.2 * (k.1 + al.1 * d.0),
            (g.2 + p.2 * d.1) - d.0 * (k.2 + al.2 * d.1),
        )
    }
    let g1 = gs;
    let g2 = stage(g1, gm, pm, km, al);
    let g3 = stage(g2, gm, pm, km, al);
    let g4 = stage((g3.0 + g3.0, g3.1 + g3.1, g3.2 + g3.2), ge, pe, ke, al);
    [g1, g2, g3, g4]
}

/// `∫ω dt = ω0 h + ((g1 + g2) + g3) h/3` and the Magnus vector
/// `Θ = (∫ω dt + w' × S) + w' × g4`, `w' = ω0 h²/36` (module doc).
#[inline(always)]
fn rate_integrals(w: T3, g: [T3; 4], sum: T3, h: f64) -> (T3, T3) {
    let (wx, wy, wz) = w;
    let [g1, g2, g3, g4] = g;
    let h3 = h * THIRD;
    let ix = wx * h + ((g1.0 + g2.0) + g3.0) * h3;
    let iy = wy * h + ((g1.1 + g2.1) + g3.1) * h3;
    let iz = wz * h + ((g1.2 + g2.2) + g3.2) * h3;
    let h2_36 = h * h * (1.0 / 36.0);
    let (px, py, pz) = (wx * h2_36, wy * h2_36, wz * h2_36);
    let thx = (ix + (py * sum.2 - pz * sum.1)) + (py * g4.2 - pz * g4.1);
    let thy = (iy + (pz * sum.0 - px * sum.2)) + (pz * g4.0 - px * g4.2);
    let thz = (iz + (px * sum.1 - py * sum.0)) + (px * g4.1 - py * g4.0);
    ((ix, iy, iz), (thx, thy, thz))
}

/// `q1 = (c', −s' Θ) ⊗ q0` with ν, the renormalisation of `q0`, folded into
/// `c'` and `s'` (module doc).
#[inline(always)]
fn rotate(q: Q4, th: T3) -> Quat {
    let (qw, qx, qy, qz) = q;
    let (thx, thy, thz) = th;
    let n2 = (qx * qx + qz * qz) + (qy * qy + qw * qw);
    let phi2 = (thx * thx + thz * thz) + thy * thy;
    let (c, so) = rotation_terms(phi2, renormalisation(n2));
    let tq = (thx * qx + thz * qz) + thy * qy;
    let mx = thx * qw + (thy * qz - thz * qy);
    let my = thy * qw + (thz * qx - thx * qz);
    let mz = thz * qw + (thx * qy - thy * qx);
    Quat::new_unchecked(Quaternion::new(
        c * qw + so * tq,
        qx * c - mx * so,
        qy * c - my * so,
        qz * c - mz * so,
    ))
}

#[cfg(target_arch = "x86_64")]
pub(super) mod avx2 {
    //! The AVX2 copy of [`super::step_scalar`]: x, y, z in lanes 0–2 of a
    //! `__m256d` (lane 3 is carried along and never read into lanes 0–2),
    //! split into the scalar copy's parts ([`torque_term`], [`stages`],
    //! [`rate_integrals`], [`rotate`]), each lane for lane the scalar part.
    //!
    //! Loads and stores of the state are written out so that each load
    //! reads exactly what one earlier store wrote (the quaternion and the
    //! wheel momenta 32 bytes at a time, the rate 16 + 8 bytes, the orbit
    //! positions 8 bytes at a time whatever wrote them): a load that spans
    //! several stores is not forwarded from them and waits, and on the
    //! step's dependency chain that cost about a fifth of the world step.
    //!
    //! # Safety
    //! Every `unsafe fn` here has one contract: **its caller runs with AVX2
    //! enabled** (`#[target_feature(enable = "avx2")]`, on a CPU that has
    //! it). They are `#[inline(always)]`, so their intrinsics are compiled
    //! into that caller with its features; an AVX2 instruction on a CPU
    //! without AVX2 is undefined behaviour, which the run-time check behind
    //! every entry ([`super::Principal::avx2_available`], made when the
    //! gyrostat is built) rules out. The only memory they touch is through
    //! references (the state, the orbit positions, local arrays), within
    //! the referenced objects, as each `SAFETY` comment says.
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
        // SAFETY: AVX2 is enabled (the module's contract); a `Vec3` is three
        // contiguous f64 (nalgebra array storage), so the 16-byte load at `p`
        // reads x, y and the 8-byte load at `p + 2` reads z, inside `*v`.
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
        // SAFETY: AVX2 is enabled (the module's contract); as in `load_own`,
        // the stores write the 24 bytes of `*v`, which `&mut` lets us write.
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
        // SAFETY: each pointer comes from a reference to an initialised,
        // aligned f64, valid for the read.
        let (x, y, z) = unsafe {
            (
                core::ptr::read_volatile(&v.x),
                core::ptr::read_volatile(&v.y),
                core::ptr::read_volatile(&v.z),
            )
        };
        // SAFETY: AVX2 is enabled (the module's contract); registers only.
        unsafe { _mm256_set_pd(0.0, z, y, x) }
    }

    /// Four f64 at `p` (32 bytes, unaligned).
    #[inline(always)]
    unsafe fn load4(p: &[f64; 4]) -> __m256d {
        // SAFETY: AVX2 is enabled (the module's contract); `p` is four
        // contiguous f64, the 32 bytes read.
        unsafe { _mm256_loadu_pd(p.as_ptr()) }
    }

    /// Store four f64 at `p` (32 bytes, unaligned).
    #[inline(always)]
    unsafe fn store4(p: &mut [f64; 4], x: __m256d) {
        // SAFETY: AVX2 is enabled (the module's contract); `p` is four
        // contiguous, writable f64, the 32 bytes written.
        unsafe { _mm256_storeu_pd(p.as_mut_ptr(), x) }
    }

    /// The lanes of `v`.
    #[inline(always)]
    unsafe fn lanes(v: __m256d) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: AVX2 is enabled (this function's contract, passed on).
        unsafe { store4(&mut out, v) };
        out
    }

    /// `(v_x + v_z) + v_y` (the reductions' order) in every lane.
    #[inline(always)]
    unsafe fn hsum_xzy(v: __m256d) -> __m256d {
        // SAFETY: AVX2 is enabled (the module's contract); registers only.
        unsafe {
            add!(
                add!(
                    _mm256_permute4x64_pd::<0b00_00_00_00>(v),
                    _mm256_permute4x64_pd::<0b10_10_10_10>(v)
                ),
                _mm256_permute4x64_pd::<0b01_01_01_01>(v)
            )
        }
    }

    /// [`super::step_scalar`] compiled for AVX2 (the entry of
    /// [`Gyrostat::step`](super::super::Gyrostat::step) on an AVX2 CPU; a
    /// caller without AVX2 enabled must call it in an `unsafe` block, having
    /// checked that the CPU has AVX2).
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
        // SAFETY: this function runs with AVX2 enabled (its attribute), which
        // is `step_body`'s contract.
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
        let q_coords: &[f64; 4] = st
            .q_body_from_eci
            .as_ref()
            .coords
            .as_slice()
            .try_into()
            .expect("four coordinates");
        // SAFETY: the caller runs with AVX2 (this function's contract), which
        // every intrinsic and helper below needs; memory is touched only
        // through the helpers' references (see theirs).
        unsafe {
            let qv = load4(q_coords);
            let q = Lanes::of(qv);
            let w = Lanes::of(load_own(&st.omega_body_wrt_eci_rad_s));
            let vhh = _mm256_set1_pd(hh);
            let hwv = load4(&st.wheel_h_nms);
            let (tau_w, no_split) = wheel_torques(g, &st.wheel_h_nms, cmd_nm, h);
            if !no_split {
                return g.step_split(st, h, tau_w, ctx, None);
            }
            let tw = load4(&tau_w);
            let c = mul!(_mm256_set_pd(0.0, p.j[2], p.j[1], p.j[0]), vhh);
            let a = torque_term(p, c, mul!(c, tw), &q, w.v, vhh, ctx);
            let al = mul!(c, _mm256_set_pd(0.0, p.d[2], p.d[1], p.d[0]));
            let vh = _mm256_set1_pd(h);
            let [g1, g2, g3, g4] = stages(c, al, a, hwv, tw, &w, vhh, vh);
            let sum = add!(g1, mul!(_mm256_set1_pd(2.0), add!(g2, g3)));
            let w1 = add!(w.v, mul!(add!(sum, g4), _mm256_set1_pd(THIRD)));
            let (iw, th) = rate_integrals(w.v, [g1, g2, g3], g4, sum, h, vh);
            let q1 = rotate(&q, th);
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

    /// A vector with its two permutations (`v`, `p_yzx(v)`, `p_zxy(v)`), and
    /// for the quaternion `(x, y, z, w)` its `w` in every lane.
    #[derive(Clone, Copy)]
    struct Lanes {
        v: __m256d,
        yzx: __m256d,
        zxy: __m256d,
        w: __m256d,
    }

    impl Lanes {
        #[inline(always)]
        unsafe fn of(v: __m256d) -> Lanes {
            // SAFETY: AVX2 is enabled (the module's contract); registers only.
            unsafe {
                Lanes {
                    v,
                    yzx: yzx!(v),
                    zxy: zxy!(v),
                    w: _mm256_permute4x64_pd::<0b11_11_11_11>(v),
                }
            }
        }
    }

    /// [`super::torque_term`], lane for lane (`ctw = c∘τ_w`).
    #[inline(always)]
    unsafe fn torque_term(
        p: &Principal,
        c: __m256d,
        ctw: __m256d,
        q: &Lanes,
        w: __m256d,
        vhh: __m256d,
        ctx: Option<&OrbitContext>,
    ) -> __m256d {
        // SAFETY: AVX2 is enabled (the module's contract); registers, and
        // the orbit positions through `load_foreign`'s references.
        unsafe {
            let (true, Some(cx)) = (p.torques.gravity_gradient(), ctx) else {
                return sub!(_mm256_setzero_pd(), ctw);
            };
            let v = add!(load_foreign(&cx.r0_eci_m), load_foreign(&cx.r1_eci_m));
            let v2 = add!(v, v);
            let u = cross!(q.yzx, q.zxy, v2);
            let (u_yzx, u_zxy) = (yzx!(u), zxy!(u));
            // n0 and its two permutations, each formed directly
            // (p_yzx(a × b) = p_zxy(a)∘b − a∘p_zxy(b),
            // p_zxy(a × b) = a∘p_yzx(b) − p_yzx(a)∘b: the same products).
            let n0 = add!(
                add!(v, mul!(q.w, u)),
                sub!(mul!(q.yzx, u_zxy), mul!(q.zxy, u_yzx))
            );
            let n0_yzx = add!(
                add!(yzx!(v), mul!(q.w, u_yzx)),
                sub!(mul!(q.zxy, u), mul!(q.v, u_zxy))
            );
            let n0_zxy = add!(
                add!(zxy!(v), mul!(q.w, u_zxy)),
                sub!(mul!(q.v, u_yzx), mul!(q.yzx, u))
            );
            let wp = mul!(w, vhh);
            let (wp_yzx, wp_zxy) = (yzx!(wp), zxy!(wp));
            let n_yzx = sub!(n0_yzx, sub!(mul!(wp_zxy, n0), mul!(wp, n0_zxy)));
            let n_zxy = sub!(n0_zxy, sub!(mul!(wp, n0_yzx), mul!(wp_yzx, n0)));
            let k = _mm256_set1_pd(gg_k(cx));
            let cdk = mul!(c, mul!(_mm256_set_pd(0.0, p.d[2], p.d[1], p.d[0]), k));
            sub!(mul!(cdk, mul!(n_yzx, n_zxy)), ctw)
        }
    }

    /// [`super::stages`], lane for lane.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn stages(
        c: __m256d,
        al: __m256d,
        a: __m256d,
        hwv: __m256d,
        tw: __m256d,
        w: &Lanes,
        vhh: __m256d,
        vh: __m256d,
    ) -> [__m256d; 4] {
        // SAFETY: AVX2 is enabled (the module's contract); registers only.
        unsafe {
            let al_wz = mul!(al, w.zxy);
            let al_wy = mul!(al, w.yzx);
            // The stage constants about ω0 for the wheel momenta b: (G, P, K).
            // (Macros, not closures: a closure called three times may be left
            // out of line, compiled without AVX2, at ~5× the cost of the step.)
            macro_rules! consts {
                ($b:expr) => {{
                    let b = $b;
                    let (b1, b2) = (mul!(c, yzx!(b)), mul!(c, zxy!(b)));
                    let k = add!(al_wz, b2);
                    (
                        add!(a, sub!(mul!(b1, w.zxy), mul!(w.yzx, k))),
                        sub!(b1, al_wy),
                        k,
                    )
                }};
            }
            let (gs, _, _) = consts!(hwv);
            let (gm, pm, km) = consts!(add!(hwv, mul!(tw, vhh)));
            let (ge, pe, ke) = consts!(add!(hwv, mul!(tw, vh)));
            macro_rules! stage {
                ($d:expr, $g:expr, $p:expr, $k:expr) => {{
                    let d = $d;
                    let (d_yzx, d_zxy) = (yzx!(d), zxy!(d));
                    sub!(
                        add!($g, mul!($p, d_zxy)),
                        mul!(d_yzx, add!($k, mul!(al, d_zxy)))
                    )
                }};
            }
            let g1 = gs;
            let g2 = stage!(g1, gm, pm, km);
            let g3 = stage!(g2, gm, pm, km);
            let g4 = stage!(add!(g3, g3), ge, pe, ke);
            [g1, g2, g3, g4]
        }
    }

    /// [`super::rate_integrals`], lane for lane: `(∫ω dt, Θ)`.
    #[inline(always)]
    unsafe fn rate_integrals(
        w: __m256d,
        g: [__m256d; 3],
        g4: __m256d,
        sum: __m256d,
        h: f64,
        vh: __m256d,
    ) -> (__m256d, __m256d) {
        let [g1, g2, g3] = g;
        // SAFETY: AVX2 is enabled (the module's contract); registers only.
        unsafe {
            let iw = add!(
                mul!(w, vh),
                mul!(add!(add!(g1, g2), g3), _mm256_set1_pd(h * THIRD))
            );
            let wp = mul!(w, _mm256_set1_pd(h * h * (1.0 / 36.0)));
            let (wp_yzx, wp_zxy) = (yzx!(wp), zxy!(wp));
            let th = add!(
                add!(iw, cross!(wp_yzx, wp_zxy, sum)),
                cross!(wp_yzx, wp_zxy, g4)
            );
            (iw, th)
        }
    }

    /// [`super::rotate`], lane for lane: `q1` as `(x, y, z, w)`.
    #[inline(always)]
    unsafe fn rotate(q: &Lanes, th: __m256d) -> __m256d {
        // SAFETY: AVX2 is enabled (the module's contract); registers, and a
        // local array through `lanes`.
        unsafe {
            let qq = lanes(mul!(q.v, q.v));
            let n2 = (qq[0] + qq[2]) + (qq[1] + qq[3]);
            let cn = renormalisation(n2);
            let p2 = hsum_xzy(mul!(th, th));
            let phi2 = _mm256_cvtsd_f64(p2);
            let (cc, so) = if phi2 < 1e-4 {
                // `rotation_terms`' series in every lane.
                let pp = mul!(p2, p2);
                macro_rules! k {
                    ($x:expr) => {
                        _mm256_set1_pd(cn * $x)
                    };
                }
                (
                    add!(
                        sub!(k!(1.0), mul!(p2, k!(0.125))),
                        mul!(pp, k!(1.0 / 384.0))
                    ),
                    add!(
                        sub!(k!(0.5), mul!(p2, k!(1.0 / 48.0))),
                        mul!(pp, k!(1.0 / 3840.0))
                    ),
                )
            } else {
                let (cc, so) = rotation_terms(phi2, cn);
                (_mm256_set1_pd(cc), _mm256_set1_pd(so))
            };
            let tq = hsum_xzy(mul!(th, q.v));
            let m = add!(mul!(th, q.w), cross!(yzx!(th), zxy!(th), q.v));
            let q1v = sub!(mul!(q.v, cc), mul!(m, so));
            let qw1 = add!(mul!(cc, q.w), mul!(so, tq));
            _mm256_blend_pd::<0b1000>(q1v, qw1)
        }
    }
}
