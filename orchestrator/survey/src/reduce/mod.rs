//! Post-processing (the paper's §III and Fig. 4 "post-processing"): from logged sensor
//! channels to the recovered gravity anomaly and its statistics.
//!
//! Pipeline, per sample (z positive down, SI units; see docs/post-processing.md):
//!
//! 1. `z̈` from the depth sensor by the 3-point (eq 6) or 5-point (eq 7) stencil
//!    ([`stencil`]); the stencil's half width is dropped at each end.
//! 2. Lever-arm terms of eq 3 from PHINS pitch/roll and their rates, θ̈ and φ̈ by
//!    differentiating the rates with the same-order stencil ([`viga`]);
//!    `VIGA = −z̈_gravimeter`.
//! 3. Free-water correction `Γ·(z_g − z_ref)` from the measured depth of the gravimeter.
//! 4. `g = g_measured − VIGA − Γ·(z_g − z_ref)` (eq 2); with a response
//!    ([`ResponseOptions::model`], [`response`]) the VIGA is first passed through the
//!    gravimeter's response estimated from the data in the window (no truth channel).
//! 5. 5th-order Butterworth low-pass, forward-backward, `fc = u/λ` ([`butter`]).
//! 6. Discard `ceil(k·fs/fc)` filtered samples at each end (k = 3 by default); the rest
//!    is the evaluation window ([`stats::Window`]) over which [`stats::Stats`] are taken.
//!
//! Entry points: [`reduce`] on in-memory columns, [`reduce_csv`] on a result CSV, and
//! [`noise_floor`] for the analytic floor of a stationary vehicle.

pub mod butter;
pub mod cli;
mod error;
mod input;
mod io;
pub mod noise;
pub mod response;
pub mod stats;
pub mod stencil;
pub mod viga;

use std::cell::RefCell;
use std::path::Path;
use std::rc::Rc;

use serde::{Deserialize, Serialize};

pub use butter::Butterworth;
pub use error::ReduceError;
pub use input::{Channels, ColumnNames};
pub use io::{
    read_csv, read_csv_from, recorded_parameters, recorded_parameters_from, Columns,
    RecordedParameters,
};
pub use noise::{noise_floor, NoiseFloor, NoiseFloorSpec, MGAL};
pub use response::{ParamEstimate, ResponseEstimate, ResponseModel, ResponseOptions};
pub use stats::{Stats, Window};
pub use stencil::Stencil;
pub use viga::{AttitudeSeries, FreeWater, LeverArm};

/// Along-track speed used to turn the spatial resolution into a cutoff frequency.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Speed {
    /// Mean speed of the record: `(x_last − x_first)/(t_last − t_first)`.
    FromTrack,
    /// A given speed (m/s).
    Fixed(f64),
}

/// How the low-pass cutoff is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cutoff {
    /// `fc = u/λ`: spatial resolution λ (m, a full wavelength) at along-track speed u.
    Resolution { resolution: f64, speed: Speed },
    /// A given cutoff (Hz).
    Frequency(f64),
}

/// Options of the reduction; `Default` is the paper's post-processing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ReduceOptions {
    /// Second-derivative stencil (default 3-point, eq 6).
    pub stencil: Stencil,
    /// Gravimeter lever arm (body frame, m). Must match the SensorSuite's `lever_x/y/z`.
    pub lever: LeverArm,
    /// Free-water correction (default the SensorSuite's 0.22246 mGal/m, referenced to the sea surface).
    pub free_water: FreeWater,
    /// Butterworth order (default 5).
    pub order: usize,
    /// Cutoff (default 10 m resolution at the track's mean speed).
    pub cutoff: Cutoff,
    /// Cutoff periods discarded at each end after filtering (default `butter::DEFAULT_EDGE_PERIODS` = 5).
    pub edge_periods: f64,
    /// Largest allowed relative deviation of a time step from the mean step (default 1e-3).
    pub time_tolerance: f64,
    /// CSV column names (for [`reduce_csv`]).
    pub columns: ColumnNames,
    /// The gravimeter's response, estimated from the data and applied to the VIGA
    /// (default none; docs/post-processing.md, "Gravimeter response").
    pub response: ResponseOptions,
}

impl Default for ReduceOptions {
    fn default() -> Self {
        Self {
            stencil: Stencil::default(),
            lever: LeverArm::default(),
            free_water: FreeWater::default(),
            order: butter::DEFAULT_ORDER,
            cutoff: Cutoff::Resolution {
                resolution: 10.0,
                speed: Speed::FromTrack,
            },
            edge_periods: butter::DEFAULT_EDGE_PERIODS,
            time_tolerance: 1e-3,
            columns: ColumnNames::default(),
            response: ResponseOptions::default(),
        }
    }
}

/// The result of a reduction. Series are on the stencil interior: element `j` belongs to
/// input sample `j + offset`; the window is in input-sample indices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reduction {
    pub stencil: Stencil,
    /// Sample interval Δt (s).
    pub sample_interval: f64,
    /// Low-pass cutoff used (Hz).
    pub cutoff_hz: f64,
    /// Along-track speed used for the cutoff, if it came from a speed.
    pub speed: Option<f64>,
    /// Input index of the first interior sample (= the stencil half width).
    pub offset: usize,
    /// Rows by which the gravimeter column lagged its time tags (0 without `gravimeter_time`);
    /// the gravimeter value of row `i + gravimeter_lag` was used for row `i`, and the last
    /// `gravimeter_lag` rows were dropped.
    pub gravimeter_lag: usize,
    /// Rows by which the gravimeter's time tags *lead* the rows (a gravimeter delay of at
    /// least one sample): the gravimeter value of row `i − gravimeter_lead` was used for row
    /// `i`, and the first `gravimeter_lead` rows were dropped (so `offset` includes them).
    #[serde(default)]
    pub gravimeter_lead: usize,
    /// The estimated response applied to the VIGA, if any.
    #[serde(default)]
    pub response: Option<ResponseEstimate>,
    /// The VIGA before the response was applied (only with a response).
    #[serde(default)]
    pub viga_raw: Option<Vec<f64>>,
    pub time: Vec<f64>,
    pub x: Option<Vec<f64>>,
    /// VIGA (m/s²), `= −z̈_gravimeter`, with the estimated response applied when there is one.
    pub viga: Vec<f64>,
    /// Free-water correction subtracted (m/s²).
    pub free_water: Vec<f64>,
    /// `g_measured − VIGA − free water`, before filtering (m/s²).
    pub unfiltered: Vec<f64>,
    /// The low-passed anomaly (m/s²).
    pub recovered: Vec<f64>,
    /// True anomaly on the interior, if given.
    pub true_anomaly: Option<Vec<f64>>,
    /// The evaluation window (input indices).
    pub window: Window,
    /// Statistics over the window.
    pub stats: Stats,
}

impl Reduction {
    /// Range of interior indices covered by the window.
    pub fn window_range(&self) -> std::ops::Range<usize> {
        (self.window.start - self.offset)..(self.window.end - self.offset)
    }
    /// The recovered anomaly over the evaluation window.
    pub fn recovered_in_window(&self) -> &[f64] {
        &self.recovered[self.window_range()]
    }
    /// Times of the evaluation window.
    pub fn time_in_window(&self) -> &[f64] {
        &self.time[self.window_range()]
    }

    /// A short human-readable summary (mGal), e.g. for `drape reduce`.
    pub fn summary(&self) -> String {
        let mg = |v: f64| format!("{:.4} mGal", v / MGAL);
        let opt = |v: Option<f64>| v.map_or_else(|| "n/a (no true_anomaly)".to_string(), mg);
        format!(
            "stencil {}, fs {:.3} Hz, cutoff {:.4} Hz{}, window t = {:.1} … {:.1} s ({} samples)\n\
             std(recovered − true) {}\nmean recovered {}\nmean true {}\nbias {}",
            self.stencil.label(),
            1.0 / self.sample_interval,
            self.cutoff_hz,
            self.speed
                .map_or_else(String::new, |u| format!(" (u = {u:.3} m/s)")),
            self.window.t_start,
            self.window.t_end,
            self.stats.samples,
            opt(self.stats.std_residual),
            mg(self.stats.mean_recovered),
            opt(self.stats.mean_true),
            opt(self.stats.mean_residual),
        ) + &self.response_summary()
    }

    /// The response lines of the summary (empty without a response).
    pub fn response_summary(&self) -> String {
        let Some(r) = &self.response else {
            return String::new();
        };
        let mut s = format!("\n{}", r.describe());
        for w in &r.warnings {
            s += &format!("\nwarning: {w}");
        }
        s
    }

    /// Write the interior series as CSV (SI units): `time`, `x` (if known), `viga`,
    /// `free_water`, `unfiltered`, `recovered`, `true_anomaly` (if known) and `in_window` (0/1).
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), ReduceError> {
        let path = path.as_ref();
        let csv_err = |source| ReduceError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut file = std::fs::File::create(path).map_err(|source| ReduceError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        if let Some(r) = &self.response {
            use std::io::Write as _;
            let mut text = format!("# {}\n", r.describe());
            for w in &r.warnings {
                text += &format!("# warning: {w}\n");
            }
            file.write_all(text.as_bytes())
                .map_err(|source| ReduceError::Io {
                    path: path.to_path_buf(),
                    source,
                })?;
        }
        let mut w = csv::Writer::from_writer(file);
        let mut header = vec!["time"];
        if self.x.is_some() {
            header.push("x");
        }
        header.push("viga");
        if self.viga_raw.is_some() {
            header.push("viga_raw");
        }
        header.extend(["free_water", "unfiltered", "recovered"]);
        if self.true_anomaly.is_some() {
            header.push("true_anomaly");
        }
        header.push("in_window");
        w.write_record(&header).map_err(csv_err)?;
        let range = self.window_range();
        for j in 0..self.time.len() {
            let mut row = vec![self.time[j]];
            if let Some(x) = &self.x {
                row.push(x[j]);
            }
            row.push(self.viga[j]);
            if let Some(v) = &self.viga_raw {
                row.push(v[j]);
            }
            row.extend([self.free_water[j], self.unfiltered[j], self.recovered[j]]);
            if let Some(t) = &self.true_anomaly {
                row.push(t[j]);
            }
            let mut rec: Vec<String> = row
                .iter()
                .map(|&v| drape_engine::observer::fmt_real(v))
                .collect();
            rec.push(if range.contains(&j) { "1" } else { "0" }.to_string());
            w.write_record(&rec).map_err(csv_err)?;
        }
        w.flush().map_err(|source| ReduceError::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

fn check_series(name: &str, s: &[f64], n: usize) -> Result<(), ReduceError> {
    if s.len() != n {
        return Err(ReduceError::LengthMismatch {
            name: name.to_string(),
            len: s.len(),
            expected: n,
        });
    }
    if let Some((index, &value)) = s.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(ReduceError::NonFinite {
            column: name.to_string(),
            index,
            value,
        });
    }
    Ok(())
}

/// Uniform sample interval of `time`: `(t_last − t_first)/(n − 1)`, every step within
/// `tolerance` (relative) of it.
pub fn sample_interval(time: &[f64], tolerance: f64) -> Result<f64, ReduceError> {
    let n = time.len();
    if n < 2 {
        return Err(ReduceError::TooShort {
            what: "time axis",
            len: n,
            min: 2,
        });
    }
    let dt = (time[n - 1] - time[0]) / (n - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ReduceError::TimeNotIncreasing {
            first: time[0],
            last: time[n - 1],
            rows: n,
        });
    }
    for (index, w) in time.windows(2).enumerate() {
        let interval = w[1] - w[0];
        if (interval - dt).abs() > tolerance * dt {
            return Err(ReduceError::NonUniformTime {
                index,
                interval,
                expected: dt,
            });
        }
    }
    Ok(dt)
}

/// Rows by which the gravimeter lags its time tags: `L = round((time − gravimeter_time)/dt)`,
/// a constant whole number ≥ 0 on every row from row L on (earlier rows hold the value
/// from initialisation), within `tolerance` samples. Tags that lead are an error here; see
/// [`gravimeter_shift`].
pub fn gravimeter_lag(
    time: &[f64],
    gravimeter_time: &[f64],
    dt: f64,
    tolerance: f64,
) -> Result<usize, ReduceError> {
    let s = gravimeter_shift(time, gravimeter_time, dt, tolerance)?;
    usize::try_from(s).map_err(|_| ReduceError::GravimeterMisaligned {
        index: time.len().min(gravimeter_time.len()).saturating_sub(1),
        lag_samples: s as f64,
    })
}

/// Rows by which the gravimeter's time tags are behind (> 0: the sample tagged τ arrives in
/// a later row, e.g. `after_command`) or ahead of (< 0: a delayed gravimeter whose reading
/// tagged τ is in the row of τ − d) the row times: `round((time − tag)/dt)` on the last row,
/// the same on every row (from row L on for a lag, whose first rows hold the value from
/// initialisation), within `tolerance` samples.
pub fn gravimeter_shift(
    time: &[f64],
    gravimeter_time: &[f64],
    dt: f64,
    tolerance: f64,
) -> Result<i64, ReduceError> {
    let n = time.len().min(gravimeter_time.len());
    if n == 0 {
        return Ok(0);
    }
    let lag_at = |i: usize| (time[i] - gravimeter_time[i]) / dt;
    let last = lag_at(n - 1);
    let lag = last.round();
    if !((last - lag).abs() <= tolerance && lag.abs() < n as f64) {
        return Err(ReduceError::GravimeterMisaligned {
            index: n - 1,
            lag_samples: last,
        });
    }
    let first = if lag > 0.0 { lag as usize } else { 0 };
    for i in first..n {
        let l = lag_at(i);
        if (l - lag).abs() > tolerance {
            return Err(ReduceError::GravimeterMisaligned {
                index: i,
                lag_samples: l,
            });
        }
    }
    Ok(lag as i64)
}

/// Reduce in-memory channels (see the module docs for the pipeline).
pub fn reduce(ch: &Channels<'_>, opt: &ReduceOptions) -> Result<Reduction, ReduceError> {
    Reducer::new(*ch).reduce(opt)
}

/// Several reductions of one record. Reductions whose options differ only in the response
/// model (a survey run reduces each run once per response) share the steps before the
/// response (alignment, VIGA, free water, the filtered truth) and the response estimates'
/// spectra and delay fit. Every result is the same bits as [`reduce`] with those options.
pub struct Reducer<'a> {
    ch: Channels<'a>,
    /// sin/cos of the attitude rows, by (pitch, roll) slice address and length: the channels
    /// are borrowed and immutable for `'a`, so the same slice is the same data.
    trig: RefCell<Vec<(TrigKey, Rc<Vec<viga::Trig>>)>>,
    /// Prepared steps, by options with the response reset to its default.
    prepared: RefCell<Vec<(ReduceOptions, Rc<Prepared<'a>>)>>,
}

impl<'a> Reducer<'a> {
    pub fn new(ch: Channels<'a>) -> Self {
        Self {
            ch,
            trig: RefCell::new(Vec::new()),
            prepared: RefCell::new(Vec::new()),
        }
    }

    /// Reduce with `opt` (see the module docs for the pipeline).
    pub fn reduce(&self, opt: &ReduceOptions) -> Result<Reduction, ReduceError> {
        let mut key = opt.clone();
        key.response = ResponseOptions::default();
        let cached = self
            .prepared
            .borrow()
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, p)| p.clone());
        let p = match cached {
            Some(p) => p,
            None => {
                let p = Rc::new(Prepared::new(&self.ch, opt, &|a| self.trig_of(a))?);
                self.prepared.borrow_mut().push((key, p.clone()));
                p
            }
        };
        p.finish(opt)
    }

    /// The [`viga::trig_table`] of `att`, made once per attitude slice.
    fn trig_of(&self, att: &AttitudeSeries<'_>) -> Rc<Vec<viga::Trig>> {
        let key = (
            att.pitch.as_ptr() as usize,
            att.roll.as_ptr() as usize,
            att.pitch.len().min(att.roll.len()),
        );
        if let Some((_, t)) = self.trig.borrow().iter().find(|(k, _)| *k == key) {
            return t.clone();
        }
        let t = Rc::new(viga::trig_table(att));
        self.trig.borrow_mut().push((key, t.clone()));
        t
    }
}

/// An attitude series' identity: pitch and roll addresses and the rows.
type TrigKey = (usize, usize, usize);
/// The trig table of an attitude series, from the reducer's cache.
type TrigOf<'f> = &'f dyn Fn(&AttitudeSeries<'_>) -> Rc<Vec<viga::Trig>>;

/// The VIGA a reduction subtracts, with the response applied when there is one.
struct Responded {
    viga: Vec<f64>,
    /// The VIGA before the response (only with a response).
    viga_raw: Option<Vec<f64>>,
    response: Option<ResponseEstimate>,
}

impl Responded {
    /// No response: the VIGA as it is.
    fn none(viga: &[f64]) -> Self {
        Self {
            viga: viga.to_vec(),
            viga_raw: None,
            response: None,
        }
    }
}

/// The steps of a reduction before the response: alignment, VIGA, free water, window.
struct Prepared<'a> {
    /// The channels with the gravimeter realigned (rows trimmed).
    ch: Channels<'a>,
    gravimeter_lag: usize,
    /// Rows trimmed from the caller's start (a gravimeter ahead of its tags).
    lead: usize,
    dt: f64,
    cutoff_hz: f64,
    speed: Option<f64>,
    filter: Butterworth,
    stencil: Stencil,
    /// The stencil interior and the evaluation window on it.
    interior: std::ops::Range<usize>,
    ws: usize,
    we: usize,
    viga: Vec<f64>,
    offsets: Vec<f64>,
    free_water: Vec<f64>,
    /// `g_measured − free water` on the interior.
    data: Vec<f64>,
    /// The true anomaly on the interior and filtered.
    true_anomaly: Option<Vec<f64>>,
    filtered_truth: Option<Vec<f64>>,
    shared: response::Shared,
}

impl<'a> Prepared<'a> {
    /// Align the gravimeter to its time tags (if any), then the steps before the response.
    fn new(
        ch: &Channels<'a>,
        opt: &ReduceOptions,
        trig_of: TrigOf<'_>,
    ) -> Result<Self, ReduceError> {
        let Some(gt) = ch.gravimeter_time else {
            return Self::aligned(*ch, opt, 0, 0, trig_of);
        };
        let n = ch.time.len();
        let mut lens = vec![
            ("gravimeter_time", gt.len()),
            ("gravimeter", ch.gravimeter.len()),
            ("depth", ch.depth.len()),
        ];
        if let Some(a) = &ch.attitude {
            lens.extend([
                ("pitch", a.pitch.len()),
                ("pitch_rate", a.pitch_rate.len()),
                ("roll", a.roll.len()),
                ("roll_rate", a.roll_rate.len()),
            ]);
        }
        if let Some(t) = ch.true_anomaly {
            lens.push(("true_anomaly", t.len()));
        }
        if let Some(x) = ch.x {
            lens.push(("x", x.len()));
        }
        for (name, len) in lens {
            if len != n {
                return Err(ReduceError::LengthMismatch {
                    name: name.to_string(),
                    len,
                    expected: n,
                });
            }
        }
        check_series("time", ch.time, n)?;
        check_series("gravimeter_time", gt, n)?;
        let dt = sample_interval(ch.time, opt.time_tolerance)?;
        let shift = gravimeter_shift(ch.time, gt, dt, opt.time_tolerance.max(1e-6))?;
        // Rows a..b of the motion go with rows a+shift..b+shift of the gravimeter.
        let k = shift.unsigned_abs() as usize;
        let (a, b, ga) = if shift >= 0 { (0, n - k, k) } else { (k, n, 0) };
        let m = b - a;
        let trimmed = Channels {
            time: &ch.time[a..b],
            gravimeter: &ch.gravimeter[ga..ga + m],
            gravimeter_time: None,
            depth: &ch.depth[a..b],
            attitude: ch.attitude.map(|at| AttitudeSeries {
                pitch: &at.pitch[a..b],
                pitch_rate: &at.pitch_rate[a..b],
                roll: &at.roll[a..b],
                roll_rate: &at.roll_rate[a..b],
            }),
            true_anomaly: ch.true_anomaly.map(|t| &t[a..b]),
            x: ch.x.map(|x| &x[a..b]),
        };
        let (lag, lead) = if shift >= 0 { (k, 0) } else { (0, k) };
        Self::aligned(trimmed, opt, lag, lead, trig_of)
    }

    fn aligned(
        ch: Channels<'a>,
        opt: &ReduceOptions,
        gravimeter_lag: usize,
        lead: usize,
        trig_of: TrigOf<'_>,
    ) -> Result<Self, ReduceError> {
        check_options(opt)?;
        let attitude = check_channels(&ch, opt)?;
        let n = ch.time.len();
        let dt = sample_interval(ch.time, opt.time_tolerance)?;
        let fs = 1.0 / dt;
        let (cutoff_hz, speed) = cutoff(&ch, opt.cutoff)?;
        let filter = Butterworth::lowpass(opt.order, cutoff_hz, fs)?;
        let discard = filter.edge_samples(opt.edge_periods)?;

        // 1–2: VIGA on the stencil interior
        let stencil = opt.stencil;
        // The gravimeter's vertical offset on the interior (eq 3) comes with the VIGA, from
        // the same sin_cos pair: the free-water correction and the response estimate need it.
        let trig = attitude
            .filter(|a| {
                !opt.lever.is_zero()
                    && a.pitch.len() == ch.depth.len()
                    && a.roll.len() == ch.depth.len()
            })
            .map(trig_of);
        let (viga, offsets) = viga::viga_and_offsets(
            stencil,
            ch.depth,
            attitude,
            &opt.lever,
            dt,
            trig.as_deref().map(|t| t.as_slice()),
        )?;
        let h = stencil.half_width();
        let interior = h..n - h;
        // 3–4: free water and eq 2
        let free_water: Vec<f64> = interior
            .clone()
            .zip(&offsets)
            .map(|(i, &offset)| opt.free_water.correction(ch.depth[i] + offset))
            .collect();
        // 6 (first, the estimate needs it): the evaluation window on the interior
        let (ws, we) = window(interior.len(), &filter, discard)?;
        let data: Vec<f64> = interior
            .clone()
            .zip(&free_water)
            .map(|(i, fw)| ch.gravimeter[i] - fw)
            .collect();
        let true_anomaly: Option<Vec<f64>> = ch.true_anomaly.map(|t| t[interior.clone()].to_vec());
        let filtered_truth = match &true_anomaly {
            Some(t) => Some(filter.filtfilt(t)?),
            None => None,
        };
        Ok(Self {
            ch,
            gravimeter_lag,
            lead,
            dt,
            cutoff_hz,
            speed,
            filter,
            stencil,
            interior,
            ws,
            we,
            viga,
            offsets,
            free_water,
            data,
            true_anomaly,
            filtered_truth,
            shared: response::Shared::default(),
        })
    }

    /// The VIGA with the response of `opt` estimated (from the data in the window, no truth)
    /// and applied.
    fn respond(&self, opt: &ResponseOptions) -> Result<Responded, ReduceError> {
        if opt.model == ResponseModel::None {
            return Ok(Responded::none(&self.viga));
        }
        let zg: Vec<f64> = self
            .interior
            .clone()
            .zip(&self.offsets)
            .map(|(i, &offset)| self.ch.depth[i] + offset)
            .collect();
        let seg = response::Segment {
            d: &self.data,
            v: &self.viga,
            zg: &zg,
            dt: self.dt,
        };
        let est = response::estimate(
            &seg,
            self.ws..self.we,
            &self.filter,
            &self.stencil.taps(),
            opt,
            &self.shared,
        )?;
        Ok(match est {
            Some(est) => Responded {
                viga: response::apply(&est, &self.viga, &zg, self.dt),
                viga_raw: Some(self.viga.clone()),
                response: Some(est),
            },
            None => Responded::none(&self.viga),
        })
    }

    /// The response (estimated from the data in the window, no truth), the low-pass and
    /// the statistics.
    fn finish(&self, opt: &ReduceOptions) -> Result<Reduction, ReduceError> {
        let (ch, dt, stencil, filter) = (&self.ch, self.dt, self.stencil, &self.filter);
        let (interior, ws, we) = (self.interior.clone(), self.ws, self.we);
        let h = stencil.half_width();
        let Responded {
            viga,
            viga_raw,
            response,
        } = self.respond(&opt.response)?;
        let unfiltered: Vec<f64> = self.data.iter().zip(&viga).map(|(d, v)| d - v).collect();

        // 5: zero-phase low-pass
        let recovered = filter.filtfilt(&unfiltered)?;
        let window = Window {
            start: ws + h,
            end: we + h,
            t_start: ch.time[ws + h],
            t_end: ch.time[we - 1 + h],
        };
        let stats = stats::window_stats(
            &recovered[ws..we],
            self.true_anomaly.as_ref().map(|t| &t[ws..we]),
            self.filtered_truth.as_ref().map(|t| &t[ws..we]),
        )?;
        let mut r = Reduction {
            stencil,
            sample_interval: dt,
            cutoff_hz: self.cutoff_hz,
            speed: self.speed,
            offset: h,
            gravimeter_lag: self.gravimeter_lag,
            gravimeter_lead: 0,
            response,
            viga_raw,
            time: ch.time[interior.clone()].to_vec(),
            x: ch.x.map(|x| x[interior.clone()].to_vec()),
            viga,
            free_water: self.free_water.clone(),
            unfiltered,
            recovered,
            true_anomaly: self.true_anomaly.clone(),
            window,
            stats,
        };
        if self.lead > 0 {
            // Indices refer to the caller's rows.
            let k = self.lead;
            r.gravimeter_lead = k;
            r.offset += k;
            r.window.start += k;
            r.window.end += k;
        }
        Ok(r)
    }
}

/// The options a reduction refuses: a time tolerance outside [0, 0.5), a non-finite lever
/// arm or free-water correction.
fn check_options(opt: &ReduceOptions) -> Result<(), ReduceError> {
    if !(opt.time_tolerance.is_finite() && opt.time_tolerance >= 0.0 && opt.time_tolerance < 0.5) {
        return Err(ReduceError::InvalidParameter {
            name: "time_tolerance",
            value: opt.time_tolerance,
            reason: "must be in [0, 0.5)",
        });
    }
    for (name, v) in [
        ("lever.x", opt.lever.x),
        ("lever.y", opt.lever.y),
        ("lever.z", opt.lever.z),
        ("free_water.gradient", opt.free_water.gradient),
        ("free_water.reference_depth", opt.free_water.reference_depth),
    ] {
        if !v.is_finite() {
            return Err(ReduceError::InvalidParameter {
                name,
                value: v,
                reason: "must be finite",
            });
        }
    }
    Ok(())
}

/// Every channel the reduction uses has one finite value per row; the attitude, needed with
/// a lever arm only, is returned then.
fn check_channels<'c, 'a>(
    ch: &'c Channels<'a>,
    opt: &ReduceOptions,
) -> Result<Option<&'c AttitudeSeries<'a>>, ReduceError> {
    let n = ch.time.len();
    check_series("time", ch.time, n)?;
    check_series("gravimeter", ch.gravimeter, n)?;
    check_series("depth", ch.depth, n)?;
    if let Some(t) = ch.true_anomaly {
        check_series("true_anomaly", t, n)?;
    }
    if let Some(x) = ch.x {
        check_series("x", x, n)?;
    }
    if opt.lever.is_zero() {
        return Ok(None);
    }
    let a = ch.attitude.as_ref().ok_or(ReduceError::MissingAttitude)?;
    check_series("pitch", a.pitch, n)?;
    check_series("pitch_rate", a.pitch_rate, n)?;
    check_series("roll", a.roll, n)?;
    check_series("roll_rate", a.roll_rate, n)?;
    Ok(Some(a))
}

/// The low-pass cutoff (Hz) and the along-track speed it came from, if it did.
fn cutoff(ch: &Channels<'_>, cutoff: Cutoff) -> Result<(f64, Option<f64>), ReduceError> {
    match cutoff {
        Cutoff::Frequency(f) => Ok((f, None)),
        Cutoff::Resolution { resolution, speed } => {
            let u = match speed {
                Speed::Fixed(u) => u,
                Speed::FromTrack => {
                    let n = ch.time.len();
                    let x = ch.x.ok_or(ReduceError::NoSpeed)?;
                    (x[n - 1] - x[0]) / (ch.time[n - 1] - ch.time[0])
                }
            };
            Ok((butter::cutoff_from_resolution(u, resolution)?, Some(u)))
        }
    }
}

/// The evaluation window `(start, end)` on an interior of `m` samples: `discard` filtered
/// samples dropped at each end, the filter's padding fitting in.
fn window(m: usize, filter: &Butterworth, discard: usize) -> Result<(usize, usize), ReduceError> {
    if m < filter.min_len() {
        return Err(ReduceError::TooShort {
            what: "forward-backward Butterworth (sosfiltfilt padding)",
            len: m,
            min: filter.min_len(),
        });
    }
    if m < 2 * discard + 2 {
        return Err(ReduceError::EmptyWindow { len: m, discard });
    }
    Ok((discard, m - discard))
}

/// Read a result CSV (columns named by `options.columns`; `#` lines are comments) and reduce it.
pub fn reduce_csv(
    path: impl AsRef<Path>,
    options: &ReduceOptions,
) -> Result<Reduction, ReduceError> {
    let cols = read_csv(path.as_ref(), &options.columns, !options.lever.is_zero())?;
    reduce(&cols.channels(), options)
}

#[cfg(test)]
mod tests;
