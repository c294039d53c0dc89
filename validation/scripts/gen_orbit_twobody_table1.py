"""Dataset 3: Table 1 initial state, two-body (scipy DOP853), every 60 s over 15 orbits; analytic Kepler cross-check."""
import json
import math
import os
import numpy as np
from scipy.integrate import solve_ivp
import nadir_common as C

y0 = C.initial_state()
t_out = C.output_times(60.0, C.T_END_S)
s = solve_ivp(C.rhs_twobody, (0.0, C.T_END_S), y0, method="DOP853", rtol=1e-13, atol=1e-7, t_eval=t_out)
s12 = solve_ivp(C.rhs_twobody, (0.0, C.T_END_S), y0, method="DOP853", rtol=1e-12, atol=1e-7, t_eval=t_out)
assert s.success
C.write_csv("orbit_twobody_table1.csv", ["t_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"],
            [[t] + list(s.y[:, k]) for k, t in enumerate(s.t)])

a, e, i, raan, argp, M0 = C.table1_elements_rad()
n = math.sqrt(C.MU_M3_S2 / a ** 3)
Yk = []
for t in t_out:
    M = math.fmod(M0 + n * t, 2 * math.pi)
    r, v = C.elements_to_state_direct(a, e, i, raan, argp, M)
    Yk.append(np.concatenate([r, v]))
Yk = np.array(Yk).T
dr = np.linalg.norm(s.y[:3] - Yk[:3], axis=0)
dv = np.linalg.norm(s.y[3:] - Yk[3:], axis=0)
checks = {
    "rows": len(s.t),
    "kepler_period_s": 2 * math.pi / n,
    "max_pos_diff_m_dop853_vs_analytic_kepler": float(dr.max()),
    "max_vel_diff_m_s_dop853_vs_analytic_kepler": float(dv.max()),
    "pos_diff_m_at_end": float(dr[-1]),
    "max_pos_diff_m_rtol13_vs_rtol12": float(np.max(np.linalg.norm(s.y[:3] - s12.y[:3], axis=0))),
    "max_vel_diff_m_s_rtol13_vs_rtol12": float(np.max(np.linalg.norm(s.y[3:] - s12.y[3:], axis=0))),
}
json.dump(checks, open(os.path.join(C.DATA, "..", "checks", "orbit_twobody_table1.json"), "w"), indent=1)
print(json.dumps(checks, indent=1))
