//! Internal simulator throughput: wheel-steps per second for the reference batch (32 bodies on
//! `very_rough` terrain, `prrt::sim::reference`), 4WB and 6WRB, on 1 and 2 threads (2 also
//! pinned, `prrt::pool`), with the widest lane loops the CPU has (one thread also with AVX2's,
//! where the CPU has wider: `prrt::sim::stages::simd`); and half the batch on one thread,
//! which is one thread's shard of the two-thread run without the host's share: the whole batch
//! over the half batch on one thread is the most two threads can give (docs/BENCHMARKS.md).
//! And one body fewer than the half batch: a batch that is not a whole number of blocks,
//! stored padded to whole blocks (`prrt::sim::lanes::BLOCK`), should cost what the half batch
//! costs.
//! `prrt bench --only threads` measures the same runs interleaved.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use prrt::scenario::load_vehicle;
use prrt::sim::BatchRunner;
use prrt::sim::reference::{BODIES, ReferenceBatch, STEPS, command};
use prrt::sim::stages::simd::{self, Simd};
use std::path::Path;

fn throughput(c: &mut Criterion) {
    let mut group = c.benchmark_group("internal simulator");
    let widest = simd::available();
    for name in ["4wb", "6wrb"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/vehicles/{name}.ron"));
        let b = ReferenceBatch::new(&load_vehicle(&path).unwrap()).expect("a start every body survives");
        group.throughput(Throughput::Elements(b.wheel_steps(BODIES)));
        // The widest lane loops the CPU has, and one thread at AVX2's for the ratio.
        let rows = [
            (1, false, widest),
            (1, false, Simd::Avx2),
            (2, false, widest),
            (2, true, widest),
        ];
        for (threads, pinned, level) in rows.into_iter().filter(|r| r.2 <= widest) {
            let pool = prrt::pool::build(threads, pinned).unwrap();
            let mut runner = BatchRunner::new(b.model.clone());
            let kind = if pinned { ", pinned" } else { "" };
            let lanes = if level < widest {
                format!(", {}", level.name())
            } else {
                String::new()
            };
            simd::limit(level);
            group.bench_function(
                format!("{name} batch {BODIES} x {STEPS} steps, {threads} thread(s){kind}{lanes}"),
                |t| t.iter(|| pool.install(|| runner.run(&b.starts, &b.frictions, command(), STEPS, None))),
            );
            simd::limit(widest);
        }
        let half = BODIES / 2;
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let mut runner = BatchRunner::new(b.model.clone());
        for n in [half, half - 1] {
            group.throughput(Throughput::Elements(b.wheel_steps(n)));
            let what = if n == half { "half batch" } else { "batch" };
            group.bench_function(format!("{name} {what} {n} x {STEPS} steps, 1 thread"), |t| {
                t.iter(|| pool.install(|| runner.run(&b.starts[..n], &b.frictions[..n], command(), STEPS, None)))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, throughput);
criterion_main!(benches);
