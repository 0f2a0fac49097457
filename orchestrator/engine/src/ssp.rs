//! SSP 1.0 system files: a `.ssp` archive (zip with `SystemStructure.ssd` and possibly other
//! `.ssd` variants) or a bare `.ssd`.
//!
//! What is read (namespace prefixes are ignored; elements are matched by local name):
//! * `ssd:System/ssd:Elements/ssd:Component`: `name`, `source` (the FMU, relative to the
//!   `.ssd`), its `ssd:Connectors` (name, kind, `ssc:Real|Integer|Boolean|String|Enumeration`
//!   with an optional `unit`), its `ssd:ParameterBindings` (inline `ssd:ParameterValues` with
//!   an `ssv:ParameterSet`, or `source="file.ssv"` relative to the `.ssd`; an optional
//!   `prefix` is stripped from parameter names; an `ssv:Real` may carry a `unit`, resolved
//!   through the set's own `ssv:Units`, then the `.ssd`'s), and the libcosim step-size
//!   annotation `<ssc:Annotation type="com.opensimulationplatform"><osp:StepSizeHint value="1.0"/>`.
//! * `ssd:System/ssd:Connections/ssd:Connection`: `startElement`, `startConnector`,
//!   `endElement`, `endConnector`, `suppressUnitConversion`, and one optional transformation
//!   ([`Transformation`]: `ssc:LinearTransformation`, `ssc:BooleanMappingTransformation`,
//!   `ssc:IntegerMappingTransformation`, `ssc:EnumerationMappingTransformation` with their
//!   `ssc:MapEntry source target`). A connection carrying
//!   `<ssd:Annotations><ssc:Annotation type="com.drape.delay"/></ssd:Annotations>` is
//!   **delayed**: its input sees the value the source had at the end of the previous tick,
//!   and the connection is left out of the ordering graph (it breaks algebraic cycles).
//! * `ssd:Units` (`ssc:Unit name` with `ssc:BaseUnit kg m s A K mol cd rad factor offset`).
//! * `ssd:DefaultExperiment` `startTime`/`stopTime`, and the libcosim base step
//!   `<osp:FixedStepAlgorithm baseStepSize="0.1"/>` in its `com.opensimulationplatform` annotation.
//!
//! Refused with [`SspError::Unsupported`] (or [`SspError::SystemConnector`]) rather than
//! ignored: system-level connectors, nested systems, signal dictionaries and their
//! references, system-level parameter bindings, parameter mappings, components that are not
//! FMUs for Co-Simulation, parameter sources of another MIME type or resolved inside the
//! component. Read nothing from and harmless: geometry (`ssd:SystemGeometry`,
//! `ElementGeometry`, `ConnectorGeometry`, `ConnectionGeometry`), `ssd:GraphicalElements`,
//! `ssd:Enumerations` (item names are the FMUs'), annotations of other types, meta-data.

use crate::slave::VarType;
use drape_fmi2::{BaseUnit, Unit};
use quick_xml::events::Event;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The annotation type that marks a delayed connection.
pub const DELAY_ANNOTATION: &str = "com.drape.delay";
/// The annotation type libcosim reads.
pub const OSP_ANNOTATION: &str = "com.opensimulationplatform";

/// Limits that keep hostile system files from exhausting memory.
const MAX_FILE_SIZE: u64 = 16 << 20;
const MAX_DEPTH: usize = 64;

#[derive(Debug, thiserror::Error)]
pub enum SspError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: larger than {MAX_FILE_SIZE} bytes")]
    TooLarge { path: PathBuf },
    #[error("{path}: not a regular file")]
    NotRegular { path: PathBuf },
    #[error("{path}: {what} is not supported by drape (refused rather than silently ignored)")]
    Unsupported { path: PathBuf, what: String },
    #[error("{path}: component {component:?}: parameter {name:?} is bound more than once ({first}, then {second}); which value counts would be ambiguous")]
    DuplicateParameter {
        path: PathBuf,
        component: String,
        name: String,
        first: String,
        second: String,
    },
    #[error("{path}: XML error at byte {position}: {detail}")]
    Xml {
        path: PathBuf,
        position: u64,
        detail: String,
    },
    #[error("{path}: nesting deeper than {MAX_DEPTH} elements")]
    TooDeep { path: PathBuf },
    #[error("{path}: root element is <{found}>, expected <ssd:SystemStructureDescription>")]
    NotSsd { path: PathBuf, found: String },
    #[error("{path}: no <ssd:System> element")]
    NoSystem { path: PathBuf },
    #[error("{path}: <{element}> lacks the required attribute {attribute:?}")]
    MissingAttribute {
        path: PathBuf,
        element: String,
        attribute: &'static str,
    },
    #[error("{path}: <{element}> attribute {attribute}={value:?} is not a valid number")]
    BadNumber {
        path: PathBuf,
        element: String,
        attribute: &'static str,
        value: String,
    },
    #[error("{path}: component name {name:?} is used twice")]
    DuplicateComponent { path: PathBuf, name: String },
    #[error("{path}: system-level connector {name:?}: drape supports components' connectors only")]
    SystemConnector { path: PathBuf, name: String },
    #[error("{path}: component {component:?}: unsupported parameter type <{found}> for {name:?}")]
    ParameterType {
        path: PathBuf,
        component: String,
        name: String,
        found: String,
    },
    #[error("{path}: component {component:?}: unsupported connector type <{found}> for {name:?}")]
    ConnectorType {
        path: PathBuf,
        component: String,
        name: String,
        found: String,
    },
    /// A parameter bound by two parameter sets of different names (boxed: it is large).
    #[error(transparent)]
    ParameterInTwoSets(Box<TwoSets>),
    #[error("{path}: no parameter set is named {name:?} (parameter sets: {})", if sets.is_empty() { "none".to_string() } else { sets.join(", ") })]
    UnknownParameterSet {
        path: PathBuf,
        name: String,
        sets: Vec<String>,
    },
    #[error("{path}: no system structure {name:?} in the archive (its .ssd files: {})", available.join(", "))]
    UnknownSsd {
        path: PathBuf,
        name: String,
        available: Vec<String>,
    },
    #[error("{path}: --ssd {name:?} chooses among the .ssd files of a .ssp archive; this is a bare .ssd")]
    SsdOfBareFile { path: PathBuf, name: String },
    #[error("{path}: the <ssc:{element}> of connection {connection} {detail}")]
    BadTransformation {
        path: PathBuf,
        element: String,
        connection: String,
        detail: String,
    },
    #[error(transparent)]
    Unzip(#[from] crate::fmu::UnzipError),
    #[error("{path}: the archive has no SystemStructure.ssd")]
    NoSystemStructure { path: PathBuf },
    #[error("{path}: cannot create a temporary directory: {source}")]
    TempDir {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// A parameter of one component bound by two parameter sets of different names.
#[derive(Debug, thiserror::Error)]
#[error("{path}: component {component:?}: parameter {name:?} is bound by parameter set {first_set:?} ({first}) and by parameter set {second_set:?} ({second}): SSP 1.0 gives the later binding priority but libcosim applies only a component's first set, so drape refuses to guess; choose one with --parameter-set NAME (sets: {})", sets.join(", "))]
pub struct TwoSets {
    pub path: PathBuf,
    pub component: String,
    pub name: String,
    pub first: String,
    pub first_set: String,
    pub second: String,
    pub second_set: String,
    pub sets: Vec<String>,
}

/// One connector declared on a component.
#[derive(Debug, Clone, PartialEq)]
pub struct ConnectorSpec {
    pub name: String,
    /// `input`, `output`, `parameter`, `calculatedParameter`, … as written.
    pub kind: String,
    pub ty: Option<VarType>,
    pub unit: Option<String>,
    /// The definition of `unit` from the system file's `ssd:Units`, if it has one.
    pub unit_base: Option<BaseUnit>,
}

/// One parameter value bound to a component (value kept as text until the variable's type
/// is known from the FMU).
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSpec {
    /// The variable name inside the component.
    pub name: String,
    pub ty: VarType,
    pub text: String,
    /// Where it came from: "inline" or the .ssv path.
    pub origin: String,
    /// The `name` of the `ssv:ParameterSet` it belongs to.
    pub set: String,
    /// The `unit` of an `ssv:Real` value, and its definition (from the set's `ssv:Units`,
    /// else the `.ssd`'s `ssd:Units`), if known.
    pub unit: Option<String>,
    pub unit_base: Option<BaseUnit>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ComponentSpec {
    pub name: String,
    /// The `source` attribute as written.
    pub source: String,
    /// `osp:StepSizeHint`, seconds.
    pub step_size_hint: Option<f64>,
    pub connectors: Vec<ConnectorSpec>,
    pub parameters: Vec<ParameterSpec>,
    /// The names of the parameter sets bound to this component, in binding order.
    pub parameter_sets: Vec<String>,
}

/// `component.variable`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Endpoint {
    pub component: String,
    pub variable: String,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.component, self.variable)
    }
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct ConnectionSpec {
    pub from: Endpoint,
    pub to: Endpoint,
    pub delayed: bool,
    /// The connection's `ssc:*Transformation`, if any.
    pub transformation: Option<Transformation>,
    /// `suppressUnitConversion="true"`: the value crosses in the start connector's unit
    /// whatever the end connector's unit is.
    pub suppress_unit_conversion: bool,
}

/// An SSP 1.0 connection transformation (SSP 1.0 §4.5.2), as written.
#[derive(Debug, Clone, PartialEq)]
pub enum Transformation {
    /// `target = factor * source + offset` (after any unit conversion), Real only.
    Linear { factor: f64, offset: f64 },
    /// `(source, target)` entries; unmapped values are kept.
    BooleanMap(Vec<(bool, bool)>),
    /// `(source, target)` entries; unmapped values are kept.
    IntegerMap(Vec<(i64, i64)>),
    /// `(source item, target item)` names; unmapped items keep their name.
    EnumerationMap(Vec<(String, String)>),
}

impl Transformation {
    /// The element's local name.
    pub fn element(&self) -> &'static str {
        match self {
            Transformation::Linear { .. } => "LinearTransformation",
            Transformation::BooleanMap(_) => "BooleanMappingTransformation",
            Transformation::IntegerMap(_) => "IntegerMappingTransformation",
            Transformation::EnumerationMap(_) => "EnumerationMappingTransformation",
        }
    }
}

impl std::fmt::Display for ConnectionSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} -> {}{}",
            self.from,
            self.to,
            if self.delayed { " (delayed)" } else { "" }
        )
    }
}

/// A parsed system file, before its FMUs are opened.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SystemSpec {
    pub name: String,
    pub components: Vec<ComponentSpec>,
    pub connections: Vec<ConnectionSpec>,
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    /// `osp:FixedStepAlgorithm baseStepSize`, seconds.
    pub base_step: Option<f64>,
    /// The directory `source` attributes are relative to.
    pub base_dir: PathBuf,
    /// `ssd:Units`.
    pub units: Vec<Unit>,
}

/// A minimal element tree (local names, attributes by local name).
#[derive(Debug, Default)]
struct Node {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Node>,
}

impl Node {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
    fn child(&self, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == name)
    }
    fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
}

fn local(name: &[u8]) -> String {
    let s = String::from_utf8_lossy(name);
    match s.rfind(':') {
        Some(i) => s[i + 1..].to_string(),
        None => s.into_owned(),
    }
}

fn read_limited(path: &Path) -> Result<String, SspError> {
    let io = |source| SspError::Io {
        path: path.to_owned(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(SspError::NotRegular {
            path: path.to_owned(),
        });
    }
    if meta.len() > MAX_FILE_SIZE {
        return Err(SspError::TooLarge {
            path: path.to_owned(),
        });
    }
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut std::io::Read::take(std::fs::File::open(path).map_err(io)?, MAX_FILE_SIZE + 1),
        &mut bytes,
    )
    .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_SIZE {
        return Err(SspError::TooLarge {
            path: path.to_owned(),
        });
    }
    String::from_utf8(bytes).map_err(|e| SspError::Xml {
        path: path.to_owned(),
        position: e.utf8_error().valid_up_to() as u64,
        detail: "not UTF-8".into(),
    })
}

fn parse_tree(path: &Path, text: &str) -> Result<Node, SspError> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<Node> = vec![Node::default()];
    let xml_err = |reader: &quick_xml::Reader<&[u8]>, detail: String| SspError::Xml {
        path: path.to_owned(),
        position: reader.buffer_position(),
        detail,
    };
    loop {
        let ev = reader
            .read_event()
            .map_err(|e| xml_err(&reader, e.to_string()))?;
        let empty = matches!(ev, Event::Empty(_));
        match ev {
            Event::Start(e) | Event::Empty(e) => {
                let mut node = Node {
                    name: local(e.name().as_ref()),
                    ..Node::default()
                };
                for a in e.attributes() {
                    let a = a.map_err(|e| xml_err(&reader, e.to_string()))?;
                    let key = local(a.key.as_ref());
                    if a.key.as_ref().starts_with(b"xmlns") {
                        continue;
                    }
                    let value = a
                        .unescape_value()
                        .map_err(|e| xml_err(&reader, e.to_string()))?
                        .into_owned();
                    node.attrs.push((key, value));
                }
                if empty {
                    if let Some(parent) = stack.last_mut() {
                        parent.children.push(node);
                    }
                } else {
                    if stack.len() > MAX_DEPTH {
                        return Err(SspError::TooDeep {
                            path: path.to_owned(),
                        });
                    }
                    stack.push(node);
                }
            }
            Event::End(_) => {
                let node = stack
                    .pop()
                    .ok_or_else(|| xml_err(&reader, "unbalanced end tag".into()))?;
                match stack.last_mut() {
                    Some(parent) => parent.children.push(node),
                    None => return Err(xml_err(&reader, "unbalanced end tag".into())),
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if stack.len() != 1 {
        return Err(xml_err(&reader, "unexpected end of document".into()));
    }
    let mut doc = stack.pop().unwrap_or_default();
    if doc.children.len() != 1 {
        return Err(xml_err(&reader, "expected exactly one root element".into()));
    }
    Ok(doc.children.remove(0))
}

fn number(path: &Path, node: &Node, attribute: &'static str) -> Result<Option<f64>, SspError> {
    match node.attr(attribute) {
        None => Ok(None),
        Some(v) => match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(SspError::BadNumber {
                path: path.to_owned(),
                element: node.name.clone(),
                attribute,
                value: v.into(),
            }),
        },
    }
}

fn required<'a>(path: &Path, node: &'a Node, attribute: &'static str) -> Result<&'a str, SspError> {
    node.attr(attribute)
        .ok_or_else(|| SspError::MissingAttribute {
            path: path.to_owned(),
            element: node.name.clone(),
            attribute,
        })
}

fn type_of(name: &str) -> Option<VarType> {
    Some(match name {
        "Real" => VarType::Real,
        "Integer" => VarType::Integer,
        "Boolean" => VarType::Boolean,
        "String" => VarType::String,
        "Enumeration" => VarType::Enumeration,
        _ => return None,
    })
}

fn annotations<'a>(node: &'a Node) -> impl Iterator<Item = &'a Node> + 'a {
    node.children_named("Annotations")
        .flat_map(|a| a.children_named("Annotation"))
}

/// Reads `Units/Unit` of a top-level element (`ssd:SystemStructureDescription` or
/// `ssv:ParameterSet`).
fn units(path: &Path, top: &Node) -> Result<Vec<Unit>, SspError> {
    let mut out = Vec::new();
    for u in top
        .children_named("Units")
        .flat_map(|u| u.children_named("Unit"))
    {
        let name = required(path, u, "name")?.to_string();
        let base_unit = match u.child("BaseUnit") {
            None => None,
            Some(b) => {
                let exp = |attribute: &'static str| -> Result<i32, SspError> {
                    match b.attr(attribute) {
                        None => Ok(0),
                        Some(v) => v.trim().parse::<i32>().map_err(|_| SspError::BadNumber {
                            path: path.to_owned(),
                            element: b.name.clone(),
                            attribute,
                            value: v.into(),
                        }),
                    }
                };
                let factor = number(path, b, "factor")?.unwrap_or(1.0);
                if factor == 0.0 {
                    return Err(SspError::BadNumber {
                        path: path.to_owned(),
                        element: format!("BaseUnit> of <Unit name={name:?}"),
                        attribute: "factor",
                        value: "0".into(),
                    });
                }
                Some(BaseUnit {
                    kg: exp("kg")?,
                    m: exp("m")?,
                    s: exp("s")?,
                    a: exp("A")?,
                    k: exp("K")?,
                    mol: exp("mol")?,
                    cd: exp("cd")?,
                    rad: exp("rad")?,
                    factor,
                    offset: number(path, b, "offset")?.unwrap_or(0.0),
                })
            }
        };
        out.push(Unit {
            name,
            base_unit,
            display_units: Vec::new(),
        });
    }
    Ok(out)
}

fn unit_base(units: &[Unit], name: &str) -> Option<BaseUnit> {
    units
        .iter()
        .find(|u| u.name == name)
        .and_then(|u| u.base_unit)
}

/// Reads the parameters of an `ssv:ParameterSet` element; `ssd_units` resolve the `unit` of
/// a Real value the set's own `ssv:Units` does not define.
fn parameter_set(
    path: &Path,
    comp: &mut ComponentSpec,
    set: &Node,
    prefix: &str,
    origin: &str,
    ssd_units: &[Unit],
    errs: &mut Vec<SspError>,
) {
    let set_name = set.attr("name").unwrap_or("").to_string();
    let own_units = note(errs, units(path, set)).unwrap_or_default();
    comp.parameter_sets.push(set_name.clone());
    for params in set.children_named("Parameters") {
        for p in params.children_named("Parameter") {
            let Some(name) = note(errs, required(path, p, "name")) else {
                continue;
            };
            let Some(name) = name.strip_prefix(prefix) else {
                continue;
            };
            let Some(v) = p.children.iter().find(|c| c.name != "Annotations") else {
                continue;
            };
            let ty = type_of(&v.name).ok_or_else(|| SspError::ParameterType {
                path: path.to_owned(),
                component: comp.name.clone(),
                name: name.into(),
                found: v.name.clone(),
            });
            let (Some(ty), Some(text)) = (note(errs, ty), note(errs, required(path, v, "value")))
            else {
                continue;
            };
            let unit = match ty {
                VarType::Real => v.attr("unit").map(str::to_owned),
                _ => None,
            };
            let unit_base = unit
                .as_deref()
                .and_then(|u| unit_base(&own_units, u).or_else(|| unit_base(ssd_units, u)));
            comp.parameters.push(ParameterSpec {
                name: name.into(),
                ty,
                text: text.into(),
                origin: origin.into(),
                set: set_name.clone(),
                unit,
                unit_base,
            });
        }
    }
}

/// Keeps a recoverable problem and goes on without the element it concerns, so that
/// `drape check` lists every problem of a system file at once ([`open_for_check`]).
fn note<T>(errs: &mut Vec<SspError>, r: Result<T, SspError>) -> Option<T> {
    match r {
        Ok(v) => Some(v),
        Err(e) => {
            errs.push(e);
            None
        }
    }
}

/// `xs:boolean`.
fn boolean(text: &str) -> Option<bool> {
    match text.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

/// Reads a connection's transformation (at most one of the four SSP 1.0 elements).
fn transformation(
    path: &Path,
    conn: &Node,
    name: &str,
) -> Result<Option<Transformation>, SspError> {
    let mut found = conn
        .children
        .iter()
        .filter(|n| n.name.ends_with("Transformation"));
    let Some(t) = found.next() else {
        return Ok(None);
    };
    let bad = |detail: String| SspError::BadTransformation {
        path: path.to_owned(),
        element: t.name.clone(),
        connection: name.into(),
        detail,
    };
    if let Some(second) = found.next() {
        return Err(bad(format!(
            "is followed by a second transformation <ssc:{}>; SSP 1.0 allows one per connection",
            second.name
        )));
    }
    let entries = || -> Result<Vec<(&str, &str)>, SspError> {
        let mut out: Vec<(&str, &str)> = Vec::new();
        for e in t.children_named("MapEntry") {
            let source = required(path, e, "source")?;
            let target = required(path, e, "target")?;
            out.push((source, target));
        }
        if out.is_empty() {
            return Err(bad("has no <ssc:MapEntry>".into()));
        }
        Ok(out)
    };
    fn unique<T: PartialEq + std::fmt::Debug + Clone>(
        entries: &[(T, T)],
        bad: impl Fn(String) -> SspError,
    ) -> Result<(), SspError> {
        for (i, (s, _)) in entries.iter().enumerate() {
            if entries[..i].iter().any(|(o, _)| o == s) {
                return Err(bad(format!(
                    "maps the source value {s:?} twice; SSP 1.0 requires unambiguous entries"
                )));
            }
        }
        Ok(())
    }
    let parsed = match t.name.as_str() {
        "LinearTransformation" => {
            let num = |attribute: &'static str, default: f64| {
                number(path, t, attribute)
                    .map_err(|_| {
                        bad(format!(
                            "has {attribute}={:?}, not a finite number",
                            t.attr(attribute).unwrap_or("")
                        ))
                    })
                    .map(|x| x.unwrap_or(default))
            };
            Transformation::Linear {
                factor: num("factor", 1.0)?,
                offset: num("offset", 0.0)?,
            }
        }
        "BooleanMappingTransformation" => {
            let mut map = Vec::new();
            for (s, g) in entries()? {
                match (boolean(s), boolean(g)) {
                    (Some(s), Some(g)) => map.push((s, g)),
                    _ => {
                        return Err(bad(format!(
                            "has <ssc:MapEntry source={s:?} target={g:?}>: not Booleans (true, false, 1, 0)"
                        )))
                    }
                }
            }
            unique(&map, bad)?;
            Transformation::BooleanMap(map)
        }
        "IntegerMappingTransformation" => {
            let mut map = Vec::new();
            for (s, g) in entries()? {
                match (s.trim().parse::<i64>(), g.trim().parse::<i64>()) {
                    (Ok(s), Ok(g)) => map.push((s, g)),
                    _ => {
                        return Err(bad(format!(
                            "has <ssc:MapEntry source={s:?} target={g:?}>: not 64-bit integers"
                        )))
                    }
                }
            }
            unique(&map, bad)?;
            Transformation::IntegerMap(map)
        }
        "EnumerationMappingTransformation" => {
            let map: Vec<(String, String)> = entries()?
                .into_iter()
                .map(|(s, g)| (s.trim().to_string(), g.trim().to_string()))
                .collect();
            unique(&map, bad)?;
            Transformation::EnumerationMap(map)
        }
        other => {
            return Err(SspError::Unsupported {
                path: path.to_owned(),
                what: format!("the <{other}> of connection {name} (not an SSP 1.0 transformation)"),
            })
        }
    };
    Ok(Some(parsed))
}

/// Parses a bare `.ssd` file (every parameter set applies, as [`select_parameter_set`] with
/// no name).
pub fn parse_ssd(path: &Path) -> Result<SystemSpec, SspError> {
    let text = read_limited(path)?;
    let base_dir = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    parse_ssd_text(path, &text, &base_dir)
}

/// Parses `.ssd` text; `path` is used in messages, `base_dir` resolves `.ssv` sources. Every
/// parameter set applies (a parameter bound twice is refused).
pub fn parse_ssd_text(path: &Path, text: &str, base_dir: &Path) -> Result<SystemSpec, SspError> {
    let mut spec = parse_ssd_all(path, text, base_dir)?;
    select_parameter_set(path, &mut spec, None)?;
    Ok(spec)
}

/// Parses `.ssd` text keeping the parameters of every parameter set (each tagged with its
/// set's name), before [`select_parameter_set`].
pub fn parse_ssd_all(path: &Path, text: &str, base_dir: &Path) -> Result<SystemSpec, SspError> {
    let mut errs = Vec::new();
    let spec = parse_ssd_collecting(path, text, base_dir, &mut errs)?;
    first_or(spec, errs)
}

/// `value`, or the first of `errs`.
fn first_or<T>(value: T, errs: Vec<SspError>) -> Result<T, SspError> {
    match errs.into_iter().next() {
        Some(e) => Err(e),
        None => Ok(value),
    }
}

/// [`parse_ssd_all`] that goes on after a problem it can leave behind (a component,
/// connector, parameter, binding or connection of its own, a bad number), keeping it in
/// `errs`; `Err` only when nothing more can be read (not XML, not an SSD, no system).
fn parse_ssd_collecting(
    path: &Path,
    text: &str,
    base_dir: &Path,
    errs: &mut Vec<SspError>,
) -> Result<SystemSpec, SspError> {
    let root = parse_tree(path, text)?;
    if root.name != "SystemStructureDescription" {
        return Err(SspError::NotSsd {
            path: path.to_owned(),
            found: root.name,
        });
    }
    let system = root.child("System").ok_or_else(|| SspError::NoSystem {
        path: path.to_owned(),
    })?;
    let mut spec = SystemSpec {
        name: root
            .attr("name")
            .or(system.attr("name"))
            .unwrap_or("system")
            .into(),
        base_dir: base_dir.to_owned(),
        units: note(errs, units(path, &root)).unwrap_or_default(),
        ..SystemSpec::default()
    };
    if let Some(conns) = system.child("Connectors") {
        if let Some(c) = conns.children_named("Connector").next() {
            errs.push(SspError::SystemConnector {
                path: path.to_owned(),
                name: c.attr("name").unwrap_or("?").into(),
            });
        }
    }
    let mut seen = HashMap::new();
    note(errs, refuse_unsupported(path, system));
    if let Some(elements) = system.child("Elements") {
        for c in elements.children_named("Component") {
            let Some(name) = note(errs, required(path, c, "name")).map(str::to_string) else {
                continue;
            };
            if seen.insert(name.clone(), ()).is_some() {
                errs.push(SspError::DuplicateComponent {
                    path: path.to_owned(),
                    name,
                });
                continue;
            }
            let Some(source) = note(errs, required(path, c, "source")).map(str::to_string) else {
                continue;
            };
            let mut comp = ComponentSpec {
                name: name.clone(),
                source,
                step_size_hint: None,
                connectors: Vec::new(),
                parameters: Vec::new(),
                parameter_sets: Vec::new(),
            };
            for conns in c.children_named("Connectors") {
                for k in conns.children_named("Connector") {
                    let (Some(cname), Some(kind)) = (
                        note(errs, required(path, k, "name")).map(str::to_string),
                        note(errs, required(path, k, "kind")).map(str::to_string),
                    ) else {
                        continue;
                    };
                    let (ty, unit) = match k
                        .children
                        .iter()
                        .find(|n| n.name != "Annotations" && n.name != "ConnectorGeometry")
                    {
                        Some(t) => {
                            let ty = type_of(&t.name).ok_or_else(|| SspError::ConnectorType {
                                path: path.to_owned(),
                                component: name.clone(),
                                name: cname.clone(),
                                found: t.name.clone(),
                            });
                            let Some(ty) = note(errs, ty) else {
                                continue;
                            };
                            (Some(ty), t.attr("unit").map(str::to_owned))
                        }
                        None => (None, None),
                    };
                    let unit_base = unit.as_deref().and_then(|u| unit_base(&spec.units, u));
                    comp.connectors.push(ConnectorSpec {
                        name: cname,
                        kind,
                        ty,
                        unit,
                        unit_base,
                    });
                }
            }
            for pbs in c.children_named("ParameterBindings") {
                for pb in pbs.children_named("ParameterBinding") {
                    let prefix = pb.attr("prefix").unwrap_or("");
                    if let Some(src) = pb.attr("source") {
                        let ssv_path = base_dir.join(src);
                        let ssv =
                            read_limited(&ssv_path).and_then(|text| parse_tree(&ssv_path, &text));
                        if let Some(ssv) = note(errs, ssv) {
                            let units = &spec.units;
                            parameter_set(&ssv_path, &mut comp, &ssv, prefix, src, units, errs);
                        }
                    }
                    for pv in pb.children_named("ParameterValues") {
                        for set in pv.children_named("ParameterSet") {
                            let units = &spec.units;
                            parameter_set(path, &mut comp, set, prefix, "inline", units, errs);
                        }
                    }
                }
            }
            for a in annotations(c) {
                if a.attr("type") == Some(OSP_ANNOTATION) {
                    if let Some(h) = a.child("StepSizeHint") {
                        comp.step_size_hint = note(errs, number(path, h, "value")).flatten();
                    }
                }
            }
            spec.components.push(comp);
        }
    }
    if let Some(conns) = system.child("Connections") {
        for c in conns.children_named("Connection") {
            let delayed = annotations(c).any(|a| a.attr("type") == Some(DELAY_ANNOTATION));
            let mut attr = |a| note(errs, required(path, c, a)).map(str::to_string);
            let (Some(sc), Some(sv), Some(ec), Some(ev)) = (
                attr("startElement"),
                attr("startConnector"),
                attr("endElement"),
                attr("endConnector"),
            ) else {
                continue;
            };
            let mut conn = ConnectionSpec {
                from: Endpoint {
                    component: sc,
                    variable: sv,
                },
                to: Endpoint {
                    component: ec,
                    variable: ev,
                },
                delayed,
                ..ConnectionSpec::default()
            };
            conn.suppress_unit_conversion = match c.attr("suppressUnitConversion") {
                None => false,
                Some(v) => {
                    let b = boolean(v).ok_or_else(|| SspError::BadNumber {
                        path: path.to_owned(),
                        element: format!("Connection {} -> {}", conn.from, conn.to),
                        attribute: "suppressUnitConversion",
                        value: v.into(),
                    });
                    note(errs, b).unwrap_or(false)
                }
            };
            let name = format!("{} -> {}", conn.from, conn.to);
            conn.transformation = note(errs, transformation(path, c, &name)).flatten();
            spec.connections.push(conn);
        }
    }
    if let Some(de) = root.child("DefaultExperiment") {
        spec.start_time = note(errs, number(path, de, "startTime")).flatten();
        spec.stop_time = note(errs, number(path, de, "stopTime")).flatten();
        for a in annotations(de) {
            if a.attr("type") == Some(OSP_ANNOTATION) {
                let fixed = a
                    .child("Algorithm")
                    .and_then(|al| al.child("FixedStepAlgorithm"))
                    .or_else(|| a.child("FixedStepAlgorithm"));
                if let Some(f) = fixed {
                    spec.base_step = note(errs, number(path, f, "baseStepSize")).flatten();
                }
            }
        }
    }
    Ok(spec)
}

/// The names of every parameter set bound anywhere in the system, in order of appearance.
pub fn parameter_set_names(spec: &SystemSpec) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in spec.components.iter().flat_map(|c| &c.parameter_sets) {
        if !out.contains(s) {
            out.push(s.clone());
        }
    }
    out
}

/// Keeps the parameters of the parameter sets named `name` (as libcosim's
/// `ssp_configuration::parameter_sets[name]`: every component's sets of that name, other sets
/// not applied; a component without one keeps its FMU's start values), or with `None` those
/// of every set. Then refuses a parameter bound twice in one component: by two sets of
/// different names ([`SspError::ParameterInTwoSets`], which names the sets to choose from),
/// or twice within sets of one name ([`SspError::DuplicateParameter`]).
pub fn select_parameter_set(
    path: &Path,
    spec: &mut SystemSpec,
    name: Option<&str>,
) -> Result<(), SspError> {
    if let Some(n) = name {
        let sets = parameter_set_names(spec);
        if !sets.iter().any(|s| s == n) {
            return Err(SspError::UnknownParameterSet {
                path: path.to_owned(),
                name: n.into(),
                sets,
            });
        }
        for c in &mut spec.components {
            c.parameters.retain(|p| p.set == n);
            c.parameter_sets.retain(|s| s == n);
        }
    }
    let sets = parameter_set_names(spec);
    for comp in &spec.components {
        refuse_duplicate_parameters(path, comp, &sets)?;
    }
    Ok(())
}

/// Refuses what the SSP standard allows but drape does not implement, instead of ignoring
/// it: nested systems, signal dictionaries and their references, system-level parameter
/// bindings, parameter mappings, components other than Co-Simulation FMUs, parameter
/// sources of another type or relative to the component.
fn refuse_unsupported(path: &Path, system: &Node) -> Result<(), SspError> {
    let unsupported = |what: String| {
        Err(SspError::Unsupported {
            path: path.to_owned(),
            what,
        })
    };
    if system.child("SignalDictionaries").is_some() {
        return unsupported(format!(
            "the <ssd:SignalDictionaries> of system {:?} (signal dictionaries are refused, not ignored: their signals and units would change the connections)",
            system.attr("name").unwrap_or("?")
        ));
    }
    if system.child("ParameterBindings").is_some() {
        return unsupported(format!(
            "the <ssd:ParameterBindings> of system {:?} (drape applies parameter bindings of components only)",
            system.attr("name").unwrap_or("?")
        ));
    }
    for e in system
        .children_named("Elements")
        .flat_map(|e| e.children.iter())
    {
        let ename = e.attr("name").unwrap_or("?");
        match e.name.as_str() {
            "Component" => {
                if let Some(t) = e.attr("type") {
                    if t.trim() != "application/x-fmu-sharedlibrary" {
                        return unsupported(format!(
                            "component {ename:?} of type {t:?} (drape runs FMUs, type application/x-fmu-sharedlibrary)"
                        ));
                    }
                }
                if let Some(i) = e.attr("implementation") {
                    if i.trim() == "ModelExchange" {
                        return unsupported(format!(
                            "component {ename:?} with implementation=\"ModelExchange\" (drape runs FMUs for Co-Simulation)"
                        ));
                    }
                }
                for pb in e
                    .children_named("ParameterBindings")
                    .flat_map(|p| p.children_named("ParameterBinding"))
                {
                    if pb.child("ParameterMapping").is_some() {
                        return unsupported(format!(
                            "the <ssd:ParameterMapping> of component {ename:?}"
                        ));
                    }
                    if let Some(t) = pb.attr("type") {
                        if t.trim() != "application/x-ssp-parameter-set" {
                            return unsupported(format!(
                                "a <ssd:ParameterBinding> of type {t:?} in component {ename:?} (drape reads application/x-ssp-parameter-set)"
                            ));
                        }
                    }
                    if pb.attr("sourceBase").is_some_and(|b| b.trim() == "component") {
                        return unsupported(format!(
                            "a <ssd:ParameterBinding sourceBase=\"component\"> in component {ename:?} (drape resolves parameter sources against the .ssd)"
                        ));
                    }
                }
            }
            "System" => return unsupported(format!("the nested <ssd:System> {ename:?}")),
            "SignalDictionaryReference" => {
                return unsupported(format!(
                    "the <ssd:SignalDictionaryReference> {ename:?} (signal dictionaries are refused, not ignored)"
                ))
            }
            other => return unsupported(format!("the element <ssd:{other}>")),
        }
    }
    Ok(())
}

/// A parameter bound twice in one component would silently take one of the values.
fn refuse_duplicate_parameters(
    path: &Path,
    comp: &ComponentSpec,
    sets: &[String],
) -> Result<(), SspError> {
    let mut first: HashMap<&str, &ParameterSpec> = HashMap::new();
    for p in &comp.parameters {
        if let Some(prev) = first.insert(&p.name, p) {
            if prev.set != p.set {
                return Err(SspError::ParameterInTwoSets(Box::new(TwoSets {
                    path: path.to_owned(),
                    component: comp.name.clone(),
                    name: p.name.clone(),
                    first: prev.origin.clone(),
                    first_set: prev.set.clone(),
                    second: p.origin.clone(),
                    second_set: p.set.clone(),
                    sets: sets.to_vec(),
                })));
            }
            return Err(SspError::DuplicateParameter {
                path: path.to_owned(),
                component: comp.name.clone(),
                name: p.name.clone(),
                first: prev.origin.to_string(),
                second: p.origin.clone(),
            });
        }
    }
    Ok(())
}

/// What to open inside a system file: which `.ssd` of a `.ssp` and which parameter set.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct OpenOptions {
    /// The `.ssd` of a `.ssp` (file name with or without `.ssd`, or the root's `name`);
    /// default `SystemStructure.ssd`.
    pub ssd: Option<String>,
    /// Apply only the parameter sets of this name ([`select_parameter_set`]).
    pub parameter_set: Option<String>,
}

/// A system file opened from disk: the spec, plus the temporary directory of an unpacked
/// `.ssp` (kept alive as long as this value).
#[derive(Debug)]
pub struct SystemFile {
    pub spec: SystemSpec,
    pub path: PathBuf,
    /// SHA-256 of the file as given (the `.ssp` archive or the `.ssd`), hex.
    pub sha256: String,
    /// The `.ssd` files at the root of a `.ssp` (sorted); empty for a bare `.ssd`.
    pub ssd_files: Vec<String>,
    /// The `.ssd` read: its file name in the archive, or the bare file's path.
    pub ssd: String,
    _unpacked: Option<tempfile::TempDir>,
}

/// Opens a `.ssp` archive (its `SystemStructure.ssd`) or a bare `.ssd`, every parameter set
/// applied.
pub fn open(path: &Path) -> Result<SystemFile, SspError> {
    open_with(path, &OpenOptions::default())
}

/// Opens a `.ssp` archive or a bare `.ssd` as `options` choose.
pub fn open_with(path: &Path, options: &OpenOptions) -> Result<SystemFile, SspError> {
    let mut file = open_all(path, options.ssd.as_deref())?;
    select_parameter_set(path, &mut file.spec, options.parameter_set.as_deref())?;
    Ok(file)
}

/// Chooses the `.ssd` of an unpacked archive: `name` as a file name, `name.ssd`, or the
/// one `.ssd` whose root element is named `name`.
fn choose_ssd(path: &Path, dir: &Path, files: &[String], name: &str) -> Result<String, SspError> {
    if let Some(f) = files
        .iter()
        .find(|f| *f == name || **f == format!("{name}.ssd"))
    {
        return Ok(f.clone());
    }
    let mut by_name = Vec::new();
    for f in files {
        let text = read_limited(&dir.join(f))?;
        if parse_tree(&dir.join(f), &text).is_ok_and(|r| r.attr("name") == Some(name)) {
            by_name.push(f.clone());
        }
    }
    match by_name.as_slice() {
        [one] => Ok(one.clone()),
        _ => Err(SspError::UnknownSsd {
            path: path.to_owned(),
            name: name.into(),
            available: files.to_vec(),
        }),
    }
}

/// Opens a system file keeping every parameter set's parameters (for `drape inspect`, and
/// before [`select_parameter_set`]).
pub fn open_all(path: &Path, ssd: Option<&str>) -> Result<SystemFile, SspError> {
    let mut errs = Vec::new();
    let file = open_all_collecting(path, ssd, &mut errs)?;
    first_or(file, errs)
}

/// For `drape check`: [`open_with`] that goes on after every problem it can leave behind
/// and returns them all with what it could read (`Err` only when nothing can be read).
pub fn open_for_check(
    path: &Path,
    options: &OpenOptions,
) -> Result<(SystemFile, Vec<SspError>), SspError> {
    let mut errs = Vec::new();
    let mut file = open_all_collecting(path, options.ssd.as_deref(), &mut errs)?;
    match select_parameter_set(path, &mut file.spec, options.parameter_set.as_deref()) {
        // A --parameter-set that names no set is a bad argument, not a problem of the file.
        Err(e @ SspError::UnknownParameterSet { .. }) => return Err(e),
        r => {
            note(&mut errs, r);
        }
    }
    Ok((file, errs))
}

fn open_all_collecting(
    path: &Path,
    ssd: Option<&str>,
    errs: &mut Vec<SspError>,
) -> Result<SystemFile, SspError> {
    let io = |source| SspError::Io {
        path: path.to_owned(),
        source,
    };
    // Hashed and read whole below: a device or FIFO would never end.
    if !std::fs::metadata(path).map_err(io)?.is_file() {
        return Err(SspError::NotRegular {
            path: path.to_owned(),
        });
    }
    let sha256 = crate::fmu::file_sha256(path).map_err(io)?;
    let is_ssp = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ssp"));
    if is_ssp {
        let dir = tempfile::Builder::new()
            .prefix("drape-ssp-")
            .tempdir()
            .map_err(|source| SspError::TempDir {
                path: path.to_owned(),
                source,
            })?;
        crate::fmu::unzip::extract(path, dir.path(), &crate::fmu::UnzipLimits::default())?;
        let mut ssd_files: Vec<String> = std::fs::read_dir(dir.path())
            .map_err(io)?
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_file())
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| {
                Path::new(n)
                    .extension()
                    .is_some_and(|x| x.eq_ignore_ascii_case("ssd"))
            })
            .collect();
        ssd_files.sort();
        let chosen = match ssd {
            None => {
                if !dir.path().join("SystemStructure.ssd").is_file() {
                    return Err(SspError::NoSystemStructure {
                        path: path.to_owned(),
                    });
                }
                "SystemStructure.ssd".to_string()
            }
            Some(name) => choose_ssd(path, dir.path(), &ssd_files, name)?,
        };
        let text = read_limited(&dir.path().join(&chosen))?;
        // Messages name the archive and, for a variant, the .ssd inside it.
        let shown = if chosen == "SystemStructure.ssd" {
            path.to_owned()
        } else {
            PathBuf::from(format!("{}:{chosen}", path.display()))
        };
        let spec = parse_ssd_collecting(&shown, &text, dir.path(), errs)?;
        Ok(SystemFile {
            spec,
            path: path.to_owned(),
            sha256,
            ssd_files,
            ssd: chosen,
            _unpacked: Some(dir),
        })
    } else {
        if let Some(name) = ssd {
            return Err(SspError::SsdOfBareFile {
                path: path.to_owned(),
                name: name.into(),
            });
        }
        let text = read_limited(path)?;
        let base_dir = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Ok(SystemFile {
            spec: parse_ssd_collecting(path, &text, &base_dir, errs)?,
            path: path.to_owned(),
            sha256,
            ssd_files: Vec::new(),
            ssd: path.display().to_string(),
            _unpacked: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="two"
  xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
  xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
  xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
  xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations">
  <ssd:System name="two">
    <ssd:Elements>
      <ssd:Component name="a" source="A.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real unit="m"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="p">
                <ssv:Parameters>
                  <ssv:Parameter name="k"><ssv:Real value="2.5"/></ssv:Parameter>
                  <ssv:Parameter name="mode"><ssv:Enumeration value="smoothed"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
        <ssd:Annotations>
          <ssc:Annotation type="com.opensimulationplatform"><osp:StepSizeHint value="1.0"/></ssc:Annotation>
        </ssd:Annotations>
      </ssd:Component>
      <ssd:Component name="b" source="B.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
      <ssd:Connection startElement="b" startConnector="v" endElement="a" endConnector="w">
        <ssd:Annotations><ssc:Annotation type="com.drape.delay"/></ssd:Annotations>
      </ssd:Connection>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="100">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.1"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>"#;

    #[test]
    fn parses_components_connections_parameters_and_annotations() {
        let s = parse_ssd_text(Path::new("t.ssd"), SSD, Path::new(".")).unwrap();
        assert_eq!(s.name, "two");
        assert_eq!(s.components.len(), 2);
        let a = &s.components[0];
        assert_eq!(a.source, "A.fmu");
        assert_eq!(a.step_size_hint, Some(1.0));
        assert_eq!(a.connectors[0].unit.as_deref(), Some("m"));
        assert_eq!(a.parameters.len(), 2);
        assert_eq!(a.parameters[0].name, "k");
        assert_eq!(a.parameters[0].text, "2.5");
        assert_eq!(a.parameters[1].ty, VarType::Enumeration);
        assert_eq!(s.connections.len(), 2);
        assert!(!s.connections[0].delayed);
        assert!(s.connections[1].delayed);
        assert_eq!(s.connections[1].to.to_string(), "a.w");
        assert_eq!(s.start_time, Some(0.0));
        assert_eq!(s.stop_time, Some(100.0));
        assert_eq!(s.base_step, Some(0.1));
    }

    #[test]
    fn reads_ssv_files_with_prefix() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("p.ssv"),
            r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="p">
  <ssv:Parameters>
    <ssv:Parameter name="a.kk"><ssv:Real value="7"/></ssv:Parameter>
    <ssv:Parameter name="b.kk"><ssv:Real value="8"/></ssv:Parameter>
  </ssv:Parameters></ssv:ParameterSet>"#,
        )
        .unwrap();
        let ssd = SSD.replace(
            "<ssd:ParameterBinding>",
            r#"<ssd:ParameterBinding source="p.ssv" prefix="a."/><ssd:ParameterBinding>"#,
        );
        let s = parse_ssd_text(Path::new("t.ssd"), &ssd, dir.path()).unwrap();
        let names: Vec<_> = s.components[0]
            .parameters
            .iter()
            .map(|p| (p.name.as_str(), p.text.as_str(), p.origin.as_str()))
            .collect();
        assert_eq!(names[0], ("kk", "7", "p.ssv"));
        assert_eq!(names.len(), 3);
    }

    #[test]
    fn rejects_malformed_files() {
        let p = Path::new("t.ssd");
        assert!(matches!(
            parse_ssd_text(p, "<ssd:Foo/>", Path::new(".")),
            Err(SspError::NotSsd { .. })
        ));
        assert!(matches!(
            parse_ssd_text(p, "<a><b></a>", Path::new(".")),
            Err(SspError::Xml { .. })
        ));
        let bad = SSD.replace(r#"startElement="a" "#, "");
        assert!(matches!(
            parse_ssd_text(p, &bad, Path::new(".")),
            Err(SspError::MissingAttribute {
                attribute: "startElement",
                ..
            })
        ));
        let bad = SSD.replace(r#"stopTime="100""#, r#"stopTime="soon""#);
        assert!(matches!(
            parse_ssd_text(p, &bad, Path::new(".")),
            Err(SspError::BadNumber { .. })
        ));
        let bad = SSD.replace(r#"name="b" source="B.fmu""#, r#"name="a" source="B.fmu""#);
        assert!(matches!(
            parse_ssd_text(p, &bad, Path::new(".")),
            Err(SspError::DuplicateComponent { .. })
        ));
        let deep = format!(
            "<ssd:SystemStructureDescription>{}{}</ssd:SystemStructureDescription>",
            "<x>".repeat(100),
            "</x>".repeat(100)
        );
        assert!(matches!(
            parse_ssd_text(p, &deep, Path::new(".")),
            Err(SspError::TooDeep { .. })
        ));
    }

    fn parse(text: &str) -> Result<SystemSpec, SspError> {
        parse_ssd_text(Path::new("t.ssd"), text, Path::new("."))
    }

    /// SSD with the first connection's end tag replaced by `body` + `</ssd:Connection>`.
    fn with_connection_body(attrs: &str, body: &str) -> String {
        SSD.replace(
            r#"endConnector="u"/>"#,
            &format!(r#"endConnector="u"{attrs}>{body}</ssd:Connection>"#),
        )
    }

    #[test]
    fn parses_transformations_and_suppress_unit_conversion() {
        let t = |body: &str| {
            parse(&with_connection_body("", body)).unwrap().connections[0]
                .transformation
                .clone()
        };
        assert_eq!(
            t(r#"<ssc:LinearTransformation factor="1.3" offset="50"/>"#),
            Some(Transformation::Linear {
                factor: 1.3,
                offset: 50.0
            })
        );
        assert_eq!(
            t(r#"<ssc:LinearTransformation/>"#),
            Some(Transformation::Linear {
                factor: 1.0,
                offset: 0.0
            })
        );
        assert_eq!(
            t(
                r#"<ssc:BooleanMappingTransformation><ssc:MapEntry source="true" target="false"/><ssc:MapEntry source="0" target="1"/></ssc:BooleanMappingTransformation>"#
            ),
            Some(Transformation::BooleanMap(vec![
                (true, false),
                (false, true)
            ]))
        );
        assert_eq!(
            t(
                r#"<ssc:IntegerMappingTransformation><ssc:MapEntry source="1" target="-10"/></ssc:IntegerMappingTransformation>"#
            ),
            Some(Transformation::IntegerMap(vec![(1, -10)]))
        );
        assert_eq!(
            t(
                r#"<ssc:EnumerationMappingTransformation><ssc:MapEntry source="slow" target="fast"/></ssc:EnumerationMappingTransformation>"#
            ),
            Some(Transformation::EnumerationMap(vec![(
                "slow".into(),
                "fast".into()
            )]))
        );
        // Geometry beside a transformation is harmless.
        assert!(t(r#"<ssd:ConnectionGeometry pointsX="1" pointsY="2"/>"#).is_none());
        let s = parse(&with_connection_body(
            r#" suppressUnitConversion="true""#,
            "",
        ))
        .unwrap();
        assert!(s.connections[0].suppress_unit_conversion);
        assert!(!s.connections[1].suppress_unit_conversion);
        let e = parse(&with_connection_body(
            r#" suppressUnitConversion="yes""#,
            "",
        ))
        .unwrap_err()
        .to_string();
        assert!(e.contains("suppressUnitConversion=\"yes\""), "{e}");
    }

    #[test]
    fn refuses_malformed_transformations_naming_the_connection() {
        let cases = [
            (
                r#"<ssc:LinearTransformation factor="NaN"/>"#,
                "the <ssc:LinearTransformation> of connection a.y -> b.u has factor=\"NaN\", not a finite number",
            ),
            (
                r#"<ssc:LinearTransformation/><ssc:IntegerMappingTransformation><ssc:MapEntry source="1" target="2"/></ssc:IntegerMappingTransformation>"#,
                "the <ssc:LinearTransformation> of connection a.y -> b.u is followed by a second transformation <ssc:IntegerMappingTransformation>",
            ),
            (
                r#"<ssc:IntegerMappingTransformation><ssc:MapEntry source="1" target="2"/><ssc:MapEntry source="1" target="3"/></ssc:IntegerMappingTransformation>"#,
                "of connection a.y -> b.u maps the source value 1 twice",
            ),
            (
                r#"<ssc:IntegerMappingTransformation><ssc:MapEntry source="1.5" target="2"/></ssc:IntegerMappingTransformation>"#,
                "source=\"1.5\" target=\"2\">: not 64-bit integers",
            ),
            (
                r#"<ssc:BooleanMappingTransformation><ssc:MapEntry source="yes" target="no"/></ssc:BooleanMappingTransformation>"#,
                "not Booleans",
            ),
            (
                r#"<ssc:EnumerationMappingTransformation/>"#,
                "the <ssc:EnumerationMappingTransformation> of connection a.y -> b.u has no <ssc:MapEntry>",
            ),
            (
                r#"<ssc:EnumerationMappingTransformation><ssc:MapEntry source="a"/></ssc:EnumerationMappingTransformation>"#,
                "<MapEntry> lacks the required attribute \"target\"",
            ),
            (
                r#"<x:FancyTransformation/>"#,
                "the <FancyTransformation> of connection a.y -> b.u (not an SSP 1.0 transformation) is not supported",
            ),
        ];
        for (body, expect) in cases {
            let e = parse(&with_connection_body("", body))
                .unwrap_err()
                .to_string();
            assert!(e.contains(expect), "{body}: {e}");
        }
    }

    #[test]
    fn reads_units_of_the_ssd_and_of_parameter_sets() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("p.ssv"),
            r#"<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="file">
  <ssv:Parameters>
    <ssv:Parameter name="d"><ssv:Real value="2" unit="km"/></ssv:Parameter>
    <ssv:Parameter name="e"><ssv:Real value="3" unit="ft"/></ssv:Parameter>
    <ssv:Parameter name="f"><ssv:Real value="4" unit="mi"/></ssv:Parameter>
  </ssv:Parameters>
  <ssv:Units><ssc:Unit xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" name="ft"><ssc:BaseUnit m="1" factor="0.3048"/></ssc:Unit></ssv:Units>
</ssv:ParameterSet>"#,
        )
        .unwrap();
        let ssd = SSD
            .replace(
                "<ssd:ParameterBinding>",
                r#"<ssd:ParameterBinding source="p.ssv"/><ssd:ParameterBinding>"#,
            )
            .replace(
                "<ssd:DefaultExperiment",
                r#"<ssd:Units>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
    <ssc:Unit name="km"><ssc:BaseUnit m="1" factor="1000"/></ssc:Unit>
    <ssc:Unit name="degC"><ssc:BaseUnit K="1" offset="273.15"/></ssc:Unit>
    <ssc:Unit name="bare"/>
  </ssd:Units>
  <ssd:DefaultExperiment"#,
            );
        let s = parse_ssd_text(Path::new("t.ssd"), &ssd, dir.path()).unwrap();
        assert_eq!(s.units.len(), 4);
        let deg_c = s.units[2].base_unit.unwrap();
        assert_eq!((deg_c.k, deg_c.factor, deg_c.offset), (1, 1.0, 273.15));
        assert!(s.units[3].base_unit.is_none());
        let y = &s.components[0].connectors[0];
        assert_eq!(y.unit.as_deref(), Some("m"));
        assert_eq!(y.unit_base.map(|b| (b.m, b.factor)), Some((1, 1.0)));
        let p = &s.components[0].parameters;
        assert_eq!((p[0].name.as_str(), p[0].set.as_str()), ("d", "file"));
        // km from the .ssd's units, ft from the set's own, mi from nowhere
        assert_eq!(p[0].unit_base.map(|b| b.factor), Some(1000.0));
        assert_eq!(p[1].unit_base.map(|b| b.factor), Some(0.3048));
        assert_eq!(p[2].unit.as_deref(), Some("mi"));
        assert!(p[2].unit_base.is_none());
        let bad = ssd.replace(r#"factor="1000""#, r#"factor="0""#);
        let e = parse_ssd_text(Path::new("t.ssd"), &bad, dir.path())
            .unwrap_err()
            .to_string();
        assert!(e.contains("factor=\"0\" is not a valid number"), "{e}");
    }

    #[test]
    fn refuses_what_drape_does_not_implement_by_name() {
        // Binary connectors (SSP 1.0 has them; FMI 2.0 has no such type).
        let e = parse(&SSD.replace(
            r#"<ssc:Real unit="m"/></ssd:Connector>"#,
            r#"<ssc:Binary mime-type="application/octet-stream"/></ssd:Connector>"#,
        ))
        .unwrap_err();
        assert!(matches!(e, SspError::ConnectorType { .. }), "{e}");
        assert!(
            e.to_string()
                .contains("unsupported connector type <Binary> for \"y\""),
            "{e}"
        );
        let cases = [
            (
                SSD.replace(
                    "<ssd:Elements>",
                    r#"<ssd:Elements><ssd:System name="inner"/>"#,
                ),
                "the nested <ssd:System> \"inner\" is not supported",
            ),
            (
                SSD.replace(
                    "<ssd:Connections>",
                    r#"<ssd:SignalDictionaries><ssd:SignalDictionary name="bus" source="bus.ssb"/></ssd:SignalDictionaries><ssd:Connections>"#,
                ),
                "the <ssd:SignalDictionaries> of system \"two\" (signal dictionaries are refused, not ignored",
            ),
            (
                SSD.replace(
                    "<ssd:Elements>",
                    r#"<ssd:Elements><ssd:SignalDictionaryReference name="ref" dictionary="bus"/>"#,
                ),
                "the <ssd:SignalDictionaryReference> \"ref\"",
            ),
            (
                SSD.replace(
                    "<ssd:Connections>",
                    r#"<ssd:ParameterBindings><ssd:ParameterBinding source="all.ssv"/></ssd:ParameterBindings><ssd:Connections>"#,
                ),
                "the <ssd:ParameterBindings> of system \"two\"",
            ),
            (
                SSD.replace(
                    r#"name="b" source="B.fmu""#,
                    r#"name="b" source="B.ssp" type="application/x-ssp-package""#,
                ),
                "component \"b\" of type \"application/x-ssp-package\"",
            ),
            (
                SSD.replace(
                    r#"name="b" source="B.fmu""#,
                    r#"name="b" source="B.fmu" implementation="ModelExchange""#,
                ),
                "component \"b\" with implementation=\"ModelExchange\"",
            ),
            (
                SSD.replace(
                    "<ssd:ParameterBinding>",
                    r#"<ssd:ParameterBinding type="application/x-cdf">"#,
                ),
                "a <ssd:ParameterBinding> of type \"application/x-cdf\" in component \"a\"",
            ),
            (
                SSD.replace(
                    "<ssd:ParameterBinding>",
                    r#"<ssd:ParameterBinding sourceBase="component">"#,
                ),
                "sourceBase=\"component\"> in component \"a\"",
            ),
            (
                SSD.replace(
                    "</ssd:ParameterValues>",
                    r#"</ssd:ParameterValues><ssd:ParameterMapping source="m.ssm"/>"#,
                ),
                "the <ssd:ParameterMapping> of component \"a\"",
            ),
        ];
        for (text, expect) in cases {
            let e = parse(&text).unwrap_err();
            assert!(matches!(e, SspError::Unsupported { .. }), "{e}");
            let e = e.to_string();
            assert!(e.contains(expect), "{e}");
        }
        let e = parse(&SSD.replace(
            "<ssd:Elements>",
            r#"<ssd:Connectors><ssd:Connector name="x" kind="input"/></ssd:Connectors><ssd:Elements>"#,
        ))
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("system-level connector \"x\": drape supports components' connectors only"),
            "{e}"
        );
        // Geometry and graphical elements are read as nothing, and harmless.
        let harmless = SSD
            .replace(
                "<ssd:Connections>",
                r#"<ssd:GraphicalElements><ssd:Note x1="0" y1="0" x2="1" y2="1" text="hi"/></ssd:GraphicalElements><ssd:SystemGeometry x1="0" y1="0" x2="1" y2="1"/><ssd:Connections>"#,
            )
            .replace(
                r#"<ssd:Component name="b" source="B.fmu"/>"#,
                r#"<ssd:Component name="b" source="B.fmu" type="application/x-fmu-sharedlibrary" implementation="CoSimulation"><ssd:ElementGeometry x1="0" y1="0" x2="1" y2="1"/></ssd:Component>"#,
            );
        assert_eq!(parse(&harmless).unwrap().components.len(), 2);
    }

    /// Component `a` with two inline parameter sets, `slow` and `fast`, both binding `k`.
    fn two_sets(second_name: &str) -> String {
        SSD.replace(
            "<ssd:ParameterBinding>",
            &format!(
                r#"<ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="{second_name}"><ssv:Parameters><ssv:Parameter name="k"><ssv:Real value="9"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding><ssd:ParameterBinding>"#
            ),
        )
        .replace(r#"name="p">"#, r#"name="slow">"#)
    }

    #[test]
    fn parameter_sets_are_chosen_by_name_and_an_ambiguous_binding_is_refused() {
        let p = Path::new("t.ssd");
        // Two sets of different names binding one parameter: refused, naming the sets.
        let e = parse(&two_sets("fast")).unwrap_err();
        assert!(matches!(e, SspError::ParameterInTwoSets { .. }), "{e}");
        let e = e.to_string();
        assert!(
            e.contains("parameter \"k\" is bound by parameter set \"fast\" (inline) and by parameter set \"slow\" (inline)")
                && e.contains("choose one with --parameter-set NAME (sets: fast, slow)"),
            "{e}"
        );
        // Choosing a set keeps its parameters only.
        let mut s = parse_ssd_all(p, &two_sets("fast"), Path::new(".")).unwrap();
        assert_eq!(parameter_set_names(&s), ["fast", "slow"]);
        select_parameter_set(p, &mut s, Some("fast")).unwrap();
        let a = &s.components[0];
        assert_eq!(a.parameters.len(), 1);
        assert_eq!(
            (a.parameters[0].name.as_str(), a.parameters[0].text.as_str()),
            ("k", "9")
        );
        assert_eq!(a.parameter_sets, ["fast"]);
        let mut s = parse_ssd_all(p, &two_sets("fast"), Path::new(".")).unwrap();
        select_parameter_set(p, &mut s, Some("slow")).unwrap();
        assert_eq!(s.components[0].parameters.len(), 2);
        // An unknown name lists the sets.
        let mut s = parse_ssd_all(p, &two_sets("fast"), Path::new(".")).unwrap();
        let e = select_parameter_set(p, &mut s, Some("medium"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no parameter set is named \"medium\" (parameter sets: fast, slow)"),
            "{e}"
        );
        // Twice within sets of one name: the plain duplicate error, with or without a choice.
        let e = parse(&two_sets("slow")).unwrap_err().to_string();
        assert!(e.contains("parameter \"k\" is bound more than once"), "{e}");
        let mut s = parse_ssd_all(p, &two_sets("slow"), Path::new(".")).unwrap();
        assert!(matches!(
            select_parameter_set(p, &mut s, Some("slow")),
            Err(SspError::DuplicateParameter { .. })
        ));
    }

    fn write_ssp(path: &Path, entries: &[(&str, &str)]) {
        use std::io::Write;
        let mut w = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
        for (name, text) in entries {
            w.start_file(*name, zip::write::SimpleFileOptions::default())
                .unwrap();
            w.write_all(text.as_bytes()).unwrap();
        }
        w.finish().unwrap();
    }

    #[test]
    fn an_archive_s_ssd_is_chosen_by_file_or_system_name() {
        let dir = tempfile::tempdir().unwrap();
        let ssp = dir.path().join("x.ssp");
        let variant = SSD.replace(
            r#"version="1.0" name="two""#,
            r#"version="1.0" name="Variant B""#,
        );
        write_ssp(
            &ssp,
            &[
                ("SystemStructure.ssd", SSD),
                ("VarB.ssd", &variant),
                ("resources/r.txt", ""),
            ],
        );
        let f = open(&ssp).unwrap();
        assert_eq!(f.ssd_files, ["SystemStructure.ssd", "VarB.ssd"]);
        assert_eq!(
            (f.ssd.as_str(), f.spec.name.as_str()),
            ("SystemStructure.ssd", "two")
        );
        for name in ["VarB", "VarB.ssd", "Variant B"] {
            let f = open_with(
                &ssp,
                &OpenOptions {
                    ssd: Some(name.into()),
                    ..OpenOptions::default()
                },
            )
            .unwrap();
            assert_eq!(
                (f.ssd.as_str(), f.spec.name.as_str()),
                ("VarB.ssd", "Variant B")
            );
        }
        let e = open_all(&ssp, Some("VarC")).unwrap_err().to_string();
        assert!(
            e.contains("no system structure \"VarC\" in the archive (its .ssd files: SystemStructure.ssd, VarB.ssd)"),
            "{e}"
        );
        // Messages from a variant name it inside the archive.
        write_ssp(
            &ssp,
            &[("SystemStructure.ssd", SSD), ("Bad.ssd", "<ssd:Foo/>")],
        );
        let e = open_all(&ssp, Some("Bad")).unwrap_err().to_string();
        assert!(e.contains("x.ssp:Bad.ssd: root element is <Foo>"), "{e}");
        // A bare .ssd has no variants to choose from.
        let bare = dir.path().join("t.ssd");
        std::fs::write(&bare, SSD).unwrap();
        assert!(matches!(
            open_all(&bare, Some("t")),
            Err(SspError::SsdOfBareFile { .. })
        ));
        assert!(open_all(&bare, None).unwrap().ssd_files.is_empty());
    }
}
