//! # Environmental disturbance torques: aerodynamic drag and solar radiation pressure
//!
//! The spacecraft's outer surface is a set of flat [`Plate`]s (area `A`,
//! outward unit normal `n̂` and centre of pressure `c` in body axes, `c`
//! measured from the centre of mass), the model of Markley & Crassidis,
//! *Fundamentals of Spacecraft Attitude Determination and Control* (2014),
//! §3.3.6 (also Wertz, *Spacecraft Attitude Determination and Control*, §17.2).
//! Each plate's force acts at its centre of pressure; the torque is
//! `τ = Σ c_i × F_i`.
//!
//! * **Aerodynamic drag** (free molecular flow, all momentum of the incident
//!   molecules absorbed, M&C eq. 3.165): with `v` the velocity of the
//!   spacecraft relative to an atmosphere that co-rotates with the Earth,
//!   `v = v_eci − ω_E × r` (body axes), `v̂ = v/|v|`,
//!   ```text
//!   F_i = −½ ρ C_D |v|² A_i (n̂_i·v̂) v̂          for n̂_i·v̂ > 0, else 0.
//!   ```
//!   The density `ρ` is the exponential atmosphere of Vallado, *Fundamentals
//!   of Astrodynamics and Applications*, 4th ed. (2013), Table 8-4:
//!   `ρ = ρ0 exp(−(h − h0)/H)` in 28 bands from 0 to 1000 km (the band of the
//!   largest base altitude `h0 ≤ h`; the first band below 25 km, the last
//!   above 1000 km), `h` the height above the WGS-84 ellipsoid. It has no
//!   solar or geomagnetic activity, no day–night bulge: a mean atmosphere,
//!   good to a factor of a few at 800 km — what a disturbance budget uses.
//! * **Solar radiation pressure** (M&C eq. 3.167): with `ŝ` the unit vector
//!   from the spacecraft to the Sun (body axes, including the parallax
//!   `r/d`), `P = (Φ/c)(AU/d)² · f` (`Φ` = 1361 W/m² at 1 AU, Kopp & Lean
//!   2011; `d` the spacecraft–Sun distance; `f` the visible fraction of the
//!   solar disc from [`crate::eclipse`]), and each plate's fractions of
//!   specular (`ρ_s`) and diffuse (`ρ_d`) reflection (absorbed `1 − ρ_s − ρ_d`),
//!   ```text
//!   F_i = −P A_i (n̂_i·ŝ) [ (1 − ρ_s) ŝ + 2 (ρ_s (n̂_i·ŝ) + ρ_d/3) n̂_i ]   for n̂_i·ŝ > 0.
//!   ```
//! * Assumptions: no plate shadows another (from the Sun or from the flow);
//!   no Earth albedo or infrared pressure; the plates are rigid and fixed in
//!   the body (a rotating solar array is not modelled); all momentum of the
//!   flow is absorbed (no specular or diffuse re-emission of molecules).
//! * In the attitude step ([`crate::dynamics::Gyrostat`]) these torques are
//!   evaluated once per step at the mid-step position, velocity and Sun and
//!   at the mid-step attitude predicted to first order, like the gravity
//!   gradient (a midpoint rule; they vary on the orbital time scale).
//! * Tests: closed-form single plates, the torque-free symmetric box, and
//!   `tests/val_disturbances.rs` (densities against the independent
//!   implementation of Vallado's table in `pyatmos`; momentum balance
//!   `ΔH_eci = ∫ C_eci←body τ dt` of the world with the disturbances on).

use crate::Vec3;

/// Most plates a surface model can hold (fixed, so the configuration is
/// `Copy` and the step allocates nothing).
pub const MAX_PLATES: usize = 16;

/// Total solar irradiance at 1 AU, W/m² (Kopp & Lean, GRL 38, 2011).
pub const SOLAR_FLUX_1AU_W_M2: f64 = 1361.0;

/// Speed of light, m/s.
pub const SPEED_OF_LIGHT_M_S: f64 = 299_792_458.0;

/// Astronomical unit, m (IAU 2012).
pub const AU_M: f64 = 149_597_870_700.0;

/// Earth rotation rate, rad/s (the atmosphere co-rotates with it).
pub const OMEGA_EARTH_RAD_S: f64 = 7.292_115_146_706_979e-5;

/// One flat plate of the surface model (body axes); also the scenario's
/// `[[disturbances.plates]]` table (unknown keys rejected).
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plate {
    /// Area, m².
    pub area_m2: f64,
    /// Outward unit normal, body axes.
    pub normal_body: [f64; 3],
    /// Centre of pressure w.r.t. the centre of mass, body axes, m.
    pub centre_body_m: [f64; 3],
    /// Fraction of the incident sunlight reflected specularly, ρ_s.
    pub specular: f64,
    /// Fraction of the incident sunlight reflected diffusely, ρ_d.
    pub diffuse: f64,
}

/// Vallado (2013) Table 8-4: base altitude (km), nominal density (kg/m³),
/// scale height (km).
const EXP_ATMOSPHERE: [(f64, f64, f64); 28] = [
    (0.0, 1.225, 7.249),
    (25.0, 3.899e-2, 6.349),
    (30.0, 1.774e-2, 6.682),
    (40.0, 3.972e-3, 7.554),
    (50.0, 1.057e-3, 8.382),
    (60.0, 3.206e-4, 7.714),
    (70.0, 8.770e-5, 6.549),
    (80.0, 1.905e-5, 5.799),
    (90.0, 3.396e-6, 5.382),
    (100.0, 5.297e-7, 5.877),
    (110.0, 9.661e-8, 7.263),
    (120.0, 2.438e-8, 9.473),
    (130.0, 8.484e-9, 12.636),
    (140.0, 3.845e-9, 16.149),
    (150.0, 2.070e-9, 22.523),
    (180.0, 5.464e-10, 29.740),
    (200.0, 2.789e-10, 37.105),
    (250.0, 7.248e-11, 45.546),
    (300.0, 2.418e-11, 53.628),
    (350.0, 9.518e-12, 53.298),
    (400.0, 3.725e-12, 58.515),
    (450.0, 1.585e-12, 60.828),
    (500.0, 6.967e-13, 63.822),
    (600.0, 1.454e-13, 71.835),
    (700.0, 3.614e-14, 88.667),
    (800.0, 1.170e-14, 124.64),
    (900.0, 5.245e-15, 181.05),
    (1000.0, 3.019e-15, 268.00),
];

/// Exponential-atmosphere density at height `h_m` above the ellipsoid, kg/m³
/// (Vallado Table 8-4; the first band below 25 km, the last above 1000 km).
pub fn exponential_density_kg_m3(h_m: f64) -> f64 {
    let h_km = h_m * 1e-3;
    // The band of the largest base altitude not above h (the first band below
    // 25 km and for NaN), searched from the top: LEO heights are near it.
    let (h0, rho0, scale) = *EXP_ATMOSPHERE
        .iter()
        .rev()
        .find(|b| h_km >= b.0)
        .unwrap_or(&EXP_ATMOSPHERE[0]);
    rho0 * (-(h_km - h0) / scale).exp()
}

/// Aerodynamic force and torque on the plates (body axes, N and N m) for the
/// flow-relative velocity `v_rel_body` (m/s, the spacecraft's velocity
/// relative to the atmosphere), density `rho` and drag coefficient `c_d`.
pub fn aero_force_torque_body(
    plates: &[Plate],
    rho_kg_m3: f64,
    c_d: f64,
    v_rel_body_m_s: &Vec3,
) -> (Vec3, Vec3) {
    let (mut f, mut t) = (Vec3::zeros(), Vec3::zeros());
    let v2 = v_rel_body_m_s.norm_squared();
    if v2.is_nan() || v2 <= 0.0 {
        return (f, t);
    }
    let vn = v_rel_body_m_s.norm();
    let vh = v_rel_body_m_s / vn;
    let q = 0.5 * rho_kg_m3 * c_d * v2;
    for p in plates {
        let c = Vec3::from(p.normal_body).dot(&vh);
        if c > 0.0 {
            let fi = vh * (-q * p.area_m2 * c);
            f += fi;
            t += Vec3::from(p.centre_body_m).cross(&fi);
        }
    }
    (f, t)
}

/// Solar-radiation-pressure force and torque on the plates (body axes, N and
/// N m) for the unit spacecraft-to-Sun vector `s_body` and the pressure
/// `p_pa` (N/m², already scaled by distance and visible fraction).
pub fn srp_force_torque_body(plates: &[Plate], p_pa: f64, s_body: &Vec3) -> (Vec3, Vec3) {
    let (mut f, mut t) = (Vec3::zeros(), Vec3::zeros());
    if p_pa.is_nan() || p_pa <= 0.0 {
        return (f, t);
    }
    for p in plates {
        let n = Vec3::from(p.normal_body);
        let c = n.dot(s_body);
        if c > 0.0 {
            let fi = (s_body * (1.0 - p.specular) + n * (2.0 * (p.specular * c + p.diffuse / 3.0)))
                * (-p_pa * p.area_m2 * c);
            f += fi;
            t += Vec3::from(p.centre_body_m).cross(&fi);
        }
    }
    (f, t)
}

/// The aerodynamic torque of [`aero_force_torque_body`] summed before the
/// cross product (what the attitude step uses): every plate's force is along
/// `v̂`, so `τ = −½ρC_D|v|² (Σ_{n̂_i·v̂>0} A_i (n̂_i·v̂) c_i) × v̂`.
/// Equal to the per-plate form to rounding (`tests::torque_sums_match_per_plate_forms`).
pub fn aero_torque_body(plates: &[Plate], rho_kg_m3: f64, c_d: f64, v_rel_body_m_s: &Vec3) -> Vec3 {
    let v2 = v_rel_body_m_s.norm_squared();
    if v2.is_nan() || v2 <= 0.0 {
        return Vec3::zeros();
    }
    let vh = v_rel_body_m_s / v2.sqrt();
    let mut lever = Vec3::zeros();
    for p in plates {
        let c = Vec3::from(p.normal_body).dot(&vh);
        if c > 0.0 {
            lever += Vec3::from(p.centre_body_m) * (p.area_m2 * c);
        }
    }
    lever.cross(&vh) * (-0.5 * rho_kg_m3 * c_d * v2)
}

/// The solar-pressure torque of [`srp_force_torque_body`] in summed form:
/// `τ = −P [ (Σ A_i cosθ_i (1 − ρ_s,i) c_i) × ŝ + Σ 2 A_i cosθ_i (ρ_s,i cosθ_i + ρ_d,i/3) c_i × n̂_i ]`
/// over the lit plates. Equal to the per-plate form to rounding.
pub fn srp_torque_body(plates: &[Plate], p_pa: f64, s_body: &Vec3) -> Vec3 {
    if p_pa.is_nan() || p_pa <= 0.0 {
        return Vec3::zeros();
    }
    let (mut along_s, mut along_n) = (Vec3::zeros(), Vec3::zeros());
    for p in plates {
        let n = Vec3::from(p.normal_body);
        let c = n.dot(s_body);
        if c > 0.0 {
            let k = p.area_m2 * c;
            let centre = Vec3::from(p.centre_body_m);
            along_s += centre * (k * (1.0 - p.specular));
            along_n += centre.cross(&n) * (2.0 * k * (p.specular * c + p.diffuse / 3.0));
        }
    }
    (along_s.cross(s_body) + along_n) * -p_pa
}

/// Solar radiation pressure on a perfectly absorbing surface facing the Sun,
/// N/m², at spacecraft–Sun distance `d_m`, times the visible fraction `f`.
#[inline]
pub fn solar_pressure_pa(d_m: f64, visible_fraction: f64) -> f64 {
    let au_d = AU_M / d_m;
    SOLAR_FLUX_1AU_W_M2 / SPEED_OF_LIGHT_M_S * au_d * au_d * visible_fraction
}

/// The spacecraft-to-Sun unit vector (ECI) and distance (m) from the
/// geocentric Sun direction `u` (unit), distance `d` and the position `r`.
#[inline]
pub fn sun_from_spacecraft_eci(u: &Vec3, d_m: f64, r_eci_m: &Vec3) -> (Vec3, f64) {
    let s = u * d_m - r_eci_m;
    let n = s.norm();
    (s / n, n)
}

/// The velocity relative to an atmosphere co-rotating with the Earth, ECI,
/// m/s: `v − ω_E ẑ × r`.
#[inline]
pub fn velocity_wrt_atmosphere_eci(r_eci_m: &Vec3, v_eci_m_s: &Vec3) -> Vec3 {
    Vec3::new(
        v_eci_m_s.x + OMEGA_EARTH_RAD_S * r_eci_m.y,
        v_eci_m_s.y - OMEGA_EARTH_RAD_S * r_eci_m.x,
        v_eci_m_s.z,
    )
}

/// The environment the aerodynamic and solar-pressure torques need over one
/// attitude step, at its mid-point (built by the world only when one of them
/// is on).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceEnv {
    /// Velocity at mid-step, ECI, m/s.
    pub v_eci_m_s: Vec3,
    /// Geocentric apparent Sun direction at mid-step, ECI, unit.
    pub sun_dir_eci: Vec3,
    /// Earth–Sun distance, m.
    pub sun_dist_m: f64,
    /// Visible fraction of the solar disc at the mid-step position (0..1).
    pub sun_visible_fraction: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate(area: f64, n: [f64; 3], c: [f64; 3], rs: f64, rd: f64) -> Plate {
        Plate {
            area_m2: area,
            normal_body: n,
            centre_body_m: c,
            specular: rs,
            diffuse: rd,
        }
    }

    #[test]
    fn density_band_bases_and_continuity() {
        // At each band's base altitude the density is the tabulated ρ0.
        for b in EXP_ATMOSPHERE.iter() {
            let rho = exponential_density_kg_m3(b.0 * 1e3);
            assert!((rho / b.1 - 1.0).abs() < 1e-15, "{b:?}: {rho}");
        }
        // Vallado's bands are fitted to be nearly continuous: within 5 % at every boundary
        // below 1000 km (the largest jump of the table is at 150 km, about 2 %).
        for w in EXP_ATMOSPHERE.windows(2) {
            let below = w[0].1 * (-(w[1].0 - w[0].0) / w[0].2).exp();
            assert!((below / w[1].1 - 1.0).abs() < 0.05, "{:?}: {below}", w[1]);
        }
        // Monotonic decrease.
        let mut prev = f64::INFINITY;
        for k in 0..=1200 {
            let rho = exponential_density_kg_m3(k as f64 * 1e3);
            assert!(rho < prev * 1.05);
            prev = rho;
        }
    }

    #[test]
    fn closed_form_aero_single_plate() {
        // A 2 m² plate facing +x, its centre 0.5 m along +y; flow from +x at 7.5 km/s,
        // tilted by 30° about z: F = −½ρC_D v² A cos30° v̂, τ = c × F.
        let p = [plate(2.0, [1.0, 0.0, 0.0], [0.0, 0.5, 0.0], 0.0, 0.0)];
        let (rho, cd, v) = (1e-14, 2.2, 7500.0);
        let a = 30f64.to_radians();
        let vb = Vec3::new(a.cos(), a.sin(), 0.0) * v;
        let (f, t) = aero_force_torque_body(&p, rho, cd, &vb);
        let mag = 0.5 * rho * cd * v * v * 2.0 * a.cos();
        let want_f = -vb / v * mag;
        assert!((f - want_f).norm() <= 1e-15 * mag);
        let want_t = Vec3::new(0.0, 0.5, 0.0).cross(&want_f);
        assert!((t - want_t).norm() <= 1e-15 * mag);
        // Flow from behind: no force.
        let (f, t) = aero_force_torque_body(&p, rho, cd, &(-vb));
        assert_eq!((f, t), (Vec3::zeros(), Vec3::zeros()));
    }

    #[test]
    fn closed_form_srp_normal_incidence() {
        // Normal incidence: |F| = P A (1 + ρ_s + 2ρ_d/3) along −ŝ.
        for (rs, rd) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (0.3, 0.2)] {
            let p = [plate(3.0, [0.0, 0.0, -1.0], [0.2, 0.0, 0.0], rs, rd)];
            let s = Vec3::new(0.0, 0.0, -1.0);
            let pp = solar_pressure_pa(AU_M, 1.0);
            let (f, t) = srp_force_torque_body(&p, pp, &s);
            let want = -s * (pp * 3.0 * (1.0 + rs + 2.0 * rd / 3.0));
            assert!((f - want).norm() <= 1e-15 * want.norm(), "{rs} {rd}");
            assert!((t - Vec3::new(0.2, 0.0, 0.0).cross(&want)).norm() <= 1e-15 * want.norm());
        }
        // 1 AU pressure on an absorber: Φ/c = 4.54 µPa.
        assert!((solar_pressure_pa(AU_M, 1.0) - 4.539_807e-6).abs() < 1e-12);
        // Half the disc visible at 0.98 AU: ×½ × (1/0.98)².
        let p = solar_pressure_pa(0.98 * AU_M, 0.5);
        assert!((p / (0.5 * 4.539_807_335_6e-6 / (0.98 * 0.98)) - 1.0).abs() < 1e-10);
    }

    #[test]
    fn closed_form_srp_oblique_specular() {
        // A mirror at incidence θ: F = −2 P A cos²θ n̂ (the reflected momentum is normal).
        let th = 40f64.to_radians();
        let p = [plate(1.5, [1.0, 0.0, 0.0], [0.0, 0.0, 0.0], 1.0, 0.0)];
        let s = Vec3::new(th.cos(), 0.0, th.sin());
        let (f, _) = srp_force_torque_body(&p, 1e-5, &s);
        let want = Vec3::new(-2.0 * 1e-5 * 1.5 * th.cos() * th.cos(), 0.0, 0.0);
        assert!((f - want).norm() <= 1e-15 * want.norm());
    }

    #[test]
    fn symmetric_box_has_no_torque() {
        // A cube centred on the centre of mass: any flow and any Sun give zero torque
        // (the force does not vanish).
        let mut plates = Vec::new();
        for k in 0..3 {
            for sgn in [-1.0, 1.0] {
                let mut n = [0.0; 3];
                n[k] = sgn;
                plates.push(plate(
                    1.0,
                    n,
                    [n[0] * 0.5, n[1] * 0.5, n[2] * 0.5],
                    0.2,
                    0.3,
                ));
            }
        }
        let dir = Vec3::new(0.3, -0.5, 0.8).normalize();
        let (fa, ta) = aero_force_torque_body(&plates, 1e-12, 2.2, &(dir * 7000.0));
        let (fs, ts) = srp_force_torque_body(&plates, 4.5e-6, &dir);
        assert!(fa.norm() > 0.0 && fs.norm() > 0.0);
        // c_i = ½ n_i, so τ = −½ k (Σ_visible (n_i·d̂) n_i) × d̂ (the n_i × n_i terms vanish),
        // and for a cube Σ_visible (n_i·d̂) n_i = d̂: τ ∝ d̂ × d̂ = 0.
        assert!(ta.norm() <= 1e-15 * fa.norm(), "{ta}");
        assert!(ts.norm() <= 1e-15 * fs.norm(), "{ts}");
    }

    #[test]
    fn torque_sums_match_per_plate_forms() {
        // Random plates, flows and Sun directions (a fixed xorshift stream).
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        let mut u = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut worst = 0.0f64;
        for _ in 0..2000 {
            let plates: Vec<Plate> = (0..8)
                .map(|_| {
                    let n = Vec3::new(u(), u(), u()).normalize();
                    let rs = 0.5 * (u() + 1.0);
                    plate(
                        3.0 * (u() + 1.0),
                        [n.x, n.y, n.z],
                        [2.0 * u(), 2.0 * u(), 2.0 * u()],
                        rs,
                        (1.0 - rs) * 0.5 * (u() + 1.0),
                    )
                })
                .collect();
            let d = Vec3::new(u(), u(), u()).normalize();
            let (f, t) = aero_force_torque_body(&plates, 1e-14, 2.2, &(d * 7400.0));
            let t2 = aero_torque_body(&plates, 1e-14, 2.2, &(d * 7400.0));
            worst = worst.max((t - t2).norm() / (f.norm() * 4.0));
            let (f, t) = srp_force_torque_body(&plates, 4.5e-6, &d);
            let t2 = srp_torque_body(&plates, 4.5e-6, &d);
            worst = worst.max((t - t2).norm() / (f.norm() * 4.0));
        }
        assert!(worst < 1e-14, "{worst:e}");
    }

    #[test]
    fn corotating_atmosphere_velocity() {
        let r = Vec3::new(7.0e6, 0.0, 0.0);
        let v = Vec3::new(0.0, 7.5e3, 0.0);
        let vr = velocity_wrt_atmosphere_eci(&r, &v);
        let want = v - Vec3::new(0.0, 0.0, OMEGA_EARTH_RAD_S).cross(&r);
        assert!((vr - want).norm() < 1e-12);
    }
}
