//! The same four models in a plain loop, no FMI: the in-process reference the master is
//! compared with (sections 1 and 1a).

use drape::{RunConfig, System};
use drape_export::{Causality, Ctx, Logger, Model, Table, Values, Var, VarType};
use std::path::Path;
use std::time::Instant;

trait DynModel {
    fn step(&mut self, v: &mut Values, t: f64, h: f64, ctx: &mut Ctx) -> Result<(), String>;
    fn outputs(&mut self, v: &mut Values);
}

struct Boxed<M: Model>(M);

impl<M: Model> DynModel for Boxed<M> {
    fn step(&mut self, v: &mut Values, t: f64, h: f64, ctx: &mut Ctx) -> Result<(), String> {
        self.0.do_step(v, t, h, ctx).map_err(|e| e.to_string())?;
        self.0.calculate_outputs(v);
        Ok(())
    }
    fn outputs(&mut self, v: &mut Values) {
        self.0.calculate_outputs(v);
    }
}

pub struct Comp {
    pub name: String,
    pub table: &'static Table,
    values: Values,
    model: Option<Box<dyn DynModel>>,
}

impl Comp {
    /// The output variables, in table order: the order `Plain::run` records them in.
    pub fn outputs(&self) -> impl Iterator<Item = &'static Var> {
        self.table
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }
}

/// Apply "comp.var: value [origin]" header lines (the effective parameters of a run).
fn apply_header(comp: &mut Comp, header: &[(String, String)]) -> Result<(), String> {
    for (k, v) in header {
        let Some(name) = k
            .strip_prefix("parameter ")
            .or_else(|| k.strip_prefix("start "))
        else {
            continue;
        };
        let Some((c, var)) = name.split_once('.') else {
            continue;
        };
        if c != comp.name {
            continue;
        }
        let text = v.rsplit_once(" [").map(|(a, _)| a).unwrap_or(v).trim();
        let Some(var) = comp.table.by_name(var) else {
            return Err(format!("{name}: not in the table"));
        };
        match var.ty {
            VarType::Real => comp
                .values
                .set_real(var, text.parse().map_err(|e| format!("{name}: {e}"))?),
            VarType::Integer | VarType::Enumeration(_) => {
                let first = text.split_whitespace().next().unwrap_or("");
                comp.values
                    .set_integer(var, first.parse().map_err(|e| format!("{name}: {e}"))?)
            }
            VarType::Boolean => comp.values.set_boolean(var, text == "true" || text == "1"),
            VarType::String => comp.values.set_string(var, text.trim_matches('"')),
        }
    }
    Ok(())
}

struct Link {
    from: usize,
    from_var: &'static Var,
    to: usize,
    to_var: &'static Var,
    delayed: bool,
}

/// Builds a model from its values (initialization).
type InitFn = fn(&Values, &mut Ctx) -> Result<Box<dyn DynModel>, String>;

pub struct Plain {
    pub comps: Vec<Comp>,
    links: Vec<Link>,
    h: f64,
    ticks: u64,
    /// When set, seconds spent in each component's step (inputs, do_step, outputs).
    pub profile: Option<Vec<f64>>,
}

fn comp_for(name: &str, model_id: &str) -> Result<(Comp, InitFn), String> {
    fn mk<M: Model>(v: &Values, ctx: &mut Ctx) -> Result<Box<dyn DynModel>, String> {
        let m = M::initialize(v, ctx).map_err(|e| e.to_string())?;
        Ok(Box::new(Boxed(m)))
    }
    let (table, init): (&'static Table, InitFn) = match model_id {
        "Vehicle" => (&vehicle::TABLE, mk::<vehicle::VehicleFmu>),
        "SensorSuite" => (&sensor_suite::TABLE, mk::<sensor_suite::SensorSuiteFmu>),
        "EstimatorController" => (
            &estimator_controller::TABLE,
            mk::<estimator_controller::EstimatorControllerFmu>,
        ),
        "Planner" => (&planner::TABLE, mk::<planner::PlannerFmu>),
        other => return Err(format!("no in-process model for {other}")),
    };
    Ok((
        Comp {
            name: name.to_string(),
            table,
            values: Values::from_table(table),
            model: None,
        },
        init,
    ))
}

/// The components of `spec` in stepping order, with the run's effective parameters.
fn components(
    spec: &drape::ssp::SystemSpec,
    header: &[(String, String)],
    order: &[&str],
) -> Result<(Vec<Comp>, Vec<InitFn>), String> {
    let mut comps = Vec::new();
    let mut inits = Vec::new();
    for name in order {
        let cs = spec
            .components
            .iter()
            .find(|c| c.name == *name)
            .ok_or(format!("no component {name}"))?;
        let id = Path::new(&cs.source)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("");
        let (mut c, init) = comp_for(name, id)?;
        apply_header(&mut c, header)?;
        comps.push(c);
        inits.push(init);
    }
    Ok((comps, inits))
}

/// The connections of `spec` between `comps`.
fn links(spec: &drape::ssp::SystemSpec, comps: &[Comp]) -> Result<Vec<Link>, String> {
    let idx = |n: &str| comps.iter().position(|c| c.name == n);
    let mut links = Vec::new();
    for con in &spec.connections {
        let (Some(f), Some(t)) = (idx(&con.from.component), idx(&con.to.component)) else {
            return Err("connection to an unknown component".into());
        };
        let fv = comps[f]
            .table
            .by_name(&con.from.variable)
            .ok_or("unknown variable")?;
        let tv = comps[t]
            .table
            .by_name(&con.to.variable)
            .ok_or("unknown variable")?;
        links.push(Link {
            from: f,
            from_var: fv,
            to: t,
            to_var: tv,
            delayed: con.delayed,
        });
    }
    Ok(links)
}

impl Plain {
    /// Build from the system file, with the effective parameters of `cfg`, stepping order
    /// and delayed links as the master documents them (docs/orchestrator.md).
    pub fn new(
        ssd: &Path,
        system: &System,
        cfg: &RunConfig,
        order: &[&str],
        h: f64,
        ticks: u64,
    ) -> Result<Plain, String> {
        let spec = drape::ssp::parse_ssd(ssd).map_err(|e| e.to_string())?;
        let header = system.header(cfg).map_err(|e| e.to_string())?;
        let (comps, inits) = components(&spec, &header, order)?;
        let links = links(&spec, &comps)?;
        let mut p = Plain {
            comps,
            links,
            h,
            ticks,
            profile: None,
        };
        p.initialize(&inits)?;
        Ok(p)
    }

    /// Initialization in stepping order: inputs from already-initialized sources.
    fn initialize(&mut self, inits: &[InitFn]) -> Result<(), String> {
        let log = Logger::silent("bench");
        for (i, init) in inits.iter().enumerate() {
            for l in self.links.iter().filter(|l| l.to == i && !l.delayed) {
                let x = self.comps[l.from].values.real(l.from_var);
                self.comps[i].values.set_real(l.to_var, x);
            }
            let mut ctx = Ctx::new(&log, None);
            let mut m = init(&self.comps[i].values, &mut ctx)?;
            // initial outputs, as the kit computes them at the end of initialization
            m.outputs(&mut self.comps[i].values);
            self.comps[i].model = Some(m);
        }
        Ok(())
    }

    /// Append the values of `outputs` (per component) to `cols`, one column each.
    fn record(&self, outputs: &[Vec<&'static Var>], cols: &mut [Vec<f64>]) {
        let mut k = 0;
        for (c, outs) in self.comps.iter().zip(outputs) {
            for v in outs {
                let x = match v.ty {
                    VarType::Real => c.values.real(v),
                    VarType::Integer | VarType::Enumeration(_) => c.values.integer(v) as f64,
                    VarType::Boolean => c.values.boolean(v) as i32 as f64,
                    VarType::String => f64::NAN,
                };
                cols[k].push(x);
                k += 1;
            }
        }
    }

    /// Run all ticks, recording every output of every component.
    pub fn run(&mut self) -> Result<Vec<Vec<f64>>, String> {
        let log = Logger::silent("bench");
        let outputs: Vec<Vec<&'static Var>> =
            self.comps.iter().map(|c| c.outputs().collect()).collect();
        let ncols: usize = outputs.iter().map(Vec::len).sum();
        let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(self.ticks as usize + 1); ncols];
        self.record(&outputs, &mut cols);
        let mut delayed: Vec<f64> = vec![0.0; self.links.len()];
        for k in 0..self.ticks {
            let t = k as f64 * self.h;
            for (j, l) in self.links.iter().enumerate() {
                if l.delayed {
                    delayed[j] = self.comps[l.from].values.real(l.from_var);
                }
            }
            for i in 0..self.comps.len() {
                let started = self.profile.is_some().then(Instant::now);
                for (j, l) in self.links.iter().enumerate() {
                    if l.to == i {
                        let x = if l.delayed {
                            delayed[j]
                        } else {
                            self.comps[l.from].values.real(l.from_var)
                        };
                        self.comps[i].values.set_real(l.to_var, x);
                    }
                }
                let c = &mut self.comps[i];
                let mut ctx = Ctx::new(&log, None);
                let m = c.model.as_mut().ok_or("not initialized")?;
                m.step(&mut c.values, t, self.h, &mut ctx)?;
                if let (Some(p), Some(t0)) = (self.profile.as_mut(), started) {
                    p[i] += t0.elapsed().as_secs_f64();
                }
            }
            self.record(&outputs, &mut cols);
        }
        Ok(cols)
    }
}
