"""Shared constants and helpers for the nadir validation oracles (docs/model.md conventions, SI units)."""
import math
import os
import sys
import datetime as _dt

import numpy as np

MU_M3_S2 = 398600.4418e9          # 398600.4418 km^3/s^2
R_E_M = 6378.137e3
J2 = 1.08262668e-3
OMEGA_E_RAD_S = 7.292115e-5
R_SUN_M = 6.957e8

# Table 1 (osculating, ECI/GCRF axes), docs/model.md#table-1
A_M = 7204.0861827e3
ECC = 0.0022043
INC_DEG = 98.6839699
RAAN_DEG = 78.1290476
ARGP_DEG = 113.1045383
M0_DEG = 66.7689358
EPOCH_UTC = _dt.datetime(2002, 1, 1, 3, 50, 0)
T_END_S = 91213.935             # 15 nodal orbits
NODAL_PERIOD_S = 6080.929

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.normpath(os.path.join(HERE, "..", "data"))
os.makedirs(DATA, exist_ok=True)


def fmt(x):
    """Full-precision float text (shortest round-trip repr)."""
    return repr(float(x))


def write_csv(name, header, rows):
    path = os.path.join(DATA, name)
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(v if isinstance(v, str) else fmt(v) for v in r) + "\n")
    return path


def kepler_newton(M, e, tol=1e-15, maxit=50):
    """Solve Kepler's equation E - e sin E = M by Newton iteration from E0 = M + e sin M."""
    E = M + e * math.sin(M)
    for _ in range(maxit):
        dE = (E - e * math.sin(E) - M) / (1.0 - e * math.cos(E))
        E -= dE
        if abs(dE) < tol:
            break
    return E


def rot3(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def rot1(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def elements_to_state_perifocal(a, e, i, raan, argp, M, mu=MU_M3_S2):
    """Route A: E (Newton) -> true anomaly -> perifocal r,v -> R3(-RAAN) R1(-i) R3(-argp)."""
    E = kepler_newton(M, e)
    nu = 2.0 * math.atan2(math.sqrt(1 + e) * math.sin(E / 2), math.sqrt(1 - e) * math.cos(E / 2))
    p = a * (1 - e * e)
    r = p / (1 + e * math.cos(nu))
    r_pf = np.array([r * math.cos(nu), r * math.sin(nu), 0.0])
    v_pf = math.sqrt(mu / p) * np.array([-math.sin(nu), e + math.cos(nu), 0.0])
    Q = rot3(-raan) @ rot1(-i) @ rot3(-argp)
    return Q @ r_pf, Q @ v_pf


def elements_to_state_direct(a, e, i, raan, argp, M, mu=MU_M3_S2, E=None):
    """Route B: eccentric-anomaly form with explicit P, Q unit vectors (no true anomaly, no matrices)."""
    if E is None:
        E = kepler_newton(M, e)
    cO, sO = math.cos(raan), math.sin(raan)
    cw, sw = math.cos(argp), math.sin(argp)
    ci, si = math.cos(i), math.sin(i)
    P = np.array([cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si])
    Qv = np.array([-cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si])
    b = a * math.sqrt(1 - e * e)
    r_vec = a * (math.cos(E) - e) * P + b * math.sin(E) * Qv
    r = a * (1 - e * math.cos(E))
    n = math.sqrt(mu / a ** 3)
    v_vec = (a * a * n / r) * (-math.sin(E) * P + math.sqrt(1 - e * e) * math.cos(E) * Qv)
    return r_vec, v_vec


def table1_elements_rad():
    d = math.radians
    return A_M, ECC, d(INC_DEG), d(RAAN_DEG), d(ARGP_DEG), d(M0_DEG)


def initial_state():
    """The oracle's initial state (route A)."""
    r, v = elements_to_state_perifocal(*table1_elements_rad())
    return np.concatenate([r, v])


def rhs_twobody(t, y):
    r = y[:3]
    rn = math.sqrt(r @ r)
    return np.concatenate([y[3:], -MU_M3_S2 / rn ** 3 * r])


def accel_j2(r):
    """Point mass + J2 in ECI, z = pole (the field is static in ECI: no Earth rotation enters)."""
    x, y, z = r
    r2 = x * x + y * y + z * z
    rn = math.sqrt(r2)
    k = -1.5 * J2 * MU_M3_S2 * R_E_M ** 2 / rn ** 5
    zz = 5.0 * z * z / r2
    a0 = -MU_M3_S2 / rn ** 3
    return np.array([a0 * x + k * x * (1 - zz), a0 * y + k * y * (1 - zz), a0 * z + k * z * (3 - zz)])


def rhs_j2(t, y):
    return np.concatenate([y[3:], accel_j2(y[:3])])


def energy_j2(y):
    r = y[:3]
    rn = math.sqrt(r @ r)
    sin2 = (r[2] / rn) ** 2
    U = -MU_M3_S2 / rn * (1 - J2 * (R_E_M / rn) ** 2 * (1.5 * sin2 - 0.5))
    return 0.5 * (y[3:] @ y[3:]) + U


def output_times(step, t_end):
    n = int(math.floor(t_end / step + 1e-12))
    t = [k * step for k in range(n + 1)]
    if t_end - t[-1] > 1e-9:
        t.append(t_end)
    return np.array(t)


def versions():
    import importlib.metadata as md
    out = {"python": sys.version.split()[0]}
    for p in ("numpy", "scipy", "skyfield", "skyfield-data", "pyerfa", "filterpy", "jplephem", "mpmath", "pyatmos"):
        try:
            out[p] = md.version(p)
        except Exception:
            pass
    return out
