//! CSV tables with a header row, as read by `driveby cwt --input` and by road
//! profiles from file: named numeric columns, errors that give the line and
//! column. Quoted fields holding commas are not supported.

use crate::error::{Error, Result};

/// Signals read from a CSV file: column names and samples.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvColumns {
    /// The selected column names, in output order.
    pub names: Vec<String>,
    /// One vector of samples per selected column.
    pub columns: Vec<Vec<f64>>,
}

/// Reads the selected columns (all when `select` is empty) of a CSV text
/// with a header row. `source` names the file in error messages, which give
/// the line (1-based) and the column. Non-finite values, ragged rows, unknown
/// columns and a file without data rows are [`Error::Input`].
pub fn parse_csv(text: &str, source: &str, select: &[String]) -> Result<CsvColumns> {
    // A UTF-8 byte-order mark (as spreadsheet programs write) is not part of the first name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(Error::Input(format!(
            "{source}: empty file (expected a header row)"
        )));
    };
    let header: Vec<String> = header
        .split(',')
        .map(|h| h.trim().trim_matches('"').to_string())
        .collect();
    let picked: Vec<usize> = if select.is_empty() {
        (0..header.len()).collect()
    } else {
        select
            .iter()
            .map(|name| {
                header.iter().position(|h| h == name).ok_or_else(|| {
                    Error::invalid(
                        "--column",
                        name,
                        format!(
                            "{source}: unknown column '{name}' (columns: {})",
                            header.join(", ")
                        ),
                    )
                })
            })
            .collect::<Result<_>>()?
    };
    let mut columns = vec![Vec::new(); picked.len()];
    for (idx, line) in lines {
        let lineno = idx + 1;
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != header.len() {
            return Err(Error::Input(format!(
                "{source}:{lineno}: expected {} fields, found {}",
                header.len(),
                fields.len()
            )));
        }
        for (col, &c) in columns.iter_mut().zip(&picked) {
            let raw = fields[c].trim();
            let v: f64 = raw.parse().map_err(|_| {
                Error::Input(format!(
                    "{source}:{lineno}: column {} '{}': '{raw}' is not a number",
                    c + 1,
                    header[c]
                ))
            })?;
            if !v.is_finite() {
                return Err(Error::Input(format!(
                    "{source}:{lineno}: column {} '{}': {raw} is not a finite number",
                    c + 1,
                    header[c]
                )));
            }
            col.push(v);
        }
    }
    if columns.first().is_none_or(|c| c.is_empty()) {
        return Err(Error::Input(format!(
            "{source}: no data rows (empty signal)"
        )));
    }
    Ok(CsvColumns {
        names: picked.iter().map(|&c| header[c].clone()).collect(),
        columns,
    })
}

/// A CSV number: the shortest round-trip text, empty for NaN or ±∞.
pub fn fmt(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// A CSV field, quoted where it holds a comma, quote or newline.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_selected_columns() {
        let c = parse_csv(
            "t, a ,\"b\"\n0,1,2\n1,3,4\n\n",
            "x.csv",
            &["b".into(), "a".into()],
        )
        .unwrap();
        assert_eq!(c.names, vec!["b", "a"]);
        assert_eq!(c.columns, vec![vec![2.0, 4.0], vec![1.0, 3.0]]);
    }

    #[test]
    fn a_byte_order_mark_is_not_part_of_the_header() {
        let c = parse_csv("\u{feff}a,b\n1,2\n", "x.csv", &["a".into()]).unwrap();
        assert_eq!(c.columns, vec![vec![1.0]]);
    }

    #[test]
    fn csv_errors_name_line_and_column() {
        let e = parse_csv("a,b\n1,2\n3,x\n", "f.csv", &[]).unwrap_err();
        assert_eq!(e.to_string(), "f.csv:3: column 2 'b': 'x' is not a number");
        let e = parse_csv("a,b\n1,2\n3\n", "f.csv", &[]).unwrap_err();
        assert!(e.to_string().starts_with("f.csv:3: expected 2 fields"));
        let e = parse_csv("a,b\n1,NaN\n", "f.csv", &[]).unwrap_err();
        assert!(e.to_string().contains("not a finite number"));
        let e = parse_csv("a,b\n", "f.csv", &[]).unwrap_err();
        assert!(e.to_string().contains("empty signal"));
        let e = parse_csv("a,b\n1,2\n", "f.csv", &["c".into()]).unwrap_err();
        assert!(e.to_string().contains("unknown column 'c'"));
    }
}
