//! Filter model and update checked against oracles we did not write:
//! scipy/mpmath `expm` and Van Loan (validation/data/kf_phi_expm.json) and
//! filterpy's KalmanFilter (validation/data/kf_filterpy_linear.json).

use nadir_fsw::kf::linear::{predict, update_scalar};
use nadir_fsw::kf::model::{process_noise, system_matrix, transition, ProcessNoise};
use nadir_fsw::kf::{idx, Mat12};
use nalgebra::{SMatrix, SVector};
use serde_json::Value;

fn load(name: &str) -> Value {
    let path = format!(
        "{}/../../validation/data/{}",
        env!("CARGO_MANIFEST_DIR"),
        name
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap()
}

fn mat<const R: usize, const C: usize>(v: &Value) -> SMatrix<f64, R, C> {
    let mut m = SMatrix::<f64, R, C>::zeros();
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), R);
    for (i, row) in rows.iter().enumerate() {
        let row = row.as_array().unwrap();
        assert_eq!(row.len(), C);
        for (j, x) in row.iter().enumerate() {
            m[(i, j)] = x.as_f64().unwrap();
        }
    }
    m
}

fn vecn<const N: usize>(v: &Value) -> SVector<f64, N> {
    let a = v.as_array().unwrap();
    // Accept [x, ...] or [[x], ...].
    let mut out = SVector::<f64, N>::zeros();
    for (i, x) in a.iter().enumerate() {
        out[i] = x
            .as_f64()
            .or_else(|| x.as_array().and_then(|r| r[0].as_f64()))
            .unwrap();
    }
    out
}

#[test]
fn val_scipy_expm_transition() {
    let d = load("kf_phi_expm.json");
    let w0 = d["omega0_rad_s"].as_f64().unwrap();
    assert!((w0 - 2.0 * std::f64::consts::PI / 6080.929).abs() < 1e-18);
    let mut worst: f64 = 0.0;
    for case in d["cases"].as_array().unwrap() {
        let c = case["c"].as_f64().unwrap() != 0.0;
        let dt = case["dt"].as_f64().unwrap();
        let a_ref: Mat12 = mat(&case["A"]);
        assert!(
            (system_matrix(w0, c) - a_ref).abs().max() < 1e-18,
            "A for c={c}"
        );
        let phi_ref: Mat12 = mat(&case["Phi_mp"]);
        let phi = transition(w0, dt, c);
        let err = (phi - phi_ref).abs().max();
        worst = worst.max(err);
        assert!(
            err < 1e-12,
            "Φ vs expm, dt={dt} c={c}: max abs diff {err:e}"
        );
    }
    println!("Φ vs mpmath expm: worst max-abs difference {worst:e} (tolerance 1e-12)");
}

#[test]
fn val_scipy_van_loan_q() {
    let d = load("kf_phi_expm.json");
    let w0 = d["omega0_rad_s"].as_f64().unwrap();
    let q = ProcessNoise {
        att_rad2_s: d["qa"].as_f64().unwrap(),
        drift_rad2_s3: d["qb"].as_f64().unwrap(),
        omega0e: d["qw"].as_f64().unwrap(),
        es_sys: d["qe"].as_f64().unwrap(),
    };
    for case in d["cases"].as_array().unwrap() {
        let c = case["c"].as_f64().unwrap() != 0.0;
        let dt = case["dt"].as_f64().unwrap();
        let q_ref: Mat12 = mat(&case["Qd_mp"]);
        let qd = process_noise(w0, dt, c, &q);
        // The Δt³-truncated Van Loan series: relative error per entry O(ω0 Δt), so
        // we require 1e-3 relative to each diagonal scale (√(Qii Qjj)) at the filter's
        // steps (≤ 0.27 s) and 2e-2 at 30 s.
        let tol = if dt < 1.0 { 1e-3 } else { 2e-2 };
        let mut worst: f64 = 0.0;
        for i in 0..idx::N {
            for j in 0..idx::N {
                let scale = (q_ref[(i, i)] * q_ref[(j, j)]).sqrt();
                if scale == 0.0 {
                    assert_eq!(qd[(i, j)], 0.0);
                    continue;
                }
                let e = (qd[(i, j)] - q_ref[(i, j)]).abs() / scale;
                worst = worst.max(e);
            }
        }
        println!("Q vs Van Loan (mpmath), dt={dt} c={c}: worst scaled difference {worst:e} (tol {tol:e})");
        assert!(worst < tol, "dt={dt} c={c}: {worst:e}");
    }
}

#[test]
fn val_filterpy_linear_kf() {
    let d = load("kf_filterpy_linear.json");
    let f: SMatrix<f64, 4, 4> = mat(&d["F"]);
    let q: SMatrix<f64, 4, 4> = mat(&d["Q"]);
    let h: SMatrix<f64, 2, 4> = mat(&d["H"]);
    let r: SMatrix<f64, 2, 2> = mat(&d["R"]);
    assert_eq!(
        r[(0, 1)],
        0.0,
        "sequential scalar updates need a diagonal R"
    );
    let mut x: SVector<f64, 4> = vecn(&d["x0"]);
    let mut p: SMatrix<f64, 4, 4> = mat(&d["P0"]);
    let meas = d["measurements"].as_array().unwrap();
    let steps = d["steps"].as_array().unwrap();
    let mut worst: f64 = 0.0;
    for (k, (z, st)) in meas.iter().zip(steps).enumerate() {
        let z: SVector<f64, 2> = vecn(z);
        predict(&mut x, &mut p, &f, &q);
        let xp: SVector<f64, 4> = vecn(&st["x_prior"]);
        let pp: SMatrix<f64, 4, 4> = mat(&st["P_prior"]);
        worst = worst.max((x - xp).abs().max()).max((p - pp).abs().max());
        for m in 0..2 {
            let hm: SVector<f64, 4> = h.row(m).transpose();
            update_scalar(&mut x, &mut p, &hm, z[m], 0.0, r[(m, m)]).unwrap();
        }
        let xs: SVector<f64, 4> = vecn(&st["x_post"]);
        let ps: SMatrix<f64, 4, 4> = mat(&st["P_post"]);
        let e = (x - xs).abs().max().max((p - ps).abs().max());
        worst = worst.max(e);
        assert!(e < 1e-9, "step {k}: max difference {e:e}");
    }
    println!("filterpy KalmanFilter vs nadir sequential Joseph updates: worst difference {worst:e} over {} steps", steps.len());
}
