"""Dataset 1: Cartesian ECI initial state from the Table 1 osculating elements (two independent routes)."""
import math
import json
from scipy.optimize import brentq
import numpy as np
import nadir_common as C

a, e, i, raan, argp, M = C.table1_elements_rad()
E_newton = C.kepler_newton(M, e)
E_brent = brentq(lambda E: E - e * math.sin(E) - M, M - 0.1, M + 0.1, xtol=1e-16, rtol=8.9e-16, maxiter=200)
rA, vA = C.elements_to_state_perifocal(a, e, i, raan, argp, M)
rB, vB = C.elements_to_state_direct(a, e, i, raan, argp, M, E=E_brent)
C.write_csv("orbit_initial_state.csv", ["x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"],
            [list(rA) + list(vA)])
# diagnostics
h = np.cross(rA, vA)
u = math.atan2(rA[2] / math.sin(i), rA[0] * math.cos(raan) + rA[1] * math.sin(raan))
nu = 2 * math.atan2(math.sqrt(1 + e) * math.sin(E_newton / 2), math.sqrt(1 - e) * math.cos(E_newton / 2))
diag = {
    "E_newton_rad": E_newton, "E_brentq_rad": E_brent, "E_diff_rad": E_newton - E_brent,
    "kepler_residual": E_newton - e * math.sin(E_newton) - M,
    "true_anomaly_deg": math.degrees(nu),
    "arg_latitude_deg": math.degrees(u) % 360,
    "max_abs_dr_m_routeA_vs_B": float(np.max(np.abs(rA - rB))),
    "max_abs_dv_m_s_routeA_vs_B": float(np.max(np.abs(vA - vB))),
    "r_norm_m": float(np.linalg.norm(rA)), "v_norm_m_s": float(np.linalg.norm(vA)),
    "inclination_back_deg": math.degrees(math.acos(h[2] / np.linalg.norm(h))),
    "a_back_m": 1.0 / (2 / np.linalg.norm(rA) - vA @ vA / C.MU_M3_S2),
}
print(json.dumps(diag, indent=1))
print("state", list(rA) + list(vA))
