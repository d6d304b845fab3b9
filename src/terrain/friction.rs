//! Spatial friction: where the ground is more or less grippy than the scenario's friction value.
//!
//! The planner's uncertain parameter is one friction coefficient per particle (the prior);
//! patches scale it locally (sand, bedrock), so `mu(x, y) = mu_particle * scale(x, y)`.

use crate::geom::Shape;
use serde::{Deserialize, Serialize};

/// A region whose friction is `scale` times the particle's friction value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionPatch {
    pub shape: Shape,
    pub scale: f64,
}

/// Friction multipliers over the map: 1 everywhere unless a patch says otherwise; where patches
/// overlap, the last one listed wins.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrictionField {
    pub patches: Vec<FrictionPatch>,
}

impl FrictionField {
    pub fn uniform() -> Self {
        FrictionField::default()
    }

    #[inline]
    pub fn scale_at(&self, x: f64, y: f64) -> f64 {
        self.patches
            .iter()
            .rev()
            .find(|p| p.shape.contains(x, y))
            .map_or(1.0, |p| p.scale)
    }

    pub fn is_uniform(&self) -> bool {
        self.patches.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patches_scale_and_last_wins() {
        let f = FrictionField {
            patches: vec![
                FrictionPatch {
                    shape: Shape::Disc {
                        center: (0.0, 0.0),
                        radius: 2.0,
                    },
                    scale: 0.5,
                },
                FrictionPatch {
                    shape: Shape::Disc {
                        center: (1.0, 0.0),
                        radius: 0.5,
                    },
                    scale: 1.5,
                },
            ],
        };
        assert_eq!(f.scale_at(5.0, 5.0), 1.0);
        assert_eq!(f.scale_at(-1.0, 0.0), 0.5);
        assert_eq!(f.scale_at(1.0, 0.0), 1.5);
        assert!(FrictionField::uniform().is_uniform());
    }
}
