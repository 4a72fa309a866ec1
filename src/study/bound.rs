//! The linear (matched-filter) bound of a Monte-Carlo test: how well the
//! best *linear* detector on a fixed, low-dimensional reduction of the ΔW
//! map separates the damaged runs (`h1`) from the healthy ones (`h0`),
//! written beside every indicator's AUC.
//!
//! * **Features** ([`FeatureTaps`]): ΔW at up to [`MAX_ROWS`] rows of the
//!   channel's band (its lowest, middle and highest scale), each sampled at
//!   [`MIN_POSITIONS`]–[`MAX_POSITIONS`] evenly spaced samples while the
//!   channel's axle is on the bridge — about one per wavelet envelope σ (a
//!   samples at scale a), so p ≤ 48. They are evaluated on the host in f64
//!   from the very signals the backend transforms (same normalisation), so
//!   every backend gives the same features, bit for bit.
//! * **Training** (the even runs, as the indicators' threshold): signature
//!   s = mean(h1) − mean(h0); covariance C of h0 shrunk towards a scaled
//!   identity by Ledoit & Wolf (2004, J. Multivar. Anal. 88) — the sample
//!   covariance is singular or ill-conditioned when p approaches the runs.
//! * **Test** (the odd runs, held out): t = sᵀC⁻¹x; its Mann–Whitney AUC
//!   with a percentile-bootstrap 95 % interval over the odd runs,
//!   conditional on the trained s and C. Half the runs of the indicators'
//!   AUC (which uses all runs), so its interval is wider.
//! * **d′**: d̂² = sᵀS⁻¹s with the unshrunk sample covariance S (ddof 1)
//!   of the n₀ even h0 runs; for Gaussian features with a common covariance,
//!   E[d̂²] = (n₀−1)/(n₀−p−2)·(d² + p(1/n₀ + 1/n₁)), so
//!   d² = (n₀−p−2)/(n₀−1)·d̂² − p(1/n₀ + 1/n₁) is unbiased; reported, with
//!   Φ(d′/√2), only where p ≤ n₀/4 ([`MAX_P_OVER_N`]).
//!
//! It is the Neyman–Pearson optimum only for a known signature in
//! equal-covariance Gaussian noise. Where the h1 signature varies with each
//! run's road (or its sign does), the optimum is quadratic and an indicator
//! such as a peak |ΔW| may beat this bound. Beside it, the **quadratic
//! (Gaussian) bound**: h0 and h1 as Gaussians with their own means and
//! (Ledoit–Wolf) covariances from the even runs, t = the log-likelihood
//! ratio (x−m₀)ᵀC₀⁻¹(x−m₀) − (x−m₁)ᵀC₁⁻¹(x−m₁) + ln|C₀| − ln|C₁| on the odd
//! runs — the Neyman–Pearson optimum for Gaussian hypotheses of unequal
//! covariance, which a signature that varies from run to run adds to h1.

use std::ops::Range;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::stats;
use crate::cwt::kernel::{diff_taps, filter_for};
use crate::cwt::wavelet::KernelSpec;
use crate::error::Result;

/// Most band rows a channel's features sample.
pub const MAX_ROWS: usize = 3;
/// Fewest positions per row.
pub const MIN_POSITIONS: usize = 4;
/// Most positions per row.
pub const MAX_POSITIONS: usize = 16;
/// Most features of one channel: [`MAX_ROWS`] × [`MAX_POSITIONS`].
pub const MAX_FEATURES: usize = MAX_ROWS * MAX_POSITIONS;
/// d′ is reported only where features / even runs ≤ this.
pub const MAX_P_OVER_N: f64 = 0.25;
/// The bootstrap stream of the bound of slot `k·channels + c`:
/// [`super::reduce::bootstrap_seed`]`(master, id, BOUND_STREAM + slot)`, apart
/// from the indicators' tests (`0, 1, …`).
pub const BOUND_STREAM: usize = 1 << 20;

/// One row of the features: the correlation taps of its scale and the
/// samples at which ΔW is evaluated.
#[derive(Debug, Clone)]
struct Row {
    /// `e[k]` of [`diff_taps`] (`L + 1` taps).
    taps: Vec<f64>,
    /// `⌊L/2⌋`: `W[b] = Σ_k e[k]·x[b + shift − k]`.
    shift: usize,
    /// Samples b.
    at: Vec<usize>,
}

/// Where a channel's features are taken, and the taps that evaluate them.
#[derive(Debug, Clone)]
pub struct FeatureTaps {
    rows: Vec<Row>,
}

/// Where the channel's axle is on the bridge, for [`FeatureTaps::new`].
#[derive(Debug, Clone, Copy)]
pub struct OnBridge {
    /// Sampling rate (Hz).
    pub fs: f64,
    /// Vehicle speed (m/s).
    pub speed: f64,
    /// Distance of the channel's axle behind the front axle (m); the record
    /// starts as the front axle enters.
    pub axle_offset: f64,
    /// Span (m).
    pub span: f64,
}

impl FeatureTaps {
    /// The feature layout of a channel whose band is rows `band` of
    /// `scales` (samples), for records of `n` samples.
    pub fn new(
        spec: &KernelSpec,
        scales: &[f64],
        band: Range<usize>,
        n: usize,
        g: OnBridge,
    ) -> Result<FeatureTaps> {
        let picks: Vec<usize> = match band.len() {
            0 => Vec::new(),
            1 => vec![band.start],
            2 => vec![band.start, band.end - 1],
            _ => vec![band.start, band.start + (band.len() - 1) / 2, band.end - 1],
        };
        let last = n.saturating_sub(1) as f64;
        let k0 = (g.axle_offset * g.fs / g.speed).clamp(0.0, last);
        let k1 = ((g.axle_offset + g.span) * g.fs / g.speed).clamp(0.0, last);
        let mut rows = Vec::with_capacity(picks.len());
        for &i in &picks {
            let a = scales[i];
            let h = filter_for(spec, a)?;
            let m = (((k1 - k0) / a).floor() as usize + 1).clamp(MIN_POSITIONS, MAX_POSITIONS);
            let at = (0..m)
                .map(|j| (k0 + j as f64 * (k1 - k0) / (m - 1) as f64).round() as usize)
                .collect();
            rows.push(Row {
                shift: h.len() / 2,
                taps: diff_taps(&h, a),
                at,
            });
        }
        Ok(FeatureTaps { rows })
    }

    /// Features per record.
    pub fn len(&self) -> usize {
        self.rows.iter().map(|r| r.at.len()).sum()
    }

    /// True when there are no features.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The features of ΔW = W(x): the transform of the (prepared)
    /// difference signal `x`, zero-padded, at every row's samples.
    pub fn features(&self, x: &[f64]) -> Vec<f32> {
        let n = x.len() as isize;
        let mut out = Vec::with_capacity(self.len());
        for r in &self.rows {
            for &b in &r.at {
                let centre = (b + r.shift) as isize;
                let mut acc = 0.0;
                for (k, &e) in r.taps.iter().enumerate() {
                    let j = centre - k as isize;
                    if (0..n).contains(&j) {
                        acc += e * x[j as usize];
                    }
                }
                out.push(acc as f32);
            }
        }
        out
    }
}

/// Per (K, channel) slot of a Monte-Carlo scenario: the features of every
/// run, flattened run-major (`runs × p`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Features {
    /// Features per run.
    pub p: usize,
    /// Healthy-vs-healthy (h0) features of each run.
    pub h0: Vec<f32>,
    /// Damaged-vs-healthy (h1) features of each run.
    pub h1: Vec<f32>,
}

/// The bound of one (channel, K) of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bound {
    /// Channel name.
    pub channel: String,
    /// Passes K per hypothesis.
    pub passes: usize,
    /// Features p.
    pub features: usize,
    /// Runs that trained s and C (the even runs).
    pub train_runs: usize,
    /// Held-out runs on which the AUC is measured (the odd runs).
    pub test_runs: usize,
    /// Ledoit–Wolf shrinkage intensity of C (0 = sample covariance, 1 = scaled identity).
    pub shrinkage: f64,
    /// AUC of t = sᵀC⁻¹x on the held-out runs.
    pub auc: f64,
    /// Bootstrap 95 % interval of `auc`: low end.
    pub auc_lo: f64,
    /// Bootstrap 95 % interval of `auc`: high end.
    pub auc_hi: f64,
    /// d̂ = √(sᵀS⁻¹s) as estimated (biased upwards), where p ≤ n₀/4.
    pub dprime_plugin: Option<f64>,
    /// d′ with the plug-in bias removed, where p ≤ n₀/4.
    pub dprime: Option<f64>,
    /// Φ(d′/√2): the AUC of the optimal linear detector, where p ≤ n₀/4.
    pub auc_dprime: Option<f64>,
    /// AUC of the quadratic (Gaussian log-likelihood-ratio) statistic on
    /// the held-out runs, with its bootstrap 95 % interval; `None` where the
    /// h1 covariance is singular.
    pub quadratic: Option<[f64; 3]>,
}

/// The rows of `flat` (`p` per row) at even or odd positions.
fn half(flat: &[f32], p: usize, odd: bool) -> Vec<&[f32]> {
    flat.chunks_exact(p).skip(odd as usize).step_by(2).collect()
}

/// Mean vector of `rows`.
fn mean(rows: &[&[f32]], p: usize) -> DVector<f64> {
    let mut m = DVector::zeros(p);
    for r in rows {
        for (a, &x) in m.iter_mut().zip(r.iter()) {
            *a += x as f64;
        }
    }
    m / rows.len() as f64
}

/// `rows` minus `m`, one row per sample (`n × p`).
fn centred(rows: &[&[f32]], m: &DVector<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), m.len(), |i, j| rows[i][j] as f64 - m[j])
}

/// Ledoit–Wolf (2004) shrinkage of the covariance of centred samples `x`
/// (`n × p`) towards μI, μ = tr(S)/p, with S = xᵀx/n: returns (the shrunk
/// covariance, the intensity δ = min(b̄², d²)/d²), b̄² = Σₖ‖xₖxₖᵀ − S‖²/n²,
/// d² = ‖S − μI‖² (Frobenius).
pub fn ledoit_wolf(x: &DMatrix<f64>) -> (DMatrix<f64>, f64) {
    let (n, p) = x.shape();
    let s = x.transpose() * x / n as f64;
    let mu = s.trace() / p as f64;
    let target = DMatrix::<f64>::identity(p, p) * mu;
    let d2 = (&s - &target).norm_squared();
    let mut b2 = 0.0;
    for k in 0..n {
        let xk = x.row(k).transpose();
        b2 += (&xk * xk.transpose() - &s).norm_squared();
    }
    b2 /= (n * n) as f64;
    let delta = if d2 > 0.0 { b2.min(d2) / d2 } else { 1.0 };
    (s * (1.0 - delta) + target * delta, delta)
}

/// The bound from one slot's features (`p` per run, runs in order), its
/// bootstrap from `resamples` resamples seeded by `seed`; `None` where it
/// cannot be formed (fewer than 2 even and 1 odd run per hypothesis, a
/// zero h0 covariance).
pub fn bound(
    channel: &str,
    passes: usize,
    f: &Features,
    resamples: usize,
    seed: u64,
) -> Option<Bound> {
    let p = f.p;
    if p == 0 || f.h0.len() != f.h1.len() || !f.h0.len().is_multiple_of(p) {
        return None;
    }
    let (e0, e1) = (half(&f.h0, p, false), half(&f.h1, p, false));
    let (o0, o1) = (half(&f.h0, p, true), half(&f.h1, p, true));
    if e0.len() < 2 || o0.is_empty() {
        return None;
    }
    let m0 = mean(&e0, p);
    let sig = mean(&e1, p) - &m0;
    let x0 = centred(&e0, &m0);
    let (c, shrinkage) = ledoit_wolf(&x0);
    let k0 = c.cholesky()?;
    let w = k0.solve(&sig);
    let t = |rows: &[&[f32]]| -> Vec<f64> {
        rows.iter()
            .map(|r| r.iter().zip(w.iter()).map(|(&x, &wj)| x as f64 * wj).sum())
            .collect()
    };
    let (t0, t1) = (t(&o0), t(&o1));
    let ([auc_lo, auc_hi], _) = stats::bootstrap(&t0, &t1, 0.05, resamples, seed);
    let quadratic = quadratic(&m0, &k0, &e1, &o0, &o1, resamples, seed);
    let (n0, n1) = (e0.len() as f64, e1.len() as f64);
    let pf = p as f64;
    let (dprime_plugin, dprime) = if pf <= MAX_P_OVER_N * n0 {
        let s_u = x0.transpose() * &x0 / (n0 - 1.0);
        match s_u.cholesky() {
            Some(ch) => {
                let d2 = sig.dot(&ch.solve(&sig));
                let unbiased = (n0 - pf - 2.0) / (n0 - 1.0) * d2 - pf * (1.0 / n0 + 1.0 / n1);
                (Some(d2.sqrt()), Some(unbiased.max(0.0).sqrt()))
            }
            None => (None, None),
        }
    } else {
        (None, None)
    };
    Some(Bound {
        channel: channel.to_string(),
        passes,
        features: p,
        train_runs: e0.len(),
        test_runs: o0.len(),
        shrinkage,
        auc: stats::auc(&t0, &t1),
        auc_lo,
        auc_hi,
        dprime_plugin,
        dprime,
        auc_dprime: dprime.map(|d| super::dist::cdf(d / std::f64::consts::SQRT_2)),
        quadratic,
    })
}

/// The quadratic bound: h0 ~ N(m0, C0) (C0 given by its Cholesky factor `k0`) and h1 ~ N(m1, c1) with m1, c1
/// (Ledoit–Wolf) from the training rows `e1`, the log-likelihood ratio on
/// the held-out rows `o0`, `o1`: [AUC, low, high].
fn quadratic(
    m0: &DVector<f64>,
    k0: &nalgebra::Cholesky<f64, nalgebra::Dyn>,
    e1: &[&[f32]],
    o0: &[&[f32]],
    o1: &[&[f32]],
    resamples: usize,
    seed: u64,
) -> Option<[f64; 3]> {
    let m1 = mean(e1, m0.len());
    let (c1, _) = ledoit_wolf(&centred(e1, &m1));
    let k1 = c1.cholesky()?;
    let log_det = |k: &nalgebra::Cholesky<f64, nalgebra::Dyn>| -> f64 {
        2.0 * k.l_dirty().diagonal().iter().map(|d| d.ln()).sum::<f64>()
    };
    let offset = log_det(k0) - log_det(&k1);
    let llr = |rows: &[&[f32]]| -> Vec<f64> {
        rows.iter()
            .map(|r| {
                let x = DVector::from_iterator(r.len(), r.iter().map(|&v| v as f64));
                let (d0, d1) = (&x - m0, &x - &m1);
                d0.dot(&k0.solve(&d0)) - d1.dot(&k1.solve(&d1)) + offset
            })
            .collect()
    };
    let (t0, t1) = (llr(o0), llr(o1));
    let ([lo, hi], _) = stats::bootstrap(&t0, &t1, 0.05, resamples, seed ^ 0x9e37_79b9_7f4a_7c15);
    Some([stats::auc(&t0, &t1), lo, hi])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cwt::kernel::naive_cwt_row_for;
    use crate::study::jobs::normal;

    /// The features equal the naive transform (MODEL.md §8) of the signal
    /// at the chosen rows and samples, to f32 rounding (1e-6 relative).
    #[test]
    fn features_are_the_transform_at_their_samples() {
        let spec = KernelSpec::default();
        let fs = 100.0;
        let n = 900;
        let x: Vec<f64> = (0..n)
            .map(|i| (0.07 * i as f64).sin() + 0.3 * normal(i as u64))
            .collect();
        let scales = [8.0, 12.5, 20.0, 31.0, 45.0];
        let g = OnBridge {
            fs,
            speed: 2.0,
            axle_offset: 1.5,
            span: 12.0,
        };
        let f = FeatureTaps::new(&spec, &scales, 1..5, n, g).unwrap();
        assert_eq!(f.rows.len(), 3);
        let got = f.features(&x);
        assert_eq!(got.len(), f.len());
        let mut i = 0;
        for (row, &si) in f.rows.iter().zip(&[1usize, 2, 4]) {
            let want = naive_cwt_row_for(&spec, &x, scales[si]).unwrap();
            // On the bridge: 0.75 s .. 6.75 s = samples 75 .. 675.
            assert_eq!(row.at[0], 75);
            assert_eq!(*row.at.last().unwrap(), 675);
            for &b in &row.at {
                let d = (got[i] as f64 - want[b]).abs();
                assert!(
                    d <= 1e-6 * want[b].abs().max(1e-3),
                    "scale {}: {} vs {}",
                    scales[si],
                    got[i],
                    want[b]
                );
                i += 1;
            }
        }
    }

    /// Gaussian features: `n` runs per hypothesis of `p` features with an
    /// AR(1) covariance (ρ = 0.6) and signature `s` under h1.
    fn gaussian(n: usize, p: usize, s: &[f64], seed: u64) -> Features {
        let draw = |k: u64| -> Vec<f32> {
            let mut out = Vec::with_capacity(n * p);
            for r in 0..n {
                let mut prev = 0.0;
                for (j, &sj) in s.iter().enumerate() {
                    let z =
                        normal(seed ^ (k << 40) ^ ((r * p + j) as u64).wrapping_mul(0x9e37_79b9));
                    let v = if j == 0 { z } else { 0.6 * prev + 0.8 * z };
                    prev = v;
                    out.push((v + if k == 1 { sj } else { 0.0 }) as f32);
                }
            }
            out
        };
        Features {
            p,
            h0: draw(0),
            h1: draw(1),
        }
    }

    /// d = √(sᵀC⁻¹s) for the AR(1) covariance of [`gaussian`].
    fn true_dprime(s: &[f64]) -> f64 {
        let p = s.len();
        let c = DMatrix::from_fn(p, p, |i, j| 0.6f64.powi((i as i32 - j as i32).abs()));
        let sv = DVector::from_column_slice(s);
        sv.dot(&c.cholesky().unwrap().solve(&sv)).sqrt()
    }

    /// A known signature in known Gaussian noise: the held-out AUC of t
    /// covers Φ(d/√2), and d′ is within 4 standard errors of d (its
    /// standard error ≈ √((1/n₀ + 1/n₁)(1 + d²/4))... about 0.035 here).
    #[test]
    fn known_signature_reaches_the_closed_form() {
        let p = 8;
        let s: Vec<f64> = (0..p)
            .map(|j| 0.5 * (1.0 + (j as f64 * 0.9).sin()))
            .collect();
        let d = true_dprime(&s);
        assert!((1.0..2.5).contains(&d), "d = {d}");
        let f = gaussian(4000, p, &s, 7);
        let b = bound("axle1", 1, &f, 1000, 3).unwrap();
        let want = 0.5 * libm::erfc(-d / 2.0);
        assert!(
            b.auc_lo <= want && want <= b.auc_hi,
            "{b:?} vs Φ(d/√2) = {want}"
        );
        let dp = b.dprime.unwrap();
        assert!((dp - d).abs() < 0.14, "d′ {dp} vs {d}");
        assert!((b.auc_dprime.unwrap() - want).abs() < 0.03, "{b:?}");
        assert_eq!((b.train_runs, b.test_runs, b.features), (2000, 2000, p));
    }

    /// The plug-in bias: with p = 40 features and 200 even runs, d̂² is
    /// (n₀−1)/(n₀−p−2)·(d² + 2p/n₀) ≈ 1.26·(d² + 0.4) on average; the
    /// corrected d² averages d² (over 24 seeds: within 3 standard errors of
    /// the mean), the plug-in does not.
    #[test]
    fn dprime_bias_correction_is_unbiased() {
        let p = 40;
        let s: Vec<f64> = (0..p)
            .map(|j| if j % 5 == 0 { 0.45 } else { 0.0 })
            .collect();
        let d2 = true_dprime(&s).powi(2);
        let (mut fixed, mut plug) = (Vec::new(), Vec::new());
        for seed in 0..24 {
            let b = bound("axle1", 1, &gaussian(400, p, &s, 100 + seed), 100, 1).unwrap();
            fixed.push(b.dprime.unwrap().powi(2));
            plug.push(b.dprime_plugin.unwrap().powi(2));
        }
        let m = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let se = |v: &[f64]| {
            let mu = m(v);
            (v.iter().map(|x| (x - mu).powi(2)).sum::<f64>()
                / (v.len() - 1) as f64
                / v.len() as f64)
                .sqrt()
        };
        assert!(
            (m(&fixed) - d2).abs() < 3.0 * se(&fixed),
            "corrected {} ± {} vs d² {d2}",
            m(&fixed),
            se(&fixed)
        );
        let expect_plug = (199.0 / 158.0) * (d2 + 2.0 * p as f64 / 200.0);
        assert!(
            (m(&plug) - expect_plug).abs() < 3.0 * se(&plug),
            "plug-in {} vs {expect_plug}",
            m(&plug)
        );
        assert!(m(&plug) - d2 > 6.0 * se(&plug));
    }

    /// No signature, many features: trained on the even runs, the held-out
    /// AUC stays at chance (its interval covers 0.5); trained on the runs it
    /// is measured on, it would be far above (over-fitting p = 48 to 50 runs).
    #[test]
    fn held_out_runs_keep_a_null_signature_at_chance() {
        let p = MAX_FEATURES;
        let f = gaussian(100, p, &vec![0.0; p], 11);
        let b = bound("axle1", 1, &f, 1000, 5).unwrap();
        assert!(b.auc_lo < 0.5 && 0.5 < b.auc_hi, "{b:?}");
        assert!(b.dprime.is_none(), "p/n = 48/50 is past {MAX_P_OVER_N}");
        assert!(b.shrinkage > 0.0 && b.shrinkage <= 1.0);
    }

    /// Zero-mean hypotheses that differ only in spread (h1 = 2·h0's scale):
    /// the linear bound is at chance, the quadratic one matches the energy
    /// detector ‖x‖² (the optimum for isotropic covariances) computed here
    /// on the same held-out runs, within its interval.
    #[test]
    fn quadratic_bound_sees_a_change_in_spread() {
        let p = 8;
        let mut f = gaussian(2000, p, &vec![0.0; p], 21);
        let g = gaussian(2000, p, &vec![0.0; p], 22);
        // h1: an independent draw at twice the scale, uncorrelated (isotropic).
        f.h1 = g.h0.iter().map(|v| 2.0 * v).collect();
        f.h0 = g.h1.clone();
        let b = bound("axle1", 1, &f, 500, 9).unwrap();
        assert!(b.auc_lo < 0.5 && 0.5 < b.auc_hi, "linear: {b:?}");
        let [q, lo, hi] = b.quadratic.unwrap();
        // The AR(1) covariance is shared, so the optimum is xᵀC⁻¹x; the
        // test's detector: xᵀC⁻¹x with the true C.
        let c = DMatrix::from_fn(p, p, |i, j| 0.6f64.powi((i as i32 - j as i32).abs()));
        let ch = c.cholesky().unwrap();
        let energy = |flat: &[f32]| -> Vec<f64> {
            half(flat, p, true)
                .iter()
                .map(|r| {
                    let x = DVector::from_iterator(p, r.iter().map(|&v| v as f64));
                    x.dot(&ch.solve(&x))
                })
                .collect()
        };
        let want = stats::auc(&energy(&f.h0), &energy(&f.h1));
        assert!(want > 0.9, "{want}");
        assert!(
            lo <= want && want <= hi && (q - want).abs() < 0.02,
            "quadratic {q} [{lo}, {hi}] vs {want}"
        );
    }

    /// Ledoit–Wolf against the estimator written as scikit-learn's
    /// `ledoit_wolf_shrinkage` (sums of squares of the samples).
    #[test]
    fn ledoit_wolf_matches_the_sum_of_squares_form() {
        let f = gaussian(30, 6, &[0.0; 6], 3);
        let rows = half(&f.h0, 6, false);
        let x = centred(&rows, &mean(&rows, 6));
        let (n, p) = (x.nrows() as f64, x.ncols() as f64);
        let x2 = x.map(|v| v * v);
        let emp_trace: f64 = x2.sum() / n;
        let mu = emp_trace / p;
        let beta_ = (x2.transpose() * &x2).sum();
        let delta_ = (x.transpose() * &x).map(|v| v * v).sum() / (n * n);
        let beta = (beta_ / n - delta_) / (p * n);
        let delta = (delta_ - 2.0 * mu * emp_trace + p * mu * mu) / p;
        let want = beta.min(delta) / delta;
        let (c, got) = ledoit_wolf(&x);
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        let s = x.transpose() * &x / n;
        let direct = &s * (1.0 - want) + DMatrix::<f64>::identity(6, 6) * (mu * want);
        assert!((c - direct).norm() < 1e-12);
    }
}
