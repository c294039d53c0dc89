//! TODO(eclipse): being written.
