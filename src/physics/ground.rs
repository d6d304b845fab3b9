//! The terrain as rapier3d sees it: the heightmap as a heightfield collider (rocks are already
//! stamped into it) and the friction field applied per contact manifold through a hook.

use super::rover::{GROUP_GROUND, GROUP_ROVER};
use crate::terrain::{FrictionField, Heightmap};
use rapier3d::parry::utils::Array2;
use rapier3d::prelude::*;
use std::sync::Arc;

/// The heightfield shape of `map`, built once and shared by every run (it is an `Arc`).
///
/// parry's heightfields lie in their local x-z plane with heights along +y; the collider is
/// turned +90 degrees about x so heights point along world +z. Local z then runs along world
/// -y, so parry's row i is our row `ny - 1 - i`.
pub fn heightfield(map: &Heightmap) -> (SharedShape, Pose) {
    let (nx, ny) = (map.nx, map.ny);
    let mut data = vec![0.0f32; nx * ny];
    for i in 0..ny {
        for j in 0..nx {
            // Column-major: (i, j) at i + j * nrows.
            data[i + j * ny] = map.at(j, ny - 1 - i) as f32;
        }
    }
    let (x0, y0, x1, y1) = map.bounds();
    let scale = Vector::new((x1 - x0) as f32, 1.0, (y1 - y0) as f32);
    let shape =
        SharedShape::heightfield_with_flags(Array2::new(ny, nx, data), scale, HeightFieldFlags::FIX_INTERNAL_EDGES);
    let centre = Vector::new(((x0 + x1) / 2.0) as f32, ((y0 + y1) / 2.0) as f32, 0.0);
    let pose = Pose::from_parts(centre, Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2));
    (shape, pose)
}

/// Insert the ground collider with friction `mu` (times the field's patch scale, see
/// [`FrictionHook`]).
pub fn insert(world: &mut PhysicsWorld, shape: &SharedShape, pose: Pose, mu: f32, patched: bool) -> ColliderHandle {
    let hooks = if patched {
        ActiveHooks::MODIFY_SOLVER_CONTACTS
    } else {
        ActiveHooks::empty()
    };
    world.insert_collider(
        ColliderBuilder::new(shape.clone())
            .position(pose)
            .friction(mu)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(InteractionGroups::new(
                GROUP_GROUND,
                GROUP_ROVER,
                InteractionTestMode::And,
            ))
            .active_hooks(hooks),
        None,
    )
}

/// Scales each manifold's friction by the friction field at its first contact point, so
/// patches of the scenario reach the physics engine (rapier keeps one friction per manifold).
pub struct FrictionHook {
    pub field: Arc<FrictionField>,
    pub mu: f32,
}

impl PhysicsHooks for FrictionHook {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        if let Some(m) = context.rigid_mut()
            && let Some(c) = m.solver_contacts.first()
        {
            let p = c.anchor1;
            *m.friction = self.mu * self.field.scale_at(p.x as f64, p.y as f64) as f32;
        }
    }
}
