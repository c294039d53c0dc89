//! # Attitude dynamics: rigid body + reaction wheels (gyrostat)
//!
//! * State ([`AttitudeState`]): `q_body_from_eci` (maps ECI coordinates to
//!   body coordinates), `ω` = body rate w.r.t. ECI in body axes (rad/s), and
//!   the wheel spin-axis angular momenta `h_w` (N m s, absolute: wheel spin
//!   inertia × wheel inertial spin rate).
//! * Inputs: commanded wheel torques `τ_c` (N m, positive spins the wheel up,
//!   zero-order hold over the step), external torques in body axes.
//! * Equations (gyrostat, Hughes, *Spacecraft Attitude Dynamics*, ch. 5):
//!   ```text
//!   I ω̇ = −ω × (I ω + A h_w) − A τ_w + τ_ext,     ḣ_w = τ_w
//!   q̇  = −½ (0, ω) ⊗ q          (q = q_body_from_eci, Hamilton, scalar first)
//!   τ_gg = 3 μ/r³ · n̂_b × (I n̂_b),  n̂_b = nadir (−r̂) in body axes
//!   ```
//!   `A` (3×n) holds the wheel spin axes in body axes: the three body axes
//!   ([`WheelLayout::ThreeOrthogonal`]) or four skewed wheels in a pyramid
//!   ([`WheelLayout::Pyramid4`]). `I` is the spacecraft inertia with the wheels'
//!   transverse inertia included (the wheel spin-axis inertia, ~0.01 kg m², is
//!   lumped into `I`; its double counting is < 1e-5 of `I`).
//! * Saturation: `τ_w = clamp(τ_c, ±τ_max)` (non-finite commands → 0); a wheel
//!   that reaches `±h_max` has its torque cut to zero exactly at that instant
//!   (the step is split at the crossing time, which is exact because `h_w` is
//!   linear in time under a constant torque) and stays at the limit while the
//!   command pushes outward. When `|h_w| + |τ_w| Δt < h_max` for every wheel
//!   no split can occur and the step is taken directly (the same arithmetic
//!   as the split loop's single full step, without its bookkeeping).
//! * Integration: classical RK4 on ω (Euler's equation) with `h_w(t)` known in
//!   closed form over the step, and the quaternion advanced by the 4th-order
//!   Magnus expansion `q1 = exp(−½Θ) ⊗ q0`, `Θ = ∫ω dt + (h²/12) ω0 × ω1`
//!   (∫ω from the cubic Hermite of the RK4 stage derivatives) — both fourth
//!   order, cheaper than RK4 on the 7-state (q, ω) system; q renormalised. The external torque
//!   (gravity gradient + disturbances) is evaluated **once per step** at the
//!   mid-step orbit position and the mid-step attitude predicted to first order
//!   (`n̂_b(mid) = n̂_b(0) − ½Δt ω × n̂_b(0)`): a midpoint rule, second order in
//!   Δt for that (slowly varying, ~1e-5 N m) term; the error per 32.768 ms step
//!   is ~Δt³ τ̈/I ≈ 1e-17 rad/s. The gyrostat terms are fully fourth order.
//!   The step also returns `∫ω dt` (the same cubic Hermite, locally O(h⁵)),
//!   what the world hands to the gyro model.
//! * Fast path: a principal-axes inertia with the three wheels on the body
//!   axes and no torque but the gravity gradient (the default spacecraft)
//!   takes a written-out copy of the same equations (`principal`: its
//!   Euler-equation stages expanded so that each stage's dependency chain on
//!   ω is short; a scalar copy, ≈ 510 instructions per step in
//!   `examples/truth_step.rs`, and a bit-identical AVX2 copy); its
//!   gravity gradient takes the mid-step nadir direction from the chord
//!   `r0 + r1` (no normalised nadirs; the same value to ~1e-10 relative).
//!
//! ## The step contract
//!
//! One attitude step, four copies ([`StepPath`], [`Gyrostat::step_path`]):
//! * `General`: RK4 with the inertia matrix (`rk4_with`) — any inertia, any
//!   wheel layout, every torque term;
//! * `Diagonal`: the same RK4 written out for a principal-axes inertia
//!   (`rk4_diag`) — any wheel layout, every torque term;
//! * `PrincipalScalar` and `PrincipalAvx2`: the fast path
//!   (`dynamics/principal.rs`), which evaluates the gravity gradient and no
//!   other torque.
//!
//! Which runs is decided by structure, not by a list of conditions:
//! * the external torques are the fields of one type, [`TorqueModel`]
//!   (`dynamics/torque.rs`): built from the configuration in one place,
//!   evaluated for the general and diagonal paths in one place;
//! * the fast path is built only from a `GravityGradientOnly` proof, which
//!   only [`TorqueModel`]'s `gravity_gradient_only` makes, by matching every
//!   field with no `..` and no `_` arm. A new torque term is a new field, and
//!   the crate does not compile until that match (and the builder, the
//!   evaluation, `needs_orbit`, `needs_env`) says what to do with it — so a
//!   new term cannot silently reach a copy that ignores it;
//! * the fast path also needs the inertia to be diagonal and the wheel
//!   layout to be `ThreeOrthogonal` (`Principal::new`, the layout matched
//!   exhaustively); the diagonal path needs the diagonal inertia only. Each
//!   path hands a step that may reach a wheel's momentum limit to the
//!   split loop ([`Gyrostat::step`] → `step_split`, general or diagonal RK4);
//! * the surface torques need the mid-step environment, so a model with
//!   them steps through [`Gyrostat::step_env`], which never takes the fast
//!   path (and the world asks the model, `needs_env`, which step to call).
//!
//! Every copy computes the same state to rounding, and the two fast-path
//! copies the same bits: `dynamics/equivalence_tests.rs` checks every path
//! against `General` over random inertias (principal and rotated), wheels
//! (three orthogonal, four in a pyramid), states, commands, chords and
//! torque terms, within a stated rounding allowance (the paths are one
//! discretisation, so their truncation errors cancel; the fast path's
//! chord form of the gravity gradient is allowed for separately), and the
//! wheel momenta and the AVX2 copy bit for bit. A test of the AVX2 copy on a
//! CPU without AVX2 says `SKIPPED: no AVX2 on this CPU` on the terminal
//! (and fails if `NADIR_REQUIRE_AVX2` is set).
//!
//! Unsafe code: only the AVX2 copy (intrinsics, and loads and stores
//! through pointers to the state) and the calls that enter it, each behind
//! the run-time AVX2 check made when the gyrostat is built; every `unsafe`
//! block states why it is sound (`#![deny(unsafe_op_in_unsafe_fn,
//! clippy::undocumented_unsafe_blocks)]` on the crate).
//!
//! * Disturbances ([`Disturbances`], all off by default): a constant body-frame
//!   torque; a residual magnetic dipole `τ = m × B_b` in a non-tilted
//!   dipole field (`B = B0 (R_E/r)³ [3 (m̂_E·r̂) r̂ − m̂_E]`, m̂_E = −ẑ_ECI,
//!   B0 = 3.12e-5 T): simple and honest, good to the ~10° tilt of the real
//!   dipole; aerodynamic drag and solar radiation pressure on a flat-plate
//!   surface model (exponential atmosphere co-rotating with the Earth; Sun
//!   with parallax and eclipse), equations in [`crate::disturbances`]. Like
//!   the gravity gradient they are evaluated once per step at mid-step
//!   ([`Gyrostat::step_env`]; the world passes the mid-step velocity and Sun).
//! * Validation: [`Inertia::validate`] (finite, symmetric by construction,
//!   positive definite, triangle inequalities of the principal moments) and
//!   [`WheelConfig::validate`] give [`DynamicsError`] naming the field.
//! * Tests: unit tests here and `tests/val_dynamics.rs` (torque-free momentum and
//!   energy conservation, wheel momentum exchange, gravity-gradient closed
//!   form, saturation limits, pitch libration frequency).

pub use crate::disturbances::{DisturbanceEnv, Plate, MAX_PLATES};
use crate::{Mat3, Quat, Vec3};
use nadir_geometry::consts::{MU_EARTH_M3_S2, R_EARTH_M};
use nadir_geometry::small_angle::half_angle_cos_sinc;
use nadir_geometry::Quaternion;
use nadir_interfaces::MAX_WHEELS;

#[cfg(test)]
mod equivalence_tests;
mod principal;
mod torque;
use principal::Principal;
use torque::GgInertia;
pub use torque::TorqueModel;

/// A bad parameter: names the field, the value and the allowed range.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum DynamicsError {
    /// A parameter outside its allowed range (or NaN / infinite).
    #[error("spacecraft parameter `{field}` = {value} is outside the allowed range {range}")]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// Offending value.
        value: f64,
        /// Allowed range, human readable.
        range: &'static str,
    },
}

/// Inertia tensor about the centre of mass, body axes, kg m². `xy`, `xz`,
/// `yz` are the tensor's off-diagonal elements (`I[0][1]` etc., i.e. minus
/// the products of inertia).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Inertia {
    /// I_xx (roll), kg m².
    pub xx: f64,
    /// I_yy (pitch), kg m².
    pub yy: f64,
    /// I_zz (yaw), kg m².
    pub zz: f64,
    /// Tensor element I_xy, kg m².
    #[serde(default)]
    pub xy: f64,
    /// Tensor element I_xz, kg m².
    #[serde(default)]
    pub xz: f64,
    /// Tensor element I_yz, kg m².
    #[serde(default)]
    pub yz: f64,
}

impl Inertia {
    /// Table 1 (docs/model.md#table-1): I_xx = 1419 (roll), I_yy = 1025 (pitch), I_zz = 1920 (yaw), principal.
    pub fn table1() -> Inertia {
        Inertia {
            xx: 1419.0,
            yy: 1025.0,
            zz: 1920.0,
            xy: 0.0,
            xz: 0.0,
            yz: 0.0,
        }
    }
    /// The tensor as a matrix.
    pub fn matrix(&self) -> Mat3 {
        Mat3::new(
            self.xx, self.xy, self.xz, self.xy, self.yy, self.yz, self.xz, self.yz, self.zz,
        )
    }
    /// Finite, positive definite, principal moments obey the triangle inequalities.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        for (field, v) in [
            ("inertia.xx", self.xx),
            ("inertia.yy", self.yy),
            ("inertia.zz", self.zz),
            ("inertia.xy", self.xy),
            ("inertia.xz", self.xz),
            ("inertia.yz", self.yz),
        ] {
            if !v.is_finite() {
                return Err(DynamicsError::OutOfRange {
                    field,
                    value: v,
                    range: "finite",
                });
            }
        }
        for (field, v) in [
            ("inertia.xx", self.xx),
            ("inertia.yy", self.yy),
            ("inertia.zz", self.zz),
        ] {
            if v <= 0.0 {
                return Err(DynamicsError::OutOfRange {
                    field,
                    value: v,
                    range: "(0, ∞) kg m²",
                });
            }
        }
        let ev = self.matrix().symmetric_eigenvalues();
        let (mut l0, mut l1, mut l2) = (ev[0], ev[1], ev[2]);
        if l0 > l1 {
            core::mem::swap(&mut l0, &mut l1);
        }
        if l1 > l2 {
            core::mem::swap(&mut l1, &mut l2);
        }
        if l0 > l1 {
            core::mem::swap(&mut l0, &mut l1);
        }
        if l0 <= 0.0 {
            return Err(DynamicsError::OutOfRange {
                field: "inertia (smallest principal moment)",
                value: l0,
                range: "(0, ∞) kg m² (positive definite)",
            });
        }
        // Triangle inequality: largest ≤ sum of the other two (tolerance for rounding).
        if l2 > (l0 + l1) * (1.0 + 1e-12) {
            return Err(DynamicsError::OutOfRange {
                field: "inertia (largest principal moment)",
                value: l2,
                range: "≤ sum of the other two principal moments (triangle inequality)",
            });
        }
        Ok(())
    }
}

/// Wheel spin-axis layout.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum WheelLayout {
    /// Three wheels on the body x, y, z axes.
    ThreeOrthogonal,
    /// Four wheels with spin axes `(cos e cos α_k, cos e sin α_k, sin e)`,
    /// α_k = 45°, 135°, 225°, 315°, `e` = elevation above the body x–y plane.
    Pyramid4 {
        /// Elevation of the spin axes above the x–y plane, rad (0, π/2).
        elevation_rad: f64,
    },
}

/// Reaction wheels.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WheelConfig {
    /// Layout of the spin axes.
    pub layout: WheelLayout,
    /// Momentum limit per wheel, N m s (Table 1: 5).
    pub h_max_nms: f64,
    /// Torque limit per wheel, N m (Table 1: 0.05).
    pub tau_max_nm: f64,
}

impl WheelConfig {
    /// Table 1: three wheels on the body axes, 5 N m s, 0.05 N m.
    pub fn table1() -> WheelConfig {
        WheelConfig {
            layout: WheelLayout::ThreeOrthogonal,
            h_max_nms: 5.0,
            tau_max_nm: 0.05,
        }
    }
    /// Number of wheels.
    pub fn n_wheels(&self) -> usize {
        match self.layout {
            WheelLayout::ThreeOrthogonal => 3,
            WheelLayout::Pyramid4 { .. } => 4,
        }
    }
    /// Spin axes in body axes (unused entries zero).
    pub fn axes(&self) -> [Vec3; MAX_WHEELS] {
        match self.layout {
            WheelLayout::ThreeOrthogonal => [Vec3::x(), Vec3::y(), Vec3::z(), Vec3::zeros()],
            WheelLayout::Pyramid4 { elevation_rad } => {
                let (se, ce) = elevation_rad.sin_cos();
                let mut a = [Vec3::zeros(); MAX_WHEELS];
                for (k, ak) in a.iter_mut().enumerate() {
                    let az = core::f64::consts::FRAC_PI_4 + k as f64 * core::f64::consts::FRAC_PI_2;
                    *ak = Vec3::new(ce * az.cos(), ce * az.sin(), se);
                }
                a
            }
        }
    }
    /// Check the limits (finite, > 0) and the pyramid elevation (0, π/2).
    pub fn validate(&self) -> Result<(), DynamicsError> {
        if !(self.h_max_nms > 0.0 && self.h_max_nms.is_finite()) {
            return Err(DynamicsError::OutOfRange {
                field: "wheels.h_max_nms",
                value: self.h_max_nms,
                range: "(0, ∞) N m s",
            });
        }
        if !(self.tau_max_nm > 0.0 && self.tau_max_nm.is_finite()) {
            return Err(DynamicsError::OutOfRange {
                field: "wheels.tau_max_nm",
                value: self.tau_max_nm,
                range: "(0, ∞) N m",
            });
        }
        if let WheelLayout::Pyramid4 { elevation_rad } = self.layout {
            if !(elevation_rad > 0.0 && elevation_rad < core::f64::consts::FRAC_PI_2) {
                return Err(DynamicsError::OutOfRange {
                    field: "wheels.layout.elevation_rad",
                    value: elevation_rad,
                    range: "(0, π/2) rad",
                });
            }
        }
        Ok(())
    }
}

/// Optional named disturbance torques (all off by default).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Disturbances {
    /// Constant torque in body axes, N m (a generic bias disturbance).
    pub constant_body_torque_nm: [f64; 3],
    /// Residual magnetic dipole in body axes, A m² (torque `m × B` in the
    /// non-tilted dipole field, see the module docs).
    pub residual_dipole_body_am2: [f64; 3],
    /// Aerodynamic drag torque on the plates ([`crate::disturbances`]).
    pub aerodynamic: bool,
    /// Drag coefficient `C_D` of every plate (2.2: the usual free-molecular value).
    pub drag_coefficient: f64,
    /// Solar-radiation-pressure torque on the plates ([`crate::disturbances`]).
    pub solar_pressure: bool,
    /// The surface model: the first `n_plates` entries are used.
    pub plates: [Plate; MAX_PLATES],
    /// Number of plates in use (0..=[`MAX_PLATES`]).
    pub n_plates: usize,
}

impl Default for Disturbances {
    fn default() -> Self {
        Disturbances {
            constant_body_torque_nm: [0.0; 3],
            residual_dipole_body_am2: [0.0; 3],
            aerodynamic: false,
            drag_coefficient: 2.2,
            solar_pressure: false,
            plates: [Plate::default(); MAX_PLATES],
            n_plates: 0,
        }
    }
}

impl Disturbances {
    /// True if any disturbance is on.
    pub fn any(&self) -> bool {
        self.constant_body_torque_nm
            .iter()
            .chain(self.residual_dipole_body_am2.iter())
            .any(|v| *v != 0.0)
            || self.needs_env()
    }
    /// True if a surface torque (aerodynamic or solar pressure) is on, i.e.
    /// the step needs the [`DisturbanceEnv`].
    pub fn needs_env(&self) -> bool {
        (self.aerodynamic || self.solar_pressure) && self.n_plates > 0
    }
    /// The plates in use.
    pub fn plates(&self) -> &[Plate] {
        &self.plates[..self.n_plates.min(MAX_PLATES)]
    }
    fn validate(&self) -> Result<(), DynamicsError> {
        let err = |field: &'static str, value: f64, range: &'static str| {
            Err(DynamicsError::OutOfRange {
                field,
                value,
                range,
            })
        };
        for (field, v) in [
            (
                "disturbances.constant_body_torque_nm",
                &self.constant_body_torque_nm,
            ),
            (
                "disturbances.residual_dipole_body_am2",
                &self.residual_dipole_body_am2,
            ),
        ] {
            for x in v {
                if !x.is_finite() {
                    return err(field, *x, "finite");
                }
            }
        }
        if !(self.drag_coefficient > 0.0 && self.drag_coefficient <= 10.0) {
            return err(
                "disturbances.drag_coefficient",
                self.drag_coefficient,
                "(0, 10]",
            );
        }
        if self.n_plates > MAX_PLATES {
            return err(
                "disturbances.n_plates",
                self.n_plates as f64,
                "0 ..= 16 (MAX_PLATES)",
            );
        }
        for p in self.plates() {
            if !(p.area_m2 >= 0.0 && p.area_m2 <= 1e3) {
                return err("disturbances.plates.area_m2", p.area_m2, "[0, 1000] m²");
            }
            let n2: f64 = p.normal_body.iter().map(|x| x * x).sum();
            let dn = (n2.sqrt() - 1.0).abs();
            if dn.is_nan() || dn > 1e-6 {
                return err(
                    "disturbances.plates.normal_body",
                    n2.sqrt(),
                    "a unit vector (norm 1 ± 1e-6)",
                );
            }
            for c in p.centre_body_m {
                if !(c.is_finite() && c.abs() <= 100.0) {
                    return err("disturbances.plates.centre_body_m", c, "[-100, 100] m");
                }
            }
            if !(0.0..=1.0).contains(&p.specular) {
                return err("disturbances.plates.specular", p.specular, "[0, 1]");
            }
            if !(0.0..=1.0).contains(&p.diffuse) {
                return err("disturbances.plates.diffuse", p.diffuse, "[0, 1]");
            }
            if p.specular + p.diffuse > 1.0 {
                return err(
                    "disturbances.plates.specular + diffuse",
                    p.specular + p.diffuse,
                    "<= 1 (the rest is absorbed)",
                );
            }
        }
        Ok(())
    }
}

/// Equatorial dipole field strength at R_E, T (IGRF ~2000: g10 ≈ −29 600 nT,
/// total dipole ≈ 30 000 nT; 3.12e-5 T is the conventional round value).
pub const DIPOLE_B0_T: f64 = 3.12e-5;

/// Earth magnetic field of a non-tilted dipole (dipole moment along −z_ECI),
/// ECI, T: `B = B0 (R_E/r)³ [3 (m̂·r̂) r̂ − m̂]`, m̂ = −ẑ.
pub fn dipole_field_eci_t(r_eci_m: &Vec3) -> Vec3 {
    let rn = r_eci_m.norm();
    let rh = r_eci_m / rn;
    let m = Vec3::new(0.0, 0.0, -1.0);
    (rh * (3.0 * m.dot(&rh)) - m) * (DIPOLE_B0_T * (R_EARTH_M / rn).powi(3))
}

/// Everything about the spacecraft the dynamics need.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpacecraftConfig {
    /// Inertia tensor (body axes).
    pub inertia: Inertia,
    /// Reaction wheels.
    pub wheels: WheelConfig,
    /// Apply the gravity-gradient torque.
    pub gravity_gradient: bool,
    /// Optional disturbances.
    #[serde(default)]
    pub disturbances: Disturbances,
}

impl SpacecraftConfig {
    /// Table 1 spacecraft with gravity gradient on, no other disturbances.
    pub fn table1() -> SpacecraftConfig {
        SpacecraftConfig {
            inertia: Inertia::table1(),
            wheels: WheelConfig::table1(),
            gravity_gradient: true,
            disturbances: Disturbances::default(),
        }
    }
    /// Validate inertia, wheels and disturbances.
    pub fn validate(&self) -> Result<(), DynamicsError> {
        self.inertia.validate()?;
        self.wheels.validate()?;
        self.disturbances.validate()
    }
}

/// Attitude state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeState {
    /// Maps ECI coordinates to body coordinates.
    pub q_body_from_eci: Quat,
    /// Body angular velocity w.r.t. ECI, body axes, rad/s.
    pub omega_body_wrt_eci_rad_s: Vec3,
    /// Wheel spin-axis momenta, N m s (unused entries 0).
    pub wheel_h_nms: [f64; MAX_WHEELS],
}

/// Orbit information for the external torques over one step: the position
/// (ECI, m) and its reciprocal norm at the start and end of the step, from
/// which the torques form what they need ([`Self::nadir0_eci`],
/// [`Self::nadir1_eci`], [`Self::gg_k_s2`], [`Self::r_mid_eci_m`]; the
/// principal fast path uses `r0 + r1` directly, see `dynamics/principal.rs`).
/// Built without arithmetic, so the per-event cost is a few stores.
#[derive(Clone, Copy, Debug)]
pub struct OrbitContext {
    /// Position at the step start, ECI, m.
    pub r0_eci_m: Vec3,
    /// Position at the step end, ECI, m.
    pub r1_eci_m: Vec3,
    /// `1/|r0|`, 1/m.
    pub inv_r0: f64,
    /// `1/|r1|`, 1/m.
    pub inv_r1: f64,
}

impl OrbitContext {
    /// Context for a step from `r0` to `r1`.
    #[inline]
    pub fn from_positions(r0: &Vec3, r1: &Vec3) -> OrbitContext {
        Self::from_positions_inv(r0, 1.0 / r0.norm(), r1, 1.0 / r1.norm())
    }
    /// Same with the reciprocal norms `1/|r0|`, `1/|r1|` given (no division).
    #[inline]
    pub fn from_positions_inv(r0: &Vec3, inv0: f64, r1: &Vec3, inv1: f64) -> OrbitContext {
        OrbitContext {
            r0_eci_m: *r0,
            r1_eci_m: *r1,
            inv_r0: inv0,
            inv_r1: inv1,
        }
    }
    /// −r̂ at the step start, ECI.
    #[inline]
    pub fn nadir0_eci(&self) -> Vec3 {
        -self.r0_eci_m * self.inv_r0
    }
    /// −r̂ at the step end, ECI.
    #[inline]
    pub fn nadir1_eci(&self) -> Vec3 {
        -self.r1_eci_m * self.inv_r1
    }
    /// `1/r_mid ≈ ½(1/r0 + 1/r1)`, exact to O((Δr/r)²) ≈ 1e-14 per event, 1/m.
    #[inline]
    pub fn inv_r_mid(&self) -> f64 {
        0.5 * (self.inv_r0 + self.inv_r1)
    }
    /// 3 μ / r³ at mid-step, 1/s².
    #[inline]
    pub fn gg_k_s2(&self) -> f64 {
        let im = self.inv_r_mid();
        3.0 * MU_EARTH_M3_S2 * im * im * im
    }
    /// Position at mid-step (chord midpoint), ECI, m (for the magnetic field).
    #[inline]
    pub fn r_mid_eci_m(&self) -> Vec3 {
        (self.r0_eci_m + self.r1_eci_m) * 0.5
    }
}

/// Gravity-gradient torque, body axes, N m: `3μ/r³ n̂_b × (I n̂_b)`.
#[inline]
pub fn gravity_gradient_torque(inertia: &Mat3, nadir_body: &Vec3, k_3mu_r3: f64) -> Vec3 {
    nadir_body.cross(&(inertia * nadir_body)) * k_3mu_r3
}

/// The gyrostat: precomputed matrices and limits. No allocation in `step`.
#[derive(Clone, Debug)]
pub struct Gyrostat {
    i: Mat3,
    i_inv: Mat3,
    diag: Option<(Vec3, Vec3)>,
    axes: [Vec3; MAX_WHEELS],
    n_wheels: usize,
    h_max: f64,
    tau_max: f64,
    /// Every external torque term (the one place they are defined).
    torques: TorqueModel,
    /// Wheel spin axes are the body axes (`A = I`): `A h = h` exactly.
    axes_identity: bool,
    /// `(I_z − I_y, I_x − I_z, I_y − I_x)` (used with a diagonal inertia).
    i_diff: Vec3,
    /// The fast path (`principal`), built only from the torque model's
    /// proof that it has no term but the gravity gradient, for a
    /// principal-axes inertia with the three wheels on the body axes.
    principal: Option<Principal>,
}

/// Which copy of the attitude step a [`Gyrostat`] takes (the step contract
/// of the module docs). All give the same state to rounding
/// (`dynamics/equivalence_tests.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepPath {
    /// RK4 with the inertia matrix: any inertia, any wheels, every torque.
    General,
    /// RK4 written out for a principal-axes inertia: any wheels, every torque.
    Diagonal,
    /// The principal fast path's scalar copy: principal-axes inertia, the
    /// three wheels on the body axes, no torque but the gravity gradient.
    PrincipalScalar,
    /// Its AVX2 copy (the same bits as the scalar copy).
    PrincipalAvx2,
}

impl Gyrostat {
    /// Build from a validated configuration.
    pub fn new(cfg: &SpacecraftConfig) -> Result<Gyrostat, DynamicsError> {
        cfg.validate()?;
        let i = cfg.inertia.matrix();
        let i_inv = i.try_inverse().ok_or(DynamicsError::OutOfRange {
            field: "inertia",
            value: i.determinant(),
            range: "non-singular",
        })?;
        let diag = if cfg.inertia.xy == 0.0 && cfg.inertia.xz == 0.0 && cfg.inertia.yz == 0.0 {
            Some((
                Vec3::new(cfg.inertia.xx, cfg.inertia.yy, cfg.inertia.zz),
                Vec3::new(
                    1.0 / cfg.inertia.xx,
                    1.0 / cfg.inertia.yy,
                    1.0 / cfg.inertia.zz,
                ),
            ))
        } else {
            None
        };
        let torques = TorqueModel::from_config(cfg);
        Ok(Gyrostat {
            i,
            i_inv,
            diag,
            axes: cfg.wheels.axes(),
            n_wheels: cfg.wheels.n_wheels(),
            h_max: cfg.wheels.h_max_nms,
            tau_max: cfg.wheels.tau_max_nm,
            torques,
            axes_identity: cfg.wheels.layout == WheelLayout::ThreeOrthogonal,
            i_diff: Vec3::new(
                cfg.inertia.zz - cfg.inertia.yy,
                cfg.inertia.xx - cfg.inertia.zz,
                cfg.inertia.yy - cfg.inertia.xx,
            ),
            principal: torques
                .gravity_gradient_only()
                .and_then(|only_gg| Principal::new(&cfg.inertia, &cfg.wheels, only_gg)),
        })
    }
    /// The external torque terms.
    pub fn torques(&self) -> &TorqueModel {
        &self.torques
    }
    /// The copy of the attitude step that [`Self::step`] takes
    /// ([`Self::step_env`] never takes the principal fast path).
    pub fn step_path(&self) -> StepPath {
        match (&self.principal, &self.diag) {
            (Some(p), _) if p.avx2 => StepPath::PrincipalAvx2,
            (Some(_), _) => StepPath::PrincipalScalar,
            (None, Some(_)) => StepPath::Diagonal,
            (None, None) => StepPath::General,
        }
    }
    /// Take at most the path `most` (in the order of [`StepPath`]: general,
    /// diagonal, principal scalar, principal AVX2) from now on, and return
    /// the path taken: `General` drops the diagonal form (its RK4 and its
    /// gravity gradient) as well as the fast path. A gyrostat never takes a
    /// more specialised path than the one it was built with. For tests.
    #[cfg(test)]
    pub(crate) fn restrict_path(&mut self, most: StepPath) -> StepPath {
        match most {
            StepPath::General => {
                self.principal = None;
                self.diag = None;
            }
            StepPath::Diagonal => self.principal = None,
            StepPath::PrincipalScalar => self.set_vector_path(false),
            StepPath::PrincipalAvx2 => {}
        }
        self.step_path()
    }
    /// Whether the attitude step takes its AVX2 copy (x86-64 CPUs with AVX2,
    /// fast path only; the same bits as the scalar copy).
    #[inline]
    pub fn vector_path(&self) -> bool {
        self.principal.is_some_and(|p| p.avx2)
    }
    /// Switch the AVX2 copy of the attitude step off (`false`) or back on
    /// (`true`, taken only where the CPU has AVX2). For tests and benchmarks:
    /// the results are the same bits either way.
    pub fn set_vector_path(&mut self, on: bool) {
        if let Some(p) = &mut self.principal {
            p.avx2 = on && Principal::avx2_available();
        }
    }
    /// Inertia matrix.
    pub fn inertia(&self) -> &Mat3 {
        &self.i
    }
    /// Number of wheels.
    pub fn n_wheels(&self) -> usize {
        self.n_wheels
    }
    /// Wheel spin axes (body).
    pub fn axes(&self) -> &[Vec3; MAX_WHEELS] {
        &self.axes
    }
    /// Momentum limit, N m s.
    pub fn h_max_nms(&self) -> f64 {
        self.h_max
    }
    /// Torque limit, N m.
    pub fn tau_max_nm(&self) -> f64 {
        self.tau_max
    }
    /// `A h` (body axes) for per-wheel values `h`.
    #[inline]
    pub fn wheels_to_body(&self, h: &[f64; MAX_WHEELS]) -> Vec3 {
        if self.axes_identity {
            return Vec3::new(h[0], h[1], h[2]);
        }
        let mut s = self.axes[0] * h[0] + self.axes[1] * h[1] + self.axes[2] * h[2];
        if self.n_wheels == 4 {
            s += self.axes[3] * h[3];
        }
        s
    }
    /// Total angular momentum (body + wheels) in ECI, N m s.
    pub fn momentum_eci(&self, st: &AttitudeState) -> Vec3 {
        st.q_body_from_eci.inverse()
            * (self.i * st.omega_body_wrt_eci_rad_s + self.wheels_to_body(&st.wheel_h_nms))
    }
    /// Body rotational kinetic energy ½ ωᵀ I ω, J.
    pub fn kinetic_energy(&self, st: &AttitudeState) -> f64 {
        0.5 * st
            .omega_body_wrt_eci_rad_s
            .dot(&(self.i * st.omega_body_wrt_eci_rad_s))
    }
    /// Saturated wheel torques actually applied for a command (torque limit;
    /// non-finite → 0; unused wheels 0). Momentum limits are applied in `step`.
    #[inline]
    pub fn limit_torque(&self, cmd: &[f64; MAX_WHEELS]) -> [f64; MAX_WHEELS] {
        let mut t = [0.0; MAX_WHEELS];
        for k in 0..self.n_wheels {
            t[k] = self.limited(cmd[k]);
        }
        t
    }

    /// One wheel's applied torque for a command `c`: `c.clamp(−τ_max, τ_max)`
    /// for finite `c` (one compare when within), 0 when not finite.
    #[inline(always)]
    fn limited(&self, c: f64) -> f64 {
        let a = c.abs();
        if a <= self.tau_max {
            c
        } else if a.is_finite() {
            self.tau_max.copysign(c)
        } else {
            0.0
        }
    }

    /// External torque (every term of [`TorqueModel`]) at the mid-point of
    /// the sub-step at the fraction `f_mid` of the step, for the attitude at
    /// its start predicted over `half_sub_dt` (half the sub-step, s).
    #[inline(always)]
    fn external_torque(
        &self,
        st: &AttitudeState,
        ctx: Option<&OrbitContext>,
        env: Option<&DisturbanceEnv>,
        f_mid: f64,
        half_sub_dt: f64,
    ) -> Vec3 {
        self.torques
            .evaluate(self.gg_inertia(), st, ctx, env, f_mid, half_sub_dt)
    }

    /// The inertia as the gravity gradient reads it (the diagonal form with
    /// a diagonal inertia).
    #[inline(always)]
    fn gg_inertia(&self) -> GgInertia<'_> {
        GgInertia {
            i: &self.i,
            principal_diff: self.diag.as_ref().map(|_| &self.i_diff),
        }
    }

    /// [`Self::external_torque_body`] in two parts: the gravity gradient and
    /// the disturbances (constant, dipole, drag, solar pressure), each
    /// evaluated on its own (their sum equals the total to rounding). For
    /// logs and torque budgets.
    pub fn external_torque_parts_body(
        &self,
        st: &AttitudeState,
        ctx: Option<&OrbitContext>,
        env: Option<&DisturbanceEnv>,
    ) -> (Vec3, Vec3) {
        self.torques
            .evaluate_parts(self.gg_inertia(), st, ctx, env, 0.5, 0.0)
    }

    /// The external torque (gravity gradient and every disturbance that is
    /// on) at the attitude `st` and the step's mid-point, body axes, N m:
    /// what [`Self::step_env`] holds over a step of zero length (no attitude
    /// prediction). For tests, logs and torque budgets.
    pub fn external_torque_body(
        &self,
        st: &AttitudeState,
        ctx: Option<&OrbitContext>,
        env: Option<&DisturbanceEnv>,
    ) -> Vec3 {
        self.external_torque(st, ctx, env, 0.5, 0.0)
    }

    /// Advance `st` by `dt_s` with the wheel command held constant. `ctx` is the
    /// orbit over the step (None: no orbit-dependent torques).
    ///
    /// Returns `∫ω dt` over the step (body axes, rad): the cubic-Hermite
    /// integral of the body rate that the Magnus update uses,
    /// `(h/2)(ω0 + ω1) + (h²/12)(k1 − k4)` (summed over the sub-steps of a
    /// split step), locally O(h⁵) — what a rate-integrating gyro aligned with
    /// the body axes accumulates (see [`crate::world::World::take_rate_integral`]).
    /// Zero when `dt_s` is not positive.
    pub fn step(
        &self,
        st: &mut AttitudeState,
        dt_s: f64,
        cmd_nm: &[f64; MAX_WHEELS],
        ctx: Option<&OrbitContext>,
    ) -> Vec3 {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return Vec3::zeros();
        }
        if let Some(p) = &self.principal {
            return principal::step(self, p, st, dt_s, cmd_nm, ctx);
        }
        self.step_env(st, dt_s, cmd_nm, ctx, None)
    }

    /// [`Self::step`] for a caller compiled with AVX2: the vector copy of the
    /// fast path inlined into it (the state and the orbit positions stay in
    /// registers); every other case (no fast path, a step that is not
    /// positive or NaN) goes to [`Self::step`].
    ///
    /// # Safety
    /// The caller must run with AVX2 enabled (`#[target_feature(enable =
    /// "avx2")]`) on a CPU that has it.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) unsafe fn step_avx2_inline(
        &self,
        st: &mut AttitudeState,
        dt_s: f64,
        cmd_nm: &[f64; MAX_WHEELS],
        ctx: Option<&OrbitContext>,
    ) -> Vec3 {
        match &self.principal {
            // SAFETY: the caller runs with AVX2 (this function's contract).
            Some(p) if dt_s > 0.0 => unsafe {
                principal::avx2::step_body(self, p, st, dt_s, cmd_nm, ctx)
            },
            _ => self.step(st, dt_s, cmd_nm, ctx),
        }
    }

    /// [`Self::step`] with the mid-step environment of the aerodynamic and
    /// solar-pressure torques (`env`; `None`: those torques are not applied).
    /// Never takes the scalar fast path (which has no disturbances).
    #[inline(never)]
    pub fn step_env(
        &self,
        st: &mut AttitudeState,
        dt_s: f64,
        cmd_nm: &[f64; MAX_WHEELS],
        ctx: Option<&OrbitContext>,
        env: Option<&DisturbanceEnv>,
    ) -> Vec3 {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return Vec3::zeros();
        }
        let tau = self.limit_torque(cmd_nm);
        // Common case: no wheel is at its limit or can reach it within the
        // step (|h| + |τ| Δt < h_max for every wheel; unused entries are 0).
        // Then the loop below would take one full step with f_mid = ½: do
        // exactly that without its bookkeeping.
        if (0..MAX_WHEELS).all(|k| st.wheel_h_nms[k].abs() + tau[k].abs() * dt_s < self.h_max) {
            let tau_ext = self.external_torque(st, ctx, env, 0.5, 0.5 * dt_s);
            return self.rk4(st, dt_s, &tau, &tau_ext);
        }
        self.step_split(st, dt_s, tau, ctx, env)
    }

    /// [`Self::step`] when a wheel is at, or may reach, its momentum limit
    /// within the step: sub-steps split at the crossing times.
    #[cold]
    #[inline(never)]
    fn step_split(
        &self,
        st: &mut AttitudeState,
        dt_s: f64,
        mut tau: [f64; MAX_WHEELS],
        ctx: Option<&OrbitContext>,
        env: Option<&DisturbanceEnv>,
    ) -> Vec3 {
        let mut done = 0.0;
        let mut int_w = Vec3::zeros();
        // At most one split per wheel reaching its limit.
        for _ in 0..=MAX_WHEELS {
            let remaining = dt_s - done;
            if remaining <= 0.0 {
                break;
            }
            let mut sub = remaining;
            let mut hit: Option<(usize, f64)> = None;
            for k in 0..self.n_wheels {
                let h = st.wheel_h_nms[k];
                if (h >= self.h_max && tau[k] > 0.0) || (h <= -self.h_max && tau[k] < 0.0) {
                    tau[k] = 0.0;
                }
                if tau[k] != 0.0 && (h + tau[k] * sub).abs() > self.h_max {
                    let lim = if tau[k] > 0.0 {
                        self.h_max
                    } else {
                        -self.h_max
                    };
                    let ts = (lim - h) / tau[k];
                    if ts < sub {
                        sub = ts.max(0.0);
                        hit = Some((k, lim));
                    }
                }
            }
            let f_mid = if sub == dt_s {
                0.5
            } else {
                (done + 0.5 * sub) / dt_s
            };
            let tau_ext = self.external_torque(st, ctx, env, f_mid, 0.5 * sub);
            int_w += self.rk4(st, sub, &tau, &tau_ext);
            if let Some((k, lim)) = hit {
                st.wheel_h_nms[k] = lim;
                tau[k] = 0.0;
            } else {
                break;
            }
            done += sub;
        }
        int_w
    }

    /// One RK4 step of (q, ω); h_w advanced exactly (linear).
    #[inline]
    fn rk4(
        &self,
        st: &mut AttitudeState,
        h: f64,
        tau_w: &[f64; MAX_WHEELS],
        tau_ext: &Vec3,
    ) -> Vec3 {
        match &self.diag {
            Some((d, dinv)) => self.rk4_diag(st, h, tau_w, tau_ext, d, dinv),
            None => self.rk4_with(
                st,
                h,
                tau_w,
                tau_ext,
                |v: &Vec3| self.i * v,
                |v: &Vec3| self.i_inv * v,
            ),
        }
    }

    /// [`Self::rk4_with`] for a principal-axes inertia, written out in scalars
    /// (the equations of the generic vector code, without the matrix products):
    /// `f(ω, s) = J∘(T − ω × (I∘ω + B(s)))`, `J = I⁻¹`, `T = τ_ext − A τ_w`,
    /// `B(s) = A h_w0 + A τ_w s` formed once for `s = 0, h/2, h`.
    #[inline(always)]
    fn rk4_diag(
        &self,
        st: &mut AttitudeState,
        h: f64,
        tau_w: &[f64; MAX_WHEELS],
        tau_ext: &Vec3,
        d: &Vec3,
        dinv: &Vec3,
    ) -> Vec3 {
        let hb0 = self.wheels_to_body(&st.wheel_h_nms);
        let hbd = self.wheels_to_body(tau_w);
        let i = [d.x, d.y, d.z];
        let j = [dinv.x, dinv.y, dinv.z];
        let t = [tau_ext.x - hbd.x, tau_ext.y - hbd.y, tau_ext.z - hbd.z];
        #[inline(always)]
        fn f(w: &[f64; 3], i: &[f64; 3], j: &[f64; 3], b: &[f64; 3], t: &[f64; 3]) -> [f64; 3] {
            let hx = i[0] * w[0] + b[0];
            let hy = i[1] * w[1] + b[1];
            let hz = i[2] * w[2] + b[2];
            [
                j[0] * (t[0] - (w[1] * hz - w[2] * hy)),
                j[1] * (t[1] - (w[2] * hx - w[0] * hz)),
                j[2] * (t[2] - (w[0] * hy - w[1] * hx)),
            ]
        }
        let hh = 0.5 * h;
        let b0 = [hb0.x, hb0.y, hb0.z];
        let b_h2 = [hb0.x + hbd.x * hh, hb0.y + hbd.y * hh, hb0.z + hbd.z * hh];
        let b_h = [hb0.x + hbd.x * h, hb0.y + hbd.y * h, hb0.z + hbd.z * h];
        let w0 = st.omega_body_wrt_eci_rad_s;
        let w = [w0.x, w0.y, w0.z];
        let ax = |k: &[f64; 3], c: f64| [w[0] + k[0] * c, w[1] + k[1] * c, w[2] + k[2] * c];
        let k1 = f(&w, &i, &j, &b0, &t);
        let k2 = f(&ax(&k1, hh), &i, &j, &b_h2, &t);
        let k3 = f(&ax(&k2, hh), &i, &j, &b_h2, &t);
        let k4 = f(&ax(&k3, h), &i, &j, &b_h, &t);
        let h6 = h * (1.0 / 6.0);
        // ω1 = S + (h/6) k4 with S = ω0 + (h/6)(k1 + 2 k2 + 2 k3).
        let s_part = Vec3::new(
            w[0] + (k1[0] + 2.0 * (k2[0] + k3[0])) * h6,
            w[1] + (k1[1] + 2.0 * (k2[1] + k3[1])) * h6,
            w[2] + (k1[2] + 2.0 * (k2[2] + k3[2])) * h6,
        );
        let k1v = Vec3::new(k1[0], k1[1], k1[2]);
        let k4v = Vec3::new(k4[0], k4[1], k4[2]);
        self.finish_step(st, h, tau_w, &w0, &s_part, &k1v, &k4v)
    }

    #[inline(always)]
    fn rk4_with<FI: Fn(&Vec3) -> Vec3, FJ: Fn(&Vec3) -> Vec3>(
        &self,
        st: &mut AttitudeState,
        h: f64,
        tau_w: &[f64; MAX_WHEELS],
        tau_ext: &Vec3,
        mul_i: FI,
        mul_i_inv: FJ,
    ) -> Vec3 {
        let hb0 = self.wheels_to_body(&st.wheel_h_nms);
        let hbd = self.wheels_to_body(tau_w);
        let tau_net = tau_ext - hbd;
        let w0 = st.omega_body_wrt_eci_rad_s;
        // Euler's equation does not involve q while the external torque is held
        // over the step: RK4 on ω alone, ω̇ = I⁻¹(τ_net − ω × (Iω + hb0 + hbd s)).
        let f = |w: &Vec3, s: f64| -> Vec3 {
            mul_i_inv(&(tau_net - w.cross(&(mul_i(w) + hb0 + hbd * s))))
        };
        let hh = 0.5 * h;
        let k1 = f(&w0, 0.0);
        let k2 = f(&(w0 + k1 * hh), hh);
        let k3 = f(&(w0 + k2 * hh), hh);
        let k4 = f(&(w0 + k3 * h), h);
        let s_part = w0 + (k1 + (k2 + k3) * 2.0) * (h * (1.0 / 6.0));
        self.finish_step(st, h, tau_w, &w0, &s_part, &k1, &k4)
    }

    /// Quaternion (Magnus) and wheel update once the RK4 stages are known:
    /// `ω1 = s_part + (h/6) k4`.
    ///
    /// Kinematics `q̇ = −½ (0, ω) ⊗ q` by the 4th-order Magnus expansion
    /// `q1 = exp(−½ Θ) ⊗ q0`, `Θ = ∫ω dt + (h²/12) ω0 × ω1`, with `∫ω` from
    /// the cubic Hermite of ω (`ω̇0 = k1`, `ω̇1 ≈ k4`, an O(h³) estimate that
    /// keeps the integral O(h⁵)): `Θ = (h/2)(ω0 + ω1) + (h²/12)(k1 − k4 +
    /// ω0 × ω1)`. (The algebraically equal form without the cancelling `k4`
    /// terms was tried: 34 more instructions per step, no faster.)
    ///
    /// Normalisation: `q0` is scaled by the first-order correction
    /// `(3 − |q0|²)/2` (|q0|² − 1 is O(1e-16): exact to O(1e-32) without a
    /// sqrt) before the product; `|exp(−½Θ)| = 1` to rounding (the half-angle
    /// terms from `nadir_geometry::small_angle::half_angle_cos_sinc`, whose
    /// series truncation is < 3e-20 up to 0.1 rad), so `|q1| = 1` to rounding and the next step's
    /// correction removes that (no accumulation). Off the dependency chain,
    /// unlike a correction after the product.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn finish_step(
        &self,
        st: &mut AttitudeState,
        h: f64,
        tau_w: &[f64; MAX_WHEELS],
        w0: &Vec3,
        s_part: &Vec3,
        k1: &Vec3,
        k4: &Vec3,
    ) -> Vec3 {
        let (w0, s_part, k1, k4) = (*w0, *s_part, *k1, *k4);
        let hh = 0.5 * h;
        let h6 = h * (1.0 / 6.0);
        let h2_12 = h * h * (1.0 / 12.0);
        let w1 = s_part + k4 * h6;
        st.omega_body_wrt_eci_rad_s = w1;
        let int_w = (w0 + w1) * hh + (k1 - k4) * h2_12;
        let theta = int_w + w0.cross(&w1) * h2_12;
        let q0 = st.q_body_from_eci.into_inner();
        let n2 = q0.norm_squared();
        let cn = if (n2 - 1.0).abs() < 1e-6 {
            0.5 * (3.0 - n2)
        } else {
            1.0 / n2.sqrt()
        };
        let (qw, qv) = (q0.w * cn, q0.imag() * cn);
        let phi2 = theta.norm_squared();
        let (c, s_over_phi) = half_angle_cos_sinc(phi2);
        // (c, −s Θ) ⊗ (qw, qv) = (c qw + s Θ·qv, c qv − s (qw Θ + Θ × qv)):
        // the Θ-only parts are formed while c and s are being evaluated.
        let tq = theta.dot(&qv);
        let m = theta * qw + theta.cross(&qv);
        let qw1 = c * qw + s_over_phi * tq;
        let qv1 = qv * c - m * s_over_phi;
        st.q_body_from_eci = Quat::new_unchecked(Quaternion::new(qw1, qv1.x, qv1.y, qv1.z));
        for (hw, t) in st
            .wheel_h_nms
            .iter_mut()
            .zip(tau_w.iter())
            .take(self.n_wheels)
        {
            *hw += t * h;
        }
        int_w
    }
}

/// For a test of the AVX2 copy: whether this CPU can run it. If it cannot,
/// the test says so where it is seen — straight on the process's standard
/// error, which the test harness does not capture (it captures `println!`
/// and `eprintln!` of a passing test) — and fails when the environment
/// variable `NADIR_REQUIRE_AVX2` is set (for machines known to have AVX2).
#[cfg(test)]
pub(crate) fn avx2_or_report_skip(test: &str) -> bool {
    if Principal::avx2_available() {
        return true;
    }
    let msg = format!("SKIPPED: no AVX2 on this CPU: {test} (only the scalar copy ran)\n");
    let _ = std::io::Write::write_all(&mut std::io::stderr(), msg.as_bytes());
    assert!(
        std::env::var_os("NADIR_REQUIRE_AVX2").is_none(),
        "NADIR_REQUIRE_AVX2 is set: {msg}"
    );
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inertia_errors_name_the_field() {
        let mut i = Inertia::table1();
        i.yy = -1.0;
        assert!(matches!(
            i.validate(),
            Err(DynamicsError::OutOfRange {
                field: "inertia.yy",
                ..
            })
        ));
        let mut i = Inertia::table1();
        i.zz = f64::NAN;
        let e = i.validate().unwrap_err();
        assert!(e.to_string().contains("inertia.zz") && e.to_string().contains("NaN"));
        // Triangle inequality: 1000 + 1000 < 2500.
        let i = Inertia {
            xx: 1000.0,
            yy: 1000.0,
            zz: 2500.0,
            xy: 0.0,
            xz: 0.0,
            yz: 0.0,
        };
        assert!(matches!(
            i.validate(),
            Err(DynamicsError::OutOfRange {
                field: "inertia (largest principal moment)",
                ..
            })
        ));
        // Not positive definite although the diagonal is positive.
        let i = Inertia {
            xx: 1000.0,
            yy: 1000.0,
            zz: 1000.0,
            xy: 1200.0,
            xz: 0.0,
            yz: 0.0,
        };
        assert!(matches!(
            i.validate(),
            Err(DynamicsError::OutOfRange {
                field: "inertia (smallest principal moment)",
                ..
            })
        ));
        assert!(Inertia::table1().validate().is_ok());
        let mut w = WheelConfig::table1();
        w.tau_max_nm = 0.0;
        assert!(matches!(
            w.validate(),
            Err(DynamicsError::OutOfRange {
                field: "wheels.tau_max_nm",
                ..
            })
        ));
        w = WheelConfig::table1();
        w.h_max_nms = f64::INFINITY;
        assert!(matches!(
            w.validate(),
            Err(DynamicsError::OutOfRange {
                field: "wheels.h_max_nms",
                ..
            })
        ));
        w.h_max_nms = 5.0;
        w.layout = WheelLayout::Pyramid4 { elevation_rad: 2.0 };
        assert!(matches!(
            w.validate(),
            Err(DynamicsError::OutOfRange {
                field: "wheels.layout.elevation_rad",
                ..
            })
        ));
    }

    #[test]
    fn closed_form_dipole_field_and_disturbance_torques() {
        // Equator: B = B0 (R/r)³ pointing north; north pole: −2 B0 (R/r)³ ẑ (downward).
        let r = 2.0 * R_EARTH_M;
        let b_eq = dipole_field_eci_t(&Vec3::new(r, 0.0, 0.0));
        assert!((b_eq - Vec3::new(0.0, 0.0, DIPOLE_B0_T / 8.0)).norm() < 1e-20);
        let b_np = dipole_field_eci_t(&Vec3::new(0.0, 0.0, r));
        assert!((b_np - Vec3::new(0.0, 0.0, -2.0 * DIPOLE_B0_T / 8.0)).norm() < 1e-20);
        // A constant body torque and a dipole m = 1 A m² along body x over the
        // equator (body = ECI): Δω = τ Δt / I.
        let mut cfg = SpacecraftConfig::table1();
        cfg.gravity_gradient = false;
        cfg.disturbances = Disturbances {
            constant_body_torque_nm: [0.0, 1e-3, 0.0],
            residual_dipole_body_am2: [1.0, 0.0, 0.0],
            ..Default::default()
        };
        let g = Gyrostat::new(&cfg).unwrap();
        let mut st = AttitudeState {
            q_body_from_eci: Quat::identity(),
            omega_body_wrt_eci_rad_s: Vec3::zeros(),
            wheel_h_nms: [0.0; 4],
        };
        let rr = Vec3::new(7.0e6, 0.0, 0.0);
        let ctx = OrbitContext::from_positions(&rr, &rr);
        g.step(&mut st, 1.0, &[0.0; 4], Some(&ctx));
        let b = dipole_field_eci_t(&rr);
        let tau = Vec3::new(0.0, 1e-3, 0.0) + Vec3::x().cross(&b);
        let expect = Vec3::new(tau.x / 1419.0, tau.y / 1025.0, tau.z / 1920.0);
        assert!(
            (st.omega_body_wrt_eci_rad_s - expect).norm() < 1e-12 * expect.norm(),
            "{:?} vs {expect:?}",
            st.omega_body_wrt_eci_rad_s
        );
    }

    /// The fast path (`principal`) against the diagonal and the general
    /// paths (the same gyrostat restricted to them) on a tumbling body with
    /// gravity gradient, stored wheel momentum and torques, over 1 000
    /// steps: equal to rounding (the summation order differs; one step at a
    /// time over random configurations: `equivalence_tests.rs`).
    #[test]
    fn principal_fast_path_matches_generic() {
        let fast = Gyrostat::new(&SpacecraftConfig::table1()).unwrap();
        assert!(fast.principal.is_some());
        for path in [StepPath::Diagonal, StepPath::General] {
            let mut generic = fast.clone();
            assert_eq!(generic.restrict_path(path), path);
            let st0 = AttitudeState {
                q_body_from_eci: Quat::from_scaled_axis(Vec3::new(0.3, -0.2, 0.1)),
                omega_body_wrt_eci_rad_s: Vec3::new(0.01, -0.02, 0.015),
                wheel_h_nms: [1.0, -2.0, 0.5, 0.0],
            };
            let (mut a, mut b) = (st0, st0);
            let (mut ia, mut ib) = (Vec3::zeros(), Vec3::zeros());
            let cmd = [0.01, -0.02, 0.03, 0.0];
            for k in 0..1000 {
                let ang = k as f64 * 1e-3;
                let r0 = Vec3::new(ang.cos(), ang.sin(), 0.1) * 7.0e6;
                let r1 = Vec3::new((ang + 1e-3).cos(), (ang + 1e-3).sin(), 0.1) * 7.0e6;
                let ctx = OrbitContext::from_positions(&r0, &r1);
                ia += fast.step(&mut a, 0.032768, &cmd, Some(&ctx));
                ib += generic.step(&mut b, 0.032768, &cmd, Some(&ctx));
            }
            let dw = (a.omega_body_wrt_eci_rad_s - b.omega_body_wrt_eci_rad_s).norm();
            let dq = (a.q_body_from_eci.into_inner() - b.q_body_from_eci.into_inner()).norm();
            let di = (ia - ib).norm();
            assert!(
                dw < 1e-15 && dq < 1e-13 && di < 1e-13,
                "{path:?}: {dw:e} {dq:e} {di:e}"
            );
            for k in 0..3 {
                assert!((a.wheel_h_nms[k] - b.wheel_h_nms[k]).abs() < 1e-13);
            }
            assert!(a.omega_body_wrt_eci_rad_s != st0.omega_body_wrt_eci_rad_s);
        }
    }

    /// The AVX2 copy of the fast path against the scalar copy, bit for bit:
    /// 20 000 random states, wheel momenta, commands (some past the torque
    /// limit, some non-finite, some splitting the step at a momentum limit),
    /// orbit chords and step lengths, each stepped once by both, plus a
    /// 5 000-step run of each. On a CPU without AVX2 there is only one copy:
    /// the test says so on the terminal ([`avx2_or_report_skip`]).
    #[test]
    fn avx2_path_matches_scalar_bit_for_bit() {
        let mut vector = Gyrostat::new(&SpacecraftConfig::table1()).unwrap();
        vector.set_vector_path(true);
        if !avx2_or_report_skip("avx2_path_matches_scalar_bit_for_bit") {
            return;
        }
        assert!(vector.vector_path());
        let mut scalar = vector.clone();
        scalar.set_vector_path(false);
        assert!(!scalar.vector_path());
        // SplitMix64, for reproducible test inputs.
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut u = move || {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let bits = |st: &AttitudeState, i: &Vec3| {
            let q = st.q_body_from_eci.into_inner();
            let w = &st.omega_body_wrt_eci_rad_s;
            let mut v = vec![q.w, q.i, q.j, q.k, w.x, w.y, w.z, i.x, i.y, i.z];
            v.extend_from_slice(&st.wheel_h_nms);
            v.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        };
        for case in 0..20_000 {
            let st = AttitudeState {
                q_body_from_eci: Quat::from_scaled_axis(Vec3::new(u(), u(), u()) * 3.0),
                omega_body_wrt_eci_rad_s: Vec3::new(u(), u(), u())
                    * if case % 2 == 0 { 2e-3 } else { 0.5 },
                wheel_h_nms: [u() * 5.0, u() * 5.0, u() * 5.0, 0.0],
            };
            let mut cmd = [u() * 0.06, u() * 0.06, u() * 0.06, 0.0];
            if case % 97 == 0 {
                cmd[case % 3] = f64::NAN;
            }
            let r0 = Vec3::new(u(), u(), u()).normalize() * (6.9e6 + 1e6 * u());
            let r1 = r0 + Vec3::new(u(), u(), u()) * 300.0;
            let ctx = OrbitContext::from_positions(&r0, &r1);
            let h = 0.032768 * (1.0 + 0.5 * u());
            let (mut a, mut b) = (st, st);
            let ia = vector.step(&mut a, h, &cmd, Some(&ctx));
            let ib = scalar.step(&mut b, h, &cmd, Some(&ctx));
            assert_eq!(bits(&a, &ia), bits(&b, &ib), "case {case}");
        }
        let mut a = AttitudeState {
            q_body_from_eci: Quat::from_scaled_axis(Vec3::new(0.3, -0.2, 0.1)),
            omega_body_wrt_eci_rad_s: Vec3::new(0.01, -0.02, 0.015),
            wheel_h_nms: [1.0, -2.0, 0.5, 0.0],
        };
        let mut b = a;
        let cmd = [0.01, -0.02, 0.03, 0.0];
        for k in 0..5000 {
            let ang = k as f64 * 1e-3;
            let r0 = Vec3::new(ang.cos(), ang.sin(), 0.1) * 7.0e6;
            let r1 = Vec3::new((ang + 1e-3).cos(), (ang + 1e-3).sin(), 0.1) * 7.0e6;
            let ctx = OrbitContext::from_positions(&r0, &r1);
            let ia = vector.step(&mut a, 0.032768, &cmd, Some(&ctx));
            let ib = scalar.step(&mut b, 0.032768, &cmd, Some(&ctx));
            assert_eq!(bits(&a, &ia), bits(&b, &ib), "step {k}");
        }
        println!("AVX2 and scalar fast paths: 25 000 steps, every bit equal");
    }

    #[test]
    fn pyramid_axes_are_unit_and_span() {
        let w = WheelConfig {
            layout: WheelLayout::Pyramid4 { elevation_rad: 0.5 },
            ..WheelConfig::table1()
        };
        let a = w.axes();
        let mut m = Mat3::zeros();
        for ak in &a {
            assert!((ak.norm() - 1.0).abs() < 1e-15);
            m += ak * ak.transpose();
        }
        assert!(m.determinant() > 0.1);
    }
}
