"""Dataset 6: eclipse entry/exit times on the J2 trajectory (dataset 2 setup) over 0..172800 s.

Trajectory: DOP853 rtol 1e-13 atol 1e-7 with dense_output, 0..172800 s, same initial state and force model as
orbit_j2_table1.csv. Sun: skyfield DE421 astrometric (light-time-corrected, no aberration/deflection) geocentric
Sun position, GCRS axes, evaluated inside every root function (UTC -> TT by skyfield's leap-second table).
Earth: sphere R_E = 6378.137 km. Sun: sphere 6.957e8 m.

cylindrical: shadow <=> xi = -r.s_hat > 0 and eta = |r - (r.s_hat) s_hat| < R_E (s_hat = geocentric Sun unit vector).
conical (apparent-disc-overlap, Montenbruck & Gill 2000 sec. 3.4.2): seen from the spacecraft,
  a = asin(R_sun/|r_sun - r|) (Sun apparent radius), b = asin(R_E/|r|) (Earth apparent radius),
  c = angle between -r and r_sun - r.
  penumbra_entry/exit: c = a + b crossed downward/upward; umbra_entry/exit: c = b - a crossed downward/upward.
Cross-check: exact tangent-cone geometry (umbra/penumbra cones tangent to both spheres, axis = Earth-Sun line)
computed with the same Sun position, an independent formula for the same boundary.
"""
import json
import math
import os
import warnings
import numpy as np
warnings.simplefilter("ignore", RuntimeWarning)
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from skyfield.api import Loader
from skyfield_data import get_skyfield_data_path
import nadir_common as C

T_END = 172800.0
load = Loader(get_skyfield_data_path())
ts = load.timescale(builtin=True)
eph = load("de421.bsp")
earth, sun = eph["earth"], eph["sun"]
AU_M = 149597870700.0
ep = C.EPOCH_UTC


SUN_APPARENT = False  # only switched on for the sensitivity check at the end


def sun_m(t):
    tt = ts.utc(ep.year, ep.month, ep.day, ep.hour, ep.minute, ep.second + np.asarray(t, dtype=float))
    p = earth.at(tt).observe(sun)
    if SUN_APPARENT:
        p = p.apparent()
    return p.position.au * AU_M  # shape (3,) or (3, N)


y0 = C.initial_state()
sol = solve_ivp(C.rhs_j2, (0.0, T_END), y0, method="DOP853", rtol=1e-13, atol=1e-7, dense_output=True).sol


_ref = np.loadtxt(os.path.join(C.DATA, "orbit_j2_table1.csv"), delimiter=",", skiprows=1)
max_dense_vs_dataset2_m = float(np.max(np.linalg.norm(sol(_ref[:, 0])[:3] - _ref[:, 1:4].T, axis=0)))


def r_m(t):
    return sol(t)[:3]


def f_cyl(t):
    r, s = r_m(t), sun_m(t)
    sh = s / np.linalg.norm(s, axis=0)
    proj = np.sum(r * sh, axis=0)
    rn = np.linalg.norm(r, axis=0)
    eta = np.sqrt(np.maximum(rn ** 2 - proj ** 2, 0.0))
    return np.where(proj < 0, eta - C.R_E_M, rn - C.R_E_M)


def disc(t):
    r, s = r_m(t), sun_m(t)
    d = s - r
    dn = np.linalg.norm(d, axis=0)
    rn = np.linalg.norm(r, axis=0)
    a = np.arcsin(C.R_SUN_M / dn)
    b = np.arcsin(C.R_E_M / rn)
    c = np.arccos(np.clip(np.sum(-r * d, axis=0) / (rn * dn), -1, 1))
    return a, b, c


def f_pen(t):
    a, b, c = disc(t)
    return c - (a + b)


def f_umb(t):
    a, b, c = disc(t)
    return c - (b - a)


def cone(t, kind):
    r, s = r_m(t), sun_m(t)
    D = np.linalg.norm(s, axis=0)
    sh = s / D
    xi = -np.sum(r * sh, axis=0)
    eta = np.linalg.norm(r + xi * sh, axis=0)
    if kind == "umbra":
        alpha = np.arcsin((C.R_SUN_M - C.R_E_M) / D)
        xv = C.R_E_M / np.sin(alpha)  # umbra vertex distance behind the Earth centre
        return np.where(xi > 0, eta - (xv - xi) * np.tan(alpha), 1e7)  # sunlit hemisphere side: never shadow
    alpha = np.arcsin((C.R_SUN_M + C.R_E_M) / D)
    xv = C.R_E_M / np.sin(alpha)
    return np.where(xi > 0, eta - (xv + xi) * np.tan(alpha), 1e7)


def roots(f, grid):
    v = f(grid)
    out = []
    for k in range(len(grid) - 1):
        if (v[k] > 0) != (v[k + 1] > 0):
            tr = brentq(lambda t: float(f(t)), grid[k], grid[k + 1], xtol=1e-5, rtol=1e-15, maxiter=200)
            out.append((tr, "down" if v[k] > 0 else "up"))
    return out, v


grid = np.linspace(0.0, T_END, 34561)  # 5 s
events = []
cyl, vcyl = roots(f_cyl, grid)
for tr, d in cyl:
    events.append(("cylindrical", "entry" if d == "down" else "exit", tr))
pen, vpen = roots(f_pen, grid)
umb, vumb = roots(f_umb, grid)
for tr, d in pen:
    events.append(("conical", "penumbra_entry" if d == "down" else "penumbra_exit", tr))
for tr, d in umb:
    events.append(("conical", "umbra_entry" if d == "down" else "umbra_exit", tr))
events.sort(key=lambda e: (e[0], e[2]))
C.write_csv("eclipse_events.csv", ["model", "event", "t_s"], [[m, ev, t] for m, ev, t in events])

# cross-check with the cone-geometry formula
cu, _ = roots(lambda t: cone(t, "umbra"), grid)
cp, _ = roots(lambda t: cone(t, "penumbra"), grid)
d_umb = max(abs(a[0] - b[0]) for a, b in zip(umb, cu)) if len(cu) == len(umb) else None
d_pen = max(abs(a[0] - b[0]) for a, b in zip(pen, cp)) if len(cp) == len(pen) else None

SUN_APPARENT = True
ua, _ = roots(f_umb, grid)
SUN_APPARENT = False
d_app = max(abs(a[0] - b[0]) for a, b in zip(umb, ua))


def durations(ent, ex):
    return [x - e for e, x in zip(ent, ex)]


cyl_en = [t for t, d in cyl if d == "down"]; cyl_ex = [t for t, d in cyl if d == "up"]
um_en = [t for t, d in umb if d == "down"]; um_ex = [t for t, d in umb if d == "up"]
pe_en = [t for t, d in pen if d == "down"]; pe_ex = [t for t, d in pen if d == "up"]
checks = {
    "in_shadow_at_t0_cyl": bool(vcyl[0] < 0), "in_penumbra_at_t0": bool(vpen[0] < 0),
    "n_cyl_entry": len(cyl_en), "n_cyl_exit": len(cyl_ex),
    "n_umbra_entry": len(um_en), "n_umbra_exit": len(um_ex),
    "n_penumbra_entry": len(pe_en), "n_penumbra_exit": len(pe_ex),
    "cyl_duration_s_min_max": [min(durations(cyl_en, cyl_ex)), max(durations(cyl_en, cyl_ex))],
    "umbra_duration_s_min_max": [min(durations(um_en, um_ex)), max(durations(um_en, um_ex))],
    "penumbra_total_s_min_max": [min(durations(pe_en, pe_ex)), max(durations(pe_en, pe_ex))],
    "penumbra_transit_entry_s": [b - a for a, b in zip(pe_en, um_en)][:3],
    "max_abs_diff_s_disc_vs_cone_umbra": d_umb, "max_abs_diff_s_disc_vs_cone_penumbra": d_pen,
    "max_abs_shift_s_umbra_events_if_apparent_sun_used": d_app,
    "max_pos_diff_m_dense_output_vs_orbit_j2_table1": max_dense_vs_dataset2_m,
    "first_cyl_entry_s": cyl_en[0] if cyl_en else None,
}
json.dump(checks, open(os.path.join(C.DATA, "..", "checks", "eclipse_events.json"), "w"), indent=1)
print(json.dumps(checks, indent=1))
