//! The contact stage's loops, for one wheel slot of every body (lane `i` is body `i`). See
//! [`super::dispatch`] for how these loops vectorise; the heightmap lookup does through
//! [`Grid`], whose reads are gathers.

use crate::sim::lanes::{FrameView, View3, cut3, matrix_at};
use crate::sim::physics;
use crate::terrain::Grid;
use glam::DVec3;

super::dispatch! {
    /// Where the wheel's hardpoint (body frame) is in the world, for every lane.
    pub fn hardpoints(frame: &FrameView, hardpoint: DVec3, hx: &mut [f64], hy: &mut [f64], hz: &mut [f64]) {
        let n = hx.len();
        let (hy, hz) = (&mut hy[..n], &mut hz[..n]);
        let (px, py, pz) = (&frame.p.x[..n], &frame.p.y[..n], &frame.p.z[..n]);
        let rotation = cut3(&frame.rotation, n);
        for i in 0..n {
            let rotation = matrix_at(&rotation, i);
            let hp = DVec3::new(px[i], py[i], pz[i]) + rotation * hardpoint;
            (hx[i], hy[i], hz[i]) = (hp.x, hp.y, hp.z);
        }
    }
}

super::dispatch! {
    /// The ground under every lane's hardpoint: height, dh/dx and dh/dy. Failed bodies' lanes
    /// are looked up too (their hardpoints are finite or clamp into the map), and ignored.
    pub fn ground(grid: &Grid, hardpoint: View3, h: &mut [f64], dx: &mut [f64], dy: &mut [f64]) {
        let n = h.len();
        let (dx, dy) = (&mut dx[..n], &mut dy[..n]);
        let (x, y) = (&hardpoint.x[..n], &hardpoint.y[..n]);
        for i in 0..n {
            (h[i], dx[i], dy[i]) = grid.height_and_gradient(x[i], y[i]);
        }
    }
}

super::dispatch! {
    /// Raw compression (also the compression, before any linkage lifts the wheel), ground
    /// normal and contact point of every live lane, from its hardpoint and the ground under it
    /// (`ground`: height, dh/dx, dh/dy); a failed body's lanes keep what they hold.
    pub fn compressions(
        frame: &FrameView,
        wheel_radius: f64,
        hardpoint: View3,
        ground: View3,
        raw: &mut [f64],
        compression: &mut [f64],
        nx: &mut [f64],
        ny: &mut [f64],
        nz: &mut [f64],
        px: &mut [f64],
        py: &mut [f64],
        pz: &mut [f64],
    ) {
        let n = raw.len();
        let compression = &mut compression[..n];
        let (nx, ny, nz) = (&mut nx[..n], &mut ny[..n], &mut nz[..n]);
        let (px, py, pz) = (&mut px[..n], &mut py[..n], &mut pz[..n]);
        let (hx, hy, hz) = (&hardpoint.x[..n], &hardpoint.y[..n], &hardpoint.z[..n]);
        let (gh, gx, gy) = (&ground.x[..n], &ground.y[..n], &ground.z[..n]);
        let (up_z, alive) = (&frame.rotation[2].z[..n], &frame.alive[..n]);
        for i in 0..n {
            let hp = DVec3::new(hx[i], hy[i], hz[i]);
            let r = physics::raw_compression(hp, up_z[i], gh[i], wheel_radius);
            let normal = DVec3::new(-gx[i], -gy[i], 1.0).normalize();
            let keep = |new: f64, old: f64| if alive[i] { new } else { old };
            raw[i] = keep(r, raw[i]);
            compression[i] = keep(r, compression[i]);
            nx[i] = keep(normal.x, nx[i]);
            ny[i] = keep(normal.y, ny[i]);
            nz[i] = keep(normal.z, nz[i]);
            px[i] = keep(hp.x, px[i]);
            py[i] = keep(hp.y, py[i]);
            pz[i] = keep(gh[i], pz[i]);
        }
    }
}
