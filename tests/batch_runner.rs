//! The batch runner's contract beyond the physics: each shard's times are reported, a short
//! list of response terms means the vehicle's for the rest (on every shard), a friction
//! list of the wrong length is refused rather than silently dropping bodies, a burst of
//! steps is the same bits as as many single steps, and a body's path is the same bits in a
//! batch of any size (a whole number of blocks or not), growing or shrinking.

use prrt::control::DriveCommand;
use prrt::scenario::load_vehicle;
use prrt::sim::reference::{BODIES, ReferenceBatch, STEPS, command};
use prrt::sim::{BatchResult, BatchRunner, BodyState, SimWorld};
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
    // On three workers an equal cut (11 + 11 + 10) would leave a padded block in every shard:
    // the runner cuts whole blocks instead.
    let mut three = BatchRunner::new(b.model.clone());
    let cut = on_threads(3, || three.run(&b.starts, &b.frictions, command(), STEPS, None));
    assert_eq!(cut, two, "the cut changes no bits");
    let bodies: Vec<usize> = three.last_shards().iter().map(|s| s.bodies).collect();
    assert_eq!(bodies, [16, 16]);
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

/// The reference bodies, and two more that drive off the 20 m map within the run, so that
/// bodies fail inside a burst too.
fn starts_with_failures(b: &ReferenceBatch) -> (Vec<BodyState>, Vec<f64>) {
    let mut starts = b.starts.clone();
    starts.extend([
        BodyState::at_rest(&b.model, 19.6, 10.0, 0.0),
        BodyState::at_rest(&b.model, 10.0, 19.7, std::f64::consts::FRAC_PI_2),
    ]);
    let mut frictions = b.frictions.clone();
    frictions.extend([0.6, 0.8]);
    (starts, frictions)
}

/// Every body's state, to the bit (`{:?}` tells -0.0 from 0.0 and shows every digit).
fn bits(w: &SimWorld) -> Vec<String> {
    w.states().iter().map(|s| format!("{s:?}")).collect()
}

#[test]
fn a_burst_of_steps_is_the_same_bits_as_single_steps() {
    for name in ["4wb", "6wrb", "atrv_jr"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/vehicles/{name}.ron"));
        let b = ReferenceBatch::new(&load_vehicle(&path).unwrap()).expect("a start every body survives");
        let (starts, frictions) = starts_with_failures(&b);
        let turn = DriveCommand {
            v: 0.4,
            curvature: -0.3,
        };
        let mut single = SimWorld::new(b.model.clone());
        single.load(&starts, &frictions, command());
        let mut burst = SimWorld::new(b.model.clone());
        burst.load(&starts, &frictions, command());
        // A new command for one body between bursts, and bursts of uneven lengths.
        for (k, steps) in [1, 56, 143].into_iter().enumerate() {
            if k == 2 {
                single.command_body(3, turn);
                burst.command_body(3, turn);
            }
            for _ in 0..steps {
                single.step();
            }
            burst.advance(steps);
            assert_eq!(bits(&single), bits(&burst), "{name}, burst {k}");
        }
        let failed = burst.states().iter().filter(|s| s.health.failure.is_some()).count();
        assert_eq!(failed, 2, "{name}: the two bodies at the edge leave the map");
        assert_eq!(burst.states()[0].health.steps, 200, "{name}");

        // The runner's bursts end where it records a pose, and at the end of the run.
        let mut runner = BatchRunner::new(b.model.clone());
        let run = on_threads(1, || runner.run(&starts, &frictions, command(), 200, Some(7)));
        let mut stepped = SimWorld::new(b.model.clone());
        stepped.load(&starts, &frictions, command());
        let mut paths = vec![Vec::new(); starts.len()];
        for k in 1..=200u64 {
            stepped.step();
            if k % 7 == 0 || k == 200 {
                for (i, p) in paths.iter_mut().enumerate() {
                    p.push(stepped.pose(i));
                }
            }
        }
        assert_eq!(format!("{:?}", run.paths), format!("{paths:?}"), "{name}");
        assert_eq!(run.paths[0].len(), 200 / 7 + 1);
        assert_eq!(format!("{:?}", run.states), format!("{:?}", stepped.states()), "{name}");
    }
}

/// A batch whose size is not a whole number of blocks is stored with padding lanes in its last
/// block (`lanes::BLOCK`): they must change no body's bits, never be counted or returned, and not
/// keep a batch of failed bodies running.
#[test]
fn a_bodys_path_is_the_same_bits_in_a_batch_of_any_size() {
    for name in ["4wb", "6wrb"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/vehicles/{name}.ron"));
        let b = ReferenceBatch::new(&load_vehicle(&path).unwrap()).expect("a start every body survives");
        let (mut starts, mut frictions) = starts_with_failures(&b);
        // Spread the failing bodies through the batch: one of them ends the windows below.
        starts.rotate_right(9);
        frictions.rotate_right(9);
        let alone: Vec<String> = (0..starts.len())
            .map(|i| {
                let mut w = SimWorld::new(b.model.clone());
                w.load(&starts[i..=i], &frictions[i..=i], command());
                w.advance(200);
                bits(&w)[0].clone()
            })
            .collect();
        let mut w = SimWorld::new(b.model.clone());
        // Growing, then shrinking: the blocks a smaller batch leaves idle must not change it.
        for n in (2..=17).chain([starts.len(), 12, 5]) {
            // A window ending on the second failing body (the 9th), and one ending on a survivor.
            for from in [9 - n.min(9), starts.len() - n] {
                w.load(&starts[from..from + n], &frictions[from..from + n], command());
                w.advance(200);
                assert_eq!(w.len(), n, "{name}: {n} bodies");
                assert_eq!(bits(&w), alone[from..from + n], "{name}: {n} bodies from {from}");
            }
        }
        // A batch of bodies that all fail is over, whatever its padding holds.
        let edge = &starts[7..9];
        assert!(edge.iter().all(|s| s.rigid.p.x > 19.0 || s.rigid.p.y > 19.0), "{name}");
        let mut runner = BatchRunner::new(b.model.clone());
        let done = on_threads(1, || runner.run(edge, &frictions[7..9], command(), 2000, None));
        assert!(done.states.iter().all(|s| s.health.failure.is_some()), "{name}");
        // The clock tells how far the batch ran: it stops at the first look after the last failure.
        let end = 2000.0 * b.model.config.step;
        assert!(done.states.iter().all(|s| s.t < end / 2.0), "{name}: stopped early");
    }
}
