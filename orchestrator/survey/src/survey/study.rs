//! `drape study`: small sweeps around the case study, each a CSV and a plot in
//! `<out>/<scenario>/study/`, plus `study/summary.md`.
//!
//! * `timing_offset`: gravimeter delay d with the `stencil_matched` sampling (whose own
//!   offset is zero, so the effective offset is exactly −d): the excess noise
//!   √(std² − std(d = 0)²) against d, beside eq 8's prediction d·rms(in-band jerk).
//! * `roughness`: the seafloor's rms height.
//! * `bandwidth`: the PD controller's natural frequency ω_n (the EstimatorController's
//!   `design_omega_n` with `gains_from_design`; its `design_zeta` 0.7).
//! * `estimator_gains`: the controller's own L1, L2 (start values) scaled by a common factor.
//! * `smoothing_time`: the smoothed planner's transition length t_f (= update period, and
//!   t_predict ≥ t_f): longer transitions move the setpoint's jerk below the filter's cutoff.
//! * `response_delay`: gravimeter delay d with the default `interval_mean` sampling and the
//!   delay estimated from the data (docs/post-processing.md): δ̂ against d + T/2, and the
//!   compensated std.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

use super::plot::{self, Curve, CurveKind};
use super::report::{
    collect, create_dir, prepare, progress_bar, write_csv, write_text, HEADLINE_SAMPLING, LEVEL,
    ZERO_OFFSET_SAMPLING,
};
use super::runner::{
    default_system_path, RunResult, RunSpec, Survey, CONTROLLER, PLANNER, SENSORS,
};
use super::student::Interval;
use super::SurveyError;
use crate::reduce::MGAL;
use drape_engine::LoadOptions;

/// What a sweep varies. Every use matches on it exhaustively, so a new sweep cannot fall into
/// another's handling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SweepKind {
    /// `sensors.gravimeter_delay` with a zero-offset gravimeter (eq 8's excess noise).
    TimingOffset,
    /// The seafloor's rms height.
    Roughness,
    /// The controller's natural frequency (C1, C2 from ω_n, ζ = 0.7).
    Bandwidth,
    /// A factor on both observer gains L1, L2.
    EstimatorGains,
    /// The smoothed planner's t_f = update period.
    SmoothingTime,
    /// `sensors.gravimeter_delay` with the default gravimeter, the delay estimated.
    ResponseDelay,
}

impl SweepKind {
    /// Every sweep, in the study's order.
    pub const ALL: [SweepKind; 6] = [
        SweepKind::TimingOffset,
        SweepKind::Roughness,
        SweepKind::Bandwidth,
        SweepKind::EstimatorGains,
        SweepKind::SmoothingTime,
        SweepKind::ResponseDelay,
    ];

    /// The name on the command line and in file names.
    pub const fn name(self) -> &'static str {
        match self {
            SweepKind::TimingOffset => "timing_offset",
            SweepKind::Roughness => "roughness",
            SweepKind::Bandwidth => "bandwidth",
            SweepKind::EstimatorGains => "estimator_gains",
            SweepKind::SmoothingTime => "smoothing_time",
            SweepKind::ResponseDelay => "response_delay",
        }
    }

    /// The sweep varies a timing offset against a zero-offset gravimeter: its excess noise is
    /// compared with eq 8's prediction (d · rms in-band jerk).
    pub const fn predicts_excess(self) -> bool {
        match self {
            SweepKind::TimingOffset => true,
            SweepKind::Roughness
            | SweepKind::Bandwidth
            | SweepKind::EstimatorGains
            | SweepKind::SmoothingTime
            | SweepKind::ResponseDelay => false,
        }
    }

    /// The sweep varies the gravimeter's delay and reports the delay estimated from the data.
    pub const fn estimates_delay(self) -> bool {
        match self {
            SweepKind::ResponseDelay => true,
            SweepKind::TimingOffset
            | SweepKind::Roughness
            | SweepKind::Bandwidth
            | SweepKind::EstimatorGains
            | SweepKind::SmoothingTime => false,
        }
    }

    /// The sweep named `name`, if any.
    pub fn from_name(name: &str) -> Option<SweepKind> {
        SweepKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// The sweeps' names, in order.
pub const SWEEPS: [&str; 6] = [
    SweepKind::TimingOffset.name(),
    SweepKind::Roughness.name(),
    SweepKind::Bandwidth.name(),
    SweepKind::EstimatorGains.name(),
    SweepKind::SmoothingTime.name(),
    SweepKind::ResponseDelay.name(),
];

/// Options of [`study`].
#[derive(Clone, Debug)]
pub struct StudyOptions {
    pub scenario: String,
    pub seeds: u32,
    pub out_dir: PathBuf,
    pub system: PathBuf,
    pub load: LoadOptions,
    pub track_length: Option<f64>,
    /// Subset of [`SWEEPS`] (default all).
    pub sweeps: Option<Vec<String>>,
    /// Use only the first `values` values of each sweep (tiny CI version); None = all.
    pub max_values: Option<usize>,
    pub progress: bool,
    /// As [`super::SurveyOptions::interrupt`].
    pub interrupt: Option<drape_engine::output::Interrupt>,
    /// Overrides for every run (`--set`, `--set-file`), applied before each sweep's own.
    pub extra: Vec<(String, String)>,
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            scenario: "magma_chamber".into(),
            seeds: 3,
            out_dir: PathBuf::from("results"),
            system: default_system_path(),
            load: LoadOptions::from_env(),
            track_length: None,
            sweeps: None,
            max_values: None,
            progress: true,
            interrupt: None,
            extra: Vec::new(),
        }
    }
}

impl Serialize for SweepKind {
    /// As its [`SweepKind::name`] (the `sweep` column of a sweep's CSV).
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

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
}

struct Sweep {
    kind: SweepKind,
    name: &'static str,
    parameter: &'static str,
    x_desc: &'static str,
    values: Vec<f64>,
    sampling: String,
    /// Only these planners (None: all).
    planners: Option<Vec<String>>,
}

fn sweeps(opt: &StudyOptions) -> Result<Vec<Sweep>, SurveyError> {
    let all = vec![
        Sweep {
            kind: SweepKind::TimingOffset,
            name: SweepKind::TimingOffset.name(),
            parameter: "sensors.gravimeter_delay (s), sampling stencil_matched",
            x_desc: "gravimeter timing offset d (s)",
            values: vec![0.0, 0.025, 0.05, 0.1, 0.2],
            sampling: ZERO_OFFSET_SAMPLING.into(),
            planners: None,
        },
        Sweep {
            kind: SweepKind::Roughness,
            name: SweepKind::Roughness.name(),
            parameter: "seafloor rms height (m)",
            x_desc: "seafloor rms height (m)",
            values: vec![0.0, 10.0, 30.0, 60.0, 100.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
        },
        Sweep {
            kind: SweepKind::Bandwidth,
            name: SweepKind::Bandwidth.name(),
            parameter: "controller natural frequency ω_n (rad/s), ζ = 0.7",
            x_desc: "controller ω_n (rad/s)",
            values: vec![0.1, 0.15, 0.2, 0.3, 0.4],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
        },
        Sweep {
            kind: SweepKind::EstimatorGains,
            name: SweepKind::EstimatorGains.name(),
            parameter: "log10 of the factor on both observer gains L1, L2",
            x_desc: "log10(gain factor on L1, L2)",
            values: vec![-1.0, -0.5, 0.0, 0.5, 1.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
        },
        Sweep {
            kind: SweepKind::SmoothingTime,
            name: SweepKind::SmoothingTime.name(),
            parameter: "smoothed planner t_f = update_period (s)",
            x_desc: "transition length t_f = update period (s)",
            values: vec![10.0, 20.0, 40.0, 80.0],
            sampling: HEADLINE_SAMPLING.into(),
            planners: Some(vec!["smoothed".into()]),
        },
        Sweep {
            kind: SweepKind::ResponseDelay,
            name: SweepKind::ResponseDelay.name(),
            parameter: "sensors.gravimeter_delay (s), sampling interval_mean, delay estimated",
            x_desc: "gravimeter delay d (s)",
            values: vec![0.025, 0.05, 0.1, 0.2],
            sampling: HEADLINE_SAMPLING.into(),
            planners: None,
        },
    ];
    let wanted: Vec<String> = match &opt.sweeps {
        None => SWEEPS.iter().map(|s| s.to_string()).collect(),
        Some(w) => w.clone(),
    };
    for w in &wanted {
        if SweepKind::from_name(w).is_none() {
            return Err(SurveyError::Options(format!(
                "unknown sweep `{w}` (known: {})",
                SWEEPS.join(", ")
            )));
        }
    }
    Ok(all
        .into_iter()
        .filter(|s| wanted.iter().any(|w| w == s.name))
        .map(|mut s| {
            if let Some(n) = opt.max_values {
                s.values.truncate(n.max(1));
            }
            s
        })
        .collect())
}

fn planners_of<'a>(sw: &'a Sweep, all: &'a [String]) -> &'a [String] {
    match &sw.planners {
        Some(p) => p,
        None => all,
    }
}

/// The observer gains L1, L2 the estimator-gains sweep scales: the controller's, as the
/// system and the study's overrides set them.
#[derive(Clone, Copy)]
struct ObserverGains {
    l1: f64,
    l2: f64,
}

fn apply(sweep: &Sweep, value: f64, gains: ObserverGains, spec: &mut RunSpec) {
    let f = |v: f64| format!("{v:?}");
    match sweep.kind {
        SweepKind::TimingOffset | SweepKind::ResponseDelay => {
            spec.extra
                .push((format!("{SENSORS}.gravimeter_delay"), f(value)));
        }
        SweepKind::Roughness => spec.seafloor.rms_height = value,
        SweepKind::Bandwidth => {
            // The controller designs C1, C2 from ω_n (its design_zeta and Table I's β).
            spec.extra
                .push((format!("{CONTROLLER}.gains_from_design"), "true".into()));
            spec.extra
                .push((format!("{CONTROLLER}.design_omega_n"), f(value)));
        }
        SweepKind::SmoothingTime => {
            spec.extra.push((format!("{PLANNER}.t_f"), f(value)));
            spec.extra
                .push((format!("{PLANNER}.update_period"), f(value)));
            spec.extra
                .push((format!("{PLANNER}.t_predict"), f(value.max(60.0))));
        }
        SweepKind::EstimatorGains => {
            let k = 10f64.powf(value);
            spec.extra
                .push((format!("{CONTROLLER}.l1"), f(k * gains.l1)));
            spec.extra
                .push((format!("{CONTROLLER}.l2"), f(k * gains.l2)));
        }
    }
}

/// The runs of a study and how they map onto its sweeps: made once by [`plan`], for the
/// local run ([`study`]) and the scale-out plan ([`super::scaleout`]) alike.
pub struct StudyPlan {
    list: Vec<Sweep>,
    planners: Vec<String>,
    /// (sweep index, value index, run) of every run.
    specs: Vec<(usize, usize, RunSpec)>,
}

impl StudyPlan {
    /// Every run of the study, in order.
    pub fn specs(&self) -> Vec<RunSpec> {
        self.specs.iter().map(|s| s.2.clone()).collect()
    }
}

/// Run the sweeps and write their CSVs, plots and `study/summary.md`. Returns the rows.
pub fn study(opt: &StudyOptions) -> Result<Vec<StudyRow>, SurveyError> {
    let started = Instant::now();
    let (sv, plan) = plan(opt)?;
    let only = plan.specs();
    let bar = progress_bar(only.len() as u64, opt.progress, "drape study");
    let results = collect(sv.run_all(&only, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    write_outputs(opt, &sv, &plan, results, started, &[])
}

/// Load the system and make every run of the study (nothing is run); `drape study --plan`
/// lists these.
pub fn plan(opt: &StudyOptions) -> Result<(Survey, StudyPlan), SurveyError> {
    if opt.seeds == 0 {
        return Err(SurveyError::Options("--seeds must be at least 1".into()));
    }
    let mut sv = prepare(&opt.scenario, opt.track_length, &opt.system, &opt.load)?;
    sv.interrupt = opt.interrupt.clone();
    let list = sweeps(opt)?;
    let planners = sv.default_planners();
    let [l1, l2] =
        super::sensors::real_parameters(&sv.system, CONTROLLER, &opt.extra, ["l1", "l2"])?;
    let gains = ObserverGains { l1, l2 };
    let mut specs: Vec<(usize, usize, RunSpec)> = Vec::new();
    for (si, sw) in list.iter().enumerate() {
        if !sv.sampling_modes.contains(&sw.sampling) {
            return Err(SurveyError::Options(format!(
                "sweep {} needs gravimeter_sampling `{}`, which the SensorSuite does not offer",
                sw.name, sw.sampling
            )));
        }
        for (vi, &v) in sw.values.iter().enumerate() {
            for p in planners_of(sw, &planners) {
                for seed in 1..=opt.seeds {
                    let mut s = sv.spec(0, p, true, &sw.sampling, seed);
                    s.extra.extend(opt.extra.iter().cloned());
                    apply(sw, v, gains, &mut s);
                    specs.push((si, vi, s));
                }
            }
        }
    }
    Ok((
        sv,
        StudyPlan {
            list,
            planners,
            specs,
        },
    ))
}

/// Aggregate the results of a plan's runs into the sweeps' CSVs, plots and
/// `study/summary.md`; `notes` are added to its warnings (e.g. a partial merge).
pub fn write_outputs(
    opt: &StudyOptions,
    sv: &Survey,
    plan: &StudyPlan,
    results: Vec<RunResult>,
    started: Instant,
    notes: &[String],
) -> Result<Vec<StudyRow>, SurveyError> {
    let StudyPlan {
        list,
        planners,
        specs,
    } = plan;
    let dir = opt.out_dir.join(&sv.scenario.name).join("study");
    create_dir(&dir)?;
    let sensors = sv.sensor_params(&opt.extra)?;
    let floor = super::report::floor(
        &sensors,
        crate::reduce::Stencil::ThreePoint,
        sv.scenario.track.speed,
    )?;
    let delay_label = crate::reduce::ResponseModel::Delay.label();
    let mut all_rows = Vec::new();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# drape study: {}\n\nSweeps around the case study, {} seeds per point, estimator on, 3-point stencil, {} runs in {:.1} s. Intervals: {:.0} % Student t over seeds. Noise floor {:.4} mGal.\n",
        sv.scenario.title,
        opt.seeds,
        results.len(),
        started.elapsed().as_secs_f64(),
        LEVEL * 100.0,
        floor / MGAL
    );
    for w in sv.warnings.iter().chain(notes) {
        let _ = writeln!(md, "> **Warning:** {w}\n");
    }
    for (si, sw) in list.iter().enumerate() {
        let mut rows = Vec::new();
        let these = planners_of(sw, planners);
        for p in these {
            let mut reference = None;
            for (vi, &v) in sw.values.iter().enumerate() {
                let runs: Vec<&RunResult> = specs
                    .iter()
                    .zip(&results)
                    .filter(|((a, b, s), _)| *a == si && *b == vi && &s.planner == p)
                    .map(|(_, r)| r)
                    .collect();
                let std: Vec<f64> = runs.iter().map(|r| r.three_point.std).collect();
                let iv = Interval::of(&std, LEVEL);
                let jerk =
                    runs.iter().map(|r| r.inband_jerk_rms).sum::<f64>() / runs.len().max(1) as f64;
                let base = match sw.kind {
                    SweepKind::TimingOffset => *reference.get_or_insert(iv.mean),
                    SweepKind::Roughness
                    | SweepKind::Bandwidth
                    | SweepKind::EstimatorGains
                    | SweepKind::SmoothingTime
                    | SweepKind::ResponseDelay => floor,
                };
                let excess = (iv.mean.powi(2) - base.powi(2)).max(0.0).sqrt();
                let predicted = if sw.kind.predicts_excess() {
                    v * jerk
                } else {
                    f64::NAN
                };
                let resp: Vec<&super::runner::ResponseStats> = runs
                    .iter()
                    .filter_map(|r| r.responses.iter().find(|x| x.model == delay_label))
                    .collect();
                let dh: Vec<f64> = resp.iter().map(|x| x.delay[0] * 1e3).collect();
                let div = Interval::of(&dh, LEVEL);
                let cs: Vec<f64> = resp.iter().map(|x| x.stats.std / MGAL).collect();
                let civ = Interval::of(&cs, LEVEL);
                let t_half = 0.5e3 / sensors.sample_rate;
                rows.push(StudyRow {
                    delay_hat_ms: div.mean,
                    delay_hat_ci_low_ms: div.low(),
                    delay_hat_ci_high_ms: div.high(),
                    delay_hat_min_ms: dh.iter().cloned().fold(f64::INFINITY, f64::min),
                    delay_hat_max_ms: dh.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                    expected_delay_ms: if sw.kind.estimates_delay() {
                        v * 1e3 + t_half
                    } else {
                        f64::NAN
                    },
                    compensated_std_mgal: civ.mean,
                    compensated_ci_low: civ.low(),
                    compensated_ci_high: civ.high(),
                    sweep: sw.kind,
                    parameter: sw.parameter.into(),
                    value: v,
                    planner: p.clone(),
                    n: iv.n,
                    std_mgal: iv.mean / MGAL,
                    std_ci_low: iv.low() / MGAL,
                    std_ci_high: iv.high() / MGAL,
                    excess_mgal: excess / MGAL,
                    inband_jerk_rms: jerk,
                    predicted_mgal: predicted / MGAL,
                    seafloor_rms_slope: runs.iter().map(|r| r.seafloor_rms_slope).sum::<f64>()
                        / runs.len().max(1) as f64,
                    min_altitude_m: runs
                        .iter()
                        .map(|r| r.min_altitude)
                        .fold(f64::INFINITY, f64::min),
                });
            }
        }
        write_csv(&dir.join(format!("{}.csv", sw.name)), &rows)?;
        let mut curves = Vec::new();
        for p in these {
            let mine: Vec<&StudyRow> = rows.iter().filter(|r| &r.planner == p).collect();
            if sw.kind.estimates_delay() {
                curves.push(Curve {
                    label: format!("{p}: estimated delay − (d + T/2)"),
                    points: mine
                        .iter()
                        .map(|r| {
                            (
                                r.value,
                                r.delay_hat_ms - r.expected_delay_ms,
                                0.5 * (r.delay_hat_ci_high_ms - r.delay_hat_ci_low_ms),
                            )
                        })
                        .collect(),
                    planner: p.clone(),
                    kind: CurveKind::Measured,
                    panel: 0,
                });
                curves.push(Curve {
                    label: format!("{p}: compensated std"),
                    points: mine
                        .iter()
                        .map(|r| (r.value, r.compensated_std_mgal, f64::NAN))
                        .collect(),
                    planner: p.clone(),
                    kind: CurveKind::Compensated(crate::reduce::ResponseModel::Delay),
                    panel: 1,
                });
            } else if sw.kind.predicts_excess() {
                curves.push(Curve {
                    label: format!("{p}: measured excess"),
                    points: mine
                        .iter()
                        .map(|r| (r.value, r.excess_mgal, f64::NAN))
                        .collect(),
                    planner: p.clone(),
                    kind: CurveKind::Measured,
                    panel: 0,
                });
                curves.push(Curve {
                    label: format!("{p}: eq 8, d·rms(in-band jerk)"),
                    points: mine
                        .iter()
                        .map(|r| (r.value, r.predicted_mgal, f64::NAN))
                        .collect(),
                    planner: p.clone(),
                    kind: CurveKind::Prediction,
                    panel: 0,
                });
            } else {
                curves.push(Curve {
                    label: p.clone(),
                    points: mine
                        .iter()
                        .map(|r| (r.value, r.std_mgal, 0.5 * (r.std_ci_high - r.std_ci_low)))
                        .collect(),
                    planner: p.clone(),
                    kind: CurveKind::Measured,
                    panel: 0,
                });
            }
        }
        let (title, ylab): (String, &[&str]) = if sw.kind.estimates_delay() {
            (
                "Delay estimated from the data vs the gravimeter's delay".to_string(),
                &[
                    "estimated delay − (d + T/2) (ms)",
                    "std compensated with the estimated delay (mGal)",
                ],
            )
        } else if sw.kind.predicts_excess() {
            (
                "Excess noise vs gravimeter timing offset (eq 8)".to_string(),
                &["excess noise √(std² − std(0)²) (mGal)"],
            )
        } else {
            (
                format!("Std of the recovered anomaly vs {}", sw.parameter),
                &["std(recovered − true) (mGal)"],
            )
        };
        let png = dir.join(format!("{}.png", sw.name));
        let figure_note =
            match plot::staged(&png, |t| plot::lines(t, &title, sw.x_desc, ylab, &curves)) {
                Ok(()) => format!("![{0}]({0}.png)", sw.name),
                Err(e) => format!("(figure not drawn: {e})"),
            };
        let _ = writeln!(
            md,
            "## {} — {}\n\nSampling `{}`.\n",
            sw.name, sw.parameter, sw.sampling
        );
        let _ = writeln!(md, "| value | planner | std (mGal) | excess (mGal) | in-band jerk (m/s³) | eq 8 prediction (mGal) | min altitude (m) | seafloor rms slope |\n|---|---|---|---|---|---|---|---|");
        for r in &rows {
            let _ = writeln!(
                md,
                "| {} | {} | {:.3} [{:.3}, {:.3}] | {:.3} | {:.3e} | {} | {:.1} | {:.3} |",
                r.value,
                r.planner,
                r.std_mgal,
                r.std_ci_low,
                r.std_ci_high,
                r.excess_mgal,
                r.inband_jerk_rms,
                if r.predicted_mgal.is_finite() {
                    format!("{:.3}", r.predicted_mgal)
                } else {
                    "—".into()
                },
                r.min_altitude_m,
                r.seafloor_rms_slope
            );
        }
        if sw.kind.estimates_delay() {
            let _ = writeln!(md, "\nDelay estimated from each run's data (`delay` response), against d + T/2 (the `interval_mean` offset plus the delay):\n");
            let _ = writeln!(md, "| d (s) | planner | expected (ms) | δ̂ (ms) | min … max over seeds (ms) | std raw (mGal) | std compensated (mGal) |\n|---|---|---|---|---|---|---|");
            for r in &rows {
                let _ = writeln!(
                    md,
                    "| {} | {} | {:.1} | {:.2} [{:.2}, {:.2}] | {:.2} … {:.2} | {:.3} | {:.3} [{:.3}, {:.3}] |",
                    r.value,
                    r.planner,
                    r.expected_delay_ms,
                    r.delay_hat_ms,
                    r.delay_hat_ci_low_ms,
                    r.delay_hat_ci_high_ms,
                    r.delay_hat_min_ms,
                    r.delay_hat_max_ms,
                    r.std_mgal,
                    r.compensated_std_mgal,
                    r.compensated_ci_low,
                    r.compensated_ci_high
                );
            }
        }
        let _ = writeln!(md, "\n{figure_note}\n");
        all_rows.extend(rows);
    }
    write_text(&dir.join("summary.md"), &md)?;
    Ok(all_rows)
}

#[cfg(test)]
mod sweep_kind_tests {
    use super::{SweepKind, SWEEPS};

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        assert_eq!(SWEEPS.len(), SweepKind::ALL.len());
        for (k, name) in SweepKind::ALL.into_iter().zip(SWEEPS) {
            assert_eq!(k.name(), name);
            assert_eq!(SweepKind::from_name(name), Some(k));
        }
        assert_eq!(SweepKind::from_name("estimator_gain"), None);
        // Exactly one sweep each is compared with eq 8 and estimates the delay.
        let count = |f: fn(SweepKind) -> bool| SweepKind::ALL.into_iter().filter(|&k| f(k)).count();
        assert_eq!(count(SweepKind::predicts_excess), 1);
        assert_eq!(count(SweepKind::estimates_delay), 1);
    }
}
