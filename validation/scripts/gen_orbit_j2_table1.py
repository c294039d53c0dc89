"""Dataset 2: Table 1 initial state propagated with point mass + J2 (scipy DOP853), every 60 s over 15 orbits."""
import json
import math
import os
import time
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
import nadir_common as C

y0 = C.initial_state()
t_out = C.output_times(60.0, C.T_END_S)


def run(rtol, atol=1e-7, dense=False):
    return solve_ivp(C.rhs_j2, (0.0, C.T_END_S), y0, method="DOP853", rtol=rtol, atol=atol,
                     t_eval=t_out, dense_output=dense)


t0 = time.time()
s13 = run(1e-13, dense=True)
s12 = run(1e-12)
s14 = run(3e-14, atol=1e-9)
assert s13.success and s12.success
C.write_csv("orbit_j2_table1.csv", ["t_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"],
            [[t] + list(s13.y[:, k]) for k, t in enumerate(s13.t)])

# Check: integrate segment by segment (restart at each output time) so no dense-output interpolation is involved.
y = y0.copy()
Yp = [y0.copy()]
for k in range(len(t_out) - 1):
    s = solve_ivp(C.rhs_j2, (t_out[k], t_out[k + 1]), y, method="DOP853", rtol=1e-13, atol=1e-7)
    y = s.y[:, -1]
    Yp.append(y.copy())
Yp = np.array(Yp).T

def maxdiff(A, B):
    return float(np.max(np.linalg.norm(A[:3] - B[:3], axis=0))), float(np.max(np.linalg.norm(A[3:] - B[3:], axis=0)))

E = np.array([C.energy_j2(s13.y[:, k]) for k in range(s13.y.shape[1])])
hz = s13.y[0] * s13.y[4] - s13.y[1] * s13.y[3]
# ascending node crossings (z = 0, vz > 0) from the dense output
sol = s13.sol
nodes = []
tt = np.linspace(0, C.T_END_S, 20001)
zz = sol(tt)[2]
for k in range(len(tt) - 1):
    if zz[k] < 0 <= zz[k + 1]:
        nodes.append(brentq(lambda t: sol(t)[2], tt[k], tt[k + 1], xtol=1e-9))
nodes = np.array(nodes)
checks = {
    "rows": len(s13.t), "nfev_rtol1e-13": int(s13.nfev), "nfev_rtol1e-12": int(s12.nfev),
    "max_pos_diff_m_rtol13_vs_rtol12": maxdiff(s13.y, s12.y)[0],
    "max_vel_diff_m_s_rtol13_vs_rtol12": maxdiff(s13.y, s12.y)[1],
    "max_pos_diff_m_rtol13_vs_rtol3e-14_atol1e-9": maxdiff(s13.y, s14.y)[0],
    "max_vel_diff_m_s_rtol13_vs_rtol3e-14_atol1e-9": maxdiff(s13.y, s14.y)[1],
    "max_pos_diff_m_teval_vs_piecewise_restart": maxdiff(s13.y, Yp)[0],
    "max_vel_diff_m_s_teval_vs_piecewise_restart": maxdiff(s13.y, Yp)[1],
    "energy_rel_drift_max": float(np.max(np.abs(E - E[0]) / abs(E[0]))),
    "hz_rel_drift_max": float(np.max(np.abs(hz - hz[0]) / abs(hz[0]))),
    "ascending_node_times_s": nodes.tolist(),
    "mean_nodal_period_s": float(np.mean(np.diff(nodes))),
    "final_state": s13.y[:, -1].tolist(),
    "runtime_s": time.time() - t0,
}
os.makedirs(os.path.join(C.DATA, "..", "checks"), exist_ok=True)
json.dump(checks, open(os.path.join(C.DATA, "..", "checks", "orbit_j2_table1.json"), "w"), indent=1)
print(json.dumps({k: v for k, v in checks.items() if k != "ascending_node_times_s"}, indent=1))
