//! Properties of the paper's control laws that hold for every vehicle and command.

use proptest::prelude::*;
use prrt::control::{DriveCommand, wheel_command, wheel_commands};
use prrt::scenario::load_vehicle;
use prrt::vehicle::{VehicleSpec, WheelRole};
use std::path::Path;

fn vehicles() -> Vec<VehicleSpec> {
    ["4wb", "6wb", "6wrb", "atrv_jr"]
        .iter()
        .map(|n| {
            load_vehicle(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/vehicles/{n}.ron"))).unwrap()
        })
        .collect()
}

proptest! {
    /// Negating the curvature swaps left and right: same speeds, opposite steering.
    #[test]
    fn mirror_symmetry(which in 0usize..4, v in -3.0f64..3.0, k in -0.2f64..0.2) {
        let spec = &vehicles()[which];
        let g = spec.geometry();
        let plus = wheel_commands(&spec.control, &g, &spec.limits, DriveCommand { v, curvature: k });
        let minus = wheel_commands(&spec.control, &g, &spec.limits, DriveCommand { v, curvature: -k });
        for (role, c) in &plus {
            let (_, m) = minus.iter().find(|(r, _)| *r == role.mirrored()).unwrap();
            prop_assert!((c.speed - m.speed).abs() < 1e-12, "{role:?} speed {} vs {}", c.speed, m.speed);
            prop_assert!((c.steer + m.steer).abs() < 1e-12, "{role:?} steer {} vs {}", c.steer, m.steer);
        }
    }

    /// Commands are continuous through curvature 0 (no division by theta_body).
    #[test]
    fn continuous_at_straight(which in 0usize..4, v in 0.1f64..3.0, eps in 1e-12f64..1e-6) {
        let spec = &vehicles()[which];
        let g = spec.geometry();
        for role in WheelRole::ALL {
            let at0 = wheel_command(&spec.control, &g, role, DriveCommand { v, curvature: 0.0 });
            for k in [eps, -eps] {
                let near = wheel_command(&spec.control, &g, role, DriveCommand { v, curvature: k });
                prop_assert!((near.speed - at0.speed).abs() < 10.0 * eps * v);
                prop_assert!((near.steer - at0.steer).abs() < 10.0 * eps);
            }
            prop_assert!(at0.steer == 0.0);
        }
    }

    /// Whatever is asked, the wheels see a command within the vehicle's limits.
    #[test]
    fn commands_respect_limits(which in 0usize..4, v in -100.0f64..100.0, k in -5.0f64..5.0) {
        let spec = &vehicles()[which];
        let g = spec.geometry();
        let kmax = spec.limits.max_curvature;
        let vmax = spec.limits.max_velocity;
        let bound = wheel_commands(&spec.control, &g, &spec.limits, DriveCommand { v: vmax, curvature: kmax });
        let top = bound.iter().map(|(_, c)| c.speed.abs()).fold(0.0, f64::max);
        for (_, c) in wheel_commands(&spec.control, &g, &spec.limits, DriveCommand { v, curvature: k }) {
            prop_assert!(c.speed.is_finite() && c.steer.is_finite());
            prop_assert!(c.speed.abs() <= top + 1e-9);
            prop_assert!(c.steer.abs() <= (2.0 * g.h * kmax / (1.0 - g.s * kmax)).atan() + 1e-12);
        }
    }

    /// Turning left, the inner (left) wheels are slower than the outer ones.
    #[test]
    fn inner_wheels_slower(which in 0usize..4, v in 0.1f64..3.0, k in 0.001f64..0.2) {
        let spec = &vehicles()[which];
        let g = spec.geometry();
        let cmds = wheel_commands(&spec.control, &g, &spec.limits, DriveCommand { v, curvature: k });
        for (role, c) in &cmds {
            if role.is_left() {
                let (_, outer) = cmds.iter().find(|(r, _)| *r == role.mirrored()).unwrap();
                prop_assert!(c.speed < outer.speed);
            }
        }
    }
}
