//! # hfdem-fracflow — cubic-law flow in the fracture network (not yet built)
//!
//! This crate will own fluid flow in broken joints (DESIGN §3.5): the fracture network as it grows,
//! hydraulic apertures, the cubic law q = −(a³/12μ)∇p on the joint triangles, compressible storage,
//! fluid lag and cavitation, rate- or pressure-controlled injection, leak-off to the matrix, and
//! the pressure loads on the crack faces.
//!
//! It will not own matrix flow (`hfdem-porous`) or the joint law (`hfdem-joint`). Nothing is
//! implemented yet: see the project's fracture-seepage issue.
