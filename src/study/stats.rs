//! Monte-Carlo statistics of an indicator: the reference (healthy vs
//! healthy) distribution `h0` against the damaged (damaged vs healthy)
//! distribution `h1` over road realisations.
//!
//! * threshold: the empirical `(1 − PFA)` quantile of `h0` (the smallest
//!   sample value with at most a fraction PFA of `h0` above it);
//! * `pd`: the fraction of `h1` strictly above the threshold; `pfa`: the
//!   fraction of `h0` strictly above it (≤ the stated rate);
//! * `auc`: the area under the ROC curve, `P(h1 > h0) + ½·P(h1 = h0)`
//!   (Mann–Whitney), 0.5 when the indicator cannot tell them apart.

use serde::{Deserialize, Serialize};

/// Summary statistics of one scenario's Monte-Carlo runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct McStats {
    /// Realisations.
    pub runs: usize,
    /// Mean of the reference indicator.
    pub h0_mean: f64,
    /// Standard deviation (ddof 1) of the reference indicator.
    pub h0_std: f64,
    /// Mean of the damaged indicator.
    pub h1_mean: f64,
    /// Standard deviation (ddof 1) of the damaged indicator.
    pub h1_std: f64,
    /// Detection threshold.
    pub threshold: f64,
    /// False-alarm rate asked for.
    pub pfa_target: f64,
    /// False-alarm rate achieved on `h0`.
    pub pfa: f64,
    /// Probability of detection at the threshold.
    pub pd: f64,
    /// ROC area under the curve.
    pub auc: f64,
    /// Median location estimate over the damaged runs (m).
    pub location_median_m: f64,
    /// Median |location − damaged element centre| (m); NaN-free: −1 when undamaged.
    pub location_abs_error_median_m: f64,
}

impl McStats {
    /// The detection statistics as `(column, value)` pairs, in CSV column
    /// order (`runs` first), shared by `summary.csv` and `montecarlo.csv`.
    pub fn detection_columns(&self) -> [(&'static str, f64); 10] {
        [
            ("runs", self.runs as f64),
            ("h0_mean", self.h0_mean),
            ("h0_std", self.h0_std),
            ("h1_mean", self.h1_mean),
            ("h1_std", self.h1_std),
            ("threshold", self.threshold),
            ("pfa_target", self.pfa_target),
            ("pfa", self.pfa),
            ("pd", self.pd),
            ("auc", self.auc),
        ]
    }
}

fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = if x.len() > 1 {
        x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, v.sqrt())
}

fn median(x: &[f64]) -> f64 {
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Threshold at false-alarm rate `pfa` from reference samples `h0`.
pub fn threshold(h0: &[f64], pfa: f64) -> f64 {
    let mut s = h0.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    // Largest k with (n − k − 1)/n <= pfa … use the order statistic at ceil((1 − pfa)·n) − 1.
    let k = (((1.0 - pfa) * n as f64).ceil() as usize).clamp(1, n) - 1;
    s[k]
}

/// Mann–Whitney ROC AUC of `h1` over `h0`.
pub fn auc(h0: &[f64], h1: &[f64]) -> f64 {
    let mut s0 = h0.to_vec();
    s0.sort_by(f64::total_cmp);
    let mut total = 0.0;
    for &v in h1 {
        let below = s0.partition_point(|&a| a < v);
        let not_above = s0.partition_point(|&a| a <= v);
        total += below as f64 + 0.5 * (not_above - below) as f64;
    }
    total / (h0.len() as f64 * h1.len() as f64)
}

/// All statistics of one scenario and channel.
pub fn mc_stats(
    h0: &[f64],
    h1: &[f64],
    loc: &[f64],
    pfa: f64,
    element: Option<(f64, f64)>,
) -> McStats {
    let (h0_mean, h0_std) = mean_std(h0);
    let (h1_mean, h1_std) = mean_std(h1);
    let th = threshold(h0, pfa);
    let frac_above = |x: &[f64]| x.iter().filter(|&&v| v > th).count() as f64 / x.len() as f64;
    let err = match element {
        Some((a, b)) => {
            let c = 0.5 * (a + b);
            let e: Vec<f64> = loc.iter().map(|x| (x - c).abs()).collect();
            median(&e)
        }
        None => -1.0,
    };
    McStats {
        runs: h1.len(),
        h0_mean,
        h0_std,
        h1_mean,
        h1_std,
        threshold: th,
        pfa_target: pfa,
        pfa: frac_above(h0),
        pd: frac_above(h1),
        auc: auc(h0, h1),
        location_median_m: median(loc),
        location_abs_error_median_m: err,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separated_distributions() {
        let h0: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let h1: Vec<f64> = (0..100).map(|i| 1000.0 + i as f64).collect();
        let s = mc_stats(&h0, &h1, &[1.0], 0.05, None);
        assert_eq!(s.auc, 1.0);
        assert_eq!(s.pd, 1.0);
        assert!(s.pfa <= 0.05);
        assert_eq!(s.threshold, 94.0);
        assert_eq!(auc(&h0, &h0), 0.5);
    }
}
