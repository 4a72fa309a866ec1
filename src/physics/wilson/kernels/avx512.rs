//! AVX-512 twins of the per-mode passes in the parent module, eight modes
//! per instruction where the work is elementwise (the modal shapes, the
//! right-hand side `base`, the Wilson update of q, q̇, q̈), bit-identical to
//! the scalar forms and so to the AVX2 ones.
//!
//! The dot products are where a wider register would change the answer:
//! the scalar and AVX2 forms keep one partial sum per mode residue mod
//! [`LANES`] and add modes c, c + 4, c + 8, … into it in order. Here each
//! 8-mode block feeds its low half and then its high half into the same
//! four-wide accumulators (the AVX2 kernels' own block sums), which is that
//! order exactly. A mode count that is 4 mod 8 ends with the AVX2 kernel
//! over the last four modes. Only `x86_64`; entered from the solver's
//! AVX-512 build of its step after `avx512f`, AVX2 and FMA were detected at
//! run time.

use super::avx2::{
    rhs_avx_from, rhs_sums4, shape_avx_from, shape_pair_avx_from, sums_avx, update_avx_from,
    update_sums4,
};
use super::scalar::{RhsPass, UpdatePass, LANES};
use crate::physics::wilson::Coefs;
use std::arch::x86_64::*;

/// Modes per AVX-512 register (f64).
const WIDE: usize = 8;

/// The AVX-512 twin of the parent's `shape_scalar`.
///
/// # Safety
/// The CPU must support AVX-512F, AVX2 and FMA. (Lengths are checked:
/// `rows` must be `4·out.len()` long and `out.len()` a multiple of
/// [`LANES`], or it panics.)
#[target_feature(enable = "avx512f,avx2,fma")]
#[inline]
pub(super) unsafe fn shape(n: [f64; 4], rows: &[f64], out: &mut [f64]) {
    let np = out.len();
    assert!(rows.len() == 4 * np && np.is_multiple_of(LANES));
    let wide = np / WIDE * WIDE;
    // SAFETY: the features by the caller; every load and store stays within
    // `rows` (4·np) and `out` (np): wide blocks end at `wide` ≤ np, and the
    // AVX2 tail checks its own lengths.
    unsafe {
        let p = rows.as_ptr();
        let k = _mm512_set1_pd;
        let (n0, n1, n2, n3) = (k(n[0]), k(n[1]), k(n[2]), k(n[3]));
        for c in (0..wide).step_by(WIDE) {
            let mut v = _mm512_mul_pd(n0, _mm512_loadu_pd(p.add(c)));
            v = _mm512_fmadd_pd(n1, _mm512_loadu_pd(p.add(np + c)), v);
            v = _mm512_fmadd_pd(n2, _mm512_loadu_pd(p.add(2 * np + c)), v);
            v = _mm512_fmadd_pd(n3, _mm512_loadu_pd(p.add(3 * np + c)), v);
            _mm512_storeu_pd(out.as_mut_ptr().add(c), v);
        }
        shape_avx_from(n, rows, out, wide);
    }
}

/// The AVX-512 twin of the parent's `shape_pair_scalar`: two positions in
/// the same element, its four Φ rows read once for both.
///
/// # Safety
/// As [`shape`]; `o1` must be as long as `o0`.
#[target_feature(enable = "avx512f,avx2,fma")]
#[inline]
pub(super) unsafe fn shape_pair(
    n0: [f64; 4],
    n1: [f64; 4],
    rows: &[f64],
    o0: &mut [f64],
    o1: &mut [f64],
) {
    let np = o0.len();
    assert!(rows.len() == 4 * np && o1.len() == np && np.is_multiple_of(LANES));
    let wide = np / WIDE * WIDE;
    // SAFETY: as in `shape`.
    unsafe {
        let p = rows.as_ptr();
        let k = _mm512_set1_pd;
        let a = [k(n0[0]), k(n0[1]), k(n0[2]), k(n0[3])];
        let b = [k(n1[0]), k(n1[1]), k(n1[2]), k(n1[3])];
        for c in (0..wide).step_by(WIDE) {
            let r = [
                _mm512_loadu_pd(p.add(c)),
                _mm512_loadu_pd(p.add(np + c)),
                _mm512_loadu_pd(p.add(2 * np + c)),
                _mm512_loadu_pd(p.add(3 * np + c)),
            ];
            let mut va = _mm512_mul_pd(a[0], r[0]);
            let mut vb = _mm512_mul_pd(b[0], r[0]);
            for m in 1..4 {
                va = _mm512_fmadd_pd(a[m], r[m], va);
                vb = _mm512_fmadd_pd(b[m], r[m], vb);
            }
            _mm512_storeu_pd(o0.as_mut_ptr().add(c), va);
            _mm512_storeu_pd(o1.as_mut_ptr().add(c), vb);
        }
        shape_pair_avx_from(n0, n1, rows, o0, o1, wide);
    }
}

/// Low and high four-wide halves of an eight-wide register.
#[target_feature(enable = "avx512f,avx2,fma")]
#[inline]
fn halves(v: __m512d) -> [__m256d; 2] {
    [_mm512_castpd512_pd256(v), _mm512_extractf64x4_pd::<1>(v)]
}

/// The AVX-512 twin of the parent's `rhs_pass` (see there).
///
/// # Safety
/// The CPU must support AVX-512F, AVX2 and FMA. (Lengths are checked: every
/// slice `base.len()` long, a multiple of [`LANES`], or it panics.)
#[target_feature(enable = "avx512f,avx2,fma")]
#[inline]
pub(super) unsafe fn rhs_pass(co: &Coefs, r: &RhsPass, base: &mut [f64]) -> [f64; 7] {
    let np = base.len();
    assert!(
        [r.q, r.qd, r.qdd, r.cq, r.dinv, r.uc[0], r.uc[1], r.un[0], r.un[1], r.ut[0], r.ut[1]]
            .iter()
            .all(|s| s.len() == np)
    );
    assert!(np.is_multiple_of(LANES));
    let wide = np / WIDE * WIDE;
    // SAFETY: the features by the caller; loads and stores stay within the
    // np-long slices (wide blocks end at `wide` ≤ np; the AVX2 tail checks).
    unsafe {
        let mut acc = [_mm256_setzero_pd(); 7];
        let ld = |s: &[f64], c: usize| _mm512_loadu_pd(s.as_ptr().add(c));
        let ld4 = |s: &[f64], c: usize| _mm256_loadu_pd(s.as_ptr().add(c));
        let k = _mm512_set1_pd;
        let (a0, a1, a2, a3, two) = (k(co.a0), k(co.a1), k(co.a2), k(co.a3), k(2.0));
        let (fc0, fc1, fn0, fn1) = (k(r.fc[0]), k(r.fc[1]), k(r.fnx[0]), k(r.fnx[1]));
        let mul = |a, b| _mm512_mul_pd(a, b);
        let fma = |a, b, c| _mm512_fmadd_pd(a, b, c);
        for c in (0..wide).step_by(WIDE) {
            let (q, qd, qdd) = (ld(r.q, c), ld(r.qd, c), ld(r.qdd, c));
            let w = fma(a3, qdd, fma(two, qd, mul(a1, q)));
            let gq = fma(two, qdd, fma(a2, qd, mul(a0, q)));
            let mut b = fma(ld(r.cq, c), w, gq);
            b = fma(fc0, ld(r.uc[0], c), b);
            b = fma(fc1, ld(r.uc[1], c), b);
            b = fma(fn0, ld(r.un[0], c), b);
            b = fma(fn1, ld(r.un[1], c), b);
            _mm512_storeu_pd(base.as_mut_ptr().add(c), b);
            let (wh, bh) = (halves(w), halves(b));
            for h in 0..2 {
                let c = c + h * LANES;
                let t = [ld4(r.ut[0], c), ld4(r.ut[1], c)];
                rhs_sums4(&mut acc, t, ld4(r.dinv, c), wh[h], bh[h]);
            }
        }
        sums_avx(rhs_avx_from(co, r, base, wide, acc))
    }
}

/// The AVX-512 twin of the parent's `update_pass` (see there).
///
/// # Safety
/// As [`rhs_pass`].
#[target_feature(enable = "avx512f,avx2,fma")]
#[inline]
pub(super) unsafe fn update_pass(
    co: &Coefs,
    u: &UpdatePass,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) -> [f64; 4] {
    let np = q.len();
    assert!(
        [u.ut[0], u.ut[1], u.un[0], u.un[1], u.base, u.dinv, qd, qdd]
            .iter()
            .all(|s| s.len() == np)
    );
    assert!(np.is_multiple_of(LANES));
    let wide = np / WIDE * WIDE;
    // SAFETY: as in `rhs_pass`.
    unsafe {
        let mut acc = [_mm256_setzero_pd(); 4];
        let ld = |s: &[f64], c: usize| _mm512_loadu_pd(s.as_ptr().add(c));
        let ld4 = |s: &[f64], c: usize| _mm256_loadu_pd(s.as_ptr().add(c));
        let k = _mm512_set1_pd;
        let (a4, a5, a6, a7, a8, dt, two) = (
            k(co.a4),
            k(co.a5),
            k(co.a6),
            k(co.a7),
            k(co.a8),
            k(co.dt),
            k(2.0),
        );
        let (c0, c1) = (k(u.coef[0]), k(u.coef[1]));
        let mul = |a, b| _mm512_mul_pd(a, b);
        let fma = |a, b, c| _mm512_fmadd_pd(a, b, c);
        for c in (0..wide).step_by(WIDE) {
            let qt = mul(
                ld(u.dinv, c),
                fma(c1, ld(u.ut[1], c), fma(c0, ld(u.ut[0], c), ld(u.base, c))),
            );
            let (q0, qd0, qdd0) = (ld(q, c), ld(qd, c), ld(qdd, c));
            let a = fma(a6, qdd0, fma(a5, qd0, mul(a4, _mm512_sub_pd(qt, q0))));
            let v = fma(a7, _mm512_add_pd(a, qdd0), qd0);
            let d = fma(a8, fma(two, qdd0, a), fma(dt, qd0, q0));
            _mm512_storeu_pd(qdd.as_mut_ptr().add(c), a);
            _mm512_storeu_pd(qd.as_mut_ptr().add(c), v);
            _mm512_storeu_pd(q.as_mut_ptr().add(c), d);
            let (dh, vh) = (halves(d), halves(v));
            for h in 0..2 {
                let c = c + h * LANES;
                update_sums4(&mut acc, [ld4(u.un[0], c), ld4(u.un[1], c)], dh[h], vh[h]);
            }
        }
        sums_avx(update_avx_from(co, u, [q, qd, qdd], wide, acc))
    }
}
