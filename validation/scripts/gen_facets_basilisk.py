"""Dataset 10: flat-plate aerodynamic drag and solar radiation pressure from Basilisk (bsk 2.12.1).

Run with the benchmarks virtual environment (Basilisk is installed there, not in the validation one):

    benchmarks/.venv/bin/python validation/scripts/gen_facets_basilisk.py

Writes `data/facets_basilisk.json` and `checks/facets_basilisk.json`. Deterministic (numpy seed 20261213).

Route: the two Basilisk effectors are driven directly, without a spacecraft hub or a simulation loop.
A `DynParamManager` holds the three hub states the effectors link to (`hubSigma` = sigma_BN, `hubPosition` =
r_BN_N, `hubVelocity` = v_BN_N, registered 3x1), the input messages are written with `messaging.*Msg().write`,
then `linkInStates`, `Reset(0)` (and `UpdateState(0)` for drag, which is where it reads the density message)
and `computeForceTorque(0.0, 0.1)`; the result is read from the members `forceExternal_B` and
`torqueExternalPntB_B` (force on the body and torque about the body origin B, both in body axes; B is taken
as the centre of mass, so the facet locations are nadir's centres of pressure w.r.t. the centre of mass).

Basilisk's formulas (facetDragDynamicEffector.cpp and facetSRPDynamicEffector.cpp, checked numerically below):
* Drag (`FacetDragDynamicEffector.addFacet(area, C_D, nHat_B, r_B)`): v_B = [BN] v_BN_N, the *inertial*
  velocity of B (no co-rotating atmosphere; the optional `windVelInMsg` is not linked), [BN] = MRP2C(sigma_BN)
  (Eigen `MRPd(sigma).toRotationMatrix().transpose()`); v_hat = v_B/|v_B|; for each facet with
  A (n_hat . v_hat) > 0:  F = 0.5 |v_B|^2 C_D A (n_hat . v_hat) rho (-v_hat),  tau = -F x r = r x F.
  rho = `AtmoPropsMsgPayload.neutralDensity`.
* SRP (`FacetSRPDynamicEffector.addFacet(area, dcm_F0B, nHat_F, rotHat_F, r_CopB_B, diffuseCoeff,
  specularCoeff)`, no articulated facets, dcm_F0B = I so nHat_B = nHat_F): r_SB_B = [BN](r_SN_N - r_BN_N),
  s_hat = r_SB_B/|r_SB_B| (spacecraft-to-Sun, parallax included), P = (1368 W/m^2 / 299792458 m/s)
  (149597870700 m / |r_SB_B|)^2; for each facet with A (n_hat . s_hat) > 0:
  F = -P A cos(theta) [ (1 - rho_s) s_hat + 2 (rho_d/3 + rho_s cos(theta)) n_hat ],  tau = r x F;
  then F and tau are multiplied by `EclipseMsgPayload.illuminationFactor` (1 if no eclipse message).
  This is nadir's formula term for term; only the flux constant differs (Basilisk 1368, nadir 1361 W/m^2), so
  the file gives the pressure Basilisk used, p_pa = 1368/c (AU/|r_SB|)^2 * illumination, computed here from
  Basilisk's constants and checked against Basilisk (the force on a Sun-facing black plate).

Cases: 40 random ("random": 3-8 plates, unit normals uniform on the sphere, areas U(0.5, 6) m^2, centres
U(-3, 3) m per axis, (rho_s, rho_d) uniform on the triangle rho_s + rho_d <= 1, C_D U(2.0, 2.4), one C_D
for all plates, attitude uniform (random unit quaternion -> MRP with |sigma| <= 1), |r_BN| U(6700, 7400) km,
v_BN_N 7.4 km/s +- 2 % in a random direction, density log-uniform 1e-14 ... 1e-11 kg/m^3, Sun at
U(0.983, 1.017) AU from the origin in a random direction, illumination 1) plus 4 "extreme" cases whose plates
are all purely absorbing, all purely specular, all purely diffuse, and mixed with illumination 0.37 (these four
redrawn until at least one plate faces the flow and one the Sun; the random cases are kept as drawn: case 3 has no
plate facing the flow and case 4 none facing the Sun, where both codes must give exactly zero).
Fields per case: kind, plates [{area_m2, normal_body, centre_body_m, specular, diffuse}], rho_kg_m3, c_d,
sigma_bn, r_bn_n_m, v_bn_n_m_s, r_sun_n_m, illumination, v_rel_body_m_s (= [BN] v_BN_N, what Basilisk used),
sun_body_unit, sun_dist_m (|r_SB|), p_pa, and the Basilisk results drag_force_body_n, drag_torque_body_nm,
srp_force_body_n, srp_torque_body_nm.
"""
import importlib.metadata as md
import json
import os
import sys
import warnings

import numpy as np
from Basilisk.architecture import messaging
from Basilisk.simulation import facetDragDynamicEffector as fdrag
from Basilisk.simulation import facetSRPDynamicEffector as fsrp
from Basilisk.utilities import RigidBodyKinematics as rbk

warnings.simplefilter("ignore")

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.normpath(os.path.join(HERE, "..", "data"))
CHECKS = os.path.normpath(os.path.join(HERE, "..", "checks"))

# Basilisk's constants (facetSRPDynamicEffector.cpp); 1368 is confirmed numerically below.
BSK_SOLAR_FLUX_W_M2 = 1368.0
BSK_SPEED_LIGHT_M_S = 299792458.0
BSK_AU_M = 149597870700.0

rng = np.random.default_rng(20261213)


def unit(rng_):
    v = rng_.normal(size=3)
    return v / np.linalg.norm(v)


def col(v):
    return [[float(x)] for x in v]


def flat(m):
    return [float(x) for x in np.asarray(m, dtype=float).ravel()]


def random_mrp(rng_):
    q = rng_.normal(size=4)
    q /= np.linalg.norm(q)
    if q[0] < 0.0:
        q = -q
    return q[1:] / (1.0 + q[0]), q


def dcm_bn_from_quaternion(q):
    """Independent [BN] from the Euler parameters (Schaub & Junkins eq. 3.98), q = (q0, q1, q2, q3)."""
    q0, q1, q2, q3 = q
    return np.array([
        [q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3, 2 * (q1 * q2 + q0 * q3), 2 * (q1 * q3 - q0 * q2)],
        [2 * (q1 * q2 - q0 * q3), q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3, 2 * (q2 * q3 + q0 * q1)],
        [2 * (q1 * q3 + q0 * q2), 2 * (q2 * q3 - q0 * q1), q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3]])


def bsk_drag(plates, rho, c_d, sigma, r, v):
    eff = fdrag.FacetDragDynamicEffector()
    mgr = fdrag.DynParamManager()
    eff.setStateNameOfSigma("hubSigma")
    eff.setStateNameOfPosition("hubPosition")
    eff.setStateNameOfVelocity("hubVelocity")
    mgr.registerState(3, 1, "hubSigma").setState(col(sigma))
    mgr.registerState(3, 1, "hubPosition").setState(col(r))
    mgr.registerState(3, 1, "hubVelocity").setState(col(v))
    atmo = messaging.AtmoPropsMsgPayload()
    atmo.neutralDensity = float(rho)
    atmo_msg = messaging.AtmoPropsMsg().write(atmo)
    eff.atmoDensInMsg.subscribeTo(atmo_msg)
    for p in plates:
        eff.addFacet(p["area_m2"], float(c_d), p["normal_body"], p["centre_body_m"])
    eff.linkInStates(mgr)
    eff.Reset(0)
    eff.UpdateState(0)
    eff.computeForceTorque(0.0, 0.1)
    return flat(eff.forceExternal_B), flat(eff.torqueExternalPntB_B), flat(eff.v_B)


def bsk_srp(plates, sigma, r, r_sun, illumination):
    eff = fsrp.FacetSRPDynamicEffector()
    mgr = fsrp.DynParamManager()
    eff.setStateNameOfSigma("hubSigma")
    eff.setStateNameOfPosition("hubPosition")
    mgr.registerState(3, 1, "hubSigma").setState(col(sigma))
    mgr.registerState(3, 1, "hubPosition").setState(col(r))
    sun = messaging.SpicePlanetStateMsgPayload()
    sun.PositionVector = [float(x) for x in r_sun]
    sun_msg = messaging.SpicePlanetStateMsg().write(sun)
    eff.sunInMsg.subscribeTo(sun_msg)
    keep = [sun_msg]
    if illumination != 1.0:
        ecl = messaging.EclipseMsgPayload()
        ecl.illuminationFactor = float(illumination)
        ecl_msg = messaging.EclipseMsg().write(ecl)
        eff.sunEclipseInMsg.subscribeTo(ecl_msg)
        keep.append(ecl_msg)
    eff.setNumFacets(len(plates))
    eff.setNumArticulatedFacets(0)
    for p in plates:
        eff.addFacet(p["area_m2"], np.eye(3).tolist(), p["normal_body"], [1.0, 0.0, 0.0], p["centre_body_m"],
                     p["diffuse"], p["specular"])
    eff.linkInStates(mgr)
    eff.Reset(0)
    eff.computeForceTorque(0.0, 0.1)
    return flat(eff.forceExternal_B), flat(eff.torqueExternalPntB_B)


def np_drag(plates, rho, c_d, v_b):
    v = np.asarray(v_b)
    vn = np.linalg.norm(v)
    vh = v / vn
    f, t = np.zeros(3), np.zeros(3)
    for p in plates:
        c = np.dot(p["normal_body"], vh)
        if c > 0.0:
            fi = -0.5 * rho * c_d * vn * vn * p["area_m2"] * c * vh
            f += fi
            t += np.cross(p["centre_body_m"], fi)
    return f, t


def np_srp(plates, p_pa, s_b):
    s = np.asarray(s_b)
    f, t = np.zeros(3), np.zeros(3)
    for p in plates:
        n = np.asarray(p["normal_body"])
        c = np.dot(n, s)
        if c > 0.0:
            fi = -p_pa * p["area_m2"] * c * ((1.0 - p["specular"]) * s
                                            + 2.0 * (p["specular"] * c + p["diffuse"] / 3.0) * n)
            f += fi
            t += np.cross(p["centre_body_m"], fi)
    return f, t


def make_plates(rng_, material):
    plates = []
    for _ in range(int(rng_.integers(3, 9))):
        a, b = rng_.uniform(), rng_.uniform()
        if a + b > 1.0:
            a, b = 1.0 - a, 1.0 - b
        spec, diff = {"random": (a, b), "absorbing": (0.0, 0.0), "specular": (1.0, 0.0),
                      "diffuse": (0.0, 1.0)}[material]
        plates.append({"area_m2": float(rng_.uniform(0.5, 6.0)), "normal_body": flat(unit(rng_)),
                       "centre_body_m": flat(rng_.uniform(-3.0, 3.0, size=3)),
                       "specular": float(spec), "diffuse": float(diff)})
    return plates


kinds = ["random"] * 40 + ["absorbing", "specular", "diffuse", "eclipse"]
cases = []
max_drag = {"force_rel": 0.0, "torque_rel_scale": 0.0, "zero_force_cases": 0}
max_srp = {"force_rel": 0.0, "torque_rel_scale": 0.0, "zero_force_cases": 0}
max_vb_diff = 0.0
max_dcm_diff = 0.0
n_lit = n_wet = n_plates = 0
for kind in kinds:
    material = kind if kind in ("absorbing", "specular", "diffuse") else "random"
    while True:
        plates = make_plates(rng, material)
        sigma, q = random_mrp(rng)
        dcm = rbk.MRP2C(sigma)
        r = unit(rng) * rng.uniform(6700e3, 7400e3)
        v = unit(rng) * 7400.0 * rng.uniform(0.98, 1.02)
        rho = float(10.0 ** rng.uniform(-14.0, -11.0))
        c_d = float(rng.uniform(2.0, 2.4))
        r_sun = unit(rng) * BSK_AU_M * rng.uniform(0.983, 1.017)
        # The extreme cases are redrawn until some plate faces the flow and some the Sun (random cases are
        # kept as drawn: a few have no plate facing the flow or the Sun, testing the zero branch).
        if kind == "random" or (any(np.dot(p["normal_body"], dcm @ v) > 0 for p in plates)
                                and any(np.dot(p["normal_body"], dcm @ (r_sun - r)) > 0 for p in plates)):
            break
    max_dcm_diff = max(max_dcm_diff, float(np.abs(dcm - dcm_bn_from_quaternion(q)).max()))
    illumination = 0.37 if kind == "eclipse" else 1.0

    f_d, t_d, v_b_bsk = bsk_drag(plates, rho, c_d, sigma, r, v)
    f_s, t_s = bsk_srp(plates, sigma, r, r_sun, illumination)

    v_b = dcm @ v
    max_vb_diff = max(max_vb_diff, float(np.abs(v_b - np.array(v_b_bsk)).max() / np.linalg.norm(v_b)))
    r_sb_b = dcm @ (r_sun - r)
    d = float(np.linalg.norm(r_sb_b))
    s_b = r_sb_b / d
    p_pa = BSK_SOLAR_FLUX_W_M2 / BSK_SPEED_LIGHT_M_S * (BSK_AU_M / d) ** 2 * illumination

    rmax = max(np.linalg.norm(p["centre_body_m"]) for p in plates)
    for (fb, tb), (fn, tn), acc in (((f_d, t_d), np_drag(plates, rho, c_d, v_b_bsk), max_drag),
                                    ((f_s, t_s), np_srp(plates, p_pa, s_b), max_srp)):
        fb, tb = np.array(fb), np.array(tb)
        if not np.any(fb):  # no plate faces the flow / the Sun: both must give exactly zero
            assert not np.any(tb) and not np.any(fn) and not np.any(tn)
            acc["zero_force_cases"] += 1
            continue
        acc["force_rel"] = max(acc["force_rel"], float(np.linalg.norm(fb - fn) / np.linalg.norm(fb)))
        acc["torque_rel_scale"] = max(acc["torque_rel_scale"],
                                      float(np.linalg.norm(tb - tn) / (np.linalg.norm(fb) * rmax)))
    n_plates += len(plates)
    n_wet += sum(np.dot(p["normal_body"], v_b) > 0 for p in plates)
    n_lit += sum(np.dot(p["normal_body"], s_b) > 0 for p in plates)

    cases.append({"kind": kind, "plates": plates, "rho_kg_m3": rho, "c_d": c_d,
                  "sigma_bn": flat(sigma), "r_bn_n_m": flat(r), "v_bn_n_m_s": flat(v), "r_sun_n_m": flat(r_sun),
                  "illumination": illumination,
                  "v_rel_body_m_s": v_b_bsk, "sun_body_unit": flat(s_b), "sun_dist_m": d, "p_pa": float(p_pa),
                  "drag_force_body_n": f_d, "drag_torque_body_nm": t_d,
                  "srp_force_body_n": f_s, "srp_torque_body_nm": t_s})

# Flux constant check: a black plate facing the Sun, no parallax ambiguity (P = |F|/A).
probe_plate = [{"area_m2": 2.0, "normal_body": [1.0, 0.0, 0.0], "centre_body_m": [0.0, 0.0, 0.0],
                "specular": 0.0, "diffuse": 0.0}]
f_probe, _ = bsk_srp(probe_plate, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [BSK_AU_M, 0.0, 0.0], 1.0)
flux_probe = float(np.linalg.norm(f_probe) / 2.0 * BSK_SPEED_LIGHT_M_S)
# Illumination factor check: the same plate at illumination 0.25.
f_probe_ecl, _ = bsk_srp(probe_plate, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [BSK_AU_M, 0.0, 0.0], 0.25)
ecl_ratio = float(np.linalg.norm(f_probe_ecl) / np.linalg.norm(f_probe))

versions = {"python": sys.version.split()[0], "numpy": md.version("numpy"), "bsk": md.version("bsk")}
checks = {
    "n_cases": len(cases), "n_plates": n_plates, "n_plates_facing_flow": int(n_wet), "n_plates_sunlit": int(n_lit),
    "numpy_vs_basilisk_drag": max_drag, "numpy_vs_basilisk_srp": max_srp,
    "note": "force_rel = max |F_np - F_bsk|/|F_bsk|; torque_rel_scale = max |tau_np - tau_bsk|/(|F_bsk| max|c|) "
            "over the cases with a nonzero force; zero_force_cases = cases where no plate faces the flow (drag) "
            "or the Sun (SRP), where Basilisk and numpy both give exactly zero",
    "v_b_numpy_MRP2C_vs_basilisk_member_v_B_rel": max_vb_diff,
    "MRP2C_vs_quaternion_dcm_max_abs": max_dcm_diff,
    "bsk_flux_probe_w_m2": flux_probe, "bsk_illumination_0.25_force_ratio": ecl_ratio,
    "versions": versions,
}
assert abs(flux_probe / BSK_SOLAR_FLUX_W_M2 - 1.0) < 1e-13, flux_probe
assert abs(ecl_ratio - 0.25) < 1e-15, ecl_ratio
assert max_vb_diff < 1e-14 and max_dcm_diff < 1e-14
assert max(max_drag["force_rel"], max_drag["torque_rel_scale"], max_srp["force_rel"],
           max_srp["torque_rel_scale"]) < 1e-13, (max_drag, max_srp)

doc = {
    "description": __doc__,
    "basilisk_version": md.version("bsk"),
    "conventions": {
        "frames": "body axes B; [BN] = RigidBodyKinematics.MRP2C(sigma_BN) (= Eigen MRPd(sigma).toRotationMatrix()"
                  ".transpose() in the effectors), x_B = [BN] x_N; the body origin B is the centre of mass",
        "torque": "torqueExternalPntB_B: about B, body axes; drag computes -F x r = r x F, SRP r x F",
        "drag_velocity": "v_rel_body_m_s = [BN] v_BN_N, the inertial velocity (no co-rotating atmosphere, no wind "
                         "message); identical to the effector's member v_B",
        "drag_formula": "F_i = 0.5 |v|^2 C_D A_i (n_i . v_hat) rho (-v_hat) if A_i (n_i . v_hat) > 0",
        "srp_formula": "F_i = -P A_i cos(t) [(1 - rho_s) s_hat + 2 (rho_d/3 + rho_s cos(t)) n_i] if A_i cos(t) > 0, "
                       "cos(t) = n_i . s_hat; total times illuminationFactor",
        "srp_pressure": "p_pa = 1368 / 299792458 * (149597870700 / sun_dist_m)^2 * illumination (Basilisk's "
                        "constants; nadir uses 1361 W/m^2, so compare with this p_pa, not solar_pressure_pa)",
        "srp_sun_vector": "sun_body_unit = [BN](r_SN_N - r_BN_N)/|...| (spacecraft to Sun, parallax included)",
        "srp_coefficients": "addFacet(..., diffuseCoeff, specularCoeff) = (diffuse, specular); absorbed = "
                            "1 - specular - diffuse",
    },
    "versions": versions,
    "checks": checks,
    "cases": cases,
}
with open(os.path.join(DATA, "facets_basilisk.json"), "w") as f:
    json.dump(doc, f, indent=1)
    f.write("\n")
with open(os.path.join(CHECKS, "facets_basilisk.json"), "w") as f:
    json.dump(checks, f, indent=1)
    f.write("\n")
print(f"{len(cases)} cases, {n_plates} plates ({n_wet} facing the flow, {n_lit} sunlit); numpy vs Basilisk: "
      f"drag {max_drag}, SRP {max_srp}; flux probe {flux_probe!r} W/m^2")
