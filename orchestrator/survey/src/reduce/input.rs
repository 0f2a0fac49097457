//! What a reduction reads: the channels in memory and the CSV columns they come from.

use serde::{Deserialize, Serialize};

use super::viga::AttitudeSeries;

/// Column names in a result CSV (`<component>.<variable>`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct ColumnNames {
    pub time: String,
    pub gravimeter: String,
    /// Optional: the nominal time tag of the sample in the gravimeter column (the
    /// SensorSuite's `gravimeter_time`); when present the gravimeter is realigned to it.
    pub gravimeter_time: String,
    pub depth: String,
    pub pitch: String,
    pub pitch_rate: String,
    pub roll: String,
    pub roll_rate: String,
    /// Optional: statistics against the truth are computed when present.
    pub true_anomaly: String,
    /// Optional: needed only for the speed from the track (`Speed::FromTrack`) and for plotting against distance.
    pub x: String,
}

impl Default for ColumnNames {
    fn default() -> Self {
        Self {
            time: "time".into(),
            gravimeter: "sensors.gravimeter".into(),
            gravimeter_time: "sensors.gravimeter_time".into(),
            depth: "sensors.depth".into(),
            pitch: "sensors.pitch".into(),
            pitch_rate: "sensors.pitch_rate".into(),
            roll: "sensors.roll".into(),
            roll_rate: "sensors.roll_rate".into(),
            true_anomaly: "sensors.true_anomaly".into(),
            x: "vehicle.x".into(),
        }
    }
}

/// In-memory input channels, one value per sample, all of equal length (SI units).
#[derive(Clone, Copy, Debug)]
pub struct Channels<'a> {
    pub time: &'a [f64],
    /// Gravimeter reading (m/s², relative to its reference value).
    pub gravimeter: &'a [f64],
    /// Nominal time tag of each gravimeter value (s), if the gravimeter reports its samples
    /// late (SensorSuite `gravimeter_sampling` = after command / stencil matched output the
    /// sample tagged τ one sample after τ). `None`: the gravimeter value in row i is the
    /// sample at `time[i]`.
    pub gravimeter_time: Option<&'a [f64]>,
    /// Measured depth of the centre of motion (m, positive down).
    pub depth: &'a [f64],
    /// PHINS attitude; required when the lever arm is non-zero.
    pub attitude: Option<AttitudeSeries<'a>>,
    /// True anomaly at the gravimeter (m/s²), for the statistics.
    pub true_anomaly: Option<&'a [f64]>,
    /// Along-track position (m).
    pub x: Option<&'a [f64]>,
}
