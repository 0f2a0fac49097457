//! The last section: every target of the performance issue against this run's figure, met
//! or missed, and for a miss the measurements of this report that explain it. Built from
//! the JSON only, so `--targets DIR` rebuilds it for a saved report.

use std::collections::BTreeMap;

type Json = BTreeMap<String, serde_json::Value>;

/// How a target's figure is read from the JSON and printed.
enum Figure {
    /// A spread: "median (min–max)", each × `scale`, `digits` decimals, then `unit`.
    Range {
        key: &'static str,
        scale: f64,
        digits: usize,
        unit: &'static str,
    },
    /// A single value ÷ `per`.
    Value {
        key: &'static str,
        per: f64,
        digits: usize,
        unit: &'static str,
    },
    /// A spread's median over `survey_steps`, in µs per step.
    PerStep {
        key: &'static str,
        unit: &'static str,
    },
    /// A value computed from several figures, `digits` decimals, then `unit`.
    Computed {
        value: fn(&Figures) -> Option<f64>,
        digits: usize,
        unit: &'static str,
    },
    /// Printed by a function, never checked.
    Text(fn(&Figures) -> String),
}

/// What "met" means for the figure's value (for a `Range`, its median, unscaled).
enum Check {
    Reported,
    AtMost(f64),
    AtLeast(f64),
    Below(f64),
}

/// The explanation printed for a miss.
enum Why {
    Nothing,
    Fixed(&'static str),
    From(fn(&Figures) -> String),
}

struct Target {
    figure: &'static str,
    measured: Figure,
    target: &'static str,
    check: Check,
    why: Why,
}

/// Readers of the report's JSON.
struct Figures<'a>(&'a Json);

impl Figures<'_> {
    fn get(&self, k: &str, f: &str) -> Option<f64> {
        self.0
            .get(k)
            .and_then(|v| v.get(f))
            .and_then(|v| v.as_f64())
    }
    fn med(&self, k: &str) -> Option<f64> {
        self.get(k, "median")
    }
    fn one(&self, k: &str) -> Option<f64> {
        self.0.get(k).and_then(|v| v.as_f64())
    }
    fn range(&self, k: &str, scale: f64, digits: usize) -> String {
        match (
            self.get(k, "median"),
            self.get(k, "min"),
            self.get(k, "max"),
        ) {
            (Some(m), Some(a), Some(b)) => format!(
                "{:.d$} ({:.d$}–{:.d$})",
                m * scale,
                a * scale,
                b * scale,
                d = digits
            ),
            _ => "not measured".into(),
        }
    }
    /// Section 1a's ns per step of one model, default system.
    fn prof(&self, model: &str) -> f64 {
        self.0
            .get("plain_profile_ns_per_step")
            .and_then(|v| v.get(model))
            .and_then(|v| v.get("default"))
            .and_then(|v| v.as_f64())
            .unwrap_or(f64::NAN)
    }
    /// µs per closed-loop step of a section 1 timing.
    fn per_step(&self, k: &str) -> Option<f64> {
        let steps = self.one("survey_steps").unwrap_or(f64::NAN);
        self.med(k).map(|t| t / steps * 1e6)
    }
    /// Where a closed-loop step goes: the models alone, then the master and FMI.
    fn models(&self) -> String {
        format!(
            "the models alone take {} µs per step (section 1a: SensorSuite {:.0}, Vehicle {:.0}, EstimatorController {:.0}, Planner {:.0} ns)",
            f(self.per_step("survey_plain_s"), 2),
            self.prof("sensors"),
            self.prof("vehicle"),
            self.prof("controller"),
            self.prof("planner")
        )
    }
    fn fmi(&self) -> String {
        format!(
            "the master and the FMI shell add {} ns per component-step (section 2), × 4 components",
            f(self.med("overhead_ns_per_component_step"), 0)
        )
    }
}

/// A value with `d` decimals, "?" when not measured.
fn f(x: Option<f64>, d: usize) -> String {
    x.map_or("?".into(), |x| format!("{x:.d$}"))
}

const fn range(key: &'static str, scale: f64, digits: usize, unit: &'static str) -> Figure {
    Figure::Range {
        key,
        scale,
        digits,
        unit,
    }
}

const fn value(key: &'static str, per: f64, digits: usize, unit: &'static str) -> Figure {
    Figure::Value {
        key,
        per,
        digits,
        unit,
    }
}

/// The planners of section 4a.
const PLANNERS: [&str; 4] = ["constant_depth", "constant_altitude", "smoothed", "optimal"];

const TARGETS: &[Target] = &[
    Target {
        figure: "survey run CPU, default mix, 2000 s track, one thread (section 4)",
        measured: range("run_cpu_ms_mix", 1.0, 1, " ms"),
        target: "≤ 25 ms",
        check: Check::AtMost(25.0),
        why: Why::From(|j| format!(
            "section 4a: a run is {} ms of simulation through the FMUs ({} steps at the closed loop's cost, below) and {} ms of reduction (every response estimate); either alone is near or above the target",
            f(j.med("run_simulate_ms_constant_depth"), 1),
            f(j.one("run_steps"), 0),
            f(j.med("run_reduce_ms_constant_depth"), 1)
        )),
    },
    Target {
        figure: "survey run CPU, smoothed planner (section 4)",
        measured: range("run_cpu_ms_smoothed", 1.0, 1, " ms"),
        target: "≤ 30 ms",
        check: Check::AtMost(30.0),
        why: Why::From(|j| format!(
            "section 4a: {} ms simulation + {} ms reduction",
            f(j.med("run_simulate_ms_smoothed"), 1),
            f(j.med("run_reduce_ms_smoothed"), 1)
        )),
    },
    Target {
        figure: "closed loop through FMI per step, four FMUs (section 1)",
        measured: Figure::PerStep { key: "survey_master_s", unit: " µs" },
        target: "≤ 1.0 µs",
        check: Check::AtMost(1.0),
        why: Why::From(|j| format!("{}; {}", j.models(), j.fmi())),
    },
    Target {
        figure: "master + FMI overhead per component-step (section 2)",
        measured: range("overhead_ns_per_component_step", 1.0, 0, " ns"),
        target: "≤ 40 ns",
        check: Check::AtMost(40.0),
        why: Why::Fixed("PassThrough chains: the master's three FMI calls per component and the shell's checks"),
    },
    Target {
        figure: "SensorSuite model step, plain loop, default system (section 1a)",
        measured: Figure::Computed {
            value: |j| Some(j.prof("sensors")).filter(|v| v.is_finite()),
            digits: 0,
            unit: " ns",
        },
        target: "≤ 150 ns",
        check: Check::AtMost(150.0),
        why: Why::Fixed("the lever-arm terms, the field of every source and the seafloor lookup at each step"),
    },
    Target {
        figure: "one survey run's reduction, slowest planner's median (section 4a)",
        measured: Figure::Computed {
            value: |j| {
                PLANNERS
                    .iter()
                    .map(|p| j.med(&format!("run_reduce_ms_{p}")))
                    .try_fold(f64::NEG_INFINITY, |m, v| v.map(|v| m.max(v)))
            },
            digits: 1,
            unit: " ms",
        },
        target: "≤ 5 ms",
        check: Check::AtMost(5.0),
        why: Why::Fixed("six reductions a run, each a zero-phase Butterworth over 20 000 samples (a serial recurrence) and the response spectra (section 4a)"),
    },
    Target {
        figure: "master through the FMUs / plain loop (section 1)",
        measured: range("survey_ratio_master_over_plain", 1.0, 3, "×"),
        target: "≤ 1.15×",
        check: Check::AtMost(1.15),
        why: Why::From(|j| format!(
            "{}, so 1.15× leaves {} µs per step for FMI; {} = {} µs",
            j.models(),
            f(j.per_step("survey_plain_s").map(|p| 0.15 * p), 2),
            j.fmi(),
            f(j.med("overhead_ns_per_component_step").map(|o| 4.0 * o / 1e3), 2)
        )),
    },
    Target {
        figure: "`drape run` CSV output per step, 28 columns, CPU of both threads (section 9)",
        measured: range("csv_output_cpu_per_step_s", 1e9, 0, " ns"),
        target: "≤ 1 µs",
        check: Check::AtMost(1e-6),
        why: Why::Fixed("the master's thread copies each row into a batch; the writer thread formats 28 reals (shortest round-trip digits) and writes them"),
    },
    Target {
        figure: "`drape run` CSV output per step, 28 columns, wall (section 9)",
        measured: range("csv_output_per_step_s", 1e9, 0, " ns"),
        target: "≤ 1 µs",
        check: Check::AtMost(1e-6),
        why: Why::From(|j| format!(
            "formatting runs on the observer's writer thread; its CPU, {} ns per step, shows when no core is free",
            f(j.med("csv_output_cpu_per_step_s").map(|c| c * 1e9), 0)
        )),
    },
    Target {
        figure: "largest packaged FMU (section 9)",
        measured: value("fmu_largest_bytes", 1e3, 0, " kB"),
        target: "≤ 1 MB",
        check: Check::AtMost(1e6),
        why: Why::Nothing,
    },
    Target {
        figure: "opening all five FMUs, warm unpack cache (section 9)",
        measured: range("fmu_open_all_s", 1e3, 1, " ms"),
        target: "≤ 5 ms",
        check: Check::AtMost(5e-3),
        why: Why::Nothing,
    },
    Target {
        figure: "48-run sweep, 2 threads / 1 thread (section 4)",
        measured: range("sweep_speedup_2_threads", 1.0, 2, "×"),
        target: "≥ 1.8×",
        check: Check::AtLeast(1.8),
        why: Why::Fixed("whole processes of 2–4 s: the serial start-up and report (noise floor, figures) weigh"),
    },
    Target {
        figure: "full 600-run study on 2 threads (section 4)",
        measured: value("full_study_600_runs_s", 1.0, 1, " s"),
        target: "< 60 s",
        check: Check::Below(60.0),
        why: Why::Nothing,
    },
    Target {
        figure: "`drape survey --seeds 100` on 2 threads, wall (section 4)",
        measured: value("seeds100_survey_s", 1.0, 1, " s"),
        target: "reported",
        check: Check::Reported,
        why: Why::Nothing,
    },
    Target {
        figure: "default survey (`drape survey`) on 2 threads, wall (section 7)",
        measured: Figure::Text(|j| format!(
            "{} s, {} runs",
            j.range("default_survey_2_threads_s", 1.0, 1),
            f(j.one("default_survey_runs"), 0)
        )),
        target: "reported",
        check: Check::Reported,
        why: Why::Nothing,
    },
    Target {
        figure: "optimal planner run / smoothed (section 6)",
        measured: range("optimal_vs_smoothed_run_ratio", 1.0, 2, "×"),
        target: "≤ 2×",
        check: Check::AtMost(2.0),
        why: Why::Nothing,
    },
    Target {
        figure: "Dask LocalCluster, 1 worker / 2 workers (section 7)",
        measured: range("dask_1_over_2_workers", 1.0, 2, "×"),
        target: "≥ 1.8×",
        check: Check::AtLeast(1.8),
        why: Why::Fixed("the serial part (Dask import, cluster start and stop, plan, merge) against ~15 s of runs"),
    },
    Target {
        figure: "Dask 2 workers / `drape survey` on 2 threads (section 7)",
        measured: range("dask_2_workers_over_rayon", 1.0, 2, "×"),
        target: "≤ 1.1×",
        check: Check::AtMost(1.1),
        why: Why::Fixed("fixed costs a 15 s survey cannot amortise: importing Dask and starting and stopping the cluster, the plan, a round trip per chunk, the merge (docs/scale-out.md times them piece by piece)"),
    },
    Target {
        figure: "fmpy FMU2Slave master / drape, per step (section 3)",
        measured: range("python_over_drape_per_step", 1.0, 0, "×"),
        target: "≥ 100×",
        check: Check::AtLeast(100.0),
        why: Why::Fixed("drape's side includes formatting 28 CSV columns per step; fmpy pays its ctypes calls"),
    },
    Target {
        figure: "libcosim / drape `--jacobi`, per step (section 8)",
        measured: range("libcosim_over_drape", 1.0, 1, "×"),
        target: "reported",
        check: Check::Reported,
        why: Why::Nothing,
    },
    Target {
        figure: "drape per component-step on the packed SSP (section 8)",
        measured: range("drape_jacobi_overhead_ns_per_component_step", 1.0, 0, " ns"),
        target: "≤ 100 ns",
        check: Check::AtMost(100.0),
        why: Why::Fixed("PassThrough chains through `--jacobi` on a busy machine (compare section 2)"),
    },
];

impl Target {
    /// The printed figure and the value its check reads.
    fn measure(&self, j: &Figures) -> (String, Option<f64>) {
        match self.measured {
            Figure::Range {
                key,
                scale,
                digits,
                unit,
            } => (format!("{}{unit}", j.range(key, scale, digits)), j.med(key)),
            Figure::Value {
                key,
                per,
                digits,
                unit,
            } => {
                let v = j.one(key);
                (format!("{}{unit}", f(v.map(|x| x / per), digits)), v)
            }
            Figure::PerStep { key, unit } => {
                let v = j.per_step(key);
                (format!("{}{unit}", f(v, 2)), v)
            }
            Figure::Computed {
                value,
                digits,
                unit,
            } => {
                let v = value(j);
                (format!("{}{unit}", f(v, digits)), v)
            }
            Figure::Text(text) => (text(j), None),
        }
    }

    /// Met, missed, or (`None`) only reported or not measured.
    fn met(&self, v: Option<f64>) -> Option<bool> {
        match self.check {
            Check::Reported => None,
            Check::AtMost(t) => v.map(|v| v <= t),
            Check::AtLeast(t) => v.map(|v| v >= t),
            Check::Below(t) => v.map(|v| v < t),
        }
    }
}

pub fn targets(j: &Json) -> String {
    let j = Figures(j);
    let mut md = String::from(
        "\n## Targets\n\nEvery target against this run's figure (medians, min–max); for a miss, what in this report explains it.\n\n| figure | measured | target | | why (for a miss) |\n|---|---|---|---|---|\n",
    );
    for t in TARGETS {
        let (measured, v) = t.measure(&j);
        let (verdict, why) = match t.met(v) {
            Some(true) => ("met", String::new()),
            Some(false) => (
                "**missed**",
                match t.why {
                    Why::Nothing => String::new(),
                    Why::Fixed(s) => s.to_string(),
                    Why::From(why) => why(&j),
                },
            ),
            None => ("", String::new()),
        };
        md += &format!(
            "| {} | {measured} | {} | {verdict} | {why} |\n",
            t.figure, t.target
        );
    }
    md
}
