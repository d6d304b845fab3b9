//! Physics of the internal simulator, checked against what the equations say must happen.

use prrt::control::DriveCommand;
use prrt::scenario::{SimulatorConfig, load_vehicle};
use prrt::sim::stages::simd::{self, Simd};
use prrt::sim::{BatchRunner, BodyState, Failure, SimModel, SimWorld};
use prrt::terrain::generate::{GeneratedTerrain, Layer, generate};
use prrt::terrain::{Heightmap, Terrain};
use prrt::vehicle::ControlLaw;
use std::path::Path;
use std::sync::Arc;

fn vehicle(name: &str) -> prrt::vehicle::VehicleSpec {
    load_vehicle(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/vehicles/{name}.ron"))).unwrap()
}

fn terrain(layers: Vec<Layer>, size: (f64, f64), origin: (f64, f64)) -> Heightmap {
    generate(
        &GeneratedTerrain {
            size,
            resolution: 0.05,
            origin,
            seed: Some(3),
            layers,
        },
        3,
    )
}

fn model(name: &str, map: Heightmap) -> Arc<SimModel> {
    Arc::new(SimModel::new(
        &vehicle(name),
        Arc::new(Terrain::new(map)),
        vec![],
        SimulatorConfig::default(),
    ))
}

/// Run one body from rest at (x, y, yaw) with friction `mu`; returns the states after each step.
fn drive(m: &Arc<SimModel>, start: (f64, f64, f64), mu: f64, cmd: DriveCommand, seconds: f64) -> Vec<BodyState> {
    let mut w = SimWorld::new(m.clone());
    w.load(&[BodyState::at_rest(m, start.0, start.1, start.2)], &[mu], cmd);
    let mut out = Vec::new();
    for _ in 0..m.steps_for(seconds) {
        w.step();
        out.push(w.state(0));
    }
    out
}

#[test]
fn straight_drive_covers_v_t_within_2_percent() {
    // The 6-wheel laws drive middle and rear wheels at the paper's 0.5 factor, which makes those
    // vehicles slower than v by design; with the factor scripted to 1 they must cover v*t too.
    let six_at_one = |name: &str| {
        let mut spec = vehicle(name);
        spec.control = match spec.control {
            ControlLaw::SixWheelBasic { .. } => ControlLaw::SixWheelBasic {
                middle_rear_speed_factor: 1.0,
            },
            ControlLaw::SixWheelRockerBogie {
                middle_steer_factor, ..
            } => ControlLaw::SixWheelRockerBogie {
                middle_rear_speed_factor: 1.0,
                middle_steer_factor,
            },
            other => other,
        };
        spec
    };
    for name in ["4wb", "atrv_jr", "6wb", "6wrb"] {
        let map = terrain(vec![], (30.0, 10.0), (-2.0, -5.0));
        let m = Arc::new(SimModel::new(
            &six_at_one(name),
            Arc::new(Terrain::new(map)),
            vec![],
            SimulatorConfig::default(),
        ));
        let (v, t) = (1.0, 5.0);
        let traj = drive(&m, (0.0, 0.0, 0.0), 1.0, DriveCommand { v, curvature: 0.0 }, t);
        let end = traj.last().unwrap();
        assert_eq!(end.health.failure, None);
        let d = end.rigid.p.x;
        assert!(
            (d - v * t).abs() / (v * t) < 0.02,
            "{name}: covered {d:.4} m, expected {:.4}",
            v * t
        );
        assert!(end.rigid.p.y.abs() < 0.01, "{name} drifted sideways {}", end.rigid.p.y);
    }
    // With the paper's factor the 6WB is slower, but still moves.
    let m = model("6wb", terrain(vec![], (30.0, 10.0), (-2.0, -5.0)));
    let d = drive(&m, (0.0, 0.0, 0.0), 1.0, DriveCommand { v: 1.0, curvature: 0.0 }, 5.0)
        .last()
        .unwrap()
        .rigid
        .p
        .x;
    assert!(d > 2.5 && d < 4.9, "6WB with factor 0.5 covered {d}");
}

#[test]
fn constant_curvature_traces_the_commanded_radius() {
    let m = model("4wb", terrain(vec![], (20.0, 20.0), (-10.0, -5.0)));
    let k = 0.2;
    let traj = drive(&m, (0.0, 0.0, 0.0), 1.0, DriveCommand { v: 1.0, curvature: k }, 12.0);
    assert_eq!(traj.last().unwrap().health.failure, None);
    // Fit a circle (Kasa least squares) to the body-centre path after the first second.
    let pts: Vec<(f64, f64)> = traj.iter().skip(200).map(|s| (s.rigid.p.x, s.rigid.p.y)).collect();
    let r = fit_circle_radius(&pts);
    // The body centre sits h ahead of the rear axle the ICR lies on: radius sqrt(R^2 + h^2).
    let want = (1.0 / (k * k) + 0.285f64.powi(2)).sqrt();
    assert!((r - want).abs() / want < 0.05, "radius {r:.4}, want {want:.4}");
}

fn fit_circle_radius(pts: &[(f64, f64)]) -> f64 {
    // Solve [x y 1] [a b c]^T = x^2 + y^2 in least squares; r^2 = c + (a^2 + b^2) / 4.
    let mut ata = [[0.0f64; 3]; 3];
    let mut atb = [0.0f64; 3];
    for &(x, y) in pts {
        let row = [x, y, 1.0];
        let rhs = x * x + y * y;
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * rhs;
        }
    }
    let sol = solve3(ata, atb);
    (sol[2] + (sol[0] * sol[0] + sol[1] * sol[1]) / 4.0).sqrt()
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let m = glam::DMat3::from_cols_array_2d(&a).transpose();
    (m.inverse() * glam::DVec3::from_array(b)).to_array()
}

#[test]
fn incline_progress_falls_with_friction_and_slides_back_below_tan_slope() {
    let slope = 15.0f64;
    let m = model(
        "4wb",
        terrain(
            vec![Layer::Incline {
                angle_deg: slope,
                direction_deg: 0.0,
            }],
            (20.0, 8.0),
            (-10.0, -4.0),
        ),
    );
    let tan = slope.to_radians().tan(); // 0.268
    let mut last = f64::INFINITY;
    for mu in [1.0, 0.6, 0.4, 0.3, 0.2, 0.1] {
        let traj = drive(&m, (0.0, 0.0, 0.0), mu, DriveCommand { v: 1.0, curvature: 0.0 }, 4.0);
        let progress = traj.last().unwrap().rigid.p.x;
        assert!(
            progress < last + 1e-9,
            "mu {mu}: progress {progress} did not fall below {last}"
        );
        if mu < tan {
            assert!(
                progress < -0.05,
                "mu {mu} < tan(slope) {tan:.3}: must slide back, got {progress}"
            );
        } else {
            assert!(progress > 0.5, "mu {mu} > tan(slope): must climb, got {progress}");
        }
        last = progress;
    }
}

#[test]
fn static_deflection_matches_m_g_over_k_n() {
    for name in ["4wb", "6wb", "6wrb", "atrv_jr"] {
        let spec = vehicle(name);
        let m = model(name, terrain(vec![], (6.0, 6.0), (-3.0, -3.0)));
        // Start 5 cm above the rest height so the springs really have to settle.
        let mut s = BodyState::at_rest(&m, 0.0, 0.0, 0.0);
        s.rigid.p.z += 0.05;
        let mut w = SimWorld::new(m.clone());
        w.load(&[s], &[0.8], DriveCommand { v: 0.0, curvature: 0.0 });
        for _ in 0..m.steps_for(4.0) {
            w.step();
        }
        let st = w.state(0);
        let n = spec.wheels.len();
        let mean: f64 = st.wheels[..n].iter().map(|w| w.compression).sum::<f64>() / n as f64;
        let want = spec.body.mass * 9.81 / (spec.suspension.stiffness * n as f64);
        assert!(
            (mean - want).abs() / want < 0.05,
            "{name}: deflection {mean:.5}, want {want:.5}"
        );
        assert!(st.rigid.v.length() < 1e-3, "{name} has not settled: {}", st.rigid.v);
    }
}

/// A rough terrain mirrored about y = 0.
fn symmetric_rough() -> Heightmap {
    let mut m = terrain(
        vec![Layer::Hills {
            amplitude: 0.15,
            wavelength: 2.0,
            octaves: 3,
            persistence: 0.5,
        }],
        (16.0, 12.0),
        (-4.0, -6.0),
    );
    for j in 0..m.ny / 2 {
        for i in 0..m.nx {
            let h = m.at(i, j);
            m.set(i, m.ny - 1 - j, h);
        }
    }
    m
}

#[test]
fn mirrored_runs_mirror() {
    let m = model("6wrb", symmetric_rough());
    let a = drive(
        &m,
        (0.0, 0.0, 0.0),
        0.7,
        DriveCommand {
            v: 1.0,
            curvature: 0.15,
        },
        4.0,
    );
    let b = drive(
        &m,
        (0.0, 0.0, 0.0),
        0.7,
        DriveCommand {
            v: 1.0,
            curvature: -0.15,
        },
        4.0,
    );
    for (sa, sb) in a.iter().zip(&b) {
        let (pa, pb) = (sa.pose(), sb.pose());
        assert!((pa[0] - pb[0]).abs() < 1e-6, "x {} vs {}", pa[0], pb[0]);
        assert!((pa[1] + pb[1]).abs() < 1e-6, "y {} vs {}", pa[1], pb[1]);
        assert!((pa[2] - pb[2]).abs() < 1e-6);
        assert!((pa[3] + pb[3]).abs() < 1e-6, "yaw {} vs {} at t {}", pa[3], pb[3], sa.t);
        assert!((pa[4] - pb[4]).abs() < 1e-6, "pitch");
        assert!((pa[5] + pb[5]).abs() < 1e-6, "roll");
    }
    assert!(
        a.last().unwrap().rigid.p.y > 0.2,
        "the left turn must turn left: {}",
        a.last().unwrap().rigid.p.y
    );
}

#[test]
fn same_seed_same_trajectories_whatever_the_threads() {
    use rand::SeedableRng;
    let m = model("4wb", terrain(vec![Layer::VeryRough], (16.0, 12.0), (-2.0, -6.0)));
    let prior = prrt::prior::Prior::Uniform { lo: 0.3, hi: 0.9 };
    let run = |threads: usize| {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(42);
        let mus: Vec<f64> = (0..16).map(|_| prior.sample(&mut rng)).collect();
        let starts = vec![BodyState::at_rest(&m, 0.0, 0.0, 0.0); 16];
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            BatchRunner::new(m.clone()).run(
                &starts,
                &mus,
                DriveCommand {
                    v: 1.39,
                    curvature: 0.05,
                },
                400,
                Some(10),
            )
        })
    };
    let one = run(1);
    assert_eq!(one, run(1));
    assert_eq!(one, run(2));
    // Different frictions really give different outcomes.
    assert!(
        one.states
            .iter()
            .any(|s| (s.rigid.p - one.states[0].rigid.p).length() > 1e-3)
    );
    assert_eq!(one.paths.len(), 16);
    assert_eq!(one.paths[0].len(), 40);
}

/// A batch is columns over its bodies, and the lane loops have an AVX2 copy taken when the CPU
/// has AVX2: a body's path must not depend on its neighbours in the columns, on their terms, on
/// neighbours that failed (frozen lanes), or on which copy ran.
#[test]
fn a_body_moves_the_same_alone_in_any_batch_and_in_either_copy() {
    let cmd = DriveCommand { v: 1.0, curvature: 0.2 };
    for name in ["4wb", "6wrb"] {
        let m = model(name, terrain(vec![Layer::VeryRough], (16.0, 12.0), (-2.0, -6.0)));
        let here = BodyState::at_rest(&m, 0.0, 0.0, 0.3);
        let alone = BatchRunner::new(m.clone()).run(&[here], &[0.6], cmd, 300, Some(7));
        // Neighbours at the map edge (out of map within steps), on ice, with other terms.
        let edge = BodyState::at_rest(&m, 13.9, 0.0, 0.0);
        let mut starts = vec![edge, BodyState::at_rest(&m, 2.0, 1.0, -1.0), here, edge, here];
        starts.extend((0..6).map(|k| BodyState::at_rest(&m, 0.5 * k as f64, -1.0, 0.2 * k as f64)));
        // Dropped in spinning at 60 rad/s: its first turns are too large for the series sine,
        // so its lane takes libm's, between lanes that take the series.
        let mut spinning = BodyState::at_rest(&m, 4.0, 2.0, 0.0);
        spinning.rigid.w = glam::DVec3::new(0.0, 0.0, 60.0);
        starts.push(spinning);
        let mus = [0.9, 0.0, 0.6, 0.4, 0.2, 0.3, 0.35, 0.4, 0.5, 0.7, 0.8, 0.6];
        let other = prrt::vehicle::Response {
            rolling_resistance: 0.05,
            speed_gain: 0.9,
            ..m.vehicle.response
        };
        let responses: Vec<_> = (0..12)
            .map(|k| if k == 2 || k == 11 { m.vehicle.response } else { other })
            .collect();
        let run = |level: Simd| {
            simd::limit(level);
            let out = BatchRunner::new(m.clone()).run_drawn(&starts, &mus, &responses, cmd, 300, Some(7));
            simd::limit(Simd::Avx512);
            out
        };
        // Every copy this CPU has against the baseline (a level it lacks runs its widest).
        let baseline = run(Simd::Baseline);
        for level in Simd::ALL.into_iter().filter(|&l| l <= simd::available()) {
            assert_eq!(
                run(level),
                baseline,
                "{name}: the {} copy differs from the baseline",
                level.name()
            );
        }
        let batch = baseline;
        assert_eq!(
            (&batch.states[2], &batch.paths[2]),
            (&alone.states[0], &alone.paths[0]),
            "{name}"
        );
        let spun = BatchRunner::new(m.clone()).run(&[spinning], &[0.6], cmd, 300, Some(7));
        assert_eq!(
            (&batch.states[11], &batch.paths[11]),
            (&spun.states[0], &spun.paths[0]),
            "{name}: the spinning body"
        );
        // Its yaw after the first 7 steps: on average more than the series' bound per step.
        let yaw = spun.paths[0][0][3];
        let bound = 7.0 * 2.0 * prrt::sim::physics::SMALL_ANGLE;
        assert!(yaw > bound && yaw < std::f64::consts::PI, "{name}: yaw {yaw}");
        assert_eq!(batch.states[0].health.failure, Some(Failure::OutOfMap), "{name}");
        assert_ne!(
            batch.states[4], alone.states[0],
            "{name}: the body's own terms do count"
        );
    }
}

/// Fraction of steps (after settling) in which every wheel carries load.
fn all_wheels_loaded(traj: &[BodyState]) -> f64 {
    let settled = &traj[40..];
    settled.iter().filter(|s| s.wheels.iter().all(|w| w.load > 0.0)).count() as f64 / settled.len() as f64
}

/// Mean over steps of the lightest wheel's share of the mean load (1 = perfectly shared).
fn load_sharing(traj: &[BodyState]) -> f64 {
    let settled = &traj[40..];
    settled
        .iter()
        .map(|s| {
            let mean = s.wheels.iter().map(|w| w.load).sum::<f64>() / 6.0;
            s.wheels.iter().map(|w| w.load).fold(f64::INFINITY, f64::min) / mean
        })
        .sum::<f64>()
        / settled.len() as f64
}

#[test]
fn rocker_bogie_keeps_six_wheels_on_the_ground_over_bumps() {
    let map = terrain(
        vec![Layer::Hills {
            amplitude: 0.06,
            wavelength: 2.0,
            octaves: 2,
            persistence: 0.5,
        }],
        (12.0, 6.0),
        (-2.0, -3.0),
    );
    let rb = drive(
        &model("6wrb", map.clone()),
        (0.0, 0.0, 0.0),
        0.8,
        DriveCommand { v: 1.0, curvature: 0.0 },
        5.0,
    );
    assert_eq!(rb.last().unwrap().health.failure, None);
    assert!(
        rb.iter().any(|s| s.linkage.rocker.abs() > 1e-3),
        "the rocker never moved"
    );
    assert!(
        rb.iter().any(|s| s.linkage.bogie[0].abs() > 1e-3),
        "the bogie never moved"
    );
    assert_eq!(all_wheels_loaded(&rb), 1.0, "a 6WRB wheel left the ground");
    // Over harsher bumps the linkage shares the load better than the same wheels on springs alone.
    let harsh = terrain(
        vec![Layer::Hills {
            amplitude: 0.15,
            wavelength: 1.0,
            octaves: 2,
            persistence: 0.5,
        }],
        (12.0, 6.0),
        (-2.0, -3.0),
    );
    let rb = load_sharing(&drive(
        &model("6wrb", harsh.clone()),
        (0.0, 0.0, 0.0),
        0.8,
        DriveCommand { v: 1.0, curvature: 0.0 },
        5.0,
    ));
    let mut six = vehicle("6wrb");
    six.control = ControlLaw::SixWheelBasic {
        middle_rear_speed_factor: 0.5,
    };
    six.rocker_bogie = None;
    let m = Arc::new(SimModel::new(
        &six,
        Arc::new(Terrain::new(harsh)),
        vec![],
        SimulatorConfig::default(),
    ));
    let sprung = load_sharing(&drive(
        &m,
        (0.0, 0.0, 0.0),
        0.8,
        DriveCommand { v: 1.0, curvature: 0.0 },
        5.0,
    ));
    eprintln!("lightest wheel share of the mean load: rocker-bogie {rb:.3}, springs only {sprung:.3}");
    assert!(rb > sprung, "rocker-bogie {rb} vs springs only {sprung}");
}

#[test]
fn failures_are_detected() {
    let flat = || terrain(vec![], (10.0, 6.0), (-2.0, -3.0));
    // Out of map: drive off the eastern edge.
    let m = model("4wb", flat());
    let end = *drive(&m, (7.0, 0.0, 0.0), 1.0, DriveCommand { v: 2.0, curvature: 0.0 }, 2.0)
        .last()
        .unwrap();
    assert_eq!(end.health.failure, Some(Failure::OutOfMap));
    // Stuck: no friction at all, wheels spin in place.
    let end = *drive(&m, (0.0, 0.0, 0.0), 0.0, DriveCommand { v: 1.0, curvature: 0.0 }, 2.0)
        .last()
        .unwrap();
    assert_eq!(end.health.failure, Some(Failure::Stuck));
    // Tip-over: parked across a 45 degree slope.
    let steep = model(
        "4wb",
        terrain(
            vec![Layer::Incline {
                angle_deg: 45.0,
                direction_deg: 90.0,
            }],
            (10.0, 6.0),
            (-2.0, -3.0),
        ),
    );
    let end = *drive(
        &steep,
        (0.0, 0.0, 0.0),
        1.0,
        DriveCommand { v: 0.0, curvature: 0.0 },
        0.5,
    )
    .last()
    .unwrap();
    assert_eq!(end.health.failure, Some(Failure::TipOver));
    // Rock: a 30 cm rock ahead hits the chassis underside.
    let mut map = flat();
    prrt::terrain::generate::stamp_rocks(
        &mut map,
        &[prrt::terrain::Rock {
            x: 1.5,
            y: 0.0,
            diameter: 0.5,
            height: 0.3,
        }],
    );
    let m = model("4wb", map);
    let end = *drive(&m, (0.0, 0.0, 0.0), 1.0, DriveCommand { v: 1.0, curvature: 0.0 }, 3.0)
        .last()
        .unwrap();
    assert_eq!(end.health.failure, Some(Failure::RockCollision));
    // Keep-out zone ahead.
    let zone = prrt::geom::Shape::Disc {
        center: (2.0, 0.0),
        radius: 0.3,
    };
    let m = Arc::new(SimModel::new(
        &vehicle("4wb"),
        Arc::new(Terrain::new(flat())),
        vec![zone],
        SimulatorConfig::default(),
    ));
    let end = *drive(&m, (0.0, 0.0, 0.0), 1.0, DriveCommand { v: 1.0, curvature: 0.0 }, 3.0)
        .last()
        .unwrap();
    assert_eq!(end.health.failure, Some(Failure::KeepOut));
    // A non-finite state is failed at once and never integrated.
    let mut s = BodyState::at_rest(&m, 0.0, 0.0, 0.0);
    s.rigid.v.x = f64::NAN;
    let mut w = SimWorld::new(m.clone());
    w.load(&[s], &[1.0], DriveCommand { v: 1.0, curvature: 0.0 });
    w.step();
    assert_eq!(w.state(0).health.failure, Some(Failure::NonFinite));
}
