//! Criterion benchmarks of the mechanical hot path on a ≈100k-tetrahedron jittered box:
//! the tetrahedron force kernel alone and one whole explicit step (forces, loads, integration),
//! then the same box fully jointed (a joint on every internal face): the joint pass alone and one
//! whole step with joints. Throughput is reported in elements: tetrahedron-steps per second, and
//! joint-steps per second for the joint pass.
//!
//! Run: `cargo bench --bench mech`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hfdem::coupling::{JointsConfig, MechanicsConfig, Model, ModelConfig};
use hfdem::joint::JointLaw;
use hfdem::mech::{Amplitude, Constraint, Damping, Material};
use hfdem::mesh::generate::{BoxSpec, box_mesh};

fn model() -> Model {
    build(false)
}

fn build(jointed: bool) -> Model {
    let mesh = box_mesh(&BoxSpec {
        max: [1.0, 1.0, 0.65],
        cells: [30, 30, 19],
        jitter: 0.25,
        ..BoxSpec::default()
    })
    .expect("mesh");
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
        law: JointLaw::new(200e9, 5e6, 10e6, 0.5, 100.0, 500.0, 0.45).expect("law"),
        pre_existing: Vec::new(),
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
    let mut m = build(true);
    for _ in 0..10 {
        m.step();
    }
    let n = m.tets.len() as u64;
    let joints = m.joints.as_ref().map_or(0, |j| j.len()) as u64;
    let mut g = c.benchmark_group("jointed");
    g.sample_size(10);
    g.throughput(Throughput::Elements(joints));
    let x = m.state.position.clone();
    let mut f = vec![[0.0; 3]; x.len()];
    if let Some(set) = m.joints.as_mut() {
        g.bench_function(format!("joint_forces_{joints}"), |b| {
            b.iter(|| set.add_forces(&x, &mut f, 0.0))
        });
    }
    g.throughput(Throughput::Elements(n));
    g.bench_function(format!("step_{n}_tets_{joints}_joints"), |b| {
        b.iter(|| m.step())
    });
    g.finish();
}

criterion_group!(benches, bench, bench_jointed);
criterion_main!(benches);
