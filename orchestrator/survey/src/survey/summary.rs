//! The survey's summary as typed rows: every number of `summary.csv` and `summary.md` is a
//! [`Row`] keyed by a [`Key`] (table, group, stencil, metric) and looked up by that key.
//! The rows are computed by [`super::aggregate`] and written by the printers of
//! [`super::print`].

use std::fmt;

use super::student::Interval;
use crate::reduce::{ResponseModel, Stencil};

/// The gravimeter response of the Pareto figure's compensated series: the calibrated delay,
/// the same compensation for every planner (a per-run estimate is poorly determined on the
/// optimal planner's quiet lines, docs/case-study.md).
pub const PARETO_RESPONSE: ResponseModel = ResponseModel::CalibratedDelay;

/// The planner mode the Pareto sweep varies.
pub const PARETO_PLANNER: &str = "optimal";

/// The `table` column: which section of the summary a row belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Table {
    /// Table II: recovered anomaly, 3-point stencil.
    Table2,
    /// The same with the 5-point stencil.
    Stencil,
    /// The raw reduction compensated with a gravimeter response (`response:<model>`).
    Response(ResponseModel),
    /// The true peak and the recovered value there.
    Signal,
    /// Altitudes over the run and the window.
    Altitude,
    /// In-band jerk and saturated commands: the mechanism behind the noise.
    Mechanism,
    /// The estimator's noise reduction (on against off, paired by seed).
    Ablation,
    /// The analytic noise floor (no group).
    Floor,
    /// The Pareto sweep of the optimal planner's λ beside every planner's default.
    Pareto,
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Table::Table2 => f.write_str("table2"),
            Table::Stencil => f.write_str("stencil"),
            Table::Response(m) => write!(f, "response:{m}"),
            Table::Signal => f.write_str("signal"),
            Table::Altitude => f.write_str("altitude"),
            Table::Mechanism => f.write_str("mechanism"),
            Table::Ablation => f.write_str("ablation"),
            Table::Floor => f.write_str("floor"),
            Table::Pareto => f.write_str("pareto"),
        }
    }
}

impl Table {
    /// The table of a stencil's recovered-anomaly rows.
    pub fn of_stencil(stencil: Stencil) -> Table {
        match stencil {
            Stencil::ThreePoint => Table::Table2,
            Stencil::FivePoint => Table::Stencil,
        }
    }
}

/// The `metric` column (its unit is in its name).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    StdMgal,
    MeanMgal,
    MeanTrueMgal,
    DelayMs,
    DelayHalfWidthMs,
    DelayMsMin,
    DelayMsMax,
    TimeConstantS,
    TimeConstantHalfWidthS,
    TimeConstantSMin,
    TimeConstantSMax,
    PoorlyDeterminedRuns,
    FailedRuns,
    PeakTrueMgal,
    RecoveredAtPeakMgal,
    MinAltitudeMeanM,
    MinAltitudeOverSeedsM,
    RunsBelowSafetyFloor,
    RunsBelowSeafloor,
    MeanAltitudeM,
    InbandJerkRms,
    SetpointInbandJerkRms,
    SetpointJerkRms,
    SaturatedCommands,
    NoiseReductionPct,
    NoiseFloorMgal,
    /// The swept λ of a Pareto row.
    JerkWeight,
    /// Std compensated with [`PARETO_RESPONSE`].
    StdCompensatedMgal,
}

impl Metric {
    /// The metrics whose minimum and maximum over seeds are rows of their own.
    pub const fn spread(self) -> Option<(Metric, Metric)> {
        match self {
            Metric::DelayMs => Some((Metric::DelayMsMin, Metric::DelayMsMax)),
            Metric::TimeConstantS => Some((Metric::TimeConstantSMin, Metric::TimeConstantSMax)),
            Metric::StdMgal
            | Metric::MeanMgal
            | Metric::MeanTrueMgal
            | Metric::DelayHalfWidthMs
            | Metric::DelayMsMin
            | Metric::DelayMsMax
            | Metric::TimeConstantHalfWidthS
            | Metric::TimeConstantSMin
            | Metric::TimeConstantSMax
            | Metric::PoorlyDeterminedRuns
            | Metric::FailedRuns
            | Metric::PeakTrueMgal
            | Metric::RecoveredAtPeakMgal
            | Metric::MinAltitudeMeanM
            | Metric::MinAltitudeOverSeedsM
            | Metric::RunsBelowSafetyFloor
            | Metric::RunsBelowSeafloor
            | Metric::MeanAltitudeM
            | Metric::InbandJerkRms
            | Metric::SetpointInbandJerkRms
            | Metric::SetpointJerkRms
            | Metric::SaturatedCommands
            | Metric::NoiseReductionPct
            | Metric::NoiseFloorMgal
            | Metric::JerkWeight
            | Metric::StdCompensatedMgal => None,
        }
    }
}

impl fmt::Display for Metric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            Metric::StdMgal => "std_mgal",
            Metric::MeanMgal => "mean_mgal",
            Metric::MeanTrueMgal => "mean_true_mgal",
            Metric::DelayMs => "delay_ms",
            Metric::DelayHalfWidthMs => "delay_half_width_ms",
            Metric::DelayMsMin => "delay_ms_min",
            Metric::DelayMsMax => "delay_ms_max",
            Metric::TimeConstantS => "time_constant_s",
            Metric::TimeConstantHalfWidthS => "time_constant_half_width_s",
            Metric::TimeConstantSMin => "time_constant_s_min",
            Metric::TimeConstantSMax => "time_constant_s_max",
            Metric::PoorlyDeterminedRuns => "poorly_determined_runs",
            Metric::FailedRuns => "failed_runs",
            Metric::PeakTrueMgal => "peak_true_mgal",
            Metric::RecoveredAtPeakMgal => "recovered_at_peak_mgal",
            Metric::MinAltitudeMeanM => "min_altitude_mean_m",
            Metric::MinAltitudeOverSeedsM => "min_altitude_over_seeds_m",
            Metric::RunsBelowSafetyFloor => "runs_below_safety_floor",
            Metric::RunsBelowSeafloor => "runs_below_seafloor",
            Metric::MeanAltitudeM => "mean_altitude_m",
            Metric::InbandJerkRms => "inband_jerk_rms_m_per_s3",
            Metric::SetpointInbandJerkRms => "setpoint_inband_jerk_rms_m_per_s3",
            Metric::SetpointJerkRms => "setpoint_jerk_rms_m_per_s3",
            Metric::SaturatedCommands => "saturated_commands",
            Metric::NoiseReductionPct => "noise_reduction_pct",
            Metric::NoiseFloorMgal => "noise_floor_mgal",
            Metric::JerkWeight => "jerk_weight",
            Metric::StdCompensatedMgal => return write!(f, "std_{PARETO_RESPONSE}_mgal"),
        };
        f.write_str(name)
    }
}

/// The `planner` column: a planner mode at its defaults, or the optimal planner at a swept λ.
#[derive(Clone, Debug, PartialEq)]
pub enum Planner {
    /// An item of the Planner's `mode` enumeration.
    Mode(String),
    /// [`PARETO_PLANNER`] with `planner.jerk_weight` = λ.
    Swept(f64),
}

impl fmt::Display for Planner {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Planner::Mode(m) => f.write_str(m),
            Planner::Swept(lambda) => write!(f, "{PARETO_PLANNER}@jerk_weight={lambda:e}"),
        }
    }
}

/// The `planner` column of a Pareto sweep row.
pub fn pareto_label(lambda: f64) -> String {
    Planner::Swept(lambda).to_string()
}

/// The runs a row summarises: case, gravimeter sampling, planner, estimator on/off.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// The case's label.
    pub case: String,
    /// An item of the SensorSuite's `gravimeter_sampling` enumeration.
    pub sampling: String,
    pub planner: Planner,
    pub estimator: bool,
}

impl Group {
    /// The group of a planner mode (estimator `on`/`off`).
    pub fn new(case: &str, sampling: &str, planner: &str, estimator: bool) -> Group {
        Group {
            case: case.to_string(),
            sampling: sampling.to_string(),
            planner: Planner::Mode(planner.to_string()),
            estimator,
        }
    }
}

/// What a row is: the first seven columns of `summary.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Key {
    pub table: Table,
    /// None for the noise floor, which belongs to no runs.
    pub group: Option<Group>,
    /// None where the stencil plays no part (altitudes, mechanism).
    pub stencil: Option<Stencil>,
    pub metric: Metric,
}

/// One row: its key, the interval over seeds in the metric's unit, the paper's value (NaN
/// where it gives none).
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub key: Key,
    pub n: usize,
    pub value: f64,
    pub ci_low: f64,
    pub ci_high: f64,
    pub paper: f64,
}

impl Row {
    /// A row of `iv` scaled by `scale` (to the metric's unit).
    pub fn of(key: Key, iv: Interval, scale: f64, paper: f64) -> Row {
        Row {
            key,
            n: iv.n,
            value: iv.mean * scale,
            ci_low: iv.low() * scale,
            ci_high: iv.high() * scale,
            paper,
        }
    }
}

/// Every row of a survey, in the order of `summary.csv`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    pub rows: Vec<Row>,
}

impl Summary {
    /// The row with `key`.
    pub fn get(&self, key: &Key) -> Option<&Row> {
        self.rows.iter().find(|r| r.key == *key)
    }

    /// The row of `group` in `table` with `stencil` and `metric`.
    pub fn at(
        &self,
        table: Table,
        group: &Group,
        stencil: Option<Stencil>,
        metric: Metric,
    ) -> Option<&Row> {
        self.rows.iter().find(|r| {
            r.key.table == table
                && r.key.group.as_ref() == Some(group)
                && r.key.stencil == stencil
                && r.key.metric == metric
        })
    }

    /// The response models that have rows, in order of first appearance.
    pub fn responses(&self) -> Vec<ResponseModel> {
        let mut seen = Vec::new();
        for r in &self.rows {
            match r.key.table {
                Table::Response(m) if !seen.contains(&m) => seen.push(m),
                Table::Response(_)
                | Table::Table2
                | Table::Stencil
                | Table::Signal
                | Table::Altitude
                | Table::Mechanism
                | Table::Ablation
                | Table::Floor
                | Table::Pareto => {}
            }
        }
        seen
    }

    /// The Pareto rows of case `case`, and their planners in order of first appearance.
    pub fn pareto(&self, case: &str) -> (Vec<&Row>, Vec<Planner>) {
        let rows: Vec<&Row> = self
            .rows
            .iter()
            .filter(|r| {
                r.key.table == Table::Pareto && r.key.group.as_ref().is_some_and(|g| g.case == case)
            })
            .collect();
        let mut planners: Vec<Planner> = Vec::new();
        for r in &rows {
            if let Some(g) = &r.key.group {
                if !planners.contains(&g.planner) {
                    planners.push(g.planner.clone());
                }
            }
        }
        (rows, planners)
    }
}

/// The row of `planner` with `metric` among one case's Pareto rows (see [`Summary::pareto`]).
pub fn pareto_row<'a>(rows: &[&'a Row], planner: &Planner, metric: Metric) -> Option<&'a Row> {
    rows.iter().copied().find(|r| {
        r.key.metric == metric && r.key.group.as_ref().is_some_and(|g| g.planner == *planner)
    })
}
