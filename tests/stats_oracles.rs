//! Oracles for the Monte-Carlo statistics (`study::stats`) and for the
//! z-score map of `driveby compare` (issue 29): what no other test pinned.
//!
//! * the threshold is set on the even runs' h0 and the false-alarm rate
//!   measured on the odd runs' (hand-computed order statistics on halves
//!   that differ on purpose);
//! * the bootstrap interval of PD carries the threshold's uncertainty (a
//!   closed form from the binomial law of a resampled order statistic, and
//!   an independent percentile bootstrap written here);
//! * compare's z = ΔW / (S·√(1/n + 1/n_B)) against the closed form over the
//!   crossings' maps, for n_B = 2, 5, 20.

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use driveby::compare::align::Offset;
use driveby::compare::record::{ChannelSpec, Layout, Motion, RecordFile, TimeBase, Units};
use driveby::compare::{compare, CompareSpec};
use driveby::cwt::KernelSpec;
use driveby::study::jobs::normal;
use driveby::study::stats::{bootstrap, mc_stats};
use driveby::study::transform::BackendChoice;

/// h0 of 40 runs whose even runs (0, 2, …, 38) are `even(j)` and odd runs
/// (1, 3, …, 39) are `odd(j)`, j = 0 … 19.
fn interleaved(even: impl Fn(usize) -> f64, odd: impl Fn(usize) -> f64) -> Vec<f64> {
    (0..40)
        .map(|i| if i % 2 == 0 { even(i / 2) } else { odd(i / 2) })
        .collect()
}

/// PFA 1/8 (exact in binary): on 20 samples the threshold is the order
/// statistic of index ⌈(1 − 1/8)·20⌉ − 1 = ⌈17.5⌉ − 1 = 17 (0-based), on
/// 40 samples index ⌈35⌉ − 1 = 34.
const PFA: f64 = 0.125;

#[test]
fn threshold_is_set_on_the_even_runs_and_pfa_measured_on_the_odd_runs() {
    // Even runs small (0 … 19), odd runs large (100 … 119).
    let h0 = interleaved(|j| j as f64, |j| 100.0 + j as f64);
    let h1 = [16.5, 17.5, 50.0, 115.5];
    let s = mc_stats(&h0, &h1, &[], PFA, None, 100, 1);
    // Even half sorted 0 … 19: index 17 → 17. Every odd run (≥ 100) lies
    // above it: held-out PFA 20/20. h1 above 17: 17.5, 50, 115.5.
    assert_eq!(s.threshold, 17.0, "{s:?}");
    assert_eq!(s.pfa, 1.0, "{s:?}");
    assert_eq!(s.pd, 0.75, "{s:?}");
    assert_eq!(s.pfa_target, PFA);
    // (From all 40 runs the threshold would be index 34 of 0…19,100…119:
    // 114, PFA 5/20, PD 1/4; from the odd runs 117, PFA 2/20; from the first
    // 20 runs, 0,100,1,101,…: 108.)

    // The other way round: even runs large, odd runs small.
    let h0 = interleaved(|j| 100.0 + j as f64, |j| j as f64);
    let s = mc_stats(&h0, &h1, &[], PFA, None, 100, 1);
    // Even half 100 … 119: index 17 → 117; no odd run above it; h1 above
    // 117: none.
    assert_eq!(s.threshold, 117.0, "{s:?}");
    assert_eq!(s.pfa, 0.0, "{s:?}");
    assert_eq!(s.pd, 0.0, "{s:?}");

    // An odd number of runs (41): the even half is runs 0, 2, …, 40 (21
    // values), the odd half 1, …, 39 (20). h0[i] = i: even half 0, 2, …, 40,
    // index ⌈(7/8)·21⌉ − 1 = ⌈18.375⌉ − 1 = 18 → 36; odd runs above 36: 37, 39.
    let h0: Vec<f64> = (0..41).map(|i| i as f64).collect();
    let s = mc_stats(&h0, &[36.5, 35.5], &[], PFA, None, 100, 1);
    assert_eq!(s.threshold, 36.0, "{s:?}");
    assert_eq!(s.pfa, 2.0 / 20.0, "{s:?}");
    assert_eq!(s.pd, 0.5, "{s:?}");
}

/// P(Bin(n, p) ≥ k).
fn binomial_tail(n: u64, p: f64, k: u64) -> f64 {
    (k..=n)
        .map(|j| {
            let c: f64 = (0..j).map(|i| (n - i) as f64 / (i + 1) as f64).product();
            c * p.powi(j as i32) * (1.0 - p).powi((n - j) as i32)
        })
        .sum()
}

/// With every h1 equal to c, a resample of h1 is c again, so each bootstrap
/// replicate's PD is exactly 1 or 0: 1 when the resampled threshold half's
/// threshold is below c. That threshold is the order statistic of index 17
/// of 20 draws (with replacement) from the even runs' 0 … 19, so it lies
/// below c exactly when at least 18 of the 20 draws do: P(PD* = 1) =
/// P(Bin(20, p) ≥ 18), p = #{j < c}/20. The interval's width then comes
/// only from the threshold's resampling: with a fixed threshold it would
/// be one point.
///
/// The 2.5 % and 97.5 % percentiles of B = 2000 replicates (linear
/// interpolation at 0.025·1999 = 49.975 and 1949.025) are 0 and 1 as soon
/// as at least 51 replicates are 0 and at least 51 are 1; the counts are
/// Bin(2000, P) and each case below is chosen with its expected counts at
/// least 10 standard deviations from the 51 on the side it asserts.
#[test]
fn bootstrap_pd_interval_carries_the_threshold_s_resampling() {
    let h0 = interleaved(|j| j as f64, |j| 1000.0 + j as f64);
    let b = 2000;
    let count_sd = |p: f64| (b as f64 * p, (b as f64 * p * (1.0 - p)).sqrt());
    // (c, PFA, k: the threshold is below c when at least k of the 20 draws
    // are, the point PD, the expected interval)
    for (c, pfa, k, pd, expect) in [
        // k = 18 of 20 below 17.5 (p = 0.9): P = 0.677; threshold 17 < 17.5.
        (17.5, PFA, 18, 1.0, [0.0, 1.0]),
        // p = 0.85: P = 0.405; threshold 17 > 16.5.
        (16.5, PFA, 18, 0.0, [0.0, 1.0]),
        // PFA 1/4: index ⌈15⌉ − 1 = 14, so 15 of 20 below 18.5 (p = 0.95):
        // P = 1 − 3e-4, the replicates are all 1 (but ~0.6).
        (18.5, 0.25, 15, 1.0, [1.0, 1.0]),
        // PFA 1/4 and c = 11.5 (p = 0.6): 15 of 20 below: P = 0.126,
        // zeros ~1748, ones ~252 (sd 15): [0, 1] again.
        (11.5, 0.25, 15, 0.0, [0.0, 1.0]),
    ] {
        let p = (0..20).filter(|&j| (j as f64) < c).count() as f64 / 20.0;
        let p1 = binomial_tail(20, p, k);
        let (ones, sd1) = count_sd(p1);
        let (zeros, sd0) = count_sd(1.0 - p1);
        // The closed form says which ends are 0 and 1, with a wide margin.
        let lo_is_zero = zeros - 51.0 > 10.0 * sd0.max(1.0);
        let lo_is_one = 51.0 - zeros > 10.0 * sd0.max(1.0);
        let hi_is_one = ones - 51.0 > 10.0 * sd1.max(1.0);
        assert!(lo_is_zero || lo_is_one, "case c = {c}: P = {p1}");
        assert!(hi_is_one, "case c = {c}: P = {p1}");
        assert_eq!([if lo_is_zero { 0.0 } else { 1.0 }, 1.0], expect);
        let h1 = vec![c; 30];
        let s = mc_stats(&h0, &h1, &[], pfa, None, b, 7);
        assert_eq!(s.pd, pd, "c = {c}");
        assert_eq!([s.pd_lo, s.pd_hi], expect, "c = {c}: P(PD* = 1) = {p1:.4}");
        let (_, pd_ci) = bootstrap(&h0, &h1, pfa, b, 7);
        assert_eq!(pd_ci, [s.pd_lo, s.pd_hi]);
    }
}

/// SplitMix64: the test's own generator, independent of the crate's ChaCha8.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * n as f64) as usize
    }
}

/// The percentile bootstrap of PD as docs/studies.md states it, written
/// here from the definitions: per replicate, h1 resampled and, when
/// `resample_threshold`, the even runs' h0 resampled and the threshold
/// (the ⌈(1 − PFA)·n⌉-th smallest) re-set on it; the 2.5 % and 97.5 %
/// percentiles (linear interpolation between order statistics).
fn independent_pd_interval(
    h0: &[f64],
    h1: &[f64],
    pfa: f64,
    b: usize,
    resample_threshold: bool,
) -> [f64; 2] {
    let even: Vec<f64> = h0.iter().step_by(2).copied().collect();
    let kth = |x: &[f64]| {
        let mut s = x.to_vec();
        s.sort_by(f64::total_cmp);
        s[((1.0 - pfa) * s.len() as f64).ceil() as usize - 1]
    };
    let mut rng = SplitMix(0x5EED);
    let mut pds: Vec<f64> = (0..b)
        .map(|_| {
            let a1: Vec<f64> = (0..h1.len()).map(|_| h1[rng.below(h1.len())]).collect();
            let th = if resample_threshold {
                let t: Vec<f64> = (0..even.len())
                    .map(|_| even[rng.below(even.len())])
                    .collect();
                kth(&t)
            } else {
                kth(&even)
            };
            a1.iter().filter(|&&v| v > th).count() as f64 / a1.len() as f64
        })
        .collect();
    pds.sort_by(f64::total_cmp);
    let q = |q: f64| {
        let h = q * (b - 1) as f64;
        let i = h.floor() as usize;
        pds[i] + (h - i as f64) * (pds[(i + 1).min(b - 1)] - pds[i])
    };
    [q(0.025), q(0.975)]
}

/// Normal samples: h0 ~ N(0, 1) (100 runs: a threshold half of 50), h1 ~
/// N(2, 1) (100 runs), PFA 0.05. The threshold, the 48th smallest of 50,
/// moves by ≈ 0.3 between resamples, and PD with it (dPD/dth ≈ φ(0.36) ≈
/// 0.37), so the interval with the threshold resampled (width ≈ 0.45) is
/// about twice as wide as with h1 resampled alone (≈ 0.19, the binomial
/// √(PD(1 − PD)/100)). The crate's interval (B = 4000, ChaCha8) must match
/// the independent bootstrap with the threshold resampled (B = 40000,
/// SplitMix64) within 0.04 at each end, and differ from the one without by
/// more than that. Tolerance: the Monte-Carlo error of a 2.5 % percentile
/// of B = 4000 replicates is ≈ √(0.025·0.975/B)/density ≈ 0.0025/0.5 ≈
/// 0.005 (the second bootstrap's a third of it), plus the PD's 0.01 steps:
/// 0.04 is over five standard errors.
#[test]
fn bootstrap_pd_interval_matches_an_independent_bootstrap() {
    let h0: Vec<f64> = (0..100).map(|i| normal(7_000_000 + i)).collect();
    let h1: Vec<f64> = (0..100).map(|i| 2.0 + normal(9_000_000 + i)).collect();
    let s = mc_stats(&h0, &h1, &[], 0.05, None, 4000, 11);
    let with = independent_pd_interval(&h0, &h1, 0.05, 40_000, true);
    let without = independent_pd_interval(&h0, &h1, 0.05, 40_000, false);
    eprintln!(
        "crate [{}, {}], independent with threshold resampling {with:?}, without {without:?}",
        s.pd_lo, s.pd_hi
    );
    let tol = 0.04;
    assert!((s.pd_lo - with[0]).abs() < tol, "{s:?} vs {with:?}");
    assert!((s.pd_hi - with[1]).abs() < tol, "{s:?} vs {with:?}");
    // The two oracles are far apart on this data, so the check above
    // cannot pass with a fixed threshold.
    let gap = (with[0] - without[0])
        .abs()
        .max((with[1] - without[1]).abs());
    assert!(gap > 3.0 * tol, "{with:?} vs {without:?}");
    assert!(
        (with[1] - with[0]) > 1.5 * (without[1] - without[0]),
        "{with:?} vs {without:?}"
    );
}

/// A record `t_s,x_front_m,a` at 100 Hz and 2 m/s over a 10 m span (from
/// −1 s to 6 s), `a` two tones plus `e·sin(2π·3.3t + φ)`.
fn write_record(path: &Path, e: f64, phi: f64) {
    let mut s = String::from("t_s,x_front_m,a\n");
    for k in 0..700 {
        let t = -1.0 + k as f64 / 100.0;
        let a =
            (TAU * 2.0 * t).sin() + 0.3 * (TAU * 0.7 * t).cos() + e * (TAU * 3.3 * t + phi).sin();
        s += &format!("{t},{},{a}\n", 2.0 * t);
    }
    std::fs::write(path, s).unwrap();
}

fn files(paths: &[PathBuf]) -> Vec<RecordFile> {
    paths
        .iter()
        .map(|p| RecordFile {
            path: p.clone(),
            entry_s: None,
            exit_s: None,
        })
        .collect()
}

fn spec(base: &[PathBuf], cur: &[PathBuf]) -> CompareSpec {
    CompareSpec {
        layout: Layout {
            time: TimeBase::Column("t_s".into()),
            motion: Motion::Position("x_front_m".into()),
            channels: vec![ChannelSpec {
                name: "a".into(),
                axle_offset_m: 0.0,
            }],
            units: Units::MetresPerSecond2,
        },
        baseline: files(base),
        current: files(cur),
        span_m: 10.0,
        vehicle_length_m: 0.0,
        margin_before_m: 0.0,
        margin_after_m: 0.0,
        rate_hz: 100.0,
        kernel: KernelSpec::default(),
        frequencies_hz: driveby::cwt::log_frequencies(1.0, 8.0, 12).unwrap(),
        band_hz: Some([1.5, 3.0]),
        offset: Offset::Mean,
        spread_floor: 1e-3,
        backend: BackendChoice::Cpu,
        vehicle: None,
        contact_band_hz: None,
        bridge_hz: None,
    }
}

/// docs/compare.md, step 7: the baseline mean M_B and spread S (ddof 1,
/// floored at 10⁻³·RMS(M_B)); for each current crossing ΔW = W − M_B and
/// z = ΔW / (S·√(1 + 1/n_B)); for the current mean ΔW = M_C − M_B and
/// z = ΔW / (S·√(1/n_C + 1/n_B)). The oracle forms M_B, S, M_C and z here
/// from the crossings' maps (`CompareResult::baseline`/`current`, the maps
/// on the common grid that step 7 starts from), for n_B = 2, 5 and 20.
///
/// Tolerance: ΔW and z are stored as f32 (2 roundings of 2⁻²⁴ ≈ 6e-8
/// relative) and the means are summed in another order (≈ 1e-16 of the
/// maps, against a spread ≥ 10⁻³ of their RMS): |z − z_oracle| ≤
/// 1e-6·|z_oracle| + 1e-9. Without the baseline's term the scale differs by
/// √(1 + n/n_B) ≥ √1.05 (2.5 %).
#[test]
fn compare_z_is_the_difference_over_the_spread_of_a_difference_of_means() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let rec = |name: String, e: f64, phi: f64| {
        let p = d.join(name);
        write_record(&p, e, phi);
        p
    };
    let base_all: Vec<PathBuf> = (0..20)
        .map(|i| rec(format!("b{i}.csv"), 0.05 + 0.01 * i as f64, 0.7 * i as f64))
        .collect();
    let cur: Vec<PathBuf> = (0..3)
        .map(|i| rec(format!("c{i}.csv"), 0.4 + 0.1 * i as f64, 1.0 + i as f64))
        .collect();
    for nb in [2usize, 5, 20] {
        let r = compare(&spec(&base_all[..nb], &cur)).unwrap();
        assert_eq!(r.baseline.len(), nb);
        let len = r.baseline[0].maps[0].len();
        let b: Vec<Vec<f64>> = r
            .baseline
            .iter()
            .map(|c| c.maps[0].iter().map(|&v| v as f64).collect())
            .collect();
        let c: Vec<Vec<f64>> = r
            .current
            .iter()
            .map(|c| c.maps[0].iter().map(|&v| v as f64).collect())
            .collect();
        let mean = |m: &[Vec<f64>]| -> Vec<f64> {
            (0..len)
                .map(|k| m.iter().map(|x| x[k]).sum::<f64>() / m.len() as f64)
                .collect()
        };
        let mb = mean(&b);
        let mc = mean(&c);
        let rms = (mb.iter().map(|v| v * v).sum::<f64>() / len as f64).sqrt();
        let s: Vec<f64> = (0..len)
            .map(|k| {
                let v = b.iter().map(|x| (x[k] - mb[k]).powi(2)).sum::<f64>() / (nb - 1) as f64;
                v.sqrt().max(1e-3 * rms)
            })
            .collect();
        let nbf = nb as f64;
        let names: Vec<&str> = r.comparisons.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            ["current_1", "current_2", "current_3", "current_mean"],
            "one channel: each current crossing, then their mean"
        );
        for cmp in &r.comparisons {
            let (w, n) = match cmp.name.as_str() {
                "current_mean" => (&mc, c.len() as f64),
                name => {
                    let i: usize = name.strip_prefix("current_").unwrap().parse().unwrap();
                    (&c[i - 1], 1.0)
                }
            };
            let scale = (1.0 / n + 1.0 / nbf).sqrt();
            let z = cmp.z.as_ref().expect("z with >= 2 baseline records");
            assert_eq!(z.len(), len);
            let mut worst = 0.0f64;
            for (k, &got) in z.iter().enumerate() {
                let want = (w[k] - mb[k]) / (s[k] * scale);
                let err = (got as f64 - want).abs();
                assert!(
                    err <= 1e-6 * want.abs() + 1e-9,
                    "n_B = {nb}, {}: z[{k}] = {got} against {want}",
                    cmp.name,
                );
                worst = worst.max(want.abs());
            }
            // The maps differ: z is far from 0, so the 2.5 % would show.
            assert!(worst > 1.0, "n_B = {nb}, {}: max |z| {worst}", cmp.name);
        }
    }
}

/// The moments beside every AUC (`h0_mean`, `h0_std`, `h1_mean`, `h1_std`
/// of montecarlo.csv): the sample mean and the ddof = 1 standard deviation,
/// hand-computed (cargo-mutants found them unpinned: `mean_std` replaced by
/// a constant survived). h0 = 1, 2, 4, 9: mean 4, variance (9 + 4 + 0 +
/// 25)/3 = 38/3; h1 = 10, 10: mean 10, sd 0; one run: sd 0.
#[test]
fn h0_and_h1_moments_are_the_sample_mean_and_ddof1_sd() {
    let s = mc_stats(&[1.0, 2.0, 4.0, 9.0], &[10.0, 10.0], &[], PFA, None, 100, 1);
    assert_eq!(s.h0_mean, 4.0);
    assert!(
        (s.h0_std - (38.0f64 / 3.0).sqrt()).abs() < 1e-15,
        "{}",
        s.h0_std
    );
    assert_eq!(s.h1_mean, 10.0);
    assert_eq!(s.h1_std, 0.0);
    let one = mc_stats(&[1.0, 2.0, 4.0, 9.0], &[-3.5], &[], PFA, None, 100, 1);
    assert_eq!((one.h1_mean, one.h1_std), (-3.5, 0.0));
}

/// The moments are computed stably (two passes, Σ(a − m)²), as numpy's
/// `std(ddof=1)`. h0 = 10⁹ + 0.3, 1.7, 2.9, 4.1: the reference sd is that
/// of the differences from the first value (exact by Sterbenz's lemma, and
/// small, so free of cancellation), to 1e-12 relative. The one-pass
/// Σ(a + m)(a − m) — the same in exact arithmetic, which cargo-mutants
/// found surviving the small-integer case — rounds each product at 10⁹
/// times the spread and is off by ~1e-7 here.
#[test]
fn moments_keep_their_digits_far_from_zero() {
    let h0: Vec<f64> = [0.3, 1.7, 2.9, 4.1].iter().map(|k| 1e9 + k).collect();
    let d: Vec<f64> = h0.iter().map(|a| a - h0[0]).collect();
    let dm = d.iter().sum::<f64>() / 4.0;
    let want = (d.iter().map(|x| (x - dm) * (x - dm)).sum::<f64>() / 3.0).sqrt();
    let s = mc_stats(&h0, &h0, &[], PFA, None, 100, 1);
    assert!(
        ((s.h0_std - want) / want).abs() < 1e-12,
        "{} vs {want}",
        s.h0_std
    );
    assert!(((s.h1_std - want) / want).abs() < 1e-12);
    assert!((s.h0_mean - (h0[0] + dm)).abs() <= 2.4e-7, "{}", s.h0_mean);
}

/// The location columns of montecarlo.csv, hand-computed (cargo-mutants
/// found `median` replaceable by a constant): locations 3, 1, 2, 10 m have
/// median 2.5 and 2.5/97.5 % quantiles 1.075 and 9.475 (linear
/// interpolation, numpy's default); with the damaged element at 6–8 m the
/// absolute errors |x − 7| = 4, 6, 5, 3 have median 4.5 (an element at 4–6 m
/// gave 3.5 with its centre mistaken for −1 too: cargo-mutants' `+` → `-`
/// in the centre survived it); with no damage the error column is −1.
#[test]
fn location_columns_are_the_medians_and_quantiles_of_the_runs() {
    let loc = [3.0, 1.0, 2.0, 10.0];
    let s = mc_stats(
        &[0.0, 1.0],
        &[2.0, 3.0],
        &loc,
        PFA,
        Some((6.0, 8.0)),
        100,
        1,
    );
    assert_eq!(s.location_median_m, 2.5);
    assert!(
        (s.location_lo_m - 1.075).abs() < 1e-12,
        "{}",
        s.location_lo_m
    );
    assert!(
        (s.location_hi_m - 9.475).abs() < 1e-12,
        "{}",
        s.location_hi_m
    );
    assert_eq!(s.location_abs_error_median_m, 4.5);
    let healthy = mc_stats(&[0.0, 1.0], &[2.0, 3.0], &loc, PFA, None, 100, 1);
    assert_eq!(healthy.location_abs_error_median_m, -1.0);
}

/// PD and PFA count the runs strictly above the threshold (docs/detection.md:
/// hit = â > â_dec): a run exactly at it is neither a detection nor a false
/// alarm. Here the even (threshold) half of h0 is all 1.0, so the threshold
/// is 1.0 exactly, and both the held-out half and h1 hold runs at it
/// (cargo-mutants' surviving `>` → `>=` in `frac_above`).
#[test]
fn runs_at_the_threshold_are_neither_detections_nor_false_alarms() {
    let h0 = [1.0, 1.0, 1.0, 0.0, 1.0, 2.0, 1.0, 1.0];
    let h1 = [1.0, 1.0, 2.0, 0.5];
    let loc = [7.5; 4];
    let s = mc_stats(&h0, &h1, &loc, 0.05, None, 0, 1);
    assert_eq!(s.threshold, 1.0);
    assert_eq!(s.pd, 0.25, "h1 = {h1:?}: only 2.0 lies above 1.0");
    assert_eq!(
        s.pfa, 0.25,
        "held-out h0 = [1, 0, 2, 1]: only 2.0 lies above 1.0"
    );
}

/// With no damaged runs (h1 empty) the bootstrap intervals are the chance AUC
/// and zero PD, as with no healthy ones, not NaN (0/0 in the AUC): the
/// guard tests each input alone (cargo-mutants' surviving `||` → `&&` in
/// `bootstrap`).
#[test]
fn bootstrap_of_an_empty_hypothesis_is_chance_not_nan() {
    let h = [1.0, 2.0, 3.0, 4.0];
    for (h0, h1) in [(&h[..], &[][..]), (&[][..], &h[..])] {
        assert_eq!(bootstrap(h0, h1, 0.05, 50, 7), ([0.5, 0.5], [0.0, 0.0]));
    }
}
