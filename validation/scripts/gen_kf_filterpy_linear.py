"""Dataset 7: linear Kalman filter test problem (2-D constant velocity) and filterpy's answer.

State [x, vx, y, vy], dt = 0.5 s, F block-diagonal [[1, dt], [0, 1]], Q = Q_discrete_white_noise(dim=2, dt, var=q,
block_size=2) (discrete white-noise acceleration, per axis q*[[dt^4/4, dt^3/2], [dt^3/2, dt^2]]), q = 0.01.
H measures x and y. R = diag(0.25, 0.16). x0 = [0, 1, 0, -0.5] (filter), P0 = diag(10, 1, 10, 1).
Truth: x_true0 = [1.0, 0.8, -2.0, -0.4], propagated x_{k+1} = F x_k + w_k with w ~ N(0, Q) (via Cholesky of Q + 1e-18 I
per axis); z_k = H x_true_k + v_k, v ~ N(0, R); rng = numpy.random.default_rng(42), draw order per step:
w (4 std normals), then v (2 std normals). Step k (k = 1..200): truth propagate, measure, then predict(), update(z_k).
filterpy.kalman.KalmanFilter.update uses the Joseph form P = (I-KH) P (I-KH)^T + K R K^T.
"""
import json
import os
import numpy as np
from filterpy.kalman import KalmanFilter
from filterpy.common import Q_discrete_white_noise
import nadir_common as C

dt = 0.5
q = 0.01
F = np.array([[1, dt, 0, 0], [0, 1, 0, 0], [0, 0, 1, dt], [0, 0, 0, 1]], dtype=float)
Q = Q_discrete_white_noise(dim=2, dt=dt, var=q, block_size=2)
H = np.array([[1, 0, 0, 0], [0, 0, 1, 0]], dtype=float)
R = np.diag([0.25, 0.16])
x0 = np.array([0.0, 1.0, 0.0, -0.5])
P0 = np.diag([10.0, 1.0, 10.0, 1.0])
xt = np.array([1.0, 0.8, -2.0, -0.4])

rng = np.random.default_rng(42)
Lq = np.linalg.cholesky(Q + 1e-18 * np.eye(4))
Lr = np.linalg.cholesky(R)

kf = KalmanFilter(dim_x=4, dim_z=2)
kf.F, kf.Q, kf.H, kf.R = F.copy(), Q.copy(), H.copy(), R.copy()
kf.x = x0.reshape(4, 1).copy()
kf.P = P0.copy()

steps, zs, truths = [], [], []
max_joseph_vs_simple = 0.0
for k in range(200):
    xt = F @ xt + Lq @ rng.standard_normal(4)
    z = H @ xt + Lr @ rng.standard_normal(2)
    zs.append(z.tolist()); truths.append(xt.tolist())
    kf.predict()
    x_prior, P_prior = kf.x.copy(), kf.P.copy()
    kf.update(z.reshape(2, 1))
    y = kf.y.ravel(); S = kf.S.copy()
    nis = float(y @ np.linalg.solve(S, y))
    # independent check: textbook update
    S2 = H @ P_prior @ H.T + R
    K2 = P_prior @ H.T @ np.linalg.inv(S2)
    P2 = (np.eye(4) - K2 @ H) @ P_prior
    max_joseph_vs_simple = max(max_joseph_vs_simple, float(np.max(np.abs(P2 - kf.P))))
    steps.append({"k": k + 1, "x_prior": x_prior.ravel().tolist(), "P_prior": P_prior.tolist(),
                  "x_post": kf.x.ravel().tolist(), "P_post": kf.P.tolist(), "y": y.tolist(),
                  "S": S.tolist(), "K": kf.K.tolist(), "nis": nis})

nis_all = np.array([s["nis"] for s in steps])
err = np.array([np.array(s["x_post"]) - np.array(t) for s, t in zip(steps, truths)])
nees = np.array([e @ np.linalg.solve(np.array(s["P_post"]), e) for e, s in zip(err, steps)])
doc = {
    "description": __doc__.strip(),
    "dt": dt, "q_var": q, "F": F.tolist(), "Q": Q.tolist(), "H": H.tolist(), "R": R.tolist(),
    "x0": x0.tolist(), "P0": P0.tolist(), "x_true0": [1.0, 0.8, -2.0, -0.4],
    "rng": "numpy.random.default_rng(42); per step: 4 std normals for w (x L_Q), then 2 for v (x L_R)",
    "measurements": zs, "truth": truths, "steps": steps,
    "summary": {"mean_nis": float(nis_all.mean()), "mean_nees": float(nees.mean()),
                "max_abs_P_post_joseph_vs_simple_form": max_joseph_vs_simple},
    "versions": C.versions(),
}
with open(os.path.join(C.DATA, "kf_filterpy_linear.json"), "w") as f:
    json.dump(doc, f)
json.dump(doc["summary"], open(os.path.join(C.DATA, "..", "checks", "kf_filterpy_linear.json"), "w"), indent=1)
print(json.dumps(doc["summary"], indent=1))
