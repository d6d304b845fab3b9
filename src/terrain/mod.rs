//! Terrain: the heightmap, where rocks stand, and how friction varies over the ground.

mod friction;
pub mod generate;
mod heightmap;
pub mod io;

pub use friction::{FrictionField, FrictionPatch};
pub use generate::{GeneratedTerrain, Layer, Rock};
pub use heightmap::{Grid, Heightmap};

/// Everything a simulator needs to know about the ground.
#[derive(Clone, Debug, PartialEq)]
pub struct Terrain {
    pub map: Heightmap,
    pub friction: FrictionField,
}

impl Terrain {
    pub fn new(map: Heightmap) -> Terrain {
        Terrain {
            map,
            friction: FrictionField::uniform(),
        }
    }
}
