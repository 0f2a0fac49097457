//! FMI 3.0 arrays in a run: `--set c.a="1 2 3"` sets a whole array (values separated by
//! spaces or commas), sizing it through its structural parameter when the run does not set
//! that parameter; the run's structural parameter values size each component's model
//! ([`ModelInfo::sized`]); `--columns c.a` selects every element.

use super::{ConfigError, RunConfig, System};
use crate::arrays::Extent;
use crate::slave::{ModelInfo, Value, ValueRef, Variable};
use std::borrow::Cow;

/// One binding: (component index, variable, value, origin).
pub(super) type Binding = (usize, Variable, Value, String);

/// The values of an array's `--set` text: separated by commas or whitespace.
pub(super) fn array_values(text: &str) -> Vec<&str> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .collect()
}

impl System {
    /// The structural parameter values of one component's bindings.
    pub(super) fn structural_of(bindings: &[Binding], ci: usize) -> Vec<(ValueRef, u64)> {
        bindings
            .iter()
            .filter(|b| b.0 == ci && b.1.structural)
            .filter_map(|b| match b.2 {
                Value::Integer(i) => Some((b.1.vr, u64::try_from(i).ok()?)),
                _ => None,
            })
            .collect()
    }

    /// The component and variable a `component.variable` text names (the longest component
    /// name that prefixes it: variable names contain dots).
    pub(super) fn split_name<'a>(&self, name: &'a str) -> Option<(usize, &'a str)> {
        self.components
            .iter()
            .enumerate()
            .filter_map(|(ci, c)| {
                let rest = name.strip_prefix(c.name.as_str())?.strip_prefix('.')?;
                Some((ci, rest))
            })
            .min_by_key(|(_, rest)| rest.len())
    }

    /// Each component's model as a run with these bindings sizes it (borrowed when it has
    /// no arrays).
    pub(super) fn sized_infos(
        &self,
        bindings: &[Binding],
    ) -> Result<Vec<Cow<'_, ModelInfo>>, ConfigError> {
        self.components
            .iter()
            .enumerate()
            .map(|(ci, c)| {
                let info = c.fmu.info();
                if info.arrays.is_empty() {
                    return Ok(Cow::Borrowed(info));
                }
                info.sized(&Self::structural_of(bindings, ci))
                    .map(Cow::Owned)
                    .map_err(|e| ConfigError::ArraySize {
                        component: c.name.clone(),
                        detail: e.to_string(),
                    })
            })
            .collect()
    }

    /// The structural parameters a run sets, by the system file, `--set`, or the length of
    /// an array's `--set` (when nothing else sets the parameter its one dimension names).
    pub(super) fn structural_bindings(
        &self,
        config: &RunConfig,
    ) -> Result<Vec<Binding>, ConfigError> {
        let mut out: Vec<Binding> = Vec::new();
        let put = |out: &mut Vec<Binding>, b: Binding| match out
            .iter_mut()
            .find(|e| e.0 == b.0 && e.1.vr == b.1.vr)
        {
            Some(e) => *e = b,
            None => out.push(b),
        };
        for c in &self.components {
            for p in &c.parameters {
                if c.fmu.info().variable(&p.name).is_some_and(|v| v.structural) {
                    put(&mut out, self.binding_value(c.fmu.info(), c, p)?);
                }
            }
        }
        for (name, text) in &config.overrides {
            let Some((ci, var)) = self.split_name(name) else {
                continue;
            };
            let info = self.components[ci].fmu.info();
            if info.variable(var).is_some_and(|v| v.structural) {
                let origin = format!("--set {name}={text}");
                let comp = &self.components[ci].name;
                let (ci, v, value) = self.resolve_value_in(info, comp, var, text, &origin, None)?;
                put(&mut out, (ci, v, value, "--set".into()));
            }
        }
        for (name, text) in &config.overrides {
            let Some((ci, var)) = self.split_name(name) else {
                continue;
            };
            let info = self.components[ci].fmu.info();
            let Some(a) = info.array(var) else {
                continue;
            };
            let [Extent::Variable(p)] = a.dims[..] else {
                continue;
            };
            let Some(param) = info.variables.iter().find(|v| v.vr == p && v.structural) else {
                continue;
            };
            let given = array_values(text).len();
            let comp = &self.components[ci].name;
            match out.iter().find(|b| b.0 == ci && b.1.vr == p) {
                Some(b) if b.2 != Value::Integer(given as i64) => {
                    return Err(ConfigError::ArrayLength {
                        origin: format!("--set {name}"),
                        array: format!("{comp}.{var}"),
                        given,
                        expected: b.2.to_string(),
                        why: format!(
                            "sized by {comp}.{} = {} ({}); give as many values or set {comp}.{} to {given}",
                            param.name, b.2, b.3, param.name
                        ),
                    });
                }
                Some(_) => {}
                None => {
                    // A length equal to the start needs no Configuration Mode (an FMU may
                    // not offer one, or mishandle it): only a different one is set.
                    let n = Value::Integer(i64::try_from(given).unwrap_or(i64::MAX));
                    if param.start.as_ref() != Some(&n) {
                        let origin = format!("inferred from --set {name}");
                        put(&mut out, (ci, param.clone(), n, origin));
                    }
                }
            }
        }
        Ok(out)
    }

    /// The element bindings of an array's `--set` (checked against its size in this run).
    pub(super) fn array_bindings(
        &self,
        info: &ModelInfo,
        ci: usize,
        var: &str,
        text: &str,
    ) -> Result<Vec<Binding>, ConfigError> {
        let comp = &self.components[ci].name;
        let origin = format!("--set {comp}.{var}={text}");
        let Some(a) = info.array(var) else {
            return Ok(Vec::new());
        };
        let values = array_values(text);
        if values.len() != a.len() {
            return Err(ConfigError::ArrayLength {
                origin: format!("--set {comp}.{var}"),
                array: format!("{comp}.{var}"),
                given: values.len(),
                expected: a.len().to_string(),
                why: format!("its dimensions {} in this run", a.dims_text(info)),
            });
        }
        let mut out = Vec::with_capacity(values.len());
        for (k, t) in values.iter().enumerate() {
            let element = a.element_name(k);
            let (ci, v, value) = self.resolve_value_in(info, comp, &element, t, &origin, None)?;
            out.push((ci, v, value, "--set".into()));
        }
        Ok(out)
    }

    /// `columns` with every array named replaced by its elements.
    pub(super) fn expand_columns(
        &self,
        columns: &[String],
        infos: &[Cow<'_, ModelInfo>],
    ) -> Vec<String> {
        let mut out = Vec::with_capacity(columns.len());
        for name in columns {
            match self
                .split_name(name)
                .and_then(|(ci, var)| Some((ci, infos[ci].array(var)?)))
            {
                Some((ci, a)) => out.extend(
                    (0..a.len())
                        .map(|k| format!("{}.{}", self.components[ci].name, a.element_name(k))),
                ),
                None => out.push(name.clone()),
            }
        }
        out
    }

    /// The columns a run of `config` records, arrays named in `--columns` replaced by
    /// their elements (`c.a[1]`, `c.a[2]`, …).
    pub fn columns(&self, config: &RunConfig) -> Result<Vec<String>, ConfigError> {
        if config.columns.is_empty() {
            return Ok(Vec::new());
        }
        let bindings = self.bindings(config)?;
        let infos = self.sized_infos(&bindings)?;
        Ok(self.expand_columns(&config.columns, &infos))
    }
}
