//! FMI Enumerations derived from Rust enums: [`FmiEnum`] and [`fmi_enum!`].
//!
//! The Rust enum is the source: its variants, in order, are the items 1..=n of the
//! `SimpleType` in modelDescription.xml, the index ↔ variant conversion and the variable's
//! start value ([`crate::Var::enumeration_of`]) come from the same `fmi_enum!` list, and a
//! variant missing from the list is a compile error (the generated `match` is exhaustive).

use crate::model::ModelError;
use crate::table::{EnumType, Var};
use crate::values::Values;

/// A Rust enum that is an FMI 2.0 Enumeration. Implement it with [`fmi_enum!`].
pub trait FmiEnum: Copy + 'static {
    /// The `SimpleType`: name, description and the items, in the order of [`Self::VARIANTS`].
    const TYPE: &'static EnumType;
    /// Every variant; variant `VARIANTS[k]` is item value `k + 1`.
    const VARIANTS: &'static [Self];
    /// The start value of a variable of this type.
    const DEFAULT: Self;
    /// `DEFAULT`'s item value (a `const`, for the variable table).
    const DEFAULT_INDEX: i32;

    /// The item value (1-based) of `self`.
    fn index(self) -> i32;

    /// The variant of item value `index`, if in 1..=n.
    fn from_index(index: i32) -> Option<Self> {
        let k = usize::try_from(index).ok()?.checked_sub(1)?;
        Self::VARIANTS.get(k).copied()
    }

    /// The value of enumeration variable `var` in `values`; an error naming the variable when
    /// it is not an item (the kit refuses such values at fmi2SetInteger already).
    fn read(values: &Values, var: &Var) -> Result<Self, ModelError> {
        let v = values.integer(var);
        Self::from_index(v).ok_or_else(|| {
            ModelError::parameter(
                var.name,
                format!("{v} is not an item of {}", Self::TYPE.name),
            )
        })
    }

    /// The item's name as written in the XML.
    fn item_name(self) -> &'static str {
        let k = usize::try_from(self.index() - 1).unwrap_or(0);
        Self::TYPE.items.get(k).map_or("", |(n, _)| n)
    }
}

/// Implements [`FmiEnum`] for an enum in scope, one line per variant in item order:
///
/// ```ignore
/// drape_export::fmi_enum! {
///     Mode as "PlannerMode", "Trajectory planner", default Params::DEFAULT.mode, {
///         ConstantDepth => ("constant_depth", "Hold a depth"),
///         Smoothed => ("smoothed", "Smoothed predictive planner"),
///     }
/// }
/// ```
#[macro_export]
macro_rules! fmi_enum {
    ($ty:ident as $name:literal, $description:expr, default $default:expr, {
        $($variant:ident => ($item:literal, $item_description:expr)),+ $(,)?
    }) => {
        const _: () = {
            // The item values: a mirror enum whose discriminants count from 1.
            #[allow(dead_code, non_camel_case_types, clippy::enum_variant_names)]
            enum Value {
                __None,
                $($variant),+
            }
            const fn value(v: $ty) -> i32 {
                match v {
                    $($ty::$variant => Value::$variant as i32),+
                }
            }
            impl $crate::FmiEnum for $ty {
                const TYPE: &'static $crate::EnumType = &$crate::EnumType {
                    name: $name,
                    description: $description,
                    items: &[$(($item, $item_description)),+],
                };
                const VARIANTS: &'static [$ty] = &[$($ty::$variant),+];
                const DEFAULT: $ty = $default;
                const DEFAULT_INDEX: i32 = value($default);
                fn index(self) -> i32 {
                    value(self)
                }
            }
        };
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Start;

    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Shape {
        Flat,
        Ramp,
        Hill,
    }

    crate::fmi_enum! {
        Shape as "Shape", "Seafloor shape", default Shape::Ramp, {
            Flat => ("flat", "Level"),
            Ramp => ("ramp", "Constant slope"),
            Hill => ("hill", "One bump"),
        }
    }

    const SHAPE: Var = Var::enumeration_of::<Shape>(1, "shape").parameter();

    #[test]
    fn items_indices_and_start_come_from_the_enum() {
        assert_eq!(Shape::TYPE.name, "Shape");
        let names: Vec<_> = Shape::TYPE.items.iter().map(|(n, _)| *n).collect();
        assert_eq!(names, ["flat", "ramp", "hill"]);
        for (k, &s) in Shape::VARIANTS.iter().enumerate() {
            let i = k as i32 + 1;
            assert_eq!(s.index(), i);
            assert_eq!(Shape::from_index(i), Some(s));
            assert_eq!(Shape::TYPE.value_of(s.item_name()), Some(i));
        }
        assert_eq!(Shape::from_index(0), None);
        assert_eq!(Shape::from_index(4), None);
        assert_eq!(Shape::from_index(-1), None);
        assert_eq!(Shape::DEFAULT_INDEX, 2);
        assert_eq!(SHAPE.start, Start::Integer(2));
    }
}
