//! Passes needed: per (scenario, channel, indicator), the smallest K
//! measured with PD ≥ 0.9 at the study's false-alarm rate, and the
//! binormal-equivalent d′ = √2·Φ⁻¹(AUC) fitted as d′₁·K^γ over the K
//! measured (`passes.csv`).
//!
//! γ ≈ 0.5 is noise-limited averaging (the noise in a mean of K passes falls
//! as 1/√K); less means a component that averaging does not remove (the
//! road under every pass, speed differences). Points at chance (AUC ≤ 0.5)
//! and saturated points (AUC ≥ 1 − 1/(n₀n₁), the rank resolution: at most
//! one pair out of order) carry no d′ and are dropped, and named. The fit
//! is least squares of ln d′ on ln K; it *holds* where at least three points
//! remain and the fitted d′ lies inside every point's bootstrap interval
//! (mapped through the same √2·Φ⁻¹). Only then is K₉₀ extrapolated: the K
//! at which the binormal PD, Φ(d′ − Φ⁻¹(1 − PFA)), reaches 0.9.

use serde::Serialize;

use super::dist;
use super::results::ScenarioResult;

/// The PD asked of "passes needed".
pub const PD_TARGET: f64 = 0.9;

/// Passes needed by one (scenario, channel, indicator).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PassesNeeded {
    /// Scenario id.
    pub id: String,
    /// Channel name.
    pub channel: String,
    /// Indicator (its column name).
    pub indicator: String,
    /// The smallest K measured with PD ≥ 0.9, if any.
    pub k_pd90: Option<usize>,
    /// The K used in the fit.
    pub fitted: Vec<usize>,
    /// The K dropped: at chance or saturated.
    pub dropped: Vec<usize>,
    /// d′ at K = 1 of the fit d′₁·K^γ (at least two points).
    pub d1: Option<f64>,
    /// γ of the fit.
    pub gamma: Option<f64>,
    /// Whether the fit holds on the measured K (see the module docs).
    pub fit_holds: bool,
    /// K₉₀ from the fit, where it holds and γ > 0.
    pub k90: Option<f64>,
}

/// √2·Φ⁻¹(auc), the binormal equal-variance d′ of an AUC.
pub fn dprime_of_auc(auc: f64) -> f64 {
    std::f64::consts::SQRT_2 * dist::quantile(auc)
}

/// Passes needed for every (channel, indicator) of a Monte-Carlo result
/// with `runs` runs per hypothesis, at false-alarm rate `pfa`.
pub fn passes_needed(r: &ScenarioResult, pfa: f64) -> Vec<PassesNeeded> {
    let mut keys: Vec<(&str, &str)> = Vec::new();
    for t in &r.montecarlo {
        if !keys.contains(&(&t.channel, &t.indicator)) {
            keys.push((&t.channel, &t.indicator));
        }
    }
    keys.into_iter()
        .map(|(ch, ind)| {
            let mut tests: Vec<_> = r
                .montecarlo
                .iter()
                .filter(|t| t.channel == ch && t.indicator == ind)
                .collect();
            tests.sort_by_key(|t| t.passes);
            let k_pd90 = tests
                .iter()
                .find(|t| t.stats.pd >= PD_TARGET)
                .map(|t| t.passes);
            let (mut fitted, mut dropped) = (Vec::new(), Vec::new());
            let mut pts = Vec::new();
            for t in &tests {
                let n = t.stats.runs as f64;
                let saturated = t.stats.auc >= 1.0 - 1.0 / (n * n);
                if t.stats.auc <= 0.5 || saturated {
                    dropped.push(t.passes);
                } else {
                    fitted.push(t.passes);
                    pts.push((t.passes as f64, &t.stats));
                }
            }
            let fit = (pts.len() >= 2).then(|| {
                let xs: Vec<f64> = pts.iter().map(|p| p.0.ln()).collect();
                let ys: Vec<f64> = pts.iter().map(|p| dprime_of_auc(p.1.auc).ln()).collect();
                let (slope, intercept) = least_squares(&xs, &ys);
                (intercept.exp(), slope)
            });
            let fit_holds = match fit {
                Some((d1, gamma)) if pts.len() >= 3 => pts.iter().all(|(k, s)| {
                    let d = d1 * k.powf(gamma);
                    dprime_of_auc(s.auc_lo) <= d && d <= dprime_of_auc(s.auc_hi)
                }),
                _ => false,
            };
            let need = dist::quantile(PD_TARGET) + dist::quantile(1.0 - pfa);
            let k90 = match fit {
                Some((d1, gamma)) if fit_holds && gamma > 0.0 => {
                    Some((need / d1).powf(1.0 / gamma))
                }
                _ => None,
            };
            PassesNeeded {
                id: r.id.clone(),
                channel: ch.to_string(),
                indicator: ind.to_string(),
                k_pd90,
                fitted,
                dropped,
                d1: fit.map(|f| f.0),
                gamma: fit.map(|f| f.1),
                fit_holds,
                k90,
            }
        })
        .collect()
}

/// (slope, intercept) of the least-squares line through (xs, ys).
fn least_squares(xs: &[f64], ys: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    let slope = sxy / sxx;
    (slope, my - slope * mx)
}
