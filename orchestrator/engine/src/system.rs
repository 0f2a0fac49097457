//! A loaded system (from `.ssp`, `.ssd` or a single `.fmu`) and how to run it: in memory,
//! to CSV, or many runs in parallel.
//!
//! FMUs are unzipped once when the system is loaded and shared by all runs; each run creates
//! its own instances on the thread that runs it, so runs are independent and their results
//! depend only on their [`RunConfig`] (same seed ⇒ same bytes, whatever the thread count).

use crate::fmu::{Fmu, FmuError, InstanceOptions};
use crate::master::{
    Algorithm, BuildError, ComponentSetup, Master, MasterOptions, SimError, DEFAULT_STEP,
};
use crate::observer::{CsvObserver, MemoryObserver, Observer, ObserverError, Outcome, Recording};
use crate::slave::{Causality, ModelInfo, Value, VarType, Variable};
use crate::ssp::{self, ConnectionSpec, ConnectorSpec, ParameterSpec, SspError};
use crate::transform::UnitRef;
use std::path::{Path, PathBuf};
use std::sync::Arc;

mod arrays;

/// Everything that can go wrong in drape's public API.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Fmu(#[from] FmuError),
    #[error(transparent)]
    Ssp(#[from] SspError),
    #[error(transparent)]
    Build(#[from] BuildError),
    #[error(transparent)]
    Sim(Box<SimError>),
    #[error(transparent)]
    Observer(#[from] ObserverError),
    #[error(transparent)]
    Config(Box<ConfigError>),
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// A run to CSV ([`System::run_to_csv`]) failed; what it wrote is kept as `partial`.
    #[error("{source}; {partial}")]
    Partial {
        source: Box<Error>,
        partial: crate::output::Partial,
    },
}

impl From<ConfigError> for Error {
    fn from(e: ConfigError) -> Error {
        Error::Config(Box::new(e))
    }
}

impl From<SimError> for Error {
    fn from(e: SimError) -> Error {
        Error::Sim(Box::new(e))
    }
}

impl Error {
    /// Did the run start and then fail (so partial results exist)?
    pub fn is_mid_run(&self) -> bool {
        match self {
            Error::Sim(_) => true,
            Error::Partial { source, .. } => source.is_mid_run(),
            _ => false,
        }
    }
}

/// A bad setting: overrides, step, stop time, FMU paths.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("--set {0:?}: expected component.variable=value")]
    SetSyntax(String),
    #[error("{origin}: unknown component {component:?} (components: {})", known.join(", "))]
    UnknownComponent {
        origin: String,
        component: String,
        known: Vec<String>,
    },
    #[error("{origin}: component {component:?} has no variable {variable:?}{note}")]
    UnknownVariable {
        origin: String,
        component: String,
        variable: String,
        /// Why, when the model has the name but drape cannot set it (an FMI 3.0 array, …).
        note: String,
    },
    #[error("{origin}: {component}.{variable} ({causality}, {variability}) cannot be set; only parameters, inputs and exact/approx start values can")]
    NotSettable {
        origin: String,
        component: String,
        variable: String,
        causality: &'static str,
        variability: &'static str,
    },
    #[error("{origin}: {component}.{variable}: {text:?} is not a valid {ty}{}", if *ty == VarType::Real { " (a finite number)".to_string() } else if items.is_empty() { String::new() } else { format!(" (items: {})", items.join(", ")) })]
    BadValue {
        origin: String,
        component: String,
        variable: String,
        text: String,
        ty: VarType,
        items: Vec<String>,
    },
    #[error("{origin}: {component}.{variable} = {value} is outside its declared bounds [{}, {}]", min.map_or("-inf".to_string(), |x| x.to_string()), max.map_or("+inf".to_string(), |x| x.to_string()))]
    OutOfBounds {
        origin: String,
        component: String,
        variable: String,
        value: f64,
        min: Option<f64>,
        max: Option<f64>,
    },
    #[error("component {component:?}: FMU {source_attr:?} not found (tried {})", tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    FmuNotFound {
        component: String,
        source_attr: String,
        tried: Vec<PathBuf>,
    },
    #[error("base step {0} must be positive and finite")]
    Step(f64),
    #[error("stop time {stop} is not start {start} plus a whole number of steps of {step} s")]
    StopTime { start: f64, stop: f64, step: f64 },
    #[error(
        "component {component:?}: step {step} s is not a whole multiple of the base step {base} s"
    )]
    Decimation {
        component: String,
        step: f64,
        base: f64,
    },
    #[error("the run needs {ticks} steps of component {component:?} with multiplier {multiplier}: the stop time must fall on one of its steps")]
    StopNotOnComponentStep {
        component: String,
        multiplier: u32,
        ticks: u64,
    },
    #[error("{path}: unknown file type; expected .ssp, .ssd or .fmu")]
    FileType { path: PathBuf },
    #[error("{origin}: {variable}: the value is in unit {unit:?}, {detail}")]
    ParameterUnit {
        origin: String,
        /// `component.variable`.
        variable: String,
        unit: String,
        detail: String,
    },
    #[error("--ssd and --parameter-set choose inside a system file; {path} is an FMU")]
    SystemOptionsOnFmu { path: PathBuf },
    /// An FMI 3.0 array set with as many values as it does not have.
    #[error("{origin}: {array} takes {expected} value(s) ({why}) but {given} were given")]
    ArrayLength {
        origin: String,
        /// `component.array`.
        array: String,
        given: usize,
        expected: String,
        /// What sizes it (its dimensions, or the structural parameter and who set it).
        why: String,
    },
    #[error("component {component:?}: {detail}")]
    ArraySize { component: String, detail: String },
}

/// Where FMUs named by a system file are looked for, besides the path relative to the file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoadOptions {
    /// Directories searched (in order) for the FMU's file name when the relative path does
    /// not exist. `DRAPE_FMU_DIR` (colon-separated) is appended by [`LoadOptions::from_env`].
    pub fmu_dirs: Vec<PathBuf>,
    /// The `.ssd` of a `.ssp` to load (file name with or without `.ssd`, or its root's
    /// `name`; default `SystemStructure.ssd`). The CLI's `--ssd`.
    pub ssd: Option<String>,
    /// Apply only the parameter sets of this name (as libcosim's named parameter sets; the
    /// CLI's `--parameter-set`); default every set, a parameter bound by two sets refused.
    pub parameter_set: Option<String>,
}

impl LoadOptions {
    /// `DRAPE_FMU_DIR` entries, then `target/fmus` under the current directory.
    pub fn from_env() -> LoadOptions {
        let mut fmu_dirs: Vec<PathBuf> = std::env::var_os("DRAPE_FMU_DIR")
            .map(|v| std::env::split_paths(&v).collect())
            .unwrap_or_default();
        fmu_dirs.push(PathBuf::from("target/fmus"));
        LoadOptions {
            fmu_dirs,
            ..LoadOptions::default()
        }
    }

    /// [`LoadOptions::from_env`] with `first` searched before those directories (the CLI's
    /// `--fmu-dir`).
    pub fn from_env_with(first: &[PathBuf]) -> LoadOptions {
        let mut fmu_dirs = first.to_vec();
        fmu_dirs.append(&mut LoadOptions::from_env().fmu_dirs);
        LoadOptions {
            fmu_dirs,
            ..LoadOptions::default()
        }
    }

    /// The `.ssd` and parameter set choices, for [`ssp::open_with`].
    pub fn open_options(&self) -> ssp::OpenOptions {
        ssp::OpenOptions {
            ssd: self.ssd.clone(),
            parameter_set: self.parameter_set.clone(),
        }
    }

    /// Refuses `--ssd`/`--parameter-set` for a single FMU (they would be ignored).
    fn refuse_for_fmu(&self, path: &Path) -> Result<(), ConfigError> {
        if self.ssd.is_some() || self.parameter_set.is_some() {
            return Err(ConfigError::SystemOptionsOnFmu {
                path: path.to_owned(),
            });
        }
        Ok(())
    }
}

/// One component of a loaded system.
#[derive(Debug, Clone)]
pub struct SystemComponent {
    pub name: String,
    pub fmu: Arc<Fmu>,
    /// Step size from the system file (`osp:StepSizeHint`), s.
    pub step_size_hint: Option<f64>,
    pub parameters: Vec<ParameterSpec>,
    pub connectors: Vec<ConnectorSpec>,
}

/// A loaded, checked system.
#[derive(Debug)]
pub struct System {
    pub name: String,
    pub path: PathBuf,
    /// SHA-256 of the system file (or of the single FMU).
    pub sha256: String,
    pub components: Vec<SystemComponent>,
    pub connections: Vec<ConnectionSpec>,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub base_step: Option<f64>,
    /// What [`LoadOptions`] chose inside the system file: the `.ssd` of a `.ssp` (when
    /// `--ssd` was given) and the parameter set; recorded in the CSV header.
    pub choice: Vec<(String, String)>,
    _file: Option<ssp::SystemFile>,
}

/// One run's settings.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunConfig {
    /// `component.variable` = value text, applied after the system file's parameter bindings.
    pub overrides: Vec<(String, String)>,
    pub stop_time: Option<f64>,
    pub base_step: Option<f64>,
    pub algorithm: Algorithm,
    /// Print FMU warnings and errors to stderr as they are logged.
    pub echo_fmu_log: bool,
    /// Record only these columns (default: all outputs).
    pub columns: Vec<String>,
    /// fmi2Discard handling (default: stop).
    pub discard: crate::master::DiscardPolicy,
}

impl RunConfig {
    pub fn set(mut self, name: &str, value: &str) -> Self {
        self.overrides.push((name.into(), value.into()));
        self
    }
    pub fn stop_time(mut self, t: f64) -> Self {
        self.stop_time = Some(t);
        self
    }
    pub fn base_step(mut self, h: f64) -> Self {
        self.base_step = Some(h);
        self
    }
    pub fn algorithm(mut self, a: Algorithm) -> Self {
        self.algorithm = a;
        self
    }
    pub fn columns(mut self, c: Vec<String>) -> Self {
        self.columns = c;
        self
    }

    /// Parses `--set component.variable=value`.
    pub fn parse_set(arg: &str) -> Result<(String, String), ConfigError> {
        match arg.split_once('=') {
            Some((k, v)) if k.contains('.') && !k.trim().is_empty() => {
                Ok((k.trim().into(), v.into()))
            }
            _ => Err(ConfigError::SetSyntax(arg.into())),
        }
    }
}

/// Parses a value's text for `var` (Enumeration: an item name or its integer value).
pub fn parse_value(info: &ModelInfo, var: &Variable, text: &str) -> Option<Value> {
    let t = text.trim();
    match var.ty {
        // NaN, inf and overflowing literals (1e400) are refused before the run.
        VarType::Real => t
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .map(Value::Real),
        VarType::Integer => t.parse::<i64>().ok().map(Value::Integer),
        VarType::Boolean => match t {
            "true" | "1" => Some(Value::Boolean(true)),
            "false" | "0" => Some(Value::Boolean(false)),
            _ => None,
        },
        VarType::String => Some(Value::String(text.into())),
        VarType::Enumeration => {
            let items = var
                .declared_type
                .as_deref()
                .and_then(|d| info.enumeration(d))
                .unwrap_or(&[]);
            if let Ok(i) = t.parse::<i64>() {
                (items.is_empty() || items.iter().any(|it| it.value == i))
                    .then_some(Value::Integer(i))
            } else {
                items
                    .iter()
                    .find(|it| it.name == t)
                    .map(|it| Value::Integer(it.value))
            }
        }
    }
}

fn resolve_source(
    base_dir: &Path,
    source: &str,
    opts: &LoadOptions,
) -> Result<PathBuf, Vec<PathBuf>> {
    let mut tried = Vec::new();
    let rel = source.strip_prefix("file://").unwrap_or(source);
    let direct = base_dir.join(rel);
    if direct.is_file() {
        return Ok(direct);
    }
    tried.push(direct);
    if let Some(file) = Path::new(rel).file_name() {
        for d in &opts.fmu_dirs {
            let p = d.join(file);
            if p.is_file() {
                return Ok(p);
            }
            tried.push(p);
        }
    }
    Err(tried)
}

impl System {
    /// Loads a `.ssp`, `.ssd` or `.fmu` and checks it completely (FMUs, connections,
    /// parameter bindings) so that errors surface before any run.
    pub fn load(path: &Path, opts: &LoadOptions) -> Result<System, Error> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let system = match ext.as_str() {
            "fmu" => {
                opts.refuse_for_fmu(path)?;
                Self::from_fmu(path)?
            }
            "ssp" | "ssd" => Self::from_system_file(path, opts)?,
            _ => {
                return Err(ConfigError::FileType {
                    path: path.to_owned(),
                }
                .into())
            }
        };
        system.check()?;
        Ok(system)
    }

    fn from_fmu(path: &Path) -> Result<System, Error> {
        let fmu = Fmu::open(path)?;
        let info = fmu.info().clone();
        Ok(System {
            name: info.model_identifier.clone(),
            path: path.to_owned(),
            sha256: fmu.sha256().to_owned(),
            components: vec![SystemComponent {
                name: info.model_identifier.clone(),
                fmu,
                step_size_hint: None,
                parameters: Vec::new(),
                connectors: Vec::new(),
            }],
            connections: Vec::new(),
            start_time: info.default_experiment.start_time.unwrap_or(0.0),
            stop_time: info.default_experiment.stop_time,
            base_step: info.default_experiment.step_size,
            choice: Vec::new(),
            _file: None,
        })
    }

    fn from_system_file(path: &Path, opts: &LoadOptions) -> Result<System, Error> {
        let file = ssp::open_with(path, &opts.open_options())?;
        let spec = &file.spec;
        let mut components = Vec::new();
        let mut opened = std::collections::HashMap::new();
        for c in &spec.components {
            let fmu_path = resolve_source(&spec.base_dir, &c.source, opts).map_err(|tried| {
                ConfigError::FmuNotFound {
                    component: c.name.clone(),
                    source_attr: c.source.clone(),
                    tried,
                }
            })?;
            components.push(SystemComponent {
                name: c.name.clone(),
                fmu: open_shared(&mut opened, &fmu_path)?,
                step_size_hint: c.step_size_hint,
                parameters: c.parameters.clone(),
                connectors: c.connectors.clone(),
            });
        }
        Ok(System {
            name: spec.name.clone(),
            path: path.to_owned(),
            sha256: file.sha256.clone(),
            components,
            connections: spec.connections.clone(),
            start_time: spec.start_time.unwrap_or(0.0),
            stop_time: spec.stop_time,
            base_step: spec.base_step,
            choice: opts
                .ssd
                .as_ref()
                .map(|_| ("ssd".to_string(), file.ssd.clone()))
                .into_iter()
                .chain(
                    opts.parameter_set
                        .clone()
                        .map(|p| ("parameter_set".to_string(), p)),
                )
                .collect(),
            _file: Some(file),
        })
    }

    fn component(&self, name: &str, origin: &str) -> Result<&SystemComponent, ConfigError> {
        self.components
            .iter()
            .find(|c| c.name == name)
            .ok_or_else(|| ConfigError::UnknownComponent {
                origin: origin.into(),
                component: name.into(),
                known: self.components.iter().map(|c| c.name.clone()).collect(),
            })
    }

    /// A parameter binding's value, converted from the `unit` of its `ssv:Real` (if any).
    fn binding_value(
        &self,
        info: &ModelInfo,
        c: &SystemComponent,
        p: &ParameterSpec,
    ) -> Result<(usize, Variable, Value, String), ConfigError> {
        let origin = format!("{} parameter binding ({})", self.path.display(), p.origin);
        let unit = p.unit.as_deref().map(|name| UnitRef {
            name,
            base: p.unit_base.as_ref(),
        });
        let (ci, var, value) =
            self.resolve_value_in(info, &c.name, &p.name, &p.text, &origin, unit)?;
        Ok((ci, var, value, origin))
    }

    /// Resolves a value for `component.variable` given as text, in `info` (the component's
    /// model as the run sizes it), in `unit` if given: converted into the variable's unit
    /// (the FMU's, else the one its connector declares) before the bounds are checked.
    fn resolve_value_in(
        &self,
        info: &ModelInfo,
        component: &str,
        variable: &str,
        text: &str,
        origin: &str,
        unit: Option<UnitRef<'_>>,
    ) -> Result<(usize, Variable, Value), ConfigError> {
        let c = self.component(component, origin)?;
        let ci = self
            .components
            .iter()
            .position(|x| x.name == component)
            .unwrap_or(0);
        // Any name of an alias set sets the set's one settable member.
        let var = info
            .settable(variable)
            .ok_or_else(|| ConfigError::UnknownVariable {
                origin: origin.into(),
                component: component.into(),
                variable: variable.into(),
                note: info.missing_note(variable),
            })?;
        if !var.is_settable() {
            return Err(ConfigError::NotSettable {
                origin: origin.into(),
                component: component.into(),
                variable: variable.into(),
                causality: var.causality.name(),
                variability: var.variability.name(),
            });
        }
        let value = parse_value(info, var, text).ok_or_else(|| ConfigError::BadValue {
            origin: origin.into(),
            component: component.into(),
            variable: variable.into(),
            text: text.into(),
            ty: var.ty,
            items: var
                .declared_type
                .as_deref()
                .and_then(|d| info.enumeration(d))
                .map(|items| {
                    items
                        .iter()
                        .map(|i| format!("{}={}", i.name, i.value))
                        .collect()
                })
                .unwrap_or_default(),
        })?;
        let value = match (unit, value) {
            (Some(from), Value::Real(x)) => {
                let unit_err = |detail: String| ConfigError::ParameterUnit {
                    origin: origin.into(),
                    variable: format!("{component}.{variable}"),
                    unit: from.name.into(),
                    detail,
                };
                let end = crate::transform::End {
                    info,
                    var,
                    connector: c.connectors.iter().find(|k| k.name == variable),
                };
                let to = end.fmu_unit().or_else(|| end.connector_unit()).ok_or_else(|| {
                    unit_err(
                        "but the variable has no unit (neither in the FMU nor on a connector): drape cannot tell what to convert it to"
                            .into(),
                    )
                })?;
                let a = crate::transform::convert(from, to)
                    .map_err(|why| unit_err(format!("the variable's is {:?}: {why}", to.name)))?;
                Value::Real(a.apply(x))
            }
            (_, v) => v,
        };
        let number = match value {
            Value::Real(x) => Some(x),
            // Exact up to 2^53; the bounds of 64-bit types are only as exact in f64.
            Value::Integer(i) => Some(i as f64),
            Value::Boolean(_) | Value::String(_) => None,
        };
        if let Some(x) = number {
            // NaN is outside every bound.
            let below = var.min.is_some_and(|m| x.is_nan() || x < m);
            let above = var.max.is_some_and(|m| x.is_nan() || x > m);
            if below || above {
                return Err(ConfigError::OutOfBounds {
                    origin: origin.into(),
                    component: component.into(),
                    variable: variable.into(),
                    value: x,
                    min: var.min,
                    max: var.max,
                });
            }
        }
        Ok((ci, var.clone(), value))
    }

    /// All parameter values per component for a config: system-file bindings, then overrides.
    /// Returns (component index, variable, value, origin).
    /// FMI 3.0 structural parameters are among them (set in Configuration Mode), the one
    /// an array's `--set` implies too; an array's `--set` gives one binding per element.
    pub fn bindings(
        &self,
        config: &RunConfig,
    ) -> Result<Vec<(usize, Variable, Value, String)>, ConfigError> {
        let structural = self.structural_bindings(config)?;
        let infos = self.sized_infos(&structural)?;
        let mut out: Vec<(usize, Variable, Value, String)> = Vec::new();
        let mut put = |entry: (usize, Variable, Value, String)| match out.iter_mut().find(|e| {
            e.0 == entry.0 && e.1.vr == entry.1.vr && e.1.ty.space() == entry.1.ty.space()
        }) {
            Some(e) => *e = entry,
            None => out.push(entry),
        };
        for (ci, c) in self.components.iter().enumerate() {
            for p in &c.parameters {
                put(self.binding_value(&infos[ci], c, p)?);
            }
        }
        // What only an array's length sets, then every --set in order.
        for b in structural.iter().filter(|b| b.3.starts_with("inferred")) {
            put(b.clone());
        }
        for (name, text) in &config.overrides {
            let origin = format!("--set {name}={text}");
            let (comp, var) = name
                .split_once('.')
                .ok_or_else(|| ConfigError::SetSyntax(name.clone()))?;
            let (ci, var) = self.split_name(name).unwrap_or((usize::MAX, var));
            let Some(info) = infos.get(ci) else {
                // An unknown component: refused naming the known ones.
                self.component(comp, &origin)?;
                continue;
            };
            if info.array(var).is_some() {
                for b in self.array_bindings(info, ci, var, text)? {
                    put(b);
                }
                continue;
            }
            let comp = &self.components[ci].name;
            let (ci, var, value) = self.resolve_value_in(info, comp, var, text, &origin, None)?;
            put((ci, var, value, "--set".into()));
        }
        Ok(out)
    }

    /// The base step, stop time, tick count and per-component multipliers of a config.
    pub fn timing(&self, config: &RunConfig) -> Result<(f64, f64, u64, Vec<u32>), ConfigError> {
        let h = config.base_step.or(self.base_step).unwrap_or(DEFAULT_STEP);
        if !(h > 0.0 && h.is_finite()) {
            return Err(ConfigError::Step(h));
        }
        let stop = config
            .stop_time
            .or(self.stop_time)
            .unwrap_or(self.start_time + 1.0);
        let clock = crate::master::Clock::new(self.start_time, h);
        let ticks = clock.ticks_until(stop).ok_or(ConfigError::StopTime {
            start: self.start_time,
            stop,
            step: h,
        })?;
        let mut mult = Vec::new();
        for c in &self.components {
            let m = match c.step_size_hint {
                None => 1,
                Some(s) => {
                    let r = s / h;
                    if !(r >= 0.5 && (r - r.round()).abs() < 1e-6 * r.max(1.0))
                        || r.round() > f64::from(u32::MAX)
                    {
                        return Err(ConfigError::Decimation {
                            component: c.name.clone(),
                            step: s,
                            base: h,
                        });
                    }
                    r.round() as u32
                }
            };
            if !ticks.is_multiple_of(u64::from(m)) {
                return Err(ConfigError::StopNotOnComponentStep {
                    component: c.name.clone(),
                    multiplier: m,
                    ticks,
                });
            }
            mult.push(m);
        }
        Ok((h, stop, ticks, mult))
    }

    /// Every problem of the bindings, timing and connections (for `drape check`), for a run
    /// under Gauss-Seidel.
    pub fn problems(&self) -> Vec<String> {
        self.problems_for(Algorithm::GaussSeidel)
    }

    /// [`System::problems`] for a run under `algorithm` (Jacobi runs loops).
    pub fn problems_for(&self, algorithm: Algorithm) -> Vec<String> {
        let mut out = Vec::new();
        for c in &self.components {
            for p in &c.parameters {
                if let Err(e) = self.binding_value(c.fmu.info(), c, p) {
                    out.push(e.to_string());
                }
            }
        }
        if let Err(e) = self.timing(&RunConfig::default()) {
            out.push(e.to_string());
        }
        let decls = self.component_decls();
        if let Err(errors) = crate::graph::check_with(&decls, &self.connections, algorithm.loops())
        {
            out.extend(errors.iter().map(|e| e.to_string()));
        }
        out
    }

    /// The components as the connection checker sees them.
    fn component_decls(&self) -> Vec<crate::graph::ComponentDecl<'_>> {
        self.components
            .iter()
            .map(|c| crate::graph::ComponentDecl {
                name: &c.name,
                info: c.fmu.info(),
                connectors: &c.connectors,
            })
            .collect()
    }

    /// Checks bindings and connections without instantiating anything. A loop of
    /// connections is not an error here: it runs under Jacobi, and a Gauss-Seidel run refuses
    /// it when its master is built, before anything is instantiated.
    pub fn check(&self) -> Result<(), Error> {
        self.bindings(&RunConfig::default())?;
        let decls = self.component_decls();
        crate::graph::check_with(&decls, &self.connections, crate::graph::Loops::Allow)
            .map_err(|e| Error::Build(BuildError::Connections(e)))?;
        Ok(())
    }

    /// Instantiates the FMUs and builds a master for `config` (initialization not yet done).
    pub fn build(&self, config: &RunConfig) -> Result<(Master, u64), Error> {
        let (h, stop, ticks, mult) = self.timing(config)?;
        // A Gauss-Seidel run refuses a loop before any FMU is instantiated.
        let decls = self.component_decls();
        crate::graph::check_with(&decls, &self.connections, config.algorithm.loops())
            .map_err(|e| Error::Build(BuildError::Connections(e)))?;
        drop(decls);
        let bindings = self.bindings(config)?;
        let infos = self.sized_infos(&bindings)?;
        let columns = self.expand_columns(&config.columns, &infos);
        let requested = self.requested(&columns, &infos);
        let mut setups = Vec::with_capacity(self.components.len());
        for (ci, c) in self.components.iter().enumerate() {
            // Structural parameters go to Configuration Mode, right after instantiation.
            let options = InstanceOptions {
                logging_on: false,
                echo_warnings: config.echo_fmu_log,
                structural: System::structural_of(&bindings, ci),
            };
            let slave = c.fmu.instantiate_slave(&c.name, &options)?;
            let mut s = ComponentSetup::new(&c.name, slave).multiplier(mult[ci]);
            s.connectors = c.connectors.clone();
            for (cj, name, fixed) in requested.iter().cloned() {
                if cj == ci {
                    if fixed {
                        s.fixed.push(name);
                    } else {
                        s.observed.push(name);
                    }
                }
            }
            s.parameters = bindings
                .iter()
                .filter(|b| b.0 == ci && !b.1.structural)
                .map(|b| (b.1.ty.space(), b.1.vr, b.2.clone()))
                .collect();
            setups.push(s);
        }
        let master = Master::new(
            setups,
            &self.connections,
            MasterOptions {
                algorithm: config.algorithm,
                base_step: h,
                start_time: self.start_time,
                stop_time: Some(stop),
                discard: config.discard,
            },
        )?;
        Ok((master, ticks))
    }

    /// The selected columns that are not outputs, as (component, variable name, fixed):
    /// values that cannot change during a run (parameters, calculated parameters, fixed and
    /// constant variables, by any of their alias names) are `fixed`, read once after
    /// initialization; the others (aliases of outputs, locals, inputs) are recorded each step.
    /// Names that match no variable are left out (the observers refuse them by name).
    /// Why `name` is no column: the model's reason if it has the variable (an FMI 3.0
    /// array, …), else unknown.
    fn unknown_column(&self, name: &str) -> ObserverError {
        let why = self.components.iter().find_map(|c| {
            let var = name.strip_prefix(c.name.as_str())?.strip_prefix('.')?;
            let info = c.fmu.info();
            info.unsupported
                .iter()
                .find(|u| u.name == var)
                .map(|u| u.why.clone())
        });
        match why {
            Some(why) => ObserverError::UnsupportedColumn {
                name: name.into(),
                why,
            },
            None => ObserverError::UnknownColumn(name.into()),
        }
    }

    fn requested(
        &self,
        columns: &[String],
        infos: &[std::borrow::Cow<'_, ModelInfo>],
    ) -> Vec<(usize, String, bool)> {
        let mut out = Vec::new();
        for name in columns {
            let Some((ci, var)) = self.split_name(name) else {
                continue;
            };
            let Some(v) = infos[ci].variable(var) else {
                continue;
            };
            if v.causality == Causality::Output {
                continue;
            }
            let fixed = matches!(
                v.causality,
                Causality::Parameter | Causality::CalculatedParameter
            ) || matches!(
                v.variability,
                crate::slave::Variability::Constant | crate::slave::Variability::Fixed
            );
            if !out.iter().any(|(c, n, _)| *c == ci && n == var) {
                out.push((ci, var.to_string(), fixed));
            }
        }
        out
    }

    /// The `# key: value` lines of a CSV for `config`: drape version, system file and hash,
    /// algorithm, timing, every component's FMU, GUID and hash, every parameter value (the
    /// FMU's start value unless bound or overridden), and the seeds (parameters named
    /// `seed` or ending in `_seed`) once more on their own.
    pub fn header(&self, config: &RunConfig) -> Result<Vec<(String, String)>, Error> {
        let (h, stop, ticks, mult) = self.timing(config)?;
        let bindings = self.bindings(config)?;
        let infos = self.sized_infos(&bindings)?;
        let mut hd = vec![
            (
                "drape_version".to_string(),
                env!("CARGO_PKG_VERSION").to_string(),
            ),
            ("system".into(), self.path.display().to_string()),
            ("system_sha256".into(), self.sha256.clone()),
        ];
        hd.extend(self.choice.iter().cloned());
        hd.extend([
            ("algorithm".to_string(), config.algorithm.name().to_string()),
            ("start_time".into(), self.start_time.to_string()),
            ("stop_time".into(), stop.to_string()),
            ("base_step".into(), h.to_string()),
            ("steps".to_string(), ticks.to_string()),
        ]);
        let mut seeds = Vec::new();
        for (ci, c) in self.components.iter().enumerate() {
            let info = &*infos[ci];
            hd.push((
                format!("component {}", c.name),
                format!(
                    "fmu={} model={} guid={} sha256={} step={}",
                    c.fmu.path().display(),
                    info.model_name,
                    info.guid,
                    c.fmu.sha256(),
                    crate::master::Clock::new(0.0, h).span(u64::from(mult[ci]))
                ),
            ));
            for v in info
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Parameter)
            {
                let bound = bindings
                    .iter()
                    .find(|b| b.0 == ci && b.1.vr == v.vr && b.1.ty.space() == v.ty.space());
                let (value, origin) = match bound {
                    Some(b) => (Some(b.2.clone()), b.3.as_str()),
                    None => (v.start.clone(), "start value"),
                };
                let item = match (&value, v.declared_type.as_deref()) {
                    (Some(Value::Integer(i)), Some(d)) if v.ty == VarType::Enumeration => info
                        .enumeration(d)
                        .and_then(|items| items.iter().find(|it| it.value == *i))
                        .map(|it| format!(" ({})", it.name)),
                    _ => None,
                };
                let text = value.map_or("(none)".to_string(), |x| x.to_string())
                    + item.as_deref().unwrap_or("");
                if v.name == "seed" || v.name.ends_with("_seed") {
                    seeds.push((format!("seed {}.{}", c.name, v.name), text.clone()));
                }
                hd.push((
                    format!("parameter {}.{}", c.name, v.name),
                    format!("{text} [{origin}]"),
                ));
            }
            // Start values set on inputs and other non-parameters.
            for b in bindings
                .iter()
                .filter(|b| b.0 == ci && b.1.causality != Causality::Parameter)
            {
                hd.push((
                    format!("start {}.{}", c.name, b.1.name),
                    format!("{} [{}]", b.2, b.3),
                ));
            }
        }
        hd.extend(seeds);
        Ok(hd)
    }

    /// Runs with the given observers; returns how the run ended. On a failure mid-run the
    /// observers have recorded every completed step and been told how it ended.
    pub fn run(
        &self,
        config: &RunConfig,
        observers: &mut [&mut dyn Observer],
    ) -> Result<Outcome, Error> {
        let (mut master, ticks) = self.build(config)?;
        Ok(master.run(ticks, observers)?)
    }

    /// Runs and keeps all (or the configured) columns in memory.
    pub fn run_in_memory(&self, config: &RunConfig) -> Result<Recording, Error> {
        let mut obs = MemoryObserver::new().select(self.columns(config)?);
        self.run(config, &mut [&mut obs])?;
        Ok(obs.into_recording())
    }

    /// Runs and streams a CSV to `path`, staged as `drape run` does ([`crate::output`]): the
    /// file is written beside `path` under a hidden name and renamed over it only when the
    /// run completed, so an earlier file at `path` survives a failure or a kill. Bad input
    /// (an unknown column, a device as `path`) is refused before any file exists. A run that
    /// fails returns [`Error::Partial`]: what it wrote is kept as `<path>.partial`, ending with
    /// a true `# status:` line, and the error says what that file holds.
    pub fn run_to_csv(&self, config: &RunConfig, path: &Path) -> Result<Outcome, Error> {
        let header = self.header(config)?;
        let (mut master, ticks) = self.build(config)?;
        let columns = self.columns(config)?;
        for name in &columns {
            if !master.columns().iter().any(|c| &c.name == name)
                && !master.fixed_names().any(|n| n == name)
            {
                return Err(self.unknown_column(name).into());
            }
        }
        let (staged, file) = crate::output::Staged::create(path)?;
        let mut csv = CsvObserver::from_writer(path, Box::new(file), header).select(columns);
        let result = master.run(ticks, &mut [&mut csv]);
        drop(csv);
        match result {
            Ok(outcome) => {
                staged.commit()?;
                Ok(outcome)
            }
            Err(e) => {
                let source: Error = e.into();
                let partial = staged.keep_partial(&source.to_string());
                Err(Error::Partial {
                    source: Box::new(source),
                    partial,
                })
            }
        }
    }

    /// Runs many configs in parallel on the current rayon pool (each run with its own FMU
    /// instances). Results are in the order of `configs`.
    pub fn run_many(&self, configs: &[RunConfig]) -> Vec<Result<Recording, Error>> {
        use rayon::prelude::*;
        configs.par_iter().map(|c| self.run_in_memory(c)).collect()
    }
}

/// Opens (unzips) each FMU file once for all the components made from it: 50 components of
/// one FMU share one extracted copy and its loaded library. An FMU declaring
/// `canBeInstantiatedOnlyOncePerProcess="true"` gets its own copy per component, as before.
fn open_shared(
    opened: &mut std::collections::HashMap<PathBuf, Arc<Fmu>>,
    path: &Path,
) -> Result<Arc<Fmu>, FmuError> {
    let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
    if let Some(f) = opened.get(&key) {
        return Ok(Arc::clone(f));
    }
    let fmu = Fmu::open(path)?;
    if !fmu.once_per_process() {
        opened.insert(key, Arc::clone(&fmu));
    }
    Ok(fmu)
}

/// Real start values that are NaN or infinite: an FMU would start from them unchecked.
fn non_finite_starts(info: &ModelInfo) -> Vec<String> {
    info.variables
        .iter()
        .filter_map(|v| match v.start {
            Some(Value::Real(x)) if !x.is_finite() => Some(format!(
                "variable {:?} has the non-finite start value {x}",
                v.name
            )),
            _ => None,
        })
        .collect()
}

/// Said of a component's [`default_experiment_problems`] (warnings, not problems).
const UNUSED_EXPERIMENT: &str = "not used: the system's DefaultExperiment counts";

/// What `drape run` of a lone FMU refuses in its DefaultExperiment (it gives the run's
/// defaults): a value that is not a finite number (`NaN`, `INF`, `1e400`), a step that is
/// not positive, a stop before the start. A system file's own DefaultExperiment counts
/// instead of its components', so there these are warnings.
fn default_experiment_problems(info: &ModelInfo) -> Vec<String> {
    let de = info.default_experiment;
    let mut out = Vec::new();
    for (attribute, value) in [
        ("startTime", de.start_time),
        ("stopTime", de.stop_time),
        ("stepSize", de.step_size),
        ("tolerance", de.tolerance),
    ] {
        if let Some(x) = value.filter(|x| !x.is_finite()) {
            out.push(format!(
                "DefaultExperiment {attribute}={x} is not a finite number"
            ));
        }
    }
    if let Some(h) = de.step_size.filter(|h| *h <= 0.0) {
        out.push(format!("DefaultExperiment stepSize={h} is not positive"));
    }
    if let (Some(start), Some(stop)) = (de.start_time, de.stop_time) {
        if stop < start {
            out.push(format!(
                "DefaultExperiment stopTime={stop} is before startTime={start}"
            ));
        }
    }
    out
}

/// Lists every problem of an FMU or system file without running it: each FMU's structural
/// problems (all FMUs, not only the first bad one), then, if every FMU could be read, the
/// parameter bindings, timing and connections. `Err` only when the file itself is unreadable.
pub fn check_file(path: &Path, opts: &LoadOptions) -> Result<Vec<String>, Error> {
    check_file_for(path, opts, Algorithm::GaussSeidel).map(|r| r.problems)
}

/// What `drape check` found: problems (the file is refused) and warnings (it runs).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CheckReport {
    pub problems: Vec<String>,
    pub warnings: Vec<String>,
}

/// The warnings of one FMU, each prefixed with `prefix`.
fn fmu_warnings(fmu: &Fmu, prefix: &str) -> Vec<String> {
    fmu.warnings()
        .iter()
        .map(|w| format!("{prefix}{w}"))
        .collect()
}

/// [`check_file`] for a run under `algorithm` (Jacobi runs loops of connections), with the
/// warnings.
pub fn check_file_for(
    path: &Path,
    opts: &LoadOptions,
    algorithm: Algorithm,
) -> Result<CheckReport, Error> {
    let limits = crate::fmu::UnzipLimits::default();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "fmu" => {
            opts.refuse_for_fmu(path)?;
            let (fmu, problems) = Fmu::open_unchecked(path, &limits)?;
            let mut out: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
            out.extend(non_finite_starts(fmu.info()));
            out.extend(default_experiment_problems(fmu.info()));
            Ok(CheckReport {
                problems: out,
                warnings: fmu_warnings(&fmu, ""),
            })
        }
        "ssp" | "ssd" => {
            // Every problem of the file itself, then of each component that could be read.
            let (file, ssd_problems) = ssp::open_for_check(path, &opts.open_options())?;
            let mut out: Vec<String> = ssd_problems.iter().map(|e| e.to_string()).collect();
            let mut warnings = Vec::new();
            for c in &file.spec.components {
                match resolve_source(&file.spec.base_dir, &c.source, opts) {
                    Err(tried) => out.push(
                        ConfigError::FmuNotFound {
                            component: c.name.clone(),
                            source_attr: c.source.clone(),
                            tried,
                        }
                        .to_string(),
                    ),
                    Ok(p) => match Fmu::open_unchecked(&p, &limits) {
                        Err(e) => out.push(format!("component {:?}: {e}", c.name)),
                        Ok((fmu, problems)) => {
                            let prefix = format!("component {:?} ({}): ", c.name, p.display());
                            warnings.extend(fmu_warnings(&fmu, &prefix));
                            warnings.extend(
                                default_experiment_problems(fmu.info())
                                    .iter()
                                    .map(|w| format!("{prefix}{w} ({UNUSED_EXPERIMENT})")),
                            );
                            out.extend(problems.iter().map(|pr| {
                                format!("component {:?} ({}): {pr}", c.name, p.display())
                            }));
                            out.extend(non_finite_starts(fmu.info()).into_iter().map(|pr| {
                                format!("component {:?} ({}): {pr}", c.name, p.display())
                            }));
                        }
                    },
                }
            }
            if out.is_empty() {
                let system = System::from_system_file(path, opts)?;
                out.extend(system.problems_for(algorithm));
            }
            Ok(CheckReport {
                problems: out,
                warnings,
            })
        }
        _ => Err(ConfigError::FileType {
            path: path.to_owned(),
        }
        .into()),
    }
}
