//! TODO(orbit): being written.
