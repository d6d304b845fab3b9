//! The contact stage's loop, for every wheel of every body, one slot after another (in a slot,
//! lane `i` is body `i`): hardpoint, the ground under it, compression and contact, in one
//! pass. See [`super::dispatch`] for how the loop vectorises; the heightmap lookup does too,
//! through [`Grid`], whose reads cannot branch to a panic.

use super::cut;
use crate::sim::lanes::{FrameView, cut3, matrix_at};
use crate::sim::physics;
use crate::terrain::Grid;
use glam::DVec3;

/// What every body's wheels share.
pub struct Wheels<'a> {
    pub grid: Grid<'a>,
    /// Each slot's hardpoint in the body frame.
    pub hardpoints: &'a [DVec3],
    pub radius: f64,
}

super::kernel! {
    /// Raw compression (also the compression, before any linkage lifts the wheel), ground
    /// normal and contact point of every live body's wheels, from where each hardpoint is in
    /// the world and the ground under it; a failed body's wheels keep what they hold. The
    /// columns hold the slots one after another, as many lanes each as `frame` has.
    pub fn wheels(
        frame: &FrameView,
        wheels: &Wheels,
        raw: &mut [f64],
        compression: &mut [f64],
        nx: &mut [f64],
        ny: &mut [f64],
        nz: &mut [f64],
        px: &mut [f64],
        py: &mut [f64],
        pz: &mut [f64],
    ) {
        let n = frame.alive.len();
        let p = frame.p.cut(n);
        let rotation = cut3(&frame.rotation, n);
        let alive = &frame.alive[..n];
        for (slot, &hardpoint) in wheels.hardpoints.iter().enumerate() {
            cut!(n, slot slot; raw, compression);
            cut!(n, slot slot; nx, ny, nz);
            cut!(n, slot slot; px, py, pz);
            for i in 0..n {
                let rotation = matrix_at(&rotation, i);
                let hp = p.get(i) + rotation * hardpoint;
                // Failed bodies' lanes are looked up too (their hardpoints are finite or clamp
                // into the map), and their results dropped below.
                let (gh, gx, gy) = wheels.grid.height_and_gradient(hp.x, hp.y);
                let r = physics::raw_compression(hp, rotation.z_axis.z, gh, wheels.radius);
                let normal = DVec3::new(-gx, -gy, 1.0).normalize();
                let keep = |new: f64, old: f64| if alive[i] { new } else { old };
                raw[i] = keep(r, raw[i]);
                compression[i] = keep(r, compression[i]);
                nx[i] = keep(normal.x, nx[i]);
                ny[i] = keep(normal.y, ny[i]);
                nz[i] = keep(normal.z, nz[i]);
                px[i] = keep(hp.x, px[i]);
                py[i] = keep(hp.y, py[i]);
                pz[i] = keep(gh, pz[i]);
            }
        }
    }
}
