//! The suite file (TOML, `docs/regression.md`): `[defaults]` for every case, then one
//! `[[case]]` table per case. Unknown keys, wrong types, a case without a system or
//! baseline, duplicate names, negative times and steps are errors naming the case and the
//! field.
//!
//! Baselines are the only files a suite makes drape write (`--update`), so each must stay
//! inside the suite's folder: a relative path without `..`, not the suite file, not shared
//! by two cases ([`Suite::parse`]), and once resolved on disk (symbolic links followed)
//! still inside the folder and a regular file if it exists ([`Suite::check_paths`]).
//! Systems and FMU directories are only read and may be anywhere.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use serde::Deserialize;

use super::error::RegressError;
use crate::compare::{Spec, Tolerance};

/// What to do when the baseline was made by other FMU binaries (SHA-256 of the `.fmu`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum BinaryChange {
    /// The case fails as "binary changed" (its comparison is still shown).
    #[default]
    Fail,
    /// The case is compared and passes or fails on its values; the change is reported.
    Warn,
}

/// Tolerance fields, all optional so that each level overrides only what it names.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TolFields {
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    /// Relative tube size (csv-compare's `tolerance`); selects tube mode.
    pub tube: Option<f64>,
    /// Tube half-width in s (instead of `tube` times the time span).
    pub tube_width: Option<f64>,
    /// `true`: point-wise even if an outer level set `tube`.
    pub pointwise: Option<bool>,
}

impl TolFields {
    fn apply(&self, mut t: Tolerance) -> Tolerance {
        if let Some(v) = self.rtol {
            t.rtol = v;
        }
        if let Some(v) = self.atol {
            t.atol = v;
        }
        if self.tube.is_some() {
            t.tube = self.tube;
        }
        if self.tube_width.is_some() {
            t.tube_width = self.tube_width;
        }
        if self.pointwise == Some(true) {
            t.tube = None;
            t.tube_width = None;
        }
        t
    }
}

#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Defaults {
    pub stop_time: Option<f64>,
    pub step: Option<f64>,
    #[serde(flatten)]
    pub tol: TolFields,
    /// Per-column tolerances for every case.
    #[serde(default)]
    pub tolerances: BTreeMap<String, TolFields>,
    #[serde(default)]
    pub binary_change: BinaryChange,
    /// Seconds before a case's worker is killed (default 600).
    pub timeout: Option<f64>,
    /// Extra FMU directories (relative to the suite file).
    #[serde(default)]
    pub fmu_dirs: Vec<PathBuf>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    pub name: String,
    /// System file (.ssp, .ssd) or FMU, relative to the suite file.
    pub system: Option<PathBuf>,
    /// A single FMU (the same as `system = "….fmu"`).
    pub fmu: Option<PathBuf>,
    /// `component.variable=value`, as `drape run --set`.
    #[serde(default)]
    pub set: Vec<String>,
    pub stop_time: Option<f64>,
    pub step: Option<f64>,
    /// Jacobi instead of Gauss-Seidel.
    #[serde(default)]
    pub jacobi: bool,
    /// Recorded and compared columns (empty: all outputs).
    #[serde(default)]
    pub columns: Vec<String>,
    /// Baseline CSV, relative to the suite file.
    pub baseline: PathBuf,
    #[serde(flatten)]
    pub tol: TolFields,
    #[serde(default)]
    pub tolerances: BTreeMap<String, TolFields>,
    pub binary_change: Option<BinaryChange>,
    pub timeout: Option<f64>,
}

/// One case, resolved against the suite's defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub name: String,
    /// As written in the suite (relative to [`Suite::dir`], where the workers run).
    pub system: PathBuf,
    pub set: Vec<String>,
    pub stop_time: Option<f64>,
    pub step: Option<f64>,
    pub jacobi: bool,
    pub columns: Vec<String>,
    pub baseline: PathBuf,
    pub spec: Spec,
    pub binary_change: BinaryChange,
    pub timeout: f64,
}

/// The largest suite file read.
pub const MAX_SUITE_BYTES: u64 = 16 << 20;

/// `p` without `.` components, or why it cannot name a file inside the suite's folder.
fn inside_relative(p: &Path) -> Result<PathBuf, String> {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::Normal(x) => out.push(x),
            Component::CurDir => {}
            Component::ParentDir => {
                return Err(format!(
                    "{} contains `..`: baselines must stay inside the suite's folder",
                    p.display()
                ))
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(format!(
                "{} is absolute: baselines are relative to the suite's folder and stay inside it",
                p.display()
            ))
            }
        }
    }
    if out.as_os_str().is_empty() {
        return Err(format!("{:?} names no file", p.display().to_string()));
    }
    Ok(out)
}

/// `p` with its longest existing ancestor resolved (symbolic links followed), the rest
/// appended: where a write to `p` would land. `None` if nothing of it exists.
pub fn resolve_existing(p: &Path) -> Option<PathBuf> {
    let mut head = p.to_path_buf();
    let mut tail: Vec<std::ffi::OsString> = Vec::new();
    loop {
        if let Ok(c) = std::fs::canonicalize(&head) {
            let mut out = c;
            for t in tail.iter().rev() {
                out.push(t);
            }
            return Some(out);
        }
        let name = head.file_name()?.to_os_string();
        tail.push(name);
        if !head.pop() {
            return None;
        }
        if head.as_os_str().is_empty() {
            head = PathBuf::from(".");
        }
    }
}

impl Case {
    /// The `drape run` arguments of this case (without `-o`).
    pub fn run_args(&self, fmu_dirs: &[PathBuf]) -> Vec<String> {
        let mut a = vec!["run".to_string(), self.system.display().to_string()];
        for s in &self.set {
            a.push("--set".into());
            a.push(s.clone());
        }
        if let Some(t) = self.stop_time {
            a.push("--stop-time".into());
            a.push(t.to_string());
        }
        if let Some(h) = self.step {
            a.push("--step".into());
            a.push(h.to_string());
        }
        if self.jacobi {
            a.push("--jacobi".into());
        }
        if !self.columns.is_empty() {
            a.push("--columns".into());
            a.push(self.columns.join(","));
        }
        for d in fmu_dirs {
            a.push("--fmu-dir".into());
            a.push(d.display().to_string());
        }
        a
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    pub path: PathBuf,
    /// The suite file's directory: paths in it are relative to this.
    pub dir: PathBuf,
    pub name: String,
    pub fmu_dirs: Vec<PathBuf>,
    pub cases: Vec<Case>,
}

/// A case's name for messages before it is known to be valid.
fn case_label(v: &toml::Value, k: usize) -> String {
    match v.get("name").and_then(toml::Value::as_str) {
        Some(n) => format!("case {n:?}"),
        None => format!("case #{}", k + 1),
    }
}

/// serde's "invalid type" message does not say which field; re-reading the case as text
/// gives the error's position, hence the key on that line.
fn with_field<T: serde::de::DeserializeOwned>(v: &toml::Value, e: toml::de::Error) -> String {
    let msg = e.message().to_string();
    if msg.contains('`') {
        return msg;
    }
    let text = toml::to_string(v).unwrap_or_default();
    let key = toml::from_str::<T>(&text)
        .err()
        .and_then(|e2| e2.span())
        .and_then(|span| {
            let start = text[..span.start.min(text.len())]
                .rfind('\n')
                .map_or(0, |i| i + 1);
            let line = text[start..].lines().next()?;
            let (k, _) = line.split_once('=')?;
            Some(k.trim().trim_matches('"').to_string())
        });
    match key {
        Some(k) if !k.is_empty() => format!("field `{k}`: {msg}"),
        _ => msg,
    }
}

impl Suite {
    /// Reads (bounded: a FIFO or device is refused before it is opened), parses and
    /// [`check_paths`](Self::check_paths).
    pub fn load(path: &Path) -> Result<Suite, RegressError> {
        let text = crate::output::read_text_bounded(path, MAX_SUITE_BYTES, "a regress suite")?;
        let mut s = Self::parse(path, &text)?;
        s.check_paths()?;
        Ok(s)
    }

    /// Makes [`dir`](Self::dir) and [`path`](Self::path) absolute (symbolic links resolved)
    /// and checks every baseline on disk: where it resolves to (links followed) must be
    /// inside the suite's folder and not the suite file, no two cases may reach the same
    /// file, and an existing one must be a regular file (not a FIFO, device or folder). Run
    /// by [`load`](Self::load) and again by [`super::run`].
    pub fn check_paths(&mut self) -> Result<(), RegressError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| RegressError::Io { path, source }
        };
        let dir = std::fs::canonicalize(&self.dir).map_err(io(&self.dir))?;
        let path = match self.path.file_name() {
            Some(f) => dir.join(f),
            None => self.path.clone(),
        };
        let file = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        let mut seen: Vec<(PathBuf, String)> = Vec::new();
        for c in &self.cases {
            let bad = |message: String| RegressError::Suite {
                path: self.path.clone(),
                what: format!("case {:?}", c.name),
                message: format!("field `baseline`: {message}"),
            };
            let target = dir.join(&c.baseline);
            let Some(real) = resolve_existing(&target) else {
                return Err(bad(format!("{} cannot be resolved", target.display())));
            };
            if !real.starts_with(&dir) {
                return Err(bad(format!(
                    "{} resolves to {}, outside the suite's folder {} (a symbolic link on the way?)",
                    c.baseline.display(),
                    real.display(),
                    dir.display()
                )));
            }
            if real == file {
                return Err(bad(format!(
                    "{} is the suite file itself",
                    c.baseline.display()
                )));
            }
            if let Some((_, other)) = seen.iter().find(|(p, _)| *p == real) {
                return Err(bad(format!(
                    "{} is the same file as the baseline of case {other:?}",
                    c.baseline.display()
                )));
            }
            if let Ok(m) = std::fs::metadata(&target) {
                if !m.is_file() {
                    return Err(bad(format!(
                        "{} is not a regular file (a folder, FIFO or device)",
                        target.display()
                    )));
                }
            }
            seen.push((real, c.name.clone()));
        }
        self.dir = dir;
        self.path = path;
        Ok(())
    }

    /// Parses suite text (`path` locates relative paths and names the file in messages).
    pub fn parse(path: &Path, text: &str) -> Result<Suite, RegressError> {
        let bad = |what: String, message: String| RegressError::Suite {
            path: path.to_path_buf(),
            what,
            message,
        };
        let mut root: toml::Table =
            toml::from_str(text).map_err(|e| bad("file".into(), e.to_string()))?;
        let defaults: Defaults = match root.remove("defaults") {
            Some(v) => v.clone().try_into().map_err(|e: toml::de::Error| {
                bad("[defaults]".into(), with_field::<Defaults>(&v, e))
            })?,
            None => Defaults::default(),
        };
        let name = match root.remove("name") {
            None => path
                .file_stem()
                .map_or("suite".into(), |s| s.to_string_lossy().into_owned()),
            Some(toml::Value::String(s)) => s,
            Some(v) => {
                return Err(bad(
                    "name".into(),
                    format!("expected a string, found {}", v.type_str()),
                ))
            }
        };
        let cases_v = match root.remove("case") {
            Some(toml::Value::Array(a)) => a,
            Some(v) => {
                return Err(bad(
                    "case".into(),
                    format!("expected [[case]] tables, found {}", v.type_str()),
                ))
            }
            None => return Err(bad("case".into(), "no [[case]] in the suite".into())),
        };
        if let Some(k) = root.keys().next() {
            return Err(bad(
                format!("key {k:?}"),
                "unknown top-level key (expected name, [defaults], [[case]])".into(),
            ));
        }
        let dir = path.parent().map_or(PathBuf::from("."), Path::to_path_buf);
        let dir = if dir.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            dir
        };
        let mut cases: Vec<Case> = Vec::new();
        for (k, v) in cases_v.into_iter().enumerate() {
            let label = case_label(&v, k);
            let c: CaseFile = v
                .clone()
                .try_into()
                .map_err(|e: toml::de::Error| bad(label.clone(), with_field::<CaseFile>(&v, e)))?;
            if c.name.is_empty()
                || !c
                    .name
                    .chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || "._-".contains(ch))
                || c.name.starts_with('.')
            {
                return Err(bad(
                    label,
                    "field `name`: use letters, digits, '.', '_' and '-' (it names the case's files)"
                        .into(),
                ));
            }
            if let Some(j) = cases.iter().position(|x| x.name == c.name) {
                return Err(bad(
                    label,
                    format!(
                        "duplicate case name (field `name`: cases #{} and #{})",
                        j + 1,
                        k + 1
                    ),
                ));
            }
            let system = match (c.system, c.fmu) {
                (Some(s), None) | (None, Some(s)) => s,
                (Some(_), Some(_)) => {
                    return Err(bad(label, "give `system` or `fmu`, not both".into()))
                }
                (None, None) => {
                    return Err(bad(
                        label,
                        "missing field `system` (a .ssp/.ssd/.fmu) or `fmu`".into(),
                    ))
                }
            };
            for s in &c.set {
                crate::RunConfig::parse_set(s)
                    .map_err(|e| bad(label.clone(), format!("field `set`: {e}")))?;
            }
            let mut default = defaults.tol.apply(Tolerance::default());
            default = c.tol.apply(default);
            let mut per: BTreeMap<String, Tolerance> = BTreeMap::new();
            for (col, f) in defaults.tolerances.iter().chain(c.tolerances.iter()) {
                let base = per.get(col).copied().unwrap_or(default);
                per.insert(col.clone(), f.apply(base));
            }
            let spec = Spec {
                columns: c.columns.clone(),
                default,
                per_column: per.into_iter().collect(),
                allow_partial: false,
            };
            spec.default
                .check("*")
                .map_err(|e| bad(label.clone(), e.to_string()))?;
            for (col, t) in &spec.per_column {
                t.check(col)
                    .map_err(|e| bad(label.clone(), format!("field `tolerances`: {e}")))?;
            }
            let stop_time = c.stop_time.or(defaults.stop_time);
            if let Some(t) = stop_time.filter(|t| !(t.is_finite() && *t >= 0.0)) {
                return Err(bad(
                    label,
                    format!("field `stop_time` = {t} must be a finite time >= 0 s"),
                ));
            }
            let step = c.step.or(defaults.step);
            if let Some(h) = step.filter(|h| !(h.is_finite() && *h > 0.0)) {
                return Err(bad(
                    label,
                    format!("field `step` = {h} must be a finite step > 0 s"),
                ));
            }
            let baseline = inside_relative(&c.baseline)
                .map_err(|m| bad(label.clone(), format!("field `baseline`: {m}")))?;
            if path.file_name().is_some_and(|f| baseline.as_os_str() == f) {
                return Err(bad(
                    label,
                    format!(
                        "field `baseline`: {} is the suite file itself",
                        c.baseline.display()
                    ),
                ));
            }
            if let Some(other) = cases.iter().find(|x| x.baseline == baseline) {
                return Err(bad(
                    label,
                    format!(
                        "field `baseline`: {} is also the baseline of case {:?} (each case needs its own: --update would overwrite one with the other)",
                        c.baseline.display(),
                        other.name
                    ),
                ));
            }
            let timeout = c.timeout.or(defaults.timeout).unwrap_or(600.0);
            if !(timeout > 0.0 && timeout.is_finite()) {
                return Err(bad(
                    label,
                    format!("field `timeout` = {timeout} must be > 0"),
                ));
            }
            cases.push(Case {
                name: c.name,
                system,
                set: c.set,
                stop_time,
                step,
                jacobi: c.jacobi,
                columns: c.columns,
                baseline,
                spec,
                binary_change: c.binary_change.unwrap_or(defaults.binary_change),
                timeout,
            });
        }
        Ok(Suite {
            path: path.to_path_buf(),
            dir,
            name,
            fmu_dirs: defaults.fmu_dirs,
            cases,
        })
    }
}

/// `*` (any run) and `?` (one character) wildcards; a pattern without them matches as a
/// substring.
pub fn matches(pattern: &str, name: &str) -> bool {
    if !pattern.contains(['*', '?']) {
        return name.contains(pattern);
    }
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    // Classic greedy wildcard match with backtracking to the last `*`.
    let (mut i, mut j, mut star, mut mark) = (0, 0, None, 0);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    while i < p.len() && p[i] == '*' {
        i += 1;
    }
    i == p.len()
}
