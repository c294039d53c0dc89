//! TODO(sun): being written.
