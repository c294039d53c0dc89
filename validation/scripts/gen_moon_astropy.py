"""Moon oracle: geocentric Moon position from astropy's built-in ephemeris (ERFA moon98, Meeus ch. 47), GCRS axes.

Frame: `get_body("moon", t, ephemeris="builtin")` gives a GCRS coordinate at the geocentre (obstime t);
its Cartesian components are taken as they are (GCRS = nadir's ECI up to the 20 mas frame bias, which is
neglected on both sides, docs/model.md#frames). astropy's GCRS position is the apparent one (light time, 1.3 s,
and annual aberration, 20.5 arcsec); erfa.moon98 called directly (geometric, GCRS, au) is the cross-check: the two
differ by at most ~41 km (21 arcsec = 0.006 deg), far below the tolerance of the test. No file is downloaded (IERS auto-download off:
UTC -> TT needs only the leap-second table that astropy ships).
Instants: the paper's epoch + k * 0.73 day for k = 0..600 (2002-01-01 ... 2003-03-14) and the 1st of
January and July of every year 2000 ... 2027.
"""
import json
import os
import warnings

import numpy as np
import astropy
import astropy.units as u
from astropy.coordinates import get_body, solar_system_ephemeris
from astropy.time import Time, TimeDelta
from astropy.utils import iers
import erfa

import nadir_common as C

iers.conf.auto_download = False
warnings.simplefilter("ignore")

t0 = Time(C.EPOCH_UTC.strftime("%Y-%m-%dT%H:%M:%S"), scale="utc")
times = [t0 + TimeDelta(k * 0.73 * 86400.0, format="sec") for k in range(601)]
for y in range(2000, 2028):
    for m in (1, 7):
        times.append(Time(f"{y}-{m:02d}-01T00:00:00", scale="utc"))

rows = []
max_route_km = 0.0
with solar_system_ephemeris.set("builtin"):
    for t in times:
        m = get_body("moon", t, ephemeris="builtin")
        xyz = m.cartesian.xyz.to(u.m).value
        tt = t.tt
        jd_tt = tt.jd1 + tt.jd2
        # cross-check: erfa.moon98 directly (GCRS, au; geometric, no light time)
        p2 = erfa.moon98(tt.jd1, tt.jd2)[0] * 149597870700.0
        max_route_km = max(max_route_km, float(np.linalg.norm(p2 - xyz)) / 1e3)
        rows.append([t.utc.isot, repr(float(jd_tt)), *[repr(float(v)) for v in xyz]])

path = os.path.join(C.DATA, "moon_astropy_builtin.csv")
with open(path, "w") as f:
    f.write("utc_iso,jd_tt,x_m,y_m,z_m\n")
    for r in rows:
        f.write(",".join(r) + "\n")
checks = {
    "rows": len(rows),
    "astropy": astropy.__version__,
    "pyerfa": erfa.__version__,
    "numpy": np.__version__,
    "max_km_astropy_get_body_vs_erfa_moon98_direct": max_route_km,
    "first_row": rows[0],
}
with open(os.path.join(C.DATA, "..", "checks", "moon_astropy_builtin.json"), "w") as f:
    json.dump(checks, f, indent=1)
print(json.dumps(checks, indent=1))
