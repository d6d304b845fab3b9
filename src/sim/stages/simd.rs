//! Which copy of the lane loops runs. Each stage with lane loops is compiled three times
//! ([`dispatch`]): for x86-64's baseline, for AVX2 and for AVX-512 (x86-64-v4's set), and the
//! widest copy the CPU has runs, up to a ceiling a caller may lower ([`limit`]). The baseline
//! (SSE2, two f64 per register) leaves the loops scalar under LLVM's cost model; AVX2 runs four
//! bodies per instruction and AVX-512 eight, with native gathers for the heightmap's samples.
//! Every loop runs a block of [`crate::sim::lanes::BLOCK`] bodies, a whole number of vectors
//! at every level, so none ends on a scalar tail. Every copy gives the same bits: the loops
//! call the scalar physics of [`crate::sim::physics`], IEEE addition, multiplication,
//! division and square root are exact in every lane, and Rust never fuses a multiply and an
//! add on its own (tests compare the copies on batches with failing, slipping and spinning
//! bodies).

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU8, Ordering};

/// A copy of the lane loops, narrowest first (`--simd baseline|avx2|avx512` on the CLI).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, clap::ValueEnum)]
pub enum Simd {
    /// x86-64's baseline (SSE2), or any other architecture: scalar loops.
    Baseline,
    /// AVX2 and its implied features: four f64 lanes.
    Avx2,
    /// AVX-512 F, BW, CD, DQ and VL (x86-64-v4): eight f64 lanes.
    Avx512,
}

impl Simd {
    /// Every level, narrowest first.
    pub const ALL: [Simd; 3] = [Simd::Baseline, Simd::Avx2, Simd::Avx512];

    /// How users and reports name it.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Baseline => "baseline",
            Simd::Avx2 => "AVX2",
            Simd::Avx512 => "AVX-512",
        }
    }

    /// Bodies one instruction of its lane loops advances.
    pub fn lanes(self) -> usize {
        match self {
            Simd::Baseline => 1,
            Simd::Avx2 => 4,
            Simd::Avx512 => 8,
        }
    }
}

/// The widest level the lane loops may take (see [`limit`]).
static CEILING: AtomicU8 = AtomicU8::new(Simd::Avx512 as u8);

/// Let the lane loops take no copy wider than `ceiling` (the default is the widest). The
/// results are the same bits at every level; this exists so that a test, a benchmark or a user
/// in doubt can compare them.
pub fn limit(ceiling: Simd) {
    CEILING.store(ceiling as u8, Ordering::Relaxed);
}

/// The widest level this CPU runs, found once.
pub fn available() -> Simd {
    static FOUND: OnceLock<Simd> = OnceLock::new();
    *FOUND.get_or_init(detect)
}

#[cfg(target_arch = "x86_64")]
fn detect() -> Simd {
    use std::arch::is_x86_feature_detected as has;
    if has!("avx512f") && has!("avx512bw") && has!("avx512cd") && has!("avx512dq") && has!("avx512vl") {
        Simd::Avx512
    } else if has!("avx2") {
        Simd::Avx2
    } else {
        Simd::Baseline
    }
}

#[cfg(not(target_arch = "x86_64"))]
fn detect() -> Simd {
    Simd::Baseline
}

/// The level the lane loops take now: the CPU's widest, up to the ceiling.
#[inline]
pub fn current() -> Simd {
    let ceiling = match CEILING.load(Ordering::Relaxed) {
        0 => Simd::Baseline,
        1 => Simd::Avx2,
        _ => Simd::Avx512,
    };
    available().min(ceiling)
}

/// Defines the function `$name` with the body given, compiled once per [`Simd`] level; the
/// [`current`] level's copy runs.
///
/// What is compiled per level is a whole burst of steps ([`super::steps`]), its stages and
/// their loops inlined ([`super::kernel`]): the columns reach the loops without crossing a
/// call, and the setup a stage repeats every step shrinks (docs/BENCHMARKS.md). One loop keeps
/// copies of its own, called from its stage: the detection's verdicts. Inlined, it loses more
/// per body than the call costs.
macro_rules! dispatch {
    ($(#[$m:meta])* $vis:vis fn $name:ident ( $($arg:ident : $ty:ty),* $(,)? ) $body:block) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn kernel($($arg: $ty),*) $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                #[allow(clippy::too_many_arguments)]
                fn avx2($($arg: $ty),*) {
                    kernel($($arg),*)
                }
                #[target_feature(enable = "avx512f,avx512bw,avx512cd,avx512dq,avx512vl")]
                #[allow(clippy::too_many_arguments)]
                fn avx512($($arg: $ty),*) {
                    kernel($($arg),*)
                }
                use $crate::sim::stages::simd::{Simd, current};
                match current() {
                    // SAFETY: `current` never exceeds what `available` found on this CPU, and
                    // each copy is compiled for exactly its level's features.
                    Simd::Avx512 => return unsafe { avx512($($arg),*) },
                    Simd::Avx2 => return unsafe { avx2($($arg),*) },
                    Simd::Baseline => {}
                }
            }
            kernel($($arg),*)
        }
    };
}
pub(crate) use dispatch;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ceiling_bounds_the_level_and_the_cpu_bounds_both() {
        for ceiling in Simd::ALL {
            limit(ceiling);
            assert_eq!(current(), ceiling.min(available()));
        }
        limit(Simd::Avx512);
        assert_eq!(current(), available());
    }
}
