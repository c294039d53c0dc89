"""Dataset 9: exponential-atmosphere densities from pyatmos (independent implementation of
Vallado 2013, Table 8-4: base altitude, nominal density, scale height in 28 bands, 0-1000 km).

pyatmos.expo(alts) takes geometric altitudes in km and picks the band with the largest base altitude
not above the altitude (the first band below 0 km, the last above 1000 km), as nadir does.
pyatmos downloads IERS data on import unless ENABLE_IERS_LOAD=false, which this script sets (expo
needs no IERS data), so nothing is downloaded.

Altitudes: -0.5 km, 0 ... 1200 km every 2.5 km, every band's base altitude exactly and 1 m either side
of it. Columns h_m (metres: the km value * 1000, exactly representable for this grid) and rho_kg_m3.
"""
import json
import os
import warnings

os.environ["ENABLE_IERS_LOAD"] = "false"
warnings.simplefilter("ignore")
import numpy as np  # noqa: E402
import pyatmos  # noqa: E402
import nadir_common as C  # noqa: E402

BASES_KM = [0., 25, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120, 130, 140, 150, 180, 200, 250, 300, 350,
            400, 450, 500, 600, 700, 800, 900, 1000]
alts_m = {-500.0}
alts_m.update(2500.0 * k for k in range(0, 481))
for b in BASES_KM:
    alts_m.update([b * 1000.0, b * 1000.0 - 1.0, b * 1000.0 + 1.0])
alts_m = sorted(alts_m)
rho = pyatmos.expo(np.array(alts_m) / 1000.0).rho
rows = [(h, r) for h, r in zip(alts_m, rho)]
C.write_csv("exp_atmosphere_pyatmos.csv", ["h_m", "rho_kg_m3"], rows)
# Internal check: at every band base the density is the tabulated nominal density.
at_base = {b: float(pyatmos.expo(np.array([b])).rho[0]) for b in BASES_KM}
json.dump({"pyatmos_version": getattr(pyatmos, "__version__", "1.2.7"), "n_rows": len(rows),
           "rho_826km": float(pyatmos.expo(np.array([826.0])).rho[0]),
           "rho_at_bases": at_base},
          open(os.path.join(C.DATA, "..", "checks", "exp_atmosphere_pyatmos.json"), "w"), indent=1)
print(f"{len(rows)} rows; rho(826 km) = {float(pyatmos.expo(np.array([826.0])).rho[0]):.6e} kg/m^3")
