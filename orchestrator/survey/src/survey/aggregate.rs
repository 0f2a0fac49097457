//! The survey's runs aggregated into the [`Summary`]'s rows: intervals over seeds per group
//! (case, sampling, planner, estimator) for every table, the estimator's ablation, the
//! analytic noise floor, and the Pareto rows. Pure computation: no file is written here.

use std::collections::BTreeMap;

use super::error::SurveyError;
use super::runner::{ResponseStats, RunResult, RESOLUTION};
use super::scenario::Scenario;
use super::sensors::SensorParams;
use super::student::Interval;
use super::summary::{self, Group, Metric, Planner, Row, Summary, Table, PARETO_RESPONSE};
use crate::reduce::{noise_floor, ResponseModel, Stencil, MGAL};

/// Confidence level of every interval.
pub const LEVEL: f64 = 0.95;

/// The 3-point stencil of the headline rows.
const THREE: Option<Stencil> = Some(Stencil::ThreePoint);

/// What the aggregation needs besides the runs.
pub struct Setup<'a> {
    pub scenario: &'a Scenario,
    /// The SensorSuite parameters of the survey's runs (before per-run sweeps).
    pub sensors: &'a SensorParams,
    pub planners: &'a [String],
    pub headline: &'a str,
}

/// Every row of the survey: the tables' rows of `results`, then the Pareto rows of the
/// survey's planners beside the sweep's runs `pareto` (none when the sweep was not run).
pub fn summary(
    setup: &Setup<'_>,
    results: &[RunResult],
    pareto: &[(f64, Vec<RunResult>)],
) -> Result<Summary, SurveyError> {
    let mut rows = table_rows(setup, results)?;
    rows.extend(pareto_rows(setup, results, pareto));
    Ok(Summary { rows })
}

/// The analytic depth+gravimeter+rate noise floor of a stationary vehicle with the SensorSuite
/// parameters `sensors` (σ's, sample rate, lever arm, free-water gradient) at θ_eq (m/s²).
pub fn floor(sensors: &SensorParams, stencil: Stencil, speed: f64) -> Result<f64, SurveyError> {
    let spec = sensors.noise_floor_spec(stencil, speed / RESOLUTION);
    noise_floor(&spec)
        .map(|f| f.total)
        .map_err(|source| SurveyError::Reduce {
            label: "noise floor".into(),
            source,
        })
}

/// A group of runs: case index, sampling, planner, estimator.
type Key = (usize, String, String, bool);

fn group(results: &[RunResult]) -> BTreeMap<Key, Vec<&RunResult>> {
    let mut g: BTreeMap<Key, Vec<&RunResult>> = BTreeMap::new();
    for r in results {
        let s = &r.spec;
        g.entry((s.case, s.sampling.clone(), s.planner.clone(), s.estimator))
            .or_default()
            .push(r);
    }
    for v in g.values_mut() {
        v.sort_by_key(|r| r.spec.seed);
    }
    g
}

/// The rows of the tables, in the order of `summary.csv`.
struct Rows<'a> {
    scenario: &'a Scenario,
    rows: Vec<Row>,
}

/// Where a row goes: its table, stencil and metric.
type At = (Table, Option<Stencil>, Metric);

impl Rows<'_> {
    /// A row of group `k`: `iv` scaled by `scale` to the metric's unit.
    fn push(
        &mut self,
        k: &Key,
        (table, stencil, metric): At,
        iv: Interval,
        scale: f64,
        paper: f64,
    ) {
        let key = summary::Key {
            table,
            group: Some(Group::new(&self.scenario.cases[k.0].label, &k.1, &k.2, k.3)),
            stencil,
            metric,
        };
        self.rows.push(Row::of(key, iv, scale, paper));
    }

    /// A row of the interval of `values` over seeds (no paper value).
    fn of(&mut self, k: &Key, at: At, values: &[f64], scale: f64) {
        self.push(k, at, Interval::of(values, LEVEL), scale, f64::NAN);
    }

    /// A row whose value is `value` exactly (a count, an extreme), with the `n` of `base`.
    fn exact(&mut self, k: &Key, at: At, value: f64, base: Interval, scale: f64) {
        let iv = Interval {
            mean: value,
            half_width: 0.0,
            ..base
        };
        self.push(k, at, iv, scale, f64::NAN);
    }
}

fn table_rows(setup: &Setup<'_>, results: &[RunResult]) -> Result<Vec<Row>, SurveyError> {
    let g = group(results);
    let sc = setup.scenario;
    let mut rows = Rows {
        scenario: sc,
        rows: Vec::new(),
    };
    for (k, runs) in &g {
        stencil_rows(&mut rows, k, runs);
        response_rows(&mut rows, k, runs)?;
        signal_rows(&mut rows, k, runs);
        altitude_rows(&mut rows, k, runs);
        mechanism_rows(&mut rows, k, runs);
    }
    ablation_rows(&mut rows, &g);
    let mut rows = rows.rows;
    rows.extend(floor_rows(setup)?);
    Ok(rows)
}

/// Table II (3-point) and the 5-point stencil: std, mean and true mean; the paper's values
/// beside the 3-point rows with the estimator on.
fn stencil_rows(rows: &mut Rows<'_>, k: &Key, runs: &[&RunResult]) {
    let paper = &rows.scenario.paper;
    let nan = f64::NAN;
    for stencil in Stencil::ALL {
        let pick = |r: &RunResult| match stencil {
            Stencil::ThreePoint => r.three_point,
            Stencil::FivePoint => r.five_point,
        };
        let std: Vec<f64> = runs.iter().map(|r| pick(r).std).collect();
        let mean: Vec<f64> = runs.iter().map(|r| pick(r).mean).collect();
        let truth: Vec<f64> = runs.iter().map(|r| pick(r).mean_true).collect();
        let table = Table::of_stencil(stencil);
        let with_paper = k.3 && stencil == Stencil::ThreePoint;
        let of_paper = |values: &BTreeMap<String, f64>| {
            if with_paper {
                values.get(&k.2).copied().unwrap_or(nan)
            } else {
                nan
            }
        };
        let (p_std, p_mean) = (of_paper(&paper.std_mgal), of_paper(&paper.mean_mgal));
        let st = Some(stencil);
        let mgal = 1.0 / MGAL;
        let iv = |v: &[f64]| Interval::of(v, LEVEL);
        rows.push(k, (table, st, Metric::StdMgal), iv(&std), mgal, p_std);
        rows.push(k, (table, st, Metric::MeanMgal), iv(&mean), mgal, p_mean);
        rows.push(k, (table, st, Metric::MeanTrueMgal), iv(&truth), mgal, nan);
    }
}

/// The raw reduction compensated with each estimated response: std, mean, the estimated
/// delay and time constant (with their spread over seeds and mean per-run half width), and
/// the counts of poorly determined and failed estimates.
fn response_rows(rows: &mut Rows<'_>, k: &Key, runs: &[&RunResult]) -> Result<(), SurveyError> {
    let models: Vec<String> = runs
        .first()
        .map(|r| r.responses.iter().map(|x| x.model.clone()).collect())
        .unwrap_or_default();
    for (mi, model) in models.iter().enumerate() {
        let get = |f: &dyn Fn(&ResponseStats) -> f64| -> Vec<f64> {
            runs.iter()
                .filter_map(|r| r.responses.get(mi).map(f))
                .filter(|v| v.is_finite())
                .collect()
        };
        let model: ResponseModel = model.parse().map_err(|source| SurveyError::Reduce {
            label: format!("response model of a run: `{model}`"),
            source,
        })?;
        let table = Table::Response(model);
        let mgal = 1.0 / MGAL;
        for (metric, vals, scale) in [
            (Metric::StdMgal, get(&|x| x.stats.std), mgal),
            (Metric::MeanMgal, get(&|x| x.stats.mean), mgal),
            (Metric::DelayMs, get(&|x| x.delay[0]), 1e3),
            (
                Metric::DelayHalfWidthMs,
                get(&|x| 0.5 * (x.delay[2] - x.delay[1])),
                1e3,
            ),
            (Metric::TimeConstantS, get(&|x| x.time_constant[0]), 1.0),
            (
                Metric::TimeConstantHalfWidthS,
                get(&|x| 0.5 * (x.time_constant[2] - x.time_constant[1])),
                1.0,
            ),
        ] {
            if vals.is_empty() {
                continue;
            }
            rows.of(k, (table, THREE, metric), &vals, scale);
            if let Some((min, max)) = metric.spread() {
                let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
                let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let base = Interval::of(&vals, LEVEL);
                for (m, v) in [(min, lo), (max, hi)] {
                    rows.exact(k, (table, THREE, m), v, base, scale);
                }
            }
        }
        for (metric, flags) in [
            (
                Metric::PoorlyDeterminedRuns,
                get(&|x| f64::from(u8::from(x.poorly_determined))),
            ),
            (
                Metric::FailedRuns,
                get(&|x| f64::from(u8::from(x.error.is_some()))),
            ),
        ] {
            let count = flags.iter().sum::<f64>();
            let base = Interval::of(&flags, LEVEL);
            rows.exact(k, (table, THREE, metric), count, base, 1.0);
        }
    }
    Ok(())
}

/// The true peak in the window and the recovered anomaly there.
fn signal_rows(rows: &mut Rows<'_>, k: &Key, runs: &[&RunResult]) {
    let peak: Vec<f64> = runs.iter().map(|r| r.peak_true).collect();
    let at: Vec<f64> = runs.iter().map(|r| r.recovered_at_peak).collect();
    let mgal = 1.0 / MGAL;
    rows.of(k, (Table::Signal, THREE, Metric::PeakTrueMgal), &peak, mgal);
    let metric = Metric::RecoveredAtPeakMgal;
    rows.of(k, (Table::Signal, THREE, metric), &at, mgal);
}

/// The lowest altitude of each run (mean and minimum over seeds), the runs below the safety
/// floor and below the seafloor, and the mean altitude over the window.
fn altitude_rows(rows: &mut Rows<'_>, k: &Key, runs: &[&RunResult]) {
    let alt: Vec<f64> = runs.iter().map(|r| r.min_altitude).collect();
    let min_alt = alt.iter().cloned().fold(f64::INFINITY, f64::min);
    let iv = Interval::of(&alt, LEVEL);
    let t = Table::Altitude;
    rows.push(k, (t, None, Metric::MinAltitudeMeanM), iv, 1.0, f64::NAN);
    let over_seeds = (t, None, Metric::MinAltitudeOverSeedsM);
    rows.exact(k, over_seeds, min_alt, iv, 1.0);
    let floor_m = rows.scenario.survey.altitude_min_safe;
    for (metric, limit) in [
        (Metric::RunsBelowSafetyFloor, floor_m),
        (Metric::RunsBelowSeafloor, 0.0),
    ] {
        let count = alt.iter().filter(|&&a| a < limit).count() as f64;
        rows.exact(k, (t, None, metric), count, iv, 1.0);
    }
    let mean_alt: Vec<f64> = runs.iter().map(|r| r.mean_altitude_window).collect();
    rows.of(k, (t, None, Metric::MeanAltitudeM), &mean_alt, 1.0);
}

/// The mechanism behind the noise: the vehicle's and the setpoint's jerk, saturated commands.
fn mechanism_rows(rows: &mut Rows<'_>, k: &Key, runs: &[&RunResult]) {
    for (metric, f) in [
        (
            Metric::InbandJerkRms,
            (|r: &RunResult| r.inband_jerk_rms) as fn(&RunResult) -> f64,
        ),
        (Metric::SetpointInbandJerkRms, |r| {
            r.setpoint_inband_jerk_rms
        }),
        (Metric::SetpointJerkRms, |r| r.setpoint_jerk_rms),
        (Metric::SaturatedCommands, |r| r.saturated_commands),
    ] {
        let v: Vec<f64> = runs.iter().map(|r| f(r)).collect();
        rows.of(k, (Table::Mechanism, None, metric), &v, 1.0);
    }
}

/// Per-seed noise reduction by the estimator, % (paired by seed).
fn reductions(on: &[&RunResult], off: &[&RunResult], stencil: Stencil) -> Vec<f64> {
    let pick = |r: &RunResult| match stencil {
        Stencil::ThreePoint => r.three_point.std,
        Stencil::FivePoint => r.five_point.std,
    };
    on.iter()
        .filter_map(|a| {
            off.iter()
                .find(|b| b.spec.seed == a.spec.seed)
                .map(|b| 100.0 * (1.0 - pick(a) / pick(b)))
        })
        .collect()
}

/// The estimator's noise reduction of every group with the estimator on against its group
/// with it off (the paper's value beside the 3-point rows).
fn ablation_rows(rows: &mut Rows<'_>, g: &BTreeMap<Key, Vec<&RunResult>>) {
    let paper = rows.scenario.paper.estimator_noise_reduction_pct;
    for (k, on) in g.iter().filter(|(k, _)| k.3) {
        let off_key = (k.0, k.1.clone(), k.2.clone(), false);
        let Some(off) = g.get(&off_key) else {
            continue;
        };
        for stencil in Stencil::ALL {
            let red = reductions(on, off, stencil);
            let p = if stencil == Stencil::ThreePoint {
                paper.unwrap_or(f64::NAN)
            } else {
                f64::NAN
            };
            let iv = Interval::of(&red, LEVEL);
            let metric = Metric::NoiseReductionPct;
            rows.push(k, (Table::Ablation, Some(stencil), metric), iv, 1.0, p);
        }
    }
}

/// The analytic noise floor of each stencil (no group), beside the paper's constant depth.
fn floor_rows(setup: &Setup<'_>) -> Result<Vec<Row>, SurveyError> {
    let sc = setup.scenario;
    let paper = sc.paper.std_mgal.get("constant_depth").copied();
    Stencil::ALL
        .into_iter()
        .map(|stencil| {
            let f = floor(setup.sensors, stencil, sc.track.speed)? / MGAL;
            Ok(Row {
                key: summary::Key {
                    table: Table::Floor,
                    group: None,
                    stencil: Some(stencil),
                    metric: Metric::NoiseFloorMgal,
                },
                n: 0,
                value: f,
                ci_low: f,
                ci_high: f,
                paper: paper.unwrap_or(f64::NAN),
            })
        })
        .collect()
}

/// The Pareto metrics of one group of runs (same case, planner, λ; headline sampling,
/// estimator on): (metric, interval over seeds, scale to the CSV's unit).
fn pareto_metrics(runs: &[&RunResult], floor_m: f64) -> Vec<(Metric, Interval, f64)> {
    let mgal = 1.0 / MGAL;
    let of = |f: &dyn Fn(&RunResult) -> f64| -> Interval {
        let v: Vec<f64> = runs
            .iter()
            .map(|r| f(r))
            .filter(|v| v.is_finite())
            .collect();
        Interval::of(&v, LEVEL)
    };
    let n_exact = |value: f64| Interval {
        n: runs.len(),
        mean: value,
        half_width: 0.0,
        ..Interval::of(&[], LEVEL)
    };
    let label = PARETO_RESPONSE.label();
    let compensated = |r: &RunResult| {
        r.responses
            .iter()
            .find(|x| x.model == label)
            .map_or(f64::NAN, |x| x.stats.std)
    };
    let min_alt = runs
        .iter()
        .map(|r| r.min_altitude)
        .fold(f64::INFINITY, f64::min);
    let below = |limit: f64| runs.iter().filter(|r| r.min_altitude < limit).count() as f64;
    vec![
        (Metric::StdMgal, of(&|r| r.three_point.std), mgal),
        (Metric::StdCompensatedMgal, of(&compensated), mgal),
        (Metric::MeanAltitudeM, of(&|r| r.mean_altitude_window), 1.0),
        (Metric::MeanTrueMgal, of(&|r| r.three_point.mean_true), mgal),
        (Metric::MinAltitudeOverSeedsM, n_exact(min_alt), 1.0),
        (Metric::RunsBelowSafetyFloor, n_exact(below(floor_m)), 1.0),
        (Metric::RunsBelowSeafloor, n_exact(below(0.0)), 1.0),
    ]
}

/// The groups of the Pareto rows of case `case`: every planner of the survey at the headline
/// sampling (estimator on), then the optimal planner at each swept λ.
fn pareto_groups<'r>(
    setup: &Setup<'_>,
    case: usize,
    results: &'r [RunResult],
    pareto: &'r [(f64, Vec<RunResult>)],
) -> Vec<(Planner, Vec<&'r RunResult>)> {
    let mut groups: Vec<(Planner, Vec<&RunResult>)> = Vec::new();
    for p in setup.planners {
        let runs: Vec<&RunResult> = results
            .iter()
            .filter(|r| {
                r.spec.case == case
                    && r.spec.estimator
                    && r.spec.sampling == setup.headline
                    && r.spec.planner == *p
            })
            .collect();
        if !runs.is_empty() {
            groups.push((Planner::Mode(p.clone()), runs));
        }
    }
    for (lambda, runs) in pareto {
        let runs: Vec<&RunResult> = runs.iter().filter(|r| r.spec.case == case).collect();
        groups.push((Planner::Swept(*lambda), runs));
    }
    groups
}

/// The `pareto` rows of summary.csv, per case (none when the sweep was not run).
fn pareto_rows(
    setup: &Setup<'_>,
    results: &[RunResult],
    pareto: &[(f64, Vec<RunResult>)],
) -> Vec<Row> {
    let floor_m = setup.scenario.survey.altitude_min_safe;
    let mut rows = Vec::new();
    if pareto.is_empty() {
        return rows;
    }
    for (case, c) in setup.scenario.cases.iter().enumerate() {
        for (planner, runs) in pareto_groups(setup, case, results, pareto) {
            let mut metrics = pareto_metrics(&runs, floor_m);
            if let Planner::Swept(l) = planner {
                let iv = Interval {
                    n: runs.len(),
                    mean: l,
                    half_width: 0.0,
                    ..Interval::of(&[], LEVEL)
                };
                metrics.insert(0, (Metric::JerkWeight, iv, 1.0));
            }
            let group = Group {
                case: c.label.clone(),
                sampling: setup.headline.to_string(),
                planner,
                estimator: true,
            };
            for (metric, iv, scale) in metrics {
                let key = summary::Key {
                    table: Table::Pareto,
                    group: Some(group.clone()),
                    stencil: THREE,
                    metric,
                };
                rows.push(Row::of(key, iv, scale, f64::NAN));
            }
        }
    }
    rows
}
