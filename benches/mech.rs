//! Criterion benchmarks of the mechanical hot path.
//!
//! - `mech`: a ≈100k-tetrahedron jittered box, no joints: the tetrahedron force kernel alone and
//!   one whole explicit step (forces, loads, integration).
//! - `step-jointed`: the performance targets' scene (docs/design.md §5): a box with a joint on every
//!   internal face, unbroken, no fluid, at ≈10⁴, ≈2·10⁵ and ≈10⁶ tetrahedra on two threads, and
//!   the ≈2·10⁵ box on one thread; one whole step each, and the joint pass alone at ≈2·10⁵.
//!   Ids read `t{threads}_tets{n}_joints{m}` (`cargo xtask bench` reads them back).
//!
//! - `mesh-order`: the ≈2·10⁵ fully jointed box in the generator's order, in a shuffled order,
//!   and shuffled then renumbered along the Hilbert curve: what the renumbering buys.
//!
//! Throughput is in tetrahedra (tetrahedron-steps per second), joints counted beside.
//! Run: `cargo bench --bench mech`, or `cargo xtask bench` for the results file.
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hfdem::coupling::{JointsConfig, MechanicsConfig, Model, ModelConfig};
use hfdem::joint::JointLawSpec;
use hfdem::mech::{Amplitude, Constraint, Damping, Material};
use hfdem::mesh::TetMesh;
use hfdem::mesh::generate::{BoxSpec, box_mesh};

fn model() -> Model {
    build([30, 30, 19], false)
}

/// A box of `cells` hexahedra (six tetrahedra each), 1 m wide, clamped below and pressed from
/// above, fully jointed when `jointed`.
fn build(cells: [usize; 3], jointed: bool) -> Model {
    build_from(box_of(cells), jointed)
}

/// The jittered box of `cells` hexahedra, 1 m wide.
fn box_of(cells: [usize; 3]) -> TetMesh {
    box_mesh(&BoxSpec {
        max: [1.0, 1.0, cells[2] as f64 / cells[0] as f64],
        cells,
        jitter: 0.25,
        ..BoxSpec::default()
    })
    .expect("mesh")
}

/// The mesh with its tetrahedra and vertices in a pseudo-random order (a fixed seed): what a
/// mesh written without regard to locality looks like to the step.
fn shuffled(mut mesh: TetMesh) -> TetMesh {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % n as u64) as usize
    };
    let mut perm = |n: usize| {
        let mut p: Vec<u32> = (0..n as u32).collect();
        for i in (1..n).rev() {
            p.swap(i, next(i + 1));
        }
        p
    };
    let tets = perm(mesh.tets.len());
    let verts = perm(mesh.vertices.len());
    mesh.permute(&tets, &verts);
    mesh
}

fn build_from(mesh: TetMesh, jointed: bool) -> Model {
    let rock = Material::new(2700.0, 20e9, 0.25).expect("material");
    let mut mech = MechanicsConfig::elastic(vec![rock; mesh.tets.len()]);
    mech.damping = Damping::Critical { fraction: 0.5 };
    let bottom = mesh.surface_index("zmin").expect("zmin");
    let top = mesh.surface_index("zmax").expect("zmax");
    mech.constraints = vec![
        Constraint {
            name: "zmin".into(),
            nodes: mesh.surface_vertices(bottom),
            axes: [true; 3],
            velocity: [0.0; 3],
            gradient: None,
            amplitude: Amplitude::Constant,
        },
        Constraint {
            name: "zmax".into(),
            nodes: mesh.surface_vertices(top),
            axes: [false, false, true],
            velocity: [0.0, 0.0, -0.01],
            gradient: None,
            amplitude: Amplitude::Constant,
        },
    ];
    let joints = jointed.then(|| JointsConfig {
        fracturable: vec![true],
        interfaces: false,
        law: JointLawSpec {
            penalty: 200e9,
            tensile_strength: 5e6,
            cohesion: 10e6,
            friction: 0.5,
            g_i: 100.0,
            g_ii: 500.0,
            residual_friction: 0.45,
        }
        .build()
        .expect("law"),
        region_laws: Vec::new(),
        pre_existing: Vec::new(),
        mirrors: Vec::new(),
    });
    Model::new(
        mesh,
        ModelConfig {
            mechanics: mech,
            joints,
            seepage: None,
            fracture: None,
            contact: hfdem::coupling::ContactMode::None,
        },
    )
    .expect("model")
}

fn bench(c: &mut Criterion) {
    let mut m = model();
    for _ in 0..10 {
        m.step();
    }
    let n = m.tets.len() as u64;
    let mut g = c.benchmark_group("mech");
    g.sample_size(20);
    g.throughput(Throughput::Elements(n));
    let x = m.state.position.clone();
    let mut f = vec![[0.0; 3]; x.len()];
    g.bench_function(format!("tet_forces_{n}"), |b| {
        b.iter(|| m.tets.add_forces(&x, &mut f))
    });
    g.bench_function(format!("step_{n}"), |b| b.iter(|| m.step()));
    g.finish();
}

fn bench_jointed(c: &mut Criterion) {
    let mut g = c.benchmark_group("step-jointed");
    g.sample_size(10);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let threads = rayon::current_num_threads();
    // what each model must move per step, for `cargo xtask bench` (bytes per tetrahedron-step)
    let mut layout = Vec::new();
    for cells in [[12, 12, 12], [32, 32, 32], [55, 55, 55]] {
        let mut m = build(cells, true);
        for _ in 0..10 {
            m.step();
        }
        let n = m.tets.len() as u64;
        let joints = m.joints.as_ref().map_or(0, |j| j.len()) as u64;
        layout.push(format!(
            "{{\"tets\": {n}, \"joints\": {joints}, \"nodes\": {}, \"step_bytes\": {}}}",
            m.state.len(),
            m.step_bytes()
        ));
        g.throughput(Throughput::Elements(n));
        g.bench_function(format!("t{threads}_tets{n}_joints{joints}"), |b| {
            b.iter(|| m.step())
        });
        if cells[0] == 32 {
            g.bench_function(format!("t1_tets{n}_joints{joints}"), |b| {
                b.iter(|| one.install(|| m.step()))
            });
            let x = m.state.position.clone();
            let mut f = vec![[0.0; 3]; x.len()];
            if let Some(set) = m.joints.as_mut() {
                g.throughput(Throughput::Elements(joints));
                g.bench_function(format!("joint-pass_t{threads}_joints{joints}"), |b| {
                    b.iter(|| set.add_forces(&x, &mut f, 0.0))
                });
                g.bench_function(format!("joint-pass_t1_joints{joints}"), |b| {
                    b.iter(|| one.install(|| set.add_forces(&x, &mut f, 0.0)))
                });
            }
        }
    }
    g.finish();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench");
    if std::fs::create_dir_all(&dir).is_ok() {
        let _ = std::fs::write(
            dir.join("layout.json"),
            format!("[{}]\n", layout.join(",\n ")),
        );
    }
}

fn bench_order(c: &mut Criterion) {
    let threads = rayon::current_num_threads();
    // the same ≈2·10⁵ box in three orders: the generator's (lexicographic), shuffled, and shuffled
    // then renumbered along the Hilbert curve (what a scene does to a mesh file)
    let mut g = c.benchmark_group("mesh-order");
    g.sample_size(10);
    let generator = box_of([32, 32, 32]);
    let mut hilbert = shuffled(generator.clone());
    hilbert.renumber_along_hilbert();
    for (name, mesh) in [
        ("generator", generator.clone()),
        ("shuffled", shuffled(generator)),
        ("hilbert", hilbert),
    ] {
        let mut m = build_from(mesh, true);
        for _ in 0..10 {
            m.step();
        }
        g.throughput(Throughput::Elements(m.tets.len() as u64));
        g.bench_function(format!("{name}_t{threads}"), |b| b.iter(|| m.step()));
    }
    g.finish();
}

criterion_group!(benches, bench, bench_jointed, bench_order);
criterion_main!(benches);
