//! Observers: what happens to the values after each tick.
//!
//! * [`CsvObserver`] streams a CSV file: `# key: value` header lines (system hash, every
//!   parameter value, seeds, FMU GUIDs, drape version, …), the column line `time,<component>.<variable>,…`,
//!   one row per recorded tick (the state after initialization at `t_0`, then one row per
//!   completed tick) through a 64 KiB buffer (flushed when full and at the end, not per row:
//!   `flush_every` opts in), and a final `# status: …` line saying how the run ended.
//!   Reals are written by [`RealFormat`]: exact (they parse back bit for bit) and short.
//! * [`MemoryObserver`] keeps the columns in memory ([`Recording`]) for tests and post-processing.

use crate::buffers::Buffers;
pub use crate::format::{fmt_real, RealFormat};
use crate::slave::Space;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One observable value: `<component>.<variable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub name: String,
    pub component: usize,
    pub space: Space,
    pub slot: usize,
    pub unit: Option<String>,
}

/// The values at one recorded tick.
pub struct Sample<'a> {
    pub(crate) outputs: &'a [Buffers],
}

/// One value of a sample, borrowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SampleValue<'a> {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'a str),
}

impl<'a> Sample<'a> {
    pub fn value(&self, c: &Column) -> SampleValue<'a> {
        let b = &self.outputs[c.component];
        match c.space {
            Space::Real => SampleValue::Real(b.real[c.slot]),
            Space::Integer => SampleValue::Integer(b.int[c.slot]),
            Space::Boolean => SampleValue::Boolean(b.bool[c.slot]),
            Space::String => SampleValue::String(&b.str[c.slot]),
        }
    }

    /// The value as f64 (Integer and Boolean converted; NaN for Strings).
    pub fn real(&self, c: &Column) -> f64 {
        match self.value(c) {
            SampleValue::Real(x) => x,
            SampleValue::Integer(i) => f64::from(i),
            SampleValue::Boolean(b) => f64::from(u8::from(b)),
            SampleValue::String(_) => f64::NAN,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// All ticks completed.
    Completed { ticks: u64 },
    /// Stopped by an error after `ticks` completed ticks.
    Failed { ticks: u64, message: String },
    /// Ended cleanly after `ticks` completed ticks because `component` asked to end the
    /// simulation (fmi2Terminated) in the step from `time`, the time of the last row.
    Terminated {
        ticks: u64,
        component: String,
        time: f64,
    },
}

impl Outcome {
    /// The `# status: …` line that ends a result CSV (one line, no newline).
    pub fn status_line(&self) -> String {
        match self {
            Outcome::Completed { ticks } => format!("# status: completed ({ticks} steps)"),
            Outcome::Terminated {
                component, time, ..
            } => format!("# status: terminated by {component} at t = {time}"),
            Outcome::Failed { ticks, message } => {
                format!(
                    "# status: failed after {ticks} completed steps: {}",
                    one_line(message)
                )
            }
        }
    }

    pub fn ticks(&self) -> u64 {
        match self {
            Outcome::Completed { ticks }
            | Outcome::Failed { ticks, .. }
            | Outcome::Terminated { ticks, .. } => *ticks,
        }
    }
    pub fn is_completed(&self) -> bool {
        matches!(self, Outcome::Completed { .. })
    }
    /// Completed, or ended by a component's termination request: not a failure.
    pub fn is_success(&self) -> bool {
        !matches!(self, Outcome::Failed { .. })
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ObserverError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// SIGINT/SIGTERM/SIGHUP arrived ([`crate::output::Interrupt`]).
    #[error("interrupted by {0}")]
    Interrupted(&'static str),
    #[error("unknown column {0:?} selected (columns are <component>.<variable> of outputs)")]
    UnknownColumn(String),
}

/// Receives the columns once, then one sample per recorded tick, then the outcome.
pub trait Observer {
    /// Called before [`Observer::start`] with the number of rows the run will record if it
    /// completes (a hint for reserving memory; the default ignores it).
    fn expect_rows(&mut self, _rows: u64) {}
    fn start(&mut self, columns: &[Column]) -> Result<(), ObserverError>;
    fn record(&mut self, tick: u64, time: f64, sample: &Sample<'_>) -> Result<(), ObserverError>;
    fn finish(&mut self, outcome: &Outcome) -> Result<(), ObserverError>;
}

/// Resolves a selection of column names (empty = all).
fn select(columns: &[Column], selection: &[String]) -> Result<Vec<Column>, ObserverError> {
    if selection.is_empty() {
        return Ok(columns.to_vec());
    }
    selection
        .iter()
        .map(|name| {
            columns
                .iter()
                .find(|c| &c.name == name)
                .cloned()
                .ok_or_else(|| ObserverError::UnknownColumn(name.clone()))
        })
        .collect()
}

/// Streams results to a CSV file. See the module documentation for the format.
pub struct CsvObserver {
    path: PathBuf,
    out: std::io::BufWriter<Box<dyn Write + Send>>,
    header: Vec<(String, String)>,
    selection: Vec<String>,
    columns: Vec<Column>,
    flush_every: u64,
    rows: u64,
    real: RealFormat,
}

impl CsvObserver {
    /// Creates (truncates) `path`. `header` becomes `# key: value` lines.
    pub fn create(
        path: &Path,
        header: Vec<(String, String)>,
    ) -> Result<CsvObserver, ObserverError> {
        let f = std::fs::File::create(path).map_err(|source| ObserverError::Io {
            path: path.to_owned(),
            source,
        })?;
        Ok(Self::from_writer(path, Box::new(f), header))
    }

    /// Writes to any writer (`path` is used in messages only).
    pub fn from_writer(
        path: &Path,
        w: Box<dyn Write + Send>,
        header: Vec<(String, String)>,
    ) -> CsvObserver {
        CsvObserver {
            path: path.to_owned(),
            out: std::io::BufWriter::with_capacity(64 * 1024, w),
            header,
            selection: Vec::new(),
            columns: Vec::new(),
            flush_every: u64::MAX,
            rows: 0,
            real: RealFormat::default(),
        }
    }

    /// Records only these columns (default: all outputs).
    pub fn select(mut self, columns: Vec<String>) -> Self {
        self.selection = columns;
        self
    }

    /// Flush every `n` rows (default: never per row; the buffer reaches the OS when full and
    /// at [`Observer::finish`], which the master calls on every exit path with the status line).
    pub fn flush_every(mut self, n: u64) -> Self {
        self.flush_every = n.max(1);
        self
    }

    fn io(&self, source: std::io::Error) -> ObserverError {
        ObserverError::Io {
            path: self.path.clone(),
            source,
        }
    }
}

/// Header values must stay on one line.
fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

impl Observer for CsvObserver {
    fn start(&mut self, columns: &[Column]) -> Result<(), ObserverError> {
        self.columns = select(columns, &self.selection)?;
        let mut text = String::new();
        for (k, v) in &self.header {
            text.push_str(&format!("# {}: {}\n", one_line(k), one_line(v)));
        }
        text.push_str("time");
        for c in &self.columns {
            text.push(',');
            text.push_str(&crate::format::csv_field(&c.name));
        }
        text.push('\n');
        self.out
            .write_all(text.as_bytes())
            .map_err(|e| self.io(e))?;
        self.out.flush().map_err(|e| self.io(e))
    }

    fn record(&mut self, _tick: u64, time: f64, sample: &Sample<'_>) -> Result<(), ObserverError> {
        let r = (|| -> std::io::Result<()> {
            self.out.write_all(self.real.format(time).as_bytes())?;
            for c in &self.columns {
                match sample.value(c) {
                    SampleValue::Real(x) => {
                        self.out.write_all(b",")?;
                        self.out.write_all(self.real.format(x).as_bytes())?;
                    }
                    SampleValue::Integer(i) => write!(self.out, ",{i}")?,
                    SampleValue::Boolean(b) => write!(self.out, ",{}", u8::from(b))?,
                    SampleValue::String(s) => {
                        self.out.write_all(b",\"")?;
                        self.out.write_all(s.replace('"', "\"\"").as_bytes())?;
                        self.out.write_all(b"\"")?;
                    }
                }
            }
            self.out.write_all(b"\n")?;
            self.rows += 1;
            if self.rows.is_multiple_of(self.flush_every) {
                self.out.flush()?;
            }
            Ok(())
        })();
        r.map_err(|e| self.io(e))
    }

    fn finish(&mut self, outcome: &Outcome) -> Result<(), ObserverError> {
        let line = format!("{}\n", outcome.status_line());
        self.out
            .write_all(line.as_bytes())
            .map_err(|e| self.io(e))?;
        self.out.flush().map_err(|e| self.io(e))
    }
}

/// Results kept in memory, column by column (Integer and Boolean columns as f64; String
/// columns are not kept).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    pub names: Vec<String>,
    pub units: Vec<Option<String>>,
    pub time: Vec<f64>,
    pub values: Vec<Vec<f64>>,
    pub outcome: Option<Outcome>,
}

impl Recording {
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.values[i].as_slice())
    }

    /// Number of recorded rows (t_0 included).
    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
}

/// Keeps selected (default: all non-String) columns in a [`Recording`].
#[derive(Debug, Default)]
pub struct MemoryObserver {
    selection: Vec<String>,
    columns: Vec<Column>,
    /// Rows to reserve per column at start ([`Observer::expect_rows`]).
    expect: usize,
    pub recording: Recording,
}

impl MemoryObserver {
    pub fn new() -> MemoryObserver {
        MemoryObserver::default()
    }

    pub fn select(mut self, columns: Vec<String>) -> Self {
        self.selection = columns;
        self
    }

    pub fn into_recording(self) -> Recording {
        self.recording
    }
}

impl Observer for MemoryObserver {
    fn expect_rows(&mut self, rows: u64) {
        // A hint only: capped so a huge stop time cannot reserve gigabytes up front.
        self.expect = rows.min(1 << 20) as usize;
    }

    fn start(&mut self, columns: &[Column]) -> Result<(), ObserverError> {
        self.columns = select(columns, &self.selection)?
            .into_iter()
            .filter(|c| c.space != Space::String)
            .collect();
        self.recording = Recording {
            names: self.columns.iter().map(|c| c.name.clone()).collect(),
            units: self.columns.iter().map(|c| c.unit.clone()).collect(),
            time: Vec::with_capacity(self.expect),
            values: (0..self.columns.len())
                .map(|_| Vec::with_capacity(self.expect))
                .collect(),
            ..Recording::default()
        };
        Ok(())
    }

    fn record(&mut self, _tick: u64, time: f64, sample: &Sample<'_>) -> Result<(), ObserverError> {
        self.recording.time.push(time);
        for (c, v) in self.columns.iter().zip(self.recording.values.iter_mut()) {
            v.push(sample.real(c));
        }
        Ok(())
    }

    fn finish(&mut self, outcome: &Outcome) -> Result<(), ObserverError> {
        self.recording.outcome = Some(outcome.clone());
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_round_trip_exactly_and_stay_short() {
        let cases: &[(f64, &str)] = &[
            (2.2e-308, "2.2e-308"),
            (f64::from_bits(1), "5e-324"),
            (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
            (1e300, "1e300"),
            (-1.7976931348623157e308, "-1.7976931348623157e308"),
            (-0.0, "-0"),
            (0.0, "0"),
            (0.1, "0.1"),
            (1.0, "1"),
            (-9.81, "-9.81"),
            (100.0, "100"),
            (1000.0, "1e3"),
            (1234.5678, "1234.5678"),
            (0.001, "1e-3"),
            (0.05, "0.05"),
            (0.0001, "1e-4"),
            (1.0 / 3.0, "0.3333333333333333"),
            (12345678901234567e3, "12345678901234567000"),
            (1.2345678901234566e25, "1.2345678901234566e25"),
            (f64::INFINITY, "inf"),
        ];
        let mut f = RealFormat::default();
        for &(x, text) in cases {
            let s = f.format(x).to_owned();
            assert_eq!(s, text, "{x:e}");
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{s}");
            // never longer than either of Rust's shortest round-trip forms
            assert!(s.len() <= format!("{x}").len() && s.len() <= format!("{x:e}").len());
        }
        assert!(f.format(f64::NAN).parse::<f64>().unwrap().is_nan());
        // a pseudo-random sweep over bit patterns, subnormals and huge values included
        let mut bits = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..100_000 {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            let x = f64::from_bits(bits);
            if x.is_nan() {
                continue;
            }
            let s = f.format(x);
            assert!(s.len() <= 24, "{s}");
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
    }
}
