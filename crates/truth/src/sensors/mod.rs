//! Sensor models: read a [`crate::TruthSnapshot`], draw noise from their own
//! named streams ([`crate::rng`]), and emit bus messages
//! ([`nadir_interfaces`]). Nothing else produces bus messages.

pub mod earth_sensor;
pub mod gyro;
pub mod sps;
pub mod sun_sensor;

pub mod conical;
pub mod horizon;
