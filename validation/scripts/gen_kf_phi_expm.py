"""Dataset 8: discrete transition matrix Phi = expm(A dt) and Van Loan discrete process noise of the flight filter's
12-state error model. State order [phi, theta, psi, bx, by, bz, w, wd, pe, ped, te, ted].

Continuous model (omega0 = 2 pi / 6080.929 rad/s, c in {0, 1}):
  phi' = w0 psi - bx; theta' = -by + c w; psi' = -w0 phi - bz; b' = 0;
  w' = wd; wd' = -w0^2 w; pe' = ped; ped' = -(2 w0)^2 pe; te' = ted; ted' = -(2 w0)^2 te.
Qc = diag(qa, qa, qa, qb, qb, qb, 0, qw, 0, qe, 0, qe), qa = 1e-14, qb = 1e-22, qw = 1e-24, qe = 1e-18.
Van Loan (1978): M = [[-A, Qc], [0, A^T]] dt, G = expm(M), Phi = G22^T, Qd = Phi G12 (= int_0^dt Phi(s) Qc Phi(s)^T ds).
Phi itself is saved from scipy.linalg.expm(A dt) directly; Phi_vanloan_maxdiff records its agreement with G22^T.
Phi_mp / Qd_mp: the same Van Loan computation in 60-digit arithmetic (mpmath.expm, inputs = the exact binary doubles
of A, Qc, dt), rounded to double. Use Phi_mp / Qd_mp for per-entry relative comparisons: scipy's small Qd entries
carry absolute errors of order eps * max|Qd| (see checks: Qd_scipy_vs_mp_max_entrywise_rel).
"""
import json
import math
import os
import numpy as np
from scipy.linalg import expm
from scipy.integrate import quad_vec
import mpmath as mp
import nadir_common as C

mp.mp.dps = 60

w0 = 2 * math.pi / C.NODAL_PERIOD_S
qa, qb, qw, qe = (1e-7) ** 2, (1e-11) ** 2, (1e-12) ** 2, (1e-9) ** 2
Qc = np.diag([qa, qa, qa, qb, qb, qb, 0, qw, 0, qe, 0, qe])


def A_of(c):
    A = np.zeros((12, 12))
    A[0, 2] = w0; A[0, 3] = -1
    A[1, 4] = -1; A[1, 6] = c
    A[2, 0] = -w0; A[2, 5] = -1
    A[6, 7] = 1; A[7, 6] = -w0 ** 2
    A[8, 9] = 1; A[9, 8] = -(2 * w0) ** 2
    A[10, 11] = 1; A[11, 10] = -(2 * w0) ** 2
    return A


cases = []
summary = []
for c in (0, 1):
    A = A_of(c)
    for dt in (0.25, 0.229376, 0.262144, 30.0):
        Phi = expm(A * dt)
        M = np.zeros((24, 24))
        M[:12, :12] = -A; M[:12, 12:] = Qc; M[12:, 12:] = A.T
        G = expm(M * dt)
        PhiV = G[12:, 12:].T
        Qd = PhiV @ G[:12, 12:]
        # cross-checks: closed-form blocks of Phi, and Qd by adaptive quadrature of Phi(s) Qc Phi(s)^T
        Qq, _ = quad_vec(lambda s: (lambda P: P @ Qc @ P.T)(expm(A * s)), 0.0, dt, epsabs=0, epsrel=1e-13)
        ca, sa = math.cos(w0 * dt), math.sin(w0 * dt)
        closed = {
            "attitude_phi_psi_rotation": max(abs(Phi[0, 0] - ca), abs(Phi[0, 2] - sa), abs(Phi[2, 0] + sa), abs(Phi[2, 2] - ca)),
            "osc_w": max(abs(Phi[6, 6] - ca), abs(Phi[6, 7] - sa / w0), abs(Phi[7, 6] + w0 * sa)),
            "osc_pe": max(abs(Phi[8, 8] - math.cos(2 * w0 * dt)), abs(Phi[8, 9] - math.sin(2 * w0 * dt) / (2 * w0))),
            "phi_bx": abs(Phi[0, 3] + sa / w0), "theta_by": abs(Phi[1, 4] + dt),
            "theta_w": abs(Phi[1, 6] - c * sa / w0),
        }
        scale = np.max(np.abs(Qd[Qd != 0]))
        rel_q = float(np.max(np.abs(Qd - Qq)) / scale)
        sym = float(np.max(np.abs(Qd - Qd.T)) / scale)
        Mm = mp.matrix(24, 24)
        for i in range(24):
            for j in range(24):
                Mm[i, j] = mp.mpf(float(M[i, j])) * mp.mpf(dt)
        Gm = mp.expm(Mm)
        G12 = mp.matrix(12, 12); P22T = mp.matrix(12, 12)
        for i in range(12):
            for j in range(12):
                G12[i, j] = Gm[i, 12 + j]
                P22T[i, j] = Gm[12 + j, 12 + i]
        Qm = P22T * G12
        Phi_mp = np.array([[float(P22T[i, j]) for j in range(12)] for i in range(12)])
        Qd_mp = np.array([[float((Qm[i, j] + Qm[j, i]) / 2) for j in range(12)] for i in range(12)])
        asym_mp = max(abs(float(Qm[i, j] - Qm[j, i])) for i in range(12) for j in range(12))
        nz = Qd_mp != 0
        rel_sc = float(np.max(np.abs(Qd - Qd_mp)[nz] / np.abs(Qd_mp[nz])))
        nzp = Phi_mp != 0
        relp = float(np.max(np.abs(Phi - Phi_mp)[nzp] / np.abs(Phi_mp[nzp])))
        zero_mismatch = int(np.sum((Qd != 0) & ~nz)) + int(np.sum((Phi != 0) & ~nzp))
        rel_qq = float(np.max(np.abs(Qq - Qd_mp)[nz] / np.abs(Qd_mp[nz])))
        cases.append({"c": c, "dt": dt, "A": A.tolist(), "Qc": Qc.tolist(), "Phi": Phi.tolist(), "Qd": Qd.tolist(),
                      "Phi_mp": Phi_mp.tolist(), "Qd_mp": Qd_mp.tolist()})
        summary.append({"c": c, "dt": dt, "Phi_vanloan_maxdiff": float(np.max(np.abs(Phi - PhiV))),
                        "Phi_closed_form_maxdiff": max(closed.values()),
                        "Qd_vs_quadrature_max_rel_to_max_entry": rel_q, "Qd_asymmetry_rel": sym,
                        "Phi_scipy_vs_mp_max_entrywise_rel": relp,
                        "Qd_scipy_vs_mp_max_entrywise_rel": rel_sc,
                        "Qd_quadrature_vs_mp_max_entrywise_rel": rel_qq,
                        "n_entries_nonzero_in_scipy_but_zero_in_mp": zero_mismatch,
                        "Qd_mp_asymmetry_abs": asym_mp,
                        "Qd_min_eig_rel": float(np.min(np.linalg.eigvalsh(0.5 * (Qd + Qd.T))) / scale)})

doc = {"description": __doc__.strip(), "omega0_rad_s": w0,
       "state_order": ["phi", "theta", "psi", "bx", "by", "bz", "w", "wd", "pe", "ped", "te", "ted"],
       "qa": qa, "qb": qb, "qw": qw, "qe": qe, "cases": cases, "checks": summary, "versions": C.versions()}
with open(os.path.join(C.DATA, "kf_phi_expm.json"), "w") as f:
    json.dump(doc, f)
json.dump(summary, open(os.path.join(C.DATA, "..", "checks", "kf_phi_expm.json"), "w"), indent=1)
for s in summary:
    print(s)
