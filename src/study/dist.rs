//! The standard normal distribution: CDF, density, quantile, the log-CDF and
//! inverse Mills ratio that censored and probit likelihoods need, and the χ²₁
//! quantile of likelihood-ratio bounds, and the one normal generator
//! ([`normal_pair`]). One implementation for the crate.

use std::f64::consts::SQRT_2;

/// 1/√(2π).
const FRAC_1_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

/// Below this, [`ln_cdf`] and [`inv_mills`] use the continued fraction of the
/// Mills ratio instead of `erfc` (whose quotient φ/Φ loses digits in the far
/// tail, ~1e-14 at −10, and which underflows near −38).
const TAIL: f64 = -3.0;

/// Φ(x) = ½·erfc(−x/√2): no 1 − x cancellation, so the lower tail keeps its
/// relative accuracy.
pub fn cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / SQRT_2)
}

/// φ(x) = e^{−x²/2}/√(2π).
pub fn pdf(x: f64) -> f64 {
    FRAC_1_SQRT_2PI * (-0.5 * x * x).exp()
}

/// ln Φ(x), finite far into the lower tail (down to about −1e154).
pub fn ln_cdf(x: f64) -> f64 {
    if x >= TAIL {
        cdf(x).ln()
    } else {
        // Φ(x) = φ(x)·R(−x), R the Mills ratio.
        -0.5 * x * x - (2.0 * std::f64::consts::PI).sqrt().ln() + mills(-x).ln()
    }
}

/// The inverse Mills ratio φ(x)/Φ(x) (→ −x as x → −∞, → 0 as x → +∞): the
/// derivative of [`ln_cdf`].
pub fn inv_mills(x: f64) -> f64 {
    if x >= TAIL {
        pdf(x) / cdf(x)
    } else {
        1.0 / mills(-x)
    }
}

/// The Mills ratio R(t) = (1 − Φ(t))/φ(t) for t ≥ 3, by its continued
/// fraction 1/(t + 1/(t + 2/(t + 3/(t + …)))), evaluated from the tail
/// (Abramowitz & Stegun 26.2.14; 60 terms: truncation below 1e-17 at t ≥ 3).
fn mills(t: f64) -> f64 {
    let mut f = t;
    for k in (1..=60).rev() {
        f = t + k as f64 / f;
    }
    1.0 / f
}

/// Φ⁻¹(p) by Wichura's algorithm AS 241 (PPND16, Applied Statistics 37, 1988),
/// relative error about 1e-16; −∞ at 0, +∞ at 1, NaN outside [0, 1].
pub fn quantile(p: f64) -> f64 {
    if !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        return q * poly(&as241::A, r) / poly(&as241::B, r);
    }
    let r = (-(if q < 0.0 { p } else { 1.0 - p }).ln()).sqrt();
    let x = if r <= 5.0 {
        poly(&as241::C, r - 1.6) / poly(&as241::D, r - 1.6)
    } else {
        poly(&as241::E, r - 5.0) / poly(&as241::F, r - 5.0)
    };
    if q < 0.0 {
        -x
    } else {
        x
    }
}

/// The q quantile of χ² with one degree of freedom: Φ⁻¹((1 + q)/2)².
pub fn chi2_1_quantile(q: f64) -> f64 {
    quantile(0.5 * (1.0 + q)).powi(2)
}

/// c₀ + c₁x + … + c₇x⁷ by Horner's rule.
fn poly(c: &[f64; 8], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// AS 241's published coefficients, kept digit for digit (more than an f64
/// holds; the compiler rounds them correctly).
#[allow(clippy::excessive_precision)]
mod as241 {
    // AS 241's coefficients: central region |p − ½| ≤ 0.425 …
    pub const A: [f64; 8] = [
        3.387_132_872_796_366_608,
        133.141_667_891_784_377_45,
        1_971.590_950_306_551_442_7,
        13_731.693_765_509_461_125,
        45_921.953_931_549_871_457,
        67_265.770_927_008_700_853,
        33_430.575_583_588_128_105,
        2_509.080_928_730_122_672_7,
    ];
    pub const B: [f64; 8] = [
        1.0,
        42.313_330_701_600_911_252,
        687.187_007_492_057_908_3,
        5_394.196_021_424_751_107_7,
        21_213.794_301_586_595_867,
        39_307.895_800_092_710_61,
        28_729.085_735_721_942_674,
        5_226.495_278_852_545_925,
    ];
    // … intermediate tail r = √(−ln min(p, 1 − p)) ≤ 5 …
    pub const C: [f64; 8] = [
        1.423_437_110_749_683_577_34,
        4.630_337_846_156_545_295_9,
        5.769_497_221_460_691_405_5,
        3.647_848_324_763_204_605_04,
        1.270_458_252_452_368_382_58,
        0.241_780_725_177_450_611_77,
        0.022_723_844_989_269_184_583_3,
        7.745_450_142_783_414_076_4e-4,
    ];
    pub const D: [f64; 8] = [
        1.0,
        2.053_191_626_637_758_821_87,
        1.676_384_830_183_803_849_4,
        0.689_767_334_985_100_004_55,
        0.148_103_976_427_480_074_59,
        0.015_198_666_563_616_457_196_6,
        5.475_938_084_995_344_946e-4,
        1.050_750_071_644_416_843_24e-9,
    ];
    // … and far tail r > 5.
    pub const E: [f64; 8] = [
        6.657_904_643_501_103_777_2,
        5.463_784_911_164_114_369_9,
        1.784_826_539_917_291_335_8,
        0.296_560_571_828_504_891_23,
        0.026_532_189_526_576_123_093,
        0.001_242_660_947_388_078_438_6,
        2.711_555_568_743_487_578_15e-5,
        2.010_334_399_292_288_132_65e-7,
    ];
    pub const F: [f64; 8] = [
        1.0,
        0.599_832_206_555_887_937_69,
        0.136_929_880_922_735_805_31,
        0.014_875_361_290_850_614_852_5,
        7.868_691_311_456_132_591e-4,
        1.846_318_317_510_054_681_8e-5,
        1.421_511_758_316_445_888_7e-7,
        2.044_263_103_389_939_785_64e-15,
    ];
}

/// Two independent standard normals from two uniforms of `rng` (Box–Muller):
/// the one normal generator of the project (noise, speed jitter).
pub fn normal_pair(rng: &mut rand_chacha::ChaCha8Rng) -> (f64, f64) {
    use rand::Rng;
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    let r = (-2.0 * u1.ln()).sqrt();
    let th = std::f64::consts::TAU * u2;
    (r * th.cos(), r * th.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Φ⁻¹ against reference values (40-digit mpmath, rounded to f64) to
    /// 1e-15 relative.
    #[test]
    fn quantile_matches_reference_values() {
        let cases = [
            (0.5, 0.0),
            (0.975, 1.959963984540054),
            (0.9, 1.2815515655446004),
            (0.95, 1.6448536269514727),
            (0.99, 2.326347874040841),
            (0.025, -1.959963984540054),
            (0.3, -0.5244005127080408),
            (1e-3, -3.0902323061678135),
            (1e-10, -6.361340902404056),
            (1e-100, -21.273453560965324),
            (1e-300, -37.0470962993612),
        ];
        for (p, want) in cases {
            let got = quantile(p);
            assert!(
                (got - want).abs() <= 1e-15 * want.abs().max(1.0),
                "quantile({p}) = {got}, want {want}"
            );
        }
        assert_eq!(quantile(0.0), f64::NEG_INFINITY);
        assert_eq!(quantile(1.0), f64::INFINITY);
        assert!(quantile(-0.1).is_nan() && quantile(1.5).is_nan() && quantile(f64::NAN).is_nan());
    }

    /// Φ(Φ⁻¹(p)) = p over a grid spanning all three of AS 241's regions and
    /// both tails, to 1e-15 relative (times the tail's condition number
    /// 1 + x², which turns the quantile's own rounding into the CDF's).
    #[test]
    fn cdf_inverts_quantile() {
        let mut ps: Vec<f64> = (1..1000).map(|i| i as f64 / 1000.0).collect();
        ps.extend((1..=300).map(|k| 10f64.powi(-k)));
        ps.extend((1..=15).map(|k| 1.0 - 10f64.powi(-k)));
        for p in ps {
            let x = quantile(p);
            let back = if p > 0.5 { 1.0 - cdf(-x) } else { cdf(x) };
            let tol = 2e-15 * (1.0 + x * x);
            assert!((back / p - 1.0).abs() <= tol, "p {p}: Φ(Φ⁻¹(p)) = {back}");
        }
        // Symmetry where 1 − p is exact.
        for p in [0.5, 0.25, 0.125, 0.0625, 1.0 / 1024.0] {
            assert_eq!(quantile(1.0 - p), -quantile(p));
        }
    }

    /// Φ and φ against reference values, φ as Φ's derivative, and χ²₁'s
    /// quantiles (2.7055 is the one-sided 95 % likelihood-ratio cut).
    #[test]
    fn cdf_pdf_and_chi2() {
        assert_eq!(cdf(0.0), 0.5);
        assert!((cdf(1.0) - 0.8413447460685429).abs() < 1e-16);
        assert!((cdf(-5.0) / 2.866515718791939e-7 - 1.0).abs() < 1e-14);
        assert!((pdf(1.0) - 0.24197072451914337).abs() < 1e-16);
        for x in [-3.0, -0.7, 0.0, 0.4, 2.5] {
            let h = 1e-5;
            let d = (cdf(x + h) - cdf(x - h)) / (2.0 * h);
            assert!((d - pdf(x)).abs() < 1e-10, "x {x}");
        }
        assert!((chi2_1_quantile(0.9) - 2.705543454095404).abs() < 1e-13);
        assert!((chi2_1_quantile(0.95) - 3.841458820694124).abs() < 1e-13);
    }

    /// ln Φ and φ/Φ against 40-digit references on both sides of the switch
    /// to the continued fraction (1e-15), continuous across it, and the
    /// inverse Mills ratio is ln Φ's derivative.
    #[test]
    fn ln_cdf_and_inverse_mills_across_the_tail() {
        let refs = [
            (2.0, 0.05524786267898996, -0.023012909328963488),
            (-1.0, 1.525135276160981, -1.8410216450092636),
            (-3.0, 3.2830986549304365, -6.60772622151035),
            (-3.5, 3.7513912648576997, -8.366065308344093),
            (-10.0, 10.098093233962512, -53.23128515051247),
            (-30.0, 30.033259667433677, -454.3212439563432),
        ];
        for (x, mills, ln) in refs {
            assert!(
                (inv_mills(x) / mills - 1.0).abs() < 1e-15,
                "inv_mills({x}) = {}",
                inv_mills(x)
            );
            assert!(
                (ln_cdf(x) / ln - 1.0).abs() < 1e-15,
                "ln_cdf({x}) = {}",
                ln_cdf(x)
            );
        }
        let (below, above) = (TAIL - 1e-12, TAIL);
        assert!((ln_cdf(below) / ln_cdf(above) - 1.0).abs() < 1e-12);
        assert!((inv_mills(below) / inv_mills(above) - 1.0).abs() < 1e-12);
        // ln Φ(−40) and ln Φ(−1e6) (where Φ underflows), 40-digit mpmath.
        assert!((ln_cdf(-40.0) / -804.6084420137538 - 1.0).abs() < 1e-15);
        assert!((ln_cdf(-1e6) / -500000000014.73445 - 1.0).abs() < 1e-15);
        assert!((inv_mills(-1e6) / 1000000.000001 - 1.0).abs() < 1e-15);
        assert!(ln_cdf(40.0) == 0.0 && inv_mills(40.0) == 0.0);
        for x in [-12.0, -4.0, -1.0, 0.0, 2.0] {
            let h = 1e-5;
            let d = (ln_cdf(x + h) - ln_cdf(x - h)) / (2.0 * h);
            assert!((d / inv_mills(x) - 1.0).abs() < 1e-8, "x {x}");
        }
    }
}
