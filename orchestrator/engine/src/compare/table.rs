//! Reading a result CSV for comparison: drape's (`# key: value` header lines, a column line
//! `time,<component>.<variable>,…`, a final `# status: …`) or a plain one such as fmpy's
//! `write_csv` (quoted names, no comments). The time column is the one named `time`
//! (any case), else the first. Booleans written as `true`/`false` read as 1/0; a column
//! with any other non-number (a String variable) is kept as non-numeric and only an error
//! when it is selected for comparison.
//!
//! Refused when read (they would let a comparison pass that should not): a file that is not
//! regular (a FIFO, `/dev/zero`) or above [`MAX_CSV_BYTES`], duplicate column names, two
//! columns called `time`, times that decrease or repeat, and rows after the `# status:`
//! line. A drape result (one with a `# drape_version:` line) is complete only if it ends
//! with `# status: completed (N steps)` holding N + 1 rows, or `# status: terminated …`;
//! see [`Table::incomplete`].

use std::path::{Path, PathBuf};

use super::CompareError;

/// The largest CSV `drape compare` and `drape regress` read (the whole file is held in
/// memory, then its columns).
pub const MAX_CSV_BYTES: u64 = 1 << 30;

/// One CSV, column by column.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub path: PathBuf,
    /// `# key: value` lines in file order (other comment lines are dropped).
    pub meta: Vec<(String, String)>,
    /// Name of the time column.
    pub time_name: String,
    /// Strictly increasing.
    pub time: Vec<f64>,
    /// Every other column, in file order; no two alike.
    pub names: Vec<String>,
    /// `Err((line, text))`: the first value that is not a number.
    pub columns: Vec<Result<Vec<f64>, (u64, String)>>,
    /// The text after `# status:` of the file's last line, if it is one.
    pub status: Option<String>,
    /// The file has drape's `# drape_version:` header line (so it must end with a status).
    pub drape: bool,
}

/// How a run recorded in a CSV ended, from its `# status:` line.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// `completed (N steps)`; `None` when the count is not given.
    Completed(Option<u64>),
    /// `terminated by <component> at t = …`: ended by an FMU's request, not a failure.
    Terminated,
    /// `failed …`, or any other text.
    Failed(String),
    /// No status line.
    Missing,
}

fn number(text: &str) -> Option<f64> {
    match text {
        "true" | "True" | "TRUE" => Some(1.0),
        "false" | "False" | "FALSE" => Some(0.0),
        _ => text.parse().ok(),
    }
}

impl Table {
    /// Reads `path` whole through the bounded reader (a FIFO, a device or a file above
    /// [`MAX_CSV_BYTES`] is refused before it is opened).
    pub fn read(path: &Path) -> Result<Table, CompareError> {
        let text = crate::output::read_text_bounded(path, MAX_CSV_BYTES, "a result CSV")?;
        Self::parse(path, &text)
    }

    /// Parses CSV text (`path` is used in messages only).
    pub fn parse(path: &Path, text: &str) -> Result<Table, CompareError> {
        let mut meta = Vec::new();
        let mut drape = false;
        // The status line and whether anything but blank lines follows it.
        let mut status: Option<(u64, String)> = None;
        let mut after_status: Option<u64> = None;
        for (k, line) in text.lines().enumerate() {
            let line_no = k as u64 + 1;
            if line.trim().is_empty() {
                continue;
            }
            if status.is_some() {
                after_status.get_or_insert(line_no);
            }
            if let Some(c) = line.trim_start().strip_prefix('#') {
                if let Some((k, v)) = c.split_once(':') {
                    let (k, v) = (k.trim(), v.trim());
                    if k == "drape_version" {
                        drape = true;
                    }
                    if k == "status" {
                        status = Some((line_no, v.to_string()));
                        after_status = None;
                    }
                    meta.push((k.to_string(), v.to_string()));
                }
            }
        }
        if let (Some(line), Some((_, st))) = (after_status, &status) {
            // Only the last status line ends a file; one followed by rows is not the end.
            return Err(CompareError::AfterStatus {
                path: path.to_path_buf(),
                line,
                status: st.clone(),
            });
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
        for (k, h) in headers.iter().enumerate() {
            if let Some(j) = headers[..k].iter().position(|x| x == h) {
                return Err(CompareError::DuplicateColumn {
                    path: path.to_path_buf(),
                    column: h.clone(),
                    first: j + 1,
                    second: k + 1,
                });
            }
        }
        let times: Vec<usize> = (0..headers.len())
            .filter(|&k| headers[k].eq_ignore_ascii_case("time"))
            .collect();
        if times.len() > 1 {
            return Err(CompareError::DuplicateColumn {
                path: path.to_path_buf(),
                column: format!("{} / {}", headers[times[0]], headers[times[1]]),
                first: times[0] + 1,
                second: times[1] + 1,
            });
        }
        let ti = times.first().copied().unwrap_or(0);
        let mut time: Vec<f64> = Vec::new();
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
                if t == prev {
                    // Two rows at one time: which one a comparison looks at would decide
                    // whether the other is seen at all.
                    return Err(CompareError::DuplicateTime {
                        path: path.to_path_buf(),
                        line,
                        time: t,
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
            status: status.map(|(_, s)| s),
            drape,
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

    /// How the recorded run ended.
    pub fn run_status(&self) -> RunStatus {
        let Some(s) = &self.status else {
            return RunStatus::Missing;
        };
        if let Some(rest) = s.strip_prefix("completed") {
            let n = rest
                .trim()
                .strip_prefix('(')
                .and_then(|r| r.strip_suffix("steps)"))
                .and_then(|r| r.trim().parse::<u64>().ok());
            return match (rest.trim().is_empty(), n) {
                (true, _) => RunStatus::Completed(None),
                (false, Some(n)) => RunStatus::Completed(Some(n)),
                (false, None) => RunStatus::Failed(s.clone()),
            };
        }
        if s.starts_with("terminated by ") {
            return RunStatus::Terminated;
        }
        RunStatus::Failed(s.clone())
    }

    /// Why this file does not hold a complete run, if it does not: a status other than
    /// completed or terminated; a drape result (`# drape_version:`) without a status line
    /// (cut short, or still being written); `completed (N steps)` over other than N + 1
    /// rows. A plain CSV (no `# drape_version:`, e.g. fmpy's) without a status line is
    /// taken as complete: nothing in it says otherwise. The first element says whether
    /// `--allow-partial` may accept it (a count that contradicts the rows is never
    /// accepted).
    pub fn incomplete(&self) -> Option<(bool, String)> {
        match self.run_status() {
            RunStatus::Completed(Some(n)) if n.checked_add(1) != Some(self.time.len() as u64) => {
                Some((
                    false,
                    format!(
                        "its status line says {n} steps ({} rows) but it holds {} rows",
                        n.saturating_add(1),
                        self.time.len()
                    ),
                ))
            }
            RunStatus::Completed(_) | RunStatus::Terminated => None,
            RunStatus::Failed(s) => Some((true, format!("its run did not complete: \"# status: {s}\""))),
            RunStatus::Missing if self.drape => Some((
                true,
                "it is a drape result (`# drape_version:`) without a `# status:` line: cut short or still being written".into(),
            )),
            RunStatus::Missing => None,
        }
    }

    /// The rows up to time `t` (inclusive): the part of this file a partial file covers.
    pub fn until(&self, t: f64) -> Table {
        let n = self.time.partition_point(|&x| x <= t).max(1);
        Table {
            time: self.time[..n].to_vec(),
            columns: self
                .columns
                .iter()
                .map(|c| c.as_ref().map(|v| v[..n].to_vec()).map_err(Clone::clone))
                .collect(),
            ..self.clone()
        }
    }
}
