//! `cargo xtask <task>`: the one entry point for project tasks.
//!
//! * `fmus`  — build the FMU crates (release), regenerate modelDescriptions/, package target/fmus/<Id>.fmu
//!   (FMI 2.0) and target/fmus/fmi3/<Id>.fmu (FMI 3.0, the same library)
//! * `xml`   — regenerate modelDescriptions/ only; `xml --check` fails on drift
//! * `test`  — `fmus`, then every Rust test, then the Python tests (pytest in .venv)
//! * `run`   — `fmus`, then the main job (`drape` with the given arguments or the default)
//! * `bench` — `fmus`, then the performance report (bench/report.md, bench/report.json)

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

type Result<T> = std::result::Result<T, String>;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
}

fn run(cmd: &mut Command) -> Result<()> {
    eprintln!("xtask: running {cmd:?}");
    let st = cmd
        .status()
        .map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    if st.success() {
        Ok(())
    } else {
        Err(format!("{cmd:?} failed with {st}"))
    }
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

/// One FMU crate, as `drape-fmus list` prints it (the list and the tables live in
/// fmus/registry, so xtask links no FMU crate).
struct FmuCrate {
    package: String,
    lib_file: String,
    dir: String,
    id: String,
}

/// `cargo run -p drape-fmus -- args`.
fn drape_fmus(args: &[&str]) -> Command {
    let mut c = cargo();
    c.args(["run", "-q", "-p", "drape-fmus", "--"]).args(args);
    c
}

fn fmu_list() -> Result<Vec<FmuCrate>> {
    let mut c = drape_fmus(&["list"]);
    let out = c.output().map_err(|e| format!("cannot start {c:?}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{c:?} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(
            |l| match l.split_whitespace().collect::<Vec<_>>().as_slice() {
                [package, lib_file, dir, id] => Ok(FmuCrate {
                    package: package.to_string(),
                    lib_file: lib_file.to_string(),
                    dir: dir.to_string(),
                    id: id.to_string(),
                }),
                _ => Err(format!("drape-fmus list: unexpected line {l:?}")),
            },
        )
        .collect()
}

/// Write modelDescriptions/<Id>.xml for every FMU; with `check`, only compare.
fn xml(check: bool) -> Result<()> {
    let dir = root().join("modelDescriptions");
    let dir = dir.to_string_lossy();
    let mut args = vec!["xml", dir.as_ref()];
    if check {
        args.push("--check");
    }
    run(&mut drape_fmus(&args))
}

fn add_file(zip: &mut zip::ZipWriter<std::fs::File>, name: &str, data: &[u8]) -> Result<()> {
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    zip.start_file(name, opts).map_err(|e| e.to_string())?;
    zip.write_all(data).map_err(|e| e.to_string())
}

fn collect_files(dir: &Path, base: &Path, out: &mut Vec<(String, PathBuf)>) -> Result<()> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok())
        .collect();
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            collect_files(&p, base, out)?;
        } else {
            let rel = p
                .strip_prefix(base)
                .map_err(|e| e.to_string())?
                .to_string_lossy()
                .replace('\\', "/");
            out.push((rel, p));
        }
    }
    Ok(())
}

/// The bytes of `so` without debug info, its debug info written to `debug` (linked by
/// `.gnu_debuglink`, so gdb and valgrind beside it in the unpacked tree find it): the
/// packaged FMUs carry no DWARF and no static symbol table (`--strip-unneeded` keeps the
/// dynamic symbols, the FMI functions): smaller, faster to unzip. Without `objcopy` the library is
/// packaged as built, with a warning.
fn stripped(so: &Path, debug: &Path) -> Result<Vec<u8>> {
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()));
    if Command::new("objcopy").arg("--version").output().is_err() {
        eprintln!("xtask: WARNING: objcopy not found: FMUs packaged with their debug info");
        return read(so);
    }
    if let Some(dir) = debug.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let tmp = debug.with_extension("stripped");
    run(Command::new("objcopy")
        .arg("--only-keep-debug")
        .arg(so)
        .arg(debug))?;
    run(Command::new("objcopy")
        .arg("--strip-unneeded")
        .arg(format!("--add-gnu-debuglink={}", debug.display()))
        .arg(so)
        .arg(&tmp))?;
    let bin = read(&tmp)?;
    let _ = std::fs::remove_file(&tmp);
    Ok(bin)
}

/// One FMU's files: `modelDescription.xml`, `binaries/<platform>/<id>.so`,
/// `documentation/index.html` and the crate's `resources/`.
struct Package<'a> {
    id: &'a str,
    xml: &'a str,
    doc: &'a str,
    bin: &'a [u8],
    platform: &'a str,
}

impl Package<'_> {
    /// Write the zip `fmu_path` and the unpacked `tree` beside it (what hosts see after
    /// unzipping, used by the FFI tests); an existing tree's `.debug` is kept.
    fn write(&self, tree: &Path, fmu_path: &Path, res: &Path) -> Result<()> {
        let err = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
        let bin_dir = tree.join("binaries").join(self.platform);
        let so_name = format!("binaries/{}/{}.so", self.platform, self.id);
        std::fs::create_dir_all(&bin_dir).map_err(|e| err(&bin_dir, e))?;
        std::fs::create_dir_all(tree.join("documentation")).map_err(|e| err(tree, e))?;
        let mut files: Vec<(String, Vec<u8>)> = vec![
            ("modelDescription.xml".into(), self.xml.as_bytes().to_vec()),
            (so_name, self.bin.to_vec()),
            (
                "documentation/index.html".into(),
                self.doc.as_bytes().to_vec(),
            ),
        ];
        if res.is_dir() {
            let mut found = Vec::new();
            collect_files(res, res, &mut found)?;
            for (rel, p) in found {
                let data = std::fs::read(&p).map_err(|e| err(&p, e))?;
                files.push((format!("resources/{rel}"), data));
            }
        }
        let file = std::fs::File::create(fmu_path).map_err(|e| err(fmu_path, e))?;
        let mut zip = zip::ZipWriter::new(file);
        for (name, data) in &files {
            add_file(&mut zip, name, data)?;
            let dst = tree.join(name);
            if let Some(parent) = dst.parent() {
                std::fs::create_dir_all(parent).map_err(|e| err(parent, e))?;
            }
            std::fs::write(&dst, data).map_err(|e| err(&dst, e))?;
        }
        zip.finish().map_err(|e| e.to_string())?;
        Ok(())
    }
}

/// Build every FMU crate in release mode and package it.
fn fmus() -> Result<()> {
    xml(false)?;
    let list = fmu_list()?;
    let generated = target_dir().join("fmus-generated");
    run(&mut drape_fmus(&["generate", &generated.to_string_lossy()]))?;
    let mut c = cargo();
    c.args(["build", "--release"]);
    let mut features = Vec::new();
    for f in &list {
        c.args(["-p", &f.package]);
        features.push(format!("{}/export", f.package));
    }
    c.args(["--features", &features.join(",")]);
    run(&mut c)?;
    let out_dir = target_dir().join("fmus");
    std::fs::create_dir_all(out_dir.join("fmi3")).map_err(|e| e.to_string())?;
    for f in &list {
        let id = f.id.as_str();
        let so = target_dir().join("release").join(&f.lib_file);
        let read =
            |p: PathBuf| std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()));
        // FMI 2.0 first: its tree keeps the library's debug info (one copy is enough).
        let tree = out_dir.join(id);
        let _ = std::fs::remove_dir_all(&tree);
        let debug = tree
            .join("binaries/linux64/.debug")
            .join(format!("{id}.so.debug"));
        let bin = stripped(&so, &debug)?;
        let _ = std::fs::remove_dir_all(out_dir.join("fmi3").join(id));
        // One binary, two FMUs: the .so exports the fmi2* and the fmi3* functions.
        for (md, platform, tree) in [
            (generated.join(id), "linux64", tree),
            (
                generated.join("fmi3").join(id),
                "x86_64-linux",
                out_dir.join("fmi3").join(id),
            ),
        ] {
            let xml = read(md.join("modelDescription.xml"))?;
            // Each standard's own page: the FMI 3.0 one lists its arrays and tokens.
            let doc = read(md.join("documentation").join("index.html"))?;
            let fmu_path = tree.with_extension("fmu");
            let pkg = Package {
                id,
                xml: &xml,
                doc: &doc,
                bin: &bin,
                platform,
            };
            pkg.write(&tree, &fmu_path, &root().join(&f.dir).join("resources"))?;
            eprintln!("xtask: packaged {}", fmu_path.display());
        }
        // The FMI 3.0 tree's library finds its debug info through .gnu_debuglink too.
        let debug3 = out_dir
            .join("fmi3")
            .join(id)
            .join("binaries/x86_64-linux/.debug");
        std::fs::create_dir_all(&debug3).map_err(|e| e.to_string())?;
        let _ = std::fs::remove_file(debug3.join(format!("{id}.so.debug")));
        std::fs::hard_link(&debug, debug3.join(format!("{id}.so.debug")))
            .or_else(|_| std::fs::copy(&debug, debug3.join(format!("{id}.so.debug"))).map(|_| ()))
            .map_err(|e| e.to_string())?;
    }
    foreign_fmus()
}

/// The foreign test FMUs (tests/foreign/README.md): (FMU name = modelIdentifier, model source
/// in tests/foreign/models/). Each is the shared shell tests/foreign/shell.c over its model,
/// with the hand-written tests/foreign/<Name>/modelDescription.xml.
const FOREIGN_FMUS: &[(&str, &str)] = &[
    ("Rollback", "rollback.c"),
    ("Aliases", "aliases.c"),
    ("NoInitialUnknowns", "initial_unknowns.c"),
    ("EmptyInitialUnknowns", "initial_unknowns.c"),
    ("Gain", "gain.c"),
    ("Stair", "stair.c"),
    ("Source", "source.c"),
    ("Types", "types.c"),
];

/// The value of attribute `name` of the root element `<fmiModelDescription ...>` of `xml`.
fn root_attribute(xml: &str, name: &str) -> Option<String> {
    let start = xml.find("<fmiModelDescription")?;
    let tag = &xml[start..start + xml[start..].find('>')?];
    let key = format!("{name}=\"");
    let at = tag.match_indices(&key).map(|(i, _)| i).find(|&i| {
        tag[..i]
            .chars()
            .next_back()
            .is_some_and(char::is_whitespace)
    })?;
    let rest = &tag[at + key.len()..];
    Some(rest[..rest.find('"')?].to_string())
}

/// Compile every foreign test FMU with the system C compiler (`$CC`, else `cc`) and package it
/// as target/fmus/foreign/<Name>.fmu (modelDescription.xml, binaries/linux64/<Name>.so). The
/// binary's GUID is the one of its modelDescription.xml (passed as `-DMODEL_GUID`).
fn foreign_fmus() -> Result<()> {
    let src = root().join("tests").join("foreign");
    let build = target_dir().join("foreign-build");
    let out_dir = target_dir().join("fmus").join("foreign");
    for dir in [&build, &out_dir] {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    for (name, model) in FOREIGN_FMUS {
        let md_path = src.join(name).join("modelDescription.xml");
        let xml =
            std::fs::read_to_string(&md_path).map_err(|e| format!("{}: {e}", md_path.display()))?;
        let guid = root_attribute(&xml, "guid")
            .ok_or_else(|| format!("{}: no guid attribute", md_path.display()))?;
        if !xml.contains(&format!("modelIdentifier=\"{name}\"")) {
            return Err(format!(
                "{}: modelIdentifier is not {name}",
                md_path.display()
            ));
        }
        let so = build.join(format!("{name}.so"));
        run(Command::new(&cc)
            .args(["-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Werror"])
            .arg("-fvisibility=hidden")
            .arg(format!("-DMODEL_IDENTIFIER=\"{name}\""))
            .arg(format!("-DMODEL_GUID=\"{guid}\""))
            .arg(src.join("shell.c"))
            .arg(src.join("models").join(model))
            .arg("-o")
            .arg(&so)
            .arg("-lm"))?;
        let bin = std::fs::read(&so).map_err(|e| format!("{}: {e}", so.display()))?;
        let fmu_path = out_dir.join(format!("{name}.fmu"));
        let file =
            std::fs::File::create(&fmu_path).map_err(|e| format!("{}: {e}", fmu_path.display()))?;
        let mut zip = zip::ZipWriter::new(file);
        add_file(&mut zip, "modelDescription.xml", xml.as_bytes())?;
        add_file(&mut zip, &format!("binaries/linux64/{name}.so"), &bin)?;
        zip.finish().map_err(|e| e.to_string())?;
        eprintln!("xtask: packaged {}", fmu_path.display());
    }
    Ok(())
}

/// `.venv` with the pinned `tests/requirements.txt`: created if missing, brought up to the pins
/// every time (pip is quick when they are already met), so a stale venv cannot pass for a good one.
fn venv_python() -> Result<PathBuf> {
    let venv = root().join(".venv");
    let py = venv.join("bin").join("python");
    if !py.exists() {
        run(Command::new("python3").args(["-m", "venv"]).arg(&venv))?;
    }
    run(Command::new(&py)
        .args([
            "-m",
            "pip",
            "install",
            "-q",
            "--disable-pip-version-check",
            "-r",
        ])
        .arg(root().join("tests/requirements.txt")))?;
    Ok(py)
}

/// Test binaries that exercise the FMUs' C boundary; `test` reruns them under memcheck.
const FFI_TESTS: &[(&str, &str)] = &[
    ("vehicle", "ffi"),
    ("sensor-suite", "fmu"),
    ("estimator-controller", "fmu"),
    ("planner", "fmu"),
    ("drape-fmus", "ffi_misuse"),
    ("drape-fmus", "ffi3_misuse"),
];

/// Paths of the test executables cargo built for (package, test target).
fn test_executables(fmu_dir: &Path) -> Result<Vec<PathBuf>> {
    let mut c = cargo();
    c.args(["test", "--no-run", "--message-format=json"]);
    for (p, t) in FFI_TESTS {
        c.args(["-p", p, "--test", t]);
    }
    let out = c
        .env("DRAPE_FMU_DIR", fmu_dir)
        .output()
        .map_err(|e| format!("cargo test --no-run: {e}"))?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut exes = Vec::new();
    for line in text.lines() {
        // {"reason":"compiler-artifact",...,"target":{"kind":["test"],"name":"ffi",...},"executable":"/path"}
        if !line.contains("\"compiler-artifact\"") || !line.contains("\"kind\":[\"test\"]") {
            continue;
        }
        if let Some(exe) = line
            .split("\"executable\":\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
        {
            exes.push(PathBuf::from(exe));
        }
    }
    Ok(exes)
}

/// Rerun the FFI tests under valgrind memcheck; any invalid read/write fails the run.
fn valgrind(fmu_dir: &Path) -> Result<()> {
    let have = Command::new("valgrind").arg("--version").output().is_ok();
    if !have {
        if std::env::var_os("DRAPE_REQUIRE_VALGRIND").is_some() {
            return Err("valgrind not found (DRAPE_REQUIRE_VALGRIND is set)".into());
        }
        eprintln!("xtask: WARNING: valgrind not installed: FFI tests were NOT run under memcheck");
        return Ok(());
    }
    for exe in test_executables(fmu_dir)? {
        run(Command::new("valgrind")
            .args(["-q", "--error-exitcode=97", "--leak-check=no"])
            .arg(&exe)
            .args(["--test-threads=1"])
            .env("DRAPE_FMU_DIR", fmu_dir))?;
    }
    Ok(())
}

fn test() -> Result<()> {
    // The venv first: Rust tests use it too (orchestrator/tests/foreign_fmu.rs builds a
    // PythonFMU with it), so a fresh clone must have it before `cargo test`.
    let py = venv_python()?;
    fmus()?;
    let fmu_dir = target_dir().join("fmus");
    run(cargo()
        .args(["test", "--workspace", "--all-targets", "--no-fail-fast"])
        .env("DRAPE_FMU_DIR", &fmu_dir))?;
    // The project's regression suite (docs/regression.md); the JUnit report is for CI.
    run(cargo()
        .args(["run", "--quiet", "-p", "drape", "--", "regress"])
        .args(["tests/regression/suite.toml", "--junit"])
        .arg(target_dir().join("regression/junit.xml"))
        .env("DRAPE_FMU_DIR", &fmu_dir))?;
    valgrind(&fmu_dir)?;
    run(Command::new(py)
        .current_dir(root())
        .args(["-m", "pytest", "-q", "tests"])
        .env("DRAPE_FMU_DIR", &fmu_dir))?;
    Ok(())
}

/// What `cargo xtask run` hands to `drape`: the given arguments, or by default `survey` (the
/// magma-chamber case study, results in results/magma_chamber/), as the README promises.
/// A leading `--` (`cargo xtask run -- survey --seeds 100`) is dropped.
fn main_job_args(args: &[String]) -> Vec<String> {
    let args = match args.first().map(String::as_str) {
        Some("--") => &args[1..],
        _ => args,
    };
    if args.is_empty() {
        vec!["survey".to_string()]
    } else {
        args.to_vec()
    }
}

/// The main job: package the FMUs, then run `drape` (release) with [`main_job_args`].
fn run_main_job(args: &[String]) -> Result<()> {
    fmus()?;
    std::fs::create_dir_all(root().join("results")).map_err(|e| e.to_string())?;
    run(cargo()
        .args(["run", "--release", "--quiet", "-p", "drape", "--"])
        .args(main_job_args(args)))
}

/// The performance report: bench/report.md and bench/report.json (orchestrator/benches/report/).
fn bench(args: &[String]) -> Result<()> {
    fmus()?;
    run(cargo().args(["build", "--release", "-p", "drape"]))?;
    venv_python()?;
    run(cargo()
        .args(["bench", "-p", "drape", "--bench", "report", "--"])
        .args(args))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let r = match args.first().map(String::as_str) {
        Some("fmus") => fmus(),
        Some("xml") => xml(args.iter().any(|a| a == "--check")),
        Some("test") => test(),
        Some("run") => run_main_job(&args[1..]),
        Some("bench") => bench(&args[1..]),
        Some("valgrind") => valgrind(&target_dir().join("fmus")),
        _ => Err("usage: cargo xtask <fmus | xml [--check] | test | run [drape args] | bench [--quick] | valgrind>".to_string()),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `cargo xtask run` with no arguments is the case study (`drape survey`), and the README's
    /// "Two commands" say so; any arguments are passed through unchanged.
    #[test]
    fn the_main_job_is_the_case_study() {
        assert_eq!(main_job_args(&[]), vec!["survey".to_string()]);
        let given = vec!["run".to_string(), "systems/auv_survey.ssd".to_string()];
        assert_eq!(main_job_args(&given), given);
        let dashed = vec![
            "--".to_string(),
            "survey".to_string(),
            "--seeds".to_string(),
        ];
        assert_eq!(main_job_args(&dashed), dashed[1..].to_vec());
        assert_eq!(
            main_job_args(&["--".to_string()]),
            vec!["survey".to_string()]
        );
        let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
        let two = &readme[readme
            .find("## Two commands")
            .expect("a Two commands section")..];
        assert!(
            two.contains("cargo xtask run ") && two.contains("runs `drape survey`"),
            "README's Two commands no longer say that `cargo xtask run` runs `drape survey`"
        );
    }
}
