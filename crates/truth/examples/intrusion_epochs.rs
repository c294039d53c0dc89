//! Where the Sun and the Moon enter the earth sensor's scan on the paper's
//! orbit: for each scenario epoch (the paper's epoch + d days, d = 0 … 365,
//! the paper's orbital elements at that epoch, as a scenario with only
//! `[epoch] utc` changed flies them), the intrusion windows of the Sun and of
//! the Moon over the first `orbits` nodal orbits, spacecraft at zero attitude
//! (the orbit frame), the default two-head scanner and the default intrusion
//! parameters (`nadir_truth::sensors::intrusion`).
//!
//! `cargo run --release -p nadir-truth --example intrusion_epochs [days] [orbits] [step_s]`
//! (defaults 366, 15, 5). Prints one line per epoch with an intrusion:
//! day, epoch, body, head, number of windows, first window start and
//! duration (s from the epoch), total time in the strip, and for the Moon its illuminated
//! fraction k = (1 − cos E)/2 at the epoch (E the geocentric Sun–Moon elongation; the model
//! counts the Moon whatever its phase, docs/model.md#intrusion).

use nadir_geometry::consts::R_EARTH_M;
use nadir_truth::moon::MoonTrack;
use nadir_truth::orbit::{Elements, ForceModel, OrbitTrack, Propagator};
use nadir_truth::sensors::conical::{scan_geometry, ConicalEarthSensorConfig};
use nadir_truth::sensors::intrusion::{bodies_seen, in_strip, IntrusionConfig};
use nadir_truth::sun::SunTrack;
use nadir_truth::time;

fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numbers: days orbits step_s"))
        .collect();
    let days = args.first().copied().unwrap_or(366.0) as i64;
    let orbits = args.get(1).copied().unwrap_or(15.0);
    let step_s = args.get(2).copied().unwrap_or(5.0);
    let t_end_ns = time::s_to_ns(orbits * 6080.929);
    let step_ns = time::s_to_ns(step_s);
    let scanner = ConicalEarthSensorConfig::default_two_head();
    let cfg = IntrusionConfig {
        sun: true,
        moon: true,
        ..Default::default()
    };
    let r_h = R_EARTH_M + scanner.horizon.height_m;
    // The orbit in ECI depends only on the elements and the time since the
    // epoch (the J2 field is static in ECI): one track serves every epoch.
    let prop = Propagator::from_elements(&Elements::table1(), ForceModel::J2).unwrap();
    let mut track = OrbitTrack::new(prop);
    let mut states = Vec::new();
    let mut t = 0;
    while t <= t_end_ns {
        let (r, v) = track.eval(t);
        let q = nadir_geometry::q_orbit_from_eci(&r, &v).unwrap();
        states.push((t, r, q));
        t += step_ns;
    }
    let e0 = time::parse_epoch_utc("2002-01-01T03:50:00Z").unwrap();
    println!(
        "day  epoch (UTC)          body  head  windows  first_start_s  first_duration_s  total_s"
    );
    for d in 0..days {
        let ep = time::epoch_at(&e0, d * 86_400_000_000_000);
        let jd0 = time::jd_tt(&ep);
        let mut sun = SunTrack::new(jd0);
        let mut moon = MoonTrack::new(jd0);
        // [body][head]: (windows, first start, first duration, total, in window since)
        let mut acc = [[(0u32, -1.0f64, 0.0f64, 0.0f64, None::<i64>); 2]; 2];
        for &(t, r, q) in &states {
            let (u, dist) = sun.eval(t);
            let b = bodies_seen(&cfg, &r, Some(u * dist), Some(moon.eval(t)), r_h);
            for (k, seen) in b.iter().enumerate() {
                for (h, a) in acc[k].iter_mut().enumerate() {
                    let g = scan_geometry(&scanner, h, &q);
                    let inside = seen.as_ref().is_some_and(|s| {
                        in_strip(&g, &s.dir_eci, s.strip_half_width_rad).is_some()
                    });
                    close_or_open(a, inside, t);
                }
            }
        }
        let (u0, _) = sun.eval(0);
        let illum = 0.5 * (1.0 - u0.dot(&moon.eval(0).normalize()));
        for (k, body) in ["sun", "moon"].iter().enumerate() {
            for (h, a) in acc[k].iter_mut().enumerate() {
                close_or_open(a, false, t_end_ns + step_ns);
                if a.0 > 0 {
                    let k = if k == 1 {
                        format!("{illum:10.2}")
                    } else {
                        String::new()
                    };
                    println!(
                        "{d:3}  {}  {body:4}  {h:4}  {:7}  {:13.0}  {:16.0}  {:7.0}  {k}",
                        iso(&ep),
                        a.0,
                        a.1,
                        a.2,
                        a.3
                    );
                }
            }
        }
    }
}

/// Window bookkeeping: open a window when `inside` starts, close it when it ends.
fn close_or_open(a: &mut (u32, f64, f64, f64, Option<i64>), inside: bool, t: i64) {
    match (inside, a.4) {
        (true, None) => a.4 = Some(t),
        (false, Some(t0)) => {
            let dur = (t - t0) as f64 * 1e-9;
            if a.0 == 0 {
                a.1 = t0 as f64 * 1e-9;
                a.2 = dur;
            }
            a.0 += 1;
            a.3 += dur;
            a.4 = None;
        }
        _ => {}
    }
}

fn iso(e: &hifitime::Epoch) -> String {
    let (y, m, d, hh, mm, ss, _) = e.to_gregorian_utc();
    format!("{y:04}-{m:02}-{d:02}T{hh:02}:{mm:02}:{ss:02}")
}
