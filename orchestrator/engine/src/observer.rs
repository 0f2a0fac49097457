//! Observers: what happens to the values after each tick.
//!
//! * [`CsvObserver`] streams a CSV file: `# key: value` header lines (system hash, every
//!   parameter value, seeds, FMU GUIDs, drape version, …), the column line `time,<component>.<variable>,…`,
//!   one row per recorded tick (the state after initialization at `t_0`, then one row per
//!   completed tick), formatted and written by a writer thread of its own through a 64 KiB
//!   buffer (flushed when full and at the end, not per row: `flush_every` opts in), and a
//!   final `# status: …` line saying how the run ended.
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
    /// Recorded only when selected by name (an alias, a local or an input asked for with
    /// `--columns`); the default selection is every output.
    pub on_request: bool,
}

/// The values at one recorded tick.
pub struct Sample<'a> {
    pub(crate) outputs: &'a [Buffers],
}

/// One value of a sample, borrowed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SampleValue<'a> {
    Real(f64),
    Integer(i64),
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
            SampleValue::Integer(i) => i as f64,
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
    /// A column the model has but drape cannot record yet (an FMI 3.0 array, Binary, Clock).
    #[error("column {name:?} cannot be recorded: {why}")]
    UnsupportedColumn { name: String, why: String },
}

/// Receives the columns once, then one sample per recorded tick, then the outcome.
pub trait Observer {
    /// Called before [`Observer::start`] with the number of rows the run will record if it
    /// completes (a hint for reserving memory; the default ignores it).
    fn expect_rows(&mut self, _rows: u64) {}
    /// Values that cannot change during the run (parameters, calculated parameters,
    /// constants asked for by name), read once after initialization; called before
    /// [`Observer::start`]. A selection naming one of them is satisfied by this call.
    fn fixed(&mut self, _values: &[(String, crate::slave::Value)]) {}
    fn start(&mut self, columns: &[Column]) -> Result<(), ObserverError>;
    fn record(&mut self, tick: u64, time: f64, sample: &Sample<'_>) -> Result<(), ObserverError>;
    fn finish(&mut self, outcome: &Outcome) -> Result<(), ObserverError>;
}

/// The values of `values` that `selection` names, in the master's order.
fn selected_fixed(
    values: &[(String, crate::slave::Value)],
    selection: &[String],
) -> Vec<(String, crate::slave::Value)> {
    values
        .iter()
        .filter(|(n, _)| selection.contains(n))
        .cloned()
        .collect()
}

/// Resolves a selection of column names (empty = every column not recorded on request only);
/// names of `fixed` values are left to the header.
fn select(
    columns: &[Column],
    selection: &[String],
    fixed: &[(String, crate::slave::Value)],
) -> Result<Vec<Column>, ObserverError> {
    if selection.is_empty() {
        return Ok(columns.iter().filter(|c| !c.on_request).cloned().collect());
    }
    selection
        .iter()
        .filter(|name| !fixed.iter().any(|(n, _)| n == *name))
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
///
/// The master's thread only copies each row's values into a batch; a writer thread of this
/// observer formats the batches and writes them, so a run's stepping and its text output
/// overlap (bench section 9). At most [`CsvObserver::QUEUED`] batches wait, so memory stays
/// bounded and a slow disk slows the run instead of filling memory. A write error stops the
/// writer; the next row or [`Observer::finish`] returns it.
pub struct CsvObserver {
    path: PathBuf,
    header: Vec<(String, String)>,
    selection: Vec<String>,
    columns: Vec<Column>,
    /// The selected values read once after initialization ([`Observer::fixed`]).
    fixed: Vec<(String, crate::slave::Value)>,
    flush_every: u64,
    /// Rows per batch handed to the writer.
    batch_rows: usize,
    /// Rows not yet handed over, `columns` + 1 cells each.
    batch: Vec<Cell>,
    state: WriterState,
}

/// One recorded value, owned, on its way to the writer thread.
enum Cell {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    String(Box<str>),
}

enum Message {
    /// Rows of cells, `columns` + 1 (time) per row.
    Rows(Vec<Cell>),
    /// Text as it is (the header; the status line), then a flush.
    Text(Vec<u8>),
}

/// What formats and writes: the buffered file and the real formatter.
struct Writer {
    out: std::io::BufWriter<Box<dyn Write + Send>>,
    real: RealFormat,
    width: usize,
    flush_every: u64,
    rows: u64,
}

impl Writer {
    fn rows(&mut self, cells: &[Cell]) -> std::io::Result<()> {
        for row in cells.chunks(self.width) {
            for (i, c) in row.iter().enumerate() {
                if i > 0 {
                    self.out.write_all(b",")?;
                }
                match c {
                    Cell::Real(x) => self.out.write_all(self.real.format_bytes(*x))?,
                    Cell::Integer(v) => write!(self.out, "{v}")?,
                    Cell::Boolean(b) => self.out.write_all(if *b { b"1" } else { b"0" })?,
                    Cell::String(s) => {
                        self.out.write_all(b"\"")?;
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
        }
        Ok(())
    }

    fn text(&mut self, text: &[u8]) -> std::io::Result<()> {
        self.out.write_all(text)?;
        self.out.flush()
    }

    /// The writer thread: batches in, emptied batches back for reuse, the first error out.
    fn serve(
        mut self,
        rx: std::sync::mpsc::Receiver<Message>,
        free: std::sync::mpsc::Sender<Vec<Cell>>,
    ) -> std::io::Result<()> {
        for m in rx {
            match m {
                Message::Rows(mut cells) => {
                    self.rows(&cells)?;
                    cells.clear();
                    // The observer may be gone (it then drops the batch itself).
                    let _ = free.send(cells);
                }
                Message::Text(t) => self.text(&t)?,
            }
        }
        self.out.flush()
    }
}

enum WriterState {
    /// Before `start`: the file, not yet handed to a thread.
    Idle(Box<dyn Write + Send>),
    Running {
        tx: std::sync::mpsc::SyncSender<Message>,
        free: std::sync::mpsc::Receiver<Vec<Cell>>,
        thread: std::thread::JoinHandle<std::io::Result<()>>,
    },
    /// Finished, or the writer stopped on an error (already reported).
    Done,
}

impl CsvObserver {
    /// Batches waiting for the writer thread at most.
    pub const QUEUED: usize = 4;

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
            header,
            selection: Vec::new(),
            columns: Vec::new(),
            fixed: Vec::new(),
            flush_every: u64::MAX,
            batch_rows: 64,
            batch: Vec::new(),
            state: WriterState::Idle(w),
        }
    }

    /// Records only these columns (default: all outputs).
    pub fn select(mut self, columns: Vec<String>) -> Self {
        self.selection = columns;
        self
    }

    /// Flush every `n` rows (default: never per row; the buffer reaches the OS when full and
    /// at [`Observer::finish`], which the master calls on every exit path with the status line).
    /// A row reaches the writer thread with its batch: every `n` rows when `n` is smaller.
    pub fn flush_every(mut self, n: u64) -> Self {
        self.flush_every = n.max(1);
        self.batch_rows = self.batch_rows.min(self.flush_every as usize);
        self
    }

    fn io(&self, source: std::io::Error) -> ObserverError {
        ObserverError::Io {
            path: self.path.clone(),
            source,
        }
    }

    /// Hands a message to the writer thread; if it stopped, its error.
    fn send(&mut self, m: Message) -> Result<(), ObserverError> {
        let WriterState::Running { tx, .. } = &self.state else {
            return Err(self.io(std::io::Error::other("the CSV writer is not running")));
        };
        if tx.send(m).is_ok() {
            return Ok(());
        }
        // The writer returned: with its first error.
        Err(match self.stop() {
            Err(e) => e,
            Ok(()) => self.io(std::io::Error::other("the CSV writer stopped")),
        })
    }

    /// Sends the batch so far (if any rows) and takes an emptied one back.
    fn send_batch(&mut self) -> Result<(), ObserverError> {
        if self.batch.is_empty() {
            return Ok(());
        }
        let next = match &self.state {
            WriterState::Running { free, .. } => free.try_recv().ok(),
            _ => None,
        };
        let width = self.columns.len() + 1;
        let next = next.unwrap_or_else(|| Vec::with_capacity(self.batch_rows * width));
        let full = std::mem::replace(&mut self.batch, next);
        self.send(Message::Rows(full))
    }

    /// Ends the writer thread (after what it was sent) and returns its result.
    fn stop(&mut self) -> Result<(), ObserverError> {
        match std::mem::replace(&mut self.state, WriterState::Done) {
            WriterState::Running { tx, thread, .. } => {
                drop(tx);
                match thread.join() {
                    Ok(r) => r.map_err(|e| self.io(e)),
                    Err(_) => Err(self.io(std::io::Error::other("the CSV writer panicked"))),
                }
            }
            _ => Ok(()),
        }
    }
}

impl Drop for CsvObserver {
    /// Without a `finish` (a panic in the run): what was recorded is still written, without
    /// a status line, so the file shows the run did not end.
    fn drop(&mut self) {
        let _ = self.send_batch();
        let _ = self.stop();
    }
}

/// Header values must stay on one line.
fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

impl Observer for CsvObserver {
    fn fixed(&mut self, values: &[(String, crate::slave::Value)]) {
        self.fixed = selected_fixed(values, &self.selection);
    }

    fn start(&mut self, columns: &[Column]) -> Result<(), ObserverError> {
        self.columns = select(columns, &self.selection, &self.fixed)?;
        let mut text = String::new();
        for (k, v) in &self.header {
            text.push_str(&format!("# {}: {}\n", one_line(k), one_line(v)));
        }
        // Selected values that cannot change: once, here, instead of a column.
        for (name, value) in &self.fixed {
            text.push_str(&format!("# value {}: {value}\n", one_line(name)));
        }
        text.push_str("time");
        for c in &self.columns {
            text.push(',');
            text.push_str(&crate::format::csv_field(&c.name));
        }
        text.push('\n');
        let WriterState::Idle(w) = std::mem::replace(&mut self.state, WriterState::Done) else {
            return Err(self.io(std::io::Error::other("CSV observer started twice")));
        };
        let width = self.columns.len() + 1;
        let mut writer = Writer {
            out: std::io::BufWriter::with_capacity(64 * 1024, w),
            real: RealFormat::default(),
            width,
            flush_every: self.flush_every,
            rows: 0,
        };
        // The header is on disk before the first step (also when the thread cannot start).
        writer.text(text.as_bytes()).map_err(|e| self.io(e))?;
        let (tx, rx) = std::sync::mpsc::sync_channel(Self::QUEUED);
        let (free_tx, free) = std::sync::mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("drape-csv".into())
            .spawn(move || writer.serve(rx, free_tx))
            .map_err(|e| self.io(e))?;
        self.batch = Vec::with_capacity(self.batch_rows * width);
        self.state = WriterState::Running { tx, free, thread };
        Ok(())
    }

    fn record(&mut self, _tick: u64, time: f64, sample: &Sample<'_>) -> Result<(), ObserverError> {
        self.batch.push(Cell::Real(time));
        for c in &self.columns {
            self.batch.push(match sample.value(c) {
                SampleValue::Real(x) => Cell::Real(x),
                SampleValue::Integer(i) => Cell::Integer(i),
                SampleValue::Boolean(b) => Cell::Boolean(b),
                SampleValue::String(s) => Cell::String(s.into()),
            });
        }
        if self.batch.len() >= self.batch_rows * (self.columns.len() + 1) {
            self.send_batch()?;
        }
        Ok(())
    }

    fn finish(&mut self, outcome: &Outcome) -> Result<(), ObserverError> {
        let line = format!("{}\n", outcome.status_line()).into_bytes();
        if let WriterState::Idle(w) = &mut self.state {
            // Never started: the status line alone.
            let r = w.write_all(&line).and_then(|()| w.flush());
            self.state = WriterState::Done;
            return r.map_err(|e| self.io(e));
        }
        if matches!(self.state, WriterState::Done) {
            return Ok(());
        }
        self.send_batch()?;
        self.send(Message::Text(line))?;
        self.stop()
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
    /// Selected values that cannot change during the run (parameters, calculated
    /// parameters, constants), read once after initialization.
    pub fixed: Vec<(String, crate::slave::Value)>,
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
    fixed: Vec<(String, crate::slave::Value)>,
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

    fn fixed(&mut self, values: &[(String, crate::slave::Value)]) {
        self.fixed = selected_fixed(values, &self.selection);
    }

    fn start(&mut self, columns: &[Column]) -> Result<(), ObserverError> {
        self.columns = select(columns, &self.selection, &self.fixed)?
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
            fixed: self.fixed.clone(),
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

    /// A writer the test can read after the observer gave it to its thread; it fails once
    /// `fail_after` bytes were written.
    #[derive(Clone)]
    struct Shared {
        bytes: std::sync::Arc<std::sync::Mutex<Vec<u8>>>,
        fail_after: usize,
    }

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let mut b = self
                .bytes
                .lock()
                .map_err(|_| std::io::Error::other("poisoned"))?;
            if b.len() + buf.len() > self.fail_after {
                return Err(std::io::Error::other("disk full (test)"));
            }
            b.extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Shared {
        fn new(fail_after: usize) -> Shared {
            Shared {
                bytes: Default::default(),
                fail_after,
            }
        }
        fn text(&self) -> String {
            String::from_utf8(self.bytes.lock().unwrap().clone()).unwrap()
        }
    }

    /// One component with one output of each space; row `k` holds values made from `k`.
    fn columns_and_rows(rows: usize) -> (Vec<Column>, Vec<Buffers>) {
        let col = |name: &str, space, slot| Column {
            name: name.into(),
            component: 0,
            space,
            slot,
            unit: None,
            on_request: false,
        };
        let columns = vec![
            col("c.x", Space::Real, 0),
            col("c.y", Space::Real, 1),
            col("c.n", Space::Integer, 0),
            col("c.b", Space::Boolean, 0),
            col("c.s", Space::String, 0),
        ];
        let rows = (0..rows)
            .map(|k| Buffers {
                real: vec![k as f64 * 1e-4, -(k as f64) / 3.0],
                int: vec![k as i64 - 7],
                bool: vec![k % 2 == 1],
                str: vec![format!("say \"{k}\", then ,")],
                ..Buffers::default()
            })
            .collect();
        (columns, rows)
    }

    /// The file as the observer must write it: header, column line, rows, status line.
    fn expected(rows: &[Buffers], status: Option<&Outcome>) -> String {
        let mut f = RealFormat::default();
        let mut t = String::from("# k: v\ntime,c.x,c.y,c.n,c.b,c.s\n");
        for (k, b) in rows.iter().enumerate() {
            let s = b.str[0].replace('"', "\"\"");
            t += &format!("{},", f.format(k as f64 * 0.1));
            t += &format!("{},", f.format(b.real[0]));
            t += &format!(
                "{},{},{},\"{s}\"\n",
                f.format(b.real[1]),
                b.int[0],
                u8::from(b.bool[0])
            );
        }
        if let Some(o) = status {
            t += &format!("{}\n", o.status_line());
        }
        t
    }

    fn run_csv(
        csv: &mut CsvObserver,
        columns: &[Column],
        rows: &[Buffers],
    ) -> Result<(), ObserverError> {
        csv.start(columns)?;
        for (k, b) in rows.iter().enumerate() {
            let sample = Sample {
                outputs: std::slice::from_ref(b),
            };
            csv.record(k as u64, k as f64 * 0.1, &sample)?;
        }
        Ok(())
    }

    #[test]
    fn the_writer_thread_writes_every_row_in_order_then_the_status_line() {
        // Fewer rows than a batch, exactly batches, and a remainder; and flushing per row.
        for (n, flush) in [
            (3, None),
            (128, None),
            (1001, None),
            (5, Some(1)),
            (300, Some(7)),
        ] {
            let (columns, rows) = columns_and_rows(n);
            let w = Shared::new(usize::MAX);
            let mut csv = CsvObserver::from_writer(
                Path::new("t.csv"),
                Box::new(w.clone()),
                vec![("k".into(), "v".into())],
            );
            if let Some(f) = flush {
                csv = csv.flush_every(f);
            }
            run_csv(&mut csv, &columns, &rows).unwrap();
            let done = Outcome::Completed {
                ticks: n as u64 - 1,
            };
            csv.finish(&done).unwrap();
            assert_eq!(w.text(), expected(&rows, Some(&done)), "{n} rows");
            // Dropped after finish: nothing more is written.
            drop(csv);
            assert_eq!(w.text(), expected(&rows, Some(&done)));
        }
    }

    #[test]
    fn a_dropped_observer_still_writes_its_rows_without_a_status_line() {
        let (columns, rows) = columns_and_rows(200);
        let w = Shared::new(usize::MAX);
        let mut csv = CsvObserver::from_writer(
            Path::new("t.csv"),
            Box::new(w.clone()),
            vec![("k".into(), "v".into())],
        );
        run_csv(&mut csv, &columns, &rows).unwrap();
        drop(csv);
        assert_eq!(w.text(), expected(&rows, None));
    }

    #[test]
    fn a_write_error_on_the_writer_thread_is_returned_with_the_path() {
        let (columns, rows) = columns_and_rows(5000);
        let w = Shared::new(20_000);
        let mut csv = CsvObserver::from_writer(
            Path::new("full.csv"),
            Box::new(w.clone()),
            vec![("k".into(), "v".into())],
        );
        // The error comes back from a later row (the writer is behind) or from finish.
        let err = match run_csv(&mut csv, &columns, &rows) {
            Err(e) => e,
            Ok(()) => csv
                .finish(&Outcome::Completed { ticks: 4999 })
                .expect_err("finish after a write error"),
        };
        let msg = err.to_string();
        assert!(
            msg.starts_with("full.csv: ") && msg.contains("disk full (test)"),
            "{msg}"
        );
        // A second finish (the master's, after the failed row) neither hangs nor panics.
        let _ = csv.finish(&Outcome::Failed {
            ticks: 1,
            message: msg,
        });
        assert!(w.text().len() <= 20_000);
    }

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
