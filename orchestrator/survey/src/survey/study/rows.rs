//! The study's result: one row per sweep value and planner, aggregated over the seeds.

use serde::Serialize;

use super::clearance::{safe_clearances, GridPoint, SafeClearance};
use super::kind::SweepKind;
use super::plan::StudyPlan;
use super::sweeps::{Point, Sweep};
use crate::reduce::{ResponseModel, MGAL};
use crate::survey::aggregate::LEVEL;
use crate::survey::runner::{ResponseStats, RunResult};
use crate::survey::student::Interval;

/// One row of a sweep's CSV.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyRow {
    pub sweep: SweepKind,
    pub parameter: String,
    pub value: f64,
    pub planner: String,
    pub n: usize,
    pub std_mgal: f64,
    pub std_ci_low: f64,
    pub std_ci_high: f64,
    /// √(std² − reference²), reference = the sweep's first value (timing offset) or the floor.
    pub excess_mgal: f64,
    pub inband_jerk_rms: f64,
    /// Eq 8's prediction of the excess (timing offset only; NaN otherwise).
    pub predicted_mgal: f64,
    pub min_altitude_m: f64,
    /// Mean rms slope of the seafloor along the line over the seeds.
    pub seafloor_rms_slope: f64,
    /// Delay estimated from the data (`delay` response), ms: mean over seeds and interval,
    /// min and max over seeds; the expected value d + T/2 (response_delay only).
    pub delay_hat_ms: f64,
    pub delay_hat_ci_low_ms: f64,
    pub delay_hat_ci_high_ms: f64,
    pub delay_hat_min_ms: f64,
    pub delay_hat_max_ms: f64,
    pub expected_delay_ms: f64,
    /// Std with the estimated delay applied (mGal) and its interval.
    pub compensated_std_mgal: f64,
    pub compensated_ci_low: f64,
    pub compensated_ci_high: f64,
    /// Runs whose lowest true altitude went below the safety floor (`altitude_min_safe`);
    /// only the prior-map sweeps have this column, the others' CSVs stay as they were.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub below_floor: Option<usize>,
    /// The prior map's depth-error rms and footprint (m) the row flew on; only the sweep that
    /// crosses maps (`map_clearance`) has these columns.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map_rms_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map_footprint_m: Option<f64>,
}

/// One sweep's rows (planner by planner, value by value) and the planners it ran.
pub(super) struct SweepResult<'a> {
    pub(super) sweep: &'a Sweep,
    pub(super) planners: &'a [String],
    pub(super) rows: Vec<StudyRow>,
    /// A sweep that crosses maps: the smallest safe value, map by map (else empty).
    pub(super) safe: Vec<SafeClearance>,
}

/// What a study's runs came to, sweep by sweep.
pub(super) struct StudyResult<'a> {
    /// Analytic noise floor of the 3-point stencil (m/s²).
    pub(super) floor: f64,
    /// The scenario's safety floor `altitude_min_safe` (m).
    pub(super) safety_floor: f64,
    /// Runs aggregated.
    pub(super) runs: usize,
    pub(super) sweeps: Vec<SweepResult<'a>>,
}

impl StudyResult<'_> {
    /// Every row, sweep after sweep.
    pub(super) fn into_rows(self) -> Vec<StudyRow> {
        self.sweeps.into_iter().flat_map(|s| s.rows).collect()
    }
}

/// Aggregate `results` (the runs of `plan`, in order) over the seeds. `floor` (m/s²) is the
/// excess's reference where the sweep has no own; `sample_rate` (Hz) gives the T/2 of the
/// expected delay.
pub(super) fn aggregate<'a>(
    plan: &'a StudyPlan,
    results: &[RunResult],
    floor: f64,
    sample_rate: f64,
) -> StudyResult<'a> {
    let sweeps = (0..plan.list.len())
        .map(|si| sweep_result(plan, si, results, floor, sample_rate))
        .collect();
    StudyResult {
        floor,
        safety_floor: plan.safety_floor,
        runs: results.len(),
        sweeps,
    }
}

/// The rows of the plan's sweep `si`, planner by planner, point by point.
fn sweep_result<'a>(
    plan: &'a StudyPlan,
    si: usize,
    results: &[RunResult],
    floor: f64,
    sample_rate: f64,
) -> SweepResult<'a> {
    let sw = &plan.list[si];
    let planners = sw.planners(&plan.planners);
    let mut rows = Vec::new();
    for p in planners {
        let mut reference = None;
        for (vi, pt) in sw.points().into_iter().enumerate() {
            let runs: Vec<&RunResult> = plan
                .specs
                .iter()
                .zip(results)
                .filter(|((a, b, s), _)| *a == si && *b == vi && &s.planner == p)
                .map(|(_, r)| r)
                .collect();
            let std: Vec<f64> = runs.iter().map(|r| r.three_point.std).collect();
            let iv = Interval::of(&std, LEVEL);
            let base = match sw.kind {
                SweepKind::TimingOffset => *reference.get_or_insert(iv.mean),
                SweepKind::Roughness
                | SweepKind::Bandwidth
                | SweepKind::EstimatorGains
                | SweepKind::SmoothingTime
                | SweepKind::ResponseDelay
                | SweepKind::PriorMapRms
                | SweepKind::PriorMapFootprint
                | SweepKind::MapClearance => floor,
            };
            let mut r = row(sw, p, pt, &runs, &iv, base, sample_rate);
            if sw.kind.varies_prior_map() {
                let floor = plan.safety_floor;
                r.below_floor = Some(runs.iter().filter(|r| r.min_altitude < floor).count());
            }
            rows.push(r);
        }
    }
    let safe = if sw.kind.crosses_maps() {
        safe_clearances(&grid_points(&rows))
    } else {
        Vec::new()
    };
    SweepResult {
        sweep: sw,
        planners,
        rows,
        safe,
    }
}

/// The rows of a sweep that crosses maps as the derived table reads them (rows without a map
/// or a below-floor count are left out).
fn grid_points(rows: &[StudyRow]) -> Vec<GridPoint<'_>> {
    rows.iter()
        .filter_map(|r| {
            Some(GridPoint {
                map_rms_m: r.map_rms_m?,
                map_footprint_m: r.map_footprint_m?,
                planner: &r.planner,
                value: r.value,
                n: r.n,
                below_floor: r.below_floor?,
                min_altitude_m: r.min_altitude_m,
                std_mgal: r.std_mgal,
            })
        })
        .collect()
}

/// The row of `sw` at `pt` for planner `p` from its runs; `iv` is their std's interval,
/// `base` the reference of the excess (both m/s²).
fn row(
    sw: &Sweep,
    p: &str,
    pt: Point,
    runs: &[&RunResult],
    iv: &Interval,
    base: f64,
    sample_rate: f64,
) -> StudyRow {
    let value = pt.value;
    let mean = |f: fn(&RunResult) -> f64| {
        runs.iter().map(|r| f(r)).sum::<f64>() / runs.len().max(1) as f64
    };
    let jerk = mean(|r| r.inband_jerk_rms);
    let excess = (iv.mean.powi(2) - base.powi(2)).max(0.0).sqrt();
    let predicted = if sw.kind.predicts_excess() {
        value * jerk
    } else {
        f64::NAN
    };
    let expected_delay_ms = if sw.kind.estimates_delay() {
        value * 1e3 + 0.5e3 / sample_rate
    } else {
        f64::NAN
    };
    let delay = DelayStats::of(runs);
    StudyRow {
        sweep: sw.kind,
        parameter: sw.parameter.into(),
        value,
        planner: p.to_string(),
        n: iv.n,
        std_mgal: iv.mean / MGAL,
        std_ci_low: iv.low() / MGAL,
        std_ci_high: iv.high() / MGAL,
        excess_mgal: excess / MGAL,
        inband_jerk_rms: jerk,
        predicted_mgal: predicted / MGAL,
        min_altitude_m: runs
            .iter()
            .map(|r| r.min_altitude)
            .fold(f64::INFINITY, f64::min),
        seafloor_rms_slope: mean(|r| r.seafloor_rms_slope),
        delay_hat_ms: delay.hat.mean,
        delay_hat_ci_low_ms: delay.hat.low(),
        delay_hat_ci_high_ms: delay.hat.high(),
        delay_hat_min_ms: delay.min_ms,
        delay_hat_max_ms: delay.max_ms,
        expected_delay_ms,
        compensated_std_mgal: delay.compensated.mean,
        compensated_ci_low: delay.compensated.low(),
        compensated_ci_high: delay.compensated.high(),
        below_floor: None,
        map_rms_m: pt.map.map(|m| m.rms_m),
        map_footprint_m: pt.map.map(|m| m.footprint_m),
    }
}

/// The delay estimated by the runs' `delay` responses.
struct DelayStats {
    /// Over the seeds, ms.
    hat: Interval,
    min_ms: f64,
    max_ms: f64,
    /// The std with the estimated delay applied, mGal.
    compensated: Interval,
}

impl DelayStats {
    fn of(runs: &[&RunResult]) -> DelayStats {
        let label = ResponseModel::Delay.label();
        let resp: Vec<&ResponseStats> = runs
            .iter()
            .filter_map(|r| r.responses.iter().find(|x| x.model == label))
            .collect();
        let dh: Vec<f64> = resp.iter().map(|x| x.delay[0] * 1e3).collect();
        let cs: Vec<f64> = resp.iter().map(|x| x.stats.std / MGAL).collect();
        DelayStats {
            hat: Interval::of(&dh, LEVEL),
            min_ms: dh.iter().cloned().fold(f64::INFINITY, f64::min),
            max_ms: dh.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            compensated: Interval::of(&cs, LEVEL),
        }
    }
}
