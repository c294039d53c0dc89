//! Helpers shared by the truth crate's integration tests.
pub mod counting_alloc;
