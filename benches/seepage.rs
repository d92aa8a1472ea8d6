//! Criterion benchmarks of matrix seepage on a ≈100k-vertex jittered box (45³ cells, 97 336
//! vertices): one explicit step, the implicit factorisation (symbolic + numeric Cholesky) and one
//! implicit solve with the factor reused. Throughput in vertices.
//!
//! Run: `cargo bench --bench seepage`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hfdem::mesh::generate::{BoxSpec, box_mesh};
use hfdem::porous::{Medium, Seepage};

fn bench(c: &mut Criterion) {
    let mesh = box_mesh(&BoxSpec {
        cells: [45, 45, 45],
        jitter: 0.2,
        ..BoxSpec::default()
    })
    .expect("mesh");
    let media = vec![Medium::isotropic(1e-15, 1e-3, 1e-9).expect("medium"); mesh.tets.len()];
    let mut s = Seepage::new(&mesh.vertices, &mesh.tets, &media, None).expect("seepage");
    let held: Vec<u32> = (0..mesh.vertices.len() as u32)
        .filter(|&v| mesh.vertices[v as usize][0] == 0.0)
        .collect();
    s.set_pressure_boundary(&held, 1e6);
    let n = s.len() as u64;
    let mut g = c.benchmark_group("seepage");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n));
    let dt = s.stable_step();
    g.bench_function(format!("explicit_step_{n}"), |b| {
        b.iter(|| s.step_explicit(dt))
    });
    g.bench_function(format!("implicit_factor_{n}"), |b| {
        b.iter(|| s.prefactor(1.0).expect("factor"))
    });
    s.prefactor(1.0).expect("factor");
    g.bench_function(format!("implicit_solve_{n}"), |b| {
        b.iter(|| s.step_implicit(1.0).expect("solve"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
