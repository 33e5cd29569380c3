#![no_main]
//! See irispath_converters::run::fuzzing::run_toml.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| irispath_converters::run::fuzzing::run_toml(data));
