//! AVX2+FMA twins of the scalar passes ([`super::scalar`]): the same IEEE
//! operations in the same order, four modes per instruction. Each kernel
//! also runs from a start mode and carries its partial sums, so that the
//! AVX-512 kernels ([`super::avx512`]) end on it for a four-wide tail.

use super::scalar::{hsum, RhsPass, UpdatePass, LANES};
use crate::physics::wilson::Coefs;

/// The AVX2 twin of `shape_scalar`.
///
/// # Safety
/// The CPU must support AVX2 and FMA. (Lengths are checked: `rows` must be
/// `4·out.len()` long and `out.len()` a multiple of [`LANES`], or it panics.)
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) unsafe fn shape_avx(n: [f64; 4], rows: &[f64], out: &mut [f64]) {
    // SAFETY: as this function's.
    unsafe { shape_avx_from(n, rows, out, 0) }
}

/// [`shape_avx`] over the modes from `from` (a multiple of [`LANES`]) on:
/// the whole kernel, and the four-wide tail of the AVX-512 one.
///
/// # Safety
/// As [`shape_avx`].
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) unsafe fn shape_avx_from(n: [f64; 4], rows: &[f64], out: &mut [f64], from: usize) {
    use std::arch::x86_64::*;
    let np = out.len();
    assert!(rows.len() == 4 * np && np.is_multiple_of(LANES) && from.is_multiple_of(LANES));
    // SAFETY: AVX2 and FMA by the caller; loads/stores stay within `rows` (4·np) and `out` (np).
    unsafe {
        let k = _mm256_set1_pd;
        let (n0, n1, n2, n3) = (k(n[0]), k(n[1]), k(n[2]), k(n[3]));
        let p = rows.as_ptr();
        for c in (from..np).step_by(LANES) {
            let mut v = _mm256_mul_pd(n0, _mm256_loadu_pd(p.add(c)));
            v = _mm256_fmadd_pd(n1, _mm256_loadu_pd(p.add(np + c)), v);
            v = _mm256_fmadd_pd(n2, _mm256_loadu_pd(p.add(2 * np + c)), v);
            v = _mm256_fmadd_pd(n3, _mm256_loadu_pd(p.add(3 * np + c)), v);
            _mm256_storeu_pd(out.as_mut_ptr().add(c), v);
        }
    }
}

/// The AVX2 twin of `shape_pair_scalar`.
///
/// # Safety
/// The CPU must support AVX2 and FMA. (Lengths are checked as in `shape_avx`.)
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) unsafe fn shape_pair_avx(
    n0: [f64; 4],
    n1: [f64; 4],
    rows: &[f64],
    o0: &mut [f64],
    o1: &mut [f64],
) {
    // SAFETY: as this function's.
    unsafe { shape_pair_avx_from(n0, n1, rows, o0, o1, 0) }
}

/// [`shape_pair_avx`] over the modes from `from` (a multiple of [`LANES`]) on.
///
/// # Safety
/// As [`shape_pair_avx`].
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) unsafe fn shape_pair_avx_from(
    n0: [f64; 4],
    n1: [f64; 4],
    rows: &[f64],
    o0: &mut [f64],
    o1: &mut [f64],
    from: usize,
) {
    use std::arch::x86_64::*;
    let np = o0.len();
    assert!(rows.len() == 4 * np && o1.len() == np && np.is_multiple_of(LANES));
    assert!(from.is_multiple_of(LANES));
    // SAFETY: AVX2 and FMA by the caller; loads/stores stay within `rows` (4·np) and the outputs (np).
    unsafe {
        let k = _mm256_set1_pd;
        let a = [k(n0[0]), k(n0[1]), k(n0[2]), k(n0[3])];
        let b = [k(n1[0]), k(n1[1]), k(n1[2]), k(n1[3])];
        let p = rows.as_ptr();
        for c in (from..np).step_by(LANES) {
            let rows = [
                _mm256_loadu_pd(p.add(c)),
                _mm256_loadu_pd(p.add(np + c)),
                _mm256_loadu_pd(p.add(2 * np + c)),
                _mm256_loadu_pd(p.add(3 * np + c)),
            ];
            let mut va = _mm256_mul_pd(a[0], rows[0]);
            let mut vb = _mm256_mul_pd(b[0], rows[0]);
            for m in 1..4 {
                va = _mm256_fmadd_pd(a[m], rows[m], va);
                vb = _mm256_fmadd_pd(b[m], rows[m], vb);
            }
            _mm256_storeu_pd(o0.as_mut_ptr().add(c), va);
            _mm256_storeu_pd(o1.as_mut_ptr().add(c), vb);
        }
    }
}

/// The AVX2 twin of [`rhs_pass`].
///
/// # Safety
/// The CPU must support AVX2 and FMA. (Lengths are checked: every slice
/// of `r` must be `base.len()` long, a multiple of [`LANES`], or it panics.)
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) unsafe fn rhs_pass_avx(co: &Coefs, r: &RhsPass, base: &mut [f64]) -> [f64; 7] {
    use std::arch::x86_64::_mm256_setzero_pd;
    // SAFETY: as this function's.
    unsafe { sums_avx(rhs_avx_from(co, r, base, 0, [_mm256_setzero_pd(); 7])) }
}

/// [`rhs_pass_avx`] over the modes from `from` (a multiple of [`LANES`])
/// on, continuing the four-wide partial sums `acc` and returning them.
///
/// # Safety
/// As [`rhs_pass_avx`].
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) unsafe fn rhs_avx_from(
    co: &Coefs,
    r: &RhsPass,
    base: &mut [f64],
    from: usize,
    mut acc: [std::arch::x86_64::__m256d; 7],
) -> [std::arch::x86_64::__m256d; 7] {
    use std::arch::x86_64::*;
    let np = base.len();
    assert!(
        [r.q, r.qd, r.qdd, r.cq, r.dinv, r.uc[0], r.uc[1], r.un[0], r.un[1], r.ut[0], r.ut[1]]
            .iter()
            .all(|s| s.len() == np)
    );
    assert!(np.is_multiple_of(LANES) && from.is_multiple_of(LANES));
    // SAFETY: AVX2 and FMA by the caller; loads/stores stay within the np-long slices.
    unsafe {
        let ld = |s: &[f64], c: usize| _mm256_loadu_pd(s.as_ptr().add(c));
        let k = _mm256_set1_pd;
        let (a0, a1, a2, a3, two) = (k(co.a0), k(co.a1), k(co.a2), k(co.a3), k(2.0));
        let (fc0, fc1, fn0, fn1) = (k(r.fc[0]), k(r.fc[1]), k(r.fnx[0]), k(r.fnx[1]));
        let mul = |a, b| _mm256_mul_pd(a, b);
        let fma = |a, b, c| _mm256_fmadd_pd(a, b, c);
        for c in (from..np).step_by(LANES) {
            let (q, qd, qdd) = (ld(r.q, c), ld(r.qd, c), ld(r.qdd, c));
            let w = fma(a3, qdd, fma(two, qd, mul(a1, q)));
            let gq = fma(two, qdd, fma(a2, qd, mul(a0, q)));
            let mut b = fma(ld(r.cq, c), w, gq);
            b = fma(fc0, ld(r.uc[0], c), b);
            b = fma(fc1, ld(r.uc[1], c), b);
            b = fma(fn0, ld(r.un[0], c), b);
            b = fma(fn1, ld(r.un[1], c), b);
            _mm256_storeu_pd(base.as_mut_ptr().add(c), b);
            rhs_sums4(
                &mut acc,
                [ld(r.ut[0], c), ld(r.ut[1], c)],
                ld(r.dinv, c),
                w,
                b,
            );
        }
    }
    acc
}

/// The right-hand side pass's seven dot products over one four-mode block:
/// shapes `t` at t + τ, D⁻¹ `dj`, `w` and `b` of those modes.
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) fn rhs_sums4(
    acc: &mut [std::arch::x86_64::__m256d; 7],
    t: [std::arch::x86_64::__m256d; 2],
    dj: std::arch::x86_64::__m256d,
    w: std::arch::x86_64::__m256d,
    b: std::arch::x86_64::__m256d,
) {
    use std::arch::x86_64::*;
    let [t0, t1] = t;
    let fma = |a, b, c| _mm256_fmadd_pd(a, b, c);
    acc[0] = fma(t0, w, acc[0]);
    acc[1] = fma(t1, w, acc[1]);
    let db = _mm256_mul_pd(dj, b);
    acc[2] = fma(t0, db, acc[2]);
    acc[3] = fma(t1, db, acc[3]);
    let d0 = _mm256_mul_pd(dj, t0);
    acc[4] = fma(t0, d0, acc[4]);
    acc[5] = fma(t1, d0, acc[5]);
    acc[6] = fma(t1, _mm256_mul_pd(dj, t1), acc[6]);
}

/// Four-wide partial sums to the sums every form returns ([`hsum`]).
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) fn sums_avx<const N: usize>(acc: [std::arch::x86_64::__m256d; N]) -> [f64; N] {
    let mut out = [0.0; N];
    for (o, v) in out.iter_mut().zip(acc) {
        let mut a = [0.0; LANES];
        // SAFETY: `a` holds four f64.
        unsafe { std::arch::x86_64::_mm256_storeu_pd(a.as_mut_ptr(), v) };
        *o = hsum(a);
    }
    out
}

/// The AVX2 twin of [`update_pass`].
///
/// # Safety
/// The CPU must support AVX2 and FMA. (Lengths are checked: every slice
/// must be `q.len()` long, a multiple of [`LANES`], or it panics.)
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) unsafe fn update_pass_avx(
    co: &Coefs,
    u: &UpdatePass,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) -> [f64; 4] {
    use std::arch::x86_64::_mm256_setzero_pd;
    // SAFETY: as this function's.
    unsafe {
        let acc = update_avx_from(co, u, [q, qd, qdd], 0, [_mm256_setzero_pd(); 4]);
        sums_avx(acc)
    }
}

/// [`update_pass_avx`] over the modes from `from` (a multiple of
/// [`LANES`]) on, continuing the four-wide partial sums `acc`.
///
/// # Safety
/// As [`update_pass_avx`].
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) unsafe fn update_avx_from(
    co: &Coefs,
    u: &UpdatePass,
    state: [&mut [f64]; 3],
    from: usize,
    mut acc: [std::arch::x86_64::__m256d; 4],
) -> [std::arch::x86_64::__m256d; 4] {
    use std::arch::x86_64::*;
    let [q, qd, qdd] = state;
    let np = q.len();
    assert!(
        [u.ut[0], u.ut[1], u.un[0], u.un[1], u.base, u.dinv, qd, qdd]
            .iter()
            .all(|s| s.len() == np)
    );
    assert!(np.is_multiple_of(LANES) && from.is_multiple_of(LANES));
    // SAFETY: AVX2 and FMA by the caller; loads/stores stay within the np-long slices.
    unsafe {
        let ld = |s: &[f64], c: usize| _mm256_loadu_pd(s.as_ptr().add(c));
        let k = _mm256_set1_pd;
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
        let mul = |a, b| _mm256_mul_pd(a, b);
        let fma = |a, b, c| _mm256_fmadd_pd(a, b, c);
        for c in (from..np).step_by(LANES) {
            let qt = mul(
                ld(u.dinv, c),
                fma(c1, ld(u.ut[1], c), fma(c0, ld(u.ut[0], c), ld(u.base, c))),
            );
            let (q0, qd0, qdd0) = (ld(q, c), ld(qd, c), ld(qdd, c));
            let a = fma(a6, qdd0, fma(a5, qd0, mul(a4, _mm256_sub_pd(qt, q0))));
            let v = fma(a7, _mm256_add_pd(a, qdd0), qd0);
            let d = fma(a8, fma(two, qdd0, a), fma(dt, qd0, q0));
            _mm256_storeu_pd(qdd.as_mut_ptr().add(c), a);
            _mm256_storeu_pd(qd.as_mut_ptr().add(c), v);
            _mm256_storeu_pd(q.as_mut_ptr().add(c), d);
            update_sums4(&mut acc, [ld(u.un[0], c), ld(u.un[1], c)], d, v);
        }
    }
    acc
}

/// The update pass's four dot products over one four-mode block: shapes
/// `n` at t + Δt against the new q (`d`) and q̇ (`v`).
#[target_feature(enable = "avx2,fma")]
#[inline]
pub(super) fn update_sums4(
    acc: &mut [std::arch::x86_64::__m256d; 4],
    n: [std::arch::x86_64::__m256d; 2],
    d: std::arch::x86_64::__m256d,
    v: std::arch::x86_64::__m256d,
) {
    use std::arch::x86_64::_mm256_fmadd_pd as fma;
    acc[0] = fma(n[0], d, acc[0]);
    acc[1] = fma(n[1], d, acc[1]);
    acc[2] = fma(n[0], v, acc[2]);
    acc[3] = fma(n[1], v, acc[3]);
}
