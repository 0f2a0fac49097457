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
    #[error("connection {connection}: component {component:?} has no variable {variable:?}")]
    UnknownVariable {
        connection: String,
        component: String,
        variable: String,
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
        reason: NotConvertible,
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
    #[error("algebraic loop {cycle}: connections {} form a cycle with no delayed connection; mark one as delayed with <ssd:Annotations><ssc:Annotation type=\"com.drape.delay\"/></ssd:Annotations>", connections.join(", "))]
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
            let Some(v) = c.info.variable(&k.name) else {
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

/// Checks all connections and derives the stepping order. Returns every problem found.
pub fn check(
    components: &[ComponentDecl<'_>],
    connections: &[ConnectionSpec],
) -> Result<Plan, Vec<ConnectionError>> {
    let mut errors = Vec::new();
    check_connectors(components, &mut errors);
    let find = |name: &str| components.iter().position(|c| c.name == name);
    let mut links = Vec::new();
    let mut inputs_seen: Vec<((usize, ValueRef, Space), String)> = Vec::new();
    for conn in connections {
        let cname = conn.to_string();
        let mut resolve = |ep: &crate::ssp::Endpoint| -> Option<(usize, &crate::slave::Variable)> {
            let Some(ci) = find(&ep.component) else {
                errors.push(ConnectionError::UnknownComponent {
                    connection: cname.clone(),
                    component: ep.component.clone(),
                });
                return None;
            };
            match components[ci].info.variable(&ep.variable) {
                Some(v) => Some((ci, v)),
                None => {
                    errors.push(ConnectionError::UnknownVariable {
                        connection: cname.clone(),
                        component: ep.component.clone(),
                        variable: ep.variable.clone(),
                    });
                    None
                }
            }
        };
        let from = resolve(&conn.from);
        let to = resolve(&conn.to);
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
    let order = match order(components, &links) {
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

/// Kahn's algorithm over non-delayed links, smallest declaration index first.
fn order(components: &[ComponentDecl<'_>], links: &[Link]) -> Result<Vec<usize>, ConnectionError> {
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
        let Some(next) = (0..n).find(|&i| !done[i] && indeg[i] == 0) else {
            return Err(find_cycle(components, links, &done));
        };
        done[next] = true;
        order.push(next);
        for &s in &succ[next] {
            indeg[s] -= 1;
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
