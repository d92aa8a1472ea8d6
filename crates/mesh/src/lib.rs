//! # hfdem-mesh — tetrahedral meshes for hfdem
//!
//! This crate owns the geometry and topology of the rock: a [`TetMesh`] of vertices and
//! positively oriented four-node tetrahedra, with region tags (materials) and tagged boundary
//! triangles (named surfaces for boundary conditions); its [`Topology`] (faces, face → tetrahedra,
//! boundary faces, vertex → tetrahedra); a Gmsh reader ([`gmsh::read_msh`]) for `.msh` 4.1 ASCII and
//! binary and 2.2 ASCII with physical groups by name; generators for structured, jittered and graded
//! boxes ([`generate`]); a [`quality`] report that names sliver elements; and renumbering for
//! memory locality along a Hilbert curve ([`TetMesh::renumber_along_hilbert`]).
//!
//! It also owns the FDEM split ([`fdem::split`]): fracturable regions get their own nodes per
//! tetrahedron and a paired 6-node joint on every internal face, a boundary plane of symmetry
//! ([`fdem::MirrorPlane`]) gets ghost nodes and a joint per face against the rock's mirror image,
//! and joints can be selected on a disc, a polygon or a named surface (pre-existing fractures); it
//! is pure topology.
//!
//! It does not own any physics: nodal state, materials and fields live in the physics crates, which
//! take a `TetMesh` (or plain slices of it) as input.
//!
//! Units: coordinates in metres.
//!
//! ```
//! use hfdem_mesh::{generate::{BoxSpec, box_mesh}, Topology};
//! let mesh = box_mesh(&BoxSpec { cells: [2, 2, 2], ..BoxSpec::default() }).unwrap();
//! assert_eq!(mesh.tets.len(), 2 * 2 * 2 * 6);
//! let topo = Topology::build(&mesh);
//! // a cube of 2x2x2 hexahedra, 2 triangles per square on the boundary
//! assert_eq!(topo.boundary_faces().count(), 6 * 4 * 2);
//! assert!((mesh.total_volume() - 1.0).abs() < 1e-12);
//! ```

pub mod fdem;
pub mod generate;
pub mod gmsh;
mod msh41;
mod order;
pub mod quality;
mod tetmesh;
mod topology;

pub use order::hilbert_index;
pub use tetmesh::{MeshError, TaggedFace, TetMesh, tet_volume};
pub use topology::{Face, LOCAL_FACES, Topology};
