//! `drape reduce`: one recorded run's CSV reduced to the anomaly (docs/post-processing.md).
//! Exit codes as the rest of the CLI: 0 success, 1 bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use crate::reduce::{self, ReduceOptions, Stencil};

/// `drape reduce`.
#[derive(Args, Debug, Clone)]
pub struct ReduceArgs {
    /// Result CSV of a run (e.g. from `drape run`).
    pub csv: PathBuf,
    /// Second-derivative stencil: 3 (eq 6) or 5 (eq 7).
    #[arg(long, default_value_t = 3)]
    pub stencil: u8,
    /// Gravimeter lever arm x,y,z (m). Default: the sensors.lever_x/y/z the CSV header
    /// records, else the start values of the SensorSuite.fmu on the FMU path; a value that
    /// differs from the recorded one is used, with a warning.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub lever: Option<Vec<f64>>,
    /// Free-water gradient (1/s²). Default: the recorded sensors.normal_gradient (0 if
    /// normal_gradient_enabled is false), else the SensorSuite's default.
    #[arg(long)]
    pub free_water_gradient: Option<f64>,
    /// Free-water reference depth (m). Default: the recorded sensors.reference_depth, else 0.
    #[arg(long)]
    pub reference_depth: Option<f64>,
    /// Along-track speed for the cutoff (m/s). Default: the recorded vehicle.u, else the
    /// track's mean speed from vehicle.x.
    #[arg(long)]
    pub speed: Option<f64>,
    /// Gravimeter response estimated from the data and applied to the VIGA: none, delay,
    /// delay=SECONDS (given, not estimated), lag, fir:N; default fir:5, the best or equal of
    /// the three in every cell of the 100-seed survey but first_order_lag's (docs/case-study.md).
    #[arg(long, default_value = "fir:5")]
    pub response: String,
    /// Estimate the response on the whole evaluation window, not on the window trimmed to
    /// an FFT-friendly length (at most 1 % shorter; docs/post-processing.md, "Criterion and band").
    #[arg(long)]
    pub response_whole_window: bool,
    /// Spatial resolution (m, full wavelength: fc = u/λ).
    #[arg(long, default_value_t = 10.0)]
    pub resolution: f64,
    /// Write the reduced series to this CSV.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Reduce a CSV whose run did not complete (status line missing or not `completed`).
    #[arg(long)]
    pub allow_partial: bool,
}

/// Result CSVs larger than this are refused by `drape reduce` (a 1e6-step run is ~300 MB).
pub const MAX_RESULT_CSV: u64 = 2 << 30;

/// `drape reduce` input checks: a regular file under the size cap whose run completed.
fn check_reduce_input(a: &ReduceArgs) -> Result<(), String> {
    use drape_engine::output;
    output::check_input_file(&a.csv, MAX_RESULT_CSV, "a result CSV").map_err(|e| e.to_string())?;
    let status = output::csv_status(&a.csv).map_err(|e| e.to_string())?;
    match status {
        Some(s) if s.starts_with("# status: completed") => Ok(()),
        _ if a.allow_partial => Ok(()),
        Some(s) => Err(format!(
            "{}: the run did not complete (\"{s}\"); pass --allow-partial to reduce it anyway",
            a.csv.display()
        )),
        None => Err(format!(
            "{}: no \"# status:\" line at the end, so the file may be cut short; pass --allow-partial to reduce it anyway",
            a.csv.display()
        )),
    }
}

/// The SensorSuite's lever arm (m), the fallback when neither `--lever` nor the CSV gives
/// one: the start values of `lever_x/y/z` in the SensorSuite.fmu found where `drape run`
/// looks (`DRAPE_FMU_DIR`, then `target/fmus`), so no second copy of them lives here.
fn sensor_suite_lever() -> Result<[f64; 3], String> {
    let dirs = drape_engine::LoadOptions::from_env().fmu_dirs;
    let path = dirs
        .iter()
        .map(|d| d.join("SensorSuite.fmu"))
        .find(|p| p.is_file())
        .ok_or("the CSV records no lever arm (sensors.lever_x/y/z) and no SensorSuite.fmu was found in DRAPE_FMU_DIR or target/fmus to take its default from: give --lever x,y,z")?;
    let fmu = drape_engine::fmu::Fmu::open(&path).map_err(|e| e.to_string())?;
    let start = |name: &str| {
        let v = fmu.info().variables.iter().find(|v| v.name == name);
        match v.and_then(|v| v.start.as_ref()) {
            Some(drape_engine::Value::Real(x)) => Ok(*x),
            _ => Err(format!(
                "{}: no Real start value for {name}",
                path.display()
            )),
        }
    };
    Ok([start("lever_x")?, start("lever_y")?, start("lever_z")?])
}

/// The reduction `drape reduce` applies to `a.csv`: its options from the arguments, the
/// parameters the run recorded and the SensorSuite's defaults (an explicit option wins, and
/// one that differs from the recorded value is used with a warning on stderr). The input
/// checks ([`reduce()`]) are not repeated here.
pub fn reduce_options(a: &ReduceArgs) -> Result<ReduceOptions, String> {
    let stencil = match a.stencil {
        3 => Stencil::ThreePoint,
        5 => Stencil::FivePoint,
        s => return Err(format!("--stencil must be 3 or 5, got {s}")),
    };
    let model: reduce::ResponseModel =
        a.response.parse().map_err(|e| format!("--response: {e}"))?;
    let recorded = reduce::recorded_parameters(&a.csv).map_err(|e| e.to_string())?;
    // An explicit option wins; a recorded value is the default; else the SensorSuite's.
    let pick = |name: &str, given: Option<f64>, rec: Option<f64>, fallback: f64| -> f64 {
        match (given, rec) {
            (Some(g), Some(r)) => {
                if (g - r).abs() > 1e-12 * r.abs().max(1e-300) {
                    eprintln!(
                        "drape: warning: --{name} {g} differs from the value the run recorded ({r}); using {g}"
                    );
                }
                g
            }
            (Some(g), None) => g,
            (None, Some(r)) => r,
            (None, None) => fallback,
        }
    };
    let lever_given: [Option<f64>; 3] = match a.lever.as_deref() {
        None => [None; 3],
        Some([x, y, z]) => [Some(*x), Some(*y), Some(*z)],
        Some(_) => return Err("--lever needs three values x,y,z".into()),
    };
    let recorded_lever = [recorded.lever_x, recorded.lever_y, recorded.lever_z];
    let need_default = (0..3).any(|i| lever_given[i].is_none() && recorded_lever[i].is_none());
    let d = if need_default {
        sensor_suite_lever()?
    } else {
        [f64::NAN; 3]
    };
    Ok(ReduceOptions {
        stencil,
        lever: reduce::LeverArm {
            x: pick("lever", lever_given[0], recorded.lever_x, d[0]),
            y: pick("lever", lever_given[1], recorded.lever_y, d[1]),
            z: pick("lever", lever_given[2], recorded.lever_z, d[2]),
        },
        free_water: reduce::FreeWater {
            gradient: pick(
                "free-water-gradient",
                a.free_water_gradient,
                recorded.free_water_gradient,
                reduce::viga::DEFAULT_FREE_WATER_GRADIENT,
            ),
            reference_depth: pick(
                "reference-depth",
                a.reference_depth,
                recorded.reference_depth,
                0.0,
            ),
        },
        cutoff: reduce::Cutoff::Resolution {
            resolution: a.resolution,
            speed: match (a.speed, recorded.speed) {
                (None, None) => reduce::Speed::FromTrack,
                (g, r) => reduce::Speed::Fixed(pick("speed", g, r, 1.0)),
            },
        },
        response: reduce::ResponseOptions {
            model,
            smooth_window: !a.response_whole_window,
            ..reduce::ResponseOptions::default()
        },
        ..ReduceOptions::default()
    })
}

/// Handle `drape reduce`.
pub fn reduce(a: &ReduceArgs) -> ExitCode {
    // First: the file is a regular, bounded, completed run CSV (before anything reads it).
    if let Err(e) = check_reduce_input(a) {
        eprintln!("drape: error: {e}");
        return ExitCode::from(1);
    }
    let opt = match reduce_options(a) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("drape: error: {e}");
            return ExitCode::from(1);
        }
    };
    let r = match reduce::reduce_csv(&a.csv, &opt) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("drape: error: {e}");
            return ExitCode::from(1);
        }
    };
    println!("{}", r.summary());
    if let Some(est) = &r.response {
        for w in &est.warnings {
            eprintln!("drape: warning: {w}");
        }
    }
    if let Some(out) = &a.output {
        let staged = drape_engine::output::render_atomic(out, |tmp| r.write_csv(tmp));
        if let Err(e) = staged
            .map_err(|e| e.to_string())
            .and_then(|r| r.map_err(|e| e.to_string()))
        {
            eprintln!("drape: error: {e}");
            return ExitCode::from(1);
        }
    }
    ExitCode::SUCCESS
}
