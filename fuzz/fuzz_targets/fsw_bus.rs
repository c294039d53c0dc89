#![no_main]
//! Arbitrary bus packets through flight-software cycles (see docs/fuzzing.md).
libfuzzer_sys::fuzz_target!(|data: &[u8]| nadir_sim::fuzzing::fsw_bus(data));
