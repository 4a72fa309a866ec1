//! The per-mode passes of [`super::ModalSolver`]'s step, the only loops
//! whose length grows with the bridge (every mode, every step), kept apart
//! from the solver's bookkeeping so that each can be read, and tested,
//! next to its SIMD form.
//!
//! Every kernel comes in a scalar form (`scalar`), an AVX2+FMA twin
//! (`avx2`) and an AVX-512 twin (`avx512`) that perform the same IEEE
//! operations in the same order, fused multiply-adds included
//! (`f64::mul_add` in the scalar form), so all give bit-identical results
//! (tested below on inputs of several lengths). The twins are `unsafe fn`s
//! compiled for their features alone; the `<SIMD>` dispatchers here pick
//! one and are called with `SIMD = AVX2` or `AVX512` only from the
//! solver's build of its step for those features, entered after they were
//! detected at run time ([`detect`]). Mode vectors are padded to a multiple
//! of four (`scalar::LANES`) with zeros, so no kernel has a remainder loop.

use super::Coefs;

pub(super) use scalar::{RhsPass, UpdatePass};

mod scalar;

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;

/// Which build of the kernels a step runs (a const parameter of the step and
/// of the dispatchers below): the scalar forms, AVX2+FMA, or AVX-512F.
pub(crate) type Simd = u8;
/// The scalar forms (any CPU).
pub(crate) const SCALAR: Simd = 0;
/// AVX2 + FMA, four modes per instruction.
pub(crate) const AVX2: Simd = 1;
/// AVX-512F (with AVX2 + FMA), eight modes per instruction where elementwise.
pub(crate) const AVX512: Simd = 2;

/// The widest build this CPU runs, detected at run time.
pub(crate) fn detect() -> Simd {
    #[cfg(target_arch = "x86_64")]
    {
        let avx2 = std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
        if avx2 && std::is_x86_feature_detected!("avx512f") {
            return AVX512;
        }
        if avx2 {
            return AVX2;
        }
    }
    SCALAR
}

/// Modal shape u = Σ_m n_m Φ_m of an axle into `out` (`np` long), from
/// the shape-function values `n` and the element's four Φ rows `rows`
/// (`4·np`, row after row), by the kernel of build `SIMD`.
#[inline(always)]
pub(super) fn shape<const SIMD: Simd>(n: [f64; 4], rows: &[f64], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `SIMD` is [`AVX512`] or [`AVX2`] only in the solver's step
        // of that build, entered after its features were detected at run time.
        if SIMD == AVX512 {
            unsafe { avx512::shape(n, rows, out) };
            return;
        }
        if SIMD == AVX2 {
            unsafe { avx2::shape_avx(n, rows, out) };
            return;
        }
    }
    scalar::shape_scalar(n, rows, out)
}

/// Modal shapes at two positions in the same element (the same four Φ
/// rows, read once for both) into `o0` and `o1`, by the kernel of build `SIMD`.
#[inline(always)]
pub(super) fn shape_pair<const SIMD: Simd>(
    n0: [f64; 4],
    n1: [f64; 4],
    rows: &[f64],
    o0: &mut [f64],
    o1: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: as in `shape`.
        if SIMD == AVX512 {
            unsafe { avx512::shape_pair(n0, n1, rows, o0, o1) };
            return;
        }
        if SIMD == AVX2 {
            unsafe { avx2::shape_pair_avx(n0, n1, rows, o0, o1) };
            return;
        }
    }
    scalar::shape_pair_scalar(n0, n1, rows, o0, o1)
}

/// The first fused pass of a step, by the kernel of build `SIMD`: see [`rhs_pass`].
#[inline(always)]
pub(super) fn rhs<const SIMD: Simd>(co: &Coefs, r: &RhsPass, base: &mut [f64]) -> [f64; 7] {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: as in `shape`.
        if SIMD == AVX512 {
            return unsafe { avx512::rhs_pass(co, r, base) };
        }
        if SIMD == AVX2 {
            return unsafe { avx2::rhs_pass_avx(co, r, base) };
        }
    }
    scalar::rhs_pass(co, r, base)
}

/// The update pass of a step, by the kernel of build `SIMD`: see [`update_pass`].
#[inline(always)]
pub(super) fn update<const SIMD: Simd>(
    co: &Coefs,
    u: &UpdatePass,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) -> [f64; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: as in `shape`.
        if SIMD == AVX512 {
            return unsafe { avx512::update_pass(co, u, q, qd, qdd) };
        }
        if SIMD == AVX2 {
            return unsafe { avx2::update_pass_avx(co, u, q, qd, qdd) };
        }
    }
    scalar::update_pass(co, u, q, qd, qdd)
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    //! Each AVX2 kernel against its scalar twin, bit for bit, on mode counts
    //! from one SIMD chunk to a fine beam's, with step constants of the
    //! solver's own range.

    use super::scalar::*;
    use super::*;

    /// Mode counts (padded) tried: one chunk, the 30-element beam's 60, 1000 modes.
    const LENGTHS: [usize; 4] = [4, 8, 60, 1000];

    fn avx2() -> bool {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }

    /// Deterministic values in (−1, 1) scaled over several decades, so that
    /// the fused and unfused roundings of each operation differ somewhere.
    fn values(n: usize, seed: u64) -> Vec<f64> {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..n)
            .map(|i| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let u = (x >> 11) as f64 / (1u64 << 53) as f64;
                (2.0 * u - 1.0) * 10f64.powi((i % 7) as i32 - 3)
            })
            .collect()
    }

    /// Whether the AVX-512 twins can run here; says so loudly where not.
    fn avx512() -> bool {
        let ok = detect() == AVX512;
        if !ok {
            eprintln!("no AVX-512F (+AVX2, FMA) on this CPU: the AVX-512 twins are not compared");
        }
        ok
    }

    /// The right-hand side pass's inputs from 11 vectors, with loads of the
    /// solver's range (θ = 1.421, axle loads of 30–50 kN).
    fn rhs_inputs(v: &[Vec<f64>]) -> RhsPass<'_> {
        RhsPass {
            q: &v[0],
            qd: &v[1],
            qdd: &v[2],
            cq: &v[3],
            dinv: &v[4],
            uc: [&v[5], &v[6]],
            un: [&v[7], &v[8]],
            ut: [&v[9], &v[10]],
            fc: [-0.421 * 5e4, 0.421 * 3e4],
            fnx: [-1.421 * 5e4, -1.421 * 3e4],
        }
    }

    /// The update pass's inputs from the first 6 of `v`.
    fn update_inputs(v: &[Vec<f64>]) -> UpdatePass<'_> {
        UpdatePass {
            ut: [&v[0], &v[1]],
            un: [&v[2], &v[3]],
            base: &v[4],
            dinv: &v[5],
            coef: [2.5e3, -1.5e3],
        }
    }

    fn bits(a: &[f64]) -> Vec<u64> {
        a.iter().map(|v| v.to_bits()).collect()
    }

    #[test]
    fn shape_kernels_match_their_scalar_twins() {
        if !avx2() {
            eprintln!("no AVX2+FMA on this CPU: nothing to compare");
            return;
        }
        for np in LENGTHS {
            let rows = values(4 * np, np as u64);
            let (n0, n1) = ([0.3, -0.7, 1.1, 0.05], [-0.2, 0.9, 0.4, -1.3]);
            let (mut s, mut v) = (vec![0.0; np], vec![0.0; np]);
            shape_scalar(n0, &rows, &mut s);
            // SAFETY: AVX2 and FMA detected above.
            unsafe { avx2::shape_avx(n0, &rows, &mut v) };
            assert_eq!(bits(&s), bits(&v), "shape, {np} modes");
            let (mut s1, mut v1) = (vec![0.0; np], vec![0.0; np]);
            shape_pair_scalar(n0, n1, &rows, &mut s, &mut s1);
            // SAFETY: AVX2 and FMA detected above.
            unsafe { avx2::shape_pair_avx(n0, n1, &rows, &mut v, &mut v1) };
            assert_eq!(bits(&s), bits(&v), "shape pair (first), {np} modes");
            assert_eq!(bits(&s1), bits(&v1), "shape pair (second), {np} modes");
        }
    }

    #[test]
    fn rhs_pass_matches_its_scalar_twin() {
        if !avx2() {
            eprintln!("no AVX2+FMA on this CPU: nothing to compare");
            return;
        }
        let co = Coefs::new(1e-3);
        for np in LENGTHS {
            let v: Vec<Vec<f64>> = (0..11).map(|k| values(np, 100 + k)).collect();
            let r = rhs_inputs(&v);
            let (mut bs, mut bv) = (vec![0.0; np], vec![0.0; np]);
            let s = rhs_pass(&co, &r, &mut bs);
            // SAFETY: AVX2 and FMA detected above.
            let a = unsafe { avx2::rhs_pass_avx(&co, &r, &mut bv) };
            assert_eq!(bits(&bs), bits(&bv), "base, {np} modes");
            assert_eq!(bits(&s), bits(&a), "sums, {np} modes");
        }
    }

    #[test]
    fn update_pass_matches_its_scalar_twin() {
        if !avx2() {
            eprintln!("no AVX2+FMA on this CPU: nothing to compare");
            return;
        }
        let co = Coefs::new(1e-3);
        for np in LENGTHS {
            let v: Vec<Vec<f64>> = (0..9).map(|k| values(np, 200 + k)).collect();
            let u = update_inputs(&v);
            let (mut qs, mut qds, mut qdds) = (v[6].clone(), v[7].clone(), v[8].clone());
            let (mut qv, mut qdv, mut qddv) = (v[6].clone(), v[7].clone(), v[8].clone());
            let s = update_pass(&co, &u, &mut qs, &mut qds, &mut qdds);
            // SAFETY: AVX2 and FMA detected above.
            let a = unsafe { avx2::update_pass_avx(&co, &u, &mut qv, &mut qdv, &mut qddv) };
            assert_eq!(bits(&qs), bits(&qv), "q, {np} modes");
            assert_eq!(bits(&qds), bits(&qdv), "q̇, {np} modes");
            assert_eq!(bits(&qdds), bits(&qddv), "q̈, {np} modes");
            assert_eq!(bits(&s), bits(&a), "sums, {np} modes");
        }
    }

    /// The AVX-512 twins against the scalar forms, bit for bit: mode counts
    /// that are a multiple of 8 (1000), 4 mod 8 (4, 60: the four-wide tail)
    /// and one wide block (8).
    #[test]
    fn avx512_kernels_match_their_scalar_twins() {
        if !avx512() {
            return;
        }
        let co = Coefs::new(1e-3);
        for np in LENGTHS {
            let rows = values(4 * np, np as u64);
            let (n0, n1) = ([0.3, -0.7, 1.1, 0.05], [-0.2, 0.9, 0.4, -1.3]);
            let (mut s, mut v) = (vec![0.0; np], vec![0.0; np]);
            shape_scalar(n0, &rows, &mut s);
            // SAFETY: AVX-512F, AVX2 and FMA detected above.
            unsafe { avx512::shape(n0, &rows, &mut v) };
            assert_eq!(bits(&s), bits(&v), "shape, {np} modes");
            let (mut s1, mut v1) = (vec![0.0; np], vec![0.0; np]);
            shape_pair_scalar(n0, n1, &rows, &mut s, &mut s1);
            // SAFETY: as above.
            unsafe { avx512::shape_pair(n0, n1, &rows, &mut v, &mut v1) };
            assert_eq!(bits(&s), bits(&v), "shape pair (first), {np} modes");
            assert_eq!(bits(&s1), bits(&v1), "shape pair (second), {np} modes");

            let v: Vec<Vec<f64>> = (0..11).map(|k| values(np, 300 + k)).collect();
            let r = rhs_inputs(&v);
            let (mut bs, mut bv) = (vec![0.0; np], vec![0.0; np]);
            let s = rhs_pass(&co, &r, &mut bs);
            // SAFETY: as above.
            let a = unsafe { avx512::rhs_pass(&co, &r, &mut bv) };
            assert_eq!(bits(&bs), bits(&bv), "base, {np} modes");
            assert_eq!(bits(&s), bits(&a), "rhs sums, {np} modes");

            let u = update_inputs(&v);
            let (mut qs, mut qds, mut qdds) = (v[6].clone(), v[7].clone(), v[8].clone());
            let (mut qv, mut qdv, mut qddv) = (v[6].clone(), v[7].clone(), v[8].clone());
            let s = update_pass(&co, &u, &mut qs, &mut qds, &mut qdds);
            // SAFETY: as above.
            let a = unsafe { avx512::update_pass(&co, &u, &mut qv, &mut qdv, &mut qddv) };
            assert_eq!(bits(&qs), bits(&qv), "q, {np} modes");
            assert_eq!(bits(&qds), bits(&qdv), "q̇, {np} modes");
            assert_eq!(bits(&qdds), bits(&qddv), "q̈, {np} modes");
            assert_eq!(bits(&s), bits(&a), "update sums, {np} modes");
        }
    }
}
