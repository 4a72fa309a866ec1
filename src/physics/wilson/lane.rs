//! [`Lane`]: one f64 per crossing of a group advanced together
//! ([`super::lanes::LaneSolver`]), with elementwise arithmetic. Each
//! operator applies the f64 operation to every lane separately, so an
//! expression written with lanes rounds, in each lane, exactly as the same
//! expression written with f64 (Rust never fuses `a * b + c`); the
//! one-lane solver *is* the scalar step. Compiled inside a step built for
//! AVX2 or AVX-512, the loops over the lanes become vector instructions.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// W values, one per crossing (lane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Lane<const W: usize>(pub(crate) [f64; W]);

impl<const W: usize> Lane<W> {
    /// Every lane `x`.
    #[inline(always)]
    pub(crate) fn splat(x: f64) -> Self {
        Lane([x; W])
    }

    /// Every lane +0.0.
    #[inline(always)]
    pub(crate) fn zero() -> Self {
        Self::splat(0.0)
    }

    /// Lane by lane `f(self, o)`.
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = self;
        for l in 0..W {
            r.0[l] = f(self.0[l], o.0[l]);
        }
        r
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const W: usize> $tr for Lane<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl<const W: usize> $tr<Lane<W>> for f64 {
            type Output = Lane<W>;
            #[inline(always)]
            fn $f(self, o: Lane<W>) -> Lane<W> {
                Lane::splat(self).zip(o, |a, b| a $op b)
            }
        }
        impl<const W: usize> $tr<f64> for Lane<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                self.zip(Lane::splat(o), |a, b| a $op b)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const W: usize> AddAssign for Lane<W> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<const W: usize> SubAssign for Lane<W> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

impl<const W: usize> Neg for Lane<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut r = self;
        for x in r.0.iter_mut() {
            *x = -*x;
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every operator is the f64 operator in each lane, bit for bit, on
    /// values whose roundings differ from lane to lane (and on −0.0).
    #[test]
    fn each_lane_rounds_as_f64() {
        let a = Lane([0.1, -3.7e-9, 1e300, -0.0, 7.0, 2.5e-3, -1.1, 9.9]);
        let b = Lane([0.2, 1.3e-9, -1e299, 0.0, 3.0, -4.5e7, 1.1, 1e-320]);
        let s = 1.421;
        let check = |got: Lane<8>, f: &dyn Fn(f64, f64) -> f64| {
            for l in 0..8 {
                assert_eq!(got.0[l].to_bits(), f(a.0[l], b.0[l]).to_bits(), "lane {l}");
            }
        };
        check(a + b, &|x, y| x + y);
        check(a - b, &|x, y| x - y);
        check(a * b, &|x, y| x * y);
        check(a / b, &|x, y| x / y);
        check(s * a + b * s - a / s, &|x, y| s * x + y * s - x / s);
        check(-a, &|x, _| -x);
        let (mut c, mut d) = (a, a);
        c += b;
        d -= b;
        check(c, &|x, y| x + y);
        check(d, &|x, y| x - y);
        assert_eq!(Lane::<3>::zero().0.map(f64::to_bits), [0u64; 3]);
    }
}
