//! A small reader for result CSVs: a header row of `<component>.<variable>` names, `#`
//! comment lines anywhere, numbers in the columns we need (other columns are ignored).

use std::path::Path;

use super::error::ReduceError;
use super::input::{Channels, ColumnNames};
use super::viga::AttitudeSeries;

/// Owned columns read from a result CSV; [`Columns::channels`] borrows them for the reduction.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Columns {
    pub time: Vec<f64>,
    pub gravimeter: Vec<f64>,
    pub gravimeter_time: Option<Vec<f64>>,
    pub depth: Vec<f64>,
    /// `(pitch, pitch_rate, roll, roll_rate)`, present when requested or found.
    pub attitude: Option<[Vec<f64>; 4]>,
    pub true_anomaly: Option<Vec<f64>>,
    pub x: Option<Vec<f64>>,
}

impl Columns {
    pub fn channels(&self) -> Channels<'_> {
        Channels {
            time: &self.time,
            gravimeter: &self.gravimeter,
            gravimeter_time: self.gravimeter_time.as_deref(),
            depth: &self.depth,
            attitude: self.attitude.as_ref().map(|[p, pr, r, rr]| AttitudeSeries {
                pitch: p,
                pitch_rate: pr,
                roll: r,
                roll_rate: rr,
            }),
            true_anomaly: self.true_anomaly.as_deref(),
            x: self.x.as_deref(),
        }
    }
}

/// Read the columns named in `names`. `time`, `gravimeter` and `depth` are required; the
/// four attitude columns are required when `need_attitude` (and read if all present
/// otherwise); `gravimeter_time`, `true_anomaly` and `x` are read when present.
pub fn read_csv(
    path: &Path,
    names: &ColumnNames,
    need_attitude: bool,
) -> Result<Columns, ReduceError> {
    let file = std::fs::File::open(path).map_err(|source| ReduceError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_csv_from(std::io::BufReader::new(file), path, names, need_attitude)
}

/// [`read_csv`] from any reader (`path` names it in messages). What it returns is
/// rectangular (every column has one value per data row) and finite: NaN, `inf` and
/// numbers that overflow (`1e400`) are refused with their line and column.
pub fn read_csv_from(
    reader: impl std::io::Read,
    path: &Path,
    names: &ColumnNames,
    need_attitude: bool,
) -> Result<Columns, ReduceError> {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .has_headers(true)
        .from_reader(reader);
    let headers = rdr.headers().map_err(|e| csv_error(path, e))?.clone();
    let found = Found::locate(&headers, path, names, need_attitude)?;
    let data = read_rows(&mut rdr, path, &found.wanted(names))?;
    let mut it = data.into_iter();
    let mut next = || it.next().unwrap_or_default();
    let time = next();
    let gravimeter = next();
    let depth = next();
    let attitude = found.attitude.map(|_| [next(), next(), next(), next()]);
    let gravimeter_time = found.gravimeter_time.map(|_| next());
    let true_anomaly = found.true_anomaly.map(|_| next());
    let x = found.x.map(|_| next());
    Ok(Columns {
        time,
        gravimeter,
        gravimeter_time,
        depth,
        attitude,
        true_anomaly,
        x,
    })
}

fn csv_error(path: &Path, source: csv::Error) -> ReduceError {
    ReduceError::Csv {
        path: path.to_path_buf(),
        source,
    }
}

/// The header positions of the columns a reduction reads (the optional ones if present).
struct Found {
    time: usize,
    gravimeter: usize,
    depth: usize,
    /// `(pitch, pitch_rate, roll, roll_rate)`.
    attitude: Option<[usize; 4]>,
    gravimeter_time: Option<usize>,
    true_anomaly: Option<usize>,
    x: Option<usize>,
}

impl Found {
    /// Find the columns of `names` in `headers`; a required one missing is an error naming
    /// the columns there are.
    fn locate(
        headers: &csv::StringRecord,
        path: &Path,
        names: &ColumnNames,
        need_attitude: bool,
    ) -> Result<Self, ReduceError> {
        let find = |name: &str| headers.iter().position(|h| h == name);
        let missing = |name: &str| ReduceError::MissingColumn {
            path: path.to_path_buf(),
            column: name.to_string(),
            available: headers.iter().collect::<Vec<_>>().join(", "),
        };
        let required = |name: &str| find(name).ok_or_else(|| missing(name));
        let time = required(&names.time)?;
        let gravimeter = required(&names.gravimeter)?;
        let depth = required(&names.depth)?;
        let attitude: Option<[usize; 4]> = if need_attitude {
            let mut idx = [0; 4];
            for (k, n) in attitude_names(names).iter().enumerate() {
                idx[k] = required(n)?;
            }
            Some(idx)
        } else {
            match attitude_names(names).map(|n| find(n)) {
                [Some(a), Some(b), Some(c), Some(d)] => Some([a, b, c, d]),
                _ => None,
            }
        };
        Ok(Self {
            time,
            gravimeter,
            depth,
            attitude,
            gravimeter_time: find(&names.gravimeter_time),
            true_anomaly: find(&names.true_anomaly),
            x: find(&names.x),
        })
    }

    /// The columns to read, (position, name), in the order [`read_csv_from`] takes them.
    fn wanted<'n>(&self, names: &'n ColumnNames) -> Vec<(usize, &'n str)> {
        let mut wanted: Vec<(usize, &str)> = vec![
            (self.time, &names.time),
            (self.gravimeter, &names.gravimeter),
            (self.depth, &names.depth),
        ];
        if let Some(a) = self.attitude {
            for (k, n) in attitude_names(names).iter().enumerate() {
                wanted.push((a[k], n));
            }
        }
        if let Some(g) = self.gravimeter_time {
            wanted.push((g, &names.gravimeter_time));
        }
        if let Some(t) = self.true_anomaly {
            wanted.push((t, &names.true_anomaly));
        }
        if let Some(xi) = self.x {
            wanted.push((xi, &names.x));
        }
        wanted
    }
}

fn attitude_names(names: &ColumnNames) -> [&String; 4] {
    [
        &names.pitch,
        &names.pitch_rate,
        &names.roll,
        &names.roll_rate,
    ]
}

/// The values of the `wanted` columns, one vector per column, every one a finite number.
fn read_rows(
    rdr: &mut csv::Reader<impl std::io::Read>,
    path: &Path,
    wanted: &[(usize, &str)],
) -> Result<Vec<Vec<f64>>, ReduceError> {
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
    let mut record = csv::StringRecord::new();
    while rdr
        .read_record(&mut record)
        .map_err(|e| csv_error(path, e))?
    {
        let line = record.position().map_or(0, |p| p.line());
        for (k, &(col, name)) in wanted.iter().enumerate() {
            let text = record.get(col).unwrap_or("");
            let v: f64 = text.parse().map_err(|_| ReduceError::Parse {
                path: path.to_path_buf(),
                line,
                column: name.to_string(),
                text: text.to_string(),
            })?;
            if !v.is_finite() {
                return Err(ReduceError::NonFiniteValue {
                    path: path.to_path_buf(),
                    line,
                    column: name.to_string(),
                    text: text.to_string(),
                });
            }
            data[k].push(v);
        }
    }
    Ok(data)
}

/// The SensorSuite and Vehicle parameters a `drape run` CSV records in its `#` header
/// (`# parameter sensors.lever_x: 0.5 [origin]`), those the reduction must share.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecordedParameters {
    pub lever_x: Option<f64>,
    pub lever_y: Option<f64>,
    pub lever_z: Option<f64>,
    /// `sensors.normal_gradient`, or 0 when `sensors.normal_gradient_enabled` is false.
    pub free_water_gradient: Option<f64>,
    pub reference_depth: Option<f64>,
    /// `vehicle.u`, the commanded along-track speed (m/s).
    pub speed: Option<f64>,
}

/// Read [`RecordedParameters`] from the header comments of a result CSV (absent ones stay
/// `None`; a file without a header gives all `None`).
pub fn recorded_parameters(path: &Path) -> Result<RecordedParameters, ReduceError> {
    let file = std::fs::File::open(path).map_err(|source| ReduceError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    recorded_parameters_from(std::io::BufReader::new(file), path)
}

/// [`recorded_parameters`] from any reader (`path` names it in messages). A recorded value
/// that is not a finite number counts as not recorded (drape's FMUs refuse such parameters,
/// so only an edited file has one).
pub fn recorded_parameters_from(
    reader: impl std::io::BufRead,
    path: &Path,
) -> Result<RecordedParameters, ReduceError> {
    let mut p = RecordedParameters::default();
    let mut enabled: Option<bool> = None;
    let mut gradient: Option<f64> = None;
    for line in reader.lines() {
        let line = line.map_err(|source| ReduceError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let Some(rest) = line.strip_prefix('#') else {
            // the header ends at the first data line
            if line.trim().is_empty() {
                continue;
            }
            if line.starts_with("time") {
                continue;
            }
            break;
        };
        let Some(rest) = rest.trim().strip_prefix("parameter ") else {
            continue;
        };
        let Some((name, value)) = rest.split_once(':') else {
            continue;
        };
        let text = value.trim().split(" [").next().unwrap_or("").trim();
        let num = text.parse::<f64>().ok().filter(|v| v.is_finite());
        match name.trim() {
            "sensors.lever_x" => p.lever_x = num,
            "sensors.lever_y" => p.lever_y = num,
            "sensors.lever_z" => p.lever_z = num,
            "sensors.normal_gradient" => gradient = num,
            "sensors.normal_gradient_enabled" => {
                enabled = match text {
                    "true" | "1" => Some(true),
                    "false" | "0" => Some(false),
                    _ => None,
                }
            }
            "sensors.reference_depth" => p.reference_depth = num,
            "vehicle.u" => p.speed = num,
            _ => {}
        }
    }
    p.free_water_gradient = match enabled {
        Some(false) => Some(0.0),
        _ => gradient,
    };
    Ok(p)
}
