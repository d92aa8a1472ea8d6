//! Scene files: parse, and build the small ones (see `hfdem::fuzzing::scene`).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| hfdem::fuzzing::scene(data));
