//! `cargo xtask bench`: the performance report (bench/report.md, bench/report.json).
//!
//! Every comparison is measured side by side in this one process run, alternating A B A B,
//! and reported as min / median / max over the repetitions plus the per-pair ratio. No
//! figure here is asserted: the targets are printed next to the measurements.
//!
//! Usage: cargo bench -p drape --bench report -- [--quick] [--out DIR]

use drape::{LoadOptions, Recording, RunConfig, System};
use drape_export::{Ctx, Logger, Model, Table, Values, VarType};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// min / median / max of a sample.
#[derive(Debug, Clone, Copy)]
struct Spread {
    min: f64,
    median: f64,
    max: f64,
}

fn spread(xs: &[f64]) -> Spread {
    let mut v = xs.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    Spread {
        min: v[0],
        median,
        max: v[n - 1],
    }
}

fn fmt(s: Spread, unit: &str, scale: f64) -> String {
    format!(
        "{:.3} {unit} (min {:.3}, max {:.3})",
        s.median * scale,
        s.min * scale,
        s.max * scale
    )
}

/// CPU time of this process so far (user + system, all threads), in seconds.
fn process_cpu_s() -> f64 {
    // SAFETY: getrusage writes the struct it is given; a zeroed rusage is a valid value.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}

/// Time `a` and `b` alternately `reps` times (after one warm-up each).
fn pair(reps: usize, mut a: impl FnMut(), mut b: impl FnMut()) -> (Vec<f64>, Vec<f64>) {
    a();
    b();
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let t = Instant::now();
        a();
        ta.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        b();
        tb.push(t.elapsed().as_secs_f64());
    }
    (ta, tb)
}

// ---------------------------------------------------------------------------------------
// The same four models in a plain loop, no FMI: the in-process reference.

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

struct Comp {
    name: String,
    table: &'static Table,
    values: Values,
    model: Option<Box<dyn DynModel>>,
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
    from: (usize, usize), // (component, Real slot via var)
    from_var: &'static drape_export::Var,
    to: usize,
    to_var: &'static drape_export::Var,
    delayed: bool,
}

/// Builds a model from its values (initialization).
type InitFn = fn(&Values, &mut Ctx) -> Result<Box<dyn DynModel>, String>;

struct Plain {
    comps: Vec<Comp>,
    links: Vec<Link>,
    h: f64,
    ticks: u64,
    /// When set, seconds spent in each component's step (inputs, do_step, outputs).
    profile: Option<Vec<f64>>,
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

impl Plain {
    /// Build from the system file, with the effective parameters of `cfg`, stepping order
    /// and delayed links as the master documents them (docs/orchestrator.md).
    fn new(
        ssd: &Path,
        system: &System,
        cfg: &RunConfig,
        order: &[&str],
        h: f64,
        ticks: u64,
    ) -> Result<Plain, String> {
        let spec = drape::ssp::parse_ssd(ssd).map_err(|e| e.to_string())?;
        let header = system.header(cfg).map_err(|e| e.to_string())?;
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
            apply_header(&mut c, &header)?;
            comps.push(c);
            inits.push(init);
        }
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
                from: (f, 0),
                from_var: fv,
                to: t,
                to_var: tv,
                delayed: con.delayed,
            });
        }
        let mut p = Plain {
            comps,
            links,
            h,
            ticks,
            profile: None,
        };
        // Initialization in stepping order: inputs from already-initialized sources.
        let log = Logger::silent("bench");
        for (i, init) in inits.iter().enumerate() {
            for l in p.links.iter().filter(|l| l.to == i && !l.delayed) {
                let x = p.comps[l.from.0].values.real(l.from_var);
                p.comps[i].values.set_real(l.to_var, x);
            }
            let mut ctx = Ctx::new(&log, None);
            let mut m = init(&p.comps[i].values, &mut ctx)?;
            // initial outputs, as the kit computes them at the end of initialization
            m.outputs(&mut p.comps[i].values);
            p.comps[i].model = Some(m);
        }
        Ok(p)
    }

    /// Run all ticks, recording every output of every component.
    fn run(&mut self) -> Result<Vec<Vec<f64>>, String> {
        let log = Logger::silent("bench");
        let outputs: Vec<Vec<&'static drape_export::Var>> = self
            .comps
            .iter()
            .map(|c| {
                c.table
                    .variables
                    .iter()
                    .filter(|v| v.causality == drape_export::Causality::Output)
                    .collect()
            })
            .collect();
        let ncols: usize = outputs.iter().map(Vec::len).sum();
        let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(self.ticks as usize + 1); ncols];
        let record = |comps: &[Comp], cols: &mut Vec<Vec<f64>>| {
            let mut k = 0;
            for (c, outs) in comps.iter().zip(&outputs) {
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
        };
        record(&self.comps, &mut cols);
        let mut delayed: Vec<f64> = vec![0.0; self.links.len()];
        for k in 0..self.ticks {
            let t = k as f64 * self.h;
            for (j, l) in self.links.iter().enumerate() {
                if l.delayed {
                    delayed[j] = self.comps[l.from.0].values.real(l.from_var);
                }
            }
            for i in 0..self.comps.len() {
                let started = self.profile.is_some().then(Instant::now);
                for (j, l) in self.links.iter().enumerate() {
                    if l.to == i {
                        let x = if l.delayed {
                            delayed[j]
                        } else {
                            self.comps[l.from.0].values.real(l.from_var)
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
            record(&self.comps, &mut cols);
        }
        Ok(cols)
    }
}

// ---------------------------------------------------------------------------------------

struct Report {
    md: String,
    json: BTreeMap<String, serde_json::Value>,
}

impl Report {
    fn section(&mut self, title: &str) {
        self.md.push_str(&format!("\n## {title}\n\n"));
    }
    fn line(&mut self, s: &str) {
        self.md.push_str(s);
        self.md.push('\n');
        println!("{s}");
    }
    fn put(&mut self, key: &str, s: Spread) {
        self.json.insert(
            key.to_string(),
            serde_json::json!({"min": s.min, "median": s.median, "max": s.max}),
        );
    }
    fn put_value(&mut self, key: &str, v: serde_json::Value) {
        self.json.insert(key.to_string(), v);
    }
}

fn survey_vs_in_process(rep: &mut Report, reps: usize, stop: f64) -> Result<(), String> {
    let ssd = root().join("systems/auv_survey.ssd");
    let system = System::load(&ssd, &LoadOptions::from_env()).map_err(|e| e.to_string())?;
    let cfg = RunConfig::default().stop_time(stop);
    let h = 0.1;
    let ticks = (stop / h).round() as u64;
    let order = ["vehicle", "sensors", "planner", "controller"];
    // Correctness first: the plain loop must reproduce the master's recording.
    let rec: Recording = system.run_in_memory(&cfg).map_err(|e| e.to_string())?;
    let mut plain = Plain::new(&ssd, &system, &cfg, &order, h, ticks)?;
    let cols = plain.run()?;
    let mut max_diff = 0.0f64;
    let mut compared = 0;
    for (ci, c) in order.iter().enumerate() {
        let comp = &plain.comps[ci];
        let _ = c;
        for v in comp
            .table
            .variables
            .iter()
            .filter(|v| v.causality == drape_export::Causality::Output)
        {
            let name = format!("{}.{}", comp.name, v.name);
            let k = plain
                .comps
                .iter()
                .take(ci)
                .map(|c| {
                    c.table
                        .variables
                        .iter()
                        .filter(|v| v.causality == drape_export::Causality::Output)
                        .count()
                })
                .sum::<usize>()
                + comp
                    .table
                    .variables
                    .iter()
                    .filter(|v| v.causality == drape_export::Causality::Output)
                    .position(|x| x.name == v.name)
                    .unwrap_or(0);
            if let Some(col) = rec.column(&name) {
                for (a, b) in col.iter().zip(&cols[k]) {
                    if a.is_finite() && b.is_finite() {
                        max_diff = max_diff.max((a - b).abs());
                    }
                }
                compared += 1;
            }
        }
    }
    rep.section(
        "1. Default survey: our master through the FMUs vs the same models in a plain loop",
    );
    rep.line(&format!(
        "System `systems/auv_survey.ssd`, {stop} s = {ticks} steps, all outputs recorded in memory. \
         The plain loop links the four model crates as rlibs and calls `Model::do_step` directly \
         with the master's stepping order and delayed connection (no FMI, no dlopen). \
         It reproduces the master's {compared} output columns with max |difference| = {max_diff:e}."
    ));
    rep.put_value("survey_plain_max_abs_diff", serde_json::json!(max_diff));
    rep.put_value("survey_steps", serde_json::json!(ticks));
    if reps == 0 {
        return Ok(());
    }
    let (ta, tb) = pair(
        reps,
        || {
            let _ = system.run_in_memory(&cfg);
        },
        || {
            if let Ok(mut p) = Plain::new(&ssd, &system, &cfg, &order, h, ticks) {
                let _ = p.run();
            }
        },
    );
    let ratio: Vec<f64> = ta.iter().zip(&tb).map(|(a, b)| a / b).collect();
    let (sa, sb, sr) = (spread(&ta), spread(&tb), spread(&ratio));
    rep.line("");
    rep.line(&format!("| | wall time ({reps} reps) | per step |"));
    rep.line("|---|---|---|");
    rep.line(&format!(
        "| master + FMUs | {} | {:.2} µs |",
        fmt(sa, "ms", 1e3),
        sa.median / ticks as f64 * 1e6
    ));
    rep.line(&format!(
        "| plain loop | {} | {:.2} µs |",
        fmt(sb, "ms", 1e3),
        sb.median / ticks as f64 * 1e6
    ));
    rep.line(&format!(
        "\n**Ratio master/plain: {:.3}** (min {:.3}, max {:.3}); target ≤ 1.15.",
        sr.median, sr.min, sr.max
    ));
    rep.put("survey_master_s", sa);
    rep.put("survey_plain_s", sb);
    rep.put("survey_ratio_master_over_plain", sr);
    rep.put_value("survey_plain_max_abs_diff", serde_json::json!(max_diff));
    Ok(())
}

/// Per-model cost of one closed-loop step in the plain loop: each component's step timed
/// with `Instant` (inputs, `do_step`, `calculate_outputs`), the cost of an empty timed
/// interval subtracted. Best of `reps` runs per model.
fn plain_profile(rep: &mut Report, reps: usize, stop: f64) -> Result<(), String> {
    let ssd = root().join("systems/auv_survey.ssd");
    let system = System::load(&ssd, &LoadOptions::from_env()).map_err(|e| e.to_string())?;
    let h = 0.1;
    let ticks = (stop / h).round() as u64;
    let order = ["vehicle", "sensors", "planner", "controller"];
    // An empty interval: what one measurement itself costs.
    let empty = {
        let n = 100_000;
        let mut acc = 0.0;
        for _ in 0..n {
            let t = Instant::now();
            acc += t.elapsed().as_secs_f64();
        }
        acc / n as f64
    };
    rep.section("1a. Where a plain-loop step goes, per model");
    rep.line(&format!(
        "The plain loop of section 1 with each component's step timed (set its inputs, `do_step`, `calculate_outputs`), {} s = {ticks} steps, best of {reps} runs per model; the cost of a timed empty interval ({:.0} ns) subtracted. Planner modes: the SSD's default and `smoothed`.\n",
        stop,
        empty * 1e9
    ));
    rep.line("| model | ns/step, default system | ns/step, planner smoothed |");
    rep.line("|---|---|---|");
    let mut rows = vec![[f64::INFINITY; 2]; order.len()];
    for (k, mode) in [None, Some("smoothed")].into_iter().enumerate() {
        let mut cfg = RunConfig::default().stop_time(stop);
        if let Some(m) = mode {
            cfg = cfg.set("planner.mode", m);
        }
        for _ in 0..reps {
            let mut p = Plain::new(&ssd, &system, &cfg, &order, h, ticks)?;
            p.profile = Some(vec![0.0; order.len()]);
            p.run()?;
            for (i, s) in p.profile.unwrap_or_default().iter().enumerate() {
                let ns = (s / ticks as f64 - empty) * 1e9;
                rows[i][k] = rows[i][k].min(ns);
            }
        }
    }
    let mut json = serde_json::Map::new();
    for (name, r) in order.iter().zip(&rows) {
        rep.line(&format!("| {name} | {:.0} | {:.0} |", r[0], r[1]));
        json.insert(
            name.to_string(),
            serde_json::json!({"default": r[0], "smoothed": r[1]}),
        );
    }
    rep.put_value("plain_profile_ns_per_step", serde_json::Value::Object(json));
    Ok(())
}

fn chain_ssd(dir: &Path, n: usize) -> Result<PathBuf, String> {
    let fmu = root().join("target/fmus/PassThrough.fmu");
    let fmu = fmu
        .canonicalize()
        .map_err(|e| format!("{}: {e}", fmu.display()))?;
    let mut comps = String::new();
    let mut cons = String::new();
    for i in 0..n {
        comps.push_str(&format!(
            r#"      <ssd:Component name="p{i}" source="{}" type="application/x-fmu-sharedlibrary">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
"#,
            fmu.display()
        ));
        if i > 0 {
            cons.push_str(&format!(
                r#"      <ssd:Connection startElement="p{}" startConnector="y" endElement="p{i}" endConnector="u"/>
"#,
                i - 1
            ));
        }
    }
    let text = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="chain{n}">
  <ssd:System name="chain{n}">
    <ssd:Elements>
{comps}    </ssd:Elements>
    <ssd:Connections>
{cons}    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.1"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#
    );
    let p = dir.join(format!("chain{n}.ssd"));
    std::fs::write(&p, text).map_err(|e| e.to_string())?;
    Ok(p)
}

fn overhead(rep: &mut Report, reps: usize, steps: u64) -> Result<(), String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let small = System::load(&chain_ssd(dir.path(), 1)?, &LoadOptions::from_env())
        .map_err(|e| e.to_string())?;
    let big = System::load(&chain_ssd(dir.path(), 9)?, &LoadOptions::from_env())
        .map_err(|e| e.to_string())?;
    let stop = steps as f64 * 0.1;
    let cfg = RunConfig::default()
        .stop_time(stop)
        .base_step(0.1)
        .columns(vec![]);
    let (t1, t9) = pair(
        reps,
        || {
            let _ = small.run_in_memory(&cfg);
        },
        || {
            let _ = big.run_in_memory(&cfg);
        },
    );
    let per: Vec<f64> = t1
        .iter()
        .zip(&t9)
        .map(|(a, b)| (b - a) / (8.0 * steps as f64))
        .collect();
    let s = spread(&per);
    let s1 = spread(&t1);
    rep.section("2. Master overhead per component per step (PassThrough FMUs)");
    rep.line(&format!(
        "Chains of 1 and 9 PassThrough FMUs (y = u, built with the export kit), {steps} steps, \
         nothing recorded. The marginal cost of one component-step, (t9 − t1)/(8·steps), \
         covers the master (set inputs, doStep, get outputs: three FMI calls) and the kit's \
         shell (state checks, panic boundary, value lookup)."
    ));
    rep.line(&format!(
        "\n**{:.0} ns per component per step** (min {:.0}, max {:.0}); one-component run: {} per step.",
        s.median * 1e9,
        s.min * 1e9,
        s.max * 1e9,
        fmt(
            Spread {
                min: s1.min / steps as f64,
                median: s1.median / steps as f64,
                max: s1.max / steps as f64
            },
            "µs",
            1e6
        )
    ));
    rep.put(
        "overhead_ns_per_component_step",
        Spread {
            min: s.min * 1e9,
            median: s.median * 1e9,
            max: s.max * 1e9,
        },
    );
    Ok(())
}

/// Peak RSS (kB) of a child process, from wait4's rusage.
fn peak_rss_kb(cmd: &mut Command) -> Result<(i64, f64), String> {
    let t = Instant::now();
    let child = cmd.spawn().map_err(|e| format!("{cmd:?}: {e}"))?;
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: plain wait4 on our own child; rusage is a POD out-parameter.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
    if r != pid {
        return Err("wait4 failed".into());
    }
    if !(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0) {
        return Err(format!("{cmd:?} failed with status {status}"));
    }
    std::mem::forget(child);
    Ok((ru.ru_maxrss, t.elapsed().as_secs_f64()))
}

fn memory(rep: &mut Report, hours: &[f64]) -> Result<(), String> {
    let drape = root().join("target/release/drape");
    if !drape.exists() {
        return Err(format!(
            "{} missing: cargo build --release -p drape",
            drape.display()
        ));
    }
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    rep.section("5. Peak memory of long surveys streaming to CSV");
    rep.line("`drape run systems/auv_survey.ssd` with the seafloor extended to cover the track, every output streamed to CSV; peak RSS from wait4(2).\n");
    rep.line("| duration | steps | peak RSS | CSV size | wall |");
    rep.line("|---|---|---|---|---|");
    let mut rss = Vec::new();
    for &hr in hours {
        let stop = hr * 3600.0;
        let out = dir.path().join(format!("run{hr}.csv"));
        let (kb, wall) = peak_rss_kb(
            Command::new(&drape)
                .arg("run")
                .arg(root().join("systems/auv_survey.ssd"))
                .args(["--stop-time", &format!("{stop}"), "--quiet", "-o"])
                .arg(&out)
                .args([
                    "--set",
                    &format!("sensors.seafloor_x_max={}", stop + 2000.0),
                ]),
        )?;
        let size = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
        let _ = std::fs::remove_file(&out);
        rep.line(&format!(
            "| {hr} h | {} | {:.1} MB | {:.0} MB | {wall:.1} s |",
            (stop / 0.1) as u64,
            kb as f64 / 1024.0,
            size as f64 / 1e6
        ));
        rss.push((hr, kb));
    }
    if let (Some(a), Some(b)) = (rss.first(), rss.last()) {
        rep.line(&format!(
            "\nGrowth from {} h to {} h: {:+.1} MB; target: under 100 MB and not growing with duration.",
            a.0,
            b.0,
            (b.1 - a.1) as f64 / 1024.0
        ));
        rep.put_value(
            "peak_rss_mb",
            serde_json::json!(rss
                .iter()
                .map(|(h, kb)| serde_json::json!({"hours": h, "mb": *kb as f64 / 1024.0}))
                .collect::<Vec<_>>()),
        );
    }
    Ok(())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    // `cargo bench` passes --bench; `cargo test --all-targets` runs this binary without it.
    // Then only the correctness half of section 1 runs, as a test: the plain in-process loop
    // must reproduce the master's recording, or the comparison would be meaningless.
    if !args.iter().any(|a| a == "--bench") {
        let mut rep = Report {
            md: String::new(),
            json: BTreeMap::new(),
        };
        match survey_vs_in_process(&mut rep, 0, 50.0) {
            Ok(()) => {
                let d = rep
                    .json
                    .get("survey_plain_max_abs_diff")
                    .and_then(|v| v.as_f64());
                match d {
                    Some(d) if d <= 1e-9 => {
                        println!("test plain_loop_reproduces_the_master ... ok (max diff {d:e})")
                    }
                    other => {
                        eprintln!("plain loop differs from the master: {other:?}");
                        std::process::exit(1);
                    }
                }
            }
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        }
        return;
    }
    // `--targets DIR`: rebuild the targets section of DIR/report.md from DIR/report.json.
    if let Some(dir) = args
        .iter()
        .position(|a| a == "--targets")
        .and_then(|i| args.get(i + 1))
    {
        let dir = PathBuf::from(dir);
        let read = |n: &str| std::fs::read_to_string(dir.join(n));
        let (Ok(md), Ok(js)) = (read("report.md"), read("report.json")) else {
            eprintln!("bench: {}: report.md and report.json needed", dir.display());
            std::process::exit(2);
        };
        let Ok(json) = serde_json::from_str::<BTreeMap<String, serde_json::Value>>(&js) else {
            eprintln!("bench: {}: report.json is not a JSON object", dir.display());
            std::process::exit(2);
        };
        let kept = match md.find("\n## Targets") {
            Some(i) => {
                let rest = &md[i + 1..];
                let end = rest[3..].find("\n## ").map(|j| i + 1 + 3 + j + 1);
                format!("{}{}", &md[..i], end.map(|e| &md[e - 1..]).unwrap_or(""))
            }
            None => md,
        };
        let md = match kept.find("\n## Not measured") {
            Some(i) => format!("{}{}{}", &kept[..i], targets(&json), &kept[i..]),
            None => format!("{kept}{}", targets(&json)),
        };
        if let Err(e) = std::fs::write(dir.join("report.md"), md) {
            eprintln!("bench: {}: {e}", dir.display());
            std::process::exit(1);
        }
        return;
    }
    let quick = args.iter().any(|a| a == "--quick");
    let out = args
        .iter()
        .position(|a| a == "--out")
        .and_then(|i| args.get(i + 1))
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("bench"));
    let reps = if quick { 3 } else { 9 };
    let mut rep = Report {
        md: String::from("# drape performance report\n\nGenerated by `cargo xtask bench` (benches/report.rs). All timings in one process run, alternating A/B; medians with min/max over repetitions. Machine: shared, noisy; trust ratios over absolute times.\n"),
        json: BTreeMap::new(),
    };
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    rep.line(&format!(
        "\nLoad average at start: {} (2 cores); `--quick`: {quick}.",
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    ));
    let mut failures = Vec::new();
    // `--only scaleout | survey | profile | overhead | libcosim | packages`: one section alone (write it with --out).
    let only = args
        .iter()
        .position(|a| a == "--only")
        .and_then(|i| args.get(i + 1));
    if let Some(o) = only {
        // `survey` and `overhead` are for profiling one section (e.g. under perf).
        let r = match o.as_str() {
            "scaleout" => dask_scaleout(&mut rep, quick),
            "survey" => survey_vs_in_process(&mut rep, reps, if quick { 200.0 } else { 1000.0 }),
            "breakdown" => run_breakdown(&mut rep, quick),
            "overhead" => overhead(&mut rep, reps, if quick { 2000 } else { 20000 }),
            "profile" => plain_profile(&mut rep, reps, if quick { 200.0 } else { 1000.0 }),
            "libcosim" => libcosim_peer(&mut rep, 2, if quick { 2000 } else { 10000 }),
            "packages" => csv_and_packages(&mut rep, 3, if quick { 200.0 } else { 1000.0 }),
            _ => {
                eprintln!(
                    "bench: --only takes `scaleout`, `survey`, `breakdown`, `profile`, `overhead`, `libcosim` or `packages`"
                );
                std::process::exit(2);
            }
        };
        if let Err(e) = r {
            failures.push(format!("{o}: {e}"));
        }
    } else {
        all_sections(&mut rep, quick, reps, &mut failures);
    }
    if only.is_none() {
        rep.md.push_str(&targets(&rep.json));
    }
    if !failures.is_empty() {
        rep.section("Not measured");
        for f in &failures {
            rep.line(&format!("- {f}"));
        }
    }
    write_report(&out, &rep);
    if !failures.is_empty() {
        std::process::exit(1);
    }
}

/// The last section: every target of the performance issue against this run's figure, met
/// or missed, and for a miss the measurements of this report that explain it. Built from
/// the JSON only, so `--targets DIR` rebuilds it for a saved report.
fn targets(j: &BTreeMap<String, serde_json::Value>) -> String {
    let get = |k: &str, f: &str| j.get(k).and_then(|v| v.get(f)).and_then(|v| v.as_f64());
    let med = |k: &str| get(k, "median");
    let one = |k: &str| j.get(k).and_then(|v| v.as_f64());
    let range =
        |k: &str, scale: f64, digits: usize| match (get(k, "median"), get(k, "min"), get(k, "max"))
        {
            (Some(m), Some(a), Some(b)) => format!(
                "{:.d$} ({:.d$}–{:.d$})",
                m * scale,
                a * scale,
                b * scale,
                d = digits
            ),
            _ => "not measured".into(),
        };
    let prof = |model: &str| {
        j.get("plain_profile_ns_per_step")
            .and_then(|v| v.get(model))
            .and_then(|v| v.get("default"))
            .and_then(|v| v.as_f64())
            .unwrap_or(f64::NAN)
    };
    let steps = one("survey_steps").unwrap_or(f64::NAN);
    let per_step = |k: &str| med(k).map(|t| t / steps * 1e6);
    let (master, plain) = (per_step("survey_master_s"), per_step("survey_plain_s"));
    let ov = med("overhead_ns_per_component_step");
    let (sim, red) = (
        med("run_simulate_ms_constant_depth"),
        med("run_reduce_ms_constant_depth"),
    );
    let (sim_s, red_s) = (
        med("run_simulate_ms_smoothed"),
        med("run_reduce_ms_smoothed"),
    );
    let f = |x: Option<f64>, d: usize| x.map_or("?".into(), |x| format!("{x:.d$}"));
    let models = format!(
        "the models alone take {} µs per step (section 1a: SensorSuite {:.0}, Vehicle {:.0}, EstimatorController {:.0}, Planner {:.0} ns)",
        f(plain, 2),
        prof("sensors"),
        prof("vehicle"),
        prof("controller"),
        prof("planner")
    );
    let fmi = format!(
        "the master and the FMI shell add {} ns per component-step (section 2), × 4 components",
        f(ov, 0)
    );
    // (figure, measured, met, target, why when missed)
    let rows: Vec<(&str, String, Option<bool>, &str, String)> = vec![
        (
            "survey run CPU, default mix, 2000 s track, one thread (section 4)",
            format!("{} ms", range("run_cpu_ms_mix", 1.0, 1)),
            med("run_cpu_ms_mix").map(|m| m <= 25.0),
            "≤ 25 ms",
            format!(
                "section 4a: a run is {} ms of simulation through the FMUs ({} steps at the closed loop's cost, below) and {} ms of reduction (every response estimate); either alone is near or above the target",
                f(sim, 1),
                f(one("run_steps"), 0),
                f(red, 1)
            ),
        ),
        (
            "survey run CPU, smoothed planner (section 4)",
            format!("{} ms", range("run_cpu_ms_smoothed", 1.0, 1)),
            med("run_cpu_ms_smoothed").map(|m| m <= 30.0),
            "≤ 30 ms",
            format!("section 4a: {} ms simulation + {} ms reduction", f(sim_s, 1), f(red_s, 1)),
        ),
        (
            "closed loop through FMI per step, four FMUs (section 1)",
            format!("{} µs", f(master, 2)),
            master.map(|m| m <= 1.0),
            "≤ 1.0 µs",
            format!("{models}; {fmi}"),
        ),
        (
            "master + FMI overhead per component-step (section 2)",
            format!("{} ns", range("overhead_ns_per_component_step", 1.0, 0)),
            ov.map(|m| m <= 100.0),
            "≤ 100 ns",
            "PassThrough chains: the master's three FMI calls per component and the shell's checks".into(),
        ),
        (
            "master through the FMUs / plain loop (section 1)",
            format!("{}×", range("survey_ratio_master_over_plain", 1.0, 3)),
            med("survey_ratio_master_over_plain").map(|m| m <= 1.15),
            "≤ 1.15×",
            format!(
                "{models}, so 1.15× leaves {} µs per step for FMI; {fmi} = {} µs",
                f(plain.map(|p| 0.15 * p), 2),
                f(ov.map(|o| 4.0 * o / 1e3), 2)
            ),
        ),
        (
            "`drape run` CSV output per step, 28 columns, wall (section 9)",
            format!("{} ns", range("csv_output_per_step_s", 1e9, 0)),
            med("csv_output_per_step_s").map(|m| m <= 1e-6),
            "≤ 1 µs",
            format!(
                "formatting runs on the observer's writer thread; its CPU, {} ns per step, shows when no core is free",
                f(med("csv_output_cpu_per_step_s").map(|c| c * 1e9), 0)
            ),
        ),
        (
            "largest packaged FMU (section 9)",
            format!("{} kB", f(one("fmu_largest_bytes").map(|b| b / 1e3), 0)),
            one("fmu_largest_bytes").map(|b| b <= 1e6),
            "≤ 1 MB",
            String::new(),
        ),
        (
            "opening all five FMUs, warm unpack cache (section 9)",
            format!("{} ms", range("fmu_open_all_s", 1e3, 1)),
            med("fmu_open_all_s").map(|m| m <= 5e-3),
            "≤ 5 ms",
            String::new(),
        ),
        (
            "48-run sweep, 2 threads / 1 thread (section 4)",
            format!("{}×", range("sweep_speedup_2_threads", 1.0, 2)),
            med("sweep_speedup_2_threads").map(|m| m >= 1.8),
            "≥ 1.8×",
            "whole processes of 2–4 s: the serial start-up and report (noise floor, figures) weigh".into(),
        ),
        (
            "full 600-run study on 2 threads (section 4)",
            format!("{} s", f(one("full_study_600_runs_s"), 1)),
            one("full_study_600_runs_s").map(|t| t < 60.0),
            "< 60 s",
            String::new(),
        ),
        (
            "`drape survey --seeds 100` on 2 threads, wall (section 4)",
            format!("{} s", f(one("seeds100_survey_s"), 1)),
            None,
            "reported",
            String::new(),
        ),
        (
            "default survey (`drape survey`) on 2 threads, wall (section 7)",
            format!(
                "{} s, {} runs",
                range("default_survey_2_threads_s", 1.0, 1),
                f(one("default_survey_runs"), 0)
            ),
            None,
            "reported",
            String::new(),
        ),
        (
            "optimal planner run / smoothed (section 6)",
            format!("{}×", range("optimal_vs_smoothed_run_ratio", 1.0, 2)),
            med("optimal_vs_smoothed_run_ratio").map(|m| m <= 2.0),
            "≤ 2×",
            String::new(),
        ),
        (
            "Dask LocalCluster, 1 worker / 2 workers (section 7)",
            format!("{}×", range("dask_1_over_2_workers", 1.0, 2)),
            med("dask_1_over_2_workers").map(|m| m >= 1.8),
            "≥ 1.8×",
            "the serial part (Dask import, cluster start and stop, plan, merge) against ~15 s of runs".into(),
        ),
        (
            "Dask 2 workers / `drape survey` on 2 threads (section 7)",
            format!("{}×", range("dask_2_workers_over_rayon", 1.0, 2)),
            med("dask_2_workers_over_rayon").map(|m| m <= 1.1),
            "≤ 1.1×",
            "fixed costs a 15 s survey cannot amortise: importing Dask and starting and stopping the cluster, the plan, a round trip per chunk, the merge (docs/scale-out.md times them piece by piece)".into(),
        ),
        (
            "fmpy FMU2Slave master / drape, per step (section 3)",
            format!("{}×", range("python_over_drape_per_step", 1.0, 0)),
            med("python_over_drape_per_step").map(|m| m >= 100.0),
            "≥ 100×",
            "drape's side includes formatting 28 CSV columns per step; fmpy pays its ctypes calls".into(),
        ),
        (
            "libcosim / drape `--jacobi`, per step (section 8)",
            format!("{}×", range("libcosim_over_drape", 1.0, 1)),
            None,
            "reported",
            String::new(),
        ),
        (
            "drape per component-step on the packed SSP (section 8)",
            format!("{} ns", range("drape_jacobi_overhead_ns_per_component_step", 1.0, 0)),
            med("drape_jacobi_overhead_ns_per_component_step").map(|m| m <= 100.0),
            "≤ 100 ns",
            "PassThrough chains through `--jacobi` on a busy machine (compare section 2)".into(),
        ),
    ];
    let mut md = String::from(
        "\n## Targets\n\nEvery target against this run's figure (medians, min–max); for a miss, what in this report explains it.\n\n| figure | measured | target | | why (for a miss) |\n|---|---|---|---|---|\n",
    );
    for (figure, measured, met, target, why) in rows {
        let (verdict, why) = match met {
            Some(true) => ("met", String::new()),
            Some(false) => ("**missed**", why),
            None => ("", String::new()),
        };
        md += &format!("| {figure} | {measured} | {target} | {verdict} | {why} |\n");
    }
    md
}

/// Sections 1–7.
fn all_sections(rep: &mut Report, quick: bool, reps: usize, failures: &mut Vec<String>) {
    if let Err(e) = survey_vs_in_process(rep, reps, if quick { 200.0 } else { 1000.0 }) {
        failures.push(format!("survey vs in-process: {e}"));
    }
    if let Err(e) = plain_profile(rep, reps, if quick { 200.0 } else { 1000.0 }) {
        failures.push(format!("plain-loop profile: {e}"));
    }
    if let Err(e) = overhead(rep, reps, if quick { 2000 } else { 20000 }) {
        failures.push(format!("overhead: {e}"));
    }
    let hours: &[f64] = if quick { &[0.1, 0.2] } else { &[1.0, 10.0] };
    if let Err(e) = memory(rep, hours) {
        failures.push(format!("memory: {e}"));
    }
    extra_sections(rep, quick, failures);
}

/// Write report.md and report.json into `out`.
fn write_report(out: &Path, rep: &Report) {
    let _ = std::fs::create_dir_all(out);
    let write = |name: &str, data: &[u8]| {
        let p = out.join(name);
        match std::fs::File::create(&p).and_then(|mut f| f.write_all(data)) {
            Ok(()) => eprintln!("bench: wrote {}", p.display()),
            Err(e) => eprintln!("bench: {}: {e}", p.display()),
        }
    };
    write("report.md", rep.md.as_bytes());
    write(
        "report.json",
        serde_json::to_string_pretty(&rep.json)
            .unwrap_or_default()
            .as_bytes(),
    );
}

/// Sections that need other tools (the Python master, the case-study sweep).
fn extra_sections(rep: &mut Report, quick: bool, failures: &mut Vec<String>) {
    let stops = if quick { (10.0, 60.0) } else { (100.0, 1000.0) };
    if let Err(e) = python_master(rep, if quick { 1 } else { 3 }, stops) {
        failures.push(format!("fmpy master: {e}"));
    }
    if let Err(e) = sweep(rep, quick) {
        failures.push(format!("sweep: {e}"));
    }
    if let Err(e) = run_breakdown(rep, quick) {
        failures.push(format!("survey run breakdown: {e}"));
    }
    if let Err(e) = optimal_planner(rep, quick) {
        failures.push(format!("optimal planner: {e}"));
    }
    if let Err(e) = dask_scaleout(rep, quick) {
        failures.push(format!("Dask scale-out: {e}"));
    }
    if let Err(e) = libcosim_peer(
        rep,
        if quick { 2 } else { 5 },
        if quick { 2000 } else { 10000 },
    ) {
        failures.push(format!("libcosim: {e}"));
    }
    if let Err(e) = csv_and_packages(
        rep,
        if quick { 3 } else { 9 },
        if quick { 200.0 } else { 1000.0 },
    ) {
        failures.push(format!("CSV output and packaged FMUs: {e}"));
    }
}

/// Section 4a: where one survey run's time goes, from the runner's own timers: the
/// simulation through the FMUs (`RunResult::simulate_s`: world, system run, recording) and
/// the rest of the run (`elapsed_s` − that: the reduction with every response the survey
/// estimates). In process, one thread, default track; each planner's calibration flight is
/// flown by a first, untimed run.
fn run_breakdown(rep: &mut Report, quick: bool) -> Result<(), String> {
    use drape::survey::report::prepare;
    let sv = prepare(
        "magma_chamber",
        None,
        &root().join("systems/auv_survey.ssd"),
        &LoadOptions::from_env(),
    )
    .map_err(|e| e.to_string())?;
    let seeds: u32 = if quick { 1 } else { 4 };
    let track = sv.scenario.track.length;
    let duration = track / sv.scenario.track.speed;
    // The system's 10 Hz communication step.
    rep.put_value("run_steps", serde_json::json!((duration / 0.1).round()));
    rep.section("4a. Where a survey run's time goes: simulation against reduction");
    let mut rows = String::new();
    for planner in ["constant_depth", "constant_altitude", "smoothed", "optimal"] {
        let run = |seed: u32| {
            sv.run(&sv.spec(0, planner, true, "interval_mean", seed))
                .map_err(|e| e.to_string())
        };
        run(seeds + 1)?;
        let (mut sim, mut rest) = (Vec::new(), Vec::new());
        for seed in 1..=seeds {
            let r = run(seed)?;
            sim.push(r.simulate_s * 1e3);
            rest.push((r.elapsed_s - r.simulate_s) * 1e3);
        }
        let (a, b) = (spread(&sim), spread(&rest));
        rows += &format!(
            "| {planner} | {:.1} ({:.1}–{:.1}) | {:.1} ({:.1}–{:.1}) | {:.1} |\n",
            a.median,
            a.min,
            a.max,
            b.median,
            b.min,
            b.max,
            a.median + b.median
        );
        rep.put(&format!("run_simulate_ms_{planner}"), a);
        rep.put(&format!("run_reduce_ms_{planner}"), b);
    }
    rep.line(&format!(
        "One run of the default survey (magma chamber, {track} m track = {duration} s, estimator on, `interval_mean`, every gravimeter response the survey estimates by default), in process on one thread, seeds 1..={seeds} per planner, medians with min–max, timed by the runner itself: the simulation through the four FMUs (world built, system run, every needed column recorded) and the reduction after it (alignment, VIGA, stencils, filters, response estimates).\n\n\
         | planner | simulation, ms | reduction, ms | run, ms |\n|---|---|---|---|\n{rows}"
    ));
    Ok(())
}

/// Section 9: what `drape run` adds for its CSV (the same run to a CSV file against in
/// memory, every output column, side by side), and the packaged FMUs' sizes and load time.
fn csv_and_packages(rep: &mut Report, reps: usize, stop: f64) -> Result<(), String> {
    use drape::observer::{CsvObserver, MemoryObserver};
    let ssd = root().join("systems/auv_survey.ssd");
    let system = System::load(&ssd, &LoadOptions::from_env()).map_err(|e| e.to_string())?;
    let cfg = RunConfig::default().stop_time(stop);
    let ticks = (stop / 0.1).round();
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let path = dir.path().join("run.csv");
    let header = system.header(&cfg).map_err(|e| e.to_string())?;
    let mut columns = 0;
    // Wall time from `pair`, and the process's CPU time (all threads: the CSV writer's too).
    let (mut ca, mut cb) = (Vec::new(), Vec::new());
    let (ta, tb) = pair(
        reps,
        || {
            let c = process_cpu_s();
            if let Ok(f) = std::fs::File::create(&path) {
                let mut csv = CsvObserver::from_writer(&path, Box::new(f), header.clone());
                let _ = system.run(&cfg, &mut [&mut csv]);
            }
            ca.push(process_cpu_s() - c);
        },
        || {
            let c = process_cpu_s();
            let mut mem = MemoryObserver::new();
            let _ = system.run(&cfg, &mut [&mut mem]);
            columns = mem.into_recording().names.len();
            cb.push(process_cpu_s() - c);
        },
    );
    // `pair` runs each once more first (a warm-up): its CPU times are left out.
    let (ca, cb) = (&ca[1..], &cb[1..]);
    let extra: Vec<f64> = ta.iter().zip(&tb).map(|(a, b)| (a - b) / ticks).collect();
    let extra_cpu: Vec<f64> = ca.iter().zip(cb).map(|(a, b)| (a - b) / ticks).collect();
    let (sa, sb, se, sc) = (spread(&ta), spread(&tb), spread(&extra), spread(&extra_cpu));
    rep.section("9. Result CSV, packaged FMUs");
    rep.line(&format!(
        "`systems/auv_survey.ssd`, {stop} s = {ticks} steps, every one of the {columns} columns, {reps} pairs side by side: to a CSV file (`CsvObserver`, what `drape run` writes: the master's thread copies each row into a batch, the observer's writer thread formats and writes) {}, in memory {}. \
         **CSV output: {:.0} ns per step** of wall time (min {:.0}, max {:.0}); target ≤ 1 µs. \
         The CPU time it adds, both threads together: {:.0} ns per step (min {:.0}, max {:.0}).",
        fmt(sa, "ms", 1e3),
        fmt(sb, "ms", 1e3),
        se.median * 1e9,
        se.min * 1e9,
        se.max * 1e9,
        sc.median * 1e9,
        sc.min * 1e9,
        sc.max * 1e9
    ));
    rep.put("csv_output_per_step_s", se);
    rep.put("csv_output_cpu_per_step_s", sc);
    let fmus = root().join("target/fmus");
    let mut packages: Vec<PathBuf> = std::fs::read_dir(&fmus)
        .map_err(|e| format!("{}: {e}", fmus.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
        .collect();
    packages.sort();
    // Side by side: the unpack cache warm (a fresh cache directory, filled by a first open)
    // and off (every open unzips into its own temporary directory).
    use drape::fmu::{Fmu, UnpackCache, UnzipLimits};
    let cache_dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let warm = UnpackCache::Dir(cache_dir.path().to_owned());
    let open_all = |cache: &UnpackCache| -> Result<(), String> {
        for p in &packages {
            Fmu::open_in(p, &UnzipLimits::default(), cache).map_err(|e| e.to_string())?;
        }
        Ok(())
    };
    open_all(&warm)?;
    let (mut loads, mut cold) = (Vec::new(), Vec::new());
    for _ in 0..reps.max(3) {
        let t = Instant::now();
        open_all(&warm)?;
        loads.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        open_all(&UnpackCache::Off)?;
        cold.push(t.elapsed().as_secs_f64());
    }
    let sc = spread(&cold);
    let sl = spread(&loads);
    rep.line("");
    rep.line("| FMU | packaged size |");
    rep.line("|---|---|");
    let mut largest: u64 = 0;
    for p in &packages {
        let bytes = std::fs::metadata(p).map_err(|e| e.to_string())?.len();
        largest = largest.max(bytes);
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        rep.line(&format!("| {name} | {:.0} kB |", bytes as f64 / 1e3));
    }
    rep.line(&format!(
        "\nLargest {:.0} kB; target ≤ 1 MB each. **Opening all {} (hash, model description, checks) from the warm unpack cache: {:.1} ms** (min {:.1}, max {:.1}, {} reps); target ≤ 5 ms. With the cache off (unzip into a temporary directory, removed after): {:.1} ms (min {:.1}, max {:.1}), {:.1}× the warm open.",
        largest as f64 / 1e3,
        packages.len(),
        sl.median * 1e3,
        sl.min * 1e3,
        sl.max * 1e3,
        loads.len(),
        sc.median * 1e3,
        sc.min * 1e3,
        sc.max * 1e3,
        sc.median / sl.median
    ));
    rep.put("fmu_open_all_s", sl);
    rep.put("fmu_open_all_cache_off_s", sc);
    rep.put_value("fmu_largest_bytes", serde_json::json!(largest));
    Ok(())
}

/// Section 7: the default survey through `python -m drape_dask` on a LocalCluster of 1 and 2
/// workers (threads of the runner, its default) against `drape survey`'s own rayon run on 2
/// threads (docs/scale-out.md).
fn dask_scaleout(rep: &mut Report, quick: bool) -> Result<(), String> {
    let drape = drape_bin()?;
    let py = root().join(".venv/bin/python");
    if !py.exists() {
        return Err(format!(
            "{} missing (cargo xtask test creates it)",
            py.display()
        ));
    }
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let seeds = if quick { "1" } else { "8" };
    // The runner's default chunk: with one `drape task --serve` per worker a chunk costs a
    // Dask round trip, not a drape start, so small chunks keep the tail short.
    let chunk = "4";
    // The default survey, figures included, on both sides.
    let local = |out: &Path| {
        let mut c = Command::new(&drape);
        c.args(["survey", "--seeds", seeds, "-q", "-o"])
            .arg(out)
            .env("RAYON_NUM_THREADS", "2")
            .current_dir(root());
        c
    };
    let dask = |workers: &str, out: &Path, work: &Path| {
        let mut c = Command::new(&py);
        c.args(["-m", "drape_dask", "survey", "--drape"])
            .arg(&drape)
            .args(["--workers", workers, "--chunk", chunk, "--work"])
            .arg(work)
            .args(["--seeds", seeds, "-o"])
            .arg(out)
            .env("PYTHONPATH", root().join("python/drape_dask"))
            .current_dir(root());
        c
    };
    let reps = if quick { 1 } else { 3 };
    let load = || {
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .split_whitespace()
            .next()
            .unwrap_or("?")
            .to_string()
    };
    let load_before = load();
    let (mut tl, mut t1, mut t2) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..reps {
        let d = dir.path().join(i.to_string());
        tl.push(timed(&mut local(&d.join("local")))?);
        t1.push(timed(&mut dask("1", &d.join("w1"), &d.join("work1")))?);
        t2.push(timed(&mut dask("2", &d.join("w2"), &d.join("work2")))?);
    }
    let csv = |name: &str| {
        std::fs::read(
            dir.path()
                .join(format!("0/{name}/magma_chamber/summary.csv")),
        )
        .ok()
    };
    let same = csv("local").is_some() && csv("local") == csv("w1") && csv("local") == csv("w2");
    let pngs = |name: &str| {
        std::fs::read_dir(dir.path().join(format!("0/{name}/magma_chamber")))
            .map(|d| {
                d.filter_map(Result::ok)
                    .filter(|e| e.path().extension().is_some_and(|x| x == "png"))
                    .count()
            })
            .unwrap_or(0)
    };
    let (figs_local, figs_dask) = (pngs("local"), pngs("w2"));
    let runs = std::fs::read_dir(dir.path().join("0/work2/part"))
        .map(|d| d.count())
        .unwrap_or(0);
    let r21: Vec<f64> = t1.iter().zip(&t2).map(|(a, b)| a / b).collect();
    let r2l: Vec<f64> = t2.iter().zip(&tl).map(|(a, b)| a / b).collect();
    let (sl, s1, s2) = (spread(&tl), spread(&t1), spread(&t2));
    let (s21, s2l) = (spread(&r21), spread(&r2l));
    rep.section("7. Scale-out: the default survey on a Dask LocalCluster vs drape's own rayon run");
    rep.line(&format!(
        "The default survey ({runs} runs, {seeds} seeds, figures written: {figs_local} PNGs locally, {figs_dask} by the merge) three ways, whole processes, cluster start, plan and merge included: `drape survey` on 2 rayon threads, and `python -m drape_dask survey` (chunks of {chunk} runs, one `drape task --serve --threads 1` kept per worker) on a LocalCluster of 1 and of 2 single-threaded workers (the runner's default: worker threads of its own process, Dask's worker profiler off), alternating. summary.csv identical in all three: {}. Load average (1 min) before: {load_before}, after: {}.\n",
        if same { "yes, byte for byte" } else { "NO" },
        load()
    ));
    rep.line(&format!(
        "| how | wall ({reps} reps) |\n|---|---|\n| drape survey, 2 threads | {} |\n| Dask, 1 worker | {} |\n| Dask, 2 workers | {} |",
        fmt(sl, "s", 1.0),
        fmt(s1, "s", 1.0),
        fmt(s2, "s", 1.0)
    ));
    rep.line(&format!(
        "\n**Dask 1 worker / 2 workers: {:.2}×** (min {:.2}, max {:.2}); **Dask 2 workers / drape survey: {:.2}×** (min {:.2}, max {:.2}), the cost of the Dask cluster's start and stop, the plan, a Dask round trip per chunk and the merge.",
        s21.median, s21.min, s21.max, s2l.median, s2l.min, s2l.max
    ));
    rep.put("dask_1_over_2_workers", s21);
    rep.put("dask_2_workers_over_rayon", s2l);
    rep.put("default_survey_2_threads_s", sl);
    rep.put_value("default_survey_runs", serde_json::json!(runs));
    Ok(())
}

/// Read a drape CSV (`#` lines skipped) into its header and columns.
fn read_columns(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let names: Vec<String> = lines
        .next()
        .ok_or_else(|| format!("{}: empty", path.display()))?
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols = vec![Vec::new(); names.len()];
    for l in lines {
        for (c, v) in cols.iter_mut().zip(l.split(',')) {
            c.push(
                v.parse::<f64>()
                    .map_err(|e| format!("{}: {v}: {e}", path.display()))?,
            );
        }
    }
    Ok((names, cols))
}

/// Section 6, the optimal planner: time per QP update (in-process, on a survey's own prior map and
/// seafloor, ideal follower) and a whole survey run against the smoothed planner's.
fn optimal_planner(rep: &mut Report, quick: bool) -> Result<(), String> {
    use planner::model::{Mode, Params, Planner};
    use planner::optimal::PriorMap;
    let drape = drape_bin()?;
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let survey = |planners: &str, seeds: u32, out: &Path, dump: Option<&Path>| {
        let mut c = Command::new(&drape);
        c.args(["survey", "--seeds", &seeds.to_string()])
            .args(["--sampling", "interval_mean", "--planners", planners])
            .args([
                "--responses",
                "fir:5",
                "--pareto-lambdas",
                "",
                "--no-figures",
                "-q",
                "-o",
            ])
            .arg(out)
            .env("RAYON_NUM_THREADS", "1")
            .current_dir(root());
        if let Some(d) = dump {
            c.arg("--dump-runs").arg(d);
        }
        c
    };
    let runs = dir.path().join("runs");
    timed(&mut survey(
        "optimal",
        1,
        &dir.path().join("d"),
        Some(&runs),
    ))?;
    let stem = "case_0_planner_optimal_estimator_on_sampling_interval_mean_seed_1";
    let map = PriorMap::from_csv_path(&runs.join(format!("{stem}.prior_map.csv")))
        .map_err(|e| e.to_string())?;
    let (names, cols) = read_columns(&runs.join(format!("{stem}.csv")))?;
    let col = |n: &str| {
        names
            .iter()
            .position(|x| x == n)
            .map(|i| &cols[i])
            .ok_or_else(|| format!("column {n} missing"))
    };
    let (time, x, seafloor) = (
        col("time")?,
        col("vehicle.x")?,
        col("sensors.true_seafloor_depth")?,
    );
    let p = Params {
        mode: Mode::Optimal,
        x_start: x[0],
        ..Params::default()
    };
    let (mut pl, out) = Planner::with_map(
        p,
        Some(map),
        time[0],
        seafloor[0] - p.altitude_target,
        p.altitude_target,
    )
    .map_err(|e| e.to_string())?;
    let mut depth = out.z_goal;
    let mut solves = Vec::new();
    for (i, &t) in time.iter().enumerate().skip(1) {
        let n = pl.qp_solves;
        let t0 = Instant::now();
        let o = pl
            .step(t, depth, seafloor[i] - depth)
            .map_err(|e| e.to_string())?;
        let dt = t0.elapsed().as_secs_f64();
        if pl.qp_solves > n {
            solves.push(dt);
        }
        depth = o.z_goal;
    }
    if solves.is_empty() {
        return Err("no QP was solved".to_string());
    }
    let sv = spread(&solves);
    rep.section(
        "6. Optimal planner: QP solve time per update, and a run against the smoothed planner's",
    );
    rep.line(&format!(
        "In-process Planner (mode optimal, defaults: plan_dt {} s, horizon {} m, replan_period {} s) on seed 1's prior map and seafloor, ideal follower, {} s: {} QP updates ({} without a solution: each a fallback climb, then a retry at its end).\n",
        p.plan_dt,
        p.horizon_distance,
        p.replan_period,
        time[time.len() - 1] - time[0],
        solves.len(),
        pl.qp_failures
    ));
    rep.line(&format!(
        "| solve time per update | {} |\n|---|---|",
        fmt(sv, "ms", 1e3)
    ));
    rep.put("optimal_qp_solve_s", sv);
    let seeds = if quick { 1 } else { 3 };
    let reps = if quick { 1 } else { 5 };
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        ta.push(timed(&mut survey(
            "optimal",
            seeds,
            &dir.path().join("o"),
            None,
        ))?);
        tb.push(timed(&mut survey(
            "smoothed",
            seeds,
            &dir.path().join("s"),
            None,
        ))?);
    }
    let ratio: Vec<f64> = ta.iter().zip(&tb).map(|(a, b)| a / b).collect();
    let rs = spread(&ratio);
    rep.line(&format!(
        "\n`drape survey --planners optimal` vs `--planners smoothed`, {seeds} seed(s) × estimator on/off, interval_mean, one thread, whole processes ({reps} pairs): optimal {}, smoothed {}; **ratio {:.2}×** (min {:.2}, max {:.2}); target ≤ 2×.",
        fmt(spread(&ta), "s", 1.0),
        fmt(spread(&tb), "s", 1.0),
        rs.median,
        rs.min,
        rs.max
    ));
    rep.put("optimal_vs_smoothed_run_ratio", rs);
    Ok(())
}

fn timed(cmd: &mut Command) -> Result<f64, String> {
    let t = Instant::now();
    let out = cmd.output().map_err(|e| format!("{cmd:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{cmd:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
                .chars()
                .take(2000)
                .collect::<String>()
        ));
    }
    Ok(t.elapsed().as_secs_f64())
}

fn drape_bin() -> Result<PathBuf, String> {
    let p = root().join("target/release/drape");
    if p.exists() {
        Ok(p)
    } else {
        Err(format!(
            "{} missing: cargo build --release -p drape",
            p.display()
        ))
    }
}

/// Pack `ssd` and its FMUs into an `.ssp` with tests/examples/make_ssp.py.
fn pack_ssp(py: &Path, ssd: &Path, out: &Path) -> Result<(), String> {
    timed(
        Command::new(py)
            .current_dir(root())
            .arg(root().join("tests/examples/make_ssp.py"))
            .arg(ssd)
            .arg(out),
    )
    .map(|_| ())
}

/// Seconds drape's master takes for `steps` steps of `system`, after initialization and one
/// first step (as libcosim_steps.py times libcosim), nothing recorded.
fn drape_steps(system: &System, cfg: &RunConfig, steps: u64) -> Result<f64, String> {
    let (mut m, _) = system.build(cfg).map_err(|e| e.to_string())?;
    m.initialize().map_err(|e| e.to_string())?;
    m.step().map_err(|e| e.to_string())?;
    let t = Instant::now();
    for _ in 0..steps {
        m.step().map_err(|e| e.to_string())?;
    }
    Ok(t.elapsed().as_secs_f64())
}

/// Seconds libcosim takes for `steps` steps of the archive `ssp` (libcosim_steps.py).
fn libcosim_steps(py: &Path, ssp: &Path, steps: u64) -> Result<f64, String> {
    let script = root().join("orchestrator/benches/libcosim_steps.py");
    let out = Command::new(py)
        .arg(&script)
        .arg(ssp)
        .arg(steps.to_string())
        .output()
        .map_err(|e| format!("{script:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "libcosim_steps.py failed: {}",
            String::from_utf8_lossy(&out.stderr)
                .chars()
                .take(2000)
                .collect::<String>()
        ));
    }
    // libcosim logs its warnings to stdout too: the result is the last line.
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = stdout
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .unwrap_or("");
    let v: serde_json::Value =
        serde_json::from_str(last).map_err(|e| format!("libcosim_steps.py output: {e}"))?;
    v.get("seconds")
        .and_then(|x| x.as_f64())
        .ok_or_else(|| "libcosim_steps.py: no seconds".to_string())
}

/// Section 8: libcosim (libcosimpy) and drape stepping the same packed system and FMUs
/// (the default survey, Jacobi as libcosim is), and PassThrough chains of 1 and 9 for the
/// pure master overhead per component-step of each.
fn libcosim_peer(rep: &mut Report, reps: usize, steps: u64) -> Result<(), String> {
    let py = root().join(".venv/bin/python");
    if !py.exists() {
        return Err(format!(
            "{} missing (cargo xtask test creates it)",
            py.display()
        ));
    }
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let ssp = dir.path().join("auv_survey.ssp");
    pack_ssp(&py, &root().join("systems/auv_survey.ssd"), &ssp)?;
    let system = System::load(&ssp, &LoadOptions::from_env()).map_err(|e| e.to_string())?;
    let cfg = RunConfig::default()
        .stop_time((steps + 2) as f64 * 0.1)
        .algorithm(drape::Algorithm::Jacobi)
        .columns(vec![]);
    let (mut td, mut tl) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        td.push(drape_steps(&system, &cfg, steps)?);
        tl.push(libcosim_steps(&py, &ssp, steps)?);
    }
    let ratio: Vec<f64> = tl.iter().zip(&td).map(|(l, d)| l / d).collect();
    let (sd, sl, sr) = (spread(&td), spread(&tl), spread(&ratio));
    // PassThrough chains: the same .ssp for both masters.
    let chain = |n: usize| -> Result<(System, PathBuf), String> {
        let ssd = chain_ssd(dir.path(), n)?;
        let ssp = dir.path().join(format!("chain{n}.ssp"));
        pack_ssp(&py, &ssd, &ssp)?;
        let sys = System::load(&ssp, &LoadOptions::from_env()).map_err(|e| e.to_string())?;
        Ok((sys, ssp))
    };
    let (c1, p1) = chain(1)?;
    let (c9, p9) = chain(9)?;
    let ccfg = RunConfig::default()
        .stop_time((steps + 2) as f64 * 0.1)
        .base_step(0.1)
        .algorithm(drape::Algorithm::Jacobi)
        .columns(vec![]);
    let (mut od, mut ol) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let (d1, d9) = (
            drape_steps(&c1, &ccfg, steps)?,
            drape_steps(&c9, &ccfg, steps)?,
        );
        let (l1, l9) = (
            libcosim_steps(&py, &p1, steps)?,
            libcosim_steps(&py, &p9, steps)?,
        );
        od.push((d9 - d1) / (8.0 * steps as f64));
        ol.push((l9 - l1) / (8.0 * steps as f64));
    }
    let (sod, sol) = (spread(&od), spread(&ol));
    rep.section("8. libcosim (libcosimpy) vs drape on the same packed system and FMUs");
    rep.line(&format!(
        "`systems/auv_survey.ssd` packed by `tests/examples/make_ssp.py` into one `.ssp`, loaded by both masters (libcosimpy 0.0.6 = libcosim 0.11.2; drape `--jacobi`, as libcosim's fixed-step algorithm is Jacobi). Each times {steps} steps after initialization and a first step, nothing recorded (`orchestrator/benches/libcosim_steps.py`: `simulate_until` without observers), so start-up is excluded. {reps} reps, alternating.
"
    ));
    rep.line(&format!(
        "| | {steps} steps | per step |
|---|---|---|
| libcosim | {} | {:.2} µs |
| drape | {} | {:.2} µs |",
        fmt(sl, "ms", 1e3),
        sl.median / steps as f64 * 1e6,
        fmt(sd, "ms", 1e3),
        sd.median / steps as f64 * 1e6
    ));
    rep.line(&format!(
        "
**libcosim / drape: {:.1}×** (min {:.1}, max {:.1}).",
        sr.median, sr.min, sr.max
    ));
    rep.line(&format!(
        "
PassThrough chains of 1 and 9 (the section 2 chains, packed), (t9 − t1)/(8·steps) per component-step: **libcosim {:.0} ns** (min {:.0}, max {:.0}), **drape {:.0} ns** (min {:.0}, max {:.0}); target for drape ≤ 100 ns.",
        sol.median * 1e9,
        sol.min * 1e9,
        sol.max * 1e9,
        sod.median * 1e9,
        sod.min * 1e9,
        sod.max * 1e9
    ));
    rep.put("libcosim_s", sl);
    rep.put("libcosim_drape_jacobi_s", sd);
    rep.put("libcosim_over_drape", sr);
    let ns = |s: Spread| Spread {
        min: s.min * 1e9,
        median: s.median * 1e9,
        max: s.max * 1e9,
    };
    rep.put("libcosim_overhead_ns_per_component_step", ns(sol));
    rep.put("drape_jacobi_overhead_ns_per_component_step", ns(sod));
    Ok(())
}

/// Per-step cost from two run lengths: (t(long) − t(short)) / (steps(long) − steps(short)),
/// so process start-up (Python importing fmpy, drape unzipping and hashing) cancels.
fn python_master(rep: &mut Report, reps: usize, stops: (f64, f64)) -> Result<(), String> {
    let py = root().join(".venv/bin/python");
    let script = root().join("tests/examples/fmpy_master.py");
    if !py.exists() || !script.exists() {
        return Err(format!("{} or {} missing", py.display(), script.display()));
    }
    let drape = drape_bin()?;
    let ssd = root().join("systems/auv_survey.ssd");
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let py_run = |stop: f64| {
        timed(
            Command::new(&py)
                .arg(&script)
                .arg(&ssd)
                .arg(dir.path().join(format!("py{stop}.csv")))
                .args(["--stop-time", &format!("{stop}")]),
        )
    };
    let rs_run = |stop: f64| {
        timed(
            Command::new(&drape)
                .arg("run")
                .arg(&ssd)
                .args(["--stop-time", &format!("{stop}"), "--quiet", "-o"])
                .arg(dir.path().join(format!("rs{stop}.csv"))),
        )
    };
    let steps = (stops.1 - stops.0) / 0.1;
    let (mut pa, mut pb, mut whole) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..reps {
        let (p0, p1) = (py_run(stops.0)?, py_run(stops.1)?);
        let (r0, r1) = (rs_run(stops.0)?, rs_run(stops.1)?);
        pa.push((p1 - p0) / steps);
        pb.push((r1 - r0) / steps);
        whole.push(p1 / r1);
    }
    // same numbers in both CSVs (formats may differ: compare parsed values)
    let values = |name: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(dir.path().join(name))
            .unwrap_or_default()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .map(|l| {
                l.split(',')
                    .map(|x| x.parse().unwrap_or(f64::NAN))
                    .collect()
            })
            .collect()
    };
    let (a, b) = (
        values(&format!("py{}.csv", stops.1)),
        values(&format!("rs{}.csv", stops.1)),
    );
    let same = !a.is_empty()
        && a.len() == b.len()
        && a.iter().zip(&b).all(|(x, y)| {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())
        });
    let ratio: Vec<f64> = pa.iter().zip(&pb).map(|(a, b)| a / b).collect();
    let (sa, sb, sr, sw) = (spread(&pa), spread(&pb), spread(&ratio), spread(&whole));
    rep.section("3. The same four FMUs stepped by a Python master (fmpy FMU2Slave) vs ours");
    rep.line(&format!(
        "Default survey through `tests/examples/fmpy_master.py` (fmpy's FMU2Slave, same order and semantics) and `drape run`, whole processes writing CSV, at {} s and {} s; per-step cost = difference / {steps} steps, so start-up cancels. Values identical in both CSVs: {}.\n",
        stops.0,
        stops.1,
        if same { "yes, bit for bit" } else { "NO" }
    ));
    rep.line(&format!(
        "| | per step ({reps} reps) |\n|---|---|\n| fmpy master | {} |\n| drape | {} |",
        fmt(sa, "µs", 1e6),
        fmt(sb, "µs", 1e6)
    ));
    rep.line(&format!(
        "\n**Per step, drape is {:.0}× faster** (min {:.0}, max {:.0}); target ≥ 100×. Whole {} s runs including start-up: {:.1}×.",
        sr.median, sr.min, sr.max, stops.1, sw.median
    ));
    rep.put("python_over_drape_per_step", sr);
    rep.put("python_over_drape_whole_run", sw);
    Ok(())
}

fn sweep(rep: &mut Report, quick: bool) -> Result<(), String> {
    let drape = drape_bin()?;
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let seeds = if quick { 2 } else { 8 };
    let survey_with = |planners: &str, threads: &str, seeds: u32, out: &Path| {
        let mut c = Command::new(&drape);
        c.args([
            "survey",
            "--seeds",
            &seeds.to_string(),
            "--sampling",
            "interval_mean",
        ])
        .args([
            "--planners",
            planners,
            "--pareto-lambdas",
            "",
            "--no-figures",
            "-q",
            "-o",
        ])
        .arg(out)
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(root());
        c
    };
    let survey = |threads: &str, seeds: u32, out: &Path| {
        survey_with(
            "constant_depth,constant_altitude,smoothed",
            threads,
            seeds,
            out,
        )
    };
    let reps = if quick { 1 } else { 3 };
    let (mut t1, mut t2) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        t1.push(timed(&mut survey("1", seeds, &dir.path().join("a")))?);
        t2.push(timed(&mut survey("2", seeds, &dir.path().join("b")))?);
    }
    let sp: Vec<f64> = t1.iter().zip(&t2).map(|(a, b)| a / b).collect();
    let (s1, s2, ss) = (spread(&t1), spread(&t2), spread(&sp));
    let same = std::fs::read_to_string(dir.path().join("a/magma_chamber/summary.csv")).ok()
        == std::fs::read_to_string(dir.path().join("b/magma_chamber/summary.csv")).ok();
    rep.section(
        "4. Monte Carlo sweep: 1 vs 2 threads, the full 600-run study and the 100-seed survey",
    );
    rep.line(&format!(
        "`drape survey` over 3 planners × 2 estimator settings × {seeds} seeds = {} runs (magma chamber, interval_mean), RAYON_NUM_THREADS = 1 vs 2, whole processes. summary.csv identical for 1 and 2 threads: {}.\n",
        6 * seeds,
        if same { "yes" } else { "NO" }
    ));
    rep.line(&format!(
        "| threads | wall ({reps} reps) |\n|---|---|\n| 1 | {} |\n| 2 | {} |",
        fmt(s1, "s", 1.0),
        fmt(s2, "s", 1.0)
    ));
    rep.line(&format!(
        "\n**Speed-up {:.2}×** (min {:.2}, max {:.2}); target ≥ 1.8×.",
        ss.median, ss.min, ss.max
    ));
    rep.put("sweep_speedup_2_threads", ss);
    // One thread: the whole process (start-up, FMU load, report) divided by the runs.
    let runs = (6 * seeds) as f64;
    rep.line(&format!(
        "\nPer run on one thread (whole process / {runs} runs, so start-up and the report's noise floor included): **{:.0} ms** (min {:.0}, max {:.0}); target ≤ 25 ms CPU per run (smoothed runs ≤ 30 ms).",
        s1.median / runs * 1e3,
        s1.min / runs * 1e3,
        s1.max / runs * 1e3
    ));
    rep.put(
        "sweep_ms_per_run_1_thread",
        Spread {
            min: s1.min / runs * 1e3,
            median: s1.median / runs * 1e3,
            max: s1.max / runs * 1e3,
        },
    );
    // The CPU of one run alone: one thread, (t(seeds) − t(2 seeds)) / the extra runs, so the
    // start-up, the FMU load and the report's noise floor cancel. The mix, and smoothed alone.
    if seeds > 2 {
        let small = 2;
        for (label, planners, per_seed, key) in [
            (
                "default mix (constant depth, constant altitude, smoothed)",
                "constant_depth,constant_altitude,smoothed",
                6.0,
                "run_cpu_ms_mix",
            ),
            ("smoothed alone", "smoothed", 2.0, "run_cpu_ms_smoothed"),
        ] {
            let mut per = Vec::new();
            for &mix in t1.iter().take(reps) {
                // The mix at `seeds` is section 4's one-thread run, timed above.
                let big = if planners.contains(',') {
                    mix
                } else {
                    timed(&mut survey_with(
                        planners,
                        "1",
                        seeds,
                        &dir.path().join("c"),
                    ))?
                };
                let t = timed(&mut survey_with(
                    planners,
                    "1",
                    small,
                    &dir.path().join("d"),
                ))?;
                per.push((big - t) / (per_seed * f64::from(seeds - small)) * 1e3);
            }
            let sp = spread(&per);
            rep.line(&format!(
                "\nOne run alone, {label}, 2000 s track, one thread, start-up cancelled ((t({seeds} seeds) − t({small} seeds)) / {:.0} runs, {reps} reps): **{:.1} ms** (min {:.1}, max {:.1}); target ≤ {} ms.",
                per_seed * f64::from(seeds - small),
                sp.median,
                sp.min,
                sp.max,
                if planners.contains(',') { 25 } else { 30 }
            ));
            rep.put(key, sp);
        }
    }
    if !quick {
        let t = timed(&mut survey("2", 100, &dir.path().join("full")))?;
        rep.line(&format!(
            "\nFull study, 3 × 2 × 100 = 600 runs on 2 threads: **{t:.1} s** (one run); target < 60 s."
        ));
        rep.put_value("full_study_600_runs_s", serde_json::json!(t));
        // The committed 100-seed study itself, as `results/seeds100` was made.
        let out = dir.path().join("s100");
        let mut c = Command::new(&drape);
        c.args(["survey", "--seeds", "100", "-q", "-o"])
            .arg(&out)
            .env("RAYON_NUM_THREADS", "2")
            .current_dir(root());
        let t = timed(&mut c)?;
        let file = "magma_chamber/summary.csv";
        let same = std::fs::read(out.join(file)).ok()
            == std::fs::read(root().join("results/seeds100").join(file)).ok();
        rep.line(&format!(
            "\n`drape survey --seeds 100` (every sampling, planner and estimator setting, the Pareto sweep and the figures: the study committed in `results/seeds100`) on 2 threads: **{t:.1} s** (one run); its summary.csv byte-identical to the committed one: {}.",
            if same { "yes" } else { "NO" }
        ));
        rep.put_value("seeds100_survey_s", serde_json::json!(t));
    }
    Ok(())
}
