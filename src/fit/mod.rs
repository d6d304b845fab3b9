//! `prrt fit`: find the planning model's parameters from executions (PAPER.md §6, the paper's
//! next step). Every training log is replayed on the internal simulator with a candidate
//! vehicle; Nelder-Mead (argmin) moves the candidate to the smallest mean along-track error.
//! Held-out logs judge the result, and the spread of per-log optima of the response terms
//! gives the priors a scenario can carry as model uncertainty.

pub mod logs;
pub mod params;
pub mod rollout;

pub use logs::{Group, expand, load};
pub use params::Param;
pub use rollout::{Residual, Track};

use crate::sim::SimModel;
use crate::vehicle::VehicleSpec;
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The default parameter set: the paper's list and every response term.
pub const DEFAULT_PARAMS: [Param; 11] = Param::ALL;

/// Why a fit could not run: the optimiser refused its setup or failed.
#[derive(Debug, thiserror::Error)]
#[error("optimiser (argmin Nelder-Mead): {0}")]
pub struct FitError(String);

/// What a fit is asked to do.
#[derive(Clone, Debug)]
pub struct FitSpec {
    pub params: Vec<Param>,
    /// Cost evaluations the optimiser may spend (each replays every training log).
    pub max_evals: usize,
}

/// The residuals of one log set for the starting and the fitted vehicle.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub before: Vec<Residual>,
    pub after: Vec<Residual>,
}

/// A parameter's prior as the per-log optima spread it: `mean ± std` within `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    pub param: Param,
    pub mean: f64,
    pub std: f64,
    pub lo: f64,
    pub hi: f64,
    /// How much of the run-to-run residual the term explains: the mean drop of a log's
    /// along-track error when the term is fitted to that log alone, m.
    pub explained: f64,
    /// Recommended as model uncertainty (see [`recommend`]).
    pub recommended: bool,
}

/// Which spread to carry as uncertainty: the term that explains the most. Each term's spread
/// is measured as if it alone varied, so carrying several would count the same run-to-run
/// variation several times (measured in docs/FITTING.md: four terms at std/2 calibrated worse
/// than the best one alone).
pub fn recommend(spreads: &mut [Spread]) {
    let best = spreads
        .iter()
        .enumerate()
        .filter(|(_, s)| s.explained > 0.0)
        .max_by(|a, b| a.1.explained.total_cmp(&b.1.explained))
        .map(|(i, _)| i);
    for (i, s) in spreads.iter_mut().enumerate() {
        s.recommended = Some(i) == best;
    }
}

/// What a fit found.
#[derive(Clone, Debug)]
pub struct Fitted {
    pub vehicle: VehicleSpec,
    /// (parameter, starting value, fitted value).
    pub values: Vec<(Param, f64, f64)>,
    pub train: Comparison,
    pub held_out: Comparison,
    pub spreads: Vec<Spread>,
    pub evals: usize,
}

/// Replay every group's tracks with `vehicle`, residuals in group order.
pub fn residuals(vehicle: &VehicleSpec, groups: &[Group]) -> Vec<Residual> {
    groups
        .iter()
        .flat_map(|g| rollout::replay(&model(vehicle, g), &g.tracks))
        .collect()
}

fn model(vehicle: &VehicleSpec, g: &Group) -> Arc<SimModel> {
    let l = &g.loaded;
    Arc::new(SimModel::new(
        vehicle,
        Arc::new(l.terrain.clone()),
        l.scenario.obstacles.keep_out.clone(),
        l.scenario.simulator.clone(),
    ))
}

/// The cost the optimiser sees: the mean along-track error over the training logs, with the
/// unit cube's walls as a steep quadratic penalty (Nelder-Mead has no bounds of its own).
struct Objective<'a> {
    base: &'a VehicleSpec,
    params: &'a [Param],
    groups: &'a [Group],
    evals: AtomicUsize,
}

impl Objective<'_> {
    fn at(&self, u: &[f64]) -> f64 {
        self.evals.fetch_add(1, Ordering::Relaxed);
        let v = params::apply(self.base, self.params, u);
        let outside: f64 = u.iter().map(|x| (x - x.clamp(0.0, 1.0)).powi(2)).sum();
        rollout::mean(&residuals(&v, self.groups)).along + 10.0 * outside
    }
}

/// By reference: the evaluation count outlives each optimiser round.
impl CostFunction for &Objective<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(self.at(u))
    }
}

/// Fit `spec.params` of `base` to the `train` logs and compare on `held_out`.
pub fn fit(base: &VehicleSpec, train: &[Group], held_out: &[Group], spec: &FitSpec) -> Result<Fitted, FitError> {
    let d = spec.params.len();
    let objective = Objective {
        base,
        params: &spec.params,
        groups: train,
        evals: AtomicUsize::new(0),
    };
    let start: Vec<f64> = spec.params.iter().map(|p| p.unit(base, p.get(base))).collect();
    // Two rounds: a simplex of 0.2 steps around the start, then a fresh, smaller one around
    // the first round's best (Nelder-Mead's usual restart against a collapsed simplex).
    let mut best = start;
    for step in [0.2, 0.07] {
        let used = objective.evals.load(Ordering::Relaxed);
        let budget = spec.max_evals.saturating_sub(used);
        if budget < d + 2 {
            break;
        }
        let simplex = simplex(&best, step);
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-5)
            .map_err(|e| FitError(e.to_string()))?;
        // An iteration costs one to two evaluations, a shrink d more; the cap is on iterations.
        let iters = ((budget - d - 1) as u64 * 2 / 3).max(1);
        let res = Executor::new(&objective, solver)
            .configure(|s| s.max_iters(iters))
            .run()
            .map_err(|e| FitError(e.to_string()))?;
        if let Some(p) = res.state().get_best_param() {
            best = p.iter().map(|x| x.clamp(0.0, 1.0)).collect();
        }
    }
    let vehicle = params::apply(base, &spec.params, &best);
    let values = spec.params.iter().map(|&p| (p, p.get(base), p.get(&vehicle))).collect();
    let compare = |groups: &[Group]| Comparison {
        before: residuals(base, groups),
        after: residuals(&vehicle, groups),
    };
    let train_cmp = compare(train);
    let spreads = spreads(&vehicle, &spec.params, train, &train_cmp.after);
    Ok(Fitted {
        train: train_cmp,
        held_out: compare(held_out),
        values,
        spreads,
        evals: objective.evals.load(Ordering::Relaxed),
        vehicle,
    })
}

/// The start and one vertex `step` along each axis, turned inward at the cube's upper wall.
fn simplex(u: &[f64], step: f64) -> Vec<Vec<f64>> {
    let mut out = vec![u.to_vec()];
    for i in 0..u.len() {
        let mut v = u.to_vec();
        v[i] = if u[i] + step <= 1.0 { u[i] + step } else { u[i] - step };
        out.push(v);
    }
    out
}

/// Points per axis of the per-log scan.
const SCAN: usize = 13;
/// Half-width of the per-log scan in unit coordinates: wide enough that few logs' optima sit
/// on its edge (an edge would understate the spread).
const SCAN_HALF: f64 = 0.3;

/// For each response term among `params`, the value that best fits each training log on its
/// own (the others held at the fit), scanned over ±[`SCAN_HALF`] in unit coordinates; their
/// spread is what the data say about the term's variation from run to run. `at_fit` are the
/// training residuals of `fitted`.
fn spreads(fitted: &VehicleSpec, params: &[Param], train: &[Group], at_fit: &[Residual]) -> Vec<Spread> {
    let mut out = Vec::new();
    for &p in params.iter().filter(|p| p.term().is_some()) {
        let u0 = p.unit(fitted, p.get(fitted));
        let runs: Vec<(f64, Vec<Residual>)> = (0..SCAN)
            .map(|k| {
                let u = (u0 - SCAN_HALF + 2.0 * SCAN_HALF * k as f64 / (SCAN - 1) as f64).clamp(0.0, 1.0);
                let mut v = fitted.clone();
                let x = p.value(fitted, u);
                p.set(&mut v, x);
                (x, residuals(&v, train))
            })
            .collect();
        // Per log: the scanned value with the smallest error, and that error.
        let best: Vec<(f64, f64)> = (0..at_fit.len())
            .map(|i| {
                runs.iter()
                    .map(|(x, r)| (*x, r[i].along))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap_or((p.get(fitted), at_fit[i].along))
            })
            .collect();
        let n = best.len().max(1) as f64;
        let explained = at_fit.iter().zip(&best).map(|(r, b)| r.along - b.1).sum::<f64>() / n;
        let mean = best.iter().map(|b| b.0).sum::<f64>() / n;
        let var = best.iter().map(|b| (b.0 - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        let (lo, hi) = (runs[0].0.min(runs[SCAN - 1].0), runs[0].0.max(runs[SCAN - 1].0));
        out.push(Spread {
            param: p,
            mean: p.get(fitted),
            std: var.sqrt(),
            lo,
            hi,
            explained: explained.max(0.0),
            recommended: false,
        });
    }
    recommend(&mut out);
    out
}
