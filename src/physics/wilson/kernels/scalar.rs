//! The scalar forms of the per-mode passes (the reference every SIMD twin
//! is tested against, bit for bit), the pass inputs they share, the SIMD
//! width mode vectors are padded to, and the one lane-sum order.

use crate::physics::vehicle::MAX_AXLES;
use crate::physics::wilson::Coefs;

/// SIMD width the hot loops are written for (f64 lanes); mode vectors are padded to it.
pub(in crate::physics::wilson) const LANES: usize = 4;

/// Sum of the lanes, in the order both forms of every kernel use.
#[inline(always)]
pub(super) fn hsum(a: [f64; LANES]) -> f64 {
    (a[0] + a[1]) + (a[2] + a[3])
}

#[inline(always)]
pub(super) fn shape_scalar(n: [f64; 4], rows: &[f64], out: &mut [f64]) {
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

#[inline(always)]
pub(super) fn shape_pair_scalar(
    n0: [f64; 4],
    n1: [f64; 4],
    rows: &[f64],
    o0: &mut [f64],
    o1: &mut [f64],
) {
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

/// Inputs of the first fused pass over the modes (all slices `np` long).
pub(in crate::physics::wilson) struct RhsPass<'s> {
    pub(in crate::physics::wilson) q: &'s [f64],
    pub(in crate::physics::wilson) qd: &'s [f64],
    pub(in crate::physics::wilson) qdd: &'s [f64],
    pub(in crate::physics::wilson) cq: &'s [f64],
    pub(in crate::physics::wilson) dinv: &'s [f64],
    pub(in crate::physics::wilson) uc: [&'s [f64]; 2],
    pub(in crate::physics::wilson) un: [&'s [f64]; 2],
    pub(in crate::physics::wilson) ut: [&'s [f64]; 2],
    pub(in crate::physics::wilson) fc: [f64; 2],
    pub(in crate::physics::wilson) fnx: [f64; 2],
}

/// Writes `base` and returns `[u0·w, u1·w, u0·D⁻¹b, u1·D⁻¹b, G00, G01, G11]`.
#[inline(always)]
pub(super) fn rhs_pass(co: &Coefs, r: &RhsPass, base: &mut [f64]) -> [f64; 7] {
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
pub(in crate::physics::wilson) struct UpdatePass<'s> {
    pub(in crate::physics::wilson) ut: [&'s [f64]; 2],
    pub(in crate::physics::wilson) un: [&'s [f64]; 2],
    pub(in crate::physics::wilson) base: &'s [f64],
    pub(in crate::physics::wilson) dinv: &'s [f64],
    pub(in crate::physics::wilson) coef: [f64; MAX_AXLES],
}

/// Solves for q_τ, applies the Wilson update and returns
/// `[u0'·q, u1'·q, u0'·q̇, u1'·q̇]` with the shapes `u'` at t + Δt.
#[inline(always)]
pub(super) fn update_pass(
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
