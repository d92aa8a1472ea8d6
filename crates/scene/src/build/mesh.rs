//! The mesh of a scene: a Gmsh file, a box or several boxes from the generator; the faces and
//! vertices of its named surfaces and box faces.

use std::path::Path;

use hfdem_mesh::generate::{BoxSpec, Focus, Grading, Layer, box_mesh};
use hfdem_mesh::{TetMesh, Topology};

use super::{BOX_FACES, invalid};
use crate::{BYTES_PER_ELEMENT, GradingSpec, Limits, MeshSource, Scene, SceneError};

/// The surfaces a condition may name: the mesh's own, then the box faces.
pub(super) fn known_surfaces(mesh: &TetMesh) -> Vec<String> {
    let mut names: Vec<String> = mesh.surfaces.clone();
    names.extend(BOX_FACES.iter().map(|s| s.to_string()));
    names.dedup();
    names
}

/// Loads or generates the mesh of a scene; a mesh file is relative to the scene file's folder.
/// A generated mesh is refused before it is made, and a file's after it is read, where it passes
/// `limits.max_elements`.
pub fn load_mesh(
    scene: &Scene,
    text: &str,
    path: &Path,
    limits: &Limits,
) -> Result<TetMesh, SceneError> {
    let mesh_err = |source| SceneError::Mesh {
        path: path.to_path_buf(),
        source,
    };
    let too_many = |n: u64| {
        invalid(
            path,
            text,
            "mesh",
            format!(
                "the mesh has {n} tetrahedra, more than this machine's limit of {} (its memory at about {} kB a tetrahedron): use fewer cells or a coarser mesh, or raise the limit with --max-elements",
                limits.max_elements,
                BYTES_PER_ELEMENT / 1024
            ),
        )
    };
    let box_tets = |b: &crate::BoxMesh| 6 * b.cells.iter().map(|&n| n as u64).product::<u64>();
    match &scene.mesh {
        MeshSource::File { path: file } => {
            let base = path.parent().unwrap_or(Path::new("."));
            let full = base.join(file);
            if !full.exists() {
                return Err(invalid(
                    path,
                    text,
                    "mesh.path",
                    format!("mesh file {} does not exist", full.display()),
                ));
            }
            let mesh = hfdem_mesh::gmsh::read_msh(&full).map_err(mesh_err)?;
            if mesh.tets.len() as u64 > limits.max_elements {
                return Err(too_many(mesh.tets.len() as u64));
            }
            Ok(mesh)
        }
        MeshSource::Boxes(list) => {
            if list.is_empty() {
                return Err(invalid(
                    path,
                    text,
                    "mesh",
                    "`Boxes` needs at least one box".into(),
                ));
            }
            let n: u64 = list.iter().map(box_tets).sum();
            if n > limits.max_elements {
                return Err(too_many(n));
            }
            let mut parts: Vec<(String, TetMesh)> = Vec::with_capacity(list.len());
            for (i, b) in list.iter().enumerate() {
                let name = b.name.clone().unwrap_or_else(|| format!("box{i}"));
                if parts.iter().any(|(n, _)| *n == name) {
                    return Err(invalid(
                        path,
                        text,
                        &format!("mesh[{i}].name"),
                        format!(
                            "two boxes are named {name:?}: each box of `Boxes` needs its own name"
                        ),
                    ));
                }
                parts.push((name, generate_box(b).map_err(mesh_err)?));
            }
            Ok(hfdem_mesh::generate::merge(parts))
        }
        MeshSource::Box(b) => {
            if box_tets(b) > limits.max_elements {
                return Err(too_many(box_tets(b)));
            }
            generate_box(b).map_err(mesh_err)
        }
    }
}

/// The box generator's mesh of one `Box`.
fn generate_box(b: &crate::BoxMesh) -> Result<TetMesh, hfdem_mesh::MeshError> {
    let grading = b.grading.as_ref().map(|g| match g {
        GradingSpec::Plane { axis, at, ratio } => Grading {
            focus: Focus::Plane {
                axis: axis.index(),
                at: *at,
            },
            ratio: ratio.0,
        },
        GradingSpec::Disc {
            axis,
            center,
            radius,
            ratio,
        } => Grading {
            focus: Focus::Disc {
                axis: axis.index(),
                center: *center,
                radius: radius.0,
            },
            ratio: ratio.0,
        },
    });
    let layer = b.layer.as_ref().map(|l| Layer {
        axis: l.axis.index(),
        at: l.at,
        names: [l.below.clone(), l.above.clone()],
    });
    box_mesh(&BoxSpec {
        min: b.min,
        max: b.max,
        cells: b.cells,
        jitter: b.jitter.0,
        seed: b.seed,
        grading,
        layer,
    })
}

/// Outward-oriented boundary triangles of the surface `name`: a named mesh surface, or else a face
/// of the bounding box.
pub(super) fn surface_faces(mesh: &TetMesh, topo: &Topology, name: &str) -> Option<Vec<[u32; 3]>> {
    if let Some(s) = mesh.surface_index(name) {
        let faces = mesh
            .faces
            .iter()
            .filter(|f| f.surface == s)
            .filter_map(|f| {
                let g = topo.face_of(f.vertices)?;
                Some(Topology::oriented_face(mesh, g.tet.0, g.tet.1))
            })
            .collect();
        return Some(faces);
    }
    let k = BOX_FACES.iter().position(|f| *f == name)?;
    let (axis, max_side) = (k / 2, k % 2 == 1);
    let (lo, hi) = mesh.bounding_box();
    let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
    let plane = if max_side { hi[axis] } else { lo[axis] };
    let tol = 1e-9 * extent;
    Some(
        topo.boundary_faces()
            .filter(|f| {
                f.vertices
                    .iter()
                    .all(|&v| (mesh.vertices[v as usize][axis] - plane).abs() <= tol)
            })
            .map(|f| Topology::oriented_face(mesh, f.tet.0, f.tet.1))
            .collect(),
    )
}

/// The mesh vertices of a named surface (internal or boundary) or of a box face.
pub(super) fn surface_vertices(mesh: &TetMesh, topo: &Topology, name: &str) -> Option<Vec<u32>> {
    let mut v: Vec<u32> = match mesh.surface_index(name) {
        Some(s) => mesh
            .faces
            .iter()
            .filter(|f| f.surface == s)
            .flat_map(|f| f.vertices)
            .collect(),
        None => surface_faces(mesh, topo, name)?
            .into_iter()
            .flatten()
            .collect(),
    };
    v.sort_unstable();
    v.dedup();
    Some(v)
}
