//! The sweep and case expansion: `[sweep]` axes (lists or ranges), the
//! `[[case]]` groups, and their product in a fixed order (cases slowest,
//! axes alphabetical, the last varying fastest).

use super::schema::Params;
use crate::error::{Error, Result};

/// Highest number of scenarios a study may expand to.
pub const MAX_SCENARIOS: usize = 100_000;

/// One sweep axis, expanded.
pub(super) fn expand_axis(key: &str, v: &toml::Value) -> Result<Vec<toml::Value>> {
    let name = format!("sweep.{key}");
    let vals: Vec<toml::Value> = match v {
        toml::Value::Array(a) => a.clone(),
        toml::Value::Table(t) => {
            for k in t.keys() {
                if !["start", "stop", "step", "count"].contains(&k.as_str()) {
                    return Err(Error::invalid(
                        format!("{name}.{k}"),
                        &t[k],
                        "unknown range key: a range has start, stop and step or count",
                    ));
                }
            }
            let num = |k: &str| -> Result<f64> {
                match t.get(k) {
                    Some(toml::Value::Float(f)) => Ok(*f),
                    Some(toml::Value::Integer(i)) => Ok(*i as f64),
                    Some(other) => Err(Error::invalid(
                        format!("{name}.{k}"),
                        other,
                        "must be a number",
                    )),
                    None => Err(Error::invalid(
                        format!("{name}.{k}"),
                        "missing",
                        "a range needs start, stop and step or count",
                    )),
                }
            };
            let start = num("start")?;
            let stop = num("stop")?;
            let all_int = ["start", "stop", "step"]
                .iter()
                .all(|k| !matches!(t.get(*k), Some(toml::Value::Float(_))));
            let xs: Vec<f64> = match (t.contains_key("step"), t.contains_key("count")) {
                (true, false) => {
                    let step = num("step")?;
                    if !(step.is_finite() && step > 0.0) {
                        return Err(Error::invalid(format!("{name}.step"), step, "must be > 0"));
                    }
                    let n = ((stop - start) / step + 1e-9).floor();
                    if n >= MAX_SCENARIOS as f64 {
                        return Err(Error::invalid(
                            name,
                            format!("{start}..{stop} by {step}"),
                            format!("gives more than {MAX_SCENARIOS} values (the most a study may expand to)"),
                        ));
                    }
                    if n.is_nan() || n < 0.0 {
                        Vec::new()
                    } else {
                        (0..=n as usize).map(|i| start + i as f64 * step).collect()
                    }
                }
                (false, true) => {
                    let c = num("count")?;
                    if !(c >= 1.0 && c.fract() == 0.0 && c <= MAX_SCENARIOS as f64) {
                        return Err(Error::invalid(
                            format!("{name}.count"),
                            c,
                            format!("must be an integer in [1, {MAX_SCENARIOS}]"),
                        ));
                    }
                    let c = c as usize;
                    (0..c)
                        .map(|i| {
                            if c == 1 {
                                start
                            } else {
                                start + (stop - start) * i as f64 / (c - 1) as f64
                            }
                        })
                        .collect()
                }
                _ => {
                    return Err(Error::invalid(
                        name,
                        v,
                        "a range needs exactly one of step or count",
                    ))
                }
            };
            xs.into_iter()
                .map(|x| {
                    if all_int && !t.contains_key("count") {
                        toml::Value::Integer(x.round() as i64)
                    } else {
                        toml::Value::Float(x)
                    }
                })
                .collect()
        }
        other => vec![other.clone()],
    };
    if vals.is_empty() {
        return Err(Error::invalid(
            name,
            v,
            "must give at least one value (the sweep is empty)",
        ));
    }
    for x in &vals {
        if matches!(x, toml::Value::Array(_) | toml::Value::Table(_)) {
            return Err(Error::invalid(name, x, "sweep values must be scalars"));
        }
    }
    Ok(vals)
}

fn print_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => format!("{i}"),
        other => other.to_string(),
    }
}

/// The `[sweep]` axes in file order (alphabetical), each expanded and every
/// value checked as a parameter (errors name `sweep.KEY`).
pub(super) fn axes(sweep: &toml::Table) -> Result<Vec<(String, Vec<toml::Value>)>> {
    // Sweep axes.
    let mut axes: Vec<(String, Vec<toml::Value>)> = Vec::new();
    for (k, v) in sweep {
        let vals = expand_axis(k, v)?;
        let mut probe = toml::Table::new();
        for x in &vals {
            probe.insert(k.clone(), x.clone());
            Params::from_table(&probe, &format!("sweep.{k}"))?;
        }
        axes.push((k.clone(), vals));
    }
    Ok(axes)
}

/// The `[[case]]` groups as (label, overrides); one unnamed empty case
/// when the file has none. A key may not be both a case's and swept.
pub(super) fn cases(
    case: &[toml::Table],
    sweep: &toml::Table,
) -> Result<Vec<(String, toml::Table)>> {
    // Cases.
    let mut cases: Vec<(String, toml::Table)> = Vec::new();
    for (i, c) in case.iter().enumerate() {
        let mut c = c.clone();
        let label = match c.remove("label") {
            Some(toml::Value::String(s)) => s,
            Some(other) => {
                return Err(Error::invalid(
                    format!("case[{i}].label"),
                    other,
                    "must be a string",
                ))
            }
            None => format!("case{i}"),
        };
        let mut params = c.clone();
        if let Some(v) = params.remove("variability") {
            super::variability::case_spec(&v, &format!("case[{i}].variability"))?;
        }
        Params::from_table(&params, &format!("case[{i}] ({label})"))?;
        for k in c.keys() {
            if sweep.contains_key(k) {
                return Err(Error::invalid(
                    format!("case[{i}].{k}"),
                    &c[k],
                    "is also swept in [sweep]; set it in one place",
                ));
            }
        }
        cases.push((label, c));
    }
    if cases.is_empty() {
        cases.push((String::new(), toml::Table::new()));
    }
    Ok(cases)
}

/// The number of scenarios `cases` × `axes` expand to, at most [`MAX_SCENARIOS`].
pub(super) fn count(axes: &[(String, Vec<toml::Value>)], cases: usize) -> Result<usize> {
    let total = axes
        .iter()
        .map(|(_, v)| v.len())
        .try_fold(cases, |a, n| a.checked_mul(n))
        .unwrap_or(usize::MAX);
    if total > MAX_SCENARIOS {
        return Err(Error::invalid(
            "sweep",
            total,
            format!("expands to too many scenarios (at most {MAX_SCENARIOS})"),
        ));
    }
    Ok(total)
}

/// One point of the expansion: a case crossed with one value of every axis.
pub(super) struct Point<'a> {
    /// The case's label and overrides.
    pub case: &'a (String, toml::Table),
    /// `[base]`, then the case, then the swept values.
    pub table: toml::Table,
    /// Swept values, by key, printed as in the file.
    pub swept: Vec<(String, String)>,
    /// Swept values as numbers where they are numeric (for heatmaps).
    pub swept_num: Vec<Option<f64>>,
}

/// Every point of the expansion in scenario order: cases slowest, then the
/// Cartesian product of the axes, the last axis varying fastest.
pub(super) fn points<'a>(
    base: &toml::Table,
    cases: &'a [(String, toml::Table)],
    axes: &[(String, Vec<toml::Value>)],
) -> Vec<Point<'a>> {
    // Index tuples of the Cartesian product, the last axis varying fastest.
    let mut tuples: Vec<Vec<usize>> = vec![Vec::new()];
    for (_, vals) in axes {
        tuples = tuples
            .into_iter()
            .flat_map(|t| {
                (0..vals.len()).map(move |i| {
                    let mut t = t.clone();
                    t.push(i);
                    t
                })
            })
            .collect();
    }
    let mut points = Vec::new();
    for case in cases {
        for idx in &tuples {
            let mut table = base.clone();
            for (k, v) in &case.1 {
                table.insert(k.clone(), v.clone());
            }
            let mut swept = Vec::new();
            let mut swept_num = Vec::new();
            for (a, (k, vals)) in axes.iter().enumerate() {
                let v = &vals[idx[a]];
                table.insert(k.clone(), v.clone());
                swept.push((k.clone(), print_value(v)));
                swept_num.push(match v {
                    toml::Value::Float(f) => Some(*f),
                    toml::Value::Integer(i) => Some(*i as f64),
                    toml::Value::String(s) => s.parse::<f64>().ok(),
                    _ => None,
                });
            }
            points.push(Point {
                case,
                table,
                swept,
                swept_num,
            });
        }
    }
    points
}
