//! Statistics over crossings' maps on the common grid: the mean map, the
//! crossing-to-crossing spread with its floor, differences and z-scores.
//! Element by element, in f64.

/// The mean of a set of maps and their spread.
#[derive(Debug, Clone, PartialEq)]
pub struct MeanSpread {
    /// Mean map (f64).
    pub mean: Vec<f64>,
    /// Sample standard deviation (ddof = 1) of the maps about the mean,
    /// floored at `floor` (0 spread with one map, then the floor).
    pub spread: Vec<f64>,
    /// The floor: `spread_floor` × RMS of the mean map (dimensionless, as ΔW).
    pub floor: f64,
}

/// Mean and spread of `maps` (all the same length, at least one). The mean
/// is formed as `m₀ + Σ (mᵢ − m₀)/n`, so that maps that are all the same
/// give exactly that map back (and a difference of exactly zero). The
/// spread is floored at `rel_floor` × RMS(mean) so that a zero spread never
/// divides, and never below `f64::MIN_POSITIVE`.
pub fn mean_spread(maps: &[&[f32]], rel_floor: f64) -> MeanSpread {
    let n = maps.len();
    let len = maps[0].len();
    let first = maps[0];
    let mut mean: Vec<f64> = first.iter().map(|&v| v as f64).collect();
    for m in &maps[1..] {
        for ((o, &v), &f) in mean.iter_mut().zip(m.iter()).zip(first) {
            *o += (v as f64 - f as f64) / n as f64;
        }
    }
    let rms = (mean.iter().map(|v| v * v).sum::<f64>() / len.max(1) as f64).sqrt();
    let floor = (rel_floor * rms).max(f64::MIN_POSITIVE);
    let mut var = vec![0.0f64; len];
    for m in maps {
        for ((s, &v), &mu) in var.iter_mut().zip(m.iter()).zip(&mean) {
            let d = v as f64 - mu;
            *s += d * d;
        }
    }
    let spread = var
        .into_iter()
        .map(|s| {
            let sd = if n > 1 {
                (s / (n - 1) as f64).sqrt()
            } else {
                0.0
            };
            sd.max(floor)
        })
        .collect();
    MeanSpread {
        mean,
        spread,
        floor,
    }
}

/// ΔW = `map − mean` (both f64), stored as f32.
pub fn difference(map: &[f64], mean: &[f64]) -> Vec<f32> {
    map.iter()
        .zip(mean)
        .map(|(&v, &m)| (v - m) as f32)
        .collect()
}

/// z = ΔW / (spread · `scale`), where `scale` turns a crossing's spread into
/// that of the difference (√(1/n_current + 1/n_baseline)).
pub fn z_scores(delta: &[f32], spread: &[f64], scale: f64) -> Vec<f32> {
    delta
        .iter()
        .zip(spread)
        .map(|(&d, &s)| (d as f64 / (s * scale)) as f32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_spread_against_hand_values() {
        let a = [1.0f32, 2.0, -4.0];
        let b = [3.0f32, 2.0, 0.0];
        let s = mean_spread(&[&a, &b], 1e-3);
        assert_eq!(s.mean, vec![2.0, 2.0, -2.0]);
        // ddof = 1: sd of {1, 3} = √2; of {2, 2} = 0 → the floor.
        assert!((s.spread[0] - 2f64.sqrt()).abs() < 1e-15);
        let rms = ((4.0 + 4.0 + 4.0) / 3.0f64).sqrt();
        assert_eq!(s.floor, 1e-3 * rms);
        assert_eq!(s.spread[1], s.floor);
        assert!((s.spread[2] - 8f64.sqrt()).abs() < 1e-15);
        let a64: Vec<f64> = a.iter().map(|&v| v as f64).collect();
        let d = difference(&a64, &s.mean);
        assert_eq!(d, vec![-1.0, 0.0, -2.0]);
        let z = z_scores(&d, &s.spread, 1.0);
        assert!((z[0] as f64 + 1.0 / 2f64.sqrt()).abs() < 1e-7);
        assert_eq!(z[1], 0.0);
    }

    #[test]
    fn identical_maps_give_themselves_back_exactly() {
        let a: Vec<f32> = (0..50).map(|k| (k as f32 * 0.37).sin() * 1e-3).collect();
        let s = mean_spread(&[&a, &a, &a], 1e-3);
        let a64: Vec<f64> = a.iter().map(|&v| v as f64).collect();
        assert!(difference(&a64, &s.mean).iter().all(|&v| v == 0.0));
        assert!(s.spread.iter().all(|&v| v == s.floor));
    }
}
