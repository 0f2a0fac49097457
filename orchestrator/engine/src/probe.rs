//! Loading an FMU's binary in a child process first.
//!
//! A broken shared library (truncated, not ELF, wrong constructors) can kill the process
//! that `dlopen`s it with SIGBUS or SIGSEGV, which no Rust code can catch. So `drape check`
//! and `drape run` first load each distinct FMU in a child process (`drape __probe-fmu
//! <fmu>`, with its own temporary directory, removed by the parent whatever happens): it
//! loads the binary, resolves every FMI 2.0 Co-Simulation function and instantiates with the
//! modelDescription's GUID (FMI 3.0: loads the binary and instantiates with the
//! instantiationToken, which resolves the functions drape calls). A child killed by a signal, or one that reports a problem, makes
//! the parent refuse the FMU with a message naming the binary and what failed. Code that
//! crashes later, inside a step, still ends the run: that is not caught.

use crate::fmu::{Fmu, InstanceOptions};
use drape_fmi2::abi::Fmi2Symbols;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The hidden subcommand that runs [`probe_here`].
pub const PROBE_SUBCOMMAND: &str = "__probe-fmu";

/// How long a child may take to load and instantiate one FMU.
pub const PROBE_TIMEOUT: Duration = Duration::from_secs(60);

/// In the child: load `path`'s binary, resolve every function, instantiate with the GUID.
/// Returns the problems found (empty: the binary is usable).
pub fn probe_here(path: &Path) -> Vec<String> {
    let fmu = match Fmu::open(path) {
        Ok(f) => f,
        Err(e) => return vec![e.to_string()],
    };
    let info = fmu.info();
    let v3 = info.fmi_version == crate::slave::FmiVersion::V3;
    let rel = format!(
        "binaries/{}/{}.so",
        crate::fmu::platform(info.fmi_version),
        info.model_identifier
    );
    let instantiate = || {
        let options = InstanceOptions {
            logging_on: false,
            echo_warnings: false,
            structural: Vec::new(),
        };
        match fmu.instantiate_slave("drape-probe", &options) {
            Ok(_) => Vec::new(),
            Err(e) if v3 => vec![format!(
                "{rel}: fmi3InstantiateCoSimulation with the instantiationToken {} failed: {e}",
                info.guid
            )],
            Err(e) => vec![format!(
                "{rel}: fmi2Instantiate with the GUID {} failed: {e}",
                info.guid
            )],
        }
    };
    // A PythonFMU binary needs libpython loaded first, which instantiating does.
    if fmu.is_pythonfmu() {
        let problems = instantiate();
        if !problems.is_empty() {
            return problems;
        }
    }
    let binary = fmu.unzip_dir().join(&rel);
    // SAFETY: loading runs the library's constructors; a crash ends only this child.
    let lib = match unsafe { libloading::Library::new(&binary) } {
        Ok(l) => l,
        Err(e) => return vec![format!("{rel} cannot be loaded: {e}")],
    };
    if v3 {
        // The functions drape calls are checked by instantiating (Fmu3Slave's load).
        drop(lib);
        return instantiate();
    }
    // Every function an FMI 2.0 Co-Simulation binary must export (FMI 2.0.4 §2.1, §4.2):
    // drape-fmi2's list. SAFETY: the symbols are only looked up here, never called.
    let found = unsafe { Fmi2Symbols::load(&lib) };
    let missing: Vec<&str> = Fmi2Symbols::NAMES
        .iter()
        .copied()
        .filter(|name| !found.has(name))
        .collect();
    if !missing.is_empty() {
        return vec![format!(
            "{rel} does not export {} of the FMI 2.0 functions: {}",
            missing.len(),
            missing.join(", ")
        )];
    }
    if fmu.is_pythonfmu() {
        Vec::new()
    } else {
        instantiate()
    }
}

/// In the parent: run [`probe_here`] on `path` in a child (`exe` is drape itself).
pub fn probe_in_child(exe: &Path, path: &Path) -> Vec<String> {
    let tmp = match tempfile::Builder::new().prefix("drape-probe-").tempdir() {
        Ok(t) => t,
        Err(e) => return vec![format!("cannot create a temporary directory: {e}")],
    };
    let child = Command::new(exe)
        .arg(PROBE_SUBCOMMAND)
        .arg(path)
        .env("TMPDIR", tmp.path())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => return vec![format!("cannot start {}: {e}", exe.display())],
    };
    let started = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(st)) => break st,
            Ok(None) if started.elapsed() > PROBE_TIMEOUT => {
                let _ = child.kill();
                let _ = child.wait();
                return vec![format!(
                    "{}: loading and instantiating took more than {} s (killed)",
                    path.display(),
                    PROBE_TIMEOUT.as_secs()
                )];
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(5)),
            Err(e) => return vec![format!("waiting for the probe: {e}")],
        }
    };
    let mut out = String::new();
    if let Some(mut so) = child.stdout.take() {
        let _ = std::io::Read::read_to_string(&mut so, &mut out);
    }
    use std::os::unix::process::ExitStatusExt;
    if let Some(sig) = status.signal() {
        if [libc::SIGINT, libc::SIGTERM, libc::SIGHUP].contains(&sig) {
            return vec![format!(
                "{}: interrupted (signal {sig}) while loading it",
                path.display()
            )];
        }
        return vec![format!(
            "{}: its binary crashed the process loading it ({}); drape refuses it",
            path.display(),
            signal_name(sig)
        )];
    }
    if status.success() {
        return Vec::new();
    }
    let problems: Vec<String> = out.lines().map(str::to_string).collect();
    if problems.is_empty() {
        vec![format!(
            "{}: the probe failed ({status}) without a message",
            path.display()
        )]
    } else {
        problems
    }
}

fn signal_name(sig: i32) -> String {
    let name = match sig {
        libc::SIGBUS => "SIGBUS",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGILL => "SIGILL",
        libc::SIGABRT => "SIGABRT",
        libc::SIGFPE => "SIGFPE",
        libc::SIGKILL => "SIGKILL",
        _ => "",
    };
    format!("signal {sig} {name}").trim_end().to_string()
}

/// Probes each distinct FMU file once; problems prefixed by the FMU's path.
pub fn probe_all(paths: impl IntoIterator<Item = PathBuf>) -> Vec<String> {
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => return vec![format!("cannot find the drape executable: {e}")],
    };
    let mut seen = std::collections::HashSet::new();
    let mut problems = Vec::new();
    for p in paths {
        if seen.insert(p.clone()) {
            problems.extend(probe_in_child(&exe, &p));
        }
    }
    problems
}
