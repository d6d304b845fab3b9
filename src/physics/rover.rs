//! A vehicle file as one rapier3d multibody (reduced coordinates, so joints never drift):
//! chassis -> [rocker -> bogie ->] knuckle (suspension travel + steering) -> wheel.
//!
//! Frames follow the vehicle file: x forward, y left, z up, origin midway between the axles at
//! axle height; the chassis body sits at the centre of mass, `com_height` above that origin.

use crate::vehicle::{ControlLaw, VehicleSpec, WheelRole};
use rapier3d::prelude::*;

/// Link masses the vehicle file does not carry (kg). Light against the chassis, heavy enough
/// that the articulated mass matrix stays well conditioned.
const KNUCKLE_MASS: f32 = 0.3;
const WHEEL_MASS: f32 = 0.8;
pub(super) const BAR_MASS: f32 = 0.4;
/// Steering servo: stiffness (N*m/rad) and damping (N*m*s/rad), capped at the max torque.
pub(super) const STEER_STIFFNESS: f32 = 2000.0;
pub(super) const STEER_DAMPING: f32 = 60.0;
/// Wheel speed servo gain, N*m per rad/s of speed error, capped at the max torque.
pub(super) const DRIVE_GAIN: f32 = 100.0;
/// Rounded edge of the wheel cylinder, m: keeps tyre contacts smooth on triangle edges.
const TYRE_BORDER: f32 = 0.02;

pub const GROUP_ROVER: Group = Group::GROUP_1;
pub const GROUP_GROUND: Group = Group::GROUP_2;

/// Handles of one wheel's links.
#[derive(Clone, Copy, Debug)]
pub struct WheelLinks {
    pub role: WheelRole,
    pub knuckle: MultibodyJointHandle,
    pub wheel: MultibodyJointHandle,
    pub collider: ColliderHandle,
    pub steers: bool,
}

/// The built rover.
#[derive(Clone, Debug)]
pub struct Rover {
    pub chassis: RigidBodyHandle,
    pub chassis_collider: ColliderHandle,
    pub wheels: Vec<WheelLinks>,
    /// Left and right rocker joints, for rocker-bogie vehicles.
    pub rockers: Option<[MultibodyJointHandle; 2]>,
    pub wheel_radius: f32,
}

/// Does `law` ever steer the wheel at `role`? Wheels that never steer get no steering joint.
pub fn steers(law: &ControlLaw, role: WheelRole) -> bool {
    use WheelRole::*;
    matches!(
        (law, role),
        (_, LeftFront | RightFront)
            | (ControlLaw::SixWheelRockerBogie { .. }, LeftMiddle | RightMiddle)
            | (ControlLaw::SixWheelAllSteer, LeftRear | RightRear)
    )
}

fn v3(x: f64, y: f64, z: f64) -> Vector {
    Vector::new(x as f32, y as f32, z as f32)
}

fn groups() -> InteractionGroups {
    InteractionGroups::new(GROUP_ROVER, GROUP_GROUND, InteractionTestMode::And)
}

/// Build `spec` at rest with its frame origin at `origin` (world) rotated by `rotation`, on
/// ground of friction `mu`.
pub fn build(world: &mut PhysicsWorld, spec: &VehicleSpec, origin: Vector, rotation: Rotation, mu: f32) -> Rover {
    let frame = Pose::from_parts(origin, rotation);
    let at = |p: Vector| Pose::from_parts(frame.transform_point(p), rotation);
    let b = &spec.body;
    let com = v3(0.0, 0.0, b.com_height);
    let chassis = world.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(at(com))
            .can_sleep(false)
            .additional_mass_properties(MassProperties::new(
                Vector::ZERO,
                b.mass as f32,
                v3(b.inertia.0, b.inertia.1, b.inertia.2),
            )),
    );
    let chassis_collider = world.insert_collider(
        ColliderBuilder::cuboid((b.length / 2.0) as f32, (b.width / 2.0) as f32, (b.height / 2.0) as f32)
            .density(0.0)
            .collision_groups(groups())
            .active_events(ActiveEvents::empty()),
        Some(chassis),
    );

    // Wheels on the linkage hang from a rocker or bogie: (role, link, link origin in the body frame).
    let mut levers: Vec<(WheelRole, RigidBodyHandle, Vector)> = Vec::new();
    let mut rocker_joints = None;
    if let Some(rb) = &spec.rocker_bogie {
        let mut rockers = Vec::new();
        for left in [true, false] {
            let y = spec
                .wheels
                .iter()
                .find(|w| w.role.is_left() == left)
                .map_or(0.0, |w| w.y);
            let rocker_at = v3(rb.rocker_pivot.0, y, rb.rocker_pivot.1);
            let bogie_at = v3(rb.bogie_pivot.0, y, rb.bogie_pivot.1);
            let bar = MassProperties::new(Vector::ZERO, BAR_MASS, Vector::splat(0.004));
            let rocker = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(at(rocker_at))
                    .can_sleep(false)
                    .additional_mass_properties(bar),
            );
            let bogie = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(at(bogie_at))
                    .can_sleep(false)
                    .additional_mass_properties(bar),
            );
            let limit = (rb.max_joint_angle_deg.to_radians()) as f32;
            let rocker_joint = RevoluteJointBuilder::new(Vector::Y)
                .local_anchor1(rocker_at - com)
                .local_anchor2(Vector::ZERO)
                .limits([-limit, limit]);
            let rj = world
                .insert_multibody_joint(chassis, rocker, rocker_joint)
                .expect("rocker joint forms a tree");
            let bogie_joint = RevoluteJointBuilder::new(Vector::Y)
                .local_anchor1(bogie_at - rocker_at)
                .local_anchor2(Vector::ZERO)
                .limits([-limit, limit]);
            world
                .insert_multibody_joint(rocker, bogie, bogie_joint)
                .expect("bogie joint forms a tree");
            rockers.push(rj);
            let side = |r: WheelRole| r.is_left() == left;
            for w in spec.wheels.iter().filter(|w| side(w.role)) {
                match w.role {
                    WheelRole::LeftFront | WheelRole::RightFront => levers.push((w.role, rocker, rocker_at)),
                    _ => levers.push((w.role, bogie, bogie_at)),
                }
            }
        }
        couple_differential(world, rockers[0], rockers[1]);
        rocker_joints = Some([rockers[0], rockers[1]]);
    }

    let r = spec.wheel.radius as f32;
    let susp = &spec.suspension;
    let mut wheels = Vec::new();
    for w in &spec.wheels {
        let (parent, parent_at) = levers
            .iter()
            .find(|(role, _, _)| *role == w.role)
            .map_or((chassis, com), |&(_, h, p)| (h, p));
        let hub = v3(w.x, w.y, 0.0);
        let steer = steers(&spec.control, w.role);
        let knuckle = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(at(hub))
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(Vector::ZERO, KNUCKLE_MASS, Vector::splat(0.002))),
        );
        // Travel along the body's up axis, plus the steering axis for steered wheels.
        let mut locked = JointAxesMask::LIN_X | JointAxesMask::LIN_Y | JointAxesMask::ANG_X | JointAxesMask::ANG_Y;
        if !steer {
            locked |= JointAxesMask::ANG_Z;
        }
        let mut kj = GenericJointBuilder::new(locked)
            .local_anchor1(hub - parent_at)
            .local_anchor2(Vector::ZERO)
            .limits(JointAxis::LinZ, [susp.lower_limit as f32, susp.upper_limit as f32]);
        if steer {
            let max_steer = 80f32.to_radians();
            kj = kj
                .limits(JointAxis::AngZ, [-max_steer, max_steer])
                .motor_model(JointAxis::AngZ, MotorModel::ForceBased)
                .motor_position(JointAxis::AngZ, 0.0, STEER_STIFFNESS, STEER_DAMPING)
                .motor_max_force(JointAxis::AngZ, spec.limits.max_torque as f32);
        }
        let knuckle_joint = world
            .insert_multibody_joint(parent, knuckle, kj)
            .expect("knuckle joint forms a tree");
        set_spring(world, knuckle_joint, susp.stiffness as f32, susp.damping as f32);

        let i = spec.wheel.inertia as f32;
        let wheel_body = world.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(at(hub))
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(
                    Vector::ZERO,
                    WHEEL_MASS,
                    Vector::new(0.6 * i, i, 0.6 * i),
                )),
        );
        let collider = world.insert_collider(
            ColliderBuilder::round_cylinder(
                (spec.wheel.width / 2.0) as f32 - TYRE_BORDER,
                r - TYRE_BORDER,
                TYRE_BORDER,
            )
            .density(0.0)
            .friction(mu)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(groups()),
            Some(wheel_body),
        );
        let wj = RevoluteJointBuilder::new(Vector::Y)
            .motor_model(MotorModel::ForceBased)
            .motor_velocity(0.0, DRIVE_GAIN)
            .motor_max_force(spec.limits.max_torque as f32);
        let wheel = world
            .insert_multibody_joint(knuckle, wheel_body, wj)
            .expect("wheel joint forms a tree");
        // The wheel's own bearing: no artificial damping on the spin axis.
        set_dof_damping(world, wheel, 0, 0.0);
        wheels.push(WheelLinks {
            role: w.role,
            knuckle: knuckle_joint,
            wheel,
            collider,
            steers: steer,
        });
    }
    Rover {
        chassis,
        chassis_collider,
        wheels,
        rockers: rocker_joints,
        wheel_radius: r,
    }
}

/// Table I's spring-damper on the knuckle's travel (its first free coordinate, LinZ): a passive
/// joint spring with zero rest length (integrated implicitly by rapier) and joint damping.
fn set_spring(world: &mut PhysicsWorld, joint: MultibodyJointHandle, k: f32, c: f32) {
    if let Some((mb, link)) = world.multibody_joints.get_mut(joint)
        && let Some(l) = mb.link_mut(link)
    {
        l.joint.set_spring(2, k, 0.0);
    }
    set_dof_damping(world, joint, 0, c);
}

/// Damping of the `dof`-th free coordinate of `joint`.
fn set_dof_damping(world: &mut PhysicsWorld, joint: MultibodyJointHandle, dof: usize, c: f32) {
    if let Some((mb, link)) = world.multibody_joints.get_mut(joint) {
        let Some(first) = mb.link(link).map(|l| l.assembly_id()) else {
            return;
        };
        mb.damping_mut()[first + dof] = c;
    }
}

/// The differential: the right rocker turns opposite to the left (q_r = -q_l), the bar across
/// the chassis of a real rocker-bogie. A revolute joint's free coordinate is its frame's AngX
/// (spatial axis 3), whatever axis it was built about.
fn couple_differential(world: &mut PhysicsWorld, left: MultibodyJointHandle, right: MultibodyJointHandle) {
    let (Some((_, l1)), Some((_, l2))) = (world.multibody_joints.get(left), world.multibody_joints.get(right)) else {
        return;
    };
    if let Some((mb, _)) = world.multibody_joints.get_mut(left) {
        mb.add_dof_coupling(MultibodyDofCoupling {
            link1: l1,
            dof1: 0,
            axis1: 3,
            link2: l2,
            dof2: 0,
            axis2: 3,
            coeff: -1.0,
            offset: 0.0,
        });
    }
}
