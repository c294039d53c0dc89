//! TODO(sun_sensor): being written.
