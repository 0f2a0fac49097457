//! What every section uses: paths, statistics, timing, the report being written.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// min / median / max of a sample.
#[derive(Debug, Clone, Copy)]
pub struct Spread {
    pub min: f64,
    pub median: f64,
    pub max: f64,
}

impl Spread {
    /// Every figure multiplied by `k` (a unit change).
    pub fn scaled(self, k: f64) -> Spread {
        Spread {
            min: self.min * k,
            median: self.median * k,
            max: self.max * k,
        }
    }
}

pub fn spread(xs: &[f64]) -> Spread {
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

/// Element-wise a / b of two samples.
pub fn ratios(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(a, b)| a / b).collect()
}

pub fn fmt(s: Spread, unit: &str, scale: f64) -> String {
    format!(
        "{:.3} {unit} (min {:.3}, max {:.3})",
        s.median * scale,
        s.min * scale,
        s.max * scale
    )
}

/// CPU time of this process so far (user + system, all threads), in seconds.
pub fn process_cpu_s() -> f64 {
    // SAFETY: getrusage writes the struct it is given; a zeroed rusage is a valid value.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    tv(u.ru_utime) + tv(u.ru_stime)
}

/// Time `a` and `b` alternately `reps` times (after one warm-up each).
pub fn pair(reps: usize, mut a: impl FnMut(), mut b: impl FnMut()) -> (Vec<f64>, Vec<f64>) {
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

/// Wall time of a command that must succeed.
pub fn timed(cmd: &mut Command) -> Result<f64, String> {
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

/// The release binary the process-level sections run.
pub fn drape_bin() -> Result<PathBuf, String> {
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

/// The workspace's Python (fmpy, Dask, libcosimpy).
pub fn venv_python() -> Result<PathBuf, String> {
    let py = root().join(".venv/bin/python");
    if py.exists() {
        Ok(py)
    } else {
        Err(format!(
            "{} missing (cargo xtask test creates it)",
            py.display()
        ))
    }
}

/// Load average over the last minute, as /proc/loadavg gives it.
pub fn load_1min() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .split_whitespace()
        .next()
        .unwrap_or("?")
        .to_string()
}

/// A system file of `n` PassThrough FMUs in a chain, p0.y → p1.u → …, written into `dir`.
pub fn chain_ssd(dir: &Path, n: usize) -> Result<PathBuf, String> {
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

/// The report being written: its markdown and its JSON figures.
pub struct Report {
    pub md: String,
    pub json: BTreeMap<String, serde_json::Value>,
}

impl Report {
    pub fn new(md: &str) -> Report {
        Report {
            md: md.to_string(),
            json: BTreeMap::new(),
        }
    }
    pub fn section(&mut self, title: &str) {
        self.md.push_str(&format!("\n## {title}\n\n"));
    }
    pub fn line(&mut self, s: &str) {
        self.md.push_str(s);
        self.md.push('\n');
        println!("{s}");
    }
    pub fn put(&mut self, key: &str, s: Spread) {
        self.json.insert(
            key.to_string(),
            serde_json::json!({"min": s.min, "median": s.median, "max": s.max}),
        );
    }
    pub fn put_value(&mut self, key: &str, v: serde_json::Value) {
        self.json.insert(key.to_string(), v);
    }
}

/// Write report.md and report.json into `out`.
pub fn write_report(out: &Path, rep: &Report) {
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
