//! Criterion benchmarks of contact detection against the number of candidate tetrahedra
//! (every tetrahedron of a box a candidate, every node a surface node: the worst case), 10⁴ to
//! 10⁶: the broad phase (parry3d BVH build + Verlet list) and the narrow phase (one force pass over
//! the list); and one step of the `fragments` verification scene against its contact pass alone
//! (the share of the step contact takes). Throughput in candidate tetrahedra.
//!
//! Run: `cargo bench --bench contact`.

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hfdem::contact::{ContactParams, ContactSet};
use hfdem::mesh::generate::{BoxSpec, box_mesh};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("contact");
    g.sample_size(10);
    for n in [12usize, 26, 55] {
        let mesh = box_mesh(&BoxSpec {
            cells: [n, n, n],
            jitter: 0.2,
            ..BoxSpec::default()
        })
        .expect("mesh");
        let tets = mesh.tets.len();
        // every face of every tetrahedron on the "surface"; no two tetrahedra share a node id
        // here, so nothing is excluded and every node is tested against its neighbours
        let mut nodes = Vec::with_capacity(4 * tets);
        let mut split = Vec::with_capacity(tets);
        let mut surface = Vec::with_capacity(4 * tets);
        for (t, q) in mesh.tets.iter().enumerate() {
            let base = nodes.len() as u32;
            nodes.extend(q.iter().map(|&v| mesh.vertices[v as usize]));
            let s = [base, base + 1, base + 2, base + 3];
            split.push(s);
            for f in hfdem::mesh::LOCAL_FACES {
                surface.push((f.map(|k| s[k]), t as u32));
            }
        }
        let node_vertex: Vec<u32> = mesh.tets.iter().flatten().copied().collect();
        let h = 1.0 / n as f64;
        let params = ContactParams {
            penalty: 1e12,
            friction: 0.5,
            buffer: 0.1 * h,
            normal_damping: 0.0,
        };
        let mut set = ContactSet::new(params, split, node_vertex).expect("contact");
        g.throughput(Throughput::Elements(tets as u64));
        g.bench_function(format!("broad_phase_{tets}_tets"), |b| {
            b.iter(|| set.rebuild(&nodes, &surface))
        });
        set.rebuild(&nodes, &surface);
        let v = vec![[0.0; 3]; nodes.len()];
        let mut f = vec![[0.0; 3]; nodes.len()];
        let mass = vec![1.0; nodes.len()];
        g.bench_function(format!("narrow_phase_{tets}_tets"), |b| {
            b.iter(|| set.add_forces(&nodes, &v, &mass, 1e-6, &mut f))
        });
    }
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/verification/fragments.ron");
    let text = std::fs::read_to_string(&file).expect("fragments.ron");
    let start = text.find("scene: Scene(").expect("scene") + "scene: ".len();
    let end = text.rfind(')').expect("end");
    let scene = text[start..end].trim().trim_end_matches(',');
    let (_, mut model) = hfdem::run::prepare(scene, &file).expect("fragments scene");
    for _ in 0..2000 {
        model.step(); // into contact
    }
    g.throughput(Throughput::Elements(model.tets.len() as u64));
    g.bench_function("fragments_step", |b| b.iter(|| model.step()));
    let (x, v) = (model.state.position.clone(), model.state.velocity.clone());
    let mass = model.state.mass.clone();
    let mut f = vec![[0.0; 3]; x.len()];
    let dt = model.dt();
    let set = model.contact.as_mut().expect("contact");
    g.bench_function("fragments_contact_pass", |b| {
        b.iter(|| set.add_forces(&x, &v, &mass, dt, &mut f))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
