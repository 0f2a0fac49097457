//! FMU import: safe unzipping, model-description reading ([`drape_fmi2`]) and the checks drape
//! makes in one place, and [`FmuSlave`], the [`Slave`](crate::slave::Slave) implementation that
//! calls an FMI 2.0 Co-Simulation binary through `libloading`.
//!
//! An [`Fmu`] is unzipped once per machine into the unpack cache ([`cache`]; or, with the
//! cache off, once per open into a temporary directory removed with the last `Arc<Fmu>`)
//! and shared (`Arc`) by all its instances, so it can be used from many threads.

pub mod cache;
mod describe3;
mod error;
mod hash;
mod instance;
mod instance3;
pub mod unzip;

pub use cache::UnpackCache;
pub(crate) use describe3::model_info3;
pub use error::{FmuError, FmuProblem};
pub use hash::{file_sha256, sha256_hex};
pub use instance::{FmuSlave, InstanceOptions};
pub use instance3::Fmu3Slave;
pub use unzip::{UnzipError, UnzipLimits};

use crate::slave::{
    Causality, DefaultExperiment, EnumItem, FmiVersion, ModelInfo, Slave, Space, Value, VarType,
    Variable,
};
use drape_fmi2 as md2;
use drape_fmi3 as md3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The platform directory of the FMI 2.0 binaries drape loads.
pub const PLATFORM: &str = "linux64";
/// The platform directory of FMI 3.0 binaries (FMI 3.0 §2.5.1.1: `<arch>-<sys>`).
pub const PLATFORM3: &str = "x86_64-linux";

/// The platform directory of the binaries of an FMU of this version.
pub fn platform(version: FmiVersion) -> &'static str {
    match version {
        FmiVersion::V2 => PLATFORM,
        FmiVersion::V3 => PLATFORM3,
    }
}

/// A model description as read, of either version (`drape inspect --json` writes it as read).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum Description {
    Fmi2(md2::ModelDescription),
    Fmi3(md3::ModelDescription),
}

/// An unzipped, checked FMU.
#[derive(Debug)]
pub struct Fmu {
    path: PathBuf,
    info: ModelInfo,
    model_description: Description,
    binary: PathBuf,
    resources: PathBuf,
    sha256: String,
    /// What FMI 2.0 asks for and the model description leaves out (the FMU still runs).
    warnings: Vec<md2::Warning>,
    /// A handle on the binary from the first instantiation to the `Fmu`'s end: the library
    /// stays mapped between runs (each instance's dlopen only counts a reference), even if
    /// its cache entry is evicted.
    pub(crate) keep_loaded: std::sync::OnceLock<Option<libloading::Library>>,
    // Last: the directory outlives everything above that points into it.
    dir: cache::Unpacked,
}

impl Fmu {
    /// Unzips, parses and checks `path`. Fails with [`FmuError::Invalid`] listing every
    /// structural problem found.
    pub fn open(path: &Path) -> Result<Arc<Fmu>, FmuError> {
        Self::open_with(path, &UnzipLimits::default())
    }

    pub fn open_with(path: &Path, limits: &UnzipLimits) -> Result<Arc<Fmu>, FmuError> {
        let (fmu, problems) = Self::open_unchecked(path, limits)?;
        if problems.is_empty() {
            Ok(Arc::new(fmu))
        } else {
            Err(FmuError::Invalid {
                path: path.to_owned(),
                problems,
            })
        }
    }

    /// Unzips and parses `path` and returns it with the list of its structural problems.
    /// Only unreadable archives and unparsable XML are errors here (`drape check`).
    pub fn open_unchecked(
        path: &Path,
        limits: &UnzipLimits,
    ) -> Result<(Fmu, Vec<FmuProblem>), FmuError> {
        Self::open_in(path, limits, &UnpackCache::from_env())
    }

    /// [`Fmu::open_unchecked`] with the unpack cache given (the others read it from the
    /// environment). The cache is used under the default limits only.
    pub fn open_in(
        path: &Path,
        limits: &UnzipLimits,
        cache: &UnpackCache,
    ) -> Result<(Fmu, Vec<FmuProblem>), FmuError> {
        // Hashed before unzipping (the hash names the cache entry), so checked here first.
        unzip::check_regular(path)?;
        let sha256 = file_sha256(path).map_err(|source| {
            FmuError::Unzip(UnzipError::Io {
                archive: path.to_owned(),
                source,
            })
        })?;
        let private = || cache::private(path, limits);
        let dir = match cache {
            UnpackCache::Dir(root) if *limits == UnzipLimits::default() => {
                cache::unpacked(root, path, &sha256, limits)?
            }
            _ => private()?,
        };
        let md_path = dir.path().join("modelDescription.xml");
        let text = match std::fs::read(&md_path) {
            Ok(bytes) => String::from_utf8(bytes).map_err(|e| FmuError::ModelDescription {
                path: path.to_owned(),
                detail: format!("not UTF-8: {e}"),
            })?,
            Err(_) => {
                return Err(FmuError::MissingModelDescription {
                    path: path.to_owned(),
                })
            }
        };
        let (model_description, info, mut problems) =
            read_model_description(&text).map_err(|detail| FmuError::ModelDescription {
                path: path.to_owned(),
                detail,
            })?;
        let once = once_per_process(&model_description);
        // Such an FMU gets a copy of its own (its library's globals are per copy).
        let dir = match dir {
            cache::Unpacked::Cached(_) if once => private()?,
            d => d,
        };
        let platform = platform(info.fmi_version);
        let binary = dir
            .path()
            .join("binaries")
            .join(platform)
            .join(format!("{}.so", info.model_identifier));
        if !binary.is_file() && !info.model_identifier.is_empty() {
            problems.push(FmuProblem::MissingBinary {
                expected: format!("binaries/{platform}/{}.so", info.model_identifier),
                found: list_binaries(dir.path()),
            });
        }
        let resources = dir.path().join("resources");
        let warnings = match &model_description {
            Description::Fmi2(md) if !md.fmi_version.is_empty() => md.warnings(),
            _ => Vec::new(),
        };
        Ok((
            Fmu {
                path: path.to_owned(),
                info,
                warnings,
                model_description,
                binary,
                resources,
                sha256,
                keep_loaded: std::sync::OnceLock::new(),
                dir,
            },
            problems,
        ))
    }

    pub fn info(&self) -> &ModelInfo {
        &self.info
    }
    /// What FMI 2.0 asks for and the model description leaves out, where drape assumes the
    /// conservative case (e.g. missing InitialUnknowns: every output depends on every input,
    /// which is what the master's initialization in stepping order assumes anyway).
    pub fn warnings(&self) -> &[md2::Warning] {
        &self.warnings
    }
    /// Everything modelDescription.xml says, as read.
    pub fn model_description(&self) -> &Description {
        &self.model_description
    }
    /// Does the FMU declare `canBeInstantiatedOnlyOncePerProcess`?
    pub fn once_per_process(&self) -> bool {
        once_per_process(&self.model_description)
    }
    /// The binary this FMU's instances load.
    pub fn binary(&self) -> &Path {
        &self.binary
    }
    pub fn path(&self) -> &Path {
        &self.path
    }
    /// SHA-256 of the .fmu file, hex.
    pub fn sha256(&self) -> &str {
        &self.sha256
    }
    /// The directory the FMU was unzipped into (lives as long as this `Fmu`): a cache entry
    /// shared with other opens of the same archive, or a private temporary directory.
    pub fn unzip_dir(&self) -> &Path {
        self.dir.path()
    }

    /// Was this FMU exported by PythonFMU (whose binary needs libpython loaded globally)?
    pub fn is_pythonfmu(&self) -> bool {
        self.info
            .generation_tool
            .as_deref()
            .is_some_and(|t| t.to_ascii_lowercase().contains("pythonfmu"))
    }

    /// Loads the binary and calls fmi2Instantiate.
    pub fn instantiate(
        self: &Arc<Self>,
        instance_name: &str,
        options: &InstanceOptions,
    ) -> Result<FmuSlave, FmuError> {
        FmuSlave::new(Arc::clone(self), instance_name, options)
    }

    /// Loads the binary and instantiates it as its version says (fmi2Instantiate, or
    /// fmi3InstantiateCoSimulation): the master sees both through [`Slave`].
    pub fn instantiate_slave(
        self: &Arc<Self>,
        instance_name: &str,
        options: &InstanceOptions,
    ) -> Result<Box<dyn Slave>, FmuError> {
        Ok(match self.info.fmi_version {
            FmiVersion::V2 => Box::new(FmuSlave::new(Arc::clone(self), instance_name, options)?),
            FmiVersion::V3 => Box::new(Fmu3Slave::new(Arc::clone(self), instance_name, options)?),
        })
    }
}

fn once_per_process(md: &Description) -> bool {
    match md {
        Description::Fmi2(md) => md
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process),
        Description::Fmi3(md) => md
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process),
    }
}

fn list_binaries(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    if let Ok(platforms) = std::fs::read_dir(dir.join("binaries")) {
        for p in platforms.flatten() {
            if let Ok(files) = std::fs::read_dir(p.path()) {
                for f in files.flatten() {
                    found.push(format!(
                        "binaries/{}/{}",
                        p.file_name().to_string_lossy(),
                        f.file_name().to_string_lossy()
                    ));
                }
            }
        }
    }
    found.sort();
    found
}

/// Parses a start value given as text in a model description.
pub fn parse_start(ty: VarType, text: &str) -> Option<Value> {
    let t = text.trim();
    match ty {
        VarType::Real => t.parse().ok().map(Value::Real),
        VarType::Integer | VarType::Enumeration => t.parse().ok().map(Value::Integer),
        VarType::Boolean => match t {
            "true" | "1" => Some(Value::Boolean(true)),
            "false" | "0" => Some(Value::Boolean(false)),
            _ => None,
        },
        VarType::String => Some(Value::String(text.to_owned())),
    }
}

/// Parses modelDescription.xml text (FMI 2.0) into [`ModelInfo`] plus the structural
/// problems found. `Err` only when the text cannot be read at all.
pub fn parse_model_description(text: &str) -> Result<(ModelInfo, Vec<FmuProblem>), String> {
    read_model_description(text).map(|(_, info, problems)| (info, problems))
}

/// [`parse_model_description`], also returning the whole model description as read.
/// FMI 2.0 and 3.0 are read (each by its crate); another `fmiVersion` is a problem.
pub fn read_model_description(
    text: &str,
) -> Result<(Description, ModelInfo, Vec<FmuProblem>), String> {
    let mut problems = Vec::new();
    let version = peek_fmi_version(text).ok_or("no fmiVersion attribute on the root element")?;
    if version == "3.0" {
        let md = md3::ModelDescription::from_text(text).map_err(|e| e.to_string())?;
        let info = model_info3(&md, &mut problems);
        return Ok((Description::Fmi3(md), info, problems));
    }
    if version != "2.0" {
        problems.push(FmuProblem::FmiVersion(version));
        return Ok((
            Description::Fmi2(empty_description()),
            ModelInfo::default(),
            problems,
        ));
    }
    let md = md2::ModelDescription::from_text(text).map_err(|e| e.to_string())?;
    problems.extend(md.validate().into_iter().map(FmuProblem::Validation));
    let info = model_info(&md, &mut problems);
    Ok((Description::Fmi2(md), info, problems))
}

fn empty_description() -> md2::ModelDescription {
    md2::ModelDescription {
        fmi_version: String::new(),
        model_name: String::new(),
        guid: String::new(),
        description: None,
        author: None,
        version: None,
        copyright: None,
        license: None,
        generation_tool: None,
        generation_date_and_time: None,
        variable_naming_convention: md2::NamingConvention::Flat,
        number_of_event_indicators: None,
        model_exchange: None,
        co_simulation: None,
        unit_definitions: Vec::new(),
        type_definitions: Vec::new(),
        log_categories: Vec::new(),
        default_experiment: None,
        model_variables: Vec::new(),
        model_structure: md2::ModelStructure::default(),
        child_elements: Vec::new(),
    }
}

/// The master's view of a model description, and drape's own checks.
fn model_info(md: &md2::ModelDescription, problems: &mut Vec<FmuProblem>) -> ModelInfo {
    let Some(cs) = &md.co_simulation else {
        problems.push(FmuProblem::NotCoSimulation);
        return ModelInfo::default();
    };
    if md.guid.trim().is_empty() {
        problems.push(FmuProblem::EmptyGuid);
    }
    let mut variables = Vec::with_capacity(md.model_variables.len());
    // The first variable of each value reference per space, with its base type.
    let mut seen: HashMap<(Space, u32), (String, VarType)> = HashMap::new();
    for v in &md.model_variables {
        let ty: VarType = v.base_type();
        let eff = md.effective(v);
        let start = match &v.attributes.start {
            Some(s) => match parse_start(ty, s) {
                Some(value) => Some(value),
                None => {
                    problems.push(FmuProblem::BadStart {
                        name: v.name.clone(),
                        start: s.clone(),
                        ty,
                    });
                    None
                }
            },
            None => None,
        };
        match seen.get(&(ty.space(), v.value_reference)) {
            Some((first, first_type)) if *first_type != ty => {
                problems.push(FmuProblem::AliasBaseType {
                    space: ty.space(),
                    vr: v.value_reference,
                    first: first.clone(),
                    first_type: *first_type,
                    second: v.name.clone(),
                    second_type: ty,
                });
            }
            Some(_) => {}
            None => {
                seen.insert((ty.space(), v.value_reference), (v.name.clone(), ty));
            }
        }
        variables.push(Variable {
            name: v.name.clone(),
            vr: v.value_reference,
            ty,
            causality: v.causality,
            variability: v.variability,
            initial: v.initial_or_default(),
            start,
            unit: eff.unit,
            display_unit: eff.display_unit,
            description: v.description.clone(),
            declared_type: v.attributes.declared_type.clone(),
            min: eff.min,
            max: eff.max,
            fmi3_type: None,
            structural: false,
        });
    }
    alias_problems(&variables, problems);
    // ModelStructure/Outputs must list exactly the outputs.
    let outputs = &md.model_structure.outputs;
    let declared = variables
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .count();
    for u in outputs {
        let ok = u
            .index
            .checked_sub(1)
            .and_then(|i| variables.get(i as usize))
            .is_some_and(|v| v.causality == Causality::Output);
        if !ok {
            problems.push(FmuProblem::OutputsIndex(u.index));
        }
    }
    if outputs.len() != declared {
        problems.push(FmuProblem::OutputsCount {
            listed: outputs.len(),
            declared,
        });
    }
    let enumerations = md
        .type_definitions
        .iter()
        .filter(|t| t.attributes.base == md2::BaseType::Enumeration)
        .map(|t| {
            (
                t.name.clone(),
                t.items
                    .iter()
                    .map(|i| EnumItem {
                        name: i.name.clone(),
                        value: i.value.into(),
                        description: i.description.clone(),
                    })
                    .collect(),
            )
        })
        .collect();
    let de = md.default_experiment.unwrap_or_default();
    ModelInfo {
        fmi_version: FmiVersion::V2,
        model_name: md.model_name.clone(),
        model_identifier: cs.model_identifier.clone(),
        guid: md.guid.clone(),
        description: md.description.clone(),
        generation_tool: md.generation_tool.clone(),
        variables,
        enumerations,
        units: md.unit_definitions.clone(),
        default_experiment: DefaultExperiment {
            start_time: de.start_time,
            stop_time: de.stop_time,
            step_size: de.step_size,
            tolerance: de.tolerance,
        },
        can_get_and_set_state: cs.can_get_and_set_fmu_state,
        can_handle_variable_step: cs.can_handle_variable_communication_step_size,
        unsupported: Vec::new(),
        arrays: Vec::new(),
    }
}

/// The FMI 2.0 rules for alias sets (variables sharing a value reference and base type): at
/// most one member a master may set, and an alias of a constant is the same constant.
fn alias_problems(variables: &[Variable], problems: &mut Vec<FmuProblem>) {
    let mut sets: HashMap<(VarType, u32), Vec<&Variable>> = HashMap::new();
    let mut order = Vec::new();
    for v in variables {
        let set = sets.entry((v.ty, v.vr)).or_default();
        if set.is_empty() {
            order.push((v.ty, v.vr));
        }
        set.push(v);
    }
    for key in order {
        let set = &sets[&key];
        if set.len() < 2 {
            continue;
        }
        let names: Vec<String> = set.iter().map(|v| v.name.clone()).collect();
        let settable: Vec<String> = set
            .iter()
            .filter(|v| v.is_settable())
            .map(|v| v.name.clone())
            .collect();
        if settable.len() > 1 {
            problems.push(FmuProblem::AliasSettable {
                ty: key.0,
                vr: key.1,
                names: names.clone(),
                settable,
            });
        }
        if let Some(c) = set
            .iter()
            .find(|v| v.variability == crate::slave::Variability::Constant)
        {
            if let Some(o) = set.iter().find(|o| {
                o.variability != crate::slave::Variability::Constant
                    || (o.start.is_some() && o.start != c.start)
            }) {
                problems.push(FmuProblem::AliasConstant {
                    ty: key.0,
                    vr: key.1,
                    names,
                    constant: c.name.clone(),
                    other: o.name.clone(),
                });
            }
        }
    }
}

/// The fmiVersion attribute of the root element, found without a full parse.
fn peek_fmi_version(text: &str) -> Option<String> {
    let mut reader = quick_xml::Reader::from_str(text);
    loop {
        match reader.read_event() {
            Ok(quick_xml::events::Event::Start(e)) | Ok(quick_xml::events::Event::Empty(e)) => {
                for a in e.attributes().flatten() {
                    if a.key.as_ref() == b"fmiVersion" {
                        return a.unescape_value().ok().map(|v| v.into_owned());
                    }
                }
                return None;
            }
            Ok(quick_xml::events::Event::Eof) | Err(_) => return None,
            Ok(_) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="T" guid="{abc}" generationTool="test">
  <CoSimulation modelIdentifier="T" canGetAndSetFMUstate="true"/>
  <UnitDefinitions><Unit name="m"><BaseUnit m="1"/></Unit></UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="2" causality="output" variability="continuous" initial="exact"><Real start="1.5" unit="m"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn parses_a_valid_description() {
        let (info, problems) = parse_model_description(MD).unwrap();
        assert!(problems.is_empty(), "{problems:?}");
        assert_eq!(info.model_identifier, "T");
        assert_eq!(info.guid, "{abc}");
        let y = info.variable("y").unwrap();
        assert_eq!(y.start, Some(Value::Real(1.5)));
        assert_eq!(y.unit.as_deref(), Some("m"));
        assert!(info.can_get_and_set_state);
    }

    #[test]
    fn alias_sets_follow_the_fmi_rules() {
        // An input and a parameter sharing a value reference: two settable aliases.
        let md = MD.replace(
            r#"name="k" valueReference="3""#,
            r#"name="k" valueReference="1""#,
        );
        let (_, problems) = parse_model_description(&md).unwrap();
        assert!(
            problems.iter().any(|p| matches!(p, FmuProblem::AliasSettable { vr: 1, settable, .. } if settable == &["u", "k"])),
            "{problems:?}"
        );
        // A local alias of the output (no start, as tools write them) is fine and found by
        // either name with the output's causality.
        let alias = r#"<ScalarVariable name="gain.y" valueReference="2" causality="local" variability="continuous"><Real/></ScalarVariable>
  </ModelVariables>"#;
        let md = MD.replace("  </ModelVariables>", alias);
        let (info, problems) = parse_model_description(&md).unwrap();
        assert!(problems.is_empty(), "{problems:?}");
        let y = info.variable_as("gain.y", Causality::Output).unwrap();
        assert_eq!((y.name.as_str(), y.vr), ("y", 2));
        assert_eq!(info.aliases(y).count(), 2);
        // An Integer on a Real's value reference is another space: no alias.
        let int = r#"<ScalarVariable name="n" valueReference="2" causality="local" variability="discrete" initial="exact"><Integer start="0"/></ScalarVariable>
  </ModelVariables>"#;
        let (_, problems) =
            parse_model_description(&MD.replace("  </ModelVariables>", int)).unwrap();
        assert!(problems.is_empty(), "{problems:?}");
        // An Integer and an Enumeration share a space: same value reference, other base type.
        let en = r#"<ScalarVariable name="n" valueReference="7" causality="local" variability="discrete" initial="exact"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="7" causality="local" variability="discrete"><Enumeration declaredType="E"/></ScalarVariable>
  </ModelVariables>"#;
        let md = MD
            .replace("  </ModelVariables>", en)
            .replace(
                "<ModelVariables>",
                r#"<TypeDefinitions><SimpleType name="E"><Enumeration><Item name="a" value="0"/></Enumeration></SimpleType></TypeDefinitions>
  <ModelVariables>"#,
            );
        let (_, problems) = parse_model_description(&md).unwrap();
        assert!(
            problems
                .iter()
                .any(|p| matches!(p, FmuProblem::AliasBaseType { vr: 7, .. })),
            "{problems:?}"
        );
        // An alias of a constant is the same constant.
        let c = r#"<ScalarVariable name="c" valueReference="9" causality="local" variability="constant" initial="exact"><Real start="5"/></ScalarVariable>
    <ScalarVariable name="c2" valueReference="9" causality="local" variability="constant" initial="exact"><Real start="5"/></ScalarVariable>
  </ModelVariables>"#;
        let (_, problems) = parse_model_description(&MD.replace("  </ModelVariables>", c)).unwrap();
        assert!(problems.is_empty(), "{problems:?}");
        let (_, problems) = parse_model_description(&MD.replace(
            "  </ModelVariables>",
            &c.replace(
                r#"<Real start="5"/></ScalarVariable>
  </M"#,
                r#"<Real start="6"/></ScalarVariable>
  </M"#,
            ),
        ))
        .unwrap();
        assert!(
            problems.iter().any(|p| matches!(p, FmuProblem::AliasConstant { constant, other, .. } if constant == "c" && other == "c2")),
            "{problems:?}"
        );
    }

    #[test]
    fn reports_wrong_version_and_missing_cosimulation() {
        let md = MD.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="1.0""#);
        let (_, problems) = parse_model_description(&md).unwrap();
        assert_eq!(problems, vec![FmuProblem::FmiVersion("1.0".into())]);
        let md = MD.replace(
            r#"<CoSimulation modelIdentifier="T" canGetAndSetFMUstate="true"/>"#,
            r#"<ModelExchange modelIdentifier="T"/>"#,
        );
        let (_, problems) = parse_model_description(&md).unwrap();
        assert!(
            problems.contains(&FmuProblem::NotCoSimulation),
            "{problems:?}"
        );
    }

    #[test]
    fn reports_outputs_not_listed() {
        let md = MD.replace(r#"<Outputs><Unknown index="2"/></Outputs>"#, "");
        let (_, problems) = parse_model_description(&md).unwrap();
        assert!(
            problems.iter().any(|p| matches!(
                p,
                FmuProblem::OutputsCount {
                    listed: 0,
                    declared: 1
                }
            )),
            "{problems:?}"
        );
    }

    #[test]
    fn malformed_xml_is_an_error() {
        assert!(parse_model_description("<fmiModelDescription fmiVersion=\"2.0\"").is_err());
        assert!(parse_model_description("not xml").is_err());
    }
}
