//! A batch's data as structure-of-arrays components. One batch is one entity; each of its bodies
//! is a lane (an index into every column) and each wheel a (slot, lane) pair, stored slot-major
//! so that one wheel slot of every body sits in one contiguous run. The stages then stream
//! through columns in lane order, which the compiler vectorises where the arithmetic allows,
//! instead of hopping between wheel and body entities through lookups.

use super::components::{Health, LinkageAngles};
use super::physics::{self, RigidState};
use crate::control::DriveCommand;
use crate::vehicle::Response;
use bevy_ecs::prelude::*;
use glam::{DMat3, DQuat, DVec3};

/// Three coordinates of every lane.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lanes3 {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

impl Lanes3 {
    #[inline(always)]
    pub fn get(&self, i: usize) -> DVec3 {
        DVec3::new(self.x[i], self.y[i], self.z[i])
    }
    #[inline(always)]
    pub fn set(&mut self, i: usize, v: DVec3) {
        self.x[i] = v.x;
        self.y[i] = v.y;
        self.z[i] = v.z;
    }
    /// The first `n` lanes, as slices of exactly that length (so loops over `0..n` index them
    /// without bounds checks, and vectorise).
    #[inline(always)]
    pub fn view(&self, n: usize) -> View3<'_> {
        self.range(0..n)
    }
    /// The lanes in `r`.
    #[inline(always)]
    pub fn range(&self, r: std::ops::Range<usize>) -> View3<'_> {
        View3 {
            x: &self.x[r.clone()],
            y: &self.y[r.clone()],
            z: &self.z[r],
        }
    }
    /// The lanes in `r`, to write.
    #[inline(always)]
    pub fn range_mut(&mut self, r: std::ops::Range<usize>) -> [&mut [f64]; 3] {
        [&mut self.x[r.clone()], &mut self.y[r.clone()], &mut self.z[r]]
    }
    fn resize(&mut self, n: usize) {
        for c in [&mut self.x, &mut self.y, &mut self.z] {
            c.resize(n, 0.0);
        }
    }
}

/// A quaternion per lane.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LanesQuat {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub w: Vec<f64>,
}

impl LanesQuat {
    #[inline(always)]
    pub fn get(&self, i: usize) -> DQuat {
        DQuat::from_xyzw(self.x[i], self.y[i], self.z[i], self.w[i])
    }
    #[inline(always)]
    pub fn set(&mut self, i: usize, q: DQuat) {
        (self.x[i], self.y[i], self.z[i], self.w[i]) = (q.x, q.y, q.z, q.w);
    }
    fn resize(&mut self, n: usize) {
        let one = DQuat::IDENTITY;
        for (c, v) in [
            (&mut self.x, one.x),
            (&mut self.y, one.y),
            (&mut self.z, one.z),
            (&mut self.w, one.w),
        ] {
            c.resize(n, v);
        }
    }
}

/// [`Lanes3`] cut to a length.
#[derive(Clone, Copy)]
pub struct View3<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub z: &'a [f64],
}

impl<'a> View3<'a> {
    #[inline(always)]
    pub fn get(&self, i: usize) -> DVec3 {
        DVec3::new(self.x[i], self.y[i], self.z[i])
    }
    /// The first `n` lanes: inside a lane loop the compiler then knows every index is in bounds.
    #[inline(always)]
    pub fn cut(&self, n: usize) -> View3<'a> {
        View3 {
            x: &self.x[..n],
            y: &self.y[..n],
            z: &self.z[..n],
        }
    }
    /// Wheel slot `slot` of a slot-major column of `n` lanes per slot ([`slot_of`]).
    #[inline(always)]
    pub fn slot(&self, slot: usize, n: usize) -> View3<'a> {
        View3 {
            x: slot_of(self.x, slot, n),
            y: slot_of(self.y, slot, n),
            z: slot_of(self.z, slot, n),
        }
    }
}

/// The `n` lanes of wheel slot `slot` in a slot-major column, as a slice exactly `n` long that
/// the compiler sees (so a loop over `0..n` has no bounds checks); `stages::cut!` does the same
/// for `&mut` columns.
#[inline(always)]
pub fn slot_of<T>(col: &[T], slot: usize, n: usize) -> &[T] {
    &col[slot * n..][..n]
}

/// A matrix's three column views cut to `n` lanes. Written out rather than with `array::map`:
/// that call is not always inlined, and then the compiler no longer knows the views' lengths,
/// so the lane loops keep bounds checks and always end on a scalar tail of up to four lanes.
#[inline(always)]
pub fn cut3<'a>(cols: &[View3<'a>; 3], n: usize) -> [View3<'a>; 3] {
    [cols[0].cut(n), cols[1].cut(n), cols[2].cut(n)]
}

/// The matrix of lane `i` of a matrix given by its column views.
#[inline(always)]
pub fn matrix_at(cols: &[View3; 3], i: usize) -> DMat3 {
    DMat3::from_cols(cols[0].get(i), cols[1].get(i), cols[2].get(i))
}

/// A 3x3 matrix per lane, by columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LanesMat3 {
    pub cols: [Lanes3; 3],
}

impl LanesMat3 {
    #[inline(always)]
    pub fn get(&self, i: usize) -> DMat3 {
        DMat3::from_cols(self.cols[0].get(i), self.cols[1].get(i), self.cols[2].get(i))
    }
    #[inline(always)]
    pub fn set(&mut self, i: usize, m: &DMat3) {
        self.cols[0].set(i, m.x_axis);
        self.cols[1].set(i, m.y_axis);
        self.cols[2].set(i, m.z_axis);
    }
    #[inline(always)]
    pub fn view(&self, n: usize) -> [View3<'_>; 3] {
        [self.cols[0].view(n), self.cols[1].view(n), self.cols[2].view(n)]
    }
    /// The first `n` lanes of every column, to write; written out, as [`cut3`] is.
    #[inline(always)]
    pub fn cut_mut(&mut self, n: usize) -> [[&mut [f64]; 3]; 3] {
        let [c0, c1, c2] = &mut self.cols;
        [c0.range_mut(0..n), c1.range_mut(0..n), c2.range_mut(0..n)]
    }
    fn resize(&mut self, n: usize) {
        self.cols.iter_mut().for_each(|c| c.resize(n));
    }
}

/// The chassis columns a wheel stage reads, cut to the batch's length.
#[derive(Clone, Copy)]
pub struct FrameView<'a> {
    pub p: View3<'a>,
    pub v: View3<'a>,
    pub w: View3<'a>,
    pub rotation: [View3<'a>; 3],
    pub alive: &'a [bool],
}

impl FrameView<'_> {
    #[inline(always)]
    pub fn rotation(&self, i: usize) -> DMat3 {
        matrix_at(&self.rotation, i)
    }
}

/// Every body's rigid state, with what the wheels need of its orientation (rotation matrix and
/// world-frame inverse inertia, computed once per body per step), and whether it still runs.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct ChassisLanes {
    pub p: Lanes3,
    pub q: LanesQuat,
    pub v: Lanes3,
    pub w: Lanes3,
    pub rotation: LanesMat3,
    pub inv_inertia: LanesMat3,
    pub alive: Vec<bool>,
    /// The integration stage's working columns.
    pub next: NextLanes,
}

/// The integration stage's columns besides the state (see `stages::integrate`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NextLanes {
    /// The wheels' summed force and torque about the CoM (the traction stage adds them up).
    pub force: Lanes3,
    pub torque: Lanes3,
    /// The plane distance the chassis centre moved, and whether the new state is finite.
    pub moved: Vec<f64>,
    pub finite: Vec<bool>,
    /// A live lane whose half-turn is beyond the small-angle series: stepped apart.
    pub large: Vec<bool>,
}

impl NextLanes {
    fn resize(&mut self, n: usize) {
        self.force.resize(n);
        self.torque.resize(n);
        self.moved.resize(n, 0.0);
        self.finite.resize(n, false);
        self.large.resize(n, false);
    }
}

impl ChassisLanes {
    pub fn len(&self) -> usize {
        self.alive.len()
    }
    pub fn is_empty(&self) -> bool {
        self.alive.is_empty()
    }
    pub fn resize(&mut self, n: usize) {
        self.p.resize(n);
        self.q.resize(n);
        self.next.resize(n);
        self.v.resize(n);
        self.w.resize(n);
        self.rotation.resize(n);
        self.inv_inertia.resize(n);
        self.alive.resize(n, false);
    }
    /// What the wheel stages read of the chassis.
    #[inline(always)]
    pub fn frame(&self) -> FrameView<'_> {
        frame_of(self.len(), &self.p, &self.v, &self.w, &self.rotation, &self.alive)
    }
    /// [`Self::frame`], and the integration stage's columns to write (the traction stage sums
    /// the wheels' forces into them).
    #[inline(always)]
    pub fn frame_and_sums(&mut self) -> (FrameView<'_>, &mut NextLanes) {
        let n = self.len();
        let ChassisLanes {
            p,
            v,
            w,
            rotation,
            alive,
            next,
            ..
        } = self;
        (frame_of(n, p, v, w, rotation, alive), next)
    }
    #[inline]
    pub fn rigid(&self, i: usize) -> RigidState {
        RigidState {
            p: self.p.get(i),
            q: self.q.get(i),
            v: self.v.get(i),
            w: self.w.get(i),
        }
    }
    /// Store `s` in lane `i` with its rotation and inverse inertia (`inertia` in the body frame).
    #[inline]
    pub fn set_rigid(&mut self, i: usize, s: &RigidState, inertia: DVec3) {
        let rotation = DMat3::from_quat(s.q);
        self.p.set(i, s.p);
        self.q.set(i, s.q);
        self.v.set(i, s.v);
        self.w.set(i, s.w);
        self.inv_inertia
            .set(i, &physics::inv_inertia_from_rotation(&rotation, inertia));
        self.rotation.set(i, &rotation);
    }
}

/// The chassis columns a wheel stage reads, cut to `n` lanes.
#[inline(always)]
fn frame_of<'a>(
    n: usize,
    p: &'a Lanes3,
    v: &'a Lanes3,
    w: &'a Lanes3,
    rotation: &'a LanesMat3,
    alive: &'a [bool],
) -> FrameView<'a> {
    FrameView {
        p: p.view(n),
        v: v.view(n),
        w: w.view(n),
        rotation: rotation.view(n),
        alive,
    }
}

/// What each body is simulated with and asked to do: its friction and response terms (a
/// particle's draw, or the vehicle's) and its command.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct BodyTerms {
    /// The body's friction coefficient times its response's friction scale.
    pub mu: Vec<f64>,
    /// The response's slip stiffness and rolling resistance, as columns for the tyre stage.
    pub slip: Vec<f64>,
    /// The response's lateral hold (0: the ideal slip law).
    pub hold: Vec<f64>,
    pub rolling: Vec<f64>,
    pub response: Vec<Response>,
    pub command: Vec<DriveCommand>,
    /// The command changed since the control law last ran for this body.
    pub command_new: Vec<bool>,
    /// Some body's command changed since the control law last ran: most steps change none,
    /// and then the control stage skips its pass over the bodies.
    pub any_new: bool,
}

impl BodyTerms {
    pub fn resize(&mut self, n: usize) {
        self.mu.resize(n, 1.0);
        self.slip.resize(n, Response::NEUTRAL.slip_stiffness);
        self.hold.resize(n, 0.0);
        self.rolling.resize(n, 0.0);
        self.response.resize(n, Response::NEUTRAL);
        self.command.resize(n, DriveCommand { v: 0.0, curvature: 0.0 });
        self.command_new.resize(n, true);
        self.any_new |= self.command_new.iter().any(|&new| new);
    }

    /// Command body `i`; the control law runs for it before the next step.
    #[inline]
    pub fn set_command(&mut self, i: usize, cmd: DriveCommand) {
        self.command[i] = cmd;
        self.command_new[i] = true;
        self.any_new = true;
    }
}

/// Per-body bookkeeping read once a step: progress and failure, and the rocker-bogie angles.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct BodyRecords {
    pub health: Vec<Health>,
    pub linkage: Vec<LinkageAngles>,
    /// The failure checks' working column (see `stages::detect`).
    pub verdict: Vec<u8>,
    /// The rocker-bogie stage's working columns (see `stages::conform`).
    pub rocker: RockerLanes,
}

/// What the rocker-bogie stage computes before it lifts the wheels: every body's rocker angle
/// with its sine and cosine, both bogie angles, and the six lifted compressions (wheel `k` of
/// [left front, middle, rear, right front, middle, rear] of lane `i` at `k * lanes + i`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RockerLanes {
    pub angle: Vec<f64>,
    pub sin: Vec<f64>,
    pub cos: Vec<f64>,
    pub bogie: [Vec<f64>; 2],
    pub lifted: Vec<f64>,
}

impl RockerLanes {
    pub fn resize(&mut self, n: usize) {
        let [left, right] = &mut self.bogie;
        for c in [&mut self.angle, &mut self.sin, &mut self.cos, left, right] {
            c.resize(n, 0.0);
        }
        self.lifted.resize(6 * n, 0.0);
    }
}

impl BodyRecords {
    pub fn resize(&mut self, n: usize) {
        self.health.resize(n, Health::new(glam::DVec2::ZERO, 0.0));
        self.linkage.resize(n, LinkageAngles::default());
        self.verdict.resize(n, 0);
    }
}

/// Every wheel of every body, slot-major: wheel `slot` of lane `i` is at `slot * lanes + i`.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct WheelLanes {
    pub lanes: usize,
    pub slots: usize,
    // What the control law asks of the wheel (set when the command changes).
    /// Commanded rim speed, m/s.
    pub rim_cmd: Vec<f64>,
    /// sin and cos of the steering angle.
    pub steer_sin: Vec<f64>,
    pub steer_cos: Vec<f64>,
    /// `wheels * dt / m_eff` along and across the wheel, for the implicit tyre stiffness.
    pub implicit_long: Vec<f64>,
    pub implicit_lat: Vec<f64>,
    // Where the wheel meets the ground this step.
    /// Compression for the wheel to touch the ground with the linkage at rest.
    pub raw: Vec<f64>,
    /// Compression after the rocker-bogie lift (equals `raw` without a linkage).
    pub compression: Vec<f64>,
    /// Raw compression of the previous step (the damper's reference).
    pub previous: Vec<f64>,
    /// Upward ground normal and the contact point (world frame).
    pub normal: Lanes3,
    pub point: Lanes3,
    // What the wheel puts on the chassis this step.
    pub force: Lanes3,
    pub load: Vec<f64>,
    /// Actual rim speed (differs from the command when torque-limited), m/s.
    pub rim_speed: Vec<f64>,
    /// Ground speed along the wheel, m/s.
    pub ground_speed: Vec<f64>,
    pub slipping: Vec<bool>,
    /// Scratch: the friction coefficient under each wheel this step, on terrain with friction
    /// patches.
    pub mu: Vec<f64>,
}

impl WheelLanes {
    #[inline(always)]
    pub fn at(&self, slot: usize, lane: usize) -> usize {
        slot * self.lanes + lane
    }
    /// `lanes` bodies of `slots` wheels each; values are kept only when the shape is unchanged.
    pub fn reshape(&mut self, lanes: usize, slots: usize) {
        if (lanes, slots) != (self.lanes, self.slots) {
            *self = WheelLanes {
                lanes,
                slots,
                ..Default::default()
            };
        }
        let n = lanes * slots;
        for c in [
            &mut self.rim_cmd,
            &mut self.steer_sin,
            &mut self.steer_cos,
            &mut self.implicit_long,
            &mut self.implicit_lat,
            &mut self.raw,
            &mut self.compression,
            &mut self.previous,
            &mut self.load,
            &mut self.rim_speed,
            &mut self.ground_speed,
            &mut self.mu,
        ] {
            c.resize(n, 0.0);
        }
        for c in [&mut self.normal, &mut self.point, &mut self.force] {
            c.resize(n);
        }
        self.slipping.resize(n, false);
    }
}

/// Marks a batch entity: a shard of a Monte Carlo batch, stepped by one world.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Batch;
