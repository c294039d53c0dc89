//! # nadir-truth — the simulated world
//!
//! Everything the spacecraft lives in, and the sensors that observe it:
//!
//! * [`time`] — absolute epoch (hifitime, UTC/TAI/TT) and integer simulation time.
//! * [`frames`] — ECI (GCRF axes, precession/nutation neglected), ECEF via GMST
//!   (IAU-82, UT1 = UTC), the CCSDS LVLH orbit frame and its angular velocity,
//!   geodetic latitude/longitude (WGS-84).
//! * [`orbit`] — classical elements, two-body and J2 numerical propagation.
//! * [`sun`] — analytic Sun ephemeris and distance.
//! * [`eclipse`] — cylindrical and conical Earth shadow.
//! * [`dynamics`] — rigid body + reaction wheels (gyrostat), gravity-gradient
//!   and optional disturbance torques, quaternion kinematics.
//! * [`world`] — [`world::World`]: orbit + attitude + environment advanced on
//!   integer time, producing a [`TruthSnapshot`].
//! * [`rng`] — one named, seeded random stream per noise source.
//! * [`sensors`] — gyro, earth sensor, digital sun sensor and SPS receiver
//!   models: the only code that reads truth and writes bus messages
//!   ([`nadir_interfaces`]).
//!
//! **Architecture invariant:** this crate may know everything about the world,
//! and must never be a dependency of `nadir-fsw`.

pub mod dynamics;
pub mod eclipse;
pub mod frames;
pub mod orbit;
pub mod rng;
pub mod sensors;
pub mod sun;
pub mod time;
pub mod world;

pub use nadir_geometry::{Mat3, Quat, Vec3};

/// The true state of the world at one instant: what sensor models read.
#[derive(Clone, Copy, Debug)]
pub struct TruthSnapshot {
    /// Simulation time, ns since the scenario epoch.
    pub t_ns: i64,
    /// Spacecraft position, ECI, m.
    pub r_eci_m: Vec3,
    /// Spacecraft velocity, ECI, m/s.
    pub v_eci_m_s: Vec3,
    /// Gravitational acceleration (the orbit force model), ECI, m/s².
    pub a_grav_eci_m_s2: Vec3,
    /// Attitude: maps ECI coordinates to body coordinates.
    pub q_body_from_eci: Quat,
    /// Body angular velocity w.r.t. ECI, body axes, rad/s.
    pub omega_body_wrt_eci_rad_s: Vec3,
    /// Wheel momenta about their spin axes, N m s (unused entries 0).
    pub wheel_h_nms: [f64; 4],
    /// Number of wheels.
    pub n_wheels: usize,
    /// Unit vector to the Sun from the Earth's centre, ECI.
    pub sun_dir_eci: Vec3,
    /// Earth–Sun distance, m.
    pub sun_dist_m: f64,
    /// Visible fraction of the solar disc seen from the spacecraft (1 = full sun, 0 = umbra).
    pub sun_visible_fraction: f64,
    /// Greenwich mean sidereal angle (IAU-82, UT1 = UTC), rad.
    pub gmst_rad: f64,
}

impl TruthSnapshot {
    /// The true orbit frame (CCSDS LVLH).
    pub fn q_orbit_from_eci(&self) -> Quat {
        nadir_geometry::q_orbit_from_eci(&self.r_eci_m, &self.v_eci_m_s)
            .unwrap_or_else(Quat::identity)
    }
    /// True attitude of the body w.r.t. the true orbit frame.
    pub fn q_body_from_orbit(&self) -> Quat {
        self.q_body_from_eci * self.q_orbit_from_eci().inverse()
    }
    /// True roll, pitch, yaw w.r.t. the true orbit frame (the pointing error), rad.
    pub fn attitude_angles_rad(&self) -> Vec3 {
        nadir_geometry::attitude_angles(&self.q_body_from_orbit())
    }
    /// Angular velocity of the true orbit frame w.r.t. ECI, orbit components,
    /// rad/s: (0, −h/r², −r·a_h/h) with a_h the gravitational acceleration
    /// along the orbit normal (SPEC §1).
    pub fn omega_orbit_wrt_eci_in_orbit_rad_s(&self) -> Vec3 {
        frames::omega_orbit_wrt_eci_in_orbit(&self.r_eci_m, &self.v_eci_m_s, &self.a_grav_eci_m_s2)
    }
    /// True body rate w.r.t. the orbit frame, body axes, rad/s (the drift rate).
    pub fn omega_body_wrt_orbit_rad_s(&self) -> Vec3 {
        let q_bo = self.q_body_from_orbit();
        self.omega_body_wrt_eci_rad_s - q_bo * self.omega_orbit_wrt_eci_in_orbit_rad_s()
    }
    /// True when the spacecraft is in umbra or penumbra.
    pub fn in_eclipse(&self) -> bool {
        self.sun_visible_fraction < 1.0
    }
}
