//! What a connection does to a value on its way from an output to an input: SSP 1.0
//! connection transformations (`ssc:LinearTransformation`, `ssc:BooleanMappingTransformation`,
//! `ssc:IntegerMappingTransformation`, `ssc:EnumerationMappingTransformation`) and unit
//! conversions, resolved before the first step (by [`crate::graph::check`]) into one
//! [`Conversion`] per connection that the master applies whenever it copies the source's
//! value into the input.
//!
//! Units are converted through SI as FMI 2.0 §2.2.2 and SSP 1.0 §4.4.2 define them:
//! `value_SI = factor * value + offset`. Two units convert into each other when their
//! base-unit exponents (kg, m, s, A, K, mol, cd, rad) are equal.

use crate::slave::{EnumItem, ModelInfo, Value, VarType, Variable};
use crate::ssp::{ConnectionSpec, ConnectorSpec, Transformation};
pub use drape_fmi2::{BaseUnit, Unit};

/// The affine map `x -> factor * x + offset` (a unit conversion, a linear transformation,
/// or their composition).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    pub factor: f64,
    pub offset: f64,
}

impl Affine {
    pub const IDENTITY: Affine = Affine {
        factor: 1.0,
        offset: 0.0,
    };

    /// `self` first, then `next`. Composing with the identity changes neither number, so a
    /// lone linear transformation is applied as written (`factor * x + offset`, no FMA).
    pub fn then(self, next: Affine) -> Affine {
        Affine {
            factor: next.factor * self.factor,
            offset: next.factor * self.offset + next.offset,
        }
    }

    #[inline]
    pub fn apply(&self, x: f64) -> f64 {
        self.factor * x + self.offset
    }

    pub fn is_identity(&self) -> bool {
        *self == Affine::IDENTITY
    }
}

/// The base-unit exponents of a unit, in FMI order.
fn exponents(b: &BaseUnit) -> [i32; 8] {
    [b.kg, b.m, b.s, b.a, b.k, b.mol, b.cd, b.rad]
}

/// Why two units do not convert into each other.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NotConvertible {
    /// The unit has no definition (no `ssc:Unit`/`<Unit>` of that name with a `BaseUnit`).
    Undefined(String),
    /// Different base-unit exponents (different physical quantities).
    Dimensions {
        from: String,
        from_si: String,
        to: String,
        to_si: String,
    },
}

impl std::fmt::Display for NotConvertible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NotConvertible::Undefined(u) => write!(
                f,
                "unit {u:?} has no definition with a BaseUnit (neither in the system file's Units nor in the FMU's UnitDefinitions)"
            ),
            NotConvertible::Dimensions {
                from,
                from_si,
                to,
                to_si,
            } => write!(
                f,
                "{from:?} is {from_si} and {to:?} is {to_si}: different quantities"
            ),
        }
    }
}

/// `kg m s-2`-like text of a base unit's exponents (`1` for a dimensionless unit).
pub fn si_text(b: &BaseUnit) -> String {
    const NAMES: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
    let parts: Vec<String> = exponents(b)
        .iter()
        .zip(NAMES)
        .filter(|(e, _)| **e != 0)
        .map(|(e, n)| {
            if *e == 1 {
                n.to_string()
            } else {
                format!("{n}{e}")
            }
        })
        .collect();
    if parts.is_empty() {
        "1".into()
    } else {
        parts.join(" ")
    }
}

/// A unit by name with its definition, if one is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitRef<'a> {
    pub name: &'a str,
    pub base: Option<&'a BaseUnit>,
}

/// The conversion of a value in unit `from` into unit `to`: identity for equal names,
/// else through SI (`(factor_from * x + offset_from - offset_to) / factor_to`).
pub fn convert(from: UnitRef<'_>, to: UnitRef<'_>) -> Result<Affine, NotConvertible> {
    if from.name == to.name {
        return Ok(Affine::IDENTITY);
    }
    let a = from
        .base
        .ok_or_else(|| NotConvertible::Undefined(from.name.into()))?;
    let b = to
        .base
        .ok_or_else(|| NotConvertible::Undefined(to.name.into()))?;
    if exponents(a) != exponents(b) {
        return Err(NotConvertible::Dimensions {
            from: from.name.into(),
            from_si: si_text(a),
            to: to.name.into(),
            to_si: si_text(b),
        });
    }
    if a.factor == b.factor && a.offset == b.offset {
        return Ok(Affine::IDENTITY);
    }
    Ok(Affine {
        factor: a.factor / b.factor,
        offset: (a.offset - b.offset) / b.factor,
    })
}

/// One connection's conversion, applied by the master on every transfer.
#[derive(Debug, Clone, PartialEq)]
pub enum Conversion {
    /// Real: unit conversions and a linear transformation, composed.
    Affine(Affine),
    /// Integer or Enumeration: `(source, target)` pairs sorted by source; a value with no
    /// entry is kept unchanged (SSP 1.0 §4.5.2.3/4: partial mappings keep unmapped values).
    Integers(Vec<(i64, i64)>),
    /// Boolean: the target of `false` and of `true` (unmapped values keep themselves).
    Booleans { if_false: bool, if_true: bool },
}

impl Conversion {
    /// Sorts and keeps an integer map (entries are unique by source).
    pub fn integers(mut map: Vec<(i64, i64)>) -> Conversion {
        map.sort_unstable();
        map.dedup_by_key(|e| e.0);
        Conversion::Integers(map)
    }

    #[inline]
    pub fn real(&self, x: f64) -> f64 {
        match self {
            Conversion::Affine(a) => a.apply(x),
            _ => x,
        }
    }

    #[inline]
    pub fn integer(&self, x: i64) -> i64 {
        match self {
            Conversion::Integers(map) => match map.binary_search_by_key(&x, |e| e.0) {
                Ok(i) => map[i].1,
                Err(_) => x,
            },
            _ => x,
        }
    }

    #[inline]
    pub fn boolean(&self, x: bool) -> bool {
        match self {
            Conversion::Booleans { if_false, if_true } => {
                if x {
                    *if_true
                } else {
                    *if_false
                }
            }
            _ => x,
        }
    }

    /// The converted value (for initialization and parameter values).
    pub fn value(&self, v: Value) -> Value {
        match v {
            Value::Real(x) => Value::Real(self.real(x)),
            Value::Integer(x) => Value::Integer(self.integer(x)),
            Value::Boolean(x) => Value::Boolean(self.boolean(x)),
            s @ Value::String(_) => s,
        }
    }
}

/// One end of a connection: the component's model, the variable and the connector the
/// system file declares for it (if any).
#[derive(Debug, Clone, Copy)]
pub struct End<'a> {
    pub info: &'a ModelInfo,
    pub var: &'a Variable,
    pub connector: Option<&'a ConnectorSpec>,
}

impl<'a> End<'a> {
    /// The FMU variable's unit (with the FMU's definition, else the system file's).
    pub fn fmu_unit(&self) -> Option<UnitRef<'a>> {
        let name = self.var.unit.as_deref()?;
        Some(UnitRef {
            name,
            base: self.info.unit_base(name),
        })
    }

    /// The connector's unit (with the system file's definition, else the FMU's).
    pub fn connector_unit(&self) -> Option<UnitRef<'a>> {
        let k = self.connector?;
        let name = k.unit.as_deref()?;
        Some(UnitRef {
            name,
            base: k.unit_base.as_ref().or_else(|| self.info.unit_base(name)),
        })
    }

    /// The unit the connection sees: the connector's if declared, else the variable's.
    pub fn unit(&self) -> Option<UnitRef<'a>> {
        self.connector_unit().or_else(|| self.fmu_unit())
    }

    fn items(&self) -> Option<&'a [EnumItem]> {
        self.var
            .declared_type
            .as_deref()
            .and_then(|d| self.info.enumeration(d))
            .filter(|items| !items.is_empty())
    }
}

/// From the FMU variable's unit to the unit its connector declares (identity when either is
/// missing or they are equal).
pub fn connector_conversion(end: &End<'_>) -> Result<Affine, NotConvertible> {
    match (end.fmu_unit(), end.connector_unit()) {
        (Some(f), Some(c)) => convert(f, c),
        _ => Ok(Affine::IDENTITY),
    }
}

/// Why a connection's conversion cannot be resolved.
#[derive(Debug, Clone, PartialEq)]
pub enum ResolveError {
    /// The two ends' units differ and do not convert.
    Units {
        from: String,
        to: String,
        reason: Box<NotConvertible>,
    },
    /// The transformation does not fit the ends.
    Transformation {
        element: &'static str,
        detail: String,
    },
}

/// The conversion a connection applies (`None`: the value crosses unchanged). Real: the
/// source variable's unit to its connector's, the start connector's unit to the end
/// connector's (unless `suppressUnitConversion`), the linear transformation (SSP 1.0
/// §4.5.2.1: after the unit conversion), the end connector's unit to its variable's.
/// Mappings: checked against the ends' types and, for enumerations, their items.
pub fn resolve(
    from: &End<'_>,
    to: &End<'_>,
    conn: &ConnectionSpec,
) -> Result<Option<Conversion>, ResolveError> {
    let bad =
        |element: &'static str, detail: String| ResolveError::Transformation { element, detail };
    let (ft, tt) = (from.var.ty, to.var.ty);
    let types = |want: &str| {
        format!(
            "is valid between {want} connectors only; {} is {ft} and {} is {tt}",
            conn.from, conn.to
        )
    };
    if ft == VarType::Real && tt == VarType::Real {
        let src = connector_conversion(from).unwrap_or(Affine::IDENTITY);
        let dst = match (to.connector_unit(), to.fmu_unit()) {
            (Some(c), Some(f)) => convert(c, f).unwrap_or(Affine::IDENTITY),
            _ => Affine::IDENTITY,
        };
        let mid = match (from.unit(), to.unit()) {
            (Some(a), Some(b)) if !conn.suppress_unit_conversion => {
                convert(a, b).map_err(|reason| ResolveError::Units {
                    from: a.name.into(),
                    to: b.name.into(),
                    reason: Box::new(reason),
                })?
            }
            _ => Affine::IDENTITY,
        };
        let lin = match &conn.transformation {
            None => Affine::IDENTITY,
            Some(Transformation::Linear { factor, offset }) => Affine {
                factor: *factor,
                offset: *offset,
            },
            Some(t) => return Err(bad(t.element(), types(other_types(t)))),
        };
        let total = src.then(mid).then(lin).then(dst);
        return Ok((!total.is_identity()).then_some(Conversion::Affine(total)));
    }
    let Some(t) = &conn.transformation else {
        return Ok(None);
    };
    match t {
        Transformation::Linear { .. } => Err(bad(t.element(), types("Real"))),
        Transformation::BooleanMap(map) => {
            if ft != VarType::Boolean || tt != VarType::Boolean {
                return Err(bad(t.element(), types("Boolean")));
            }
            let target = |x: bool| map.iter().find(|e| e.0 == x).map_or(x, |e| e.1);
            Ok(Some(Conversion::Booleans {
                if_false: target(false),
                if_true: target(true),
            }))
        }
        Transformation::IntegerMap(map) => {
            let ok = matches!(
                (ft, tt),
                (VarType::Integer, VarType::Integer) | (VarType::Enumeration, VarType::Enumeration)
            );
            if !ok {
                return Err(bad(
                    t.element(),
                    types("Integer connectors or between Enumeration"),
                ));
            }
            if ft == VarType::Enumeration {
                check_enum_map(from, to, map, conn).map_err(|d| bad(t.element(), d))?;
            }
            Ok(Some(Conversion::integers(map.clone())))
        }
        Transformation::EnumerationMap(names) => {
            if ft != VarType::Enumeration || tt != VarType::Enumeration {
                return Err(bad(t.element(), types("Enumeration")));
            }
            let (Some(si), Some(ti)) = (from.items(), to.items()) else {
                return Err(bad(
                    t.element(),
                    format!(
                        "needs the enumeration types of both ends; {} or {} has no enumeration items",
                        conn.from, conn.to
                    ),
                ));
            };
            let value = |items: &[EnumItem], name: &str| {
                items.iter().find(|i| i.name == name).map(|i| i.value)
            };
            let mut map = Vec::new();
            for (s, g) in names {
                let sv = value(si, s).ok_or_else(|| {
                    bad(
                        t.element(),
                        format!(
                            "maps {s:?}, which is not an item of {} ({})",
                            conn.from,
                            item_list(si)
                        ),
                    )
                })?;
                let gv = value(ti, g).ok_or_else(|| {
                    bad(
                        t.element(),
                        format!(
                            "maps to {g:?}, which is not an item of {} ({})",
                            conn.to,
                            item_list(ti)
                        ),
                    )
                })?;
                map.push((sv, gv));
            }
            // Unmapped items keep their name, which the target type must have.
            for i in si {
                if names.iter().any(|(s, _)| *s == i.name) {
                    continue;
                }
                let gv = value(ti, &i.name).ok_or_else(|| {
                    bad(t.element(), format!("leaves the item {:?} of {} unmapped, and {} has no item of that name ({})", i.name, conn.from, conn.to, item_list(ti)))
                })?;
                map.push((i.value, gv));
            }
            map.retain(|(s, g)| s != g);
            Ok((!map.is_empty()).then(|| Conversion::integers(map)))
        }
    }
}

fn other_types(t: &Transformation) -> &'static str {
    match t {
        Transformation::Linear { .. } => "Real",
        Transformation::BooleanMap(_) => "Boolean",
        Transformation::IntegerMap(_) => "Integer (or Enumeration)",
        Transformation::EnumerationMap(_) => "Enumeration",
    }
}

fn item_list(items: &[EnumItem]) -> String {
    items
        .iter()
        .map(|i| format!("{}={}", i.name, i.value))
        .collect::<Vec<_>>()
        .join(", ")
}

/// An integer map between Enumeration ends: sources must be items of the source type, and
/// every item's result an item of the target type (SSP 1.0 §4.5.2.3).
fn check_enum_map(
    from: &End<'_>,
    to: &End<'_>,
    map: &[(i64, i64)],
    conn: &ConnectionSpec,
) -> Result<(), String> {
    let (Some(si), Some(ti)) = (from.items(), to.items()) else {
        return Ok(());
    };
    let valid = |items: &[EnumItem], v: i64| items.iter().any(|i| i.value == v);
    for (s, _) in map {
        if !valid(si, *s) {
            return Err(format!(
                "maps {s}, which is not a value of {} ({})",
                conn.from,
                item_list(si)
            ));
        }
    }
    for i in si {
        let g = map.iter().find(|e| e.0 == i.value).map_or(i.value, |e| e.1);
        if !valid(ti, g) {
            return Err(format!(
                "turns the item {:?} of {} into {g}, which is not a value of {} ({})",
                i.name,
                conn.from,
                conn.to,
                item_list(ti)
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(m: i32, factor: f64, offset: f64) -> BaseUnit {
        BaseUnit {
            m,
            factor,
            offset,
            ..BaseUnit::default()
        }
    }

    #[test]
    fn converts_through_si_and_composes() {
        let km = unit(1, 1000.0, 0.0);
        let m = unit(1, 1.0, 0.0);
        let a = convert(
            UnitRef {
                name: "km",
                base: Some(&km),
            },
            UnitRef {
                name: "m",
                base: Some(&m),
            },
        )
        .unwrap();
        assert_eq!(a.apply(2.5), 2500.0);
        // degC -> K and back
        let deg_c = BaseUnit {
            k: 1,
            offset: 273.15,
            ..BaseUnit::default()
        };
        let kelvin = BaseUnit {
            k: 1,
            ..BaseUnit::default()
        };
        let c = UnitRef {
            name: "degC",
            base: Some(&deg_c),
        };
        let k = UnitRef {
            name: "K",
            base: Some(&kelvin),
        };
        assert_eq!(convert(c, k).unwrap().apply(0.0), 273.15);
        assert_eq!(convert(k, c).unwrap().apply(273.15), 0.0);
        // the linear transformation alone is applied as written
        let lin = Affine {
            factor: 1.3,
            offset: 50.0,
        };
        let t = Affine::IDENTITY.then(lin).then(Affine::IDENTITY);
        assert_eq!(t.apply(2.0).to_bits(), (1.3f64 * 2.0 + 50.0).to_bits());
        assert_eq!(t.apply(2.0), 52.6);
        // km -> m, then the transformation
        assert_eq!(a.then(lin).apply(1.0), 1350.0);
    }

    #[test]
    fn refuses_other_quantities_and_undefined_units() {
        let m = unit(1, 1.0, 0.0);
        let s = BaseUnit {
            s: 1,
            ..BaseUnit::default()
        };
        let e = convert(
            UnitRef {
                name: "m",
                base: Some(&m),
            },
            UnitRef {
                name: "s",
                base: Some(&s),
            },
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "\"m\" is m and \"s\" is s: different quantities"
        );
        let e = convert(
            UnitRef {
                name: "m",
                base: Some(&m),
            },
            UnitRef {
                name: "ft",
                base: None,
            },
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("unit \"ft\" has no definition"),
            "{e}"
        );
        // equal names never need a definition
        assert!(convert(
            UnitRef {
                name: "x",
                base: None
            },
            UnitRef {
                name: "x",
                base: None
            }
        )
        .unwrap()
        .is_identity());
    }

    #[test]
    fn maps_keep_unmapped_values() {
        let c = Conversion::integers(vec![(3, 30), (1, 10)]);
        assert_eq!(c.integer(1), 10);
        assert_eq!(c.integer(3), 30);
        assert_eq!(c.integer(2), 2);
        let b = Conversion::Booleans {
            if_false: true,
            if_true: true,
        };
        assert!(b.boolean(false));
        assert_eq!(
            c.value(Value::Integer(3)),
            Value::Integer(30),
            "the same map for values set at initialization"
        );
    }
}
