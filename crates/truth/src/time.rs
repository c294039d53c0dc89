//! TODO(time): being written.
