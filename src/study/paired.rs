//! A paired comparison of two Monte-Carlo tests of one study: channel and
//! indicator A against B, evaluated on the same runs (the same roads, the
//! same noise draws). Overlapping marginal intervals are the wrong test for
//! such pairs: the runs are shared, so the two AUCs are correlated. This
//! module gives the difference its own interval.
//!
//! * ΔAUC = AUC_A − AUC_B and ΔPD = PD_A − PD_B with the statistics of
//!   [`super::stats`] (AUC over all runs; PD at the threshold set on the
//!   even runs' h0);
//! * a *paired, stratified run bootstrap*: each resample draws the even
//!   runs (with replacement, among the even runs) and the odd runs (among
//!   the odd runs), and the very same run indices are used for A and B and
//!   for h0 and h1, so every correlation between the two tests and between
//!   a run's two hypotheses is kept; the threshold is re-set on the drawn
//!   even runs' h0, as [`super::stats::bootstrap`] does; 95 % percentile
//!   intervals;
//! * DeLong's test for two correlated ROC areas (DeLong, DeLong &
//!   Clarke-Pearson 1988, Biometrics 44(3)): the variance of ΔAUC from the
//!   structural components, z and the two-sided p-value. It treats h0 and
//!   h1 as independent samples, which a paired-road study's are not (run
//!   r's h0 and h1 share its road); the bootstrap keeps that pairing.

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::indicators::Indicator;
use super::signals::Channel;
use super::spec::Study;
use super::stats::{auc, frac_above, quantile, threshold};
use crate::error::{Error, Result};

/// The paired comparison of tests A and B over the same runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairedDelta {
    /// Runs.
    pub runs: usize,
    /// AUC of A and of B.
    pub auc: [f64; 2],
    /// AUC_A − AUC_B.
    pub d_auc: f64,
    /// Paired-bootstrap 95 % interval of `d_auc`.
    pub d_auc_ci: [f64; 2],
    /// PD of A and of B at the study's false-alarm rate.
    pub pd: [f64; 2],
    /// PD_A − PD_B.
    pub d_pd: f64,
    /// Paired-bootstrap 95 % interval of `d_pd`.
    pub d_pd_ci: [f64; 2],
    /// DeLong standard error of `d_auc`.
    pub delong_se: f64,
    /// DeLong z = d_auc / se (0 when se = 0 and d_auc = 0).
    pub delong_z: f64,
    /// Two-sided p-value of DeLong's z.
    pub delong_p: f64,
}

/// One test's per-run indicators: `h0[r]` (healthy vs healthy) and `h1[r]`
/// (damaged vs healthy) of run r.
#[derive(Debug, Clone, Copy)]
pub struct Runs<'a> {
    /// Reference (healthy) values, per run.
    pub h0: &'a [f64],
    /// Damaged values, per run.
    pub h1: &'a [f64],
}

/// One test's values at a draw of runs: h0 and h1 at the drawn runs, and
/// h0 at the drawn even runs (the threshold half); the buffers are reused
/// from one bootstrap resample to the next.
#[derive(Default)]
struct Drawn {
    h0: Vec<f64>,
    h1: Vec<f64>,
    thr: Vec<f64>,
}

impl Drawn {
    /// Gathers `t` at the runs `idx`, the threshold half at `even`.
    fn draw(&mut self, t: Runs, idx: &[usize], even: &[usize]) -> &Self {
        let gather = |dst: &mut Vec<f64>, src: &[f64], at: &[usize]| {
            dst.clear();
            dst.extend(at.iter().map(|&r| src[r]));
        };
        gather(&mut self.h0, t.h0, idx);
        gather(&mut self.h1, t.h1, idx);
        gather(&mut self.thr, t.h0, even);
        self
    }

    fn auc(&self) -> f64 {
        auc(&self.h0, &self.h1)
    }

    /// PD at false-alarm rate `pfa`, the threshold from the drawn even runs.
    fn pd(&self, pfa: f64) -> f64 {
        if self.thr.is_empty() {
            return 0.0;
        }
        frac_above(&self.h1, threshold(&self.thr, pfa))
    }
}

/// Compares A and B (same run count) at false-alarm rate `pfa`, with
/// `resamples` paired bootstrap resamples seeded by `seed`.
pub fn compare(a: Runs, b: Runs, pfa: f64, resamples: usize, seed: u64) -> PairedDelta {
    let n = a.h0.len();
    assert!(
        a.h1.len() == n && b.h0.len() == n && b.h1.len() == n,
        "paired tests need the same runs"
    );
    let all: Vec<usize> = (0..n).collect();
    let evens: Vec<usize> = (0..n).step_by(2).collect();
    let odds: Vec<usize> = (1..n).step_by(2).collect();
    let (mut sa, mut sb) = (Drawn::default(), Drawn::default());
    let (pa, pb) = (sa.draw(a, &all, &evens), sb.draw(b, &all, &evens));
    let auc_ab = [pa.auc(), pb.auc()];
    let pd_ab = [pa.pd(pfa), pb.pd(pfa)];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut da, mut dp) = (Vec::with_capacity(resamples), Vec::with_capacity(resamples));
    let mut idx = Vec::with_capacity(n);
    let mut even = Vec::with_capacity(evens.len());
    for _ in 0..resamples {
        even.clear();
        even.extend((0..evens.len()).map(|_| evens[rng.random_range(0..evens.len())]));
        idx.clear();
        idx.extend_from_slice(&even);
        if !odds.is_empty() {
            idx.extend((0..odds.len()).map(|_| odds[rng.random_range(0..odds.len())]));
        }
        let (pa, pb) = (sa.draw(a, &idx, &even), sb.draw(b, &idx, &even));
        da.push(pa.auc() - pb.auc());
        dp.push(pa.pd(pfa) - pb.pd(pfa));
    }
    let (se, z, p) = delong(a, b, auc_ab[0] - auc_ab[1]);
    PairedDelta {
        runs: n,
        auc: auc_ab,
        d_auc: auc_ab[0] - auc_ab[1],
        d_auc_ci: [quantile(&da, 0.025), quantile(&da, 0.975)],
        pd: pd_ab,
        d_pd: pd_ab[0] - pd_ab[1],
        d_pd_ci: [quantile(&dp, 0.025), quantile(&dp, 0.975)],
        delong_se: se,
        delong_z: z,
        delong_p: p,
    }
}

/// DeLong's structural components of one test: V10[i] = P(h0 < h1[i]) +
/// ½·P(h0 = h1[i]) over h0, V01[j] = P(h1 > h0[j]) + ½·P(h1 = h0[j]) over
/// h1; O(n log n) by sorting.
fn components(t: Runs) -> (Vec<f64>, Vec<f64>) {
    let sorted = |x: &[f64]| {
        let mut v = x.to_vec();
        v.sort_by(f64::total_cmp);
        v
    };
    let (s0, s1) = (sorted(t.h0), sorted(t.h1));
    // Fraction of `s` below x plus half the fraction equal to it.
    let below = |s: &[f64], x: f64| {
        let lt = s.partition_point(|&v| v < x);
        let le = s.partition_point(|&v| v <= x);
        (lt as f64 + 0.5 * (le - lt) as f64) / s.len() as f64
    };
    let v10 = t.h1.iter().map(|&x| below(&s0, x)).collect();
    let v01 = t.h0.iter().map(|&y| 1.0 - below(&s1, y)).collect();
    (v10, v01)
}

/// Sample covariance (ddof 1) of two equally long series.
fn cov(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    if x.len() < 2 {
        return 0.0;
    }
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    x.iter()
        .zip(y)
        .map(|(a, b)| (a - mx) * (b - my))
        .sum::<f64>()
        / (n - 1.0)
}

/// DeLong's standard error of `d` = AUC_A − AUC_B, z and the two-sided p-value.
fn delong(a: Runs, b: Runs, d: f64) -> (f64, f64, f64) {
    let (a10, a01) = components(a);
    let (b10, b01) = components(b);
    let (n1, n0) = (a10.len() as f64, a01.len() as f64);
    let var = (cov(&a10, &a10) + cov(&b10, &b10) - 2.0 * cov(&a10, &b10)) / n1
        + (cov(&a01, &a01) + cov(&b01, &b01) - 2.0 * cov(&a01, &b01)) / n0;
    let se = var.max(0.0).sqrt();
    let z = if se > 0.0 {
        d / se
    } else if d == 0.0 {
        0.0
    } else {
        d.signum() * f64::INFINITY
    };
    // 2(1 − Φ(|z|)) = 2Φ(−|z|) = erfc(|z|/√2): the tail without cancellation.
    (se, z, 2.0 * super::dist::cdf(-z.abs()))
}

/// One side of a comparison: a channel's indicator, written `CHANNEL:INDICATOR`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestName {
    /// The channel.
    pub channel: Channel,
    /// The tested indicator.
    pub indicator: Indicator,
}

impl TestName {
    /// Parses `CHANNEL:INDICATOR` against `study` (a channel it transforms,
    /// an indicator its `[montecarlo]` tests); `key` names the option.
    pub fn parse(s: &str, study: &Study, key: &str) -> Result<TestName> {
        let Some((c, i)) = s.split_once(':') else {
            return Err(Error::invalid(
                key,
                s,
                "must be CHANNEL:INDICATOR, e.g. axle1:band_peak_abs_diff",
            ));
        };
        let channel = Channel::parse(c, key)?;
        let indicator = Indicator::parse(i, key)?;
        let Some(mc) = &study.montecarlo else {
            return Err(Error::invalid(
                key,
                s,
                "needs a study with a [montecarlo] block",
            ));
        };
        if !study.channels.contains(&channel) {
            let names: Vec<&str> = study.channels.iter().map(|c| c.name()).collect();
            return Err(Error::invalid(
                key,
                c,
                format!("must be one of the study's channels {names:?}"),
            ));
        }
        if !mc.indicators.contains(&indicator) {
            let names: Vec<String> = mc.indicators.iter().map(|i| i.to_string()).collect();
            return Err(Error::invalid(
                key,
                i,
                format!("must be one of montecarlo.indicator {names:?}"),
            ));
        }
        Ok(TestName { channel, indicator })
    }

    /// The stem of its `runs.csv` columns at K passes.
    fn column(&self, passes: usize) -> String {
        format!("{}_{}_k{passes}", self.channel.name(), self.indicator)
    }
}

/// One row of a study's paired comparison: a scenario at one K.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairedRow {
    /// Scenario id.
    pub scenario: String,
    /// Scenario label.
    pub label: String,
    /// Passes K per hypothesis.
    pub passes: usize,
    /// The comparison.
    pub delta: PairedDelta,
}

/// Compares A and B in every scenario and K of `study`, whose finished
/// results are in `out` (a folder `driveby run` wrote for this very study
/// file: its `manifest.json` must carry the study's SHA-256), with the
/// study's false-alarm rate, `resamples` bootstrap resamples and `seed`.
pub fn compare_study(
    study: &Study,
    out: &Path,
    a: TestName,
    b: TestName,
    resamples: usize,
    seed: u64,
) -> Result<Vec<PairedRow>> {
    let mc = study.montecarlo.as_ref().ok_or_else(|| {
        Error::Input(format!(
            "study {}: no [montecarlo] block to compare",
            study.name
        ))
    })?;
    let manifest = out.join(super::output::MANIFEST_FILE);
    let text = std::fs::read_to_string(&manifest).map_err(|e| Error::io(&manifest, e))?;
    let recorded = serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| v.get("study_sha256")?.as_str().map(str::to_string));
    if recorded.as_deref() != Some(study.hash.as_str()) {
        return Err(Error::Input(format!(
            "{}: written for another study file (study_sha256 {:?}, this study {}); give the folder this study ran into",
            manifest.display(),
            recorded.unwrap_or_default(),
            study.hash
        )));
    }
    let mut rows = Vec::new();
    for s in &study.scenarios {
        let path = out.join("scenarios").join(&s.id).join("runs.csv");
        if !out
            .join("scenarios")
            .join(&s.id)
            .join("result.json")
            .is_file()
        {
            return Err(Error::Input(format!(
                "scenario {} ({}): not finished in {} (no result.json); run the study to the end first",
                s.id,
                s.label(),
                out.display()
            )));
        }
        let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
        // Every K's four columns, read in one pass over the file.
        let names: Vec<String> = mc
            .passes
            .iter()
            .flat_map(|&k| {
                [a.column(k), b.column(k)]
                    .into_iter()
                    .flat_map(|stem| [format!("{stem}_h0"), format!("{stem}_h1")])
            })
            .collect();
        let t = crate::csv::parse_csv(&text, &path.display().to_string(), &names)?;
        for (&k, c) in mc.passes.iter().zip(t.columns.chunks(4)) {
            let delta = compare(
                Runs {
                    h0: &c[0],
                    h1: &c[1],
                },
                Runs {
                    h0: &c[2],
                    h1: &c[3],
                },
                mc.false_alarm,
                resamples,
                seed,
            );
            rows.push(PairedRow {
                scenario: s.id.clone(),
                label: s.label(),
                passes: k,
                delta,
            });
        }
    }
    Ok(rows)
}

/// The rows as CSV (a header line, then one line per row).
pub fn to_csv(rows: &[PairedRow], a: TestName, b: TestName) -> String {
    let mut out = String::from(
        "scenario,label,passes,runs,a,b,auc_a,auc_b,d_auc,d_auc_lo,d_auc_hi,pd_a,pd_b,d_pd,d_pd_lo,d_pd_hi,delong_se,delong_z,delong_p\n",
    );
    let name = |t: TestName| format!("{}:{}", t.channel.name(), t.indicator);
    for r in rows {
        let d = &r.delta;
        let label = if r.label.contains(',') || r.label.contains('"') {
            format!("\"{}\"", r.label.replace('"', "\"\""))
        } else {
            r.label.clone()
        };
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.scenario,
            label,
            r.passes,
            d.runs,
            name(a),
            name(b),
            d.auc[0],
            d.auc[1],
            d.d_auc,
            d.d_auc_ci[0],
            d.d_auc_ci[1],
            d.pd[0],
            d.pd[1],
            d.d_pd,
            d.d_pd_ci[0],
            d.d_pd_ci[1],
            d.delong_se,
            d.delong_z,
            d.delong_p
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn normals(n: usize, seed: u64) -> Vec<f64> {
        (0..n)
            .map(|i| super::super::jobs::normal(seed * 1_000_003 + i as u64))
            .collect()
    }

    /// A test against itself: every difference is exactly zero, the
    /// intervals are [0, 0] and DeLong's z is 0 (p = 1).
    #[test]
    fn a_test_against_itself_differs_by_nothing() {
        let h0 = normals(101, 1);
        let h1: Vec<f64> = normals(101, 2).iter().map(|x| x + 1.0).collect();
        let t = Runs { h0: &h0, h1: &h1 };
        let d = compare(t, t, 0.05, 500, 7);
        assert_eq!(
            (d.d_auc, d.d_auc_ci, d.d_pd, d.d_pd_ci),
            (0.0, [0.0; 2], 0.0, [0.0; 2])
        );
        assert_eq!((d.delong_se, d.delong_z, d.delong_p), (0.0, 0.0, 1.0));
    }

    /// DeLong's variance against the closed form for two independent
    /// binormal tests (A: shift 1, B: shift 0.5) with n0 = n1 = n: the
    /// Hanley–McNeil variance of each AUC, summed (their covariance is 0),
    /// within 15 % at n = 2000; and the paired bootstrap's interval width
    /// within 15 % of 2 × 1.96 × DeLong's se.
    #[test]
    fn delong_and_bootstrap_agree_with_the_closed_form() {
        let n = 2000;
        let (a0, b0) = (normals(n, 11), normals(n, 12));
        let a1: Vec<f64> = normals(n, 13).iter().map(|x| x + 1.0).collect();
        let b1: Vec<f64> = normals(n, 14).iter().map(|x| x + 0.5).collect();
        let (a, b) = (Runs { h0: &a0, h1: &a1 }, Runs { h0: &b0, h1: &b1 });
        let d = compare(a, b, 0.05, 2000, 3);
        // Hanley & McNeil (1982): var = (A(1−A) + (n1−1)(Q1−A²) + (n0−1)(Q2−A²))/(n0 n1),
        // Q1 = A/(2−A), Q2 = 2A²/(1+A); A = Φ(δ/√2).
        let phi = crate::study::dist::cdf;
        let hm = |shift: f64| {
            let a = phi(shift / std::f64::consts::SQRT_2);
            let (q1, q2) = (a / (2.0 - a), 2.0 * a * a / (1.0 + a));
            let nf = n as f64;
            (a * (1.0 - a) + (nf - 1.0) * (q1 - a * a) + (nf - 1.0) * (q2 - a * a)) / (nf * nf)
        };
        let se = (hm(1.0) + hm(0.5)).sqrt();
        assert!(
            (d.delong_se / se - 1.0).abs() < 0.15,
            "DeLong {} vs closed form {se}",
            d.delong_se
        );
        let width = d.d_auc_ci[1] - d.d_auc_ci[0];
        assert!(
            (width / (2.0 * 1.96 * d.delong_se) - 1.0).abs() < 0.15,
            "bootstrap width {width} vs DeLong se {}",
            d.delong_se
        );
        // The true difference Φ(1/√2) − Φ(0.5/√2) = 0.1218 is covered.
        let truth = phi(1.0 / std::f64::consts::SQRT_2) - phi(0.5 / std::f64::consts::SQRT_2);
        assert!(d.d_auc_ci[0] < truth && truth < d.d_auc_ci[1], "{d:?}");
        assert!(d.delong_p < 1e-6, "{d:?}");
    }

    /// The pairing matters: B is A plus a little independent noise, so the
    /// two AUCs are strongly correlated. The paired interval of ΔAUC is far
    /// narrower than the one two marginal intervals would suggest.
    #[test]
    fn pairing_narrows_the_interval() {
        let n = 400;
        let a0 = normals(n, 21);
        let a1: Vec<f64> = normals(n, 22).iter().map(|x| x + 0.8).collect();
        let e0 = normals(n, 23);
        let e1 = normals(n, 24);
        let b0: Vec<f64> = a0.iter().zip(&e0).map(|(x, e)| x + 0.2 * e).collect();
        let b1: Vec<f64> = a1.iter().zip(&e1).map(|(x, e)| x + 0.2 * e).collect();
        let d = compare(
            Runs { h0: &a0, h1: &a1 },
            Runs { h0: &b0, h1: &b1 },
            0.05,
            1000,
            5,
        );
        let (ci_a, _) = super::super::stats::bootstrap(&a0, &a1, 0.05, 1000, 5);
        let paired = d.d_auc_ci[1] - d.d_auc_ci[0];
        let marginal = ci_a[1] - ci_a[0];
        assert!(
            paired < 0.5 * marginal,
            "paired {paired} vs one marginal {marginal}"
        );
        assert!(d.d_auc_ci[0] <= d.d_auc && d.d_auc <= d.d_auc_ci[1]);
    }
}
