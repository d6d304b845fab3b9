//! The paper's control laws (PAPER.md §3) as pure functions: body command -> wheel commands.
//!
//! The printed equations divide by `theta_body` (through `R = 1/theta_body`). We use the
//! algebraically identical form in curvature, `|R - s| / |R| = |1 - s*k|` and
//! `atan(2h / (R - s)) = atan(2h*k / (1 - s*k))`, which is finite at `k = 0` and equals the
//! straight-line limit there (all speeds `v`, all angles 0) without a special case.

use crate::vehicle::{ControlLaw, Geometry, Limits, WheelRole};

/// A body-level drive command: speed of the rear-axle midpoint and signed curvature
/// (positive turns left).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveCommand {
    pub v: f64,
    pub curvature: f64,
}

/// What one wheel is told to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelCommand {
    /// Rim speed, m/s (divide by the wheel radius for the angular rate).
    pub speed: f64,
    /// Steering angle, rad, positive turns the wheel to the left.
    pub steer: f64,
}

/// Clamp a command to the vehicle's limits (|v| <= max velocity, |k| <= max curvature).
/// Non-finite inputs become a stop, so a bad command can never reach the wheels.
pub fn clamp_command(cmd: DriveCommand, limits: &Limits) -> DriveCommand {
    if !cmd.v.is_finite() || !cmd.curvature.is_finite() {
        return DriveCommand { v: 0.0, curvature: 0.0 };
    }
    DriveCommand {
        v: cmd.v.clamp(-limits.max_velocity, limits.max_velocity),
        curvature: cmd.curvature.clamp(-limits.max_curvature, limits.max_curvature),
    }
}

/// Clamp a wheel torque to +-max_torque.
pub fn clamp_torque(torque: f64, max_torque: f64) -> f64 {
    if torque.is_finite() {
        torque.clamp(-max_torque, max_torque)
    } else {
        0.0
    }
}

/// Command for the wheel at `role` under `law`, for an already clamped `cmd`.
pub fn wheel_command(law: &ControlLaw, g: &Geometry, role: WheelRole, cmd: DriveCommand) -> WheelCommand {
    let (v, k) = (cmd.v, cmd.curvature);
    // Distance factors of the inner/outer side relative to the reference point on the rear axle.
    let a = if role.is_left() { 1.0 - g.s * k } else { 1.0 + g.s * k };
    if let ControlLaw::SixWheelAllSteer = law {
        return all_steer(role, v, a, g.h * k);
    }
    let b = 2.0 * g.h * k;
    let front_steer = (b / a).atan();
    let rear_speed = v * a.abs();
    match role {
        WheelRole::LeftFront | WheelRole::RightFront => WheelCommand {
            speed: v * (a * a + b * b).sqrt(),
            steer: front_steer,
        },
        WheelRole::LeftRear | WheelRole::RightRear => match law {
            ControlLaw::FourWheelBasic => WheelCommand {
                speed: rear_speed,
                steer: 0.0,
            },
            ControlLaw::SixWheelBasic {
                middle_rear_speed_factor: f,
            }
            | ControlLaw::SixWheelRockerBogie {
                middle_rear_speed_factor: f,
                ..
            } => WheelCommand {
                speed: f * rear_speed,
                steer: 0.0,
            },
            ControlLaw::SixWheelAllSteer => unreachable!("handled above"),
        },
        WheelRole::LeftMiddle | WheelRole::RightMiddle => match law {
            // A 4WB has no middle wheels; command them as rear wheels if a user adds some.
            ControlLaw::FourWheelBasic => WheelCommand {
                speed: rear_speed,
                steer: 0.0,
            },
            ControlLaw::SixWheelBasic {
                middle_rear_speed_factor: f,
            } => WheelCommand {
                speed: f * rear_speed,
                steer: 0.0,
            },
            ControlLaw::SixWheelRockerBogie {
                middle_rear_speed_factor: f,
                middle_steer_factor: m,
            } => WheelCommand {
                speed: f * rear_speed,
                steer: m * front_steer,
            },
            ControlLaw::SixWheelAllSteer => unreachable!("handled above"),
        },
    }
}

/// Exact all-wheel steering about an instantaneous centre on the middle axle line: `a` is the
/// side's lateral distance factor, `b = h*k` the corner wheels' lever; `v` is the speed of the
/// body centre (the middle-axle midpoint).
fn all_steer(role: WheelRole, v: f64, a: f64, b: f64) -> WheelCommand {
    let corner = (b / a).atan();
    match role {
        WheelRole::LeftFront | WheelRole::RightFront => WheelCommand {
            speed: v * (a * a + b * b).sqrt(),
            steer: corner,
        },
        WheelRole::LeftRear | WheelRole::RightRear => WheelCommand {
            speed: v * (a * a + b * b).sqrt(),
            steer: -corner,
        },
        WheelRole::LeftMiddle | WheelRole::RightMiddle => WheelCommand {
            speed: v * a.abs(),
            steer: 0.0,
        },
    }
}

/// Clamp `cmd` to `limits`, then command every role the law drives, in [`WheelRole::ALL`] order
/// (4WB yields its four wheels only).
pub fn wheel_commands(
    law: &ControlLaw,
    g: &Geometry,
    limits: &Limits,
    cmd: DriveCommand,
) -> Vec<(WheelRole, WheelCommand)> {
    let cmd = clamp_command(cmd, limits);
    WheelRole::ALL
        .iter()
        .filter(|r| law.wheel_count() == 6 || !matches!(r, WheelRole::LeftMiddle | WheelRole::RightMiddle))
        .map(|&r| (r, wheel_command(law, g, r, cmd)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: Geometry = Geometry {
        s: 0.37 / 2.0 + 0.1232,
        h: 0.57 / 2.0,
    };
    const LIM: Limits = Limits {
        max_velocity: 30.0,
        max_curvature: 0.2,
        max_torque: 1600.0,
    };

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} != {b}");
    }

    /// Table I at k = +0.2 (R = 5 m), v = 1 m/s, written in the paper's R form.
    #[test]
    fn four_wheel_basic_hand_computed() {
        let (r, s, h, v) = (5.0_f64, 0.3082_f64, 0.285_f64, 1.0_f64);
        let cmd = DriveCommand { v, curvature: 0.2 };
        let law = ControlLaw::FourWheelBasic;
        let lf = wheel_command(&law, &G, WheelRole::LeftFront, cmd);
        let rf = wheel_command(&law, &G, WheelRole::RightFront, cmd);
        let lr = wheel_command(&law, &G, WheelRole::LeftRear, cmd);
        let rr = wheel_command(&law, &G, WheelRole::RightRear, cmd);
        // v_lf = v * sqrt((5 - 0.3082)^2 + 0.57^2) / 5 = sqrt(22.01298724 + 0.3249) / 5
        close(lf.speed, v * ((r - s).powi(2) + (2.0 * h).powi(2)).sqrt() / r);
        assert!((lf.speed - 0.945_259).abs() < 1e-6);
        close(rf.speed, v * ((r + s).powi(2) + (2.0 * h).powi(2)).sqrt() / r);
        // v_lr = |5 - 0.3082| / 5 = 0.93836, v_rr = 5.3082 / 5 = 1.06164
        close(lr.speed, 0.93836);
        close(rr.speed, 1.06164);
        // steer_lf = atan(0.57 / 4.6918) = 0.120896 rad
        close(lf.steer, (2.0 * h / (r - s)).atan());
        assert!((lf.steer - 0.120_896).abs() < 1e-6);
        close(rf.steer, (2.0 * h / (r + s)).atan());
        close(lr.steer, 0.0);
    }

    #[test]
    fn six_wheel_variants() {
        let cmd = DriveCommand {
            v: 2.0,
            curvature: -0.1,
        };
        let (r, s, h) = (-10.0_f64, 0.3082_f64, 0.285_f64);
        let wb = ControlLaw::SixWheelBasic {
            middle_rear_speed_factor: 0.5,
        };
        let rb = ControlLaw::SixWheelRockerBogie {
            middle_rear_speed_factor: 0.5,
            middle_steer_factor: 0.5,
        };
        // v_lm = v_lr = 0.5 * v * |R - s| / |R| = 0.5 * 2 * 10.3082 / 10 = 1.03082
        close(wheel_command(&wb, &G, WheelRole::LeftMiddle, cmd).speed, 1.03082);
        close(wheel_command(&wb, &G, WheelRole::LeftRear, cmd).speed, 1.03082);
        // v_rm = 0.5 * 2 * |-10 + 0.3082| / 10 = 0.96918
        close(wheel_command(&wb, &G, WheelRole::RightMiddle, cmd).speed, 0.96918);
        close(wheel_command(&wb, &G, WheelRole::LeftMiddle, cmd).steer, 0.0);
        // steer_lm = 0.5 * atan(2h / (R - s)) = 0.5 * atan(0.57 / -10.3082)
        close(
            wheel_command(&rb, &G, WheelRole::LeftMiddle, cmd).steer,
            0.5 * (2.0 * h / (r - s)).atan(),
        );
        close(
            wheel_command(&rb, &G, WheelRole::RightMiddle, cmd).steer,
            0.5 * (2.0 * h / (r + s)).atan(),
        );
        assert_eq!(wheel_commands(&rb, &G, &LIM, cmd).len(), 6);
        assert_eq!(wheel_commands(&ControlLaw::FourWheelBasic, &G, &LIM, cmd).len(), 4);
    }

    /// All-wheel steer at k = +0.2 (R = 5 m) about the middle axle: each wheel tangent to its
    /// circle, so corner angles are atan(h / (R -+ s)) and mirror front to rear.
    #[test]
    fn all_wheel_steer_hand_computed() {
        let cmd = DriveCommand { v: 1.0, curvature: 0.2 };
        let law = ControlLaw::SixWheelAllSteer;
        let lf = wheel_command(&law, &G, WheelRole::LeftFront, cmd);
        let lr = wheel_command(&law, &G, WheelRole::LeftRear, cmd);
        let lm = wheel_command(&law, &G, WheelRole::LeftMiddle, cmd);
        // atan(0.285 / 4.6918) = 0.060670 rad; speed sqrt(4.6918^2 + 0.285^2) / 5 = 0.940090
        assert!((lf.steer - 0.060_670).abs() < 1e-6, "{lf:?}");
        close(lr.steer, -lf.steer);
        assert!((lf.speed - 0.940_090).abs() < 1e-6, "{lf:?}");
        close(lr.speed, lf.speed);
        close(lm.speed, 0.93836);
        close(lm.steer, 0.0);
        for (_, c) in wheel_commands(&law, &G, &LIM, DriveCommand { v: 2.0, curvature: 0.0 }) {
            assert_eq!((c.speed, c.steer), (2.0, 0.0));
        }
    }

    #[test]
    fn straight_line_limit_and_clamping() {
        let law = ControlLaw::FourWheelBasic;
        for (role, c) in wheel_commands(&law, &G, &LIM, DriveCommand { v: 1.5, curvature: 0.0 }) {
            assert_eq!(c.speed, 1.5, "{role:?}");
            assert_eq!(c.steer, 0.0, "{role:?}");
        }
        let c = clamp_command(
            DriveCommand {
                v: 99.0,
                curvature: -3.0,
            },
            &LIM,
        );
        assert_eq!(
            c,
            DriveCommand {
                v: 30.0,
                curvature: -0.2
            }
        );
        let c = clamp_command(
            DriveCommand {
                v: f64::NAN,
                curvature: 0.1,
            },
            &LIM,
        );
        assert_eq!(c, DriveCommand { v: 0.0, curvature: 0.0 });
        assert_eq!(clamp_torque(2000.0, 1600.0), 1600.0);
        assert_eq!(clamp_torque(-2000.0, 1600.0), -1600.0);
        assert_eq!(clamp_torque(f64::INFINITY, 1600.0), 0.0);
    }
}
