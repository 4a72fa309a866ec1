//! Real FFT plans, made once per size and thread: planning costs more than
//! the transform of a crossing-length record (3.9 % of a
//! `detection-roughness` crossing was rustfft planning, perf, issue 25), and
//! a plan of a given size is the same algorithm whoever asks, so a cached
//! one gives the same bits as a fresh one.

use std::cell::RefCell;
use std::sync::Arc;

use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

thread_local! {
    static PLANNER: RefCell<RealFftPlanner<f64>> = RefCell::new(RealFftPlanner::new());
}

/// The forward real FFT of `n` samples (this thread's cached plan).
pub fn forward(n: usize) -> Arc<dyn RealToComplex<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_forward(n))
}

/// The inverse real FFT to `n` samples (this thread's cached plan).
pub fn inverse(n: usize) -> Arc<dyn ComplexToReal<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_inverse(n))
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_cached_plan_gives_the_bits_of_a_fresh_one() {
        for n in [7usize, 64, 1000, 4097] {
            let x: Vec<f64> = (0..n).map(|i| ((i * 37 % 101) as f64).sin()).collect();
            let fresh = realfft::RealFftPlanner::<f64>::new().plan_fft_forward(n);
            let (mut a, mut b) = (x.clone(), x.clone());
            let (mut sa, mut sb) = (fresh.make_output_vec(), fresh.make_output_vec());
            fresh.process(&mut a, &mut sa).unwrap();
            let _warm = super::forward(n);
            super::forward(n).process(&mut b, &mut sb).unwrap();
            assert_eq!(sa, sb, "n = {n}");
            let fresh_inv = realfft::RealFftPlanner::<f64>::new().plan_fft_inverse(n);
            let (mut ia, mut ib) = (sa.clone(), sa.clone());
            let (mut oa, mut ob) = (vec![0.0; n], vec![0.0; n]);
            ia[0].im = 0.0;
            ib[0].im = 0.0;
            if n % 2 == 0 {
                ia[n / 2].im = 0.0;
                ib[n / 2].im = 0.0;
            }
            fresh_inv.process(&mut ia, &mut oa).unwrap();
            super::inverse(n).process(&mut ib, &mut ob).unwrap();
            assert_eq!(oa, ob, "n = {n}");
        }
    }
}
