//! The entry points of the fuzz targets (`fuzz/`, cargo-fuzz with libFuzzer), shared with the test
//! that replays their corpus in CI (`tests/fuzz_corpus.rs`): whatever the bytes, the parsers
//! return a value or an error and never panic, hang or allocate without bound.

use std::path::Path;

/// The largest scene the scene target goes on to build (hexahedral cells of its boxes): building
/// is where the mesh, the joints and the fluid networks are made, and a fuzzer needs each input to
/// take milliseconds.
pub const SCENE_BUILD_CELLS: usize = 512;

/// Parses `bytes` as a scene file and, when it parses and its boxes are small, builds it (mesh
/// files are not read: a scene naming one is only parsed).
pub fn scene(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let path = Path::new("fuzz.ron");
    let Ok(scene) = hfdem_scene::parse(text, path) else {
        return;
    };
    let cells = |b: &hfdem_scene::BoxMesh| {
        b.cells
            .iter()
            .try_fold(1usize, |n, &c| n.checked_mul(c.max(1)))
            .unwrap_or(usize::MAX)
    };
    let total = match &scene.mesh {
        hfdem_scene::MeshSource::File { .. } => return,
        hfdem_scene::MeshSource::Box(b) => cells(b),
        hfdem_scene::MeshSource::Boxes(bs) => bs
            .iter()
            .map(cells)
            .try_fold(0usize, |n, c| n.checked_add(c))
            .unwrap_or(usize::MAX),
    };
    if total <= SCENE_BUILD_CELLS
        && let Ok(built) = hfdem_scene::build(&scene, text, path)
    {
        let _ = hfdem_coupling::Model::new(built.mesh, built.config);
    }
}

/// Parses `bytes` as a Gmsh `.msh` file (any version, ASCII or binary).
pub fn gmsh(bytes: &[u8]) {
    let _ = hfdem_mesh::gmsh::parse_msh(bytes, Path::new("fuzz.msh"));
}

/// Steps a model restored from a checkpoint takes in the checkpoint target: enough for every
/// module to read every array it restored once (joints, contact, both flows, the integrator).
pub const CHECKPOINT_STEPS: usize = 3;

/// Decodes `bytes` as the state of a checkpoint (the part after its header line; the target
/// writes a header that matches them, so that edits reach the decoder and the restore check
/// instead of the checksum) and, when the state is accepted, takes [`CHECKPOINT_STEPS`] steps
/// and the run's checks on it: a state the loader accepts must be one the step can take.
pub fn checkpoint(bytes: &[u8]) {
    let mut file = crate::checkpoint::header(bytes).into_bytes();
    file.extend_from_slice(bytes);
    let Ok((mut model, _progress)) =
        crate::checkpoint::decode(&file, Path::new("fuzz/checkpoint.ron"))
    else {
        return;
    };
    for _ in 0..CHECKPOINT_STEPS {
        model.step();
    }
    let _ = model.check();
}
