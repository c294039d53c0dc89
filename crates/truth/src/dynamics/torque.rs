//! # The external torque model: the one place a torque term is defined
//!
//! [`TorqueModel`] holds every external torque the attitude step applies, one
//! field per term. It is built from the configuration in one place
//! ([`TorqueModel::from_config`]) and evaluated in one place
//! ([`TorqueModel::evaluate`], used by the general and the diagonal RK4
//! paths, for full steps and for the sub-steps of a split step alike).
//!
//! The principal fast path (`super::principal`, scalar and AVX2 copies)
//! evaluates the gravity gradient and nothing else. It can only be built
//! from a [`GravityGradientOnly`] value, and that value is made only by
//! [`TorqueModel::gravity_gradient_only`], which matches every field of the
//! model with no `..` and no `_` arm. So adding a term means adding a field,
//! and the crate does not compile until the new field is
//! * built in [`TorqueModel::from_config`] (a struct literal names every field;
//!   it also destructures [`Disturbances`] field by field, so a new
//!   configuration field must be mapped to a term or rejected here),
//! * applied in [`TorqueModel::evaluate`] (through `add_disturbances`, which
//!   destructures every field: an unused binding fails `-D warnings`),
//! * classified in [`TorqueModel::gravity_gradient_only`] (the first arm names
//!   every field; once the new field is there as "absent", the match is not
//!   exhaustive until its "present" value has an arm of its own, which
//!   refuses the proof), and in [`TorqueModel::needs_orbit`] and
//!   [`TorqueModel::needs_env`].
//!
//! A new term therefore reaches the fast path only if someone writes it into
//! both copies of that path and lets `gravity_gradient_only` accept it; the
//! equivalence test (`dynamics/equivalence_tests.rs`) compares every path
//! with the general one over random configurations with every term on and
//! off.
//!
//! Order of evaluation (it fixes the bits): the gravity gradient, then the
//! constant torque, the residual dipole and the surface torques (drag, then
//! solar pressure), each added to the running sum. A term that is off is
//! not added at all.

use super::{dipole_field_eci_t, AttitudeState, DisturbanceEnv, Disturbances, SpacecraftConfig};
use super::{OrbitContext, Plate, MAX_PLATES};
use crate::{Mat3, Vec3};

/// Every external torque on the body, one field per term (see the module
/// docs: a new term is a new field, and the compiler then asks for it in the
/// builder, the evaluation and the fast-path classification).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueModel {
    /// Gravity gradient `3μ/r³ n̂_b × (I n̂_b)` (needs the orbit).
    gravity_gradient: bool,
    /// Constant body torque, N m (`None`: zero).
    constant_body_nm: Option<Vec3>,
    /// Residual dipole `m`, body axes, A m²: `τ = m × B_b` (needs the orbit).
    residual_dipole_body_am2: Option<Vec3>,
    /// Aerodynamic and solar-pressure torques on the plates (need the orbit
    /// and the mid-step [`DisturbanceEnv`]).
    surface: Option<SurfaceTorques>,
}

/// The surface torques ([`crate::disturbances`]): at least one of the two
/// on, and at least one plate.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SurfaceTorques {
    /// Aerodynamic drag on.
    aerodynamic: bool,
    /// Drag coefficient of every plate.
    drag_coefficient: f64,
    /// Solar radiation pressure on.
    solar_pressure: bool,
    /// The plates (the first `n_plates` are used).
    plates: [Plate; MAX_PLATES],
    /// Number of plates in use (1..=[`MAX_PLATES`]).
    n_plates: usize,
}

/// Proof that a [`TorqueModel`] has no term but the gravity gradient (on or
/// off). Its field is private to this module and only
/// [`TorqueModel::gravity_gradient_only`] makes one; the principal fast path
/// is built from one (`principal::Principal::new`).
#[derive(Clone, Copy, Debug)]
pub(super) struct GravityGradientOnly {
    gravity_gradient: bool,
}

impl GravityGradientOnly {
    /// Whether the gravity gradient is on.
    #[inline(always)]
    pub(super) fn gravity_gradient(self) -> bool {
        self.gravity_gradient
    }
}

/// The inertia as the gravity gradient reads it: the tensor, and for a
/// principal-axes tensor `(I_z − I_y, I_x − I_z, I_y − I_x)`.
#[derive(Clone, Copy, Debug)]
pub(super) struct GgInertia<'a> {
    /// The tensor.
    pub(super) i: &'a Mat3,
    /// `Some((I_z − I_y, I_x − I_z, I_y − I_x))` for a diagonal tensor.
    pub(super) principal_diff: Option<&'a Vec3>,
}

impl TorqueModel {
    /// The torque terms of a (validated) spacecraft configuration: the
    /// gravity gradient as configured, each disturbance present when it is
    /// non-zero (the constant torque and the dipole) or on with at least one
    /// plate (drag, solar pressure).
    pub fn from_config(cfg: &SpacecraftConfig) -> TorqueModel {
        // Every configuration field named (no `..`): a new one does not
        // compile until it is mapped to a term here.
        let Disturbances {
            constant_body_torque_nm,
            residual_dipole_body_am2,
            aerodynamic,
            drag_coefficient,
            solar_pressure,
            plates,
            n_plates,
        } = cfg.disturbances;
        let non_zero = |v: [f64; 3]| (v != [0.0; 3]).then(|| Vec3::from(v));
        TorqueModel {
            gravity_gradient: cfg.gravity_gradient,
            constant_body_nm: non_zero(constant_body_torque_nm),
            residual_dipole_body_am2: non_zero(residual_dipole_body_am2),
            surface: ((aerodynamic || solar_pressure) && n_plates > 0).then_some(SurfaceTorques {
                aerodynamic,
                drag_coefficient,
                solar_pressure,
                plates,
                n_plates: n_plates.min(MAX_PLATES),
            }),
        }
    }

    /// The proof that the fast path may run: `Some` when every term but the
    /// gravity gradient is absent. (Matched field by field with no `_` arm:
    /// see the module docs.)
    pub(super) fn gravity_gradient_only(&self) -> Option<GravityGradientOnly> {
        match *self {
            TorqueModel {
                gravity_gradient,
                constant_body_nm: None,
                residual_dipole_body_am2: None,
                surface: None,
            } => Some(GravityGradientOnly { gravity_gradient }),
            TorqueModel {
                constant_body_nm: Some(_),
                ..
            }
            | TorqueModel {
                residual_dipole_body_am2: Some(_),
                ..
            }
            | TorqueModel {
                surface: Some(_), ..
            } => None,
        }
    }

    /// Whether the gravity gradient is on.
    pub fn gravity_gradient(&self) -> bool {
        self.gravity_gradient
    }

    /// Whether any term needs the orbit ([`OrbitContext`]).
    pub fn needs_orbit(&self) -> bool {
        let TorqueModel {
            gravity_gradient,
            constant_body_nm: _, // body-fixed: no orbit
            residual_dipole_body_am2,
            surface,
        } = self;
        *gravity_gradient || residual_dipole_body_am2.is_some() || surface.is_some()
    }

    /// Whether any term needs the mid-step [`DisturbanceEnv`] (then the step
    /// is [`super::Gyrostat::step_env`]).
    pub fn needs_env(&self) -> bool {
        let TorqueModel {
            gravity_gradient: _,
            constant_body_nm: _,
            residual_dipole_body_am2: _,
            surface,
        } = self;
        surface.is_some()
    }

    /// Whether any term but the gravity gradient is present.
    pub fn any_disturbance(&self) -> bool {
        self.gravity_gradient_only().is_none()
    }

    /// The external torque at the mid-point of the sub-step `[f0, f1]`
    /// (`f_mid`: its mid-point as a fraction of the full step;
    /// `half_sub_dt`: half its length, s) for the attitude at its start,
    /// body axes, N m. `ctx`: the orbit over the full step (`None`: the
    /// orbit-dependent terms are not applied); `env`: the surface torques'
    /// environment (`None`: they are not applied).
    #[inline(always)]
    pub(super) fn evaluate(
        &self,
        inertia: GgInertia,
        st: &AttitudeState,
        ctx: Option<&OrbitContext>,
        env: Option<&DisturbanceEnv>,
        f_mid: f64,
        half_sub_dt: f64,
    ) -> Vec3 {
        let mut tau = Vec3::zeros();
        self.add_gravity_gradient(&mut tau, inertia, st, ctx, f_mid, half_sub_dt);
        self.add_disturbances(&mut tau, st, ctx, env, f_mid, half_sub_dt);
        tau
    }

    /// [`Self::evaluate`] in two parts, (gravity gradient, every other
    /// term), each summed on its own.
    #[inline]
    pub(super) fn evaluate_parts(
        &self,
        inertia: GgInertia,
        st: &AttitudeState,
        ctx: Option<&OrbitContext>,
        env: Option<&DisturbanceEnv>,
        f_mid: f64,
        half_sub_dt: f64,
    ) -> (Vec3, Vec3) {
        let (mut gg, mut dist) = (Vec3::zeros(), Vec3::zeros());
        self.add_gravity_gradient(&mut gg, inertia, st, ctx, f_mid, half_sub_dt);
        self.add_disturbances(&mut dist, st, ctx, env, f_mid, half_sub_dt);
        (gg, dist)
    }

    /// Add the gravity-gradient torque (when on, with an orbit) at the
    /// fraction `f_mid` of the step: nadir `n̂(f) = n̂0 + (n̂1 − n̂0) f` (ECI),
    /// in the body axes predicted to the sub-step mid-point to first order
    /// (`n = n0 − ω × n0 · half_sub_dt`).
    #[inline(always)]
    fn add_gravity_gradient(
        &self,
        tau: &mut Vec3,
        inertia: GgInertia,
        st: &AttitudeState,
        ctx: Option<&OrbitContext>,
        f_mid: f64,
        half_sub_dt: f64,
    ) {
        let (true, Some(ctx)) = (self.gravity_gradient, ctx) else {
            return;
        };
        let w = &st.omega_body_wrt_eci_rad_s;
        let (nadir0, nadir1) = (ctx.nadir0_eci(), ctx.nadir1_eci());
        let n_eci = nadir0 + (nadir1 - nadir0) * f_mid;
        let n0 = st.q_body_from_eci * n_eci;
        let n = n0 - w.cross(&n0) * half_sub_dt;
        *tau += match inertia.principal_diff {
            // n × (I n) for I = diag(I_x, I_y, I_z): ((I_z − I_y) n_y n_z, cyclic).
            Some(d) => {
                let k = d * ctx.gg_k_s2();
                Vec3::new(k.x * (n.y * n.z), k.y * (n.z * n.x), k.z * (n.x * n.y))
            }
            None => n.cross(&(inertia.i * n)) * ctx.gg_k_s2(),
        };
    }

    /// Add every term but the gravity gradient, in the order of the module
    /// docs, at the fraction `f_mid` of the step and the attitude predicted
    /// to its mid-point.
    #[inline(always)]
    fn add_disturbances(
        &self,
        tau: &mut Vec3,
        st: &AttitudeState,
        ctx: Option<&OrbitContext>,
        env: Option<&DisturbanceEnv>,
        f_mid: f64,
        half_sub_dt: f64,
    ) {
        // Every term named (no `..`): a new one does not compile until it is
        // applied here (the gravity gradient is `add_gravity_gradient`'s).
        let TorqueModel {
            gravity_gradient: _,
            constant_body_nm,
            residual_dipole_body_am2,
            surface,
        } = self;
        if let Some(c) = constant_body_nm {
            *tau += c;
        }
        let Some(ctx) = ctx else {
            return;
        };
        if let Some(m) = residual_dipole_body_am2 {
            // The field at the mid-step position, in the mid-step body axes
            // predicted to first order (as the gravity gradient's nadir).
            let w = &st.omega_body_wrt_eci_rad_s;
            let b0 = st.q_body_from_eci * dipole_field_eci_t(&ctx.r_mid_eci_m());
            let b_body = b0 - w.cross(&b0) * half_sub_dt;
            *tau += m.cross(&b_body);
        }
        if let (Some(s), Some(env)) = (surface, env) {
            *tau += s.torque(st, ctx, env, f_mid, half_sub_dt);
        }
    }
}

impl SurfaceTorques {
    /// Aerodynamic and solar-pressure torque ([`crate::disturbances`]) at the
    /// fraction `f_mid` of the step, body axes, N m: position from the chord,
    /// velocity and Sun from `env` (mid-step), the directions rotated to the
    /// body by the attitude predicted to first order (`x_b = x_b0 − ½Δt ω × x_b0`).
    #[inline(never)]
    fn torque(
        &self,
        st: &AttitudeState,
        ctx: &OrbitContext,
        env: &DisturbanceEnv,
        f_mid: f64,
        half_sub_dt: f64,
    ) -> Vec3 {
        use crate::disturbances as d;
        let w = &st.omega_body_wrt_eci_rad_s;
        let to_body = |x: &Vec3| {
            let b0 = st.q_body_from_eci * x;
            b0 - w.cross(&b0) * half_sub_dt
        };
        let r = ctx.r0_eci_m + (ctx.r1_eci_m - ctx.r0_eci_m) * f_mid;
        let plates = &self.plates[..self.n_plates];
        let mut tau = Vec3::zeros();
        if self.aerodynamic {
            let h = crate::frames::geodetic_height_m(&r);
            let rho = d::exponential_density_kg_m3(h);
            let v_rel = to_body(&d::velocity_wrt_atmosphere_eci(&r, &env.v_eci_m_s));
            tau += d::aero_torque_body(plates, rho, self.drag_coefficient, &v_rel);
        }
        if self.solar_pressure && env.sun_visible_fraction > 0.0 {
            let (s, dist) = d::sun_from_spacecraft_eci(&env.sun_dir_eci, env.sun_dist_m, &r);
            let p = d::solar_pressure_pa(dist, env.sun_visible_fraction);
            tau += d::srp_torque_body(plates, p, &to_body(&s));
        }
        tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Which configurations give the fast path its proof: only those with no
    /// term but the gravity gradient (on or off).
    #[test]
    fn only_gravity_gradient_models_give_the_fast_path_proof() {
        let mut cfg = SpacecraftConfig::table1();
        for gg in [true, false] {
            cfg.gravity_gradient = gg;
            let m = TorqueModel::from_config(&cfg);
            let p = m.gravity_gradient_only().expect("gravity gradient only");
            assert_eq!(p.gravity_gradient(), gg);
            assert!(!m.needs_env() && m.needs_orbit() == gg && !m.any_disturbance());
        }
        let plate = Plate {
            area_m2: 1.0,
            normal_body: [1.0, 0.0, 0.0],
            centre_body_m: [0.1, 0.0, 0.0],
            specular: 0.1,
            diffuse: 0.1,
        };
        let mut on: Vec<(&str, Disturbances)> = vec![
            (
                "constant",
                Disturbances {
                    constant_body_torque_nm: [0.0, 1e-6, 0.0],
                    ..Default::default()
                },
            ),
            (
                "dipole",
                Disturbances {
                    residual_dipole_body_am2: [0.0, 0.0, 1.0],
                    ..Default::default()
                },
            ),
        ];
        for (aero, srp) in [(true, false), (false, true), (true, true)] {
            let mut d = Disturbances {
                aerodynamic: aero,
                solar_pressure: srp,
                n_plates: 1,
                ..Default::default()
            };
            d.plates[0] = plate;
            on.push(("surface", d));
        }
        for (name, d) in on {
            cfg.disturbances = d;
            let m = TorqueModel::from_config(&cfg);
            assert!(m.gravity_gradient_only().is_none(), "{name}");
            assert!(m.any_disturbance(), "{name}");
            assert_eq!(m.needs_env(), name == "surface", "{name}");
        }
        // Drag and solar pressure switched on with no plate are no term.
        cfg.disturbances = Disturbances {
            aerodynamic: true,
            solar_pressure: true,
            ..Default::default()
        };
        assert!(TorqueModel::from_config(&cfg)
            .gravity_gradient_only()
            .is_some());
    }
}
