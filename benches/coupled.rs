//! Criterion benchmark of one coupled step of the default scene (`cases/demos/default.ron`:
//! hydraulic fracturing of a fully jointed block with leak-off and a natural fracture), after
//! 2 500 steps, when the fracture is growing: the whole step, and the share of each module in it
//! (from the step's own wall-time profile, printed beside criterion's median).
//!
//! Run: `cargo bench --bench coupled`.

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn coupled(c: &mut Criterion) {
    let (_, mut model) =
        hfdem::run::prepare(hfdem::DEFAULT_SCENE, Path::new("default.ron")).expect("default scene");
    for _ in 0..2500 {
        model.step();
    }
    let mut g = c.benchmark_group("coupled");
    g.sample_size(20);
    g.throughput(Throughput::Elements(model.tets.len() as u64));
    model.profile = Default::default();
    g.bench_function("default_scene_step", |b| b.iter(|| model.step()));
    g.finish();
    println!(
        "default scene step profile over {:.2} s of benchmark steps: {}",
        model.profile.shares().0,
        model.profile.shares_line(1)
    );
}

criterion_group!(benches, coupled);
criterion_main!(benches);
