//! Cost of the terrain queries every wheel makes every simulator step.

use criterion::{Criterion, criterion_group, criterion_main};
use prrt::terrain::generate::generate;
use std::hint::black_box;

fn queries(c: &mut Criterion) {
    let spec = prrt::sim::reference::terrain();
    let map = generate(&spec, 1);
    let pts: Vec<(f64, f64)> = (0..1024)
        .map(|k| ((k * 37 % 1999) as f64 * 0.01, (k * 53 % 1999) as f64 * 0.01))
        .collect();
    c.bench_function("height_and_gradient x1024 (very_rough 20 m at 5 cm)", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &(x, y) in &pts {
                let (h, gx, gy) = map.height_and_gradient(black_box(x), black_box(y));
                acc += h + gx + gy;
            }
            acc
        })
    });
    c.bench_function("generate very_rough 20 m at 5 cm", |b| {
        b.iter(|| generate(black_box(&spec), 1))
    });
}

criterion_group!(benches, queries);
criterion_main!(benches);
