//! # hfdem-joint — the joint constitutive and fracture model (not yet built)
//!
//! This crate will own the zero-thickness 6-node joint elements that FDEM inserts between
//! tetrahedra (DESIGN §3.2): the kinematics of a joint (normal opening and slip at its Gauss
//! points), Munjiza's softening law with separate mode I and mode II fracture energies and
//! Mohr–Coulomb shear strength, irreversible damage, the break rule and the break events, and the
//! small-sliding contact of broken joints (penalty in compression, Coulomb friction).
//!
//! It will not own the FDEM split of the mesh (that is topology, in `hfdem-mesh`), general contact
//! between fragments (`hfdem-contact`) or fluid pressure on crack faces (`hfdem-fracflow`).
//! Nothing is implemented yet: see the project's joint issue.
