//! # Sun: analytic ephemeris in ECI (GCRF axes)
//!
//! * Input: Julian date in TT (TDB ≈ TT, |TDB − TT| < 2 ms, negligible).
//! * Output ([`SunState`]): unit vector Earth → Sun in ECI (J2000 mean equator
//!   and equinox ≈ GCRF axes; the ~20 mas frame bias is neglected), both the
//!   **geometric** direction and the **apparent** one (annual aberration
//!   included), and the Earth–Sun distance (m).
//!   The world and the sensors use the **apparent** direction: that is the
//!   direction from which sunlight arrives at the (geocentric) spacecraft, and
//!   also the axis of the Earth's shadow.
//! * Equations:
//!   1. Heliocentric ecliptic longitude L, latitude B and radius R of the Earth
//!      (mean ecliptic and equinox of date) from the truncated VSOP87D series of
//!      Meeus, *Astronomical Algorithms* (2nd ed.), Appendix III (as used by the
//!      NREL SPA, Reda & Andreas 2004): `X = Σ_k τ^k Σ_i A cos(B + C τ)`,
//!      τ = Julian millennia TT from J2000. Quoted accuracy ≈ 1″.
//!   2. Geocentric Sun λ = L + π, β = −B; FK5 correction (Meeus 25.9):
//!      Δλ = −0.09033″, Δβ = 0.03916″ (cos λ′ − sin λ′), λ′ = λ − 1.397° T − 0.00031° T².
//!   3. Ecliptic of date → mean equator of date with the IAU 1980 mean
//!      obliquity ε = 23°26′21.448″ − 46.8150″ T − 0.00059″ T² + 0.001813″ T³.
//!   4. Mean of date → J2000 with the IAU 1976 precession (Lieske 1979):
//!      `r_J2000 = P(T)ᵀ r_date`, `P = R3(−z) R2(θ) R3(−ζ)`. Nutation is not
//!      applied (GCRF axes are not "of date").
//!   5. Geometric = instantaneous Sun − Earth (equal to the light-time
//!      "astrometric" position to < 0.01″: the Sun moves ~6 km in 8.3 min).
//!      Apparent = normalise(û + v_E/c), with v_E the Earth's heliocentric
//!      velocity from the analytic derivative of the series (first-order
//!      aberration, ≈ 20.5″).
//! * Sparse evaluation: [`SunTrack`] evaluates the series every
//!   [`SUN_NODE_NS`] (300 s) and interpolates linearly (renormalised) between
//!   nodes; chord error ≤ (ω☉ Δt)²/8 ≈ 2e-9 rad.
//! * Assumptions/limits: valid a few millennia around J2000; accuracy set by
//!   the series truncation (~1″) and the neglected frame bias (0.02″).
//! * Tests: `tests/val_world.rs::val_skyfield_sun_direction` (DE421 through
//!   Skyfield, both columns, tolerance 0.005°); unit tests here (distance at
//!   perihelion, aberration size, track interpolation).

use crate::{Mat3, Vec3};
use nadir_geometry::consts::AU_M;

/// Spacing of the Sun evaluation nodes in [`SunTrack`], ns.
pub const SUN_NODE_NS: i64 = 300_000_000_000;
/// Speed of light, m/s.
pub const C_LIGHT_M_S: f64 = 299_792_458.0;
const ARCSEC: f64 = core::f64::consts::PI / (180.0 * 3600.0);
const DEG: f64 = core::f64::consts::PI / 180.0;

/// Sun as seen from the Earth's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunState {
    /// Unit vector Earth → Sun, geometric, ECI.
    pub dir_geometric_eci: Vec3,
    /// Unit vector Earth → Sun, apparent (with annual aberration), ECI.
    pub dir_apparent_eci: Vec3,
    /// Earth–Sun distance, m.
    pub dist_m: f64,
}

/// Evaluate Σ_k τ^k Σ A cos(B + Cτ) and its τ-derivative.
fn series(tables: &[&[[f64; 3]]], tau: f64) -> (f64, f64) {
    let mut val = 0.0;
    let mut der = 0.0;
    let mut tk = 1.0; // τ^k
    let mut tkm1 = 0.0; // k τ^(k−1)
    for (k, tab) in tables.iter().enumerate() {
        let mut s = 0.0;
        let mut ds = 0.0;
        for t in tab.iter() {
            let (sn, cs) = (t[1] + t[2] * tau).sin_cos();
            s += t[0] * cs;
            ds -= t[0] * t[2] * sn;
        }
        val += tk * s;
        der += tkm1 * s + tk * ds;
        tkm1 = (k + 1) as f64 * tk;
        tk *= tau;
    }
    (val * 1e-8, der * 1e-8)
}

/// Frame rotation about y.
fn r2(t: f64) -> Mat3 {
    let (s, c) = t.sin_cos();
    Mat3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
}

/// IAU 1976 precession matrix `P` (J2000 mean equator → mean equator of date),
/// T = Julian centuries TT since J2000.
pub fn precession_iau76(t: f64) -> Mat3 {
    let zeta = (2306.2181 + (0.30188 + 0.017998 * t) * t) * t * ARCSEC;
    let z = (2306.2181 + (1.09468 + 0.018203 * t) * t) * t * ARCSEC;
    let theta = (2004.3109 - (0.42665 + 0.041833 * t) * t) * t * ARCSEC;
    crate::frames::r3(-z) * r2(theta) * crate::frames::r3(-zeta)
}

/// IAU 1980 mean obliquity of the ecliptic, rad.
pub fn mean_obliquity_rad(t: f64) -> f64 {
    (84_381.448 + (-46.8150 + (-0.00059 + 0.001813 * t) * t) * t) * ARCSEC
}

/// The Sun at Julian date `jd_tt` (TT).
pub fn sun_at_jd_tt(jd_tt: f64) -> SunState {
    let t = (jd_tt - 2_451_545.0) / 36_525.0;
    let tau = t / 10.0;
    let (l, dl) = series(&VSOP_L, tau);
    let (b, db) = series(&VSOP_B, tau);
    let (r, dr) = series(&VSOP_R, tau);
    // FK5 correction on the geocentric λ, β (λ = L + π, β = −B).
    let lam = l + core::f64::consts::PI;
    let lam_p = lam - (1.397 * t + 0.000_31 * t * t) * DEG;
    let l = l - 0.090_33 * ARCSEC;
    let b = b - 0.039_16 * ARCSEC * (lam_p.cos() - lam_p.sin());
    // Heliocentric Earth, ecliptic of date (AU), and its τ-derivative.
    let (sl, cl) = l.sin_cos();
    let (sb, cb) = b.sin_cos();
    let e_ecl = Vec3::new(r * cb * cl, r * cb * sl, r * sb);
    let de_ecl = Vec3::new(
        dr * cb * cl - r * sb * db * cl - r * cb * sl * dl,
        dr * cb * sl - r * sb * db * sl + r * cb * cl * dl,
        dr * sb + r * cb * db,
    );
    // Ecliptic of date → equator of date → J2000.
    let eps = mean_obliquity_rad(t);
    let (se, ce) = eps.sin_cos();
    let ecl_to_eq = Mat3::new(1.0, 0.0, 0.0, 0.0, ce, -se, 0.0, se, ce);
    let m = precession_iau76(t).transpose() * ecl_to_eq;
    let earth_helio_au = m * e_ecl;
    // AU per millennium → m/s.
    let v_earth_m_s = m * de_ecl * (AU_M / (365_250.0 * 86_400.0));
    let sun_geo = -earth_helio_au;
    let dist_au = sun_geo.norm();
    let u = sun_geo / dist_au;
    let app = (u + v_earth_m_s / C_LIGHT_M_S).normalize();
    SunState {
        dir_geometric_eci: u,
        dir_apparent_eci: app,
        dist_m: dist_au * AU_M,
    }
}

/// Sparse Sun evaluation with linear interpolation, for monotonically
/// increasing simulation times. No allocation.
#[derive(Clone, Debug)]
pub struct SunTrack {
    jd_tt0: f64,
    t0_ns: i64,
    s0: SunState,
    s1: SunState,
    /// 1 − cos(angle between the two node directions).
    one_minus_cos: f64,
}

impl SunTrack {
    /// `jd_tt0` is the JD(TT) of simulation time 0.
    pub fn new(jd_tt0: f64) -> SunTrack {
        let s0 = sun_at_jd_tt(jd_tt0);
        let s1 = sun_at_jd_tt(jd_tt0 + SUN_NODE_NS as f64 / 86_400e9);
        let one_minus_cos = 1.0 - s0.dir_apparent_eci.dot(&s1.dir_apparent_eci);
        SunTrack {
            jd_tt0,
            t0_ns: 0,
            s0,
            s1,
            one_minus_cos,
        }
    }

    /// Apparent Sun direction (unit, ECI) and distance (m) at `t_ns`.
    #[inline]
    pub fn eval(&mut self, t_ns: i64) -> (Vec3, f64) {
        if t_ns > self.t0_ns + SUN_NODE_NS || t_ns < self.t0_ns {
            let t0 = t_ns.div_euclid(SUN_NODE_NS) * SUN_NODE_NS;
            let jd = |t: i64| self.jd_tt0 + t as f64 / 86_400e9;
            // Moving forward by one node (the usual case) reuses the end node.
            self.s0 = if t0 == self.t0_ns + SUN_NODE_NS {
                self.s1
            } else {
                sun_at_jd_tt(jd(t0))
            };
            self.t0_ns = t0;
            self.s1 = sun_at_jd_tt(jd(t0 + SUN_NODE_NS));
            self.one_minus_cos = 1.0 - self.s0.dir_apparent_eci.dot(&self.s1.dir_apparent_eci);
        }
        let f = (t_ns - self.t0_ns) as f64 * (1.0 / SUN_NODE_NS as f64);
        let d =
            self.s0.dir_apparent_eci + (self.s1.dir_apparent_eci - self.s0.dir_apparent_eci) * f;
        let dist = self.s0.dist_m + (self.s1.dist_m - self.s0.dist_m) * f;
        // |d|² = 1 − 2f(1−f)(1 − cos θ) for unit end points; renormalise to
        // first order (residual O(θ⁴) ≈ 1e-17) without a sqrt.
        (d * (1.0 + f * (1.0 - f) * self.one_minus_cos), dist)
    }
}

// Truncated VSOP87D Earth series (Meeus Appendix III / NREL SPA tables);
// units 1e-8 rad (L, B) and 1e-8 AU (R); [A, B, C] → A cos(B + C τ).
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_L0: [[f64; 3]; 64] = [
    [175347046.0, 0.0, 0.0],
    [3341656.0, 4.6692568, 6283.07585],
    [34894.0, 4.6261, 12566.1517],
    [3497.0, 2.7441, 5753.3849],
    [3418.0, 2.8289, 3.5231],
    [3136.0, 3.6277, 77713.7715],
    [2676.0, 4.4181, 7860.4194],
    [2343.0, 6.1352, 3930.2097],
    [1324.0, 0.7425, 11506.7698],
    [1273.0, 2.0371, 529.691],
    [1199.0, 1.1096, 1577.3435],
    [990.0, 5.233, 5884.927],
    [902.0, 2.045, 26.298],
    [857.0, 3.508, 398.149],
    [780.0, 1.179, 5223.694],
    [753.0, 2.533, 5507.553],
    [505.0, 4.583, 18849.228],
    [492.0, 4.205, 775.523],
    [357.0, 2.92, 0.067],
    [317.0, 5.849, 11790.629],
    [284.0, 1.899, 796.298],
    [271.0, 0.315, 10977.079],
    [243.0, 0.345, 5486.778],
    [206.0, 4.806, 2544.314],
    [205.0, 1.869, 5573.143],
    [202.0, 2.4458, 6069.777],
    [156.0, 0.833, 213.299],
    [132.0, 3.411, 2942.463],
    [126.0, 1.083, 20.775],
    [115.0, 0.645, 0.98],
    [103.0, 0.636, 4694.003],
    [102.0, 0.976, 15720.839],
    [102.0, 4.267, 7.114],
    [99.0, 6.21, 2146.17],
    [98.0, 0.68, 155.42],
    [86.0, 5.98, 161000.69],
    [85.0, 1.3, 6275.96],
    [85.0, 3.67, 71430.7],
    [80.0, 1.81, 17260.15],
    [79.0, 3.04, 12036.46],
    [71.0, 1.76, 5088.63],
    [74.0, 3.5, 3154.69],
    [74.0, 4.68, 801.82],
    [70.0, 0.83, 9437.76],
    [62.0, 3.98, 8827.39],
    [61.0, 1.82, 7084.9],
    [57.0, 2.78, 6286.6],
    [56.0, 4.39, 14143.5],
    [56.0, 3.47, 6279.55],
    [52.0, 0.19, 12139.55],
    [52.0, 1.33, 1748.02],
    [51.0, 0.28, 5856.48],
    [49.0, 0.49, 1194.45],
    [41.0, 5.37, 8429.24],
    [41.0, 2.4, 19651.05],
    [39.0, 6.17, 10447.39],
    [37.0, 6.04, 10213.29],
    [37.0, 2.57, 1059.38],
    [36.0, 1.71, 2352.87],
    [36.0, 1.78, 6812.77],
    [33.0, 0.59, 17789.85],
    [30.0, 0.44, 83996.85],
    [30.0, 2.74, 1349.87],
    [25.0, 3.16, 4690.48],
];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_L1: [[f64; 3]; 34] = [
    [628331966747.0, 0.0, 0.0],
    [206059.0, 2.678235, 6283.07585],
    [4303.0, 2.6351, 12566.1517],
    [425.0, 1.59, 3.523],
    [119.0, 5.796, 26.298],
    [109.0, 2.966, 1577.344],
    [93.0, 2.59, 18849.23],
    [72.0, 1.14, 529.69],
    [68.0, 1.87, 398.15],
    [67.0, 4.41, 5507.55],
    [59.0, 2.89, 5223.69],
    [56.0, 2.17, 155.42],
    [45.0, 0.4, 796.3],
    [36.0, 0.47, 775.52],
    [29.0, 2.65, 7.11],
    [21.0, 5.34, 0.98],
    [19.0, 1.85, 5486.78],
    [19.0, 4.97, 213.3],
    [17.0, 2.99, 6275.96],
    [16.0, 0.03, 2544.31],
    [16.0, 1.43, 2146.17],
    [15.0, 1.21, 10977.08],
    [12.0, 2.83, 1748.02],
    [12.0, 3.26, 5088.63],
    [12.0, 5.27, 1194.45],
    [12.0, 2.08, 4694.0],
    [11.0, 0.77, 553.57],
    [10.0, 1.3, 3286.6],
    [10.0, 4.24, 1349.87],
    [9.0, 2.7, 242.73],
    [9.0, 5.64, 951.72],
    [8.0, 5.3, 2352.87],
    [6.0, 2.65, 9437.76],
    [6.0, 4.67, 4690.48],
];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_L2: [[f64; 3]; 20] = [
    [52919.0, 0.0, 0.0],
    [8720.0, 1.0721, 6283.0758],
    [309.0, 0.867, 12566.152],
    [27.0, 0.05, 3.52],
    [16.0, 5.19, 26.3],
    [16.0, 3.68, 155.42],
    [10.0, 0.76, 18849.23],
    [9.0, 2.06, 77713.77],
    [7.0, 0.83, 775.52],
    [5.0, 4.66, 1577.34],
    [4.0, 1.03, 7.11],
    [4.0, 3.44, 5573.14],
    [3.0, 5.14, 796.3],
    [3.0, 6.05, 5507.55],
    [3.0, 1.19, 242.73],
    [3.0, 6.12, 529.69],
    [3.0, 0.31, 398.15],
    [3.0, 2.28, 553.57],
    [2.0, 4.38, 5223.69],
    [2.0, 3.75, 0.98],
];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_L3: [[f64; 3]; 7] = [
    [289.0, 5.844, 6283.076],
    [35.0, 0.0, 0.0],
    [17.0, 5.49, 12566.15],
    [3.0, 5.2, 155.42],
    [1.0, 4.72, 3.52],
    [1.0, 5.3, 18849.23],
    [1.0, 5.97, 242.73],
];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_L4: [[f64; 3]; 3] = [
    [114.0, 3.142, 0.0],
    [8.0, 4.13, 6283.08],
    [1.0, 3.84, 12566.15],
];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_L5: [[f64; 3]; 1] = [[1.0, 3.14, 0.0]];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_L: [&[[f64; 3]]; 6] = [&VSOP_L0, &VSOP_L1, &VSOP_L2, &VSOP_L3, &VSOP_L4, &VSOP_L5];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_B0: [[f64; 3]; 5] = [
    [280.0, 3.199, 84334.662],
    [102.0, 5.422, 5507.553],
    [80.0, 3.88, 5223.69],
    [44.0, 3.7, 2352.87],
    [32.0, 4.0, 1577.34],
];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_B1: [[f64; 3]; 2] = [[9.0, 3.9, 5507.55], [6.0, 1.73, 5223.69]];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_B: [&[[f64; 3]]; 2] = [&VSOP_B0, &VSOP_B1];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_R0: [[f64; 3]; 40] = [
    [100013989.0, 0.0, 0.0],
    [1670700.0, 3.0984635, 6283.07585],
    [13956.0, 3.05525, 12566.1517],
    [3084.0, 5.1985, 77713.7715],
    [1628.0, 1.1739, 5753.3849],
    [1576.0, 2.8469, 7860.4194],
    [925.0, 5.453, 11506.77],
    [542.0, 4.564, 3930.21],
    [472.0, 3.661, 5884.927],
    [346.0, 0.964, 5507.553],
    [329.0, 5.9, 5223.694],
    [307.0, 0.299, 5573.143],
    [243.0, 4.273, 11790.629],
    [212.0, 5.847, 1577.344],
    [186.0, 5.022, 10977.079],
    [175.0, 3.012, 18849.228],
    [110.0, 5.055, 5486.778],
    [98.0, 0.89, 6069.78],
    [86.0, 5.69, 15720.84],
    [86.0, 1.27, 161000.69],
    [85.0, 0.27, 17260.15],
    [63.0, 0.92, 529.69],
    [57.0, 2.01, 83996.85],
    [56.0, 5.24, 71430.7],
    [49.0, 3.25, 2544.31],
    [47.0, 2.58, 775.52],
    [45.0, 5.54, 9437.76],
    [43.0, 6.01, 6275.96],
    [39.0, 5.36, 4694.0],
    [38.0, 2.39, 8827.39],
    [37.0, 0.83, 19651.05],
    [37.0, 4.9, 12139.55],
    [36.0, 1.67, 12036.46],
    [35.0, 1.84, 2942.46],
    [33.0, 0.24, 7084.9],
    [32.0, 0.18, 5088.63],
    [32.0, 1.78, 398.15],
    [28.0, 1.21, 6286.6],
    [28.0, 1.9, 6279.55],
    [26.0, 4.59, 10447.39],
];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_R1: [[f64; 3]; 10] = [
    [103019.0, 1.10749, 6283.07585],
    [1721.0, 1.0644, 12566.1517],
    [702.0, 3.142, 0.0],
    [32.0, 1.02, 18849.23],
    [31.0, 2.84, 5507.55],
    [25.0, 1.32, 5223.69],
    [18.0, 1.42, 1577.34],
    [10.0, 5.91, 10977.08],
    [9.0, 1.42, 6275.96],
    [9.0, 0.27, 5486.78],
];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_R2: [[f64; 3]; 6] = [
    [4359.0, 5.7846, 6283.0758],
    [124.0, 5.579, 12566.152],
    [12.0, 3.14, 0.0],
    [9.0, 3.63, 77713.77],
    [6.0, 1.87, 5573.14],
    [3.0, 5.47, 18849.0],
];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_R3: [[f64; 3]; 2] = [[145.0, 4.273, 6283.076], [7.0, 3.92, 12566.15]];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_R4: [[f64; 3]; 1] = [[4.0, 2.56, 6283.08]];
#[allow(clippy::approx_constant)] // phases such as 3.142 are series data, not π
const VSOP_R: [&[[f64; 3]]; 5] = [&VSOP_R0, &VSOP_R1, &VSOP_R2, &VSOP_R3, &VSOP_R4];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_distance_and_aberration() {
        // 2002-01-02 ~ perihelion: distance ≈ 0.98329 AU.
        let s = sun_at_jd_tt(2_452_277.0);
        assert!(
            (s.dist_m / AU_M - 0.983_29).abs() < 2e-4,
            "{}",
            s.dist_m / AU_M
        );
        // Aberration ≈ 20.5″ / R.
        let ab = s
            .dir_geometric_eci
            .dot(&s.dir_apparent_eci)
            .clamp(-1.0, 1.0)
            .acos()
            / ARCSEC;
        assert!((ab - 20.4898 / (s.dist_m / AU_M)).abs() < 0.5, "{ab}");
        // Early January: declination ≈ −23°, RA ≈ 18.8 h.
        let d = s.dir_apparent_eci;
        let dec = d.z.asin() / DEG;
        let ra_h = d.y.atan2(d.x).rem_euclid(core::f64::consts::TAU) / DEG / 15.0;
        assert!(
            (dec + 22.9).abs() < 0.3 && (ra_h - 18.85).abs() < 0.2,
            "dec {dec} ra {ra_h}"
        );
    }

    #[test]
    fn track_interpolates_the_series() {
        let jd0 = 2_452_275.659_722;
        let mut tr = SunTrack::new(jd0);
        let mut max_err: f64 = 0.0;
        for k in 0..500i64 {
            let t = k * 7_777_000_000;
            let (d, dist) = tr.eval(t);
            let s = sun_at_jd_tt(jd0 + t as f64 / 86_400e9);
            max_err = max_err.max((d - s.dir_apparent_eci).norm());
            assert!((dist - s.dist_m).abs() < 10.0);
        }
        assert!(max_err < 1e-8, "{max_err}");
    }
}
