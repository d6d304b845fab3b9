//! A batch's data as structure-of-arrays components, in blocks of [`BLOCK`] bodies. Each block
//! is one entity; each of its bodies is a lane (an index into every column) and each wheel a
//! (slot, lane) pair, stored slot-major so that one wheel slot of the block's bodies sits in one
//! contiguous run. The stages then stream through columns in lane order, which the compiler
//! vectorises where the arithmetic allows, instead of hopping between wheel and body entities
//! through lookups.
//!
//! Every column of a block is a fixed-size array inside its component, not a vector of its own:
//! the lane loops then know every length at compile time, and every column sits at a constant
//! offset from the component. A loop holds one pointer per component, not one per column, and
//! cuts, checks and spills nothing when it starts: with a vector per column that setup, paid by
//! every loop of every step whatever the batch's size, was most of the fixed cost that kept two
//! threads from twice one thread's speed (docs/BENCHMARKS.md, "Blocks").

use super::components::{Health, LinkageAngles};
use super::physics::{self, RigidState};
use crate::control::DriveCommand;
use crate::vehicle::Response;
use bevy_ecs::prelude::*;
use glam::{DMat3, DQuat, DVec3};

/// Bodies in a block: one AVX-512 vector of f64, two of AVX2's. A batch takes whole blocks; the
/// lanes past its last body are failed copies of it (`SimWorld::load_drawn`).
pub const BLOCK: usize = 8;
/// Wheel lanes in a block: every slot of the widest vehicle (`MAX_WHEELS`).
pub const WHEEL_LANES: usize = super::MAX_WHEELS * BLOCK;

/// The blocks a batch of `bodies` takes.
pub fn blocks(bodies: usize) -> usize {
    bodies.div_ceil(BLOCK)
}

/// Three coordinates of every lane (of a block's bodies, or of its wheels with `N` =
/// [`WHEEL_LANES`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Lanes3<const N: usize = BLOCK> {
    pub x: [f64; N],
    pub y: [f64; N],
    pub z: [f64; N],
}

impl<const N: usize> Default for Lanes3<N> {
    fn default() -> Self {
        Lanes3 {
            x: [0.0; N],
            y: [0.0; N],
            z: [0.0; N],
        }
    }
}

impl<const N: usize> Lanes3<N> {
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
}

/// A quaternion per lane (the identity by default).
#[derive(Clone, Debug, PartialEq)]
pub struct LanesQuat {
    pub x: [f64; BLOCK],
    pub y: [f64; BLOCK],
    pub z: [f64; BLOCK],
    pub w: [f64; BLOCK],
}

impl Default for LanesQuat {
    fn default() -> Self {
        let one = DQuat::IDENTITY;
        LanesQuat {
            x: [one.x; BLOCK],
            y: [one.y; BLOCK],
            z: [one.z; BLOCK],
            w: [one.w; BLOCK],
        }
    }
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
}

/// The chassis columns a wheel stage reads, cut to the block's length.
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
    pub alive: [bool; BLOCK],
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
    pub moved: [f64; BLOCK],
    pub finite: [bool; BLOCK],
    /// A live lane whose half-turn is beyond the small-angle series: stepped apart.
    pub large: [bool; BLOCK],
}

impl ChassisLanes {
    /// The lanes: a block's, always [`BLOCK`], known to the compiler.
    #[inline(always)]
    pub const fn len(&self) -> usize {
        BLOCK
    }
    pub const fn is_empty(&self) -> bool {
        false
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
#[derive(Component, Clone, Debug, PartialEq)]
pub struct BodyTerms {
    /// The body's friction coefficient times its response's friction scale.
    pub mu: [f64; BLOCK],
    /// The response's slip stiffness and rolling resistance, as columns for the tyre stage.
    pub slip: [f64; BLOCK],
    /// The response's lateral hold (0: the ideal slip law).
    pub hold: [f64; BLOCK],
    pub rolling: [f64; BLOCK],
    pub response: [Response; BLOCK],
    pub command: [DriveCommand; BLOCK],
    /// The command changed since the control law last ran for this body.
    pub command_new: [bool; BLOCK],
    /// Some body's command changed since the control law last ran: most steps change none,
    /// and then the control stage skips its pass over the bodies.
    pub any_new: bool,
}

/// A new block's terms: the neutral response, stopped, and the control law still to run.
impl Default for BodyTerms {
    fn default() -> Self {
        BodyTerms {
            mu: [1.0; BLOCK],
            slip: [Response::NEUTRAL.slip_stiffness; BLOCK],
            hold: [0.0; BLOCK],
            rolling: [0.0; BLOCK],
            response: [Response::NEUTRAL; BLOCK],
            command: [DriveCommand { v: 0.0, curvature: 0.0 }; BLOCK],
            command_new: [true; BLOCK],
            any_new: true,
        }
    }
}

impl BodyTerms {
    /// Command body `i`; the control law runs for it before the next step.
    #[inline]
    pub fn set_command(&mut self, i: usize, cmd: DriveCommand) {
        self.command[i] = cmd;
        self.command_new[i] = true;
        self.any_new = true;
    }
}

/// Per-body bookkeeping read once a step: progress and failure, and the rocker-bogie angles.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct BodyRecords {
    pub health: [Health; BLOCK],
    pub linkage: [LinkageAngles; BLOCK],
    /// The failure checks' working column (see `stages::detect`).
    pub verdict: [u8; BLOCK],
    /// The rocker-bogie stage's working columns (see `stages::conform`).
    pub rocker: RockerLanes,
}

impl Default for BodyRecords {
    fn default() -> Self {
        BodyRecords {
            health: [Health::new(glam::DVec2::ZERO, 0.0); BLOCK],
            linkage: [LinkageAngles::default(); BLOCK],
            verdict: [0; BLOCK],
            rocker: RockerLanes::default(),
        }
    }
}

/// What the rocker-bogie stage computes before it lifts the wheels: every body's rocker angle
/// with its sine and cosine, both bogie angles, and the six lifted compressions (wheel `k` of
/// [left front, middle, rear, right front, middle, rear] of lane `i` at `k * BLOCK + i`).
#[derive(Clone, Debug, PartialEq)]
pub struct RockerLanes {
    pub angle: [f64; BLOCK],
    pub sin: [f64; BLOCK],
    pub cos: [f64; BLOCK],
    pub bogie: [[f64; BLOCK]; 2],
    pub lifted: [f64; 6 * BLOCK],
}

impl Default for RockerLanes {
    fn default() -> Self {
        RockerLanes {
            angle: [0.0; BLOCK],
            sin: [0.0; BLOCK],
            cos: [0.0; BLOCK],
            bogie: [[0.0; BLOCK]; 2],
            lifted: [0.0; 6 * BLOCK],
        }
    }
}

/// Every wheel of a block's bodies, slot-major: wheel `slot` of lane `i` is at
/// `slot * BLOCK + i`, for the first `slots` slots.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct WheelLanes {
    pub slots: usize,
    // What the control law asks of the wheel (set when the command changes).
    /// Commanded rim speed, m/s.
    pub rim_cmd: [f64; WHEEL_LANES],
    /// sin and cos of the steering angle.
    pub steer_sin: [f64; WHEEL_LANES],
    pub steer_cos: [f64; WHEEL_LANES],
    /// `wheels * dt / m_eff` along and across the wheel, for the implicit tyre stiffness.
    pub implicit_long: [f64; WHEEL_LANES],
    pub implicit_lat: [f64; WHEEL_LANES],
    // Where the wheel meets the ground this step.
    /// Compression for the wheel to touch the ground with the linkage at rest.
    pub raw: [f64; WHEEL_LANES],
    /// Compression after the rocker-bogie lift (equals `raw` without a linkage).
    pub compression: [f64; WHEEL_LANES],
    /// Raw compression of the previous step (the damper's reference).
    pub previous: [f64; WHEEL_LANES],
    /// Upward ground normal and the contact point (world frame).
    pub normal: Lanes3<WHEEL_LANES>,
    pub point: Lanes3<WHEEL_LANES>,
    // What the wheel puts on the chassis this step.
    pub force: Lanes3<WHEEL_LANES>,
    pub load: [f64; WHEEL_LANES],
    /// Actual rim speed (differs from the command when torque-limited), m/s.
    pub rim_speed: [f64; WHEEL_LANES],
    /// Ground speed along the wheel, m/s.
    pub ground_speed: [f64; WHEEL_LANES],
    pub slipping: [bool; WHEEL_LANES],
    /// Scratch: the friction coefficient under each wheel this step, on terrain with friction
    /// patches.
    pub mu: [f64; WHEEL_LANES],
}

impl Default for WheelLanes {
    fn default() -> Self {
        let zero = [0.0; WHEEL_LANES];
        WheelLanes {
            slots: 0,
            rim_cmd: zero,
            steer_sin: zero,
            steer_cos: zero,
            implicit_long: zero,
            implicit_lat: zero,
            raw: zero,
            compression: zero,
            previous: zero,
            normal: Lanes3::default(),
            point: Lanes3::default(),
            force: Lanes3::default(),
            load: zero,
            rim_speed: zero,
            ground_speed: zero,
            slipping: [false; WHEEL_LANES],
            mu: zero,
        }
    }
}

impl WheelLanes {
    #[inline(always)]
    pub fn at(&self, slot: usize, lane: usize) -> usize {
        slot * BLOCK + lane
    }
    /// A block of bodies with `slots` wheels each; values are kept only when that is unchanged.
    pub fn reshape(&mut self, slots: usize) {
        if slots != self.slots {
            *self = WheelLanes {
                slots,
                ..Default::default()
            };
        }
    }
}

/// Marks a block entity: eight bodies of a shard of a Monte Carlo batch, stepped by one world.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct Batch;
