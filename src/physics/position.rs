//! Positions along the bridge written as text: metres (`"7.5"`) or a
//! fraction of the length (`"L/2"`, `"5L/8"`, `"0.3L"`), as study files
//! and the damage and support options take them.

use crate::error::{Error, Result};

/// The position `s` in metres on a bridge `length` m long; `key` names it in errors.
pub fn parse_position(s: &str, length: f64, key: &str) -> Result<f64> {
    let bad = || {
        Error::invalid(
            key,
            format!("{s:?}"),
            "must be metres (a number) or a fraction of the span such as \"L/2\", \"5L/8\", \"0.3L\"",
        )
    };
    let t = s.replace(' ', "");
    if let Some(i) = t.find(['L', 'l']) {
        let (num, rest) = t.split_at(i);
        let coef = if num.is_empty() {
            1.0
        } else {
            num.trim_end_matches('*')
                .parse::<f64>()
                .map_err(|_| bad())?
        };
        let rest = &rest[1..];
        let den = if rest.is_empty() {
            1.0
        } else if let Some(d) = rest.strip_prefix('/') {
            d.parse::<f64>().map_err(|_| bad())?
        } else {
            return Err(bad());
        };
        if !(den.is_finite() && den > 0.0 && coef.is_finite()) {
            return Err(bad());
        }
        Ok(coef * length / den)
    } else {
        t.parse::<f64>().map_err(|_| bad())
    }
}
