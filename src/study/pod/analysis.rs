//! POD from a study's severity sweep: the scenarios grouped by (channel,
//! indicator, K, every other swept key), each group's per-run indicators
//! read back from `runs.csv` (the file a merge or a resume also reads, so a
//! resumed or merged study gives the same POD), and the three models of
//! [`super::fit`] fitted to them.
//!
//! * a = the scenario's `severity` (stiffness-loss fraction); scenarios at
//!   severity 0 are not sizes and are left out; a group needs
//!   [`MIN_SEVERITIES`] distinct severities, or it is reported as too few;
//! * â = the indicator of each damaged run (h1); the decision threshold
//!   â_dec = the (1 − PFA) quantile of the **even** runs' h0, pooled over
//!   the group's scenarios (the study's threshold rule; the scenarios of a
//!   group share their healthy runs where they share the seeds);
//! * â vs a: ln â = β₀ + β₁ ln a + ε by maximum likelihood, â at or below the
//!   floor = the median of the group's h0 (the noise level) left-censored
//!   there; a90/95 by the delta method;
//! * hit/miss: hit = â > â_dec; logit and probit GLMs in ln a; a90/95 by the
//!   likelihood-ratio bound;
//! * a fit that fails, or an a90/95 past the largest severity swept, is
//!   reported as such in `status` (values past the range are flagged
//!   `in_range = false`, never silently extrapolated).

use std::path::Path;

use serde::Serialize;

use super::fit::{self, FitError, Link, PodCurve};
use crate::error::Result;
use crate::study::results::ScenarioResult;
use crate::study::spec::Study;
use crate::study::stats;

/// Fewest distinct non-zero severities for a POD.
pub const MIN_SEVERITIES: usize = 4;
/// The POD of a_p.
pub const P: f64 = 0.9;
/// The one-sided confidence of the bound on a_p.
pub const CONFIDENCE: f64 = 0.95;

/// One model's POD of a group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PodModel {
    /// `ahat` (â vs a), `hitmiss-logit`, `hitmiss-probit`.
    pub method: &'static str,
    /// `ok`, or why there is no POD or why it is flagged.
    pub status: String,
    /// The fit's coefficients and covariance (`null` where it failed).
    pub fit: Option<serde_json::Value>,
    /// The POD curve POD(a) = F((ln a − μ)/σ).
    pub curve: Option<PodCurve>,
    /// a50 = exp(μ).
    pub a50: Option<f64>,
    /// a90.
    pub a90: Option<f64>,
    /// a90/95: the 95 % upper confidence bound on a90.
    pub a90_95: Option<f64>,
    /// How a90/95 was bounded: `delta method (Wald)` or `likelihood ratio`.
    pub bound: &'static str,
    /// Whether a90/95 lies within the swept severities.
    pub in_range: bool,
}

/// The empirical PD of one scenario of a group, with its bootstrap interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Empirical {
    /// Scenario id.
    pub id: String,
    /// Severity a.
    pub severity: f64,
    /// The group's hits / runs at this severity (at the pooled threshold).
    pub hit_rate: f64,
    /// The scenario's own PD and its 95 % interval (montecarlo.csv).
    pub pd: f64,
    /// Low end.
    pub pd_lo: f64,
    /// High end.
    pub pd_hi: f64,
}

/// The POD of one (channel, indicator, K, other swept keys).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PodGroup {
    /// Channel.
    pub channel: String,
    /// Indicator.
    pub indicator: String,
    /// Passes K.
    pub passes: usize,
    /// The other swept keys and their values.
    pub others: Vec<(String, String)>,
    /// Distinct non-zero severities.
    pub severities: Vec<f64>,
    /// Points (runs × severities).
    pub points: usize,
    /// â_dec.
    pub threshold: f64,
    /// The â-vs-a floor.
    pub floor: f64,
    /// Points at or below the floor.
    pub censored: usize,
    /// Per point: (severity, â, hit), in scenario and run order.
    #[serde(skip)]
    pub data: Vec<(f64, f64, bool)>,
    /// The scenarios' empirical PD.
    pub empirical: Vec<Empirical>,
    /// ahat, hitmiss-logit, hitmiss-probit (empty for too few severities).
    pub models: Vec<PodModel>,
    /// `ok` or why the group has no POD (e.g. too few severities).
    pub status: String,
}

/// The severity swept in `r`, if any.
fn severity_of(r: &ScenarioResult) -> Option<f64> {
    r.swept
        .iter()
        .find(|(k, _)| k == "severity")
        .and_then(|(_, v)| v.parse().ok())
}

/// Every POD group of a finished Monte-Carlo study whose scenarios'
/// `runs.csv` are in the first of `sources` that holds each (the folders
/// holding `scenarios/`: a run's staging area, then its committed folder).
pub fn pod(study: &Study, results: &[&ScenarioResult], sources: &[&Path]) -> Result<Vec<PodGroup>> {
    let Some(plan) = &study.montecarlo else {
        return Ok(Vec::new());
    };
    // Groups in first-seen order: (channel, indicator, K, others) → scenarios.
    type Key = (String, String, usize, Vec<(String, String)>);
    let mut keys: Vec<(Key, Vec<(usize, usize)>)> = Vec::new();
    for (ri, r) in results.iter().enumerate() {
        let others: Vec<(String, String)> = r
            .swept
            .iter()
            .filter(|(k, _)| k != "severity")
            .cloned()
            .collect();
        for (ti, t) in r.montecarlo.iter().enumerate() {
            let key = (
                t.channel.clone(),
                t.indicator.clone(),
                t.passes,
                others.clone(),
            );
            match keys.iter_mut().find(|(k, _)| *k == key) {
                Some((_, v)) => v.push((ri, ti)),
                None => keys.push((key, vec![(ri, ti)])),
            }
        }
    }
    let mut groups = Vec::with_capacity(keys.len());
    for ((channel, indicator, passes, others), members) in keys {
        let stem = format!("{channel}_{indicator}_k{passes}");
        let (mut h0_even, mut h0_all, mut h1) = (Vec::new(), Vec::new(), Vec::new());
        let mut severities = Vec::new();
        let mut empirical = Vec::new();
        for &(ri, ti) in &members {
            let r = results[ri];
            let Some(a) = severity_of(r).filter(|&a| a > 0.0) else {
                continue;
            };
            let rel = Path::new("scenarios").join(&r.id).join("runs.csv");
            let path = sources
                .iter()
                .map(|d| d.join(&rel))
                .find(|p| p.is_file())
                .unwrap_or_else(|| sources.last().map_or(rel.clone(), |d| d.join(&rel)));
            let text =
                std::fs::read_to_string(&path).map_err(|e| crate::error::Error::io(&path, e))?;
            let names = [format!("{stem}_h0"), format!("{stem}_h1")];
            let cols = crate::csv::parse_csv(&text, &path.display().to_string(), &names)?;
            let (g0, g1) = (&cols.columns[0], &cols.columns[1]);
            h0_even.extend(stats::split_halves(g0).0);
            h0_all.extend_from_slice(g0);
            h1.push((a, g1.clone()));
            if !severities.contains(&a) {
                severities.push(a);
            }
            let st = &r.montecarlo[ti].stats;
            empirical.push(Empirical {
                id: r.id.clone(),
                severity: a,
                hit_rate: 0.0,
                pd: st.pd,
                pd_lo: st.pd_lo,
                pd_hi: st.pd_hi,
            });
        }
        severities.sort_by(f64::total_cmp);
        let threshold = if h0_even.is_empty() {
            0.0
        } else {
            stats::threshold(&h0_even, plan.false_alarm)
        };
        let floor = stats::quantile(&h0_all, 0.5);
        let data: Vec<(f64, f64, bool)> = h1
            .iter()
            .flat_map(|(a, v)| v.iter().map(move |&x| (*a, x, x > threshold)))
            .collect();
        for e in &mut empirical {
            let (hits, n) = data
                .iter()
                .filter(|d| d.0 == e.severity)
                .fold((0, 0), |(h, n), d| (h + d.2 as usize, n + 1));
            e.hit_rate = hits as f64 / n.max(1) as f64;
        }
        let mut g = PodGroup {
            channel,
            indicator,
            passes,
            others,
            severities,
            points: data.len(),
            threshold,
            floor,
            censored: data.iter().filter(|d| d.1 <= floor).count(),
            data,
            empirical,
            models: Vec::new(),
            status: "ok".into(),
        };
        if g.severities.len() < MIN_SEVERITIES {
            g.status = format!(
                "too few severities: {} non-zero value(s) of severity swept, a POD needs {MIN_SEVERITIES}",
                g.severities.len()
            );
        } else {
            g.models = models(&g);
        }
        groups.push(g);
    }
    Ok(groups)
}

/// One-sided z a slope must reach for a POD: a size effect significant at 5 %.
pub const MIN_SLOPE_Z: f64 = 1.645;

/// Refuses a slope that is not significantly positive.
fn significant(slope: f64, var: f64, what: &str) -> std::result::Result<(), String> {
    let z = slope / var.sqrt();
    if z.is_finite() && z >= MIN_SLOPE_Z {
        Ok(())
    } else {
        Err(format!(
            "no POD: {what} does not grow with ln a significantly (slope {slope:.4}, z = {z:.2} < {MIN_SLOPE_Z})"
        ))
    }
}

/// The three models of a group with enough severities.
fn models(g: &PodGroup) -> Vec<PodModel> {
    let ln_a: Vec<f64> = g.data.iter().map(|d| d.0.ln()).collect();
    let ln_ahat: Vec<f64> = g.data.iter().map(|d| d.1.ln()).collect();
    let hits: Vec<bool> = g.data.iter().map(|d| d.2).collect();
    let a_max = g.severities.last().copied().unwrap_or(0.0);
    let mut out = Vec::with_capacity(3);
    // â vs a, censored at the floor; a90/95 by the delta method.
    let ahat = fit::ahat_fit(&ln_a, &ln_ahat, Some(g.floor.ln()))
        .map_err(|e| format!("no POD: {e}"))
        .and_then(|f| {
            significant(f.beta1, f.cov[1][1], "ln ahat")?;
            let c = fit::ahat_pod(&f, g.threshold.ln());
            let upper = Ok(c.ln_a_p_upper(P, CONFIDENCE));
            Ok((serde_json::to_value(&f).ok(), c, upper))
        });
    out.push(model("ahat", "delta method (Wald)", ahat, a_max));
    // Hit/miss; a90/95 by the likelihood ratio.
    for (name, link) in [
        ("hitmiss-logit", Link::Logit),
        ("hitmiss-probit", Link::Probit),
    ] {
        let r = fit::glm_hitmiss(&ln_a, &hits, link)
            .map_err(|e| format!("no POD: {e}"))
            .and_then(|f| {
                significant(f.b1, f.cov[1][1], "the hit rate")?;
                let c = f.to_curve().map_err(|e| format!("no POD: {e}"))?;
                let upper = fit::lr_upper_ln_a_p(&ln_a, &hits, link, &f, P, CONFIDENCE);
                Ok((serde_json::to_value(&f).ok(), c, upper))
            });
        out.push(model(name, "likelihood ratio", r, a_max));
    }
    out
}

/// A fitted model: its coefficients as JSON, its curve, and ln a90/95 or
/// why there is none.
type Fitted = (
    Option<serde_json::Value>,
    PodCurve,
    std::result::Result<f64, FitError>,
);

/// A model's record from its fit (coefficients, curve, ln a90/95 or why
/// there is none) or why there is no fit.
fn model(
    method: &'static str,
    bound: &'static str,
    r: std::result::Result<Fitted, String>,
    a_max: f64,
) -> PodModel {
    match r {
        Ok((fit, c, upper)) => {
            let a90_95 = upper.as_ref().ok().map(|u| u.exp());
            let in_range = a90_95.is_some_and(|a| a <= a_max);
            let status = match (&upper, a90_95) {
                (Err(e), _) => format!("no a90/95: {e}"),
                (Ok(_), Some(a)) if !in_range => format!(
                    "a90/95 = {a:.4} lies past the largest severity swept ({a_max}): extrapolated"
                ),
                _ => "ok".into(),
            };
            PodModel {
                method,
                status,
                fit,
                a50: Some(c.mu.exp()),
                a90: Some(c.ln_a_p(P).exp()),
                a90_95,
                curve: Some(c),
                bound,
                in_range,
            }
        }
        Err(status) => PodModel {
            method,
            status,
            fit: None,
            curve: None,
            a50: None,
            a90: None,
            a90_95: None,
            bound,
            in_range: false,
        },
    }
}
