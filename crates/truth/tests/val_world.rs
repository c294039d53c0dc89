//! Validation of the truth world against independent reference data
//! (`validation/data/`, produced with scipy DOP853, pyerfa and skyfield + DE421;
//! see validation/PROVENANCE.md). Each test prints the maximum error found.

use nadir_interfaces::WheelCommand;
use nadir_truth::eclipse::ShadowModel;
use nadir_truth::orbit::{Elements, ForceModel, Propagator, DEFAULT_ORBIT_STEP_NS};
use nadir_truth::world::{World, WorldConfig};
use nadir_truth::{frames, sun, time, Vec3};

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../validation/data/");
const DEG: f64 = 180.0 / std::f64::consts::PI;

fn read_csv(name: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let path = format!("{DATA}{name}");
    let mut rdr = csv::Reader::from_path(&path)
        .unwrap_or_else(|e| panic!("reference file {path} missing or unreadable: {e}"));
    let head = rdr
        .headers()
        .unwrap()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let rows = rdr
        .records()
        .map(|r| r.unwrap().iter().map(|s| s.to_string()).collect())
        .collect();
    (head, rows)
}

fn col(head: &[String], name: &str) -> usize {
    head.iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("column {name} not in {head:?}"))
}

fn f(row: &[String], i: usize) -> f64 {
    row[i].parse().unwrap()
}

fn epoch() -> hifitime::Epoch {
    time::parse_epoch_utc("2002-01-01T03:50:00Z").unwrap()
}

#[test]
fn val_scipy_initial_state() {
    let (h, rows) = read_csv("orbit_initial_state.csv");
    let r = &rows[0];
    let r_ref = Vec3::new(
        f(r, col(&h, "x_m")),
        f(r, col(&h, "y_m")),
        f(r, col(&h, "z_m")),
    );
    let v_ref = Vec3::new(
        f(r, col(&h, "vx_m_s")),
        f(r, col(&h, "vy_m_s")),
        f(r, col(&h, "vz_m_s")),
    );
    let (rr, vv) = Elements::table1().to_state().unwrap();
    let (dr, dv) = ((rr - r_ref).norm(), (vv - v_ref).norm());
    println!("val_scipy_initial_state: |Δr| = {dr:.3e} m, |Δv| = {dv:.3e} m/s");
    assert!(dr < 1e-6 && dv < 1e-9);
}

/// Propagate from the file's first row with `model`; returns (max |Δr|, max |Δv|)
/// for the propagator and for the world's interpolated track.
fn orbit_errors(file: &str, model: ForceModel) -> (f64, f64, f64, f64) {
    let (h, rows) = read_csv(file);
    let ix: Vec<usize> = ["t_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"]
        .iter()
        .map(|c| col(&h, c))
        .collect();
    let state = |row: &Vec<String>| {
        (
            Vec3::new(f(row, ix[1]), f(row, ix[2]), f(row, ix[3])),
            Vec3::new(f(row, ix[4]), f(row, ix[5]), f(row, ix[6])),
        )
    };
    let (r0, v0) = state(&rows[0]);
    let mut prop = Propagator::from_state(r0, v0, model, DEFAULT_ORBIT_STEP_NS);
    let mut cfg = WorldConfig::table1();
    cfg.force_model = model;
    let mut world = World::new(&cfg).unwrap();
    // The world starts from the elements; they match the file's first row to 1e-9 m.
    let (mut er, mut ev, mut wr, mut wv) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let cmd = WheelCommand::default();
    for row in &rows {
        let t_ns = time::s_to_ns(f(row, ix[0]));
        let (r_ref, v_ref) = state(row);
        let s = prop.state_at(t_ns);
        er = er.max((s.r_m - r_ref).norm());
        ev = ev.max((s.v_m_s - v_ref).norm());
        if t_ns > world.t_ns() {
            world.advance_to(t_ns, &cmd);
        }
        let snap = world.snapshot();
        wr = wr.max((snap.r_eci_m - r_ref).norm());
        wv = wv.max((snap.v_eci_m_s - v_ref).norm());
    }
    (er, ev, wr, wv)
}

#[test]
fn val_scipy_j2_orbit() {
    let (er, ev, wr, wv) = orbit_errors("orbit_j2_table1.csv", ForceModel::J2);
    println!("val_scipy_j2_orbit (15 orbits, every 60 s): propagator max |Δr| = {er:.3e} m, |Δv| = {ev:.3e} m/s; world (Hermite) max |Δr| = {wr:.3e} m, |Δv| = {wv:.3e} m/s");
    assert!(er < 1.0 && wr < 1.0, "J2 orbit off by {er} m / {wr} m");
    assert!(ev < 1e-3 && wv < 1e-3);
}

#[test]
fn val_scipy_two_body_orbit() {
    let (er, ev, wr, wv) = orbit_errors("orbit_twobody_table1.csv", ForceModel::TwoBody);
    println!("val_scipy_two_body_orbit (15 orbits, every 60 s): propagator max |Δr| = {er:.3e} m, |Δv| = {ev:.3e} m/s; world (Hermite) max |Δr| = {wr:.3e} m, |Δv| = {wv:.3e} m/s");
    assert!(
        er < 1e-3 && wr < 1e-3,
        "two-body orbit off by {er} m / {wr} m"
    );
    assert!(ev < 1e-6 && wv < 1e-6);
}

#[test]
fn val_erfa_gmst82() {
    let (h, rows) = read_csv("gmst_erfa.csv");
    let (iu, iw, ifr, ig) = (
        col(&h, "utc_iso"),
        col(&h, "jd_utc_whole"),
        col(&h, "jd_utc_frac"),
        col(&h, "gmst_rad"),
    );
    let ang = |a: f64, b: f64| {
        let d = (a - b).rem_euclid(std::f64::consts::TAU);
        d.min(std::f64::consts::TAU - d)
    };
    let (mut e_cols, mut e_iso, mut e_world, mut e_split) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let e0 = epoch();
    let mut world = World::new(&WorldConfig::table1()).unwrap();
    let cmd = WheelCommand::default();
    for row in &rows {
        let g_ref = f(row, ig);
        // 1. The formula from the exact doubles passed to ERFA.
        e_cols = e_cols.max(ang(frames::gmst82_rad(f(row, iw), f(row, ifr)), g_ref));
        // 2. The whole chain from the ISO string: parse → split → GMST.
        let ep = time::parse_epoch_utc(&format!("{}Z", row[iu])).unwrap();
        let (w, fr) = time::jd_utc_split(&ep);
        e_split = e_split.max((w - f(row, iw)).abs() + (fr - f(row, ifr)).abs() * 86_400.0);
        e_iso = e_iso.max(ang(frames::gmst82_rad(w, fr), g_ref));
        // 3. The world's fast path (epoch split + t) for the instants after the epoch.
        let dt_s = (ep - e0).to_seconds();
        if (0.0..3.0 * 86_400.0).contains(&dt_s) {
            let t_ns = time::s_to_ns(dt_s);
            if t_ns > world.t_ns() {
                world.advance_to(t_ns, &cmd);
            }
            world.update_environment();
            e_world = e_world.max(ang(world.snapshot().gmst_rad, g_ref));
        }
    }
    println!("val_erfa_gmst82 ({} instants): max |ΔGMST| from ERFA's doubles {e_cols:.3e} rad, from the ISO string {e_iso:.3e} rad (split differs by ≤ {e_split:.3e} s), world fast path {e_world:.3e} rad", rows.len());
    assert!(e_cols < 1e-9 && e_iso < 1e-9 && e_world < 1e-9);
}

#[test]
fn val_skyfield_sun_direction() {
    let (h, rows) = read_csv("sun_skyfield_de421.csv");
    let c = |n: &str| col(&h, n);
    let (it, ijd, id) = (c("t_s"), c("jd_tt"), c("dist_m"));
    let e0 = epoch();
    let mut track = sun::SunTrack::new(time::jd_tt(&e0));
    let (mut e_geo, mut e_app, mut e_track, mut e_jd, mut e_dist) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let angle = |a: &Vec3, b: &Vec3| {
        a.normalize()
            .cross(&b.normalize())
            .norm()
            .atan2(a.normalize().dot(&b.normalize()))
            * DEG
    };
    for row in &rows {
        let t_ns = time::s_to_ns(f(row, it));
        let jd = time::jd_tt(&time::epoch_at(&e0, t_ns));
        e_jd = e_jd.max((jd - f(row, ijd)).abs() * 86_400.0);
        let s = sun::sun_at_jd_tt(jd);
        let astr = Vec3::new(
            f(row, c("x_astr")),
            f(row, c("y_astr")),
            f(row, c("z_astr")),
        );
        let app = Vec3::new(f(row, c("x_app")), f(row, c("y_app")), f(row, c("z_app")));
        e_geo = e_geo.max(angle(&s.dir_geometric_eci, &astr));
        e_app = e_app.max(angle(&s.dir_apparent_eci, &app));
        let (u, _) = track.eval(t_ns);
        e_track = e_track.max(angle(&u, &app));
        e_dist = e_dist.max((s.dist_m - f(row, id)).abs() / f(row, id));
    }
    println!("val_skyfield_sun_direction ({} rows, 2 days): geometric vs astrometric {:.2e}° ({:.2}″), apparent vs apparent {:.2e}° ({:.2}″), world track {:.2e}°, distance rel {e_dist:.1e}, JD(TT) chain {e_jd:.1e} s", rows.len(), e_geo, e_geo * 3600.0, e_app, e_app * 3600.0, e_track);
    assert!(e_geo < 0.005 && e_app < 0.005 && e_track < 0.005);
    assert!(e_dist < 1e-5 && e_jd < 1e-3);
}

/// Conical boundary functions from the geometry: (c − (a+b), c − (b−a)).
fn cone_functions(r: &Vec3, u: &Vec3, d: f64) -> (f64, f64) {
    use nadir_geometry::consts::{R_EARTH_M, R_SUN_M};
    let s = u * d - r;
    let a = (R_SUN_M / s.norm()).asin();
    let b = (R_EARTH_M / r.norm()).asin();
    let c = (-r.dot(&s) / (r.norm() * s.norm())).clamp(-1.0, 1.0).acos();
    (c - (a + b), c - (b - a))
}

#[test]
fn val_skyfield_eclipse_events() {
    use nadir_geometry::consts::R_EARTH_M;
    let (h, rows) = read_csv("eclipse_events.csv");
    let (im, ie, it) = (col(&h, "model"), col(&h, "event"), col(&h, "t_s"));
    let reference: Vec<(String, String, f64)> = rows
        .iter()
        .map(|r| (r[im].clone(), r[ie].clone(), f(r, it)))
        .collect();
    let horizon_s = 172_800.0;
    // Run the world (conical and cylindrical) at 1 s, find sign changes of the
    // boundary functions and interpolate linearly between samples.
    let mut found: Vec<(String, String, f64)> = Vec::new();
    let mut inconsistent = 0usize;
    for model in [ShadowModel::Conical, ShadowModel::Cylindrical] {
        let mut cfg = WorldConfig::table1();
        cfg.eclipse_model = model;
        let mut w = World::new(&cfg).unwrap();
        let cmd = WheelCommand::default();
        let mut prev: Option<(f64, f64, f64)> = None;
        let mut k = 0i64;
        loop {
            let s = w.snapshot();
            let t = time::ns_to_s(s.t_ns);
            let (gp, gu) = cone_functions(&s.r_eci_m, &s.sun_dir_eci, s.sun_dist_m);
            let proj = s.r_eci_m.dot(&s.sun_dir_eci);
            let gc = if proj < 0.0 {
                (s.r_eci_m.norm_squared() - proj * proj).sqrt() - R_EARTH_M
            } else {
                1e7
            };
            // The world's own fraction must agree with the geometry.
            let fr = s.sun_visible_fraction;
            match model {
                ShadowModel::Conical => {
                    if (gp > 1e-9 && fr != 1.0)
                        || (gu < -1e-9 && fr != 0.0)
                        || (gp < -1e-9 && gu > 1e-9 && !(fr > 0.0 && fr < 1.0))
                    {
                        inconsistent += 1;
                    }
                }
                _ => {
                    if (gc > 1.0 && fr != 1.0) || (gc < -1.0 && fr != 0.0) {
                        inconsistent += 1;
                    }
                }
            }
            let g = match model {
                ShadowModel::Conical => (gp, gu, 0.0),
                _ => (gc, 0.0, 0.0),
            };
            if let Some((tp, p0, p1)) = prev {
                let cross = |a: f64, b: f64| a.signum() != b.signum();
                let at = |a: f64, b: f64| tp + (t - tp) * a / (a - b);
                let m = if model == ShadowModel::Conical {
                    "conical"
                } else {
                    "cylindrical"
                };
                if cross(p0, g.0) {
                    let name = match (model, g.0 < 0.0) {
                        (ShadowModel::Conical, true) => "penumbra_entry",
                        (ShadowModel::Conical, false) => "penumbra_exit",
                        (_, true) => "entry",
                        (_, false) => "exit",
                    };
                    found.push((m.into(), name.into(), at(p0, g.0)));
                }
                if model == ShadowModel::Conical && cross(p1, g.1) {
                    found.push((
                        m.into(),
                        if g.1 < 0.0 {
                            "umbra_entry"
                        } else {
                            "umbra_exit"
                        }
                        .into(),
                        at(p1, g.1),
                    ));
                }
            }
            prev = Some((t, g.0, g.1));
            if t >= horizon_s {
                break;
            }
            k += 1;
            w.advance_to(k * 1_000_000_000, &cmd);
            w.update_environment();
        }
    }
    // Match every reference event to the found event of the same kind.
    let mut max_dt = 0.0f64;
    for (m, e, t) in &reference {
        let best = found
            .iter()
            .filter(|(fm, fe, _)| fm == m && fe == e)
            .map(|(_, _, ft)| (ft - t).abs())
            .fold(f64::INFINITY, f64::min);
        max_dt = max_dt.max(best);
    }
    println!("val_skyfield_eclipse_events: {} reference events, {} found; max |Δt| = {max_dt:.3} s; fraction/geometry inconsistencies: {inconsistent}", reference.len(), found.len());
    assert_eq!(found.len(), reference.len());
    assert!(max_dt < 1.0, "eclipse event off by {max_dt} s");
    assert_eq!(inconsistent, 0);
}

/// The Moon (`nadir_truth::moon`, Montenbruck & Gill's low-precision series)
/// against astropy's built-in ephemeris (ERFA moon98, Meeus ch. 47; GCRS,
/// apparent), 657 instants 2000–2027 (`validation/data/moon_astropy_builtin.csv`).
/// Tolerances from the theory's stated accuracy (a few arcminutes, ~500 km):
/// direction 0.3°, distance 1 %.
#[test]
fn val_astropy_moon_ephemeris() {
    use nadir_truth::moon;
    let (h, rows) = read_csv("moon_astropy_builtin.csv");
    let c = |n: &str| col(&h, n);
    let (ijd, ix, iy, iz) = (c("jd_tt"), c("x_m"), c("y_m"), c("z_m"));
    let (mut e_dir, mut e_dist, mut sum2) = (0.0f64, 0.0f64, 0.0f64);
    for row in &rows {
        let p = moon::moon_position_eci_m(f(row, ijd));
        let q = Vec3::new(f(row, ix), f(row, iy), f(row, iz));
        let a = p.cross(&q).norm().atan2(p.dot(&q)) * DEG;
        e_dir = e_dir.max(a);
        sum2 += a * a;
        e_dist = e_dist.max((p.norm() - q.norm()).abs() / q.norm());
    }
    // The nadir time chain gives the oracle's JD(TT) for the first row (the paper's epoch).
    let jd0 = time::jd_tt(&epoch());
    assert!((jd0 - f(&rows[0], ijd)).abs() * 86_400.0 < 1e-3);
    let rms = (sum2 / rows.len() as f64).sqrt();
    println!(
        "val_astropy_moon_ephemeris ({} rows): direction max {e_dir:.4}° rms {rms:.4}°, distance max {:.3} %",
        rows.len(),
        e_dist * 100.0
    );
    assert!(e_dir < 0.3 && e_dist < 0.01);
}
