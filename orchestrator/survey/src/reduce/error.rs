//! The errors of post-processing.

use std::path::PathBuf;

/// Everything that can go wrong in post-processing.
#[derive(Debug, thiserror::Error)]
pub enum ReduceError {
    #[error("{what}: the signal has {len} samples but at least {min} are needed")]
    TooShort {
        what: &'static str,
        len: usize,
        min: usize,
    },
    #[error("column `{name}` has {len} samples, expected {expected}")]
    LengthMismatch {
        name: String,
        len: usize,
        expected: usize,
    },
    #[error("column `{column}`, sample {index}: non-finite value {value}")]
    NonFinite {
        column: String,
        index: usize,
        value: f64,
    },
    #[error("time does not increase: it runs from {first} s to {last} s over {rows} rows")]
    TimeNotIncreasing { first: f64, last: f64, rows: usize },
    #[error(
        "time is not uniformly sampled: interval {index} is {interval} s, expected {expected} s"
    )]
    NonUniformTime {
        index: usize,
        interval: f64,
        expected: f64,
    },
    #[error("invalid `{name}` = {value}: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("filter cutoff {cutoff_hz} Hz is outside (0, {nyquist_hz}) Hz")]
    CutoffOutOfRange { cutoff_hz: f64, nyquist_hz: f64 },
    #[error("Butterworth design returned no usable second-order sections")]
    FilterDesign,
    #[error("the lever arm is non-zero but the attitude channels (pitch, pitch_rate, roll, roll_rate) are missing")]
    MissingAttitude,
    #[error("the cutoff is set from the along-track speed of the track, but there is no along-track position (x) channel")]
    NoSpeed,
    #[error("gravimeter time tags are not a constant whole number of samples behind `time`: row {index} is {lag_samples} samples behind")]
    GravimeterMisaligned { index: usize, lag_samples: f64 },
    #[error(
        "the evaluation window is empty: {len} filtered samples, {discard} discarded at each end"
    )]
    EmptyWindow { len: usize, discard: usize },
    #[error("{}: column `{column}` not found (columns: {available})", path.display())]
    MissingColumn {
        path: PathBuf,
        column: String,
        available: String,
    },
    #[error("unknown response model `{text}` (expected none, delay, delay=SECONDS, lag, fir:N with 4 ≤ N ≤ 31, or cal:delay in a survey)")]
    InvalidResponseModel { text: String },
    #[error("`cal:delay` is the delay of a survey's calibration line and only a survey resolves it; to apply a calibrated delay here give it as `delay=SECONDS`")]
    UncalibratedResponse,
    #[error("the evaluation window ({duration:.1} s) is too short to estimate the gravimeter's response with an interval: at least {needed:.1} s are needed ({bins} frequency bins in the band; `--response none` reduces without it)")]
    ResponseTooShort {
        duration: f64,
        needed: f64,
        bins: usize,
    },
    #[error("no in-band motion: the VIGA has no power in the response band, so the gravimeter's response cannot be estimated (use --response none)")]
    ResponseNoMotion,
    #[error("the response estimate {value} s sits at the edge of the search range ±{bound} s: no minimum of the criterion inside it")]
    ResponseAtBound { value: f64, bound: f64 },
    #[error("{}: line {line}, column `{column}`: cannot parse `{text}` as a number", path.display())]
    Parse {
        path: PathBuf,
        line: u64,
        column: String,
        text: String,
    },
    #[error("{}: line {line}, column `{column}`: `{text}` is not a finite number (a result CSV holds only finite values)", path.display())]
    NonFiniteValue {
        path: PathBuf,
        line: u64,
        column: String,
        text: String,
    },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {source}", path.display())]
    Csv {
        path: PathBuf,
        #[source]
        source: csv::Error,
    },
}
