//! The POD files of a Monte-Carlo study: `pod.csv` (one row per group and
//! model), `pod.json` (every fit's coefficients and covariance, the curve's
//! μ, σ and their covariance, the empirical PD) and, with pictures,
//! `pod-<channel>-<indicator>-K<k>[-g<i>].png` (the `-g<i>` suffix numbers
//! the groups of other swept keys, named in the picture's title and in
//! `pod.json`).

use std::io::Write;
use std::path::Path;

use super::analysis::{PodGroup, CONFIDENCE, MIN_SEVERITIES, P};
use crate::error::{Error, Result};
use crate::study::plot::{self, PodLine};
use crate::study::spec::Study;

use crate::csv::csv_field as field;

fn fmt(v: Option<f64>) -> String {
    v.map_or(String::new(), crate::csv::fmt)
}

/// What the POD files are, in words (pod.json's `method`).
pub const METHOD_TEXT: &str = "MIL-HDBK-1823A from the severity sweep, per (channel, indicator, K, other swept keys): a = severity (stiffness-loss fraction, scenarios at 0 left out, at least 4 distinct values); ahat = the damaged runs' indicator (h1, runs.csv); ahat_dec = the (1 - false_alarm) quantile of the even runs' h0 pooled over the group's scenarios; ahat vs a: ln ahat = b0 + b1 ln a + e, e ~ N(0, tau^2), maximum likelihood with ahat at or below the floor (the median of the group's h0, the noise level) left-censored there (tau the MLE's, RSS/n when nothing is censored), POD(a) = Phi((ln a - mu)/sigma), mu = (ln ahat_dec - b0)/b1, sigma = tau/b1, a90/95 by the delta method on (mu, sigma) from the inverse observed information of (b0, b1, tau); hit/miss: hit = ahat > ahat_dec, binomial GLM of hit on ln a (logit and probit) by IRLS, covariance = inverse expected information, a90/95 = the upper end of the likelihood-ratio confidence set of ln a90 (profile likelihood, chi-square(1) at 0.90 for one-sided 95 %); a fit that fails, or an a90/95 past the largest severity (in_range = false), is reported in status, never extrapolated silently";

/// Writes `pod.csv`, `pod.json` and the pictures of `groups` into `out`.
pub fn write_pod(study: &Study, groups: &[PodGroup], out: &Path) -> Result<()> {
    let other_keys: Vec<String> = groups
        .first()
        .map(|g| g.others.iter().map(|(k, _)| k.clone()).collect())
        .unwrap_or_default();
    crate::io::write_atomic(&out.join("pod.csv"), |w| {
        let mut head = vec!["channel".to_string(), "indicator".into(), "passes".into()];
        head.extend(other_keys.iter().cloned());
        head.extend(
            [
                "method",
                "status",
                "severities",
                "points",
                "censored",
                "threshold",
                "floor",
                "mu",
                "sigma",
                "a50",
                "a90",
                "a90_95",
                "in_range",
                "bound",
            ]
            .map(String::from),
        );
        writeln!(w, "{}", head.join(","))?;
        for g in groups {
            let mut lead = vec![g.channel.clone(), g.indicator.clone(), g.passes.to_string()];
            lead.extend(g.others.iter().map(|(_, v)| field(v)));
            let common = [
                g.severities.len().to_string(),
                g.points.to_string(),
                g.censored.to_string(),
                fmt(Some(g.threshold)),
                fmt(Some(g.floor)),
            ];
            if g.models.is_empty() {
                let mut row = lead.clone();
                row.extend([String::new(), field(&g.status)]);
                row.extend(common.iter().cloned());
                row.extend(std::iter::repeat_n(String::new(), 7));
                writeln!(w, "{}", row.join(","))?;
            }
            for m in &g.models {
                let mut row = lead.clone();
                row.extend([m.method.to_string(), field(&m.status)]);
                row.extend(common.iter().cloned());
                row.extend([
                    fmt(m.curve.as_ref().map(|c| c.mu)),
                    fmt(m.curve.as_ref().map(|c| c.sigma)),
                    fmt(m.a50),
                    fmt(m.a90),
                    fmt(m.a90_95),
                    m.in_range.to_string(),
                    field(m.bound),
                ]);
                writeln!(w, "{}", row.join(","))?;
            }
        }
        Ok(())
    })?;
    let doc = serde_json::json!({
        "method": METHOD_TEXT,
        "p": P,
        "confidence": CONFIDENCE,
        "min_severities": MIN_SEVERITIES,
        "false_alarm": study.montecarlo.as_ref().map(|m| m.false_alarm),
        "groups": groups,
    });
    let text =
        serde_json::to_string_pretty(&doc).map_err(|e| Error::Input(format!("internal: {e}")))?;
    crate::io::write_atomic(&out.join("pod.json"), |w| w.write_all(text.as_bytes()))?;
    if study.output.pictures {
        pictures(study, groups, out)?;
    }
    Ok(())
}

/// One picture per group with models.
fn pictures(study: &Study, groups: &[PodGroup], out: &Path) -> Result<()> {
    let mut seen: Vec<(String, String, usize)> = Vec::new();
    for g in groups.iter().filter(|g| !g.models.is_empty()) {
        let key = (g.channel.clone(), g.indicator.clone(), g.passes);
        let i = seen.iter().filter(|k| **k == key).count();
        seen.push(key);
        let suffix = if g.others.is_empty() {
            String::new()
        } else {
            format!("-g{i}")
        };
        let name = format!(
            "pod-{}-{}-K{}{suffix}.png",
            g.channel, g.indicator, g.passes
        );
        let curves: Vec<_> = g
            .models
            .iter()
            .filter_map(|m| Some((m, m.curve?)))
            .collect();
        let pods: Vec<Box<dyn Fn(f64) -> f64>> = curves
            .iter()
            .map(|(_, c)| {
                let c = *c;
                Box::new(move |a: f64| c.pod(a.ln())) as Box<dyn Fn(f64) -> f64>
            })
            .collect();
        let lowers: Vec<Box<dyn Fn(f64) -> f64>> = curves
            .iter()
            .map(|(_, c)| {
                let c = *c;
                Box::new(move |a: f64| c.pod_lower(a.ln(), CONFIDENCE)) as Box<dyn Fn(f64) -> f64>
            })
            .collect();
        let lines: Vec<PodLine> = curves
            .iter()
            .zip(pods.iter().zip(&lowers))
            .map(|((m, _), (p, l))| PodLine {
                name: match m.a90_95 {
                    Some(a) => format!("{} (a90/95 = {a:.3})", m.method),
                    None => format!("{} ({})", m.method, m.status),
                },
                pod: p.as_ref(),
                lower: l.as_ref(),
                a90_95: m.a90_95,
            })
            .collect();
        let others: Vec<String> = g.others.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        let title = format!(
            "{}: POD of {} {} at K = {}{}{}",
            study.name,
            g.channel,
            g.indicator,
            g.passes,
            if others.is_empty() { "" } else { ", " },
            others.join(", ")
        );
        let hits: Vec<(f64, bool)> = g.data.iter().map(|d| (d.0, d.2)).collect();
        let emp: Vec<(f64, f64, f64, f64)> = g
            .empirical
            .iter()
            .map(|e| (e.severity, e.pd, e.pd_lo, e.pd_hi))
            .collect();
        plot::pod_png(&out.join(name), &title, &hits, &emp, &lines)?;
    }
    Ok(())
}
