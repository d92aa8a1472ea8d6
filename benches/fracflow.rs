//! Criterion benchmarks of the fracture flow on a flat network of 2·n² triangles (a square of
//! n × n cells, each split in two; a = 0.1 mm water, held at 1 MPa on one edge): one explicit
//! substep, one implicit step (assembly, active set, sparse Cholesky), and growing the network face
//! by face from nothing (the cost per new face). Throughput in faces.
//!
//! Run: `cargo bench --bench fracflow`.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use hfdem::fracflow::{FaceGeometry, FlowParams, FractureFlow};

/// The triangles (vertex ids) and vertex positions of an n × n square of unit side.
fn square(n: usize) -> (Vec<[u32; 3]>, Vec<[f64; 3]>) {
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut x = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            x.push([i as f64 / n as f64, j as f64 / n as f64, 0.0]);
        }
    }
    let mut t = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (t, x)
}

fn network(t: &[[u32; 3]], x: &[[f64; 3]]) -> FractureFlow {
    let mut f = FractureFlow::new(FlowParams::water()).expect("params");
    for (k, tri) in t.iter().enumerate() {
        f.add_face(
            k as u32,
            *tri,
            FaceGeometry {
                corners: tri.map(|v| x[v as usize]),
                aperture: [1e-4; 3],
                pressed: [0.0; 3],
            },
        );
    }
    f
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("fracflow");
    g.sample_size(10);
    for n in [100usize, 300] {
        let (t, x) = square(n);
        let faces = t.len() as u64;
        g.throughput(Throughput::Elements(faces));
        let mut f = network(&t, &x);
        f.fill(0.0);
        let edge: Vec<u32> = (0..=n as u32).map(|j| j * (n as u32 + 1)).collect();
        f.hold(&edge, 1e6);
        let dt = f.stable_step();
        g.bench_function(format!("explicit_substep_{faces}_faces"), |b| {
            b.iter(|| f.advance_explicit(dt, 1.0))
        });
        g.bench_function(format!("implicit_step_{faces}_faces"), |b| {
            b.iter(|| f.step_implicit(1e-3).expect("solve"))
        });
        g.bench_function(format!("grow_{faces}_faces"), |b| {
            b.iter_batched(|| (), |_| network(&t, &x), BatchSize::LargeInput)
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
