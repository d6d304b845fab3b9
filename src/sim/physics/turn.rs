//! The orientation update of a chassis step: the step's rotation vector applied to the
//! orientation as a quaternion; and the trigonometry of the small angles a step meets (half of
//! its turn, the rocker's angle) in a form that vectorises.

use glam::{DQuat, DVec3};

/// `q` turned by the rotation vector `turn` (its length `angle`, and the sine and cosine of
/// half of it): `DQuat::from_scaled_axis(turn) * q`, normalised, with the trigonometry passed
/// in so that a batch can take it out of its vectorised loops.
#[inline(always)]
pub fn turned(q: DQuat, turn: DVec3, angle: f64, (sin, cos): (f64, f64)) -> DQuat {
    let spin = if angle == 0.0 {
        DQuat::IDENTITY
    } else {
        let v = (turn / angle) * sin;
        DQuat::from_xyzw(v.x, v.y, v.z, cos)
    };
    (spin * q).normalize()
}

/// The half-turn of a step is at most this in practice (1/16 rad: 25 rad/s at the default 5
/// ms), and so is a rocker angle on all but the roughest ground; up to it the series of
/// [`small_sin_cos`] are within an ulp of libm.
pub const SMALL_ANGLE: f64 = 0.0625;

/// Sine and cosine of `x`: by the series of [`small_sin_cos`] where `x` is small, so that a
/// batch computes them in its vector loops; by libm beyond that, and for NaN. The one-body step
/// and the batch both use it, and so they agree bit for bit.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if is_small_angle(x) {
        small_sin_cos(x)
    } else {
        x.sin_cos()
    }
}

/// Whether [`sin_cos`] takes the series for `x` (false for NaN).
#[inline(always)]
pub fn is_small_angle(x: f64) -> bool {
    x.abs() <= SMALL_ANGLE
}

/// Sine and cosine of `h` for |h| <= [`SMALL_ANGLE`], by their Taylor series to the h^9 and
/// h^8 terms: the first term left out is below 1e-19 of the result, so what remains is the
/// rounding of a few operations (within 1 ulp of libm, `small_sin_cos_is_within_an_ulp_of_libm`).
/// Plain arithmetic, so it vectorises where libm's calls do not.
#[inline(always)]
pub fn small_sin_cos(h: f64) -> (f64, f64) {
    let h2 = h * h;
    // h (1 + ...), not h + h^3 (...): the product keeps the sign of -0, as libm does.
    let sin = h * (1.0 + h2 * (-1.0 / 6.0 + h2 * (1.0 / 120.0 + h2 * (-1.0 / 5040.0 + h2 * (1.0 / 362880.0)))));
    let cos = 1.0 + h2 * (-0.5 + h2 * (1.0 / 24.0 + h2 * (-1.0 / 720.0 + h2 * (1.0 / 40320.0))));
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two finite doubles of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn small_sin_cos_is_within_an_ulp_of_libm() {
        let mut worst = (0, 0);
        // Evenly over the range, and densely near 0 where the relative error of sin matters.
        let even = (-100_000..=100_000).map(|k| SMALL_ANGLE * k as f64 / 100_000.0);
        let tiny = (1..2_000).map(|k| SMALL_ANGLE * 0.99f64.powi(k));
        for h in even.chain(tiny).chain([f64::MIN_POSITIVE, 1e-300, 0.0, -0.0]) {
            let (s, c) = small_sin_cos(h);
            let (ls, lc) = h.sin_cos();
            assert_eq!(s.is_sign_negative(), ls.is_sign_negative(), "{h}");
            worst = (worst.0.max(ulps(s, ls)), worst.1.max(ulps(c, lc)));
        }
        assert!(worst.0 <= 1 && worst.1 <= 1, "sin, cos off by {worst:?} ulp");
    }

    #[test]
    fn sin_cos_leaves_large_angles_and_nan_to_libm() {
        for x in [0.1, -1.5, 50.0] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        for x in [f64::NAN, f64::INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan());
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
    }
}
