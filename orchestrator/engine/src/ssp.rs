//! SSP 1.0 system files: a `.ssp` archive (zip with `SystemStructure.ssd`) or a bare `.ssd`.
//!
//! What is read (namespace prefixes are ignored; elements are matched by local name):
//! * `ssd:System/ssd:Elements/ssd:Component`: `name`, `source` (the FMU, relative to the
//!   `.ssd`), its `ssd:Connectors` (name, kind, `ssc:Real|Integer|Boolean|String|Enumeration`
//!   with an optional `unit`), its `ssd:ParameterBindings` (inline `ssd:ParameterValues` with
//!   an `ssv:ParameterSet`, or `source="file.ssv"` relative to the `.ssd`; an optional
//!   `prefix` is stripped from parameter names), and the libcosim step-size annotation
//!   `<ssc:Annotation type="com.opensimulationplatform"><osp:StepSizeHint value="1.0"/>`.
//! * `ssd:System/ssd:Connections/ssd:Connection`: `startElement`, `startConnector`,
//!   `endElement`, `endConnector`. A connection carrying
//!   `<ssd:Annotations><ssc:Annotation type="com.drape.delay"/></ssd:Annotations>` is
//!   **delayed**: its input sees the value the source had at the end of the previous tick,
//!   and the connection is left out of the ordering graph (it breaks algebraic cycles).
//! * `ssd:DefaultExperiment` `startTime`/`stopTime`, and the libcosim base step
//!   `<osp:FixedStepAlgorithm baseStepSize="0.1"/>` in its `com.opensimulationplatform` annotation.
//!
//! System-level connectors are not supported (the shipped system has none) and are an error.

use crate::slave::VarType;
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

/// One connector declared on a component.
#[derive(Debug, Clone, PartialEq)]
pub struct ConnectorSpec {
    pub name: String,
    /// `input`, `output`, `parameter`, `calculatedParameter`, … as written.
    pub kind: String,
    pub ty: Option<VarType>,
    pub unit: Option<String>,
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
}

/// `component.variable`.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Endpoint {
    pub component: String,
    pub variable: String,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}.{}", self.component, self.variable)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct ConnectionSpec {
    pub from: Endpoint,
    pub to: Endpoint,
    pub delayed: bool,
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

/// Reads the parameters of an `ssv:ParameterSet` element.
fn parameter_set(
    path: &Path,
    component: &str,
    set: &Node,
    prefix: &str,
    origin: &str,
    out: &mut Vec<ParameterSpec>,
) -> Result<(), SspError> {
    for params in set.children_named("Parameters") {
        for p in params.children_named("Parameter") {
            let name = required(path, p, "name")?;
            let Some(name) = name.strip_prefix(prefix) else {
                continue;
            };
            let Some(v) = p.children.iter().find(|c| c.name != "Annotations") else {
                continue;
            };
            let ty = type_of(&v.name).ok_or_else(|| SspError::ParameterType {
                path: path.to_owned(),
                component: component.into(),
                name: name.into(),
                found: v.name.clone(),
            })?;
            let text = required(path, v, "value")?;
            out.push(ParameterSpec {
                name: name.into(),
                ty,
                text: text.into(),
                origin: origin.into(),
            });
        }
    }
    Ok(())
}

/// Parses a bare `.ssd` file.
pub fn parse_ssd(path: &Path) -> Result<SystemSpec, SspError> {
    let text = read_limited(path)?;
    let base_dir = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    parse_ssd_text(path, &text, &base_dir)
}

/// Parses `.ssd` text; `path` is used in messages, `base_dir` resolves `.ssv` sources.
pub fn parse_ssd_text(path: &Path, text: &str, base_dir: &Path) -> Result<SystemSpec, SspError> {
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
        ..SystemSpec::default()
    };
    if let Some(conns) = system.child("Connectors") {
        if let Some(c) = conns.children_named("Connector").next() {
            return Err(SspError::SystemConnector {
                path: path.to_owned(),
                name: c.attr("name").unwrap_or("?").into(),
            });
        }
    }
    let mut seen = HashMap::new();
    refuse_unsupported(path, system)?;
    if let Some(elements) = system.child("Elements") {
        for c in elements.children_named("Component") {
            let name = required(path, c, "name")?.to_string();
            if seen.insert(name.clone(), ()).is_some() {
                return Err(SspError::DuplicateComponent {
                    path: path.to_owned(),
                    name,
                });
            }
            let source = required(path, c, "source")?.to_string();
            let mut comp = ComponentSpec {
                name: name.clone(),
                source,
                step_size_hint: None,
                connectors: Vec::new(),
                parameters: Vec::new(),
            };
            for conns in c.children_named("Connectors") {
                for k in conns.children_named("Connector") {
                    let cname = required(path, k, "name")?.to_string();
                    let kind = required(path, k, "kind")?.to_string();
                    let (ty, unit) = match k
                        .children
                        .iter()
                        .find(|n| n.name != "Annotations" && n.name != "ConnectorGeometry")
                    {
                        Some(t) => (
                            Some(type_of(&t.name).ok_or_else(|| SspError::ConnectorType {
                                path: path.to_owned(),
                                component: name.clone(),
                                name: cname.clone(),
                                found: t.name.clone(),
                            })?),
                            t.attr("unit").map(str::to_owned),
                        ),
                        None => (None, None),
                    };
                    comp.connectors.push(ConnectorSpec {
                        name: cname,
                        kind,
                        ty,
                        unit,
                    });
                }
            }
            for pbs in c.children_named("ParameterBindings") {
                for pb in pbs.children_named("ParameterBinding") {
                    let prefix = pb.attr("prefix").unwrap_or("");
                    if let Some(src) = pb.attr("source") {
                        let ssv_path = base_dir.join(src);
                        let ssv_text = read_limited(&ssv_path)?;
                        let ssv = parse_tree(&ssv_path, &ssv_text)?;
                        parameter_set(&ssv_path, &name, &ssv, prefix, src, &mut comp.parameters)?;
                    }
                    for pv in pb.children_named("ParameterValues") {
                        for set in pv.children_named("ParameterSet") {
                            parameter_set(
                                path,
                                &name,
                                set,
                                prefix,
                                "inline",
                                &mut comp.parameters,
                            )?;
                        }
                    }
                }
            }
            refuse_duplicate_parameters(path, &comp)?;
            for a in annotations(c) {
                if a.attr("type") == Some(OSP_ANNOTATION) {
                    if let Some(h) = a.child("StepSizeHint") {
                        comp.step_size_hint = number(path, h, "value")?;
                    }
                }
            }
            spec.components.push(comp);
        }
    }
    if let Some(conns) = system.child("Connections") {
        for c in conns.children_named("Connection") {
            let delayed = annotations(c).any(|a| a.attr("type") == Some(DELAY_ANNOTATION));
            spec.connections.push(ConnectionSpec {
                from: Endpoint {
                    component: required(path, c, "startElement")?.into(),
                    variable: required(path, c, "startConnector")?.into(),
                },
                to: Endpoint {
                    component: required(path, c, "endElement")?.into(),
                    variable: required(path, c, "endConnector")?.into(),
                },
                delayed,
            });
        }
    }
    if let Some(de) = root.child("DefaultExperiment") {
        spec.start_time = number(path, de, "startTime")?;
        spec.stop_time = number(path, de, "stopTime")?;
        for a in annotations(de) {
            if a.attr("type") == Some(OSP_ANNOTATION) {
                let fixed = a
                    .child("Algorithm")
                    .and_then(|al| al.child("FixedStepAlgorithm"))
                    .or_else(|| a.child("FixedStepAlgorithm"));
                if let Some(f) = fixed {
                    spec.base_step = number(path, f, "baseStepSize")?;
                }
            }
        }
    }
    Ok(spec)
}

/// Refuses what the SSP standard allows but drape does not implement, instead of ignoring
/// it: nested systems and other elements than components, connection transformations
/// (`LinearTransformation`, the mapping transformations) and parameter mappings.
fn refuse_unsupported(path: &Path, system: &Node) -> Result<(), SspError> {
    let unsupported = |what: String| {
        Err(SspError::Unsupported {
            path: path.to_owned(),
            what,
        })
    };
    for e in system
        .children_named("Elements")
        .flat_map(|e| e.children.iter())
    {
        match e.name.as_str() {
            "Component" => {
                for pb in e
                    .children_named("ParameterBindings")
                    .flat_map(|p| p.children_named("ParameterBinding"))
                {
                    if pb.child("ParameterMapping").is_some() {
                        return unsupported(format!(
                            "the <ssd:ParameterMapping> of component {:?}",
                            e.attr("name").unwrap_or("?")
                        ));
                    }
                }
            }
            "System" => {
                return unsupported(format!(
                    "the nested <ssd:System> {:?}",
                    e.attr("name").unwrap_or("?")
                ))
            }
            other => return unsupported(format!("the element <ssd:{other}>")),
        }
    }
    for c in system
        .children_named("Connections")
        .flat_map(|c| c.children_named("Connection"))
    {
        if let Some(t) = c
            .children
            .iter()
            .find(|n| n.name.ends_with("Transformation"))
        {
            return unsupported(format!(
                "the <ssc:{}> of connection {}.{} -> {}.{}",
                t.name,
                c.attr("startElement").unwrap_or("?"),
                c.attr("startConnector").unwrap_or("?"),
                c.attr("endElement").unwrap_or("?"),
                c.attr("endConnector").unwrap_or("?")
            ));
        }
    }
    Ok(())
}

/// A parameter bound twice in one component would silently take the last value.
fn refuse_duplicate_parameters(path: &Path, comp: &ComponentSpec) -> Result<(), SspError> {
    let mut first: HashMap<&str, &str> = HashMap::new();
    for p in &comp.parameters {
        if let Some(prev) = first.insert(&p.name, &p.origin) {
            return Err(SspError::DuplicateParameter {
                path: path.to_owned(),
                component: comp.name.clone(),
                name: p.name.clone(),
                first: prev.to_string(),
                second: p.origin.clone(),
            });
        }
    }
    Ok(())
}

/// A system file opened from disk: the spec, plus the temporary directory of an unpacked
/// `.ssp` (kept alive as long as this value).
#[derive(Debug)]
pub struct SystemFile {
    pub spec: SystemSpec,
    pub path: PathBuf,
    /// SHA-256 of the file as given (the `.ssp` archive or the `.ssd`), hex.
    pub sha256: String,
    _unpacked: Option<tempfile::TempDir>,
}

/// Opens a `.ssp` archive or a bare `.ssd`.
pub fn open(path: &Path) -> Result<SystemFile, SspError> {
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
        let ssd = dir.path().join("SystemStructure.ssd");
        if !ssd.is_file() {
            return Err(SspError::NoSystemStructure {
                path: path.to_owned(),
            });
        }
        let text = read_limited(&ssd)?;
        let spec = parse_ssd_text(path, &text, dir.path())?;
        Ok(SystemFile {
            spec,
            path: path.to_owned(),
            sha256,
            _unpacked: Some(dir),
        })
    } else {
        Ok(SystemFile {
            spec: parse_ssd(path)?,
            path: path.to_owned(),
            sha256,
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

    #[test]
    fn refuses_transformations_nested_systems_and_parameters_bound_twice() {
        let p = Path::new("t.ssd");
        let cases = [
            (
                SSD.replace(
                    r#"endConnector="u"/>"#,
                    r#"endConnector="u"><ssc:LinearTransformation factor="NaN"/></ssd:Connection>"#,
                ),
                "the <ssc:LinearTransformation> of connection a.y -> b.u is not supported",
            ),
            (
                SSD.replace(
                    "<ssd:Elements>",
                    r#"<ssd:Elements><ssd:System name="inner"/>"#,
                ),
                "the nested <ssd:System> \"inner\" is not supported",
            ),
        ];
        for (text, expect) in cases {
            let e = parse_ssd_text(p, &text, Path::new("."))
                .unwrap_err()
                .to_string();
            assert!(e.contains(expect), "{e}");
        }
        // The same parameter twice in one component's bindings.
        let twice = SSD.replace(
            "<ssd:ParameterBinding>",
            r#"<ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="x"><ssv:Parameters><ssv:Parameter name="k"><ssv:Real value="1"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding><ssd:ParameterBinding>"#,
        );
        let e = parse_ssd_text(p, &twice, Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.contains("parameter \"k\" is bound more than once"), "{e}");
    }
}
