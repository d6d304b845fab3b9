//! How far predicted success probabilities are from what happened: the reliability diagram's
//! bins with binomial intervals, the expected calibration error and the Brier score. These are
//! the numbers a user decides on, so they are computed over executions (a plan executed n
//! times counts n times), the way the forecasting literature scores a probability.

/// One plan's prediction and outcome: (predicted P_succ, executions, successes).
pub type Outcome = (f64, usize, usize);

/// One bin of predicted probability `[lo, hi)` (the last bin includes 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Bin {
    pub lo: f64,
    pub hi: f64,
    pub plans: usize,
    pub executions: usize,
    pub successes: usize,
    /// Mean prediction, weighted by executions.
    pub predicted: f64,
    pub observed: f64,
    /// 95 % Wilson score interval of the observed rate: inside [0, 1] by construction, and
    /// honest for rates near 0 or 1 where the normal interval is not.
    pub interval: (f64, f64),
    /// The Wilson interval widened by the plan-to-plan spread ([`Scores::plan_sd`]): a bin's
    /// executions are not independent draws, since the 30 runs of one plan share that plan's
    /// model error, so a bin of few plans is less certain than its execution count says.
    pub plan_interval: (f64, f64),
}

impl Bin {
    /// Whether the mean prediction lies inside the observed rate's 95 % interval.
    pub fn consistent(&self) -> bool {
        self.interval.0 <= self.predicted && self.predicted <= self.interval.1
    }

    /// The same against [`Bin::plan_interval`].
    pub fn consistent_with_spread(&self) -> bool {
        self.plan_interval.0 <= self.predicted && self.predicted <= self.plan_interval.1
    }
}

/// The scores of a set of outcomes.
#[derive(Clone, Debug, PartialEq)]
pub struct Scores {
    pub executions: usize,
    /// Observed success rate over all executions.
    pub observed: f64,
    /// Mean prediction over all executions.
    pub predicted: f64,
    /// Expected calibration error: sum over bins of (executions share) x |observed - predicted|.
    pub ece: f64,
    /// Mean squared difference between prediction and outcome (0 or 1).
    pub brier: f64,
    /// The Brier score of predicting the observed mean rate every time: calibrated but
    /// uninformative, the bar a useful prediction must beat.
    pub brier_constant: f64,
    /// Spread (sd) of the plans' true success rates about their predictions, net of the
    /// binomial noise of their executions (method of moments; 0 with fewer than two plans):
    /// how well the model ranks single plans, which no number of executions averages away.
    pub plan_sd: f64,
    /// The chance that a forecaster calibrated on average, with these plans and this spread,
    /// keeps every bin inside its Wilson interval (Monte Carlo, [`ALL_INSIDE_DRAWS`] campaigns).
    pub all_inside_chance: f64,
}

/// Simulated campaigns behind [`Scores::all_inside_chance`].
pub const ALL_INSIDE_DRAWS: usize = 2000;

/// 95 % Wilson score interval for `k` successes in `n` trials.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (z, n_f) = (1.959_963_984_540_054, n as f64);
    let p = k as f64 / n_f;
    let denom = 1.0 + z * z / n_f;
    let centre = (p + z * z / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z * z / (4.0 * n_f * n_f)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Sum over executions of (prediction - outcome)^2 for one plan: k successes at (1 - p)^2,
/// n - k failures at p^2.
fn squared_error(&(p, n, k): &Outcome) -> f64 {
    k as f64 * (1.0 - p).powi(2) + (n - k) as f64 * p * p
}

/// One plan's Brier score over its executions.
pub fn brier(o: &Outcome) -> f64 {
    squared_error(o) / o.1.max(1) as f64
}

/// The spread of the plans' true success rates about their predictions: the variance of
/// (observed - predicted) over plans, less the part their executions' binomial noise explains.
pub fn plan_sd(outcomes: &[Outcome]) -> f64 {
    let run: Vec<&Outcome> = outcomes.iter().filter(|o| o.1 > 0).collect();
    if run.len() < 2 {
        return 0.0;
    }
    let m = run.len() as f64;
    let res: Vec<f64> = run.iter().map(|&&(p, n, k)| k as f64 / n as f64 - p).collect();
    let mean = res.iter().sum::<f64>() / m;
    let var = res.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (m - 1.0);
    let noise = run.iter().map(|&&(p, n, _)| p * (1.0 - p) / n as f64).sum::<f64>() / m;
    (var - noise).max(0.0).sqrt()
}

/// Widen the Wilson interval `(lo, hi)` around `observed` by `extra` (a standard deviation of
/// the observed rate), in quadrature on each side; with `extra` 0 it is the Wilson interval.
fn widened((lo, hi): (f64, f64), observed: f64, extra: f64) -> (f64, f64) {
    let z = 1.959_963_984_540_054 * extra;
    let below = ((observed - lo).powi(2) + z * z).sqrt();
    let above = ((hi - observed).powi(2) + z * z).sqrt();
    ((observed - below).max(0.0), (observed + above).min(1.0))
}

/// The chance that every bin holds its prediction inside its Wilson interval when each plan's
/// true rate is its prediction plus a normal error of sd `sd` (clipped to [0, 1]): the same
/// plans, executions and bins, `ALL_INSIDE_DRAWS` simulated campaigns on a fixed stream.
pub fn all_inside_chance(outcomes: &[Outcome], bins: usize, sd: f64) -> f64 {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(0x0B1A5);
    let normal = rand_distr::Normal::new(0.0, sd.max(0.0)).expect("a finite sd");
    let mut inside = 0;
    let mut drawn = Vec::with_capacity(outcomes.len());
    for _ in 0..ALL_INSIDE_DRAWS {
        drawn.clear();
        for &(p, n, _) in outcomes {
            let q = (p + rng.sample(normal)).clamp(0.0, 1.0);
            drawn.push((p, n, (0..n).filter(|_| rng.random::<f64>() < q).count()));
        }
        inside += usize::from(bin(&drawn, bins, 0.0).iter().all(Bin::consistent));
    }
    inside as f64 / ALL_INSIDE_DRAWS as f64
}

/// Bin `outcomes` into `bins` equal bins of predicted probability and score them. Bins with
/// no executions are left out.
pub fn reliability(outcomes: &[Outcome], bins: usize) -> (Vec<Bin>, Scores) {
    let sd = plan_sd(outcomes);
    let out = bin(outcomes, bins, sd);
    let (mut sq, mut n_all, mut k_all, mut p_all) = (0.0f64, 0usize, 0usize, 0.0f64);
    for &(p, n, k) in outcomes {
        sq += squared_error(&(p, n, k));
        n_all += n;
        k_all += k;
        p_all += p * n as f64;
    }
    let total = n_all.max(1) as f64;
    let observed = k_all as f64 / total;
    let scores = Scores {
        executions: n_all,
        observed,
        predicted: p_all / total,
        ece: out
            .iter()
            .map(|b| b.executions as f64 / total * (b.observed - b.predicted).abs())
            .sum(),
        brier: sq / total,
        brier_constant: observed * (1.0 - observed),
        plan_sd: sd,
        all_inside_chance: all_inside_chance(outcomes, bins, sd),
    };
    (out, scores)
}

/// The reliability diagram's bins, each plan's executions counted; `sd` widens
/// [`Bin::plan_interval`].
fn bin(outcomes: &[Outcome], bins: usize, sd: f64) -> Vec<Bin> {
    let bins = bins.max(1);
    // (sum of p weighted by executions, plans, executions, successes, sum of executions^2)
    let mut acc = vec![(0.0f64, 0usize, 0usize, 0usize, 0.0f64); bins];
    for &(p, n, k) in outcomes {
        let b = ((p * bins as f64) as usize).min(bins - 1);
        acc[b].0 += p * n as f64;
        acc[b].1 += 1;
        acc[b].2 += n;
        acc[b].3 += k;
        acc[b].4 += (n * n) as f64;
    }
    acc.iter()
        .enumerate()
        .filter(|(_, a)| a.2 > 0)
        .map(|(i, &(sp, plans, n, k, n2))| {
            let (interval, observed) = (wilson(k, n), k as f64 / n as f64);
            Bin {
                lo: i as f64 / bins as f64,
                hi: (i + 1) as f64 / bins as f64,
                plans,
                executions: n,
                successes: k,
                predicted: sp / n as f64,
                observed,
                interval,
                // The bin's rate is the execution-weighted mean of its plans' rates: each
                // plan's own error adds sd^2 x sum(n_i^2) / N^2 to its variance.
                plan_interval: widened(interval, observed, sd * n2.sqrt() / n as f64),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_published_values() {
        // Newcombe (1998), Statistics in Medicine 17:857, Table I: 81/263 -> 0.2553 to 0.3662;
        // 15/148 -> 0.0624 to 0.1605; 0/20 -> 0 to 0.1611; 1/29 -> 0.0061 to 0.1718.
        for (k, n, lo, hi) in [
            (81, 263, 0.2553, 0.3662),
            (15, 148, 0.0624, 0.1605),
            (0, 20, 0.0, 0.1611),
            (1, 29, 0.0061, 0.1718),
        ] {
            let (a, b) = wilson(k, n);
            assert!((a - lo).abs() < 5e-4 && (b - hi).abs() < 5e-4, "{k}/{n}: ({a}, {b})");
        }
    }

    #[test]
    fn scores_by_hand() {
        // Two plans: p = 0.9 with 9 of 10, p = 0.2 with 1 of 10.
        let (bins, s) = reliability(&[(0.9, 10, 9), (0.2, 10, 1)], 10);
        assert_eq!(bins.len(), 2);
        // ECE: each bin half the executions; |0.9 - 0.9| and |0.1 - 0.2|.
        assert!((s.ece - 0.05).abs() < 1e-12, "{}", s.ece);
        // Brier: (9 x 0.01 + 1 x 0.81 + 1 x 0.64 + 9 x 0.04) / 20 = 1.9 / 20.
        assert!((s.brier - 0.095).abs() < 1e-12, "{}", s.brier);
        // Observed rate 0.5: the constant forecast scores 0.25.
        assert!((s.brier_constant - 0.25).abs() < 1e-12);
        assert!(bins.iter().all(Bin::consistent));
        // A perfectly wrong forecaster is not calibrated and scores worse than the constant.
        let (bins, s) = reliability(&[(0.95, 40, 2)], 10);
        assert!(!bins[0].consistent() && s.brier > s.brier_constant && s.ece > 0.8);
    }

    #[test]
    fn the_plan_spread_is_what_the_executions_do_not_explain() {
        // Plans predicted 0.5 whose executions all agree (0 or 30 of 30): their true rates are
        // 0 and 1, an sd of about 0.5 about the prediction, nearly none of it binomial noise.
        let split: Vec<Outcome> = (0..20).map(|i| (0.5, 30, if i % 2 == 0 { 0 } else { 30 })).collect();
        let sd = plan_sd(&split);
        assert!((sd - 0.506).abs() < 0.01, "{sd}");
        // The Wilson interval of 300 of 600 calls 0.5 exact; the spread does not.
        let (bins, s) = reliability(&split, 5);
        assert_eq!(s.plan_sd, sd);
        assert!(bins[0].consistent() && bins[0].consistent_with_spread());
        let (lo, hi) = bins[0].plan_interval;
        assert!(hi - lo > 0.4 && lo >= 0.0 && hi <= 1.0, "({lo}, {hi})");
        // Executions at their predictions' rates: the spread is binomial noise and nothing else.
        let exact: Vec<Outcome> = (0..40).map(|i| (0.25 + 0.0125 * i as f64, 400, 100 + 5 * i)).collect();
        assert!(plan_sd(&exact) < 1e-9, "{}", plan_sd(&exact));
        let (bins, s) = reliability(&exact, 5);
        assert!(bins.iter().all(|b| b.plan_interval == b.interval));
        // With every prediction exact, each bin is inside 95 % of the time, all three less often.
        assert!(
            s.all_inside_chance > 0.8 && s.all_inside_chance < 0.92,
            "{}",
            s.all_inside_chance
        );
        assert!(plan_sd(&[(0.4, 30, 10)]) == 0.0, "one plan has no spread to measure");
    }

    #[test]
    fn a_spread_between_plans_makes_every_bin_inside_unlikely() {
        // Forty plans of 30 executions, as the shipped campaigns: with no spread most campaigns
        // keep every bin; with the 0.145 measured on the physics plant, few do.
        let plans: Vec<Outcome> = (0..40).map(|i| (0.3 + 0.015 * i as f64, 30, 15)).collect();
        let none = all_inside_chance(&plans, 5, 0.0);
        let measured = all_inside_chance(&plans, 5, 0.145);
        assert!(none > 0.75 && measured < 0.45 && measured > 0.05, "{none} {measured}");
    }
}
