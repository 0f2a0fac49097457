//! The figures: Fig. 5 and Fig. 7 of each case (headline sampling; with the estimated delay
//! applied; at zero timing offset) and the Pareto figure, drawn by [`crate::survey::plot`]. A
//! figure that cannot be drawn is a warning, not an error.

use std::path::{Path, PathBuf};

use crate::survey::error::SurveyError;
use crate::survey::plan::ZERO_OFFSET_SAMPLING;
use crate::survey::plot;
use crate::survey::result::SurveyResult;
use crate::survey::runner::Series;
use crate::survey::summary::{pareto_row, Metric, PARETO_RESPONSE};

/// The figures drawn, in order, and a warning for each one that was not.
#[derive(Debug, Default)]
pub struct Drawn {
    pub files: Vec<PathBuf>,
    pub warnings: Vec<String>,
}

impl Drawn {
    fn record(&mut self, path: PathBuf, drawn: Result<(), SurveyError>) {
        match drawn {
            Ok(()) => self.files.push(path),
            Err(e) => self.warnings.push(format!("figure not drawn: {e}")),
        }
    }
}

/// Draw every figure of `result` into `dir`: each case's Fig. 5 and Fig. 7s, then each
/// case's Pareto figure (when the sweep was run).
pub fn draw(result: &SurveyResult, dir: &Path) -> Drawn {
    let mut drawn = Drawn::default();
    for case in 0..result.scenario.cases.len() {
        case_figures(result, dir, case, &mut drawn);
    }
    if !result.pareto.is_empty() {
        for case in 0..result.scenario.cases.len() {
            pareto_figure(result, dir, case, &mut drawn);
        }
    }
    drawn
}

/// The kept series of case `case`'s runs with `sampling`, by planner.
fn series<'a>(result: &'a SurveyResult, case: usize, sampling: &str) -> Vec<(&'a str, &'a Series)> {
    result
        .runs
        .iter()
        .filter(|r| r.spec.case == case && r.spec.sampling == sampling)
        .filter_map(|r| r.series.as_ref().map(|s| (r.spec.planner.as_str(), s)))
        .collect()
}

/// Fig. 5 and Fig. 7 of one case at the headline sampling, Fig. 7 with the estimated delay
/// applied (when computed) and Fig. 7 at zero timing offset (when that sampling was run).
fn case_figures(result: &SurveyResult, dir: &Path, case: usize, drawn: &mut Drawn) {
    let name = &result.scenario.name;
    let label = &result.scenario.cases[case].label;
    let (headline, seed) = (&result.headline, result.seeds[0]);
    let suffix = result.case_suffix(case);
    let title = format!("{name} — {label}, `{headline}`, seed {seed}");
    let head = series(result, case, headline);
    let p5 = dir.join(format!("fig5{suffix}.png"));
    let done = plot::staged(&p5, |t| plot::fig5(t, &title, &head, &result.scenario));
    drawn.record(p5, done);
    let p7 = dir.join(format!("fig7{suffix}.png"));
    let done = plot::staged(&p7, |t| plot::fig7(t, &title, &head));
    drawn.record(p7, done);
    let compensated: Vec<(&str, Series)> = head
        .iter()
        .filter(|(_, s)| !s.recovered_delay.is_empty())
        .map(|(p, s)| {
            let mut c = (*s).clone();
            c.recovered = s.recovered_delay.clone();
            (*p, c)
        })
        .collect();
    if !compensated.is_empty() {
        let refs: Vec<(&str, &Series)> = compensated.iter().map(|(p, s)| (*p, s)).collect();
        let title = format!("{name} — {label}, `{headline}` + estimated delay, seed {seed}");
        let p = dir.join(format!("fig7{suffix}_delay.png"));
        let done = plot::fig7(&p, &title, &refs);
        drawn.record(p, done);
    }
    let zero = series(result, case, ZERO_OFFSET_SAMPLING);
    if *headline != ZERO_OFFSET_SAMPLING && !zero.is_empty() {
        let title =
            format!("{name} — {label}, `{ZERO_OFFSET_SAMPLING}` (zero timing offset), seed {seed}");
        let p = dir.join(format!("fig7{suffix}_{ZERO_OFFSET_SAMPLING}.png"));
        let done = plot::staged(&p, |t| plot::fig7(t, &title, &zero));
        drawn.record(p, done);
    }
}

/// The Pareto figure of one case: every planner at its default and the swept λ.
fn pareto_figure(result: &SurveyResult, dir: &Path, case: usize, drawn: &mut Drawn) {
    let c = &result.scenario.cases[case];
    let p = dir.join(format!("pareto{}.png", result.case_suffix(case)));
    let points = pareto_points(result, &c.label);
    let title = format!(
        "{} — {}, `{}`, estimator on, {} seeds",
        result.scenario.name,
        c.label,
        result.headline,
        result.seeds.len()
    );
    let done = plot::staged(&p, |t| plot::pareto(t, &title, &PARETO_RESPONSE, &points));
    drawn.record(p, done);
}

/// The Pareto figure's points of one case, in the order of the `pareto` rows.
fn pareto_points(result: &SurveyResult, case: &str) -> Vec<plot::ParetoPoint> {
    let (rows, planners) = result.summary.pareto(case);
    planners
        .into_iter()
        .map(|planner| {
            let get = |metric: Metric| {
                pareto_row(&rows, &planner, metric)
                    .map_or([f64::NAN; 3], |r| [r.value, r.ci_low, r.ci_high])
            };
            let lambda = get(Metric::JerkWeight)[0];
            plot::ParetoPoint {
                label: if lambda.is_finite() {
                    format!("λ = {lambda:e}")
                } else {
                    planner.to_string()
                },
                swept: lambda.is_finite(),
                std: get(Metric::StdMgal),
                std_compensated: get(Metric::StdCompensatedMgal),
                mean_altitude: get(Metric::MeanAltitudeM),
                mean_true: get(Metric::MeanTrueMgal),
            }
        })
        .collect()
}
