//! Running a batch of runs: the progress bar, and collecting their results into one
//! outcome (the first failure, or the interruption with its counts).

use super::error::SurveyError;
use super::runner::RunResult;

/// A progress bar on stderr when it is a terminal (hidden otherwise).
pub fn progress_bar(len: u64, show: bool, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !(show && std::io::stderr().is_terminal()) {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} {{bar:40}} {{pos}}/{{len}} runs  {{elapsed}} (eta {{eta}})"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// Collect results, failing with the first error if any run failed, or with
/// [`SurveyError::Interrupted`] (counting what was done) if a signal ended any run.
pub fn collect(
    results: Vec<Result<RunResult, SurveyError>>,
) -> Result<Vec<RunResult>, SurveyError> {
    if let Some(interrupted) = interruption(&results) {
        return Err(interrupted);
    }
    let total = results.len();
    let mut ok = Vec::with_capacity(total);
    let mut first = None;
    let mut failed = 0;
    for r in results {
        match r {
            Ok(r) => ok.push(r),
            Err(e) => {
                failed += 1;
                first.get_or_insert(e);
            }
        }
    }
    match first {
        None => Ok(ok),
        Some(first) => Err(SurveyError::Runs {
            failed,
            total,
            first: Box::new(first),
        }),
    }
}

/// [`SurveyError::Interrupted`] if a signal ended any of `results`' runs.
fn interruption(results: &[Result<RunResult, SurveyError>]) -> Option<SurveyError> {
    let mut signal = None;
    let (mut stopped, mut not_started) = (0, 0);
    for r in results {
        if let Err(SurveyError::RunInterrupted {
            signal: s, started, ..
        }) = r
        {
            signal = Some(*s);
            if *started {
                stopped += 1;
            } else {
                not_started += 1;
            }
        }
    }
    signal.map(|signal| SurveyError::Interrupted {
        signal,
        completed: results.iter().filter(|r| r.is_ok()).count(),
        stopped,
        not_started,
        total: results.len(),
    })
}
