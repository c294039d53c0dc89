//! Validation of the flat-plate aerodynamic-drag and solar-radiation-pressure
//! forces and torques ([`nadir_truth::disturbances::aero_force_torque_body`],
//! [`nadir_truth::disturbances::srp_force_torque_body`]) against an
//! independent tool: Basilisk 2.12.1's `FacetDragDynamicEffector` and
//! `FacetSRPDynamicEffector` (`validation/data/facets_basilisk.json`, script
//! `validation/scripts/gen_facets_basilisk.py`, see validation/PROVENANCE.md §10).
//!
//! The file gives, per case, the plates and exactly the inputs Basilisk used in
//! body axes: the flow velocity (Basilisk's drag uses the inertial velocity,
//! `[BN] v_BN_N`), the spacecraft-to-Sun unit vector and the pressure (from
//! Basilisk's own flux constant, 1368 W/m², times the illumination factor), so
//! the comparison tests the plate formulas, not the environment models. Each
//! test prints the largest differences it measured.

use nadir_truth::disturbances::{
    aero_force_torque_body, aero_torque_body, solar_pressure_pa, srp_force_torque_body,
    srp_torque_body, Plate, SOLAR_FLUX_1AU_W_M2,
};
use nadir_truth::Vec3;
use serde::Deserialize;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../validation/data/");

/// Relative tolerance on the force (|ΔF|/|F|) and on the torque
/// (|Δτ|/(|F| max|c|)): round-off only, the formulas are the same.
const TOL: f64 = 1e-12;

/// Basilisk's solar flux at 1 AU (facetSRPDynamicEffector.cpp), W/m².
const BSK_SOLAR_FLUX_W_M2: f64 = 1368.0;

#[derive(Deserialize)]
struct Case {
    kind: String,
    plates: Vec<Plate>,
    rho_kg_m3: f64,
    c_d: f64,
    v_rel_body_m_s: [f64; 3],
    sun_body_unit: [f64; 3],
    sun_dist_m: f64,
    illumination: f64,
    p_pa: f64,
    drag_force_body_n: [f64; 3],
    drag_torque_body_nm: [f64; 3],
    srp_force_body_n: [f64; 3],
    srp_torque_body_nm: [f64; 3],
}

#[derive(Deserialize)]
struct File {
    basilisk_version: String,
    cases: Vec<Case>,
}

fn load() -> File {
    let path = format!("{DATA}facets_basilisk.json");
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reference file {path} missing or unreadable: {e}"));
    let file: File = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert_eq!(file.basilisk_version, "2.12.1");
    assert!(file.cases.len() >= 40, "only {} cases", file.cases.len());
    file
}

fn v3(a: &[f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// Largest plate lever arm |c| of the case (the torque scale is |F| max|c|).
fn max_lever(plates: &[Plate]) -> f64 {
    plates
        .iter()
        .map(|p| v3(&p.centre_body_m).norm())
        .fold(0.0, f64::max)
}

/// Running maxima of the force, torque-scale and plain torque relative differences.
#[derive(Default)]
struct Worst {
    force: f64,
    torque_scaled: f64,
    torque: f64,
    n: usize,
    zero: usize,
}

impl Worst {
    fn check(&mut self, what: &str, i: usize, case: &Case, got: (Vec3, Vec3), want: (Vec3, Vec3)) {
        let f_norm = want.0.norm();
        if f_norm == 0.0 {
            // No plate faces the flow / the Sun: Basilisk gives exactly zero, so must nadir.
            assert!(
                want.1.norm() == 0.0 && got.0.norm() == 0.0 && got.1.norm() == 0.0,
                "{what} case {i}: Basilisk gives zero, nadir {got:?}"
            );
            self.zero += 1;
            return;
        }
        let df = (got.0 - want.0).norm() / f_norm;
        let dt_scaled = (got.1 - want.1).norm() / (f_norm * max_lever(&case.plates));
        let dt = (got.1 - want.1).norm() / want.1.norm();
        assert!(
            df < TOL && dt_scaled < TOL,
            "{what} case {i} ({}): force {:?} vs Basilisk {:?} (rel {df:.2e}), torque {:?} vs {:?} \
             (rel to |F| max|c| {dt_scaled:.2e})",
            case.kind,
            got.0,
            want.0,
            got.1,
            want.1
        );
        self.force = self.force.max(df);
        self.torque_scaled = self.torque_scaled.max(dt_scaled);
        self.torque = self.torque.max(dt);
        self.n += 1;
    }
}

#[test]
fn val_basilisk_facet_drag() {
    let file = load();
    let mut worst = Worst::default();
    for (i, case) in file.cases.iter().enumerate() {
        let got = aero_force_torque_body(
            &case.plates,
            case.rho_kg_m3,
            case.c_d,
            &v3(&case.v_rel_body_m_s),
        );
        let want = (v3(&case.drag_force_body_n), v3(&case.drag_torque_body_nm));
        worst.check("drag", i, case, got, want);
        // The summed torque form the attitude step uses.
        let t = aero_torque_body(
            &case.plates,
            case.rho_kg_m3,
            case.c_d,
            &v3(&case.v_rel_body_m_s),
        );
        worst.check("drag (summed torque)", i, case, (want.0, t), want);
    }
    println!(
        "facet drag vs Basilisk {}: {} checks (per-plate and summed forms; +{} with no plate facing the flow), max |ΔF|/|F| = {:.2e}, max |Δτ|/(|F| max|c|) = {:.2e}, \
         max |Δτ|/|τ| = {:.2e}",
        file.basilisk_version, worst.n, worst.zero, worst.force, worst.torque_scaled, worst.torque
    );
}

#[test]
fn val_basilisk_facet_srp() {
    let file = load();
    let mut worst = Worst::default();
    let mut worst_p = 0.0f64;
    for (i, case) in file.cases.iter().enumerate() {
        let s = v3(&case.sun_body_unit);
        assert!(
            (s.norm() - 1.0).abs() < 1e-15,
            "case {i}: Sun vector not unit"
        );
        // Basilisk's pressure is nadir's `solar_pressure_pa` with its own flux constant
        // (same AU, same speed of light, same (AU/d)² law, times the illumination factor).
        // The force and torque of each case are checked twice: the per-plate form
        // (`*_force_torque_body`) and the summed torque the attitude step uses.
        let p_nadir = solar_pressure_pa(case.sun_dist_m, case.illumination);
        let rel_p = (p_nadir * BSK_SOLAR_FLUX_W_M2 / SOLAR_FLUX_1AU_W_M2 / case.p_pa - 1.0).abs();
        assert!(
            rel_p < 1e-14,
            "case {i}: pressure {p_nadir} vs {}",
            case.p_pa
        );
        worst_p = worst_p.max(rel_p);
        let got = srp_force_torque_body(&case.plates, case.p_pa, &s);
        let want = (v3(&case.srp_force_body_n), v3(&case.srp_torque_body_nm));
        worst.check("SRP", i, case, got, want);
        let t = srp_torque_body(&case.plates, case.p_pa, &s);
        worst.check("SRP (summed torque)", i, case, (want.0, t), want);
    }
    println!(
        "facet SRP vs Basilisk {}: {} checks (per-plate and summed forms; +{} with no plate facing the Sun), max |ΔF|/|F| = {:.2e}, max |Δτ|/(|F| max|c|) = {:.2e}, \
         max |Δτ|/|τ| = {:.2e}",
        file.basilisk_version, worst.n, worst.zero, worst.force, worst.torque_scaled, worst.torque
    );
    println!(
        "SRP pressure: Basilisk's = nadir's solar_pressure_pa × 1368/1361 to {worst_p:.2e} (relative); \
         nadir's 1361 W/m² flux gives {:.2} % less pressure than Basilisk's 1368",
        (1.0 - SOLAR_FLUX_1AU_W_M2 / BSK_SOLAR_FLUX_W_M2) * 100.0
    );
}
