//! A simulator world: a batch of bodies stepping in lockstep through one schedule
//! ([`super::runner`] splits a batch over worker threads, one world each).

use super::components::*;
use super::lanes::{BLOCK, Batch, BodyRecords, BodyTerms, ChassisLanes, WheelLanes, blocks};
use super::model::SimModel;
use super::physics::RigidState;
use super::systems::*;
use crate::control::DriveCommand;
use crate::vehicle::Response;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use glam::{DQuat, DVec2, DVec3};
use std::sync::Arc;

/// The most wheels a vehicle has (6WB, 6WRB).
pub const MAX_WHEELS: usize = 6;

/// Everything that persists of one wheel between steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelState {
    /// Compression after the rocker-bogie lift, m.
    pub compression: f64,
    /// Compression with the linkage at rest (the damper's reference), m.
    pub raw: f64,
    pub rim_speed: f64,
    pub load: f64,
    pub slipping: bool,
}

/// A complete, copyable body state: what a particle carries between extensions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    pub rigid: RigidState,
    pub wheels: [WheelState; MAX_WHEELS],
    pub linkage: LinkageAngles,
    pub health: Health,
    /// Simulated time of this state, s.
    pub t: f64,
}

impl BodyState {
    /// Resting on the terrain at (x, y, yaw): chassis aligned with the ground normal, springs at
    /// their static compression, so a run starts without a drop.
    pub fn at_rest(model: &SimModel, x: f64, y: f64, yaw: f64) -> BodyState {
        let v = &model.vehicle;
        let map = &model.terrain.map;
        let tilt = DQuat::from_rotation_arc(DVec3::Z, ground_plane_normal(model, x, y, yaw));
        let q = tilt * DQuat::from_rotation_z(yaw);
        let up = q * DVec3::Z;
        // Place the CoM so the mean wheel compression equals the static value.
        let mut z = 0.0;
        for w in &v.wheels {
            let hp = q * w.hardpoint;
            let g = map.height(x + hp.x, y + hp.y);
            z += g + v.wheel_radius - hp.z - v.static_compression * up.z;
        }
        z /= v.wheels.len() as f64;
        let mut wheels = [WheelState::default(); MAX_WHEELS];
        for w in wheels.iter_mut().take(v.wheels.len()) {
            w.compression = v.static_compression;
            w.raw = v.static_compression;
        }
        BodyState {
            rigid: RigidState {
                p: DVec3::new(x, y, z),
                q,
                v: DVec3::ZERO,
                w: DVec3::ZERO,
            },
            wheels,
            linkage: LinkageAngles::default(),
            health: Health::new(DVec2::new(x, y), 0.0),
            t: 0.0,
        }
    }

    /// (x, y, z, yaw, pitch, roll) of the chassis.
    pub fn pose(&self) -> [f64; 6] {
        let (yaw, pitch, roll) = self.rigid.euler();
        [self.rigid.p.x, self.rigid.p.y, self.rigid.p.z, yaw, pitch, roll]
    }

    /// Longitudinal slip: 1 - travelled / commanded distance (0 = none, 1 = no progress).
    pub fn slip(&self) -> f64 {
        if self.health.commanded > 1e-9 {
            1.0 - self.health.odometer / self.health.commanded
        } else {
            0.0
        }
    }
}

/// Upward normal of the least-squares plane through the ground under the wheels at (x, y, yaw):
/// the rover rests on its wheels, not on the point under its centre.
fn ground_plane_normal(model: &SimModel, x: f64, y: f64, yaw: f64) -> DVec3 {
    let map = &model.terrain.map;
    let rot = DQuat::from_rotation_z(yaw);
    // Normal equations of z = a + b*dx + c*dy.
    let (mut s, mut sx, mut sy, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut sz, mut sxz, mut syz) = (0.0, 0.0, 0.0);
    for w in &model.vehicle.wheels {
        let d = rot * w.hardpoint;
        let z = map.height(x + d.x, y + d.y);
        s += 1.0;
        sx += d.x;
        sy += d.y;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
        sz += z;
        sxz += d.x * z;
        syz += d.y * z;
    }
    let m = glam::DMat3::from_cols(
        DVec3::new(s, sx, sy),
        DVec3::new(sx, sxx, sxy),
        DVec3::new(sy, sxy, syy),
    );
    if m.determinant().abs() < 1e-12 {
        let (nx, ny, nz) = map.normal(x, y);
        return DVec3::new(nx, ny, nz);
    }
    let abc = m.inverse() * DVec3::new(sz, sxz, syz);
    DVec3::new(-abc.y, -abc.z, 1.0).normalize()
}

#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
struct Step;

/// One world holding a batch of bodies: one entity per block of [`BLOCK`] bodies, whose
/// components are the block's bodies' and wheels' columns, the model they are stepped under and
/// the clock.
pub struct SimWorld {
    world: World,
    schedule: Schedule,
    model: Arc<SimModel>,
    /// The blocks, in lane order: body `i` is lane `i % BLOCK` of block `i / BLOCK`. Those past
    /// the batch's are kept for the next, larger load, idle: spawning a block builds some 12 kB
    /// of columns, and a planner's batches change size from one extension to the next.
    blocks: Vec<Entity>,
    /// Bodies loaded: the lanes before the padding.
    bodies: usize,
}

impl SimWorld {
    pub fn new(model: Arc<SimModel>) -> SimWorld {
        let world = World::new();
        let mut schedule = Schedule::new(Step);
        // Bodies in a world are few and a step is short: one thread per world, many worlds.
        schedule.set_executor(SingleThreadedExecutor::new());
        // No system defers work (no commands), so the step need not end by applying any.
        schedule.set_apply_final_deferred(false);
        schedule.add_systems(advance_batches.in_set(SimSet::Step));
        SimWorld {
            world,
            schedule,
            model,
            blocks: Vec::new(),
            bodies: 0,
        }
    }

    pub fn model(&self) -> &Arc<SimModel> {
        &self.model
    }

    /// Component `C` of the block that holds body `index`, and the body's lane in it.
    fn get<C: Component>(&self, index: usize) -> (&C, usize) {
        let c = self
            .world
            .get::<C>(self.blocks[index / BLOCK])
            .expect("a block entity has every column");
        (c, index % BLOCK)
    }

    /// Put `states` (with their frictions) into the world, which then holds exactly that many
    /// bodies; every body gets `cmd`.
    pub fn load(&mut self, states: &[BodyState], frictions: &[f64], cmd: DriveCommand) {
        self.load_drawn(states, frictions, &[], cmd)
    }

    /// [`load`](Self::load) with each body's own traction and actuation terms (a particle's
    /// draw); bodies past the end of `responses` get the vehicle's.
    ///
    /// The last block may hold lanes past the bodies: copies of the last body, failed from the
    /// start, so that every lane loop runs whole blocks. They are never stepped, counted or
    /// returned.
    pub fn load_drawn(&mut self, states: &[BodyState], frictions: &[f64], responses: &[Response], cmd: DriveCommand) {
        let n = states.len().min(frictions.len());
        // Lane g holds body g, or a padding copy of the last one.
        let body = |g: usize| g.min(n.saturating_sub(1));
        self.bodies = n;
        let t = states.first().map_or(0.0, |s| s.t);
        let model = self.model.clone();
        let v = &model.vehicle;
        while self.blocks.len() < blocks(n) {
            let e = self.world.spawn((
                Batch,
                Model(model.clone()),
                Clock::default(),
                ChassisLanes::default(),
                BodyTerms::default(),
                BodyRecords::default(),
                WheelLanes::default(),
            ));
            self.blocks.push(e.id());
        }
        for &idle in &self.blocks[blocks(n)..] {
            self.world.get_mut::<Clock>(idle).expect("block").burst = 0;
        }
        for (b, &entity) in self.blocks[..blocks(n)].iter().enumerate() {
            let lanes = (0..BLOCK).map(|i| (i, b * BLOCK + i));
            let mut e = self.world.entity_mut(entity);
            *e.get_mut::<Clock>().expect("block") = Clock {
                t,
                steps: (t / model.config.step).round() as u64,
                burst: 0,
            };
            let mut chassis = e.get_mut::<ChassisLanes>().expect("block");
            for (i, g) in lanes.clone() {
                let s = &states[body(g)];
                // A state that arrives non-finite is failed at once: no NaN ever enters a step.
                chassis.alive[i] = g < n && s.health.alive() && s.rigid.is_finite();
                chassis.set_rigid(i, &s.rigid, v.inertia);
            }
            let mut terms = e.get_mut::<BodyTerms>().expect("block");
            for (i, g) in lanes.clone() {
                let response = responses.get(body(g)).copied().unwrap_or(v.response);
                terms.mu[i] = frictions[body(g)] * response.friction_scale;
                terms.slip[i] = response.slip_stiffness;
                terms.hold[i] = response.lateral_hold;
                terms.rolling[i] = response.rolling_resistance;
                terms.response[i] = response;
                terms.set_command(i, cmd);
            }
            let mut records = e.get_mut::<BodyRecords>().expect("block");
            for (i, g) in lanes.clone() {
                let s = &states[body(g)];
                records.health[i] = s.health;
                if !s.rigid.is_finite() {
                    records.health[i].failure = Some(Failure::NonFinite);
                }
                records.linkage[i] = if v.linkage.is_some() {
                    s.linkage
                } else {
                    LinkageAngles::default()
                };
            }
            let mut wheels = e.get_mut::<WheelLanes>().expect("block");
            let wheels = &mut *wheels;
            wheels.reshape(v.wheels.len());
            for (i, g) in lanes {
                for (slot, ws) in states[body(g)].wheels.iter().take(v.wheels.len()).enumerate() {
                    let k = wheels.at(slot, i);
                    wheels.raw[k] = ws.raw;
                    wheels.previous[k] = ws.raw;
                    wheels.compression[k] = ws.compression;
                    wheels.load[k] = ws.load;
                    wheels.rim_speed[k] = ws.rim_speed;
                    wheels.slipping[k] = ws.slipping;
                    wheels.ground_speed[k] = 0.0;
                    for c in [&mut wheels.normal, &mut wheels.point, &mut wheels.force] {
                        c.set(k, DVec3::ZERO);
                    }
                }
            }
        }
    }

    /// Change every body's command (a new control cycle).
    pub fn command(&mut self, cmd: DriveCommand) {
        for &entity in &self.blocks[..blocks(self.bodies)] {
            let mut terms = self.world.get_mut::<BodyTerms>(entity).expect("block");
            for i in 0..BLOCK {
                if terms.command[i] != cmd {
                    terms.set_command(i, cmd);
                }
            }
        }
    }

    /// Command one body.
    pub fn command_body(&mut self, index: usize, cmd: DriveCommand) {
        let entity = self.blocks[index / BLOCK];
        let mut terms = self.world.get_mut::<BodyTerms>(entity).expect("block");
        terms.set_command(index % BLOCK, cmd);
    }

    /// One fixed step of every body.
    pub fn step(&mut self) {
        self.advance(1);
    }

    /// `steps` fixed steps of every body, in one run of the schedule: the same states as
    /// `steps` calls of [`step`](Self::step), without paying the schedule's own cost every step.
    pub fn advance(&mut self, steps: u64) {
        for &entity in &self.blocks[..blocks(self.bodies)] {
            self.world.get_mut::<Clock>(entity).expect("block").burst = steps;
        }
        self.schedule.run(&mut self.world);
    }

    /// The bodies loaded (the last block may hold padding lanes past them).
    pub fn len(&self) -> usize {
        self.bodies
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when every body has failed (nothing left to simulate).
    pub fn all_failed(&self) -> bool {
        (0..self.bodies).all(|g| {
            let (records, i) = self.get::<BodyRecords>(g);
            !records.health[i].alive()
        })
    }

    /// Current state of body `index`.
    pub fn state(&self, index: usize) -> BodyState {
        let ((w, i), (records, _)) = (self.get::<WheelLanes>(index), self.get::<BodyRecords>(index));
        let mut wheels = [WheelState::default(); MAX_WHEELS];
        for (slot, ws) in wheels.iter_mut().take(w.slots).enumerate() {
            let k = w.at(slot, i);
            *ws = WheelState {
                compression: w.compression[k],
                raw: w.previous[k],
                rim_speed: w.rim_speed[k],
                load: w.load[k],
                slipping: w.slipping[k],
            };
        }
        BodyState {
            rigid: self.get::<ChassisLanes>(index).0.rigid(i),
            wheels,
            linkage: records.linkage[i],
            health: records.health[i],
            t: self.get::<Clock>(index).0.t,
        }
    }

    /// (x, y, z, yaw, pitch, roll) of body `index`, from the stored rotation (what
    /// `DQuat::to_euler` computes from the orientation first).
    pub fn pose(&self, index: usize) -> [f64; 6] {
        let (c, i) = self.get::<ChassisLanes>(index);
        let p = c.p.get(i);
        let (yaw, pitch, roll) = c.rotation.get(i).to_euler(glam::EulerRot::ZYX);
        [p.x, p.y, p.z, yaw, pitch, roll]
    }

    pub fn states(&self) -> Vec<BodyState> {
        (0..self.len()).map(|i| self.state(i)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::reference::{ReferenceBatch, command};

    #[test]
    fn a_smaller_batch_leaves_the_spare_blocks_idle() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/vehicles/4wb.ron");
        let b = ReferenceBatch::new(&crate::scenario::load_vehicle(&path).unwrap()).unwrap();
        let mut w = SimWorld::new(b.model.clone());
        let steps = |w: &SimWorld| -> Vec<u64> {
            let clock = |e: &Entity| w.world.get::<Clock>(*e).unwrap().steps;
            w.blocks.iter().map(clock).collect()
        };
        w.load(&b.starts, &b.frictions, command());
        w.advance(3);
        assert_eq!(steps(&w), [3, 3, 3, 3]);
        // Nine bodies take two blocks; the other two are kept, and not stepped.
        w.load(&b.starts[..9], &b.frictions[..9], command());
        w.advance(7);
        assert_eq!(steps(&w), [7, 7, 3, 3]);
        assert_eq!((w.len(), w.states().len()), (9, 9));
    }
}
