//! TODO(sps): being written.
