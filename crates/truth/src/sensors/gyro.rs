//! TODO(gyro): being written.
