#![no_main]
//! See irispath_ingest::fuzzing::db3.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| irispath_ingest::fuzzing::db3(data));
