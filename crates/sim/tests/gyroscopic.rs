//! The flight software's gyroscopic compensation against the truth's gyrostat equation
//! (oracle: the truth's RK4 integration of `I ω̇ = −ω × (I ω + A h_w) − A τ_w`, a second
//! formulation the controller's sign must agree with).
//!
//! With no attitude or rate error the PD terms are zero, so the controller's wheel torques are
//! its compensation alone. Applied to the truth for one cycle, they must leave the body rate
//! where a spacecraft without wheel momentum would have it: the wheel term cancelled. A sign
//! error doubles the term instead (it leaves twice the term; the bound is 1 %).

use nadir_fsw::control::{ControlParams, Controller};
use nadir_geometry::{Quat, Vec3};
use nadir_truth::dynamics::{AttitudeState, Gyrostat, SpacecraftConfig, WheelLayout};

const DT_S: f64 = 0.032768;

/// Body rate after one cycle from `omega`, wheel momenta `h`, commands `cmd`.
fn omega_after(g: &Gyrostat, omega: Vec3, h: [f64; 4], cmd: [f64; 4]) -> Vec3 {
    let mut st = AttitudeState {
        q_body_from_eci: Quat::identity(),
        omega_body_wrt_eci_rad_s: omega,
        wheel_h_nms: h,
    };
    g.step(&mut st, DT_S, &cmd, None);
    st.omega_body_wrt_eci_rad_s
}

fn check(layout: WheelLayout) {
    let mut sc = SpacecraftConfig::table1();
    sc.gravity_gradient = false;
    sc.wheels.layout = layout;
    let g = Gyrostat::new(&sc).unwrap();
    let mut p = ControlParams::table1();
    p.n_wheels = sc.wheels.n_wheels();
    for (dst, a) in p.wheel_axes_body.iter_mut().zip(sc.wheels.axes()) {
        *dst = [a.x, a.y, a.z];
    }
    let mut c = Controller::new(p).unwrap();
    let omega = Vec3::new(2e-4, -1.1e-3, 3e-4); // about the orbit rate, with some body rate
    let h = [1.5, -0.8, 2.5, 0.6];
    let h_used = if p.n_wheels == 4 {
        h
    } else {
        [h[0], h[1], h[2], 0.0]
    };
    let out = c.step(Vec3::zeros(), Vec3::zeros(), omega, Some(h_used), DT_S);

    let free = omega_after(&g, omega, [0.0; 4], [0.0; 4]);
    let uncompensated = omega_after(&g, omega, h_used, [0.0; 4]);
    let compensated = omega_after(&g, omega, h_used, out.wheel_torque_nm);
    let term = (uncompensated - free).norm();
    let left = (compensated - free).norm();
    assert!(term > 1e-9, "the wheel term must be visible: {term:e}");
    assert!(
        left < 0.01 * term,
        "{layout:?}: compensation leaves {left:e} rad/s of a {term:e} rad/s wheel term"
    );
}

#[test]
fn fsw_gyroscopic_compensation_cancels_the_truth_wheel_term_three_wheels() {
    check(WheelLayout::ThreeOrthogonal);
}

#[test]
fn fsw_gyroscopic_compensation_cancels_the_truth_wheel_term_pyramid() {
    check(WheelLayout::Pyramid4 {
        elevation_rad: 35.26f64.to_radians(),
    });
}
