//! Gmsh `.msh` files, every version and encoding (see `hfdem::fuzzing::gmsh`).
#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| hfdem::fuzzing::gmsh(data));
