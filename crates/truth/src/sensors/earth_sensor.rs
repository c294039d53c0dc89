//! TODO(earth_sensor): being written.
