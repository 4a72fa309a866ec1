//! The per-mode passes of [`super::ModalSolver`]'s step, the only loops
//! whose length grows with the bridge (every mode, every step), kept apart
//! from the solver's bookkeeping so that each can be read, and tested,
//! next to its SIMD form.
//!
//! Every kernel comes in a scalar form and an AVX2+FMA twin that perform
//! the same IEEE operations in the same order, fused multiply-adds included
//! (`f64::mul_add` in the scalar form), so both give bit-identical results
//! (tested below on inputs of several lengths). The twins are `unsafe fn`s
//! compiled for AVX2+FMA alone; the `<SIMD>` dispatchers pick one and
//! are called with `SIMD = AVX2` only from the solver's AVX2 build of
//! its step, entered after both features were detected at run time; the
//! AVX-512 twins (module `avx512`) likewise. Mode
//! vectors are padded to a multiple of [`LANES`] with zeros, so no kernel
//! has a remainder loop.

use super::Coefs;
use crate::physics::vehicle::MAX_AXLES;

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

/// SIMD width the hot loops are written for (f64 lanes); mode vectors are padded to it.
pub(super) const LANES: usize = 4;

/// Sum of the lanes, in the order both forms of every kernel use.
#[inline(always)]
fn hsum(a: [f64; LANES]) -> f64 {
    (a[0] + a[1]) + (a[2] + a[3])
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
            unsafe { shape_avx(n, rows, out) };
            return;
        }
    }
    shape_scalar(n, rows, out)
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
            unsafe { shape_pair_avx(n0, n1, rows, o0, o1) };
            return;
        }
    }
    shape_pair_scalar(n0, n1, rows, o0, o1)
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
            return unsafe { rhs_pass_avx(co, r, base) };
        }
    }
    rhs_pass(co, r, base)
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
            return unsafe { update_pass_avx(co, u, q, qd, qdd) };
        }
    }
    update_pass(co, u, q, qd, qdd)
}

#[inline(always)]
fn shape_scalar(n: [f64; 4], rows: &[f64], out: &mut [f64]) {
    let np = out.len();
    assert!(rows.len() == 4 * np && np.is_multiple_of(LANES));
    let (r0, rest) = rows.split_at(np);
    let (r1, rest) = rest.split_at(np);
    let (r2, r3) = rest.split_at(np);
    for j in 0..np {
        out[j] = n[3].mul_add(
            r3[j],
            n[2].mul_add(r2[j], n[1].mul_add(r1[j], n[0] * r0[j])),
        );
    }
}

/// The AVX2 twin of `shape_scalar`.
///
/// # Safety
/// The CPU must support AVX2 and FMA. (Lengths are checked: `rows` must be
/// `4·out.len()` long and `out.len()` a multiple of [`LANES`], or it panics.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn shape_avx(n: [f64; 4], rows: &[f64], out: &mut [f64]) {
    // SAFETY: as this function's.
    unsafe { shape_avx_from(n, rows, out, 0) }
}

/// [`shape_avx`] over the modes from `from` (a multiple of [`LANES`]) on:
/// the whole kernel, and the four-wide tail of the AVX-512 one.
///
/// # Safety
/// As [`shape_avx`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn shape_avx_from(n: [f64; 4], rows: &[f64], out: &mut [f64], from: usize) {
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

#[inline(always)]
fn shape_pair_scalar(n0: [f64; 4], n1: [f64; 4], rows: &[f64], o0: &mut [f64], o1: &mut [f64]) {
    let np = o0.len();
    assert!(rows.len() == 4 * np && o1.len() == np && np.is_multiple_of(LANES));
    let (q0, rest) = rows.split_at(np);
    let (q1, rest) = rest.split_at(np);
    let (q2, q3) = rest.split_at(np);
    for j in 0..np {
        o0[j] = n0[3].mul_add(
            q3[j],
            n0[2].mul_add(q2[j], n0[1].mul_add(q1[j], n0[0] * q0[j])),
        );
        o1[j] = n1[3].mul_add(
            q3[j],
            n1[2].mul_add(q2[j], n1[1].mul_add(q1[j], n1[0] * q0[j])),
        );
    }
}

/// The AVX2 twin of `shape_pair_scalar`.
///
/// # Safety
/// The CPU must support AVX2 and FMA. (Lengths are checked as in `shape_avx`.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn shape_pair_avx(n0: [f64; 4], n1: [f64; 4], rows: &[f64], o0: &mut [f64], o1: &mut [f64]) {
    // SAFETY: as this function's.
    unsafe { shape_pair_avx_from(n0, n1, rows, o0, o1, 0) }
}

/// [`shape_pair_avx`] over the modes from `from` (a multiple of [`LANES`]) on.
///
/// # Safety
/// As [`shape_pair_avx`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn shape_pair_avx_from(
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

/// Inputs of the first fused pass over the modes (all slices `np` long).
pub(super) struct RhsPass<'s> {
    pub(super) q: &'s [f64],
    pub(super) qd: &'s [f64],
    pub(super) qdd: &'s [f64],
    pub(super) cq: &'s [f64],
    pub(super) dinv: &'s [f64],
    pub(super) uc: [&'s [f64]; 2],
    pub(super) un: [&'s [f64]; 2],
    pub(super) ut: [&'s [f64]; 2],
    pub(super) fc: [f64; 2],
    pub(super) fnx: [f64; 2],
}

/// Writes `base` and returns `[u0·w, u1·w, u0·D⁻¹b, u1·D⁻¹b, G00, G01, G11]`.
#[inline(always)]
fn rhs_pass(co: &Coefs, r: &RhsPass, base: &mut [f64]) -> [f64; 7] {
    let np = base.len();
    let mut acc = [[0.0f64; LANES]; 7];
    for c in (0..np / LANES).map(|k| k * LANES) {
        for l in 0..LANES {
            let j = c + l;
            let (q, qd, qdd) = (r.q[j], r.qd[j], r.qdd[j]);
            let w = co.a3.mul_add(qdd, 2.0f64.mul_add(qd, co.a1 * q));
            let gq = 2.0f64.mul_add(qdd, co.a2.mul_add(qd, co.a0 * q));
            let mut b = r.cq[j].mul_add(w, gq);
            b = r.fc[0].mul_add(r.uc[0][j], b);
            b = r.fc[1].mul_add(r.uc[1][j], b);
            b = r.fnx[0].mul_add(r.un[0][j], b);
            b = r.fnx[1].mul_add(r.un[1][j], b);
            base[j] = b;
            let (t0, t1, dj) = (r.ut[0][j], r.ut[1][j], r.dinv[j]);
            acc[0][l] = t0.mul_add(w, acc[0][l]);
            acc[1][l] = t1.mul_add(w, acc[1][l]);
            let db = dj * b;
            acc[2][l] = t0.mul_add(db, acc[2][l]);
            acc[3][l] = t1.mul_add(db, acc[3][l]);
            let d0 = dj * t0;
            acc[4][l] = t0.mul_add(d0, acc[4][l]);
            acc[5][l] = t1.mul_add(d0, acc[5][l]);
            acc[6][l] = t1.mul_add(dj * t1, acc[6][l]);
        }
    }
    acc.map(hsum)
}

/// Inputs of the update pass.
pub(super) struct UpdatePass<'s> {
    pub(super) ut: [&'s [f64]; 2],
    pub(super) un: [&'s [f64]; 2],
    pub(super) base: &'s [f64],
    pub(super) dinv: &'s [f64],
    pub(super) coef: [f64; MAX_AXLES],
}

/// Solves for q_τ, applies the Wilson update and returns
/// `[u0'·q, u1'·q, u0'·q̇, u1'·q̇]` with the shapes `u'` at t + Δt.
#[inline(always)]
fn update_pass(
    co: &Coefs,
    u: &UpdatePass,
    q: &mut [f64],
    qd: &mut [f64],
    qdd: &mut [f64],
) -> [f64; 4] {
    let np = q.len();
    let mut acc = [[0.0f64; LANES]; 4];
    for c in (0..np / LANES).map(|k| k * LANES) {
        for l in 0..LANES {
            let j = c + l;
            let qt =
                u.dinv[j] * u.coef[1].mul_add(u.ut[1][j], u.coef[0].mul_add(u.ut[0][j], u.base[j]));
            let (q0, qd0, qdd0) = (q[j], qd[j], qdd[j]);
            let a = co.a6.mul_add(qdd0, co.a5.mul_add(qd0, co.a4 * (qt - q0)));
            let v = co.a7.mul_add(a + qdd0, qd0);
            let d = co
                .a8
                .mul_add(2.0f64.mul_add(qdd0, a), co.dt.mul_add(qd0, q0));
            qdd[j] = a;
            qd[j] = v;
            q[j] = d;
            acc[0][l] = u.un[0][j].mul_add(d, acc[0][l]);
            acc[1][l] = u.un[1][j].mul_add(d, acc[1][l]);
            acc[2][l] = u.un[0][j].mul_add(v, acc[2][l]);
            acc[3][l] = u.un[1][j].mul_add(v, acc[3][l]);
        }
    }
    acc.map(hsum)
}

/// The AVX2 twin of [`rhs_pass`].
///
/// # Safety
/// The CPU must support AVX2 and FMA. (Lengths are checked: every slice
/// of `r` must be `base.len()` long, a multiple of [`LANES`], or it panics.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn rhs_pass_avx(co: &Coefs, r: &RhsPass, base: &mut [f64]) -> [f64; 7] {
    use std::arch::x86_64::_mm256_setzero_pd;
    // SAFETY: as this function's.
    unsafe { sums_avx(rhs_avx_from(co, r, base, 0, [_mm256_setzero_pd(); 7])) }
}

/// [`rhs_pass_avx`] over the modes from `from` (a multiple of [`LANES`])
/// on, continuing the four-wide partial sums `acc` and returning them.
///
/// # Safety
/// As [`rhs_pass_avx`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn rhs_avx_from(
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
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn rhs_sums4(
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
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn sums_avx<const N: usize>(acc: [std::arch::x86_64::__m256d; N]) -> [f64; N] {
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
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn update_pass_avx(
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
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn update_avx_from(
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
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn update_sums4(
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

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    //! Each AVX2 kernel against its scalar twin, bit for bit, on mode counts
    //! from one SIMD chunk to a fine beam's, with step constants of the
    //! solver's own range.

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
            unsafe { shape_avx(n0, &rows, &mut v) };
            assert_eq!(bits(&s), bits(&v), "shape, {np} modes");
            let (mut s1, mut v1) = (vec![0.0; np], vec![0.0; np]);
            shape_pair_scalar(n0, n1, &rows, &mut s, &mut s1);
            // SAFETY: AVX2 and FMA detected above.
            unsafe { shape_pair_avx(n0, n1, &rows, &mut v, &mut v1) };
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
            let r = RhsPass {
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
            };
            let (mut bs, mut bv) = (vec![0.0; np], vec![0.0; np]);
            let s = rhs_pass(&co, &r, &mut bs);
            // SAFETY: AVX2 and FMA detected above.
            let a = unsafe { rhs_pass_avx(&co, &r, &mut bv) };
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
            let u = UpdatePass {
                ut: [&v[0], &v[1]],
                un: [&v[2], &v[3]],
                base: &v[4],
                dinv: &v[5],
                coef: [2.5e3, -1.5e3],
            };
            let (mut qs, mut qds, mut qdds) = (v[6].clone(), v[7].clone(), v[8].clone());
            let (mut qv, mut qdv, mut qddv) = (v[6].clone(), v[7].clone(), v[8].clone());
            let s = update_pass(&co, &u, &mut qs, &mut qds, &mut qdds);
            // SAFETY: AVX2 and FMA detected above.
            let a = unsafe { update_pass_avx(&co, &u, &mut qv, &mut qdv, &mut qddv) };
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
            let r = RhsPass {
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
            };
            let (mut bs, mut bv) = (vec![0.0; np], vec![0.0; np]);
            let s = rhs_pass(&co, &r, &mut bs);
            // SAFETY: as above.
            let a = unsafe { avx512::rhs_pass(&co, &r, &mut bv) };
            assert_eq!(bits(&bs), bits(&bv), "base, {np} modes");
            assert_eq!(bits(&s), bits(&a), "rhs sums, {np} modes");

            let u = UpdatePass {
                ut: [&v[0], &v[1]],
                un: [&v[2], &v[3]],
                base: &v[4],
                dinv: &v[5],
                coef: [2.5e3, -1.5e3],
            };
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
