//! [`Fmu3Slave`]: one FMI 3.0 Co-Simulation instance called through `libloading`, behind the
//! same [`Slave`] trait as FMI 2.0's [`FmuSlave`](super::FmuSlave), so the master never asks
//! which version it steps.
//!
//! The engine's four spaces are mapped onto FMI 3.0's typed functions here: a batched
//! `get_real` over Float64 and Float32 variables becomes one fmi3GetFloat64 and one
//! fmi3GetFloat32 call per run of equal types (value references are unique in FMI 3.0, so
//! each one's type is known from the model description); Int8 … UInt64 and Enumerations
//! (Int64) are carried as the engine's 64-bit Integers: a value set beyond the variable's
//! type (300 into a UInt8, a negative into a UInt32) and a UInt64 read or set above
//! `i64::MAX` are errors naming the variable, never wrapped. Instantiated with
//! `eventModeUsed = false` and `earlyReturnAllowed = false`: the FMU handles its events
//! inside fmi3DoStep, and a step always reaches its end or reports why.
//! `terminateSimulation` becomes the termination request the master already honours (the
//! step reported as Discard, [`Slave::terminated`] true, `lastSuccessfulTime` kept).
//! The safety rules of FMI 2.0's instance hold here too (checked lengths, statuses read as
//! `int`, nothing after fmi3Fatal, boxed logger state owned by the instance).
//!
//! Structural parameters given in [`InstanceOptions::structural`](super::InstanceOptions)
//! are set in Configuration Mode right after instantiation, and size the instance's arrays
//! ([`crate::arrays`]): the master gets and sets their elements as scalars, each array
//! crosses in one call with all its values (a set of some elements sends the others as last
//! set or read, as FMI 3.0 sets whole arrays).

use super::instance::{function, map_status, Health, LogState};
use super::{Description, Fmu, FmuError};
use crate::slave::{check_len, FmiStatus, ModelInfo, Slave, SlaveError, Value, ValueRef};
use drape_fmi3::abi::{
    fmi3Boolean, fmi3FMUState, fmi3Instance, fmi3InstanceEnvironment, fmi3Status, fmi3String,
    fmi3ValueReference, Fmi3Symbols,
};
use drape_fmi3::VariableType as T;
use libloading::Library;
use std::collections::HashMap;
use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::Arc;

type Getter<V> = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut V,
    usize,
) -> fmi3Status;
type Setter<V> = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const V,
    usize,
) -> fmi3Status;

/// Receives the FMU's messages: FMI 3.0 passes plain text (no printf format), so no C proxy.
unsafe extern "C" fn log_message(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings (or NULL, handled above).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the `LogState` boxed in the Fmu3Slave that registered this callback;
    // it lives until after fmi3FreeInstance.
    let state = unsafe { &*(env as *const LogState) };
    state.push(status, &text(category), &text(message));
}

/// The FMU's functions, loaded by name; the ones every run calls are present.
fn load_api(lib: &Library, fmu: &Fmu) -> Result<Fmi3Symbols, FmuError> {
    // SAFETY: an FMI 3.0 binary: each symbol of an FMI function's name has its signature.
    let mut api = unsafe { Fmi3Symbols::load(lib) };
    // The functions an FMI 3.0 Co-Simulation FMU must export to be run by drape; the
    // other integer types and the state functions are looked up when used.
    let required = [
        (
            "fmi3InstantiateCoSimulation",
            api.fmi3InstantiateCoSimulation.is_some(),
        ),
        ("fmi3FreeInstance", api.fmi3FreeInstance.is_some()),
        (
            "fmi3EnterInitializationMode",
            api.fmi3EnterInitializationMode.is_some(),
        ),
        (
            "fmi3ExitInitializationMode",
            api.fmi3ExitInitializationMode.is_some(),
        ),
        ("fmi3Terminate", api.fmi3Terminate.is_some()),
        ("fmi3DoStep", api.fmi3DoStep.is_some()),
        ("fmi3GetFloat64", api.fmi3GetFloat64.is_some()),
        ("fmi3SetFloat64", api.fmi3SetFloat64.is_some()),
    ];
    if let Some((missing, _)) = required.into_iter().find(|(_, present)| !present) {
        return Err(FmuError::MissingSymbol {
            path: fmu.path().to_owned(),
            binary: fmu.binary.clone(),
            symbol: missing,
        });
    }
    let state = api.fmi3GetFMUState.is_some()
        && api.fmi3SetFMUState.is_some()
        && api.fmi3FreeFMUState.is_some();
    if !(fmu.info().can_get_and_set_state && state) {
        api.fmi3GetFMUState = None;
        api.fmi3SetFMUState = None;
        api.fmi3FreeFMUState = None;
    }
    Ok(api)
}

/// What the last fmi3DoStep said besides its status.
#[derive(Debug, Clone, Copy, Default)]
struct StepReport {
    terminate: bool,
    last_successful_time: Option<f64>,
}

/// The values of one array, as last set or read.
#[derive(Debug, Clone)]
enum Shadow {
    Real(Vec<f64>),
    Int(Vec<i32>),
    Bool(Vec<bool>),
}

/// One array of the instance.
#[derive(Debug)]
struct ArraySlot {
    vr: ValueRef,
    ty: T,
    shadow: Shadow,
    /// Which elements of `shadow` are the FMU's values or values to send (a start given,
    /// set, or read).
    defined: Vec<bool>,
    /// Set before initialization and not sent yet: sent whole, once, when Initialization
    /// Mode is entered (getters are not allowed before it).
    pending: bool,
}

/// `into[k] = from[k]` wherever `keep[k]`.
fn merge(into: &mut Shadow, from: &Shadow, keep: &[bool]) {
    fn copy<V: Copy>(into: &mut [V], from: &[V], keep: &[bool]) {
        for ((i, f), k) in into.iter_mut().zip(from).zip(keep) {
            if *k {
                *i = *f;
            }
        }
    }
    match (into, from) {
        (Shadow::Real(i), Shadow::Real(f)) => copy(i, f, keep),
        (Shadow::Int(i), Shadow::Int(f)) => copy(i, f, keep),
        (Shadow::Bool(i), Shadow::Bool(f)) => copy(i, f, keep),
        _ => {}
    }
}

/// One FMI 3.0 instance. Not `Send`: create it on the thread that runs it.
pub struct Fmu3Slave {
    api: Fmi3Symbols,
    instance: fmi3Instance,
    saved_state: fmi3FMUState,
    health: Health,
    /// Each value reference's FMI 3.0 type (unique across types in FMI 3.0).
    types: HashMap<ValueRef, T>,
    /// Start and stop of setup_experiment, passed to fmi3EnterInitializationMode.
    experiment: (f64, Option<f64>),
    report: StepReport,
    /// Reused buffers (8-byte cells hold any FMI 3.0 number), so calls do not allocate.
    scratch: Vec<u64>,
    cstr_buf: Vec<CString>,
    ptr_buf: Vec<*const c_char>,
    log: Box<LogState>,
    /// The model with this instance's array sizes.
    info: ModelInfo,
    arrays: Vec<ArraySlot>,
    /// Each element's value reference: its array (index into `arrays`) and flat position.
    elements: HashMap<ValueRef, (usize, usize)>,
    /// In or past Initialization Mode: a set of some elements reads the array first.
    initializing: bool,
    library: Option<Library>,
    fmu: Arc<Fmu>,
}

impl std::fmt::Debug for Fmu3Slave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu3Slave")
            .field("fmu", &self.fmu.path())
            .field("instance", &self.log.instance())
            .field("health", &self.health)
            .finish()
    }
}

fn value_types(fmu: &Fmu) -> HashMap<ValueRef, T> {
    match fmu.model_description() {
        Description::Fmi3(md) => md
            .model_variables
            .iter()
            .map(|v| (v.value_reference, v.ty))
            .collect(),
        Description::Fmi2(_) => HashMap::new(),
    }
}

/// The arrays of a sized model, with their start values, and where each element is.
fn array_slots(info: &ModelInfo) -> (Vec<ArraySlot>, HashMap<ValueRef, (usize, usize)>) {
    let mut slots = Vec::with_capacity(info.arrays.len());
    let mut elements = HashMap::new();
    for (i, a) in info.arrays.iter().enumerate() {
        let n = a.len();
        let known = a.start.len() == n;
        let at = |k: usize| known.then(|| &a.start[k]);
        let shadow = match a.var.ty.space() {
            crate::slave::Space::Real => Shadow::Real(
                (0..n)
                    .map(|k| match at(k) {
                        Some(Value::Real(x)) => *x,
                        _ => 0.0,
                    })
                    .collect(),
            ),
            crate::slave::Space::Boolean => Shadow::Bool(
                (0..n)
                    .map(|k| matches!(at(k), Some(Value::Boolean(true))))
                    .collect(),
            ),
            _ => Shadow::Int(
                (0..n)
                    .map(|k| match at(k) {
                        // Int32 arrays: their starts were read as Int32.
                        Some(Value::Integer(x)) => i32::try_from(*x).unwrap_or_default(),
                        _ => 0,
                    })
                    .collect(),
            ),
        };
        slots.push(ArraySlot {
            vr: a.var.vr,
            ty: a.var.fmi3_type.unwrap_or(T::Float64),
            shadow,
            defined: vec![known; n],
            pending: false,
        });
        elements.extend((0..n).map(|k| (a.first + k as ValueRef, (i, k))));
    }
    (slots, elements)
}

/// The resource path FMI 3.0 passes: an absolute directory path with a trailing separator.
fn resource_path(fmu: &Fmu) -> Option<CString> {
    let dir = fmu
        .resources
        .is_dir()
        .then(|| fmu.resources.to_string_lossy())?;
    CString::new(format!("{dir}/")).ok()
}

impl Fmu3Slave {
    pub(super) fn new(
        fmu: Arc<Fmu>,
        instance_name: &str,
        options: &super::InstanceOptions,
    ) -> Result<Fmu3Slave, FmuError> {
        let path = fmu.path().to_owned();
        // SAFETY: loading an FMU binary runs its constructors; that is what importing means.
        let library = unsafe { Library::new(&fmu.binary) }.map_err(|e| FmuError::Load {
            path: path.clone(),
            binary: fmu.binary.clone(),
            detail: e.to_string(),
        })?;
        // SAFETY: as above; the binary is loaded already, so this only counts a reference.
        fmu.keep_loaded
            .get_or_init(|| unsafe { Library::new(&fmu.binary) }.ok());
        let api = load_api(&library, &fmu)?;
        let c_name = CString::new(instance_name).map_err(|_| FmuError::BadInstanceName {
            path: path.clone(),
            instance: instance_name.into(),
        })?;
        let c_token =
            CString::new(fmu.info().guid.as_str()).map_err(|_| FmuError::ModelDescription {
                path: path.clone(),
                detail: "instantiationToken contains a NUL byte".into(),
            })?;
        let resources = resource_path(&fmu);
        let configure_err = |detail: String| FmuError::Configure {
            path: path.clone(),
            instance: instance_name.into(),
            detail,
        };
        let info = fmu
            .info()
            .sized(&options.structural)
            .map_err(|e| configure_err(e.to_string()))?;
        let log = Box::new(LogState::new3(instance_name, options.echo_warnings));
        let instantiate = api
            .fmi3InstantiateCoSimulation
            .ok_or(FmuError::MissingSymbol {
                path: path.clone(),
                binary: fmu.binary.clone(),
                symbol: "fmi3InstantiateCoSimulation",
            })?;
        // SAFETY: all strings are NUL-terminated and outlive the call; the environment is the
        // boxed LogState owned by the returned Fmu3Slave; no intermediate variables.
        let instance = unsafe {
            instantiate(
                c_name.as_ptr(),
                c_token.as_ptr(),
                resources.as_ref().map_or(std::ptr::null(), |r| r.as_ptr()),
                0,
                options.logging_on as fmi3Boolean,
                0, // eventModeUsed
                0, // earlyReturnAllowed
                std::ptr::null(),
                0,
                &*log as *const LogState as *mut c_void,
                Some(log_message),
                None,
            )
        };
        if instance.is_null() {
            return Err(FmuError::Instantiate {
                function: "fmi3InstantiateCoSimulation",
                path,
                instance: instance_name.into(),
                messages: log.take(),
            });
        }
        let mut slave = Fmu3Slave::assemble(api, instance, log, info, library, fmu);
        slave
            .configure(&options.structural)
            .map_err(|e| configure_err(e.to_string()))?;
        Ok(slave)
    }

    /// The instance's state around a live `instance`.
    fn assemble(
        api: Fmi3Symbols,
        instance: fmi3Instance,
        log: Box<LogState>,
        info: ModelInfo,
        library: Library,
        fmu: Arc<Fmu>,
    ) -> Fmu3Slave {
        let (arrays, elements) = array_slots(&info);
        Fmu3Slave {
            api,
            instance,
            saved_state: std::ptr::null_mut(),
            health: Health::Alive,
            types: value_types(&fmu),
            experiment: (0.0, None),
            report: StepReport::default(),
            scratch: Vec::new(),
            cstr_buf: Vec::new(),
            ptr_buf: Vec::new(),
            log,
            info,
            arrays,
            elements,
            initializing: false,
            library: Some(library),
            fmu,
        }
    }

    /// Sets the structural parameters in Configuration Mode (not entered when there are none).
    fn configure(&mut self, values: &[(ValueRef, u64)]) -> Result<(), SlaveError> {
        if values.is_empty() {
            return Ok(());
        }
        let enter = function(
            self.api.fmi3EnterConfigurationMode,
            "fmi3EnterConfigurationMode",
        )?;
        // SAFETY: instance is live and Instantiated.
        let s = unsafe { enter(self.instance) };
        self.check("fmi3EnterConfigurationMode", s)?;
        for &(vr, x) in values {
            let x = i64::try_from(x).map_err(|_| {
                SlaveError::out_of_range("fmi3EnterConfigurationMode", &self.info, vr, x, "UInt64")
            })?;
            self.set_integer(&[vr], &[x])?;
        }
        let exit = function(
            self.api.fmi3ExitConfigurationMode,
            "fmi3ExitConfigurationMode",
        )?;
        // SAFETY: instance is live and in Configuration Mode.
        let s = unsafe { exit(self.instance) };
        self.check("fmi3ExitConfigurationMode", s)
    }

    /// The end of the run of array elements starting at `from` (`from` if it is none).
    fn element_run(&self, vrs: &[ValueRef], from: usize) -> usize {
        let mut end = from;
        while end < vrs.len() && self.elements.contains_key(&vrs[end]) {
            end += 1;
        }
        end
    }

    /// The end of the run of scalars (no array elements) starting at `from`.
    fn scalar_run(&self, vrs: &[ValueRef], from: usize) -> usize {
        let mut end = from;
        while end < vrs.len() && !self.elements.contains_key(&vrs[end]) {
            end += 1;
        }
        end
    }

    /// All values of one array, read with one call.
    fn get_array<V: Copy + Default>(
        &mut self,
        name: &'static str,
        f: Option<Getter<V>>,
        vr: ValueRef,
        n: usize,
    ) -> Result<Vec<V>, SlaveError> {
        let call = function(f, name)?;
        let mut out = vec![V::default(); n];
        // SAFETY: one value reference of an array of n values; `out` has room for n.
        let s = unsafe { call(self.instance, &vr, 1, out.as_mut_ptr(), n) };
        self.check(name, s)?;
        Ok(out)
    }

    /// All values of one array, set with one call.
    fn set_array<V: Copy>(
        &mut self,
        name: &'static str,
        f: Option<Setter<V>>,
        vr: ValueRef,
        values: &[V],
    ) -> Result<(), SlaveError> {
        let call = function(f, name)?;
        // SAFETY: one value reference of an array of values.len() values.
        let s = unsafe { call(self.instance, &vr, 1, values.as_ptr(), values.len()) };
        self.check(name, s)
    }

    /// Reads array `slot` from the FMU into its shadow.
    fn fetch(&mut self, slot: usize) -> Result<(), SlaveError> {
        let (vr, ty) = (self.arrays[slot].vr, self.arrays[slot].ty);
        let n = match &self.arrays[slot].shadow {
            Shadow::Real(v) => v.len(),
            Shadow::Int(v) => v.len(),
            Shadow::Bool(v) => v.len(),
        };
        let api = self.api;
        let shadow = match ty {
            T::Float32 => Shadow::Real(
                self.get_array("fmi3GetFloat32", api.fmi3GetFloat32, vr, n)?
                    .into_iter()
                    .map(f64::from)
                    .collect(),
            ),
            T::Int32 => Shadow::Int(self.get_array("fmi3GetInt32", api.fmi3GetInt32, vr, n)?),
            T::Boolean => Shadow::Bool(
                self.get_array("fmi3GetBoolean", api.fmi3GetBoolean, vr, n)?
                    .into_iter()
                    .map(|b: fmi3Boolean| b != 0)
                    .collect(),
            ),
            _ => Shadow::Real(self.get_array("fmi3GetFloat64", api.fmi3GetFloat64, vr, n)?),
        };
        self.arrays[slot].shadow = shadow;
        self.arrays[slot].defined.fill(true);
        Ok(())
    }

    /// Sets array `slot` from its shadow.
    fn store(&mut self, slot: usize) -> Result<(), SlaveError> {
        let (vr, ty) = (self.arrays[slot].vr, self.arrays[slot].ty);
        let api = self.api;
        match self.arrays[slot].shadow.clone() {
            Shadow::Real(v) if ty == T::Float32 => {
                let v: Vec<f32> = v.iter().map(|&x| x as f32).collect();
                self.set_array("fmi3SetFloat32", api.fmi3SetFloat32, vr, &v)
            }
            Shadow::Real(v) => self.set_array("fmi3SetFloat64", api.fmi3SetFloat64, vr, &v),
            Shadow::Int(v) => self.set_array("fmi3SetInt32", api.fmi3SetInt32, vr, &v),
            Shadow::Bool(v) => {
                let v: Vec<fmi3Boolean> = v.iter().map(|&b| b as fmi3Boolean).collect();
                self.set_array("fmi3SetBoolean", api.fmi3SetBoolean, vr, &v)
            }
        }
    }

    /// Gets array elements: each array read once, each element picked from it.
    fn get_elements<O>(
        &mut self,
        function: &'static str,
        vrs: &[ValueRef],
        out: &mut [O],
        pick: impl Fn(&Shadow, usize) -> Option<O>,
    ) -> Result<(), SlaveError> {
        let mut fetched: Vec<usize> = Vec::new();
        for (o, vr) in out.iter_mut().zip(vrs) {
            let (slot, k) = self.elements[vr];
            if !fetched.contains(&slot) {
                self.flush(slot)?;
                self.fetch(slot)?;
                fetched.push(slot);
            }
            *o = pick(&self.arrays[slot].shadow, k).ok_or_else(|| SlaveError::UnknownValueRef {
                function,
                space: self.info.arrays[slot].var.ty.space(),
                vr: *vr,
            })?;
        }
        Ok(())
    }

    /// Sets `values` run by run: each run of array elements through [`Self::set_elements`]
    /// with `put`, each run of scalars with `scalars(self, vrs, values, from)`, which returns
    /// where its run ends.
    fn set_runs<I: Copy>(
        &mut self,
        function: &'static str,
        (vrs, values): (&[ValueRef], &[I]),
        put: impl Fn(&mut Shadow, usize, I) -> bool,
        mut scalars: impl FnMut(&mut Self, &[ValueRef], &[I], usize) -> Result<usize, SlaveError>,
    ) -> Result<(), SlaveError> {
        check_len(function, vrs.len(), values.len())?;
        self.alive(function)?;
        let mut i = 0;
        while i < vrs.len() {
            let e = self.element_run(vrs, i);
            i = if e > i {
                self.set_elements(function, &vrs[i..e], &values[i..e], &put)?;
                e
            } else {
                scalars(self, vrs, values, i)?
            };
        }
        Ok(())
    }

    /// Sets array elements. Before initialization they are kept and each array is sent
    /// whole when Initialization Mode is entered ([`Fmu3Slave::flush`]); after, each array
    /// touched is read, patched and sent whole, once.
    fn set_elements<I: Copy>(
        &mut self,
        function: &'static str,
        vrs: &[ValueRef],
        values: &[I],
        put: impl Fn(&mut Shadow, usize, I) -> bool,
    ) -> Result<(), SlaveError> {
        let mut touched: Vec<usize> = Vec::new();
        for (x, vr) in values.iter().zip(vrs) {
            let (slot, k) = self.elements[vr];
            if !touched.contains(&slot) {
                if self.initializing {
                    self.fetch(slot)?;
                }
                touched.push(slot);
            }
            if !put(&mut self.arrays[slot].shadow, k, *x) {
                return Err(SlaveError::UnknownValueRef {
                    function,
                    space: self.info.arrays[slot].var.ty.space(),
                    vr: *vr,
                });
            }
            self.arrays[slot].defined[k] = true;
        }
        for slot in touched {
            if self.initializing {
                self.store(slot)?;
            } else {
                self.arrays[slot].pending = true;
            }
        }
        Ok(())
    }

    /// Array elements of the integer space are Int32 ones: each value must fit.
    fn check_int32_elements(&self, vrs: &[ValueRef], values: &[i64]) -> Result<(), SlaveError> {
        for (&vr, &x) in vrs.iter().zip(values) {
            if self.elements.contains_key(&vr) && i32::try_from(x).is_err() {
                return Err(SlaveError::out_of_range(
                    "fmi3SetInt32",
                    &self.info,
                    vr,
                    x,
                    "Int32",
                ));
            }
        }
        Ok(())
    }

    /// Sends array `slot` if it was set before initialization and not sent yet: whole; one
    /// with elements neither set nor given a start only once the FMU can be read (in
    /// Initialization Mode, where its fixed parameters may still be set), those read first.
    fn flush(&mut self, slot: usize) -> Result<(), SlaveError> {
        if !self.arrays[slot].pending {
            return Ok(());
        }
        if !self.arrays[slot].defined.iter().all(|d| *d) {
            if !self.initializing {
                return Ok(());
            }
            let (mine, keep) = (
                self.arrays[slot].shadow.clone(),
                self.arrays[slot].defined.clone(),
            );
            self.fetch(slot)?;
            merge(&mut self.arrays[slot].shadow, &mine, &keep);
        }
        self.store(slot)?;
        self.arrays[slot].pending = false;
        Ok(())
    }

    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    fn alive(&self, function: &'static str) -> Result<(), SlaveError> {
        match self.health {
            Health::Alive => Ok(()),
            Health::Failed => Err(SlaveError::WrongState {
                function,
                state: "failed (after fmi3Error)",
            }),
            Health::Dead => Err(SlaveError::WrongState {
                function,
                state: "dead (after fmi3Fatal)",
            }),
        }
    }

    /// Maps a returned status; Warning is success (its message was logged).
    fn check(&mut self, function: &'static str, status: fmi3Status) -> Result<(), SlaveError> {
        let status = map_status(status);
        match status {
            FmiStatus::Ok | FmiStatus::Warning => Ok(()),
            _ => {
                match status {
                    FmiStatus::Error => self.health = Health::Failed,
                    FmiStatus::Fatal => self.health = Health::Dead,
                    _ => {}
                }
                Err(SlaveError::Status {
                    function,
                    status,
                    messages: self.log.take(),
                })
            }
        }
    }

    // Lazily, against clippy's advice: on the hot path (see `instance::function`).
    #[allow(clippy::unnecessary_lazy_evaluations)]
    fn type_of(&self, function: &'static str, vr: ValueRef) -> Result<T, SlaveError> {
        self.types
            .get(&vr)
            .copied()
            .ok_or_else(|| SlaveError::UnknownValueRef {
                function,
                space: crate::slave::Space::Real,
                vr,
            })
    }

    /// The end of the run of value references of one type starting at `from`.
    fn run_end(
        &self,
        function: &'static str,
        vrs: &[ValueRef],
        from: usize,
    ) -> Result<(T, usize), SlaveError> {
        let ty = self.type_of(function, vrs[from])?;
        let mut end = from + 1;
        // An element's engine value reference may be a model's one drape does not carry.
        while end < vrs.len()
            && self.types.get(&vrs[end]) == Some(&ty)
            && !self.elements.contains_key(&vrs[end])
        {
            end += 1;
        }
        Ok((ty, end))
    }

    /// One typed get of `vrs` through the scratch cells, converted into `out`.
    fn get_typed<V: Copy + std::fmt::Display, O>(
        &mut self,
        name: &'static str,
        f: Option<Getter<V>>,
        vrs: &[ValueRef],
        out: &mut [O],
        convert: impl Fn(V) -> Option<O>,
    ) -> Result<(), SlaveError> {
        const { assert!(std::mem::size_of::<V>() <= 8 && std::mem::align_of::<V>() <= 8) };
        let call = function(f, name)?;
        self.scratch.clear();
        self.scratch.resize(vrs.len(), 0);
        let cells = self.scratch.as_mut_ptr() as *mut V;
        // SAFETY: `cells` has room for vrs.len() values of V (each fits an 8-byte cell).
        let s = unsafe { call(self.instance, vrs.as_ptr(), vrs.len(), cells, vrs.len()) };
        self.check(name, s)?;
        for (i, (o, vr)) in out.iter_mut().zip(vrs).enumerate() {
            // SAFETY: the FMU wrote vrs.len() values of V; i is below that.
            let v = unsafe { *cells.add(i) };
            *o = convert(v).ok_or_else(|| {
                SlaveError::out_of_range(name, &self.info, *vr, v, type_of_function(name))
            })?;
        }
        Ok(())
    }

    /// One typed set of `values`, each converted into the FMU's type first.
    fn set_typed<V: Copy, I: Copy + std::fmt::Display>(
        &mut self,
        name: &'static str,
        f: Option<Setter<V>>,
        vrs: &[ValueRef],
        values: &[I],
        convert: impl Fn(I) -> Option<V>,
    ) -> Result<(), SlaveError> {
        const { assert!(std::mem::size_of::<V>() <= 8 && std::mem::align_of::<V>() <= 8) };
        let call = function(f, name)?;
        self.scratch.clear();
        self.scratch.resize(vrs.len(), 0);
        let cells = self.scratch.as_mut_ptr() as *mut V;
        for (i, (x, vr)) in values.iter().zip(vrs).enumerate() {
            let v = convert(*x).ok_or_else(|| {
                SlaveError::out_of_range(name, &self.info, *vr, x, type_of_function(name))
            })?;
            // SAFETY: `cells` has room for vrs.len() values of V; i is below that.
            unsafe { cells.add(i).write(v) };
        }
        // SAFETY: vrs.len() values of V were written above.
        let s = unsafe { call(self.instance, vrs.as_ptr(), vrs.len(), cells, vrs.len()) };
        self.check(name, s)
    }
}

/// The FMI 3.0 type a typed getter or setter is named after (`fmi3SetUInt8` → `UInt8`).
fn type_of_function(name: &'static str) -> &'static str {
    name.strip_prefix("fmi3Get")
        .or_else(|| name.strip_prefix("fmi3Set"))
        .unwrap_or(name)
}

/// Dispatches one run of integer-space value references on its FMI 3.0 type.
macro_rules! integer_run {
    ($self:ident, $ty:expr, $vrs:expr, $data:expr, $how:ident) => {{
        let api = $self.api;
        match $ty {
            T::Int8 => integer_run!(@$how $self, "Int8", api.fmi3GetInt8, api.fmi3SetInt8, $vrs, $data, i8),
            T::UInt8 => integer_run!(@$how $self, "UInt8", api.fmi3GetUInt8, api.fmi3SetUInt8, $vrs, $data, u8),
            T::Int16 => integer_run!(@$how $self, "Int16", api.fmi3GetInt16, api.fmi3SetInt16, $vrs, $data, i16),
            T::UInt16 => integer_run!(@$how $self, "UInt16", api.fmi3GetUInt16, api.fmi3SetUInt16, $vrs, $data, u16),
            T::Int32 => integer_run!(@$how $self, "Int32", api.fmi3GetInt32, api.fmi3SetInt32, $vrs, $data, i32),
            T::UInt32 => integer_run!(@$how $self, "UInt32", api.fmi3GetUInt32, api.fmi3SetUInt32, $vrs, $data, u32),
            T::UInt64 => integer_run!(@$how $self, "UInt64", api.fmi3GetUInt64, api.fmi3SetUInt64, $vrs, $data, u64),
            _ => integer_run!(@$how $self, "Int64", api.fmi3GetInt64, api.fmi3SetInt64, $vrs, $data, i64),
        }
    }};
    (@get $self:ident, $name:literal, $get:expr, $set:expr, $vrs:expr, $data:expr, $t:ty) => {
        $self.get_typed(concat!("fmi3Get", $name), $get, $vrs, $data, |v: $t| i64::try_from(v).ok())
    };
    (@set $self:ident, $name:literal, $get:expr, $set:expr, $vrs:expr, $data:expr, $t:ty) => {
        $self.set_typed(concat!("fmi3Set", $name), $set, $vrs, $data, |v: i64| <$t>::try_from(v).ok())
    };
}

impl Slave for Fmu3Slave {
    fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// FMI 3.0 has no fmi2SetupExperiment: start and stop go to fmi3EnterInitializationMode.
    fn setup_experiment(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), SlaveError> {
        self.alive("fmi3EnterInitializationMode")?;
        self.experiment = (start_time, stop_time);
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Result<(), SlaveError> {
        self.alive("fmi3EnterInitializationMode")?;
        let call = function(
            self.api.fmi3EnterInitializationMode,
            "fmi3EnterInitializationMode",
        )?;
        let (start, stop) = self.experiment;
        // The arrays set as parameters go in the Instantiated state, as the others did.
        for slot in 0..self.arrays.len() {
            self.flush(slot)?;
        }
        // SAFETY: instance is live; no tolerance (a fixed-step master).
        let s = unsafe {
            call(
                self.instance,
                0,
                0.0,
                start,
                stop.is_some() as fmi3Boolean,
                stop.unwrap_or(0.0),
            )
        };
        self.check("fmi3EnterInitializationMode", s)?;
        self.initializing = true;
        for slot in 0..self.arrays.len() {
            self.flush(slot)?;
        }
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), SlaveError> {
        self.alive("fmi3ExitInitializationMode")?;
        let call = function(
            self.api.fmi3ExitInitializationMode,
            "fmi3ExitInitializationMode",
        )?;
        // SAFETY: instance is live.
        let s = unsafe { call(self.instance) };
        self.check("fmi3ExitInitializationMode", s)
    }

    fn set_real(&mut self, vrs: &[ValueRef], values: &[f64]) -> Result<(), SlaveError> {
        let put = |s: &mut Shadow, k, x| match s {
            Shadow::Real(v) => {
                v[k] = x;
                true
            }
            _ => false,
        };
        self.set_runs(
            "fmi3SetFloat64",
            (vrs, values),
            put,
            |me, vrs, values, i| {
                let (ty, end) = me.run_end("fmi3SetFloat64", vrs, i)?;
                let (r, v) = (&vrs[i..end], &values[i..end]);
                if ty == T::Float32 {
                    let f = me.api.fmi3SetFloat32;
                    me.set_typed("fmi3SetFloat32", f, r, v, |x: f64| Some(x as f32))?;
                } else {
                    let f = me.api.fmi3SetFloat64;
                    me.set_typed("fmi3SetFloat64", f, r, v, Some)?;
                }
                Ok(end)
            },
        )
    }

    fn set_integer(&mut self, vrs: &[ValueRef], values: &[i64]) -> Result<(), SlaveError> {
        // Arrays of integers are Int32 ones: every element is range-checked first.
        self.check_int32_elements(vrs, values)?;
        let put = |s: &mut Shadow, k, x: i64| match s {
            Shadow::Int(v) => {
                v[k] = x as i32;
                true
            }
            _ => false,
        };
        self.set_runs("fmi3SetInt32", (vrs, values), put, |me, vrs, values, i| {
            let (ty, end) = me.run_end("fmi3SetInt32", vrs, i)?;
            integer_run!(me, ty, &vrs[i..end], &values[i..end], set)?;
            Ok(end)
        })
    }

    fn set_boolean(&mut self, vrs: &[ValueRef], values: &[bool]) -> Result<(), SlaveError> {
        let put = |s: &mut Shadow, k, x| match s {
            Shadow::Bool(v) => {
                v[k] = x;
                true
            }
            _ => false,
        };
        self.set_runs(
            "fmi3SetBoolean",
            (vrs, values),
            put,
            |me, vrs, values, i| {
                let end = me.scalar_run(vrs, i);
                let f = me.api.fmi3SetBoolean;
                let (r, v) = (&vrs[i..end], &values[i..end]);
                me.set_typed("fmi3SetBoolean", f, r, v, |b: bool| Some(b as fmi3Boolean))?;
                Ok(end)
            },
        )
    }

    fn set_string(&mut self, vrs: &[ValueRef], values: &[String]) -> Result<(), SlaveError> {
        check_len("fmi3SetString", vrs.len(), values.len())?;
        self.alive("fmi3SetString")?;
        let call = function(self.api.fmi3SetString, "fmi3SetString")?;
        self.cstr_buf.clear();
        for v in values {
            self.cstr_buf.push(
                CString::new(v.as_str()).map_err(|_| SlaveError::NulInString {
                    function: "fmi3SetString",
                })?,
            );
        }
        self.ptr_buf.clear();
        self.ptr_buf
            .extend(self.cstr_buf.iter().map(|c| c.as_ptr()));
        // SAFETY: equal lengths checked above; the CStrings live until after the call.
        let s = unsafe {
            call(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                self.ptr_buf.as_ptr(),
                vrs.len(),
            )
        };
        self.check("fmi3SetString", s)
    }

    fn get_real(&mut self, vrs: &[ValueRef], out: &mut [f64]) -> Result<(), SlaveError> {
        check_len("fmi3GetFloat64", vrs.len(), out.len())?;
        self.alive("fmi3GetFloat64")?;
        let mut i = 0;
        while i < vrs.len() {
            let e = self.element_run(vrs, i);
            if e > i {
                self.get_elements(
                    "fmi3GetFloat64",
                    &vrs[i..e],
                    &mut out[i..e],
                    |s, k| match s {
                        Shadow::Real(v) => Some(v[k]),
                        _ => None,
                    },
                )?;
                i = e;
                continue;
            }
            let (ty, end) = self.run_end("fmi3GetFloat64", vrs, i)?;
            let (r, o) = (&vrs[i..end], &mut out[i..end]);
            if ty == T::Float32 {
                let f = self.api.fmi3GetFloat32;
                self.get_typed("fmi3GetFloat32", f, r, o, |x: f32| Some(f64::from(x)))?;
            } else {
                let f = self.api.fmi3GetFloat64;
                self.get_typed("fmi3GetFloat64", f, r, o, Some)?;
            }
            i = end;
        }
        Ok(())
    }

    fn get_integer(&mut self, vrs: &[ValueRef], out: &mut [i64]) -> Result<(), SlaveError> {
        check_len("fmi3GetInt32", vrs.len(), out.len())?;
        self.alive("fmi3GetInt32")?;
        let mut i = 0;
        while i < vrs.len() {
            let e = self.element_run(vrs, i);
            if e > i {
                self.get_elements("fmi3GetInt32", &vrs[i..e], &mut out[i..e], |s, k| match s {
                    Shadow::Int(v) => Some(i64::from(v[k])),
                    _ => None,
                })?;
                i = e;
                continue;
            }
            let (ty, end) = self.run_end("fmi3GetInt32", vrs, i)?;
            integer_run!(self, ty, &vrs[i..end], &mut out[i..end], get)?;
            i = end;
        }
        Ok(())
    }

    fn get_boolean(&mut self, vrs: &[ValueRef], out: &mut [bool]) -> Result<(), SlaveError> {
        check_len("fmi3GetBoolean", vrs.len(), out.len())?;
        self.alive("fmi3GetBoolean")?;
        let mut i = 0;
        while i < vrs.len() {
            let e = self.element_run(vrs, i);
            if e > i {
                self.get_elements(
                    "fmi3GetBoolean",
                    &vrs[i..e],
                    &mut out[i..e],
                    |s, k| match s {
                        Shadow::Bool(v) => Some(v[k]),
                        _ => None,
                    },
                )?;
                i = e;
                continue;
            }
            let end = self.scalar_run(vrs, i);
            let f = self.api.fmi3GetBoolean;
            self.get_typed(
                "fmi3GetBoolean",
                f,
                &vrs[i..end],
                &mut out[i..end],
                |b: fmi3Boolean| Some(b != 0),
            )?;
            i = end;
        }
        Ok(())
    }

    fn get_string(&mut self, vrs: &[ValueRef], out: &mut [String]) -> Result<(), SlaveError> {
        check_len("fmi3GetString", vrs.len(), out.len())?;
        self.alive("fmi3GetString")?;
        let call = function(self.api.fmi3GetString, "fmi3GetString")?;
        self.ptr_buf.clear();
        self.ptr_buf.resize(vrs.len(), std::ptr::null());
        // SAFETY: equal lengths checked above.
        let s = unsafe {
            call(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                self.ptr_buf.as_mut_ptr(),
                vrs.len(),
            )
        };
        self.check("fmi3GetString", s)?;
        for (o, p) in out.iter_mut().zip(&self.ptr_buf) {
            o.clear();
            if !p.is_null() {
                // SAFETY: the FMU returns NUL-terminated strings valid until its next call.
                o.push_str(&unsafe { CStr::from_ptr(*p) }.to_string_lossy());
            }
        }
        Ok(())
    }

    /// fmi3DoStep; `terminateSimulation` (with fmi3OK or fmi3Discard) is reported as a
    /// Discard the master asks [`Slave::terminated`] about, as FMI 2.0's request is.
    fn do_step(&mut self, time: f64, step: f64, no_set_prior: bool) -> Result<(), SlaveError> {
        self.alive("fmi3DoStep")?;
        let call = function(self.api.fmi3DoStep, "fmi3DoStep")?;
        let (mut event, mut terminate, mut early, mut last) = (0u8, 0u8, 0u8, f64::NAN);
        // SAFETY: instance is live; the out-arguments outlive the call.
        let s = unsafe {
            call(
                self.instance,
                time,
                step,
                no_set_prior as fmi3Boolean,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        self.report = StepReport {
            terminate: terminate != 0,
            last_successful_time: last.is_finite().then_some(last),
        };
        self.check("fmi3DoStep", s)?;
        if early != 0 {
            return Err(SlaveError::WrongState {
                function: "fmi3DoStep",
                state: "returned early though instantiated with earlyReturnAllowed = false",
            });
        }
        if self.report.terminate {
            return Err(SlaveError::Status {
                function: "fmi3DoStep",
                status: FmiStatus::Discard,
                messages: std::iter::once("terminateSimulation = true".to_string())
                    .chain(self.log.take())
                    .collect(),
            });
        }
        Ok(())
    }

    fn save_state(&mut self) -> Result<(), SlaveError> {
        self.alive("fmi3GetFMUState")?;
        let get = function(self.api.fmi3GetFMUState, "fmi3GetFMUState")?;
        // SAFETY: passing our previous state pointer (or NULL) lets the FMU reuse it.
        let s = unsafe { get(self.instance, &mut self.saved_state) };
        self.check("fmi3GetFMUState", s)
    }

    fn restore_state(&mut self) -> Result<(), SlaveError> {
        self.alive("fmi3SetFMUState")?;
        let set = function(self.api.fmi3SetFMUState, "fmi3SetFMUState")?;
        if self.saved_state.is_null() {
            return Err(SlaveError::WrongState {
                function: "fmi3SetFMUState",
                state: "no saved state",
            });
        }
        // SAFETY: saved_state came from fmi3GetFMUState of this instance.
        let s = unsafe { set(self.instance, self.saved_state) };
        self.check("fmi3SetFMUState", s)
    }

    /// The last fmi3DoStep's `terminateSimulation` (not after fmi3Fatal).
    fn terminated(&mut self) -> bool {
        self.health != Health::Dead && self.report.terminate
    }

    /// The last fmi3DoStep's `lastSuccessfulTime`, if finite.
    fn last_successful_time(&mut self) -> Option<f64> {
        (self.health != Health::Dead)
            .then_some(self.report.last_successful_time)
            .flatten()
    }

    fn terminate(&mut self) -> Result<(), SlaveError> {
        self.alive("fmi3Terminate")?;
        let call = function(self.api.fmi3Terminate, "fmi3Terminate")?;
        // SAFETY: instance is live.
        let s = unsafe { call(self.instance) };
        self.check("fmi3Terminate", s)
    }
}

impl Drop for Fmu3Slave {
    fn drop(&mut self) {
        if self.health == Health::Dead {
            // After fmi3Fatal no function may be called; unloading a live instance's code
            // would be worse than leaking it.
            std::mem::forget(self.library.take());
            return;
        }
        if !self.saved_state.is_null() {
            if let Some(free_state) = self.api.fmi3FreeFMUState {
                // SAFETY: state from this instance, freed once.
                unsafe { free_state(self.instance, &mut self.saved_state) };
            }
        }
        if let Some(free_instance) = self.api.fmi3FreeInstance {
            // SAFETY: the instance is freed exactly once, before its library is unloaded.
            unsafe { free_instance(self.instance) };
        }
        self.log.clear();
    }
}
