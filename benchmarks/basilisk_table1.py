#!/usr/bin/env python3
"""Basilisk model of the paper's Table 1 scenario, for the nadir-vs-Basilisk speed comparison.

Written for nadir from the Basilisk module APIs (bsk 2.12.1); nothing is copied from Basilisk's
example scenarios. Everything runs in ONE process and ONE task at the gyro interval (32.768 ms):

  dynamics   spacecraft.Spacecraft hub (principal inertia I_xx 1419 roll, I_yy 1025 pitch,
             I_zz 1920 yaw kg m^2), RK4 (Basilisk's default integrator);
             reactionWheelStateEffector with 3 balanced wheels on the body axes
             (5 N m s, 0.05 N m each);
             Earth gravity = point mass + J2 (a degree-2 spherical-harmonics model holding only
             the zonal C20 = -J2/sqrt(5), normalised), mu = 398600.4418 km^3/s^2,
             R_E = 6378.137 km, J2 = 1.08262668e-3;
             optionally (--gravity-gradient) the gravity-gradient torque, as nadir's default
             scenario has it.
  sensors    imuSensor (noise-free; its output is computed every step but no FSW module reads
             it: Basilisk has no gyro-based attitude estimator in this chain);
             simpleNav (noise-free truth navigation: the NavAtt/NavTrans messages that
             hillPoint and attTrackingError need; nadir instead runs a 12-state Kalman
             filter on gyro, earth-sensor and sun-sensor data).
  FSW        hillPoint -> attTrackingError -> mrpFeedback -> rwMotorTorque -> the wheels.

The orbit is Table 1 (osculating elements in the inertial frame at the epoch); the initial
attitude is nadir's paper.toml choice: roll 0.2, pitch -0.2, yaw 0.3 deg from the Hill (orbit)
frame, zero rate relative to it. The run length is N nodal orbits of 6080.929 s.

Output: one JSON line on stdout (and a human-readable summary on stderr) with the wall time of
the ExecuteSimulation() call only (time.perf_counter), the number of task steps, steps/s, the
process CPU time of that call, and the peak RSS of this process (resource.getrusage).
Logging is off by default (no recorders); --recorder-interval-s adds ONE decimated recorder of
the spacecraft state so the cost of logging can be seen.
"""

import argparse
import json
import math
import os
import resource
import sys
import time

import numpy as np

from Basilisk.architecture import messaging
from Basilisk.fswAlgorithms import attTrackingError, hillPoint, mrpFeedback, rwMotorTorque
from Basilisk.simulation import (
    gravityEffector,
    imuSensor,
    reactionWheelStateEffector,
    simpleNav,
    spacecraft,
    sphericalHarmonicsGravityModel,
)
from Basilisk.utilities import SimulationBaseClass, macros, orbitalMotion, simIncludeRW
from Basilisk.utilities import RigidBodyKinematics as rbk

# ---- Table 1 / docs/model.md#table-1 parameters (SI) -------------------------------------------------------
MU_EARTH_M3_S2 = 398600.4418e9
R_EARTH_M = 6378.137e3
J2_EARTH = 1.08262668e-3
ORBIT_PERIOD_S = 6080.929  # J2 nodal period (Table 1)
STEP_S = 0.032768  # gyro interval = task period
STEP_NS = 32_768_000
INERTIA_KG_M2 = (1419.0, 1025.0, 1920.0)  # x roll, y pitch, z yaw (principal)
SC_MASS_KG = 1000.0  # not in Table 1; irrelevant to the attitude dynamics of a rigid hub
WHEEL_H_MAX_NMS = 5.0
WHEEL_TORQUE_MAX_NM = 0.05
WHEEL_OMEGA_MAX_RPM = 6000.0  # assumed; with 5 N m s gives J_s = 5 / (6000 rpm) = 7.96e-3 kg m^2
ORBIT = dict(
    a_m=7204.0861827e3,
    e=0.0022043,
    i_deg=98.6839699,
    raan_deg=78.1290476,
    argp_deg=113.1045383,
    mean_anomaly_deg=66.7689358,
)
INITIAL_ATT_DEG = (0.2, -0.2, 0.3)  # roll, pitch, yaw w.r.t. the orbit frame (nadir's paper.toml)
# Controller: natural frequency and damping as nadir's flight-software defaults (0.05 rad/s, 0.9),
# with mrpFeedback's scalar gains sized on the largest inertia (sigma ~ theta/4 => K = 4 I wn^2).
WN_RAD_S = 0.05
# [R R0]: LVLH axes (rows) in Hill-frame (r_hat, theta_hat, h_hat) components.
LVLH_FROM_HILL = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
ZETA = 0.9


def initial_state():
    """Inertial r, v from the Table 1 elements, and sigma_BN, omega_BN_B for the initial attitude."""
    e = ORBIT["e"]
    ecc_anom = orbitalMotion.M2E(math.radians(ORBIT["mean_anomaly_deg"]), e)
    oe = orbitalMotion.ClassicElements()
    oe.a = ORBIT["a_m"]
    oe.e = e
    oe.i = math.radians(ORBIT["i_deg"])
    oe.Omega = math.radians(ORBIT["raan_deg"])
    oe.omega = math.radians(ORBIT["argp_deg"])
    oe.f = orbitalMotion.E2f(ecc_anom, e)
    r_n, v_n = orbitalMotion.elem2rv(MU_EARTH_M3_S2, oe)
    r_n = np.asarray(r_n, dtype=float)
    v_n = np.asarray(v_n, dtype=float)

    # nadir's orbit frame is CCSDS LVLH: z to nadir (-r), y to -h (negative orbit normal), x = y × z
    # (= theta_hat, ~ along the velocity). attTrackingError's sigma_R0R turns Basilisk's Hill
    # frame (r_hat, theta_hat, h_hat) into this LVLH frame (see LVLH_FROM_HILL), so the body's
    # roll/pitch/yaw axes point as in nadir and the inertia acts about the same axes.
    h = np.cross(r_n, v_n)
    z_o = -r_n / np.linalg.norm(r_n)
    y_o = -h / np.linalg.norm(h)
    x_o = np.cross(y_o, z_o)
    dcm_on = np.vstack([x_o, y_o, z_o])  # rows: orbit axes in N => [ON] maps N -> O
    # body w.r.t. orbit: small rotation vector (roll, pitch, yaw)
    phi = np.radians(INITIAL_ATT_DEG)
    dcm_bo = rbk.PRV2C(phi) if np.linalg.norm(phi) > 0 else np.eye(3)
    dcm_bn = dcm_bo @ dcm_on
    sigma_bn = rbk.C2MRP(dcm_bn)
    # inertial rate of the orbit frame ≈ h / r^2 about the orbit normal (-y_o): omega_ON = -n y_o
    omega_on_n = h / np.dot(r_n, r_n)
    omega_bn_b = dcm_bn @ omega_on_n
    return r_n, v_n, sigma_bn, omega_bn_b


def build(orbits, gravity_gradient, recorder_interval_s):
    sim = SimulationBaseClass.SimBaseClass()
    sim.SetProgressBar(False)
    proc = sim.CreateNewProcess("proc")
    task = "task"
    proc.addTask(sim.CreateNewTask(task, STEP_NS))

    # -- spacecraft hub ------------------------------------------------------------------------
    sc = spacecraft.Spacecraft()
    sc.ModelTag = "sc"
    sc.hub.mHub = SC_MASS_KG
    sc.hub.r_BcB_B = [[0.0], [0.0], [0.0]]
    sc.hub.IHubPntBc_B = [
        [INERTIA_KG_M2[0], 0.0, 0.0],
        [0.0, INERTIA_KG_M2[1], 0.0],
        [0.0, 0.0, INERTIA_KG_M2[2]],
    ]
    r_n, v_n, sigma_bn, omega_bn_b = initial_state()
    sc.hub.r_CN_NInit = [[x] for x in r_n]
    sc.hub.v_CN_NInit = [[x] for x in v_n]
    sc.hub.sigma_BNInit = [[x] for x in sigma_bn]
    sc.hub.omega_BN_BInit = [[x] for x in omega_bn_b]

    # -- gravity: point mass + J2 as a degree-2 zonal spherical-harmonics model ------------------
    earth = gravityEffector.GravBodyData()
    earth.planetName = "earth_planet_data"
    earth.mu = MU_EARTH_M3_S2
    earth.radEquator = R_EARTH_M
    earth.isCentralBody = True
    sph = sphericalHarmonicsGravityModel.SphericalHarmonicsGravityModel()
    sph.muBody = MU_EARTH_M3_S2
    sph.radEquator = R_EARTH_M
    sph.maxDeg = 2
    # fully normalised: C20_bar = -J2 / sqrt(5); degree 0 holds the central term
    sph.cBar = [[1.0], [0.0, 0.0], [-J2_EARTH / math.sqrt(5.0), 0.0, 0.0]]
    sph.sBar = [[0.0], [0.0, 0.0], [0.0, 0.0, 0.0]]
    earth.gravityModel = sph
    sc.gravField.setGravBodies(gravityEffector.GravBodyVector([earth]))
    sim.AddModelToTask(task, sc)
    keep = [earth, sph]  # keep the Python objects alive

    if gravity_gradient:
        from Basilisk.simulation import GravityGradientEffector

        gg = GravityGradientEffector.GravityGradientEffector()
        gg.ModelTag = "gravityGradient"
        gg.addPlanetName(earth.planetName)
        sc.addDynamicEffector(gg)
        sim.AddModelToTask(task, gg)
        keep.append(gg)
    else:
        gg = None

    # -- reaction wheels: 3 on the body axes -----------------------------------------------------
    rw_factory = simIncludeRW.rwFactory()
    for axis in np.eye(3):
        rw_factory.create(
            "custom",
            list(axis),
            maxMomentum=WHEEL_H_MAX_NMS,
            Omega_max=WHEEL_OMEGA_MAX_RPM,
            u_max=WHEEL_TORQUE_MAX_NM,
            Omega=0.0,
            RWModel=messaging.BalancedWheels,
        )
    rw_effector = reactionWheelStateEffector.ReactionWheelStateEffector()
    rw_factory.addToSpacecraft("rwEffector", rw_effector, sc)
    sim.AddModelToTask(task, rw_effector)
    rw_config_msg = rw_factory.getConfigMessage()

    # -- sensors -------------------------------------------------------------------------------
    imu = imuSensor.ImuSensor()
    imu.ModelTag = "imu"
    imu.scStateInMsg.subscribeTo(sc.scStateOutMsg)
    sim.AddModelToTask(task, imu)

    nav = simpleNav.SimpleNav()
    nav.ModelTag = "nav"
    nav.scStateInMsg.subscribeTo(sc.scStateOutMsg)
    sim.AddModelToTask(task, nav)

    # -- flight software -----------------------------------------------------------------------
    guid_ref = hillPoint.hillPoint()
    guid_ref.ModelTag = "hillPoint"
    guid_ref.transNavInMsg.subscribeTo(nav.transOutMsg)
    # no celBodyInMsg: the Earth is at the inertial origin
    sim.AddModelToTask(task, guid_ref)

    att_err = attTrackingError.attTrackingError()
    att_err.ModelTag = "attTrackingError"
    # sigma_R0R = MRP of [R0 R] (Basilisk: sigma_RN = sigma_R0N (+) (-sigma_R0R))
    att_err.sigma_R0R = list(rbk.C2MRP(LVLH_FROM_HILL.T))
    att_err.attNavInMsg.subscribeTo(nav.attOutMsg)
    att_err.attRefInMsg.subscribeTo(guid_ref.attRefOutMsg)
    sim.AddModelToTask(task, att_err)

    veh = messaging.VehicleConfigMsgPayload()
    veh.ISCPntB_B = [
        INERTIA_KG_M2[0], 0.0, 0.0,
        0.0, INERTIA_KG_M2[1], 0.0,
        0.0, 0.0, INERTIA_KG_M2[2],
    ]
    veh_msg = messaging.VehicleConfigMsg().write(veh)
    keep.append(veh_msg)

    i_max = max(INERTIA_KG_M2)
    ctrl = mrpFeedback.mrpFeedback()
    ctrl.ModelTag = "mrpFeedback"
    ctrl.K = 4.0 * i_max * WN_RAD_S**2
    ctrl.P = 2.0 * ZETA * WN_RAD_S * i_max
    ctrl.Ki = -1.0  # integral term off
    ctrl.integralLimit = 0.0
    ctrl.guidInMsg.subscribeTo(att_err.attGuidOutMsg)
    ctrl.vehConfigInMsg.subscribeTo(veh_msg)
    ctrl.rwParamsInMsg.subscribeTo(rw_config_msg)
    ctrl.rwSpeedsInMsg.subscribeTo(rw_effector.rwSpeedOutMsg)
    sim.AddModelToTask(task, ctrl)

    alloc = rwMotorTorque.rwMotorTorque()
    alloc.ModelTag = "rwMotorTorque"
    alloc.controlAxes_B = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    alloc.vehControlInMsg.subscribeTo(ctrl.cmdTorqueOutMsg)
    alloc.rwParamsInMsg.subscribeTo(rw_config_msg)
    sim.AddModelToTask(task, alloc)
    rw_effector.rwMotorCmdInMsg.subscribeTo(alloc.rwMotorTorqueOutMsg)

    recorder = None
    if recorder_interval_s and recorder_interval_s > 0:
        recorder = sc.scStateOutMsg.recorder(int(round(recorder_interval_s * 1e9)))
        sim.AddModelToTask(task, recorder)

    stop_ns = int(round(orbits * ORBIT_PERIOD_S * 1e9))
    sim.ConfigureStopTime(stop_ns)
    return sim, stop_ns, dict(sc=sc, att_err=att_err, rw=rw_effector, gg=gg, recorder=recorder, keep=keep)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--orbits", type=float, default=1.0, help="nodal orbits of 6080.929 s (default 1)")
    ap.add_argument("--gravity-gradient", action="store_true", help="add the gravity-gradient torque")
    ap.add_argument(
        "--recorder-interval-s",
        type=float,
        default=0.0,
        help="add one spacecraft-state recorder at this interval (default: no recorder)",
    )
    args = ap.parse_args()
    if not (args.orbits > 0.0 and args.orbits <= 1000.0):
        ap.error(f"--orbits = {args.orbits}: allowed range (0, 1000]")

    t_build0 = time.perf_counter()
    sim, stop_ns, handles = build(args.orbits, args.gravity_gradient, args.recorder_interval_s)
    sim.InitializeSimulation()
    setup_s = time.perf_counter() - t_build0

    cpu0 = time.process_time()
    t0 = time.perf_counter()
    sim.ExecuteSimulation()
    wall_s = time.perf_counter() - t0
    cpu_s = time.process_time() - cpu0

    # steps: the task runs at t = 0, STEP, ..., <= stop (Basilisk's "<=" stop condition)
    steps = stop_ns // STEP_NS + 1
    ru = resource.getrusage(resource.RUSAGE_SELF)
    peak_rss_mb = ru.ru_maxrss / 1024.0  # Linux: kB

    # sanity of the closed loop: final pointing error (|sigma_BR| -> angle) and wheel momenta
    guid = handles["att_err"].attGuidOutMsg.read()
    sigma_br = np.array(guid.sigma_BR)
    err_deg = math.degrees(4.0 * math.atan(np.linalg.norm(sigma_br)))
    sc_state = handles["sc"].scStateOutMsg.read()
    r_final_km = float(np.linalg.norm(sc_state.r_BN_N)) / 1e3
    rw_speeds = np.array(handles["rw"].rwSpeedOutMsg.read().wheelSpeeds[:3])

    import Basilisk

    out = {
        "tool": "basilisk",
        "bsk_version": getattr(Basilisk, "__version__", None),
        "orbits": args.orbits,
        "sim_time_s": stop_ns / 1e9,
        "step_s": STEP_S,
        "steps": int(steps),
        "loop_wall_s": wall_s,
        "loop_cpu_s": cpu_s,
        "steps_per_s": steps / wall_s,
        "realtime_factor": (stop_ns / 1e9) / wall_s,
        "setup_wall_s": setup_s,
        "peak_rss_mb": peak_rss_mb,
        "gravity_gradient": args.gravity_gradient,
        "recorder_interval_s": args.recorder_interval_s,
        "final_pointing_error_deg": err_deg,
        "final_radius_km": r_final_km,
        "final_wheel_speed_rad_s": rw_speeds.tolist(),
    }
    if handles["gg"] is not None:
        out["final_gravity_gradient_torque_nm"] = list(
            handles["gg"].gravityGradientOutMsg.read().gravityGradientTorque_B
        )
    if handles["recorder"] is not None:
        out["recorder_samples"] = int(len(handles["recorder"].times()))
    print(
        f"basilisk: {steps} steps in {wall_s:.3f} s wall ({cpu_s:.3f} s CPU), "
        f"{steps / wall_s:,.0f} steps/s, peak RSS {peak_rss_mb:.1f} MB, "
        f"final pointing error {err_deg:.2e} deg",
        file=sys.stderr,
    )
    print(json.dumps(out))


if __name__ == "__main__":
    main()
