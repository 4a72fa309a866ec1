//! Piecewise-linear interpolation on a strictly increasing abscissa.
//!
//! Accuracy: exact for piecewise-linear data; for a smooth function `f`
//! tabulated with spacing `h` the error is at most `h²/8 · max|f''|`
//! (the linear-interpolation remainder). driveby uses it for a record's
//! front-axle position `x(t)` and its inverse `t(x)`: at 100 Hz and a speed
//! varying by 5 % over a few seconds (`|x''| ≲ 0.1 m/s²`) that is below
//! 2·10⁻⁶ m.

/// `y(x)` by linear interpolation in the table (`xs` strictly increasing,
/// `ys` the same length ≥ 2), clamped to the end values outside it.
pub fn linear(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    debug_assert_eq!(xs.len(), ys.len());
    let n = xs.len();
    if n == 0 {
        return f64::NAN;
    }
    if n == 1 || x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    // First index with xs[i] > x: 1 ≤ i ≤ n−1.
    let i = xs.partition_point(|&v| v <= x);
    let (x0, x1) = (xs[i - 1], xs[i]);
    let f = (x - x0) / (x1 - x0);
    ys[i - 1] + (ys[i] - ys[i - 1]) * f
}

/// [`linear`] at every point of `at` (each clamped as there).
pub fn linear_many(xs: &[f64], ys: &[f64], at: &[f64]) -> Vec<f64> {
    at.iter().map(|&x| linear(xs, ys, x)).collect()
}

/// Whether `xs` is strictly increasing; `Err(k)` gives the first index `k`
/// with `xs[k] <= xs[k-1]`.
pub fn check_increasing(xs: &[f64]) -> Result<(), usize> {
    match xs.windows(2).position(|w| w[1] <= w[0]) {
        Some(k) => Err(k + 1),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_is_exact_on_lines_and_clamps() {
        let xs = [0.0, 1.0, 3.0];
        let ys = [1.0, 3.0, 7.0]; // y = 2x + 1
        assert_eq!(linear(&xs, &ys, 0.5), 2.0);
        assert_eq!(linear(&xs, &ys, 2.0), 5.0);
        assert_eq!(linear(&xs, &ys, 1.0), 3.0);
        assert_eq!(linear(&xs, &ys, -1.0), 1.0);
        assert_eq!(linear(&xs, &ys, 9.0), 7.0);
        assert_eq!(check_increasing(&xs), Ok(()));
        assert_eq!(check_increasing(&[0.0, 1.0, 1.0]), Err(2));
    }
}
