//! The batch runner's contract beyond the physics: each shard's times are reported, a short
//! list of response terms means the vehicle's for the rest (on every shard), and a friction
//! list of the wrong length is refused rather than silently dropping bodies.

use prrt::scenario::load_vehicle;
use prrt::sim::reference::{BODIES, ReferenceBatch, STEPS, command};
use prrt::sim::{BatchResult, BatchRunner};
use prrt::vehicle::Response;
use std::path::Path;

fn batch() -> ReferenceBatch {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vehicles/4wb.ron");
    ReferenceBatch::new(&load_vehicle(&path).unwrap()).expect("a start every body survives")
}

fn on_threads<R: Send>(threads: usize, f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn each_shard_reports_its_bodies_worker_and_times() {
    let b = batch();
    let mut runner = BatchRunner::new(b.model.clone());
    let two = on_threads(2, || runner.run(&b.starts, &b.frictions, command(), STEPS, None));
    let shards = runner.last_shards().to_vec();
    assert_eq!(
        shards.iter().map(|s| s.bodies).collect::<Vec<_>>(),
        [BODIES / 2, BODIES / 2]
    );
    for s in &shards {
        assert!(s.worker.is_some_and(|w| w < 2), "{s:?}");
        assert!(s.cpu_seconds > 0.0, "{s:?}");
        // A thread is on a CPU at most as long as the wall clock runs (1 ms for the clocks' grain).
        assert!(s.cpu_seconds <= s.wall_seconds + 1e-3, "{s:?}");
    }
    let mut single = BatchRunner::new(b.model.clone());
    assert_eq!(
        two,
        on_threads(1, || single.run(&b.starts, &b.frictions, command(), STEPS, None))
    );
    assert_eq!(single.last_shards().len(), 1);
    assert_eq!(single.last_shards()[0].bodies, BODIES);
}

#[test]
fn bodies_past_the_end_of_the_responses_get_the_vehicles_on_every_shard() {
    let b = batch();
    let own = b.model.vehicle.response;
    let other = Response {
        rolling_resistance: 0.05,
        speed_gain: 0.9,
        ..own
    };
    let run = |responses: &[Response]| -> BatchResult {
        let mut runner = BatchRunner::new(b.model.clone());
        on_threads(2, || {
            runner.run_drawn(&b.starts, &b.frictions, responses, command(), STEPS, None)
        })
    };
    // 5 stop inside the first shard, 20 inside the second.
    for given in [5, 20] {
        let mut full = vec![other; given];
        full.resize(BODIES, own);
        let short = run(&full[..given]);
        assert_eq!(short, run(&full), "{given} responses");
        assert_ne!(short, run(&[]), "{given} responses: the given terms count");
    }
}

#[test]
#[should_panic(expected = "one friction per state")]
fn a_friction_list_of_the_wrong_length_is_refused() {
    let b = batch();
    BatchRunner::new(b.model.clone()).run(&b.starts, &b.frictions[..10], command(), STEPS, None);
}
