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
}

impl Bin {
    /// Whether the mean prediction lies inside the observed rate's 95 % interval.
    pub fn consistent(&self) -> bool {
        self.interval.0 <= self.predicted && self.predicted <= self.interval.1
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
}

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

/// Bin `outcomes` into `bins` equal bins of predicted probability and score them. Bins with
/// no executions are left out.
pub fn reliability(outcomes: &[Outcome], bins: usize) -> (Vec<Bin>, Scores) {
    let bins = bins.max(1);
    // (sum of p weighted by executions, plans, executions, successes)
    let mut acc = vec![(0.0f64, 0usize, 0usize, 0usize); bins];
    let (mut sq, mut n_all, mut k_all, mut p_all) = (0.0f64, 0usize, 0usize, 0.0f64);
    for &(p, n, k) in outcomes {
        let b = ((p * bins as f64) as usize).min(bins - 1);
        acc[b].0 += p * n as f64;
        acc[b].1 += 1;
        acc[b].2 += n;
        acc[b].3 += k;
        sq += squared_error(&(p, n, k));
        n_all += n;
        k_all += k;
        p_all += p * n as f64;
    }
    let out: Vec<Bin> = acc
        .iter()
        .enumerate()
        .filter(|(_, a)| a.2 > 0)
        .map(|(i, &(sp, plans, n, k))| Bin {
            lo: i as f64 / bins as f64,
            hi: (i + 1) as f64 / bins as f64,
            plans,
            executions: n,
            successes: k,
            predicted: sp / n as f64,
            observed: k as f64 / n as f64,
            interval: wilson(k, n),
        })
        .collect();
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
    };
    (out, scores)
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
}
