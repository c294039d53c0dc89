#![no_main]
//! Scenario TOML + `--set` overrides through `nadir_sim::scenario::build` (see docs/fuzzing.md).
libfuzzer_sys::fuzz_target!(|data: &[u8]| nadir_sim::fuzzing::scenario(data));
