//! Reading a result CSV for comparison: drape's (`# key: value` header lines, a column line
//! `time,<component>.<variable>,…`, a final `# status: …`) or a plain one such as fmpy's
//! `write_csv` (quoted names, no comments). The time column is the one named `time`
//! (any case), else the first. Booleans written as `true`/`false` read as 1/0; a column
//! with any other non-number (a String variable) is kept as non-numeric and only an error
//! when it is selected for comparison.

use std::path::{Path, PathBuf};

use super::CompareError;

/// One CSV, column by column.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub path: PathBuf,
    /// `# key: value` lines in file order (other comment lines are dropped).
    pub meta: Vec<(String, String)>,
    /// Name of the time column.
    pub time_name: String,
    pub time: Vec<f64>,
    /// Every other column, in file order.
    pub names: Vec<String>,
    /// `Err((line, text))`: the first value that is not a number.
    pub columns: Vec<Result<Vec<f64>, (u64, String)>>,
}

fn number(text: &str) -> Option<f64> {
    match text {
        "true" | "True" | "TRUE" => Some(1.0),
        "false" | "False" | "FALSE" => Some(0.0),
        _ => text.parse().ok(),
    }
}

impl Table {
    /// Reads `path` whole.
    pub fn read(path: &Path) -> Result<Table, CompareError> {
        let text = std::fs::read_to_string(path).map_err(|source| CompareError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(path, &text)
    }

    /// Parses CSV text (`path` is used in messages only).
    pub fn parse(path: &Path, text: &str) -> Result<Table, CompareError> {
        let mut meta = Vec::new();
        for line in text.lines() {
            if let Some(c) = line.trim_start().strip_prefix('#') {
                if let Some((k, v)) = c.split_once(':') {
                    meta.push((k.trim().to_string(), v.trim().to_string()));
                }
            }
        }
        let csv_err = |source| CompareError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .has_headers(true)
            .from_reader(text.as_bytes());
        let headers: Vec<String> = rdr
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(str::to_string)
            .collect();
        if headers.is_empty() || headers.iter().all(String::is_empty) {
            return Err(CompareError::Empty {
                path: path.to_path_buf(),
            });
        }
        let ti = headers
            .iter()
            .position(|h| h.eq_ignore_ascii_case("time"))
            .unwrap_or(0);
        let mut time = Vec::new();
        let mut cols: Vec<Result<Vec<f64>, (u64, String)>> = vec![Ok(Vec::new()); headers.len()];
        let mut record = csv::StringRecord::new();
        while rdr.read_record(&mut record).map_err(csv_err)? {
            let line = record.position().map_or(0, |p| p.line());
            let t_text = record.get(ti).unwrap_or("");
            let t =
                number(t_text)
                    .filter(|t| t.is_finite())
                    .ok_or_else(|| CompareError::Parse {
                        path: path.to_path_buf(),
                        line,
                        column: headers[ti].clone(),
                        text: t_text.to_string(),
                    })?;
            if let Some(&prev) = time.last() {
                if t < prev {
                    return Err(CompareError::TimeOrder {
                        path: path.to_path_buf(),
                        line,
                        time: t,
                        previous: prev,
                    });
                }
            }
            time.push(t);
            for (k, col) in cols.iter_mut().enumerate() {
                if k == ti {
                    continue;
                }
                if let Ok(v) = col {
                    let text = record.get(k).unwrap_or("");
                    match number(text) {
                        Some(x) => v.push(x),
                        None => *col = Err((line, text.to_string())),
                    }
                }
            }
        }
        if time.is_empty() {
            return Err(CompareError::Empty {
                path: path.to_path_buf(),
            });
        }
        let time_name = headers[ti].clone();
        let (names, columns) = headers
            .into_iter()
            .zip(cols)
            .enumerate()
            .filter(|(k, _)| *k != ti)
            .map(|(_, nc)| nc)
            .unzip();
        Ok(Table {
            path: path.to_path_buf(),
            meta,
            time_name,
            time,
            names,
            columns,
        })
    }

    /// A numeric column by name.
    pub fn column(&self, name: &str) -> Result<&[f64], CompareError> {
        let k = self.names.iter().position(|n| n == name).ok_or_else(|| {
            CompareError::MissingColumn {
                path: self.path.clone(),
                column: name.to_string(),
                available: self.names.join(", "),
            }
        })?;
        match &self.columns[k] {
            Ok(v) => Ok(v),
            Err((line, text)) => Err(CompareError::NonNumeric {
                path: self.path.clone(),
                column: name.to_string(),
                line: *line,
                text: text.clone(),
            }),
        }
    }

    /// Names of the numeric columns.
    pub fn numeric_names(&self) -> Vec<&str> {
        self.names
            .iter()
            .zip(&self.columns)
            .filter(|(_, c)| c.is_ok())
            .map(|(n, _)| n.as_str())
            .collect()
    }

    /// The first `# key: value` with this key.
    pub fn meta(&self, key: &str) -> Option<&str> {
        self.meta
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}
