//! `drape fit-snr`: fit the noise model of the smoothed planner's eq 21 from simulation.
//!
//! Eq 21 scores a final velocity v_f by SNR = (GM/d²)² / (n_indep + n_path), n_path =
//! k·(v_f − v_i)². Here each run is one smoothed-planner survey through the FMUs (the
//! survey's runner, [`crate::survey::Survey`]); the runs sweep `planner.v_max` (and seeds) so
//! the velocity changes spread. Per run and per reduction (raw, and each estimated gravimeter
//! response) the fit takes
//!
//! * y = std²(recovered − true anomaly) over the evaluation window, (m/s²)²;
//! * x = mean over the updates inside the window of (v_f − v_i)², (m/s)², with v_i and v_f
//!   the setpoint velocity (backward difference of the recorded `planner.z_goal`) at the
//!   update and at the next one (t_f = update_period, so the transition ends there);
//!
//! and fits y = n_indep + k·x by ordinary least squares ([`fit_line`], Student-t 95 %
//! intervals). Beside it: eq 8's analytic excess δ²·mean(in-band jerk²) regressed on the same x
//! (δ the sampling mode's documented timing offset), the analytic floor, and the paper's
//! constants. Writes `fit_snr.md`, `fit_snr.csv` and `planner_snr.set` (docs/planner.md,
//! "Fitting eq 21").
//!
//! Layout: `line` is the fit with intervals, `options` and `rows` the runs' settings and
//! points, `fit` runs them into one typed result, and `set_file` and `markdown` print it; the
//! submodules do not use this one, which only wires them ([`fit_snr`], [`main`]).

mod fit;
mod format;
mod line;
mod markdown;
mod options;
mod rows;
mod set_file;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;

use crate::reduce::ResponseModel;
use crate::survey::error::SurveyError;
use crate::survey::files::{create_dir, write_csv, write_text};
use crate::survey::plan::HEADLINE_SAMPLING;

pub use fit::ReductionFit;
pub use line::{fit_line, Estimate, FitError, LineFit};
pub use options::{
    FitOptions, DEFAULT_UPDATE_PERIOD, DEFAULT_V_MAX, PAPER_N_INDEP, PAPER_N_PATH_COEFF,
};
pub use rows::{velocity_changes, FitRow};

/// What [`fit_snr`] wrote.
#[derive(Debug)]
pub struct FitOutput {
    pub rows: Vec<FitRow>,
    pub fits: Vec<ReductionFit>,
    pub markdown: PathBuf,
    pub csv: PathBuf,
    pub set_files: Vec<PathBuf>,
    pub elapsed_s: f64,
}

/// Run the smoothed planner over `v_max` × seeds, fit eq 21's noise model for each reduction
/// and write `fit_snr.md`, `fit_snr.csv` and the Planner parameter files into `out_dir`.
pub fn fit_snr(opt: &FitOptions) -> Result<FitOutput, SurveyError> {
    let started = Instant::now();
    let result = fit::run(opt)?;
    let dir = opt.out_dir.clone();
    create_dir(&dir)?;
    let csv = dir.join("fit_snr.csv");
    write_csv(&csv, &result.rows)?;
    let mut set_files = Vec::new();
    let mut set_notes = Vec::new();
    for set in set_file::planner_sets(opt, &result) {
        match set.text {
            Ok(text) => {
                let p = dir.join(&set.name);
                write_text(&p, &text)?;
                set_files.push(p);
            }
            Err(note) => set_notes.push(note),
        }
    }
    let elapsed_s = started.elapsed().as_secs_f64();
    let md = markdown::markdown(opt, &result, &set_notes, elapsed_s);
    let markdown_path = dir.join("fit_snr.md");
    write_text(&markdown_path, &md)?;
    Ok(FitOutput {
        rows: result.rows,
        fits: result.fits,
        markdown: markdown_path,
        csv,
        set_files,
        elapsed_s,
    })
}

/// `drape fit-snr`.
#[derive(Args, Debug, Clone)]
pub struct FitSnrArgs {
    /// Seeds per planner.v_max value.
    #[arg(long, default_value_t = 4)]
    pub seeds: u32,
    #[arg(long, default_value = "magma_chamber")]
    pub scenario: String,
    /// gravimeter_sampling of every run.
    #[arg(long, default_value = HEADLINE_SAMPLING)]
    pub sampling: String,
    /// Reductions to fit (comma-separated): none (raw), delay, lag, fir:N.
    #[arg(long, value_delimiter = ',', default_value = "none,delay,lag,fir:5")]
    pub response: Vec<String>,
    /// planner.v_max values swept (m/s, comma-separated): they spread v_f − v_i.
    #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_V_MAX.to_vec())]
    pub v_max: Vec<f64>,
    #[command(flatten)]
    pub run: crate::survey::cli::RunArgs,
    /// Output directory.
    #[arg(short, long, default_value = "results/fit_snr")]
    pub output: PathBuf,
    #[arg(short, long)]
    pub quiet: bool,
}

/// Handle `drape fit-snr`.
pub fn main(a: &FitSnrArgs) -> ExitCode {
    let fail = |msg: String| {
        eprintln!("drape: error: {msg}");
        ExitCode::from(1)
    };
    let extra = match a.run.overrides() {
        Ok(e) => e,
        Err(e) => return fail(e),
    };
    let responses: Result<Vec<ResponseModel>, _> = a.response.iter().map(|r| r.parse()).collect();
    let responses = match responses {
        Ok(r) => r,
        Err(e) => return fail(format!("--response: {e}")),
    };
    let interrupt = match drape_engine::output::Interrupt::install() {
        Ok(i) => i,
        Err(e) => return fail(format!("cannot install the signal handlers: {e}")),
    };
    let mut opt = FitOptions {
        scenario: a.scenario.clone(),
        seeds: a.seeds,
        out_dir: a.output.clone(),
        load: a.run.load(),
        track_length: a.run.track_length,
        sampling: a.sampling.clone(),
        responses,
        v_max: a.v_max.clone(),
        extra,
        progress: !a.quiet,
        interrupt: Some(interrupt),
        ..FitOptions::default()
    };
    if let Some(s) = &a.run.system {
        opt.system = s.clone();
    }
    match fit_snr(&opt) {
        Ok(out) => {
            eprintln!(
                "drape: fit-snr: {} rows in {:.1} s -> {}",
                out.rows.len(),
                out.elapsed_s,
                out.markdown.display()
            );
            ExitCode::SUCCESS
        }
        Err(SurveyError::Interrupted { .. }) => {
            eprintln!(
                "drape: fit-snr interrupted; nothing was written to {}",
                opt.out_dir.display()
            );
            ExitCode::from(3)
        }
        Err(e) => fail(e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, Normal};

    /// Synthetic runs with known n_indep and k (SI magnitudes of the case study) plus seeded
    /// Gaussian noise: both are recovered within their 95 % intervals, and a wrong k is not.
    #[test]
    fn fit_recovers_known_constants_within_their_intervals() {
        let (n_indep, k) = (4.7e-12, 2.0e-9);
        let mut covered = [0usize; 2];
        let trials = 200;
        for seed in 0..trials {
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
            let noise = Normal::new(0.0, 3e-13).unwrap();
            let x: Vec<f64> = (0..40).map(|_| rng.random_range(0.0..2e-3)).collect();
            let y: Vec<f64> = x
                .iter()
                .map(|&xi| n_indep + k * xi + noise.sample(&mut rng))
                .collect();
            let f = fit_line(&x, &y, 0.95).unwrap();
            covered[0] += usize::from(f.intercept.contains(n_indep));
            covered[1] += usize::from(f.slope.contains(k));
            if seed == 0 {
                assert!(f.intercept.contains(n_indep), "{f:?}");
                assert!(f.slope.contains(k), "{f:?}");
                assert!(
                    !f.slope.contains(2.0 * k) && !f.slope.contains(0.0),
                    "{f:?}"
                );
                assert!(f.r2 > 0.5, "{f:?}");
            }
        }
        // 95 % intervals cover in ~95 % of trials (binomial: 200 trials, > 88 % by far).
        for c in covered {
            assert!((176..=200).contains(&c), "coverage {c}/{trials}");
        }
    }

    #[test]
    fn an_exact_line_is_recovered_and_degenerate_inputs_are_refused() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [1.0, 3.0, 5.0, 7.0];
        let f = fit_line(&x, &y, 0.95).unwrap();
        assert!((f.intercept.value - 1.0).abs() < 1e-12 && (f.slope.value - 2.0).abs() < 1e-12);
        assert!((f.r2 - 1.0).abs() < 1e-12);
        assert_eq!(
            fit_line(&[1.0, 2.0], &[1.0, 2.0], 0.95),
            Err(FitError::TooFew { n: 2 })
        );
        assert!(matches!(
            fit_line(&[1.0; 5], &[1.0, 2.0, 3.0, 4.0, 5.0], 0.95),
            Err(FitError::ConstantRegressor { .. })
        ));
        // NaN points are dropped, not propagated.
        let f = fit_line(
            &[0.0, 1.0, f64::NAN, 2.0, 3.0],
            &[1.0, 3.0, 4.0, 5.0, 7.0],
            0.95,
        )
        .unwrap();
        assert_eq!(f.n, 4);
    }

    #[test]
    fn velocity_changes_of_a_piecewise_linear_setpoint() {
        // 0.1 s rows; velocity 0 until 10 s, then 0.2 m/s, then −0.1 m/s from 20 s on.
        let time: Vec<f64> = (0..=400).map(|i| i as f64 * 0.1).collect();
        let v = |t: f64| {
            if t <= 10.0 {
                0.0
            } else if t <= 20.0 {
                0.2
            } else {
                -0.1
            }
        };
        let mut z = vec![0.0];
        for i in 1..time.len() {
            z.push(z[i - 1] + v(time[i]) * 0.1);
        }
        let dv = velocity_changes(&time, &z, 10.0, 0.0, 40.0);
        assert_eq!(dv.len(), 3, "{dv:?}");
        assert!((dv[0] - 0.2).abs() < 1e-9 && (dv[1] + 0.3).abs() < 1e-9 && dv[2].abs() < 1e-9);
        // Only the updates whose transition lies inside the window.
        assert_eq!(velocity_changes(&time, &z, 10.0, 15.0, 40.0).len(), 2);
        assert_eq!(velocity_changes(&time, &z, 10.0, 15.0, 39.0).len(), 1);
    }
}
