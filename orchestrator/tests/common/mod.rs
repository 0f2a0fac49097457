//! Shared helpers for the FMU tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The directory of packaged FMUs: `DRAPE_FMU_DIR` (set by `cargo xtask test`), else the
/// workspace's `target/fmus`.
pub fn fmu_dir() -> PathBuf {
    std::env::var_os("DRAPE_FMU_DIR")
        .map(|v| std::env::split_paths(&v).next().unwrap_or_default())
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmus"))
}

/// The path of a packaged FMU; panics with instructions if it has not been built.
pub fn fmu(name: &str) -> PathBuf {
    let p = fmu_dir().join(format!("{name}.fmu"));
    assert!(
        p.is_file(),
        "{} is missing: run `cargo xtask fmus` (or `cargo xtask test`) first",
        p.display()
    );
    p
}

/// The shipped system file.
pub fn auv_system() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../systems/auv_survey.ssd")
}

pub fn load_options() -> drape::LoadOptions {
    drape::LoadOptions {
        fmu_dirs: vec![fmu_dir()],
        ..drape::LoadOptions::default()
    }
}

/// `drape ARGS` with the packaged FMUs, its output captured.
pub fn drape(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(args)
        .env("DRAPE_FMU_DIR", fmu_dir())
        .output()
        .unwrap()
}

/// A process's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A `drape` run that succeeded; else its stderr in the failure.
#[track_caller]
pub fn ok(o: &Output) {
    assert!(o.status.success(), "drape failed: {}", stderr(o));
}

/// A `drape` run refused as bad input (exit 1), its message naming every one of `needles`.
#[track_caller]
pub fn refused(o: &Output, needles: &[&str]) {
    assert_eq!(
        o.status.code(),
        Some(1),
        "expected a refusal: {}",
        stderr(o)
    );
    let e = stderr(o);
    for n in needles {
        assert!(e.contains(n), "message lacks `{n}`: {e}");
    }
}

/// A path as a command-line argument.
pub fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Rewrites an FMU with its modelDescription.xml passed through `edit`.
pub fn edited_fmu(src: &Path, dst: &Path, edit: impl Fn(String) -> String) {
    let mut zin = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    for i in 0..zin.len() {
        let mut e = zin.by_index(i).unwrap();
        let name = e.name().to_string();
        if e.is_dir() {
            continue;
        }
        let mut data = Vec::new();
        std::io::Read::read_to_end(&mut e, &mut data).unwrap();
        if name == "modelDescription.xml" {
            data = edit(String::from_utf8(data).unwrap()).into_bytes();
        }
        zout.start_file(name, zip::write::SimpleFileOptions::default())
            .unwrap();
        std::io::Write::write_all(&mut zout, &data).unwrap();
    }
    zout.finish().unwrap();
}

/// A result CSV as the tests read it: its `#` lines, its column names and its rows (every cell
/// a number).
pub struct Csv {
    pub comments: Vec<String>,
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Csv {
    pub fn read(path: &Path) -> Csv {
        let text = std::fs::read_to_string(path).unwrap();
        let (comments, data): (Vec<&str>, Vec<&str>) =
            text.lines().partition(|l| l.starts_with('#'));
        Csv {
            comments: comments.into_iter().map(str::to_string).collect(),
            names: data[0].split(',').map(str::to_string).collect(),
            rows: data[1..]
                .iter()
                .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
                .collect(),
        }
    }

    pub fn column(&self, name: &str) -> Vec<f64> {
        let j = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.names));
        self.rows.iter().map(|r| r[j]).collect()
    }

    /// The last `#` line (drape's `# status: …`).
    pub fn status(&self) -> &str {
        self.comments.last().map_or("", String::as_str)
    }
}

/// `drape ARGS` in `dir`, with `envs` added to the packaged FMUs' `DRAPE_FMU_DIR`, standard
/// input closed, under a watchdog of `secs` seconds: a hang (a FIFO waited on, a worker that
/// never ends) fails the test instead of blocking it.
pub fn drape_watched(
    dir: &Path,
    envs: &[(&str, &std::ffi::OsStr)],
    args: &[&str],
    secs: u64,
) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(args)
        .current_dir(dir)
        .env("DRAPE_FMU_DIR", fmu_dir())
        .envs(envs.iter().copied())
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(secs);
    while child.try_wait().unwrap().is_none() {
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("drape {args:?} still running after {secs} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}
