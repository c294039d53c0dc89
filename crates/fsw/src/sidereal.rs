//! TODO(sidereal): being written.
