//! Checkpoint states: decoded under a matching header, checked, and stepped when accepted (see
//! `hfdem::fuzzing::checkpoint`).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| hfdem::fuzzing::checkpoint(data));
