//! # hfdem-porous — Darcy seepage in the rock matrix (not yet built)
//!
//! This crate will own 3D Darcy flow in the tetrahedra (DESIGN §3.4): P1 finite elements on the
//! geometric vertices with lumped storage S = φ/K_f + (α−φ)/K_s, full anisotropic permeability per
//! region, an explicit update with its own stable step and an implicit backward-Euler solve with
//! faer's sparse Cholesky, pressure and flux boundary conditions, and the Biot terms exchanged with
//! the solid (pore pressure on the tetrahedra, volumetric strain rate as a source).
//!
//! It will not own fracture flow (`hfdem-fracflow`) or the sequencing with the solid
//! (`hfdem-coupling`). Nothing is implemented yet: see the project's porous-seepage issue.
