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
//! at which the binormal PD, Φ(d′ − Φ⁻¹(1 − PFA)), reaches 0.9 — and only
//! up to [`MAX_EXTRAPOLATION`] times the largest K measured (a fit over
//! 1–16 passes says nothing about 10⁶); beyond, `note` says so.

use serde::Serialize;

use super::dist;
use super::results::{McResult, ScenarioResult};

/// The PD asked of "passes needed".
pub const PD_TARGET: f64 = 0.9;

/// K₉₀ is extrapolated at most this many times past the largest K measured.
pub const MAX_EXTRAPOLATION: f64 = 4.0;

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
    /// K₉₀ from the fit, where it holds, γ > 0 and it is within
    /// [`MAX_EXTRAPOLATION`] × the largest K measured.
    pub k90: Option<f64>,
    /// Why `k90` is empty, where it is.
    pub note: String,
}

/// √2·Φ⁻¹(auc), the binormal equal-variance d′ of an AUC.
pub fn dprime_of_auc(auc: f64) -> f64 {
    std::f64::consts::SQRT_2 * dist::quantile(auc)
}

/// Passes needed for every (channel, indicator) of a Monte-Carlo result
/// with `runs` runs per hypothesis, at false-alarm rate `pfa`.
pub fn passes_needed(r: &ScenarioResult, pfa: f64) -> Vec<PassesNeeded> {
    needed(&r.id, &r.montecarlo, pfa)
}

/// [`passes_needed`] of scenario `id`'s tests `mc`.
fn needed(id: &str, mc: &[McResult], pfa: f64) -> Vec<PassesNeeded> {
    let mut keys: Vec<(&str, &str)> = Vec::new();
    for t in mc {
        if !keys.contains(&(&t.channel, &t.indicator)) {
            keys.push((&t.channel, &t.indicator));
        }
    }
    keys.into_iter()
        .map(|(ch, ind)| {
            let mut tests: Vec<_> = mc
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
            let k_max = tests.last().map_or(1, |t| t.passes) as f64;
            let (k90, note) = match fit {
                _ if pts.len() < 3 => (
                    None,
                    format!("{} K left to fit: at least 3 needed", pts.len()),
                ),
                Some(_) if !fit_holds => (None, "the fit misses a measured K's interval".into()),
                Some((_, gamma)) if gamma <= 0.0 => {
                    (None, format!("gamma = {gamma:.3}: passes do not help"))
                }
                Some((d1, gamma)) => {
                    let k = (need / d1).powf(1.0 / gamma);
                    if k <= MAX_EXTRAPOLATION * k_max {
                        (Some(k), String::new())
                    } else {
                        (None, format!("K90 ~ {k:.3e} is beyond {MAX_EXTRAPOLATION} x the largest K measured: not extrapolated"))
                    }
                }
                None => (None, "no fit".into()),
            };
            PassesNeeded {
                id: id.to_string(),
                channel: ch.to_string(),
                indicator: ind.to_string(),
                k_pd90,
                fitted,
                dropped,
                d1: fit.map(|f| f.0),
                gamma: fit.map(|f| f.1),
                fit_holds,
                k90,
                note,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::stats::McStats;

    /// A test at K with the AUC of d′ (interval ± `w` in d′), PD `pd`.
    fn test(k: usize, d: f64, w: f64, pd: f64) -> McResult {
        let auc = |x: f64| dist::cdf(x / std::f64::consts::SQRT_2);
        McResult {
            channel: "axle1".into(),
            indicator: "band_peak_abs_diff".into(),
            passes: k,
            stats: McStats {
                runs: 100,
                h0_mean: 0.0,
                h0_std: 1.0,
                h1_mean: 0.0,
                h1_std: 1.0,
                threshold: 0.0,
                pfa_target: 0.05,
                pfa: 0.05,
                pd,
                pd_lo: pd,
                pd_hi: pd,
                auc: auc(d),
                auc_lo: auc(d - w),
                auc_hi: auc(d + w),
                location_median_m: 0.0,
                location_lo_m: 0.0,
                location_hi_m: 0.0,
                location_abs_error_median_m: 0.0,
            },
        }
    }

    /// d′ = 0.5·√K exactly: γ = 0.5, d′₁ = 0.5, K₉₀ = ((z₀.₉ + z₀.₉₅)/0.5)² ≈ 34.2
    /// (within 4 × 16); a saturated K is dropped; the smallest K with PD ≥ 0.9.
    #[test]
    fn a_square_root_law_is_recovered() {
        let mc = [
            test(1, 0.5, 0.1, 0.1),
            test(4, 1.0, 0.1, 0.3),
            test(16, 2.0, 0.1, 0.92),
            test(64, 50.0, 0.1, 1.0),
        ];
        let p = &needed("s0", &mc, 0.05)[0];
        assert_eq!(p.k_pd90, Some(16));
        assert_eq!(
            (p.fitted.clone(), p.dropped.clone()),
            (vec![1, 4, 16], vec![64])
        );
        assert!((p.gamma.unwrap() - 0.5).abs() < 1e-9 && (p.d1.unwrap() - 0.5).abs() < 1e-9);
        assert!(p.fit_holds);
        let want = ((dist::quantile(0.9) + dist::quantile(0.95)) / 0.5).powi(2);
        assert!(
            (p.k90.unwrap() - want).abs() < 1e-6 * want,
            "{p:?} vs {want}"
        );
    }

    /// A point off the law beyond its interval: the fit does not hold and
    /// nothing is extrapolated; a far K₉₀ is not extrapolated either.
    #[test]
    fn no_extrapolation_where_the_fit_fails_or_runs_far() {
        let off = [
            test(1, 0.5, 0.05, 0.1),
            test(4, 1.6, 0.05, 0.3),
            test(16, 2.0, 0.05, 0.5),
        ];
        let p = &needed("s0", &off, 0.05)[0];
        assert!(!p.fit_holds && p.k90.is_none(), "{p:?}");
        let slow = [
            test(1, 0.2, 0.1, 0.1),
            test(4, 0.23, 0.1, 0.1),
            test(16, 0.26, 0.1, 0.1),
        ];
        let p = &needed("s0", &slow, 0.05)[0];
        assert!(
            p.fit_holds && p.k90.is_none() && p.note.contains("not extrapolated"),
            "{p:?}"
        );
    }
}
