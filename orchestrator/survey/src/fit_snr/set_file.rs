//! The Planner parameter files (`planner_snr*.set`), one per fitted reduction.

use std::fmt::Write as _;

use super::fit::{FitResult, ReductionFit};
use super::format::fmt_e;
use super::options::FitOptions;

/// One reduction's parameter file: its name and its text, or why it is not written.
pub(super) struct PlannerSet {
    pub(super) name: String,
    pub(super) text: Result<String, String>,
}

/// The parameter file of every reduction, in the fits' order.
pub(super) fn planner_sets(opt: &FitOptions, result: &FitResult) -> Vec<PlannerSet> {
    result
        .fits
        .iter()
        .map(|rf| {
            let name = file_name(&rf.reduction);
            let text = text(opt, result, rf).map_err(|why| format!("`{name}` not written: {why}"));
            PlannerSet { name, text }
        })
        .collect()
}

/// `planner_snr.set` for the raw reduction, `planner_snr_<response>.set` for the others.
fn file_name(reduction: &str) -> String {
    if reduction == "none" {
        "planner_snr.set".to_string()
    } else {
        format!("planner_snr_{}.set", reduction.replace([':', '='], "_"))
    }
}

/// The file's text, or why the fit gives the Planner nothing it can use.
fn text(opt: &FitOptions, result: &FitResult, rf: &ReductionFit) -> Result<String, String> {
    let Some(fit) = &rf.fit else {
        return Err(rf.error.clone().unwrap_or_default());
    };
    if fit.intercept.value.is_nan() || fit.intercept.value <= 0.0 {
        return Err(format!(
            "fitted n_indep {} is not positive (the Planner needs n_indep > 0)",
            fmt_e(fit.intercept.value)
        ));
    }
    let mut text = format!(
        "# drape fit-snr: eq 21 noise model fitted to the `{}` reduction, scenario {}, sampling {}, seeds 1..={}, planner.v_max {:?}\n# noise variance = n_indep + n_path_coeff * mean((v_f - v_i)^2); SI units (m^2/s^4, 1/s^2)\n",
        rf.reduction, result.scenario, opt.sampling, opt.seeds, result.v_max
    );
    let k = if fit.slope.value < 0.0 {
        let _ = writeln!(
            text,
            "# fitted k = {:e} < 0 (the Planner needs n_path_coeff >= 0): written as 0",
            fit.slope.value
        );
        0.0
    } else {
        fit.slope.value
    };
    let _ = writeln!(text, "planner.n_indep={:e}", fit.intercept.value);
    let _ = writeln!(text, "planner.n_path_coeff={k:e}");
    Ok(text)
}
