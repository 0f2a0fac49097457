//! The `drape` command line.
//!
//! Exit codes: 0 success; 1 bad input (file, system, settings) before the run started;
//! 2 usage error (clap); 3 the run started and failed (partial results written, and the CSV's
//! last line says how it ended).

use clap::{Args, Parser, Subcommand};
use drape::fmu::Fmu;
use drape::observer::{Column, CsvObserver, Observer, ObserverError, Outcome, Sample};
use drape::output::{Interrupt, Staged};
use drape::{Algorithm, LoadOptions, RunConfig, System};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// mimalloc keeps freed pages for reuse; glibc returned the reductions' large buffers to the
/// kernel and faulted them in again (docs/architecture.md, "Allocator").
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser, Debug)]
#[command(
    name = "drape",
    version,
    about = "AUV gravity survey co-simulation (FMI 2.0 / SSP 1.0)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Subcommands. New ones (survey, reduce) are added as variants here and a match arm in `main`.
#[derive(Subcommand, Debug)]
enum Command {
    /// Run a system (.ssp/.ssd) or a single FMU and write a CSV.
    Run(RunArgs),
    /// List an FMU's variables (an aligned table, or everything read with --json).
    Inspect(InspectArgs),
    /// Check an FMU or a system file and list every problem found.
    Check(CheckArgs),
    /// The case study (Table II, Figs. 5 and 7) through the FMUs -> results/<scenario>/.
    Survey(drape::survey::cli::SurveyArgs),
    /// Sweeps around the case study (timing offset, roughness, bandwidth, estimator gains).
    Study(drape::survey::cli::StudyArgs),
    /// Run tasks of `drape survey --plan` and write each run's result (docs/scale-out.md).
    Task(drape::survey::scaleout::TaskArgs),
    /// Reduce a result CSV: recovered anomaly and its statistics (docs/post-processing.md).
    Reduce(drape::reduce::cli::ReduceArgs),
    /// Plan one line of a bathymetry map: the depth profile to upload, its clearance and
    /// predicted noise beside constant depth and constant altitude (docs/plan.md).
    Plan(drape::line_plan::cli::PlanArgs),
    /// Fit eq 21's noise model (n_indep, n_path_coeff) from smoothed-planner runs (docs/planner.md).
    #[command(name = "fit-snr")]
    FitSnr(drape::fit_snr::FitSnrArgs),
    /// Compare a result CSV with a reference: tolerance or csv-compare tube per column.
    Compare(drape::compare::cli::CompareArgs),
    /// Run a regression suite against its baselines (docs/regression.md).
    Regress(drape::regress::cli::RegressArgs),
    /// Internal: load one FMU's binary in this (child) process; see probe.rs.
    #[command(name = "__probe-fmu", hide = true)]
    ProbeFmu { fmu: PathBuf },
}

#[derive(Args, Debug)]
struct RunArgs {
    /// System file (.ssp or .ssd) or FMU (.fmu).
    path: PathBuf,
    /// Set a parameter or start value: component.variable=value (repeatable).
    #[arg(long = "set", value_name = "COMPONENT.VARIABLE=VALUE")]
    set: Vec<String>,
    /// Overrides from a file: lines component.variable=value, `#` comments (repeatable;
    /// applied before --set).
    #[arg(long = "set-file", value_name = "FILE")]
    set_file: Vec<PathBuf>,
    /// Stop time, s (default: the system's DefaultExperiment).
    #[arg(long)]
    stop_time: Option<f64>,
    /// Base communication step, s (default: the system's, else 0.1).
    #[arg(long)]
    step: Option<f64>,
    /// Jacobi instead of Gauss-Seidel.
    #[arg(long)]
    jacobi: bool,
    /// Output CSV (default: <system name>_out.csv).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Record only these columns (component.variable, comma-separated).
    #[arg(long, value_delimiter = ',')]
    columns: Vec<String>,
    /// Extra directories to look for FMUs in (besides DRAPE_FMU_DIR and target/fmus).
    #[arg(long = "fmu-dir")]
    fmu_dirs: Vec<PathBuf>,
    /// On fmi2Discard, redo the step as halves up to N levels deep (needs FMU state support;
    /// default: stop the run).
    #[arg(long, value_name = "N")]
    retry_discard: Option<u32>,
    /// No progress bar, no FMU warnings on stderr.
    #[arg(short, long)]
    quiet: bool,
    #[command(flatten)]
    choice: SystemChoice,
}

/// What to take from a system file (both refused for a single FMU).
#[derive(Args, Debug, Clone, Default)]
struct SystemChoice {
    /// The .ssd of a .ssp archive (file name, with or without .ssd, or the name of its root
    /// element; default SystemStructure.ssd).
    #[arg(long, value_name = "NAME")]
    ssd: Option<String>,
    /// Apply only the parameter sets (ssv:ParameterSet name) of this name; default every set
    /// (a parameter bound by two sets is then refused).
    #[arg(long = "parameter-set", value_name = "NAME")]
    parameter_set: Option<String>,
}

#[derive(Args, Debug)]
struct InspectArgs {
    /// FMU (.fmu), a bare modelDescription file (.xml), or a system file (.ssp: its .ssd
    /// files; for the chosen one its components and parameter sets).
    #[arg(value_name = "FILE")]
    fmu: PathBuf,
    /// Print everything the reader read as JSON (model description as read, each variable's
    /// attributes with its declared type applied, the problems found) instead of the table.
    #[arg(long)]
    json: bool,
    /// The .ssd of a .ssp archive to describe (default SystemStructure.ssd).
    #[arg(long, value_name = "NAME")]
    ssd: Option<String>,
}

#[derive(Args, Debug)]
struct CheckArgs {
    /// FMU, .ssp or .ssd.
    path: PathBuf,
    #[arg(long = "fmu-dir")]
    fmu_dirs: Vec<PathBuf>,
    /// Check for a run under Jacobi (loops of connections are no algebraic loops there).
    #[arg(long)]
    jacobi: bool,
    #[command(flatten)]
    choice: SystemChoice,
}

/// Set once a write to standard output has failed: the rest of a listing is dropped.
static STDOUT_GONE: AtomicBool = AtomicBool::new(false);
/// Set if that failure was not EPIPE (a full disk): the command then exits 1.
static STDOUT_FAILED: AtomicBool = AtomicBool::new(false);

/// `println!` for the listings of `check` and `inspect`. When the reader has gone
/// (`drape check X | head -1`), writes fail with EPIPE, where `println!` panics (exit 101):
/// here the rest of the listing is dropped and the command ends as it would have, with its
/// own exit code, quietly and with its temporary files removed. Another write error is
/// reported once and makes the exit code 1.
macro_rules! out {
    () => {
        say(format_args!(""))
    };
    ($($arg:tt)*) => {
        say(format_args!($($arg)*))
    };
}

fn say(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return;
    }
    if let Err(e) = writeln!(std::io::stdout().lock(), "{line}") {
        STDOUT_GONE.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            STDOUT_FAILED.store(true, Ordering::Relaxed);
            eprintln!("drape: error: cannot write to standard output: {e}");
        }
    }
}

/// A progress bar as an observer (only on a terminal, not with --quiet).
struct Progress {
    bar: indicatif::ProgressBar,
    every: u64,
}

impl Observer for Progress {
    fn start(&mut self, _: &[Column]) -> Result<(), ObserverError> {
        Ok(())
    }
    fn record(&mut self, tick: u64, _: f64, _: &Sample<'_>) -> Result<(), ObserverError> {
        if tick.is_multiple_of(self.every) {
            self.bar.set_position(tick);
        }
        Ok(())
    }
    fn finish(&mut self, outcome: &Outcome) -> Result<(), ObserverError> {
        self.bar.set_position(outcome.ticks());
        self.bar.finish_and_clear();
        Ok(())
    }
}

fn load_options(extra: &[PathBuf], choice: &SystemChoice) -> LoadOptions {
    LoadOptions {
        ssd: choice.ssd.clone(),
        parameter_set: choice.parameter_set.clone(),
        ..LoadOptions::from_env_with(extra)
    }
}

fn run(args: &RunArgs) -> Result<ExitCode, drape::Error> {
    // From here on SIGINT/SIGTERM/SIGHUP end the run at a step boundary (see output.rs).
    let interrupt = Interrupt::install().map_err(|source| drape::output::OutputError::Io {
        path: PathBuf::from("<signal handlers>"),
        source,
    })?;
    let system = System::load(&args.path, &load_options(&args.fmu_dirs, &args.choice))?;
    if let Some(code) = refuse_unloadable(&system) {
        return Ok(code);
    }
    if !args.quiet {
        for c in &system.components {
            for w in c.fmu.warnings() {
                eprintln!("drape: warning: component {:?}: {w}", c.name);
            }
        }
    }
    let mut config = RunConfig {
        stop_time: args.stop_time,
        base_step: args.step,
        algorithm: if args.jacobi {
            Algorithm::Jacobi
        } else {
            Algorithm::GaussSeidel
        },
        echo_fmu_log: !args.quiet,
        columns: args.columns.clone(),
        discard: match args.retry_discard {
            Some(n) => drape::DiscardPolicy::Retry { max_halvings: n },
            None => drape::DiscardPolicy::Stop,
        },
        ..RunConfig::default()
    };
    match drape::set_file::read_set_files(&args.set_file) {
        Ok(v) => config.overrides.extend(v),
        Err(e) => {
            eprintln!("drape: error: {e}");
            return Ok(ExitCode::from(1));
        }
    }
    for s in &args.set {
        config.overrides.push(RunConfig::parse_set(s)?);
    }
    let output = match &args.output {
        Some(o) => o.clone(),
        None => default_output(&system.name),
    };
    // An FMI 3.0 array named in --columns is its elements.
    config.columns = system.columns(&config)?;
    let header = system.header(&config)?;
    let (mut master, ticks) = system.build(&config)?;
    // An unknown column is bad input: refused before any file exists.
    for name in &config.columns {
        if !master.columns().iter().any(|c| &c.name == name)
            && !master.fixed_names().any(|n| n == name)
        {
            return Err(drape::observer::ObserverError::UnknownColumn(name.clone()).into());
        }
    }
    let (staged, file) = Staged::create(&output)?;
    let mut csv =
        CsvObserver::from_writer(&output, Box::new(file), header).select(config.columns.clone());
    let show = !args.quiet && std::io::stderr().is_terminal();
    let mut progress = Progress {
        bar: if show {
            let bar = indicatif::ProgressBar::new(ticks);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} steps  {elapsed} (eta {eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            // Shown only for runs longer than a second.
            bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
            bar
        } else {
            indicatif::ProgressBar::hidden()
        },
        every: (ticks / 1000).max(1),
    };
    let started = std::time::Instant::now();
    let bar = progress.bar.clone();
    let reveal = show.then(|| {
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_secs(1));
            if !bar.is_finished() {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
        })
    });
    let mut stop = interrupt.clone();
    let result = master.run(ticks, &mut [&mut csv, &mut progress, &mut stop]);
    drop(reveal);
    drop(csv);
    let result = match result {
        Ok(outcome) => staged
            .commit()
            .map(|()| outcome)
            .map_err(|e| (e.to_string(), None)),
        Err(e) => Err((e.to_string(), Some(staged))),
    };
    match result {
        Ok(drape::Outcome::Terminated {
            ticks,
            component,
            time,
        }) => {
            // A component asked to end the simulation (fmi2Terminated): a clean end, exit 0.
            // Where it got past the last completed step, its last row is at `time`.
            let last_step_end = master.clock().time(ticks);
            let partial = if time > last_step_end {
                format!(", then the refused step up to t = {time} s")
            } else {
                String::new()
            };
            // FMI 2.0 asks through fmi2Terminated, FMI 3.0 through fmi3DoStep's out-argument.
            let v3 = system.components.iter().any(|c| {
                c.name == component && c.fmu.info().fmi_version == drape::slave::FmiVersion::V3
            });
            let how = if v3 {
                "terminateSimulation"
            } else {
                "fmi2Terminated"
            };
            eprintln!(
                "drape: component {component:?} ended the simulation at t = {time} s \
                 ({how}); {ticks} completed steps of {}{partial} -> {}",
                system.name,
                output.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Ok(outcome) => {
            if !args.quiet {
                eprintln!(
                    "drape: {} steps of {} in {:.2} s -> {}",
                    outcome.ticks(),
                    system.name,
                    started.elapsed().as_secs_f64(),
                    output.display()
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Err((e, staged)) => {
            eprintln!("drape: run failed: {e}");
            if let Some(staged) = staged {
                eprintln!("drape: {}", staged.keep_partial(&e));
            }
            if output.exists() {
                eprintln!(
                    "drape: {} is unchanged (still the earlier file)",
                    output.display()
                );
            } else {
                eprintln!("drape: {} was not created", output.display());
            }
            Ok(ExitCode::from(3))
        }
    }
}

/// Reads what `drape inspect` shows: from an FMU (unzipped and read, not checked) or a bare
/// modelDescription .xml.
fn read_for_inspect(
    path: &std::path::Path,
) -> Result<
    (
        drape::fmu::Description,
        drape::slave::ModelInfo,
        Vec<drape::fmu::FmuProblem>,
    ),
    drape::Error,
> {
    let is_xml = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xml"));
    if is_xml {
        let bad = |detail: String| drape::fmu::FmuError::ModelDescription {
            path: path.to_owned(),
            detail,
        };
        let bytes = drape::output::read_user_file(
            path,
            drape::fmu::unzip::MAX_XML_ENTRY,
            "a model description",
        )
        .map_err(|e| bad(e.to_string()))?;
        let text = String::from_utf8(bytes).map_err(|e| bad(format!("not UTF-8: {e}")))?;
        Ok(drape::fmu::read_model_description(&text).map_err(bad)?)
    } else {
        let (fmu, problems) = Fmu::open_unchecked(path, &drape::fmu::UnzipLimits::default())?;
        Ok((
            fmu.model_description().clone(),
            fmu.info().clone(),
            problems,
        ))
    }
}

/// Each variable's attributes with its declared type applied, for `inspect --json`: FMI 2.0's
/// from drape-fmi2, FMI 3.0's as the engine sees them (and what it cannot use, with why).
fn effective_json(
    md: &drape::fmu::Description,
    info: &drape::slave::ModelInfo,
) -> Vec<serde_json::Value> {
    match md {
        drape::fmu::Description::Fmi2(md) => md
            .model_variables
            .iter()
            .map(|v| {
                let mut e = serde_json::to_value(md.effective(v)).unwrap_or_default();
                if let Some(o) = e.as_object_mut() {
                    o.insert("name".into(), v.name.clone().into());
                    o.insert(
                        "initial".into(),
                        v.initial_or_default().map(|i| i.name()).into(),
                    );
                }
                e
            })
            .collect(),
        drape::fmu::Description::Fmi3(_) => info
            .variables
            .iter()
            .filter(|v| info.element(v.vr).is_none())
            .map(|v| {
                serde_json::json!({
                    "name": v.name,
                    "type": v.fmi3_type.map(|t| t.name()),
                    "unit": v.unit,
                    "displayUnit": v.display_unit,
                    "min": v.min,
                    "max": v.max,
                    "initial": v.initial.map(|i| i.name()),
                })
            })
            .chain(info.arrays.iter().map(|a| array_json(info, a)))
            .chain(
                info.unsupported
                    .iter()
                    .map(|u| serde_json::json!({ "name": u.name, "unsupported": u.why })),
            )
            .collect(),
    }
}

/// A start value as text: numbers as Rust's shortest round-trip form, enumerations with their
/// item name, strings in quotes.
fn plain_start(info: &drape::slave::ModelInfo, v: &drape::slave::Variable) -> String {
    use drape::slave::Value;
    match &v.start {
        None => String::new(),
        Some(Value::String(s)) => format!("\"{s}\""),
        Some(Value::Integer(i)) => {
            let item = v
                .declared_type
                .as_deref()
                .and_then(|d| info.enumeration(d))
                .and_then(|items| items.iter().find(|it| it.value == *i));
            match item {
                Some(it) => format!("{i} ({})", it.name),
                None => i.to_string(),
            }
        }
        Some(x) => x.to_string(),
    }
}

/// `<system name>_out.csv` in the working directory, whatever the name holds: path
/// separators and `..` in a system's name never move the output elsewhere.
fn default_output(system_name: &str) -> PathBuf {
    let safe: String = system_name
        .chars()
        .map(|c| {
            if c == '/' || c == '\\' || c.is_control() {
                '_'
            } else {
                c
            }
        })
        .collect();
    let safe = safe.trim_start_matches('.');
    let safe = if safe.is_empty() { "system" } else { safe };
    PathBuf::from(format!("{safe}_out.csv"))
}

/// `drape inspect` of a system file: its .ssd files (of a .ssp), and for the chosen one its
/// name, components (name, source, parameter sets) and every parameter set's name.
fn inspect_system(args: &InspectArgs) -> Result<ExitCode, drape::Error> {
    let file = drape::ssp::open_all(&args.fmu, args.ssd.as_deref())?;
    let spec = &file.spec;
    let sets = drape::ssp::parameter_set_names(spec);
    if args.json {
        let components: Vec<_> = spec
            .components
            .iter()
            .map(|c| {
                serde_json::json!({
                    "name": c.name,
                    "source": c.source,
                    "parameter_sets": c.parameter_sets,
                })
            })
            .collect();
        let doc = serde_json::json!({
            "ssd_files": file.ssd_files,
            "ssd": file.ssd,
            "name": spec.name,
            "components": components,
            "parameter_sets": sets,
        });
        out!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        return Ok(ExitCode::SUCCESS);
    }
    if !file.ssd_files.is_empty() {
        out!(
            "{}: {} system structure file(s): {}",
            args.fmu.display(),
            file.ssd_files.len(),
            file.ssd_files.join(", ")
        );
    }
    out!("system {:?} ({}):", spec.name, file.ssd);
    let w = spec
        .components
        .iter()
        .map(|c| c.name.len())
        .max()
        .unwrap_or(0)
        .max("component".len());
    let ws = spec
        .components
        .iter()
        .map(|c| c.source.len())
        .max()
        .unwrap_or(0)
        .max("source".len());
    out!("  {:w$}  {:ws$}  parameter sets", "component", "source");
    for c in &spec.components {
        out!(
            "  {:w$}  {:ws$}  {}",
            c.name,
            c.source,
            c.parameter_sets.join(", ")
        );
    }
    if sets.is_empty() {
        out!("parameter sets: none");
    } else {
        out!("parameter sets: {}", sets.join(", "));
    }
    Ok(ExitCode::SUCCESS)
}

/// An FMI 3.0 array for `inspect --json`: its dimensions (each a size, or the structural
/// parameter that sizes it and its value) and its elements' names.
fn array_json(
    info: &drape::slave::ModelInfo,
    a: &drape::arrays::ArrayVariable,
) -> serde_json::Value {
    let dims: Vec<serde_json::Value> = a
        .dims
        .iter()
        .zip(&a.shape)
        .map(|(d, size)| match d {
            drape::arrays::Extent::Fixed(_) => serde_json::json!({ "size": size }),
            drape::arrays::Extent::Variable(vr) => serde_json::json!({
                "size": size,
                "valueReference": vr,
                "variable": info.variables.iter().find(|v| v.vr == *vr).map(|v| v.name.clone()),
            }),
        })
        .collect();
    serde_json::json!({
        "name": a.var.name,
        "type": a.var.fmi3_type.map(|t| t.name()),
        "causality": a.var.causality.name(),
        "dimensions": dims,
        "elements": (0..a.len()).map(|k| a.element_name(k)).collect::<Vec<_>>(),
        "unit": a.var.unit,
        "min": a.var.min,
        "max": a.var.max,
    })
}

/// The rows of `inspect`'s table: the scalars, and each FMI 3.0 array once at its place in
/// the model (its type with its dimensions, its start values), not its elements.
fn inspect_rows(info: &drape::slave::ModelInfo) -> Vec<[String; 10]> {
    let scalars: Vec<&drape::slave::Variable> = info
        .variables
        .iter()
        .filter(|v| info.element(v.vr).is_none())
        .collect();
    let mut rows = Vec::new();
    let mut arrays = info.arrays.iter().peekable();
    for (i, v) in scalars.iter().enumerate() {
        while let Some(a) = arrays.next_if(|a| a.at <= i) {
            rows.push(array_row(info, a));
        }
        rows.push(scalar_row(info, v));
    }
    rows.extend(arrays.map(|a| array_row(info, a)));
    rows
}

fn array_row(info: &drape::slave::ModelInfo, a: &drape::arrays::ArrayVariable) -> [String; 10] {
    let mut row = scalar_row(info, &a.var);
    row[4] = format!("{}{}", row[4], a.shape_text(info));
    row[6] = a
        .start
        .iter()
        .map(|x| match x {
            drape::Value::Real(x) => drape::observer::fmt_real(*x),
            other => other.to_string(),
        })
        .collect::<Vec<_>>()
        .join(" ");
    row
}

fn scalar_row(info: &drape::slave::ModelInfo, v: &drape::slave::Variable) -> [String; 10] {
    [
        v.name.clone(),
        v.vr.to_string(),
        if v.structural {
            "structuralParameter".to_string()
        } else {
            v.causality.name().to_string()
        },
        v.variability.name().to_string(),
        v.fmi3_type.map_or(v.ty.name(), |t| t.name()).to_string(),
        v.declared_type.clone().unwrap_or_default(),
        plain_start(info, v),
        v.unit.clone().unwrap_or_default(),
        v.display_unit.clone().unwrap_or_default(),
        v.description.clone().unwrap_or_default(),
    ]
}

fn inspect(args: &InspectArgs) -> Result<ExitCode, drape::Error> {
    let ext = args
        .fmu
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext == "ssp" || ext == "ssd" {
        return inspect_system(args);
    }
    if args.ssd.is_some() {
        return Err(drape::ConfigError::SystemOptionsOnFmu {
            path: args.fmu.clone(),
        }
        .into());
    }
    let (md, info, problems) = read_for_inspect(&args.fmu)?;
    if args.json {
        let effective = effective_json(&md, &info);
        let doc = serde_json::json!({
            "modelDescription": md,
            "effective": effective,
            "aliasSets": alias_sets(&info)
                .iter()
                .map(|(_, names)| names.clone())
                .collect::<Vec<_>>(),
            "problems": problems.iter().map(|p| p.to_string()).collect::<Vec<_>>(),
        });
        out!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
        return Ok(ExitCode::SUCCESS);
    }
    out!(
        "model:      {} ({})",
        info.model_name,
        info.model_identifier
    );
    match info.fmi_version {
        drape::slave::FmiVersion::V2 => out!("guid:       {}", info.guid),
        drape::slave::FmiVersion::V3 => out!("token:      {} (FMI 3.0)", info.guid),
    }
    if let Some(t) = &info.generation_tool {
        out!("tool:       {t}");
    }
    if let Some(d) = &info.description {
        out!("about:      {d}");
    }
    let de = info.default_experiment;
    let parts: Vec<String> = [
        ("start", de.start_time),
        ("stop", de.stop_time),
        ("step", de.step_size),
        ("tolerance", de.tolerance),
    ]
    .iter()
    .filter_map(|(k, v)| v.map(|v| format!("{k} {}", drape::observer::fmt_real(v))))
    .collect();
    out!(
        "experiment: {}",
        if parts.is_empty() {
            "(none)".to_string()
        } else {
            parts.join(", ")
        }
    );
    out!();
    let header = [
        "name",
        "vr",
        "causality",
        "variability",
        "type",
        "declared type",
        "start",
        "unit",
        "display unit",
        "description",
    ];
    let rows = inspect_rows(&info);
    let mut width = header.map(|h| h.chars().count());
    for r in &rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut out = String::new();
        for (i, c) in cells.iter().enumerate() {
            if i + 1 == cells.len() {
                out.push_str(c);
            } else {
                out.push_str(c);
                out.push_str(&" ".repeat(width[i] - c.chars().count() + 2));
            }
        }
        out!("{}", out.trim_end());
    };
    line(&header.map(str::to_string));
    for r in &rows {
        line(r);
    }
    let sets = alias_sets(&info);
    if !sets.is_empty() {
        out!();
        out!("alias sets (one value each; a master sets them through the settable one):");
        for (key, names) in &sets {
            out!("  {key}: {}", names.join(", "));
        }
    }
    if !info.unsupported.is_empty() {
        out!();
        out!("read but not usable yet (refused where named):");
        for u in &info.unsupported {
            out!("  {}: {}", u.name, u.why);
        }
    }
    if !problems.is_empty() {
        eprintln!(
            "drape: {} problem(s) (drape check lists them):",
            problems.len()
        );
        for p in &problems {
            eprintln!("  - {p}");
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The alias sets of a model (FMI 2.0: variables sharing a value reference and base type),
/// each as ("<type> vr <n>", names in model order), in model order of their first member.
fn alias_sets(info: &drape::slave::ModelInfo) -> Vec<(String, Vec<String>)> {
    let mut sets: Vec<(String, Vec<String>)> = Vec::new();
    for v in &info.variables {
        let first = info.aliases(v).next().map(|f| std::ptr::eq(f, v));
        if first != Some(true) || info.aliases(v).nth(1).is_none() {
            continue;
        }
        sets.push((
            format!("{} vr {}", v.ty.name(), v.vr),
            info.aliases(v).map(|a| a.name.clone()).collect(),
        ));
    }
    sets
}

/// Loads every distinct FMU of `system` in a child process first ([`drape::probe`]): a
/// binary that crashes or cannot be instantiated is refused with exit 1.
fn refuse_unloadable(system: &System) -> Option<ExitCode> {
    let problems =
        drape::probe::probe_all(system.components.iter().map(|c| c.fmu.path().to_owned()));
    if problems.is_empty() {
        return None;
    }
    for p in &problems {
        eprintln!("drape: error: {p}");
    }
    Some(ExitCode::from(1))
}

fn check(args: &CheckArgs) -> Result<ExitCode, drape::Error> {
    let opts = load_options(&args.fmu_dirs, &args.choice);
    let algorithm = if args.jacobi {
        drape::Algorithm::Jacobi
    } else {
        drape::Algorithm::GaussSeidel
    };
    let report = drape::system::check_file_for(&args.path, &opts, algorithm)?;
    for w in &report.warnings {
        out!("  warning: {w}");
    }
    let mut problems = report.problems;
    // Structure fine: now load each binary (in a child process) and instantiate it.
    if problems.is_empty() {
        let system = System::load(&args.path, &opts)?;
        problems =
            drape::probe::probe_all(system.components.iter().map(|c| c.fmu.path().to_owned()));
    }
    if problems.is_empty() {
        out!("{}: OK", args.path.display());
        return Ok(ExitCode::SUCCESS);
    }
    out!("{}: {} problem(s)", args.path.display(), problems.len());
    for p in &problems {
        out!("  - {p}");
    }
    Ok(ExitCode::from(1))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run(a) => run(a),
        Command::Inspect(a) => inspect(a),
        Command::Check(a) => check(a),
        Command::Survey(a) => return drape::survey::cli::survey(a),
        Command::Study(a) => return drape::survey::cli::study(a),
        Command::Task(a) => return drape::survey::scaleout::task_main(a),
        Command::Reduce(a) => return drape::reduce::cli::reduce(a),
        Command::FitSnr(a) => return drape::fit_snr::main(a),
        Command::Plan(a) => return drape::line_plan::cli::main(a),
        Command::Compare(a) => return drape::compare::cli::main(a),
        Command::Regress(a) => return drape::regress::cli::main(a),
        Command::ProbeFmu { fmu } => {
            let problems = drape::probe::probe_here(fmu);
            for p in &problems {
                println!("{p}");
            }
            return ExitCode::from(u8::from(!problems.is_empty()));
        }
    };
    match result {
        Ok(_) if STDOUT_FAILED.load(Ordering::Relaxed) => ExitCode::from(1),
        Ok(code) => code,
        Err(e) => {
            eprintln!("drape: error: {e}");
            ExitCode::from(1)
        }
    }
}
