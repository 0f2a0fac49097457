//! Connection checks and the stepping order.
//!
//! Before the first step every connection is checked against the components' model
//! descriptions: unknown components or variables, a start that is not an output, an end that
//! is not an input, type mismatches, units that differ and do not convert, transformations
//! that do not fit the connection's types ([`crate::transform::resolve`]), inputs connected
//! twice, and algebraic cycles not broken by a delayed connection. Every problem is collected
//! (not only the first) and each names its connection. Each link carries the
//! [`Conversion`] the master applies to its values.
//!
//! The Gauss-Seidel order is a topological order of the graph of non-delayed connections;
//! ties are broken by declaration order, so the order is deterministic.

use crate::slave::{Causality, ModelInfo, Space, ValueRef, VarType};
use crate::ssp::{ConnectionSpec, ConnectorSpec};
use crate::transform::{self, Conversion, End, NotConvertible, ResolveError};

/// One component as the checks see it.
#[derive(Debug, Clone, Copy)]
pub struct ComponentDecl<'a> {
    pub name: &'a str,
    pub info: &'a ModelInfo,
    /// Connectors the system file declares for this component (may be empty).
    pub connectors: &'a [ConnectorSpec],
}

/// A problem with one connection, connector or cycle. Each names its culprit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConnectionError {
    #[error("connection {connection}: unknown component {component:?}")]
    UnknownComponent {
        connection: String,
        component: String,
    },
    #[error("connection {connection}: component {component:?} has no variable {variable:?}{note}")]
    UnknownVariable {
        connection: String,
        component: String,
        variable: String,
        /// Why, when the model has the name but drape cannot use it (an FMI 3.0 array, …).
        note: String,
    },
    #[error("connection {connection}: {endpoint} is {what}; drape does not connect FMI 3.0 arrays or their elements (set them with --set, record them with --columns)")]
    ArrayEndpoint {
        connection: String,
        endpoint: String,
        what: String,
    },
    #[error("connection {connection}: {endpoint} has causality {causality}; a connection must start at an output")]
    StartNotOutput {
        connection: String,
        endpoint: String,
        causality: Causality,
    },
    #[error("connection {connection}: {endpoint} has causality {causality}; a connection must end at an input")]
    EndNotInput {
        connection: String,
        endpoint: String,
        causality: Causality,
    },
    #[error("connection {connection}: type mismatch, {from} -> {to}")]
    TypeMismatch {
        connection: String,
        from: VarType,
        to: VarType,
    },
    #[error("connection {connection}: unit mismatch, {from:?} -> {to:?}: {reason} (add suppressUnitConversion=\"true\" to pass the value unconverted)")]
    UnitMismatch {
        connection: String,
        from: String,
        to: String,
        reason: Box<NotConvertible>,
    },
    #[error("connection {connection}: the <ssc:{element}> {detail}")]
    Transformation {
        connection: String,
        element: &'static str,
        detail: String,
    },
    #[error("connection {connection}: input {input} is already connected by {first}")]
    InputConnectedTwice {
        connection: String,
        input: String,
        first: String,
    },
    #[error("algebraic loop {cycle}: connections {} form a cycle with no delayed connection; mark one as delayed with <ssd:Annotations><ssc:Annotation type=\"com.drape.delay\"/></ssd:Annotations>, or run under Jacobi (--jacobi), where no loop is algebraic", connections.join(", "))]
    AlgebraicLoop {
        cycle: String,
        connections: Vec<String>,
    },
    #[error("component {component:?}, connector {connector:?}: {detail}")]
    Connector {
        component: String,
        connector: String,
        detail: String,
    },
}

/// A checked connection, resolved to component indices and value references.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    pub space: Space,
    pub from_component: usize,
    pub from_vr: ValueRef,
    pub to_component: usize,
    pub to_vr: ValueRef,
    pub delayed: bool,
    /// `a.y -> b.u`, for messages.
    pub name: String,
    /// What the link does to each value (unit conversion, transformation); `None`: nothing.
    pub conversion: Option<Conversion>,
}

/// The result of the checks: links and the stepping order.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub links: Vec<Link>,
    /// Component indices in Gauss-Seidel order.
    pub order: Vec<usize>,
}

fn check_connectors(components: &[ComponentDecl<'_>], errors: &mut Vec<ConnectionError>) {
    for c in components {
        for k in c.connectors {
            let err = |detail: String| ConnectionError::Connector {
                component: c.name.into(),
                connector: k.name.clone(),
                detail,
            };
            // A connector may name any member of an alias set.
            let found = match Causality::parse(&k.kind) {
                Some(cz) => c.info.variable_as(&k.name, cz),
                None => c.info.variable(&k.name),
            };
            let Some(v) = found else {
                errors.push(err(format!(
                    "the FMU {} has no variable of that name",
                    c.info.model_identifier
                )));
                continue;
            };
            if k.kind != v.causality.name() {
                errors.push(err(format!(
                    "declared kind {:?} but the FMU's causality is {}",
                    k.kind, v.causality
                )));
            }
            if let Some(ty) = k.ty {
                if ty != v.ty {
                    errors.push(err(format!("declared type {ty} but the FMU's is {}", v.ty)));
                }
            }
            let end = End {
                info: c.info,
                var: v,
                connector: Some(k),
            };
            if let (Some(a), Some(b), Err(why)) =
                (&k.unit, &v.unit, transform::connector_conversion(&end))
            {
                errors.push(err(format!(
                    "declared unit {a:?} but the FMU's is {b:?}, and {why}"
                )));
            }
        }
    }
}

/// Checks all connections and derives the Gauss-Seidel stepping order, refusing algebraic
/// loops. Returns every problem found.
pub fn check(
    components: &[ComponentDecl<'_>],
    connections: &[ConnectionSpec],
) -> Result<Plan, Vec<ConnectionError>> {
    check_with(components, connections, Loops::Refuse)
}

/// What a cycle of non-delayed connections is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loops {
    /// An algebraic loop: an error (Gauss-Seidel, where a component reads outputs of this tick).
    Refuse,
    /// No loop at all (Jacobi, where every input reads the end of the previous tick): the order
    /// only decides initialization, and a cycle is broken at its first-declared component.
    Allow,
}

/// What an endpoint naming an FMI 3.0 array or one of its elements names (connections
/// carry scalars, so both are refused).
fn array_endpoint(
    info: &crate::slave::ModelInfo,
    variable: &str,
    want: Causality,
) -> Option<String> {
    let array = info.array(variable).map(|a| (a, "an FMI 3.0 array"));
    let (a, what) = array.or_else(|| {
        let v = info.variable_as(variable, want)?;
        info.element(v.vr)
            .map(|(a, _)| (a, "an element of the FMI 3.0 array"))
    })?;
    Some(format!("{what} {}{}", a.var.name, a.dims_text(info)))
}

/// [`check`] with the treatment of loops given.
pub fn check_with(
    components: &[ComponentDecl<'_>],
    connections: &[ConnectionSpec],
    loops: Loops,
) -> Result<Plan, Vec<ConnectionError>> {
    let mut errors = Vec::new();
    check_connectors(components, &mut errors);
    let find = |name: &str| components.iter().position(|c| c.name == name);
    let mut links = Vec::new();
    let mut inputs_seen: Vec<((usize, ValueRef, Space), String)> = Vec::new();
    for conn in connections {
        let cname = conn.to_string();
        // An endpoint may name any member of an alias set: the member with the causality
        // the connection needs (output at its start, input at its end) is the one used.
        let mut resolve = |ep: &crate::ssp::Endpoint,
                           want: Causality|
         -> Option<(usize, &crate::slave::Variable)> {
            let Some(ci) = find(&ep.component) else {
                errors.push(ConnectionError::UnknownComponent {
                    connection: cname.clone(),
                    component: ep.component.clone(),
                });
                return None;
            };
            let info = components[ci].info;
            if let Some(what) = array_endpoint(info, &ep.variable, want) {
                errors.push(ConnectionError::ArrayEndpoint {
                    connection: cname.clone(),
                    endpoint: ep.to_string(),
                    what,
                });
                return None;
            }
            match info.variable_as(&ep.variable, want) {
                Some(v) => Some((ci, v)),
                None => {
                    errors.push(ConnectionError::UnknownVariable {
                        connection: cname.clone(),
                        component: ep.component.clone(),
                        variable: ep.variable.clone(),
                        note: components[ci].info.missing_note(&ep.variable),
                    });
                    None
                }
            }
        };
        let from = resolve(&conn.from, Causality::Output);
        let to = resolve(&conn.to, Causality::Input);
        let (Some((fc, fv)), Some((tc, tv))) = (from, to) else {
            continue;
        };
        let mut ok = true;
        if fv.causality != Causality::Output {
            errors.push(ConnectionError::StartNotOutput {
                connection: cname.clone(),
                endpoint: conn.from.to_string(),
                causality: fv.causality,
            });
            ok = false;
        }
        if tv.causality != Causality::Input {
            errors.push(ConnectionError::EndNotInput {
                connection: cname.clone(),
                endpoint: conn.to.to_string(),
                causality: tv.causality,
            });
            ok = false;
        }
        if fv.ty != tv.ty {
            errors.push(ConnectionError::TypeMismatch {
                connection: cname.clone(),
                from: fv.ty,
                to: tv.ty,
            });
            ok = false;
        }
        let mut conversion = None;
        if fv.ty == tv.ty {
            let end = |ci: usize, v, name: &str| End {
                info: components[ci].info,
                var: v,
                connector: components[ci].connectors.iter().find(|k| k.name == name),
            };
            let ends = (
                end(fc, fv, &conn.from.variable),
                end(tc, tv, &conn.to.variable),
            );
            match transform::resolve(&ends.0, &ends.1, conn) {
                Ok(c) => conversion = c,
                Err(ResolveError::Units { from, to, reason }) => {
                    errors.push(ConnectionError::UnitMismatch {
                        connection: cname.clone(),
                        from,
                        to,
                        reason,
                    });
                    ok = false;
                }
                Err(ResolveError::Transformation { element, detail }) => {
                    errors.push(ConnectionError::Transformation {
                        connection: cname.clone(),
                        element,
                        detail,
                    });
                    ok = false;
                }
            }
        }
        let key = (tc, tv.vr, tv.ty.space());
        if let Some((_, first)) = inputs_seen.iter().find(|(k, _)| *k == key) {
            errors.push(ConnectionError::InputConnectedTwice {
                connection: cname.clone(),
                input: conn.to.to_string(),
                first: first.clone(),
            });
            ok = false;
        } else {
            inputs_seen.push((key, cname.clone()));
        }
        if ok {
            links.push(Link {
                space: fv.ty.space(),
                from_component: fc,
                from_vr: fv.vr,
                to_component: tc,
                to_vr: tv.vr,
                delayed: conn.delayed,
                name: cname,
                conversion,
            });
        }
    }
    let order = match order(components, &links, loops) {
        Ok(o) => o,
        Err(e) => {
            errors.push(e);
            Vec::new()
        }
    };
    if errors.is_empty() {
        Ok(Plan { links, order })
    } else {
        Err(errors)
    }
}

/// Kahn's algorithm over non-delayed links, smallest declaration index first. With
/// [`Loops::Allow`], when only cycles are left the first-declared remaining component goes
/// next (its inputs from later components keep their start values during initialization), so
/// an acyclic system gets the same order under both algorithms.
fn order(
    components: &[ComponentDecl<'_>],
    links: &[Link],
    loops: Loops,
) -> Result<Vec<usize>, ConnectionError> {
    let n = components.len();
    let mut indeg = vec![0usize; n];
    let mut succ: Vec<Vec<usize>> = vec![Vec::new(); n];
    for l in links.iter().filter(|l| !l.delayed) {
        succ[l.from_component].push(l.to_component);
        indeg[l.to_component] += 1;
    }
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let next = match (0..n).find(|&i| !done[i] && indeg[i] == 0) {
            Some(next) => next,
            None if loops == Loops::Allow => (0..n).find(|&i| !done[i]).unwrap_or(0),
            None => return Err(find_cycle(components, links, &done)),
        };
        done[next] = true;
        order.push(next);
        for &s in &succ[next] {
            indeg[s] = indeg[s].saturating_sub(1);
        }
    }
    Ok(order)
}

/// Finds one cycle among the components left over by Kahn's algorithm.
fn find_cycle(components: &[ComponentDecl<'_>], links: &[Link], done: &[bool]) -> ConnectionError {
    let n = components.len();
    // Every remaining node has a remaining predecessor; walk predecessors until a repeat.
    let pred = |i: usize| {
        links
            .iter()
            .find(|l| !l.delayed && l.to_component == i && !done[l.from_component])
    };
    let start = (0..n).find(|&i| !done[i]).unwrap_or(0);
    let mut path = vec![start];
    let mut cur = start;
    while let Some(l) = pred(cur) {
        cur = l.from_component;
        if let Some(pos) = path.iter().position(|&p| p == cur) {
            path.drain(..pos);
            break;
        }
        path.push(cur);
    }
    // `path` lists the cycle backwards (each element's predecessor follows it).
    path.reverse();
    let mut names: Vec<&str> = path.iter().map(|&i| components[i].name).collect();
    names.push(components[path[0]].name);
    let mut conns = Vec::new();
    for w in path
        .windows(2)
        .chain(std::iter::once(&[path[path.len() - 1], path[0]][..]))
    {
        if let Some(l) = links
            .iter()
            .find(|l| !l.delayed && l.from_component == w[0] && l.to_component == w[1])
        {
            conns.push(l.name.clone());
        }
    }
    ConnectionError::AlgebraicLoop {
        cycle: names.join(" -> "),
        connections: conns,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mock::MockBuilder;
    use crate::slave::{Slave, Value};
    use crate::ssp::{Endpoint, Transformation};
    use crate::transform::{Affine, BaseUnit};

    fn length(factor: f64) -> BaseUnit {
        BaseUnit {
            m: 1,
            factor,
            ..BaseUnit::default()
        }
    }

    /// `a`: outputs y (Real, km), i (Integer), b (Boolean), e (Enumeration Speed), t (Real, s);
    /// `b`: the matching inputs, u in m, and f of enumeration type Gear.
    fn pair() -> (Box<dyn Slave>, Box<dyn Slave>) {
        let a = MockBuilder::new("A")
            .var("y", Causality::Output, Value::Real(0.0), Some("km"))
            .var("t", Causality::Output, Value::Real(0.0), Some("s"))
            .var("i", Causality::Output, Value::Integer(0), None)
            .var("b", Causality::Output, Value::Boolean(false), None)
            .enumeration_type("Speed", &[("slow", 1), ("fast", 2), ("stop", 3)])
            .enumeration("e", Causality::Output, "Speed", 1)
            .unit_definition("km", length(1000.0))
            .unit_definition(
                "s",
                BaseUnit {
                    s: 1,
                    ..BaseUnit::default()
                },
            )
            .build(|_, _, _| Ok(()));
        let b = MockBuilder::new("B")
            .var("u", Causality::Input, Value::Real(0.0), Some("m"))
            .var("v", Causality::Input, Value::Real(0.0), None)
            .var("i", Causality::Input, Value::Integer(0), None)
            .var("b", Causality::Input, Value::Boolean(false), None)
            .enumeration_type("Gear", &[("fast", 10), ("slow", 20), ("halt", 30)])
            .enumeration("e", Causality::Input, "Gear", 10)
            .unit_definition("m", length(1.0))
            .build(|_, _, _| Ok(()));
        (Box::new(a), Box::new(b))
    }

    fn conn(from: &str, to: &str, t: Option<Transformation>) -> ConnectionSpec {
        let ep = |s: &str| {
            let (c, v) = s.split_once('.').unwrap_or((s, ""));
            Endpoint {
                component: c.into(),
                variable: v.into(),
            }
        };
        ConnectionSpec {
            from: ep(from),
            to: ep(to),
            transformation: t,
            ..ConnectionSpec::default()
        }
    }

    fn run_check(
        connectors: (&[ConnectorSpec], &[ConnectorSpec]),
        connections: &[ConnectionSpec],
    ) -> Result<Plan, Vec<ConnectionError>> {
        let (a, b) = pair();
        let decls = [
            ComponentDecl {
                name: "a",
                info: a.info(),
                connectors: connectors.0,
            },
            ComponentDecl {
                name: "b",
                info: b.info(),
                connectors: connectors.1,
            },
        ];
        check(&decls, connections)
    }

    fn conversion(c: ConnectionSpec) -> Option<Conversion> {
        run_check((&[], &[]), &[c]).unwrap().links[0]
            .conversion
            .clone()
    }

    fn error(
        connectors: (&[ConnectorSpec], &[ConnectorSpec]),
        c: ConnectionSpec,
    ) -> ConnectionError {
        let e = run_check(connectors, &[c]).unwrap_err();
        assert_eq!(e.len(), 1, "{e:?}");
        e[0].clone()
    }

    fn real_connector(name: &str, kind: &str, unit: &str, base: Option<BaseUnit>) -> ConnectorSpec {
        ConnectorSpec {
            name: name.into(),
            kind: kind.into(),
            ty: Some(crate::slave::VarType::Real),
            unit: Some(unit.into()),
            unit_base: base,
        }
    }

    #[test]
    fn units_convert_through_their_definitions() {
        // km -> m by the FMUs' UnitDefinitions
        let c = conversion(conn("a.y", "b.u", None)).unwrap();
        assert_eq!(c.real(2.5), 2500.0);
        // a unitless end: no conversion
        assert_eq!(conversion(conn("a.y", "b.v", None)), None);
        // suppressUnitConversion: the value crosses as it is
        let mut s = conn("a.y", "b.u", None);
        s.suppress_unit_conversion = true;
        assert_eq!(conversion(s), None);
        // a linear transformation after the unit conversion (SSP 1.0 §4.5.2.1)
        let lin = Transformation::Linear {
            factor: 2.0,
            offset: 1.0,
        };
        let c = conversion(conn("a.y", "b.u", Some(lin.clone()))).unwrap();
        assert_eq!(c.real(1.0), 2001.0);
        let mut s = conn("a.y", "b.u", Some(lin));
        s.suppress_unit_conversion = true;
        assert_eq!(
            conversion(s),
            Some(Conversion::Affine(Affine {
                factor: 2.0,
                offset: 1.0
            }))
        );
    }

    #[test]
    fn units_that_do_not_convert_are_refused_naming_both() {
        let e = error((&[], &[]), conn("a.t", "b.u", None));
        assert_eq!(
            e.to_string(),
            "connection a.t -> b.u: unit mismatch, \"s\" -> \"m\": \"s\" is s and \"m\" is m: different quantities (add suppressUnitConversion=\"true\" to pass the value unconverted)"
        );
        // a connector unit with no definition anywhere
        let k = [real_connector("v", "input", "ft", None)];
        let e = error((&[], &k), conn("a.y", "b.v", None));
        assert!(
            e.to_string()
                .contains("unit mismatch, \"km\" -> \"ft\": unit \"ft\" has no definition"),
            "{e}"
        );
        // with its definition from the system file: converted
        let k = [real_connector("v", "input", "ft", Some(length(0.3048)))];
        let plan = run_check((&[], &k), &[conn("a.y", "b.v", None)]).unwrap();
        let c = plan.links[0].conversion.clone().unwrap();
        assert!((c.real(0.3048) - 1000.0).abs() < 1e-9);
    }

    #[test]
    fn connector_units_other_than_the_fmu_s_convert_or_are_refused() {
        // a.y is km in the FMU, its connector says m: the connection sees m (y*1000) and
        // b.u is m: one conversion, km -> m.
        let ka = [real_connector("y", "output", "m", Some(length(1.0)))];
        let plan = run_check((&ka, &[]), &[conn("a.y", "b.u", None)]).unwrap();
        assert_eq!(plan.links[0].conversion.clone().unwrap().real(3.0), 3000.0);
        // with suppressUnitConversion the FMU-to-connector conversion still applies
        let mut s = conn("a.y", "b.u", None);
        s.suppress_unit_conversion = true;
        let plan = run_check((&ka, &[]), &[s]).unwrap();
        assert_eq!(plan.links[0].conversion.clone().unwrap().real(3.0), 3000.0);
        // a connector unit of another quantity is refused on the connector
        let ka = [real_connector(
            "y",
            "output",
            "s",
            Some(BaseUnit {
                s: 1,
                ..BaseUnit::default()
            }),
        )];
        let e = run_check((&ka, &[]), &[]).unwrap_err();
        assert_eq!(
            e[0].to_string(),
            "component \"a\", connector \"y\": declared unit \"s\" but the FMU's is \"km\", and \"km\" is m and \"s\" is s: different quantities"
        );
    }

    #[test]
    fn transformations_are_checked_against_the_types() {
        let lin = Transformation::Linear {
            factor: 2.0,
            offset: 0.0,
        };
        let e = error((&[], &[]), conn("a.i", "b.i", Some(lin)));
        assert_eq!(
            e.to_string(),
            "connection a.i -> b.i: the <ssc:LinearTransformation> is valid between Real connectors only; a.i is Integer and b.i is Integer"
        );
        let e = error(
            (&[], &[]),
            conn(
                "a.y",
                "b.u",
                Some(Transformation::BooleanMap(vec![(true, false)])),
            ),
        );
        assert!(
            e.to_string().contains(
                "the <ssc:BooleanMappingTransformation> is valid between Boolean connectors only"
            ),
            "{e}"
        );
        let e = error(
            (&[], &[]),
            conn("a.b", "b.b", Some(Transformation::IntegerMap(vec![(1, 2)]))),
        );
        assert!(e.to_string().contains("IntegerMappingTransformation> is valid between Integer connectors or between Enumeration connectors only"), "{e}");
        let e = error(
            (&[], &[]),
            conn("a.i", "b.i", Some(Transformation::EnumerationMap(vec![]))),
        );
        assert!(
            e.to_string()
                .contains("valid between Enumeration connectors only"),
            "{e}"
        );
        // the maps themselves
        let c = conversion(conn(
            "a.b",
            "b.b",
            Some(Transformation::BooleanMap(vec![(false, true)])),
        ))
        .unwrap();
        assert!(c.boolean(false) && c.boolean(true));
        let c = conversion(conn(
            "a.i",
            "b.i",
            Some(Transformation::IntegerMap(vec![(1, 7), (2, -2)])),
        ))
        .unwrap();
        assert_eq!((c.integer(1), c.integer(2), c.integer(5)), (7, -2, 5));
    }

    #[test]
    fn enumeration_maps_go_through_each_fmu_s_items() {
        let map = |entries: &[(&str, &str)]| {
            Some(Transformation::EnumerationMap(
                entries
                    .iter()
                    .map(|(s, t)| (s.to_string(), t.to_string()))
                    .collect(),
            ))
        };
        // stop -> halt; slow and fast keep their names (Speed 1, 2 -> Gear 20, 10)
        let c = conversion(conn("a.e", "b.e", map(&[("stop", "halt")]))).unwrap();
        assert_eq!((c.integer(1), c.integer(2), c.integer(3)), (20, 10, 30));
        let e = error((&[], &[]), conn("a.e", "b.e", map(&[("fast", "slow")])));
        assert_eq!(
            e.to_string(),
            "connection a.e -> b.e: the <ssc:EnumerationMappingTransformation> leaves the item \"stop\" of a.e unmapped, and b.e has no item of that name (fast=10, slow=20, halt=30)"
        );
        let e = error((&[], &[]), conn("a.e", "b.e", map(&[("crawl", "halt")])));
        assert!(
            e.to_string()
                .contains("maps \"crawl\", which is not an item of a.e (slow=1, fast=2, stop=3)"),
            "{e}"
        );
        let e = error((&[], &[]), conn("a.e", "b.e", map(&[("stop", "park")])));
        assert!(
            e.to_string()
                .contains("maps to \"park\", which is not an item of b.e"),
            "{e}"
        );
        // an integer map between enumerations: every result must be a target item
        let c = conversion(conn(
            "a.e",
            "b.e",
            Some(Transformation::IntegerMap(vec![(1, 20), (2, 10), (3, 30)])),
        ))
        .unwrap();
        assert_eq!(c.integer(3), 30);
        let e = error(
            (&[], &[]),
            conn(
                "a.e",
                "b.e",
                Some(Transformation::IntegerMap(vec![(1, 20)])),
            ),
        );
        assert!(
            e.to_string()
                .contains("turns the item \"fast\" of a.e into 2, which is not a value of b.e"),
            "{e}"
        );
    }
}
