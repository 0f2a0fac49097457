//! FMI 3.0 arrays as the master sees them: one scalar variable per element, named
//! `a[1]` … `a[n]` (1-based, row-major; `a[i,j]` for more dimensions), with value references
//! of the engine's own above every value reference of the model. The master, observers and
//! CSV columns treat elements as any scalar; only the FMI 3.0 slave knows they are one array
//! and makes one call with all of its values. Sizes come from the dimensions' fixed `start`
//! or from structural parameters (what a run sets, else their start), so [`ModelInfo::sized`]
//! makes a model's variables for one run.

use crate::slave::{ModelInfo, Value, ValueRef, Variable};
// The array types live with the model data they are part of (`slave`); re-exported here.
pub use crate::slave::{ArrayVariable, Extent};

/// Most elements drape gives one array (a structural parameter of 2^40 is refused by name).
pub const MAX_ELEMENTS: u64 = 1 << 24;

/// Why an array cannot be sized.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SizeError {
    #[error("array {array:?}: its dimension {dimension} has no size (no start value)")]
    NoSize { array: String, dimension: String },
    #[error(
        "array {array:?}: {size} elements are more than drape gives one array ({MAX_ELEMENTS})"
    )]
    TooLarge { array: String, size: u128 },
    #[error("the model's value references leave no room for the elements of its arrays")]
    NoValueReferences,
}

impl ModelInfo {
    /// The array named `name`.
    pub fn array(&self, name: &str) -> Option<&ArrayVariable> {
        self.arrays.iter().find(|a| a.var.name == name)
    }

    /// The array `vr` is an element of, with the element's flat position.
    pub fn element(&self, vr: ValueRef) -> Option<(&ArrayVariable, usize)> {
        self.arrays
            .iter()
            .find_map(|a| a.position(vr).map(|k| (a, k)))
    }

    /// The size of one dimension: a structural parameter's value in `values`, else its start.
    fn extent_size(&self, e: Extent, values: &[(ValueRef, u64)]) -> Option<u64> {
        match e {
            Extent::Fixed(s) => Some(s),
            Extent::Variable(vr) => {
                values
                    .iter()
                    .find(|(r, _)| *r == vr)
                    .map(|x| x.1)
                    .or_else(|| match self.variables.iter().find(|v| v.vr == vr)?.start {
                        Some(Value::Integer(i)) => u64::try_from(i).ok(),
                        _ => None,
                    })
            }
        }
    }

    /// The model with its arrays sized by the structural parameter values `values` (the
    /// others at their start): each array's elements among the variables, at its place.
    pub fn sized(&self, values: &[(ValueRef, u64)]) -> Result<ModelInfo, SizeError> {
        if self.arrays.is_empty() {
            return Ok(self.clone());
        }
        let scalars: Vec<&Variable> = self
            .variables
            .iter()
            .filter(|v| self.element(v.vr).is_none())
            .collect();
        let top = scalars
            .iter()
            .map(|v| v.vr)
            .chain(self.arrays.iter().map(|a| a.var.vr))
            .max()
            .unwrap_or(0);
        let mut next = u64::from(top) + 1;
        let mut arrays = self.arrays.clone();
        for a in &mut arrays {
            let mut shape = Vec::with_capacity(a.dims.len());
            for (d, e) in a.dims.iter().enumerate() {
                let size = self
                    .extent_size(*e, values)
                    .ok_or_else(|| SizeError::NoSize {
                        array: a.var.name.clone(),
                        dimension: format!("{} of {}", d + 1, a.dims_text(self)),
                    })?;
                shape.push(size);
            }
            let size: u128 = shape.iter().map(|&s| u128::from(s)).product();
            if size > u128::from(MAX_ELEMENTS) {
                return Err(SizeError::TooLarge {
                    array: a.var.name.clone(),
                    size,
                });
            }
            a.shape = shape;
            a.first = ValueRef::try_from(next).map_err(|_| SizeError::NoValueReferences)?;
            next += size as u64;
        }
        if next > u64::from(ValueRef::MAX) + 1 {
            return Err(SizeError::NoValueReferences);
        }
        let mut variables = Vec::with_capacity(scalars.len());
        let mut pending = arrays.iter().peekable();
        for (i, v) in scalars.iter().enumerate() {
            while let Some(a) = pending.next_if(|a| a.at <= i) {
                variables.extend(elements(a));
            }
            variables.push((*v).clone());
        }
        for a in pending {
            variables.extend(elements(a));
        }
        Ok(ModelInfo {
            variables,
            arrays,
            ..self.clone()
        })
    }
}

/// The element variables of a sized array (each with its start when the model gives one
/// per element).
fn elements(a: &ArrayVariable) -> impl Iterator<Item = Variable> + '_ {
    let n = a.len();
    (0..n).map(move |k| Variable {
        name: a.element_name(k),
        vr: a.first + k as ValueRef,
        start: (a.start.len() == n).then(|| a.start[k].clone()),
        ..a.var.clone()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slave::{Causality, VarType, Variability};

    fn var(name: &str, vr: ValueRef, start: Option<Value>) -> Variable {
        Variable {
            name: name.into(),
            vr,
            ty: VarType::Real,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: None,
            start,
            unit: None,
            display_unit: None,
            description: None,
            declared_type: None,
            min: None,
            max: None,
            fmi3_type: None,
            structural: false,
        }
    }

    fn model(dims: Vec<Extent>, n_start: Option<Value>) -> ModelInfo {
        let n = Variable {
            structural: true,
            ty: VarType::Integer,
            ..var("n", 1, n_start)
        };
        ModelInfo {
            variables: vec![var("k", 0, None), n],
            arrays: vec![ArrayVariable {
                shape: vec![0; dims.len()],
                var: var("a", 2, None),
                dims,
                start: (1..=6).map(|x| Value::Real(f64::from(x))).collect(),
                first: 0,
                at: 1,
            }],
            ..ModelInfo::default()
        }
    }

    #[test]
    fn a_two_dimensional_array_is_named_row_major_and_one_based() {
        let info = model(vec![Extent::Fixed(2), Extent::Variable(1)], None)
            .sized(&[(1, 3)])
            .unwrap();
        let names: Vec<&str> = info.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            ["k", "a[1,1]", "a[1,2]", "a[1,3]", "a[2,1]", "a[2,2]", "a[2,3]", "n"]
        );
        // Six starts for six elements; engine value references above the model's (2).
        let a23 = info.variable("a[2,3]").unwrap();
        assert_eq!((a23.vr, a23.start.clone()), (8, Some(Value::Real(6.0))));
        let a = info.array("a").unwrap();
        assert_eq!((a.position(3), a.position(9)), (Some(0), None));
        assert_eq!(a.shape_text(&info), "[2,n=3]");
        // Resized: the same model for another run, no start per element any more.
        let four = info.sized(&[(1, 4)]).unwrap();
        assert_eq!(four.array("a").unwrap().len(), 8);
        assert_eq!(four.variable("a[2,4]").unwrap().start, None);
        assert_eq!(four.variables.len(), 2 + 8);
    }

    #[test]
    fn an_array_without_a_size_or_beyond_the_limit_is_refused_by_name() {
        let m = model(vec![Extent::Variable(1)], None);
        assert!(matches!(m.sized(&[]), Err(SizeError::NoSize { array, .. }) if array == "a"));
        let m = model(vec![Extent::Variable(1)], Some(Value::Integer(2)));
        assert_eq!(m.sized(&[]).unwrap().array("a").unwrap().len(), 2);
        let e = m.sized(&[(1, MAX_ELEMENTS + 1)]).unwrap_err();
        assert!(
            e.to_string().contains("more than drape gives one array"),
            "{e}"
        );
    }
}
