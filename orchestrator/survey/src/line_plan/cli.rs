//! `drape plan MAP --line X0,Y0:X1,Y1 … -o DIR` (docs/plan.md): arguments, the gravimeter
//! read from the shipped system's SensorSuite, compute, print.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use drape_engine::{LoadOptions, System, Value};

use super::closed_loop::ClosedLoop;
use super::map::{self, Sense};
use super::{compute, print, Gravimeter, LinePlan, PlanError, PlanRequest, Provenance};
use crate::flight::{self, FlightSpec};
use crate::reduce::MGAL;
use crate::survey::runner::{default_system_path, SENSORS};
use crate::survey::sensors::real_parameters;
use crate::survey::{SensorParams, SurveyError};

/// `drape plan`'s arguments.
#[derive(Args, Debug, Clone)]
pub struct PlanArgs {
    /// Bathymetry map, or a profile CSV of `x, depth` rows (m).
    #[arg(value_name = "MAP")]
    pub map: PathBuf,
    /// The line, projected metres: start and end (a profile: its x range, y = 0; default the
    /// whole profile).
    #[arg(long, value_name = "X0,Y0:X1,Y1")]
    pub line: Option<String>,
    /// Along-track speed, m/s (default: the Planner's `speed`).
    #[arg(long, value_name = "M/S")]
    pub speed: Option<f64>,
    /// A Planner parameter: planner.NAME=VALUE (repeatable), as `drape survey --set` takes.
    #[arg(long = "set", value_name = "planner.NAME=VALUE")]
    pub set: Vec<String>,
    /// Gravimeter white noise σ_g, mGal (default: the SensorSuite's).
    #[arg(long = "gravimeter-sigma", value_name = "MGAL")]
    pub gravimeter_sigma: Option<f64>,
    /// Timing uncertainty left after compensating the gravimeter's delay, s (the compensated
    /// prediction; default: none).
    #[arg(long = "timing-uncertainty", value_name = "SECONDS")]
    pub timing_uncertainty: Option<f64>,
    /// How the map's values are read.
    #[arg(long = "map-values", value_enum, default_value = "auto")]
    pub map_values: Sense,
    /// Sampling step along the line and between trajectory.csv's rows, m (default: the map's
    /// resolution).
    #[arg(long, value_name = "M")]
    pub step: Option<f64>,
    /// A λ sweep (planner.jerk_weight values): pareto.csv and pareto.png.
    #[arg(long, value_delimiter = ',', value_name = "L1,L2,...")]
    pub lambdas: Vec<f64>,
    /// Fly the plan in closed loop through the FMUs (seeded sub-grid detail on the map).
    #[arg(long)]
    pub check: bool,
    /// Seeds of the check.
    #[arg(long, default_value_t = 3, value_name = "N")]
    pub seeds: u64,
    /// rms of the check's sub-grid detail, m.
    #[arg(long = "detail-rms", value_name = "M")]
    pub detail_rms: Option<f64>,
    /// Refused, naming the command that runs the check on a Dask scheduler at ADDR
    /// (`python -m drape_dask plan … --scheduler ADDR`, docs/scale-out.md).
    #[arg(long, value_name = "ADDR")]
    pub dask: Option<String>,
    /// With --check: write the check's runs as task lines to FILE (for `drape task`) and run
    /// nothing; with --merge, the plan to check the per-run files against.
    #[arg(long, value_name = "FILE", requires = "check")]
    pub plan: Option<PathBuf>,
    /// With --check: the check's runs from the per-run files of `drape task` in DIR instead
    /// of flying them here.
    #[arg(long, value_name = "DIR", requires = "check")]
    pub merge: Option<PathBuf>,
    /// System file whose SensorSuite the prediction reads (default systems/auv_survey.ssd).
    #[arg(long)]
    pub system: Option<PathBuf>,
    /// Extra directories to look for FMUs in (before DRAPE_FMU_DIR and target/fmus).
    #[arg(long = "fmu-dir")]
    pub fmu_dirs: Vec<PathBuf>,
    /// Output directory.
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
}

/// `--set planner.NAME=VALUE` as (NAME, VALUE); anything else refused.
pub fn planner_sets(sets: &[String]) -> Result<Vec<(String, String)>, PlanError> {
    sets.iter()
        .map(|s| {
            let (k, v) = drape_engine::RunConfig::parse_set(s)
                .map_err(|e| PlanError::Set(format!("`{s}`: {e}")))?;
            match k.strip_prefix("planner.") {
                Some(name) => Ok((name.to_string(), v)),
                None => Err(PlanError::Set(format!(
                    "`{s}`: drape plan takes planner.NAME=VALUE only (the gravimeter: --gravimeter-sigma, --timing-uncertainty)"
                ))),
            }
        })
        .collect()
}

/// The SensorSuite's parameters, sampling mode and delay as the shipped system sets them.
pub fn gravimeter(system: &System) -> Result<Gravimeter, SurveyError> {
    let sensors = SensorParams::read(system, SENSORS, &[])?;
    let [delay] = real_parameters(system, SENSORS, &[], ["gravimeter_delay"])?;
    let missing = |why: &str| SurveyError::MissingParameter {
        component: SENSORS.into(),
        name: "gravimeter_sampling".into(),
        why: why.into(),
    };
    let c = system
        .components
        .iter()
        .find(|c| c.name == SENSORS)
        .ok_or_else(|| missing("(no such component)"))?;
    let info = c.fmu.info();
    let var = info
        .variable("gravimeter_sampling")
        .ok_or_else(|| missing("is not in the model"))?;
    let items = var
        .declared_type
        .as_deref()
        .and_then(|t| info.enumeration(t))
        .ok_or_else(|| missing("is not an Enumeration"))?;
    let sampling = match &var.start {
        Some(Value::Integer(i)) => items
            .iter()
            .find(|it| it.value == *i)
            .map(|it| it.name.clone()),
        _ => None,
    }
    .ok_or_else(|| missing("has no start item"))?;
    Ok(Gravimeter {
        sensors,
        sampling,
        delay,
    })
}

/// The check's flight of `plan`: the map as the Planner's prior map, the same `planner.*`
/// settings and speed, the gravimeter σ_g asked for, on the system of the prediction.
fn flight_spec(
    plan: &LinePlan,
    req: &PlanRequest,
    detail_rms: f64,
    seeds: std::ops::Range<u64>,
    (system, load): (PathBuf, LoadOptions),
) -> FlightSpec {
    let m = &plan.map;
    let sensor_sets = req
        .gravimeter_sigma_mgal
        .map(|s| {
            vec![(
                format!("{SENSORS}.gravimeter_sigma"),
                format!("{:?}", s * MGAL),
            )]
        })
        .unwrap_or_default();
    FlightSpec {
        profile: m
            .distance
            .iter()
            .copied()
            .zip(m.depth.iter().copied())
            .collect(),
        detail_rms,
        speed: plan.speed,
        planner_sets: req
            .planner_sets
            .iter()
            .map(|(n, v)| (format!("planner.{n}"), v.clone()))
            .collect(),
        sensor_sets,
        seeds,
        system,
        load,
    }
}

/// `args` as one shell line (an argument with a space quoted), without each `--NAME VALUE`
/// (or `--NAME=VALUE`) of `drop`.
fn shell_line(args: impl Iterator<Item = String>, drop: &[&str]) -> String {
    let mut out = Vec::new();
    let mut skip = false;
    for a in args {
        if std::mem::take(&mut skip) {
            continue;
        }
        if let Some(name) = drop
            .iter()
            .find(|d| a == **d || a.starts_with(&format!("{d}=")))
        {
            skip = a == *name;
            continue;
        }
        out.push(if a.contains(' ') { format!("'{a}'") } else { a });
    }
    out.join(" ")
}

/// The command line as run, for the provenance, without the scale-out's `--merge DIR` and
/// `--plan FILE`: a merge's outputs name the local command whose outputs they equal.
fn command_line() -> String {
    shell_line(std::env::args(), &["--merge", "--plan"])
}

/// What `drape plan` did.
#[derive(Debug)]
pub enum Done {
    /// The plan's outputs were written (the check flown here or merged).
    Wrote(Vec<PathBuf>),
    /// `--check --plan FILE`: the check's runs written as tasks, nothing run.
    Planned { runs: usize, file: PathBuf },
}

/// `--dask ADDR` is refused: drape does not talk to Dask, the runner does (as for `drape
/// survey`). The refusal names its command: these arguments, `--scheduler ADDR` for `--dask`
/// (and no `--plan` or `--merge`: the runner plans and merges itself).
fn refuse_dask(addr: &str) -> PlanError {
    let args = shell_line(std::env::args().skip(1), &["--dask", "--plan", "--merge"]);
    PlanError::Options(format!(
        "--dask {addr}: drape plan does not talk to Dask itself; the check runs on a Dask cluster through the drape_dask runner (it plans with --plan, runs `drape task`, merges with --merge; docs/scale-out.md): python -m drape_dask {args} --scheduler {addr}"
    ))
}

/// Read, compute and print (or, with `--check --plan FILE` alone, write the check's tasks).
pub fn run(a: &PlanArgs) -> Result<Done, PlanError> {
    if let Some(addr) = &a.dask {
        return Err(refuse_dask(addr));
    }
    let planner_sets = planner_sets(&a.set)?;
    if a.check && a.detail_rms.is_none() {
        return Err(PlanError::Options(
            "--check needs --detail-rms M (the rms of the truth's sub-grid detail)".into(),
        ));
    }
    let map = map::load(&a.map, a.map_values, a.line.as_deref(), a.step)?;
    let system_path = a.system.clone().unwrap_or_else(default_system_path);
    let load = LoadOptions::from_env_with(&a.fmu_dirs);
    let system = System::load(&system_path, &load).map_err(SurveyError::from)?;
    let gravimeter = gravimeter(&system)?;
    let req = PlanRequest {
        map,
        speed: a.speed,
        planner_sets,
        closed_loop: ClosedLoop::read(&system, &gravimeter.sensors)?,
        gravimeter,
        gravimeter_sigma_mgal: a.gravimeter_sigma,
        timing_uncertainty: a.timing_uncertainty,
        lambdas: a.lambdas.clone(),
    };
    let mut plan = compute::plan(&req)?;
    let seeds = 1..a.seeds + 1;
    if let (true, Some(detail_rms)) = (a.check, a.detail_rms) {
        let spec = flight_spec(&plan, &req, detail_rms, seeds.clone(), (system_path, load));
        plan.check = Some(match (&a.merge, &a.plan) {
            (None, Some(file)) => {
                let runs = flight::scaleout::write_plan(&spec, file)?;
                let file = file.clone();
                return Ok(Done::Planned { runs, file });
            }
            (Some(dir), file) => flight::scaleout::merge(&spec, dir, file.as_deref())?,
            (None, None) => flight::fly(&spec)?,
        });
    }
    let prov = Provenance {
        command: command_line(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        seeds: a.check.then_some(seeds),
    };
    print::write_all(&plan, &prov, &a.output).map(Done::Wrote)
}

/// What to print after `--check --plan FILE`: the next two steps.
fn planned_message(runs: usize, file: &Path) -> String {
    let f = file.display();
    let args = shell_line(std::env::args().skip(1), &["--plan"]);
    format!(
        "drape plan: planned {runs} runs of the check -> {f} (run them with `drape task {f} --index I -o DIR`, then `drape {args} --merge DIR --plan {f}`)"
    )
}

/// Handle `drape plan`: exit 0 with the files written, 1 with the refusal.
pub fn main(a: &PlanArgs) -> ExitCode {
    match run(a) {
        Ok(Done::Wrote(files)) => {
            for f in &files {
                eprintln!("drape plan: wrote {}", f.display());
            }
            ExitCode::SUCCESS
        }
        Ok(Done::Planned { runs, file }) => {
            eprintln!("{}", planned_message(runs, &file));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("drape plan: error: {e}");
            ExitCode::FAILURE
        }
    }
}
