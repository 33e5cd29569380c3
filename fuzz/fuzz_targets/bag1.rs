#![no_main]
//! See irispath_ingest::fuzzing::bag1.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| irispath_ingest::fuzzing::bag1(data));
