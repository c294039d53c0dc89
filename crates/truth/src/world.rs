//! TODO(world): being written.
