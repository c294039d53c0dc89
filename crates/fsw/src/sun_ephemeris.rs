//! TODO(sun_ephemeris): being written.
