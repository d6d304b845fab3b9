//! Seeded fractal value noise for rolling hills.

use crate::rng::splitmix64;

/// Sum of `octaves` value-noise layers; output in [-1, 1].
pub struct Fractal {
    pub seed: u64,
    pub wavelength: f64,
    pub octaves: u32,
    pub persistence: f64,
}

impl Fractal {
    pub fn sample(&self, x: f64, y: f64) -> f64 {
        let (mut sum, mut norm, mut amp, mut freq) = (0.0, 0.0, 1.0, 1.0 / self.wavelength);
        for o in 0..self.octaves.max(1) {
            sum += amp * value_noise(self.seed.wrapping_add(o as u64), x * freq, y * freq);
            norm += amp;
            amp *= self.persistence;
            freq *= 2.0;
        }
        sum / norm
    }
}

/// Lattice value in [-1, 1] at integer point (i, j).
fn lattice(seed: u64, i: i64, j: i64) -> f64 {
    let h = splitmix64(seed ^ splitmix64((i as u64) ^ splitmix64(j as u64).rotate_left(17)));
    (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn smooth(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

fn value_noise(seed: u64, x: f64, y: f64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (i, j) = (x0 as i64, y0 as i64);
    let (tx, ty) = (smooth(x - x0), smooth(y - y0));
    let a = lattice(seed, i, j);
    let b = lattice(seed, i + 1, j);
    let c = lattice(seed, i, j + 1);
    let d = lattice(seed, i + 1, j + 1);
    let top = a + (b - a) * tx;
    let bottom = c + (d - c) * tx;
    top + (bottom - top) * ty
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounded_continuous_and_seeded() {
        let f = Fractal {
            seed: 3,
            wavelength: 2.0,
            octaves: 4,
            persistence: 0.5,
        };
        let g = Fractal {
            seed: 4,
            ..Fractal {
                seed: 0,
                wavelength: 2.0,
                octaves: 4,
                persistence: 0.5,
            }
        };
        let mut differs = false;
        for k in 0..500 {
            let (x, y) = (k as f64 * 0.137 - 20.0, k as f64 * 0.071 - 10.0);
            let v = f.sample(x, y);
            assert!((-1.0..=1.0).contains(&v));
            assert!((v - f.sample(x + 1e-6, y)).abs() < 1e-3, "continuous");
            differs |= (v - g.sample(x, y)).abs() > 1e-3;
        }
        assert!(differs);
    }
}
