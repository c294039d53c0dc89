//! TODO(dynamics): being written.
