//! # hfdem-contact — broad- and narrow-phase contact (not yet built)
//!
//! This crate will own contact between fragments that separate and meet elsewhere (DESIGN §3.3):
//! a parry3d BVH broad phase over inflated bounding boxes, redone only when accumulated motion
//! exceeds the buffer, a narrow phase with parry3d geometric queries or Munjiza's potential
//! contact, penalty normal forces and Coulomb friction with a tangential penalty.
//!
//! It will not own the small-sliding contact of broken joints, which keeps the joint's face pairing
//! (`hfdem-joint`). Nothing is implemented yet: see the project's contact issue.
