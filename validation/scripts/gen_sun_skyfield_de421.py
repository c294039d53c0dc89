"""Dataset 5: Sun direction from the Earth's centre, DE421 via skyfield, GCRS/ICRF axes, every 30 min for 2 days.

Time: UTC instants epoch + t_s; skyfield converts UTC -> TT with its built-in leap-second table
(TT - UTC = 32.184 + 32 s = 64.184 s in 2002). No files are downloaded (skyfield-data ships de421.bsp).
"""
import datetime as dt
import json
import math
import os
import warnings
import numpy as np
warnings.simplefilter("ignore", RuntimeWarning)  # skyfield-data 'finals2000A.all has expired' (not used: no UT1 needed)
from skyfield.api import Loader, utc
from skyfield_data import get_skyfield_data_path
import erfa
import nadir_common as C

load = Loader(get_skyfield_data_path())
ts = load.timescale(builtin=True)
eph = load("de421.bsp")
earth, sun = eph["earth"], eph["sun"]
AU_M = 149597870700.0

t_s = np.arange(0, 2 * 86400 + 1, 1800.0)
ep = C.EPOCH_UTC.replace(tzinfo=utc)
rows = []
max_app_astr_arcsec = 0.0
max_epv_arcsec = 0.0
max_low_deg = 0.0
max_low_j2000_deg = 0.0
for tk in t_s:
    utc_dt = ep + dt.timedelta(seconds=float(tk))
    t = ts.from_datetime(utc_dt)
    astr = earth.at(t).observe(sun)
    app = astr.apparent()
    pa = astr.position.au
    dist_m = float(np.linalg.norm(pa)) * AU_M
    ua = pa / np.linalg.norm(pa)
    pp = app.position.au
    up = pp / np.linalg.norm(pp)
    rows.append([tk, utc_dt.strftime("%Y-%m-%dT%H:%M:%S.000"), t.tt, *ua, *up, dist_m])
    max_app_astr_arcsec = max(max_app_astr_arcsec, math.degrees(math.acos(min(1, ua @ up))) * 3600)
    # cross-check 1: ERFA epv00 (VSOP87-based Earth ephemeris), geometric Sun direction in BCRS axes
    pvh, pvb = erfa.epv00(2400000.5, t.tt - 2400000.5)
    ue = -pvh[0] / np.linalg.norm(pvh[0])
    max_epv_arcsec = max(max_epv_arcsec, math.degrees(math.acos(min(1, ue @ ua))) * 3600)
    # cross-check 2: Astronomical Almanac low-precision Sun (mean equinox/ecliptic of date), raw and rotated to J2000
    n = t.tt - 2451545.0
    L = math.radians((280.460 + 0.9856474 * n) % 360)
    g = math.radians((357.528 + 0.9856003 * n) % 360)
    lam = L + math.radians(1.915) * math.sin(g) + math.radians(0.020) * math.sin(2 * g)
    eps = math.radians(23.439 - 4.0e-7 * n)
    ul = np.array([math.cos(lam), math.cos(eps) * math.sin(lam), math.sin(eps) * math.sin(lam)])
    max_low_deg = max(max_low_deg, math.degrees(math.acos(min(1, ul @ ua))))
    # rotate mean-of-date to GCRS with the IAU 2006 precession-bias matrix (erfa.pmat06)
    P = erfa.pmat06(2400000.5, t.tt - 2400000.5)
    ulj = P.T @ ul
    max_low_j2000_deg = max(max_low_j2000_deg, math.degrees(math.acos(min(1, ulj @ ua))))

C.write_csv("sun_skyfield_de421.csv",
            ["t_s", "utc_iso", "jd_tt", "x_astr", "y_astr", "z_astr", "x_app", "y_app", "z_app", "dist_m"], rows)
checks = {"rows": len(rows), "tt_minus_utc_s": (rows[0][2] - (2452275.5 + 13800 / 86400)) * 86400,
          "max_angle_arcsec_apparent_vs_astrometric": max_app_astr_arcsec,
          "max_angle_arcsec_astrometric_vs_erfa_epv00_geometric": max_epv_arcsec,
          "max_angle_deg_astrometric_vs_AA_lowprec_mean_of_date_unrotated": max_low_deg,
          "max_angle_deg_astrometric_vs_AA_lowprec_rotated_to_GCRS_pmat06": max_low_j2000_deg,
          "dist_m_first": rows[0][-1]}
json.dump(checks, open(os.path.join(C.DATA, "..", "checks", "sun_skyfield_de421.json"), "w"), indent=1)
print(json.dumps(checks, indent=1))
