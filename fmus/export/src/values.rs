//! The current value of every variable of one instance, indexed by value reference.

use crate::table::{Shape, Space, Start, Table, Var};
use serde::{Deserialize, Serialize};

const NONE: u32 = u32::MAX;

/// Per-variable permission bits, precomputed so the set path needs no table walk.
pub(crate) const SET_BEFORE_STEP: u8 = 1;
pub(crate) const SET_IN_STEP: u8 = 2;
pub(crate) const HAS_BOUNDS: u8 = 4;
pub(crate) const IS_PARAM: u8 = 8;

fn flags_of(v: &Var) -> u8 {
    use crate::table::{Causality, Variability};
    let mut f = 0;
    let settable = matches!(v.causality, Causality::Parameter | Causality::Input)
        && v.variability != Variability::Constant;
    if settable {
        f |= SET_BEFORE_STEP;
        if v.causality == Causality::Input || v.variability == Variability::Tunable {
            f |= SET_IN_STEP;
        }
    }
    if v.min.is_some() || v.max.is_some() {
        f |= HAS_BOUNDS;
    }
    if v.causality == Causality::Parameter {
        f |= IS_PARAM;
    }
    f
}

/// Dense value-reference → slot maps, built once per instance from the table.
#[derive(Debug, Clone)]
pub(crate) struct Index {
    real: Vec<u32>,
    integer: Vec<u32>,
    boolean: Vec<u32>,
    string: Vec<u32>,
    /// Each slot's variable, per space.
    pub(crate) vars: [Vec<&'static Var>; 4],
    /// Each slot's permission bits (`SET_*`, `HAS_BOUNDS`, `IS_PARAM`), per space.
    flags: [Vec<u8>; 4],
    /// The FMI 3.0 structural parameters, in table order (slots of `Values::structurals`).
    pub(crate) structurals: Vec<&'static Var>,
    /// The FMI 3.0 arrays, in table order (slots of `Values::arrays`), each with the slot of
    /// its length.
    pub(crate) arrays: Vec<(&'static Var, usize)>,
}

#[inline]
fn space_idx(s: Space) -> usize {
    match s {
        Space::Real => 0,
        Space::Integer => 1,
        Space::Boolean => 2,
        Space::String => 3,
    }
}

impl Index {
    #[inline]
    fn map(&self, s: Space) -> &Vec<u32> {
        match s {
            Space::Real => &self.real,
            Space::Integer => &self.integer,
            Space::Boolean => &self.boolean,
            Space::String => &self.string,
        }
    }

    /// Slot of `vr` in space `s`, if the table declares it.
    #[inline]
    pub(crate) fn slot(&self, s: Space, vr: u32) -> Option<usize> {
        match self.map(s).get(vr as usize) {
            Some(&i) if i != NONE => Some(i as usize),
            _ => None,
        }
    }

    #[inline]
    pub(crate) fn flags(&self, s: Space, slot: usize) -> u8 {
        self.flags[space_idx(s)][slot]
    }

    #[inline]
    pub(crate) fn var_at(&self, s: Space, slot: usize) -> &'static Var {
        self.vars[space_idx(s)][slot]
    }

    /// The variable behind `vr` in space `s`.
    pub(crate) fn var(&self, s: Space, vr: u32) -> Option<&'static Var> {
        self.slot(s, vr).map(|i| self.vars[space_idx(s)][i])
    }

    /// Slot of the structural parameter with (table) value reference `vr`.
    pub(crate) fn structural_slot(&self, vr: u32) -> Option<usize> {
        self.structurals.iter().position(|v| v.vr == vr)
    }

    /// Slot of the array with (Real) value reference `vr`.
    #[inline]
    pub(crate) fn array_slot(&self, vr: u32) -> Option<usize> {
        self.arrays.iter().position(|(v, _)| v.vr == vr)
    }
}

/// Variable values of one instance. Models read parameters and inputs and write outputs here.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Values {
    pub(crate) reals: Vec<f64>,
    pub(crate) integers: Vec<i32>,
    pub(crate) booleans: Vec<bool>,
    pub(crate) strings: Vec<String>,
    /// FMI 3.0 structural parameters (array lengths), by [`Index::structurals`] slot.
    pub(crate) structurals: Vec<u64>,
    /// FMI 3.0 arrays, by [`Index::arrays`] slot; each as long as its structural parameter.
    pub(crate) arrays: Vec<Vec<f64>>,
    #[serde(skip)]
    index: Option<std::sync::Arc<Index>>,
}

impl PartialEq for Values {
    /// Values are equal when every variable's value is (the index is derived from the table).
    fn eq(&self, o: &Values) -> bool {
        self.reals == o.reals
            && self.integers == o.integers
            && self.booleans == o.booleans
            && self.strings == o.strings
            && self.structurals == o.structurals
            && self.arrays == o.arrays
    }
}

impl Values {
    /// Start values of every variable of `table` (zero/false/empty where there is none).
    pub fn from_table(table: &'static Table) -> Values {
        let mut maps: [Vec<u32>; 4] = Default::default();
        let mut vars: [Vec<&'static Var>; 4] = Default::default();
        let mut v = Values {
            reals: Vec::new(),
            integers: Vec::new(),
            booleans: Vec::new(),
            strings: Vec::new(),
            structurals: Vec::new(),
            arrays: Vec::new(),
            index: None,
        };
        let all: Vec<&'static Var> = table
            .variables
            .iter()
            .chain(std::iter::once(&crate::table::FAULT_INJECTION))
            .collect();
        let structurals: Vec<&'static Var> = all
            .iter()
            .copied()
            .filter(|v| v.shape == Shape::Structural)
            .collect();
        // An array whose length is not a structural of the table is refused by
        // Table::validate before any instance exists; slot 0 keeps this total.
        let arrays: Vec<(&'static Var, usize)> = all
            .iter()
            .filter_map(|v| match v.shape {
                Shape::Array(len) => {
                    Some((*v, structurals.iter().position(|s| *s == len).unwrap_or(0)))
                }
                _ => None,
            })
            .collect();
        v.structurals = vec![0; structurals.len()];
        v.arrays = vec![Vec::new(); arrays.len()];
        for var in all.into_iter().filter(|v| v.is_scalar()) {
            let si = space_idx(var.space());
            let slot = vars[si].len() as u32;
            let map = &mut maps[si];
            if map.len() <= var.vr as usize {
                map.resize(var.vr as usize + 1, NONE);
            }
            map[var.vr as usize] = slot;
            vars[si].push(var);
            match (var.space(), var.start) {
                (Space::Real, Start::Real(x)) => v.reals.push(x),
                (Space::Real, _) => v.reals.push(0.0),
                (Space::Integer, Start::Integer(i)) => v.integers.push(i),
                (Space::Integer, _) => v.integers.push(0),
                (Space::Boolean, Start::Boolean(b)) => v.booleans.push(b),
                (Space::Boolean, _) => v.booleans.push(false),
                (Space::String, Start::String(s)) => v.strings.push(s.to_string()),
                (Space::String, _) => v.strings.push(String::new()),
            }
        }
        let [real, integer, boolean, string] = maps;
        let flags = [0, 1, 2, 3].map(|i| vars[i].iter().map(|v| flags_of(v)).collect());
        v.index = Some(std::sync::Arc::new(Index {
            real,
            integer,
            boolean,
            string,
            vars,
            flags,
            structurals,
            arrays,
        }));
        v
    }

    /// Whether `self` (a deserialized state) holds the variables of `like` (this instance's
    /// values): as many of each type, and each array as long as its structural parameter.
    pub(crate) fn same_layout(&self, like: &Values) -> bool {
        let arrays_fit = || {
            like.index()
                .arrays
                .iter()
                .zip(&self.arrays)
                .all(|((_, l), a)| {
                    self.structurals
                        .get(*l)
                        .is_some_and(|&n| n == a.len() as u64)
                })
        };
        self.reals.len() == like.reals.len()
            && self.integers.len() == like.integers.len()
            && self.booleans.len() == like.booleans.len()
            && self.strings.len() == like.strings.len()
            && self.structurals.len() == like.structurals.len()
            && self.arrays.len() == like.arrays.len()
            && arrays_fit()
    }

    #[inline]
    pub(crate) fn index(&self) -> &Index {
        // Always set by from_table; restored by `restore_index` after deserialization.
        match &self.index {
            Some(i) => i,
            None => no_index(),
        }
    }

    pub(crate) fn index_arc(&self) -> Option<std::sync::Arc<Index>> {
        self.index.clone()
    }

    pub(crate) fn set_index(&mut self, i: Option<std::sync::Arc<Index>>) {
        self.index = i;
    }

    #[inline]
    fn slot(&self, v: &Var, s: Space) -> usize {
        match self.index().slot(s, v.vr) {
            Some(i) if v.space() == s => i,
            _ => not_in_table(v, s),
        }
    }

    /// Whether every Real value is finite: one pass without early exit, which the compiler
    /// vectorizes (it runs after every step).
    #[inline]
    pub(crate) fn reals_finite(&self) -> bool {
        !self.reals.iter().fold(false, |bad, x| bad | !x.is_finite())
    }

    /// Every Real variable whose value is NaN or infinite (empty on the fast path: one scan).
    pub(crate) fn non_finite_reals(&self) -> Vec<(&'static Var, f64)> {
        if self.reals_finite() {
            return Vec::new();
        }
        let vars = &self.index().vars[0];
        self.reals
            .iter()
            .zip(vars)
            .filter(|(x, _)| !x.is_finite())
            .map(|(&x, &v)| (v, x))
            .collect()
    }

    /// Value of a Real variable.
    #[inline]
    pub fn real(&self, v: &Var) -> f64 {
        self.reals[self.slot(v, Space::Real)]
    }
    #[inline]
    pub fn set_real(&mut self, v: &Var, x: f64) {
        let i = self.slot(v, Space::Real);
        self.reals[i] = x;
    }
    /// Value of an Integer or Enumeration variable.
    #[inline]
    pub fn integer(&self, v: &Var) -> i32 {
        self.integers[self.slot(v, Space::Integer)]
    }
    #[inline]
    pub fn set_integer(&mut self, v: &Var, x: i32) {
        let i = self.slot(v, Space::Integer);
        self.integers[i] = x;
    }
    #[inline]
    pub fn boolean(&self, v: &Var) -> bool {
        self.booleans[self.slot(v, Space::Boolean)]
    }
    pub fn set_boolean(&mut self, v: &Var, x: bool) {
        let i = self.slot(v, Space::Boolean);
        self.booleans[i] = x;
    }
    /// Value of an FMI 3.0 structural parameter (0 in the FMI 2.0 build, which has none).
    pub fn uint64(&self, v: &Var) -> u64 {
        match self.index().structural_slot(v.vr) {
            Some(i) if v.shape == Shape::Structural => self.structurals[i],
            _ => not_in_table(v, Space::Integer),
        }
    }
    /// Elements of an FMI 3.0 array (empty until its length is set).
    pub fn real_array(&self, v: &Var) -> &[f64] {
        match self.index().array_slot(v.vr) {
            Some(i) if matches!(v.shape, Shape::Array(_)) => &self.arrays[i],
            _ => not_in_table(v, Space::Real),
        }
    }
    /// Set an FMI 3.0 structural parameter; its arrays take the new length (new elements
    /// 0, kept ones unchanged).
    pub fn set_uint64(&mut self, v: &Var, n: u64) {
        let Some(i) = self.index().structural_slot(v.vr) else {
            not_in_table(v, Space::Integer)
        };
        self.structurals[i] = n;
        let len = usize::try_from(n).unwrap_or(usize::MAX);
        let idx = self.index.clone();
        if let Some(idx) = idx {
            for (k, (_, l)) in idx.arrays.iter().enumerate() {
                if *l == i {
                    self.arrays[k].resize(len, 0.0);
                }
            }
        }
    }
    /// Set an FMI 3.0 array; `x` must have its current length (the kit checks it first).
    pub fn set_real_array(&mut self, v: &Var, x: &[f64]) {
        let Some(i) = self.index().array_slot(v.vr) else {
            not_in_table(v, Space::Real)
        };
        let a = &mut self.arrays[i];
        if a.len() == x.len() {
            a.copy_from_slice(x);
        } else {
            bad_length(v, a.len(), x.len())
        }
    }
    pub fn string(&self, v: &Var) -> &str {
        &self.strings[self.slot(v, Space::String)]
    }
    pub fn set_string(&mut self, v: &Var, x: &str) {
        let i = self.slot(v, Space::String);
        self.strings[i] = x.to_string();
    }
}

#[cold]
#[inline(never)]
fn no_index() -> ! {
    panic!("drape-export: Values used without an index (internal error)")
}

#[cold]
#[inline(never)]
fn bad_length(v: &Var, len: usize, got: usize) -> ! {
    panic!(
        "drape-export: array `{}` has {len} elements, set with {got} (model bug)",
        v.name
    )
}

#[cold]
#[inline(never)]
fn not_in_table(v: &Var, s: Space) -> ! {
    panic!(
        "drape-export: variable `{}` (vr {}) is not a {} of this table (model bug)",
        v.name,
        v.vr,
        s.name()
    )
}
