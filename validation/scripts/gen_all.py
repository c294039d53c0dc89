"""Regenerate every nadir validation dataset, in priority order: .venv/bin/python validation/scripts/gen_all.py"""
import json
import os
import subprocess
import sys
import nadir_common as C

SCRIPTS = ["gen_orbit_initial_state.py", "gen_orbit_j2_table1.py", "gen_orbit_twobody_table1.py", "gen_gmst_erfa.py",
           "gen_sun_skyfield_de421.py", "gen_eclipse_events.py", "gen_kf_filterpy_linear.py", "gen_kf_phi_expm.py",
           "gen_exp_atmosphere_pyatmos.py", "gen_stats_scipy.py", "gen_moon_astropy.py"]
for s in SCRIPTS:
    print("==", s, flush=True)
    subprocess.run([sys.executable, os.path.join(C.HERE, s)], check=True, cwd=C.HERE)
json.dump(C.versions(), open(os.path.join(C.DATA, "..", "checks", "versions.json"), "w"), indent=1)
