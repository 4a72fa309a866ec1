//! Damage maps on the CPU: the difference of Morlet CWT coefficients between
//! a reference (healthy) transform and other (damaged, or differently damped)
//! transforms, and the reductions a study keeps from each map (paper
//! section 2.3 / MODEL.md §8: the figures show ΔW by time and frequency).
//!
//! A *map* is one transform of one signal, laid out row-major as
//! `[scale][sample]`: `n_scales` rows of `n` samples, `n_scales · n` values.
//! A batch of maps is `[map][scale][sample]`. Coefficients are the
//! dimensionless CWT values (signals are normalised by their standard
//! deviation first), so ΔW is dimensionless too.
//!
//! This module is the reference for the GPU maps (`shaders/maps.wgsl`);
//! both follow the same rules, so that on identical input they agree
//! exactly:
//!
//! * ΔW = W_other − W_reference, in f32, element by element.
//! * A peak is the largest |ΔW|; ties go to the smallest flat index
//!   `scale_index · n + sample` (the first in row-major order).
//! * A band is a half-open range of *scale indices* (rows), not of scale
//!   values; [`scale_band`] turns a frequency band (Hz) into one.
//! * Reference pairing: with one reference map, every other map is compared
//!   with it; with as many references as others, map `m` is compared with
//!   reference `m` (pairwise). See [`reference_index`].

use std::ops::Range;

use crate::cwt::KernelSpec;
use crate::error::{Error, Result};

/// The largest |ΔW| of one map (or of one band of it) and where it lies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapPeak {
    /// max |ΔW| (dimensionless, ≥ 0).
    pub value: f32,
    /// Row of the peak: index into the plan's scales.
    pub scale_index: usize,
    /// Column of the peak: sample index (time = sample / fs).
    pub sample: usize,
}

impl MapPeak {
    /// The peak of an empty search: value 0 at (0, 0). Any element of a map
    /// beats it only if |ΔW| > 0, and index (0, 0) is the tie-break winner,
    /// so folding elements into it gives the documented rule.
    pub const ZERO: MapPeak = MapPeak {
        value: 0.0,
        scale_index: 0,
        sample: 0,
    };
}

/// What a study keeps from one difference map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapReductions {
    /// Peak over the whole map.
    pub peak: MapPeak,
    /// Peak within the band of scale indices asked for.
    pub band_peak: MapPeak,
}

/// Shape of a batch of maps: `n_scales` rows of `n` samples each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapShape {
    /// Number of scales (rows).
    pub n_scales: usize,
    /// Samples per row (signal length).
    pub n: usize,
}

impl MapShape {
    /// Values in one map: `n_scales · n`.
    pub fn len(&self) -> usize {
        self.n_scales * self.n
    }

    /// True when a map holds no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Checks that `band` is a non-empty range of rows of this shape.
    pub fn check_band(&self, band: &Range<usize>) -> Result<()> {
        if band.start >= band.end || band.end > self.n_scales {
            return Err(Error::invalid(
                "band",
                format!("{}..{}", band.start, band.end),
                format!(
                    "must be a non-empty range of scale indices within 0..{}",
                    self.n_scales
                ),
            ));
        }
        Ok(())
    }
}

/// Which reference map the other map `m` is compared with, given
/// `n_references` reference maps and `n_others` other maps: one reference
/// serves all; as many references as others pair up index by index. Any
/// other count is an error.
pub fn reference_index(m: usize, n_references: usize, n_others: usize) -> Result<usize> {
    check_pairing(n_references, n_others)?;
    Ok(if n_references == 1 { 0 } else { m })
}

/// Checks the reference-pairing rule of [`reference_index`].
pub fn check_pairing(n_references: usize, n_others: usize) -> Result<()> {
    if n_references == 1 || n_references == n_others {
        Ok(())
    } else {
        Err(Error::invalid(
            "reference count",
            n_references,
            format!("must be 1 or equal to the number of other signals ({n_others})"),
        ))
    }
}

/// ΔW = `other − reference`, element by element, into `out`. All three
/// slices must have the same length (one map, or batches of the same shape).
pub fn diff_map(reference: &[f32], other: &[f32], out: &mut [f32]) -> Result<()> {
    if reference.len() != other.len() || out.len() != other.len() {
        return Err(Error::invalid(
            "map length",
            format!("{} / {} / {}", reference.len(), other.len(), out.len()),
            "reference, other and output must have the same length",
        ));
    }
    for ((o, &r), &w) in out.iter_mut().zip(reference).zip(other) {
        *o = w - r;
    }
    Ok(())
}

/// The largest |value| of a map (typically a ΔW map) within rows `band`,
/// with its position; ties go to the first in row-major order.
/// `map.len()` must be `n_scales · n`.
pub fn peak_abs(map: &[f32], n_scales: usize, n: usize, band: Range<usize>) -> Result<MapPeak> {
    let shape = MapShape { n_scales, n };
    check_map_len(map.len(), shape)?;
    shape.check_band(&band)?;
    let mut best = MapPeak {
        value: 0.0,
        scale_index: band.start,
        sample: 0,
    };
    for s in band {
        let row = &map[s * n..(s + 1) * n];
        for (t, &v) in row.iter().enumerate() {
            let a = v.abs();
            if a > best.value {
                best = MapPeak {
                    value: a,
                    scale_index: s,
                    sample: t,
                };
            }
        }
    }
    Ok(best)
}

/// Difference maps and their reductions for a batch, in one pass over the
/// data: for every other map `m`, ΔW = `others[m] − references[reference_index(m)]`,
/// its peak over all rows and its peak within `band`. The maps themselves are
/// written to `maps_out` (same length as `others`) when given.
///
/// `references` holds 1 or `others.len() / shape.len()` maps.
pub fn diff_reduce(
    references: &[f32],
    others: &[f32],
    shape: MapShape,
    band: Range<usize>,
    mut maps_out: Option<&mut [f32]>,
) -> Result<Vec<MapReductions>> {
    let len = shape.len();
    if len == 0 {
        return Err(Error::invalid(
            "map shape",
            format!("{} x {}", shape.n_scales, shape.n),
            "needs at least one scale and one sample",
        ));
    }
    shape.check_band(&band)?;
    if !references.len().is_multiple_of(len) || !others.len().is_multiple_of(len) {
        return Err(Error::invalid(
            "batch length",
            format!("{} / {}", references.len(), others.len()),
            format!("must be whole maps of {len} values"),
        ));
    }
    let n_refs = references.len() / len;
    let n_others = others.len() / len;
    check_pairing(n_refs, n_others)?;
    if let Some(out) = maps_out.as_deref() {
        if out.len() != others.len() {
            return Err(Error::invalid(
                "maps output length",
                out.len(),
                format!("must equal the others' length {}", others.len()),
            ));
        }
    }
    let mut result = Vec::with_capacity(n_others);
    for m in 0..n_others {
        let r = if n_refs == 1 { 0 } else { m };
        let reference = &references[r * len..(r + 1) * len];
        let other = &others[m * len..(m + 1) * len];
        let mut peak = MapPeak::ZERO;
        let mut band_peak = MapPeak {
            scale_index: band.start,
            ..MapPeak::ZERO
        };
        let mut out_row = maps_out
            .as_deref_mut()
            .map(|o| &mut o[m * len..(m + 1) * len]);
        for s in 0..shape.n_scales {
            let in_band = band.contains(&s);
            for t in 0..shape.n {
                let i = s * shape.n + t;
                let d = other[i] - reference[i];
                if let Some(o) = out_row.as_deref_mut() {
                    o[i] = d;
                }
                let a = d.abs();
                if a > peak.value {
                    peak = MapPeak {
                        value: a,
                        scale_index: s,
                        sample: t,
                    };
                }
                if in_band && a > band_peak.value {
                    band_peak = MapPeak {
                        value: a,
                        scale_index: s,
                        sample: t,
                    };
                }
            }
        }
        result.push(MapReductions { peak, band_peak });
    }
    Ok(result)
}

/// The half-open range of scale indices whose pseudo-frequency
/// `0.8125·fs/a` (Hz) lies in `[f_lo, f_hi]` (Hz), the ends widened by 1e-12
/// relative so that a band given by the grid's own end frequencies keeps
/// them. The rows inside must be one contiguous block (sorted scales give
/// that). `key` names the band in errors, which say what the transform's
/// frequencies span when the band holds none of them. The one band rule of
/// the crate: maps, studies and benches use it.
pub fn scale_band(
    kernel: &KernelSpec,
    scales: &[f64],
    fs: f64,
    f_lo: f64,
    f_hi: f64,
    key: &str,
) -> Result<Range<usize>> {
    // The high end may be +∞ (a moving force's band: the whole map).
    if !(f_lo.is_finite() && !f_hi.is_nan() && f_lo >= 0.0 && f_lo <= f_hi) {
        return Err(Error::invalid(
            key,
            format!("[{f_lo}, {f_hi}] Hz"),
            "must be 0 <= low <= high (Hz), low finite",
        ));
    }
    let inside: Vec<usize> = scales
        .iter()
        .enumerate()
        .filter(|(_, &a)| {
            let f = kernel.scale_to_frequency(a, fs);
            f >= f_lo * (1.0 - 1e-12) && f <= f_hi * (1.0 + 1e-12)
        })
        .map(|(i, _)| i)
        .collect();
    match (inside.first(), inside.last()) {
        (Some(&a), Some(&b)) if b - a + 1 == inside.len() => Ok(a..b + 1),
        (Some(_), Some(_)) => Err(Error::invalid(
            key,
            format!("[{f_lo}, {f_hi}] Hz"),
            "the transform's frequencies must be sorted so that the band is contiguous",
        )),
        _ => {
            let freqs = scales.iter().map(|&a| kernel.scale_to_frequency(a, fs));
            let fmin = freqs.clone().fold(f64::INFINITY, f64::min);
            let fmax = freqs.fold(0.0, f64::max);
            Err(Error::invalid(
                key,
                format!("[{f_lo:.3}, {f_hi:.3}] Hz"),
                format!("contains none of the transform's frequencies ({fmin:.3}..{fmax:.3} Hz): widen transform.frequencies or set transform.band-hz"),
            ))
        }
    }
}

/// What to keep of one difference map besides its reductions.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Keep {
    /// The whole ΔW map.
    pub diff: bool,
    /// Both coefficient maps (reference and other).
    pub coefficients: bool,
}

/// A batch of difference maps to form from signals, for
/// [`crate::cwt::CwtBackend::diff_maps_f32`]: `references` and `others` are
/// `[signal × n]`; other `m` is compared with reference `reference_of[m]`.
#[derive(Debug, Clone)]
pub struct DiffRequest<'a> {
    /// Reference signals (`[R × n]`).
    pub references: &'a [f32],
    /// Other signals (`[M × n]`).
    pub others: &'a [f32],
    /// Per other signal: the index of its reference.
    pub reference_of: &'a [usize],
    /// Divide each signal by its standard deviation first.
    pub normalize: bool,
    /// Rows of the band (scale indices).
    pub band: Range<usize>,
    /// Per other signal: what to keep.
    pub keep: &'a [Keep],
}

impl DiffRequest<'_> {
    /// Checks the shapes against signal length `n`; returns (R, M).
    pub fn check(&self, n: usize, n_scales: usize) -> Result<(usize, usize)> {
        let bad = |what: &str, v: usize| {
            Error::invalid(what, v, format!("must be whole signals of {n} samples"))
        };
        if n == 0 || !self.references.len().is_multiple_of(n) {
            return Err(bad("references length", self.references.len()));
        }
        if !self.others.len().is_multiple_of(n) {
            return Err(bad("others length", self.others.len()));
        }
        let (r, m) = (self.references.len() / n, self.others.len() / n);
        if self.reference_of.len() != m || self.keep.len() != m {
            return Err(Error::invalid(
                "reference_of / keep length",
                format!("{} / {}", self.reference_of.len(), self.keep.len()),
                format!("must be one per other signal ({m})"),
            ));
        }
        if let Some(&bad) = self.reference_of.iter().find(|&&i| i >= r) {
            return Err(Error::invalid(
                "reference index",
                bad,
                format!("must be < {r} references"),
            ));
        }
        MapShape { n_scales, n }.check_band(&self.band)?;
        Ok((r, m))
    }
}

/// One difference map of a [`DiffRequest`]: its reductions, the ΔW row of
/// its band peak (what the location estimate reads), and what was kept.
#[derive(Debug, Clone, PartialEq)]
pub struct DiffMap {
    /// Peaks over the map and within the band.
    pub reductions: MapReductions,
    /// ΔW along the band peak's row (`n` values).
    pub band_row: Vec<f32>,
    /// The whole ΔW map, when kept.
    pub diff: Option<Vec<f32>>,
    /// The reference's and the other's coefficient maps, when kept.
    pub coefficients: Option<(Vec<f32>, Vec<f32>)>,
}

/// The CPU reduction of transforms already computed: `w_refs` (`[R][scale][n]`)
/// and `w_others` (`[M][scale][n]`) of `shape`, paired by `req.reference_of`.
pub fn reduce_transforms(
    w_refs: &[f32],
    w_others: &[f32],
    shape: MapShape,
    req: &DiffRequest,
) -> Result<Vec<DiffMap>> {
    let len = shape.len();
    let n = shape.n;
    let mut out = Vec::with_capacity(req.reference_of.len());
    for (m, (&r, keep)) in req.reference_of.iter().zip(req.keep).enumerate() {
        let wr = &w_refs[r * len..(r + 1) * len];
        let wo = &w_others[m * len..(m + 1) * len];
        let mut diff = keep.diff.then(|| vec![0.0f32; len]);
        let reductions = diff_reduce(wr, wo, shape, req.band.clone(), diff.as_deref_mut())?[0];
        let row = reductions.band_peak.scale_index;
        let band_row = wo[row * n..(row + 1) * n]
            .iter()
            .zip(&wr[row * n..(row + 1) * n])
            .map(|(&a, &b)| a - b)
            .collect();
        out.push(DiffMap {
            reductions,
            band_row,
            diff,
            coefficients: keep.coefficients.then(|| (wr.to_vec(), wo.to_vec())),
        });
    }
    Ok(out)
}

/// The difference signals of a request, `[M × n]`: `d_m = x_m/σ_m − x_r/σ_r`
/// with r = `reference_of[m]` (σ the population standard deviation, or 1
/// without normalisation), formed in f64 and stored as f32. The transform is
/// linear, so `W(d_m)` is the map ΔW_m: one transform per pair instead of
/// two, and no cancellation between two large f32 maps when ΔW is small.
pub fn difference_signals(req: &DiffRequest, n: usize) -> Result<Vec<f32>> {
    let prep =
        |x: &[f32], k: usize| crate::cwt::prepare_signal(k, &x[k * n..(k + 1) * n], req.normalize);
    let refs: Vec<Vec<f64>> = (0..req.references.len() / n)
        .map(|k| prep(req.references, k))
        .collect::<Result<_>>()?;
    let mut out = Vec::with_capacity(req.others.len());
    for (m, &r) in req.reference_of.iter().enumerate() {
        let o = prep(req.others, m)?;
        out.extend(o.iter().zip(&refs[r]).map(|(a, b)| (a - b) as f32));
    }
    Ok(out)
}

/// The reductions of ΔW maps already formed (`[M][scale][n]`, e.g. the
/// transforms of [`difference_signals`]): peaks by the rules above, the band
/// peak's row, and the map itself where kept.
pub fn reduce_differences(w: &[f32], shape: MapShape, req: &DiffRequest) -> Result<Vec<DiffMap>> {
    let (len, n) = (shape.len(), shape.n);
    let mut out = Vec::with_capacity(req.keep.len());
    for (m, keep) in req.keep.iter().enumerate() {
        let map = &w[m * len..(m + 1) * len];
        let peak = peak_abs(map, shape.n_scales, n, 0..shape.n_scales)?;
        let band_peak = peak_abs(map, shape.n_scales, n, req.band.clone())?;
        let row = band_peak.scale_index;
        out.push(DiffMap {
            reductions: MapReductions { peak, band_peak },
            band_row: map[row * n..(row + 1) * n].to_vec(),
            diff: keep.diff.then(|| map.to_vec()),
            coefficients: None,
        });
    }
    Ok(out)
}

fn check_map_len(len: usize, shape: MapShape) -> Result<()> {
    if len != shape.len() || len == 0 {
        return Err(Error::invalid(
            "map length",
            len,
            format!(
                "must be n_scales x n = {} x {} = {} (and > 0)",
                shape.n_scales,
                shape.n,
                shape.len()
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diff_and_peak_find_the_largest_change() {
        let reference = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let other = [0.0, 1.5, 2.0, -1.0, 4.0, 5.25];
        let mut d = [0.0; 6];
        diff_map(&reference, &other, &mut d).unwrap();
        assert_eq!(d, [0.0, 0.5, 0.0, -4.0, 0.0, 0.25]);
        // 2 scales x 3 samples: the peak |−4| is at row 1, sample 0.
        let p = peak_abs(&d, 2, 3, 0..2).unwrap();
        assert_eq!(
            p,
            MapPeak {
                value: 4.0,
                scale_index: 1,
                sample: 0
            }
        );
        let p0 = peak_abs(&d, 2, 3, 0..1).unwrap();
        assert_eq!((p0.value, p0.scale_index, p0.sample), (0.5, 0, 1));
    }

    #[test]
    fn ties_go_to_the_first_in_row_major_order() {
        let d = [0.0, -2.0, 2.0, 2.0];
        let p = peak_abs(&d, 2, 2, 0..2).unwrap();
        assert_eq!((p.scale_index, p.sample), (0, 1));
        let zero = peak_abs(&[0.0; 4], 2, 2, 1..2).unwrap();
        assert_eq!((zero.value, zero.scale_index, zero.sample), (0.0, 1, 0));
    }

    #[test]
    fn diff_reduce_matches_diff_then_peak() {
        let shape = MapShape { n_scales: 3, n: 4 };
        let refs: Vec<f32> = (0..12).map(|i| (i as f32 * 0.7).sin()).collect();
        let others: Vec<f32> = (0..36).map(|i| (i as f32 * 1.3).cos()).collect();
        let mut maps = vec![0.0; 36];
        let red = diff_reduce(&refs, &others, shape, 1..3, Some(&mut maps)).unwrap();
        assert_eq!(red.len(), 3);
        for m in 0..3 {
            let mut d = vec![0.0; 12];
            diff_map(&refs, &others[m * 12..(m + 1) * 12], &mut d).unwrap();
            assert_eq!(&maps[m * 12..(m + 1) * 12], &d[..]);
            assert_eq!(red[m].peak, peak_abs(&d, 3, 4, 0..3).unwrap());
            assert_eq!(red[m].band_peak, peak_abs(&d, 3, 4, 1..3).unwrap());
        }
        // Pairwise references.
        let refs3: Vec<f32> = others.iter().map(|v| v * 0.5).collect();
        let red3 = diff_reduce(&refs3, &others, shape, 0..1, None).unwrap();
        assert_eq!(red3.len(), 3);
        assert!(diff_reduce(&refs3[..24], &others, shape, 0..1, None).is_err());
    }

    #[test]
    fn bad_bands_and_lengths_are_rejected() {
        let d = [0.0; 6];
        assert!(peak_abs(&d, 2, 3, 0..3).is_err());
        assert!(peak_abs(&d, 2, 3, 1..1).is_err());
        assert!(peak_abs(&d, 3, 3, 0..1).is_err());
        assert!(diff_map(&d, &d[..5], &mut [0.0; 6]).is_err());
    }

    #[test]
    fn frequency_band_selects_contiguous_rows() {
        // fs = 100 Hz: scale a has pseudo-frequency 81.25 / a Hz.
        let scales = [4.0625, 8.125, 16.25, 32.5, 81.25];
        // 20, 10, 5, 2.5, 1 Hz.
        assert_eq!(
            scale_band(&KernelSpec::default(), &scales, 100.0, 2.0, 10.0, "b").unwrap(),
            1..4
        );
        assert_eq!(
            scale_band(&KernelSpec::default(), &scales, 100.0, 0.5, 1.5, "b").unwrap(),
            4..5
        );
        assert!(scale_band(&KernelSpec::default(), &scales, 100.0, 30.0, 40.0, "b").is_err());
        // 81.25, 27.1 and 40.6 Hz: [35, 90] holds rows 0 and 2, not 1.
        let e = scale_band(
            &KernelSpec::default(),
            &[1.0, 3.0, 2.0],
            100.0,
            35.0,
            90.0,
            "b",
        )
        .unwrap_err();
        assert!(e.to_string().contains("contiguous"), "{e}");
    }
}
