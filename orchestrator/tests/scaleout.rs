//! Scale-out of `drape survey` through the CLI: plan → task → merge gives the local
//! survey's summary.csv byte for byte, and bad inputs are refused naming the culprit.
//! Few seeds, two sampling modes and a 400 m track keep it to seconds.

mod common;

use common::{ok, refused};

use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};

fn drape(args: &[&str], stdin: Option<&[u8]>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_drape"));
    c.args(args)
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = c.spawn().expect("drape starts");
    if let Some(bytes) = stdin {
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(bytes)
            .expect("write stdin");
    }
    child.wait_with_output().expect("drape ends")
}

/// What every plan → task → merge test starts from: a scratch directory, the FMU directory
/// and system file as arguments, and the usual names in the scratch directory.
struct Setup {
    tmp: tempfile::TempDir,
    fmu_dir: String,
    system: String,
    local: String,
    plan: String,
    part: String,
    merged: String,
}

impl Setup {
    fn new() -> Setup {
        let tmp = tempfile::tempdir().unwrap();
        let p = |s: &str| tmp.path().join(s).display().to_string();
        let (local, plan, part, merged) = (p("local"), p("tasks.jsonl"), p("part"), p("merged"));
        Setup {
            fmu_dir: common::fmu_dir().display().to_string(),
            system: common::auv_system().display().to_string(),
            local,
            plan,
            part,
            merged,
            tmp,
        }
    }
}

/// The survey's arguments, shared by the local run, the plan and the merge.
fn survey_args(fmu_dir: &str, system: &str) -> Vec<String> {
    [
        "survey",
        "--seeds",
        "2",
        "--track-length",
        "400",
        "--sampling",
        "interval_mean,stencil_matched",
        "--pareto-lambdas",
        "1e6,1e8",
        "--fmu-dir",
        fmu_dir,
        "--system",
        system,
        "--quiet",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn with<'a, S: AsRef<str>>(base: &'a [S], more: &[&'a str]) -> Vec<&'a str> {
    base.iter()
        .map(AsRef::as_ref)
        .chain(more.iter().copied())
        .collect()
}

fn summary_csv(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("magma_chamber/summary.csv")).expect("summary.csv")
}

/// The `table=pareto` lines of summary.csv.
fn pareto_csv_rows(dir: &Path) -> Vec<String> {
    String::from_utf8(summary_csv(dir))
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("pareto,"))
        .map(str::to_string)
        .collect()
}

/// summary.md's Pareto section(s): from each `## Pareto` heading to the next heading.
fn pareto_md(dir: &Path) -> String {
    let md = std::fs::read_to_string(dir.join("magma_chamber/summary.md")).expect("summary.md");
    let mut out = String::new();
    let mut on = false;
    for l in md.lines() {
        if l.starts_with("## ") || l.starts_with("# ") {
            on = l.starts_with("## Pareto");
        }
        if on {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

#[test]
fn plan_task_merge_equals_the_local_survey_and_refuses_what_does_not_fit() {
    let Setup {
        tmp,
        fmu_dir,
        system,
        local,
        plan,
        part,
        merged,
    } = Setup::new();
    let p = |s: &str| tmp.path().join(s).display().to_string();
    let base = survey_args(&fmu_dir, &system);

    ok(&drape(&with(&base, &["-o", &local]), None));
    let planout = p("planout");
    ok(&drape(
        &with(&base, &["--plan", &plan, "-o", &planout]),
        None,
    ));
    let lines = std::fs::read_to_string(&plan).unwrap();
    let n = lines.lines().count();
    // 1 case × 2 samplings × 4 default planners × estimator on/off × 2 seeds, then the
    // Pareto sweep: 2 λ × 2 seeds.
    assert_eq!(n, 36);
    assert_eq!(
        lines.lines().filter(|l| l.contains("jerk_weight")).count(),
        4,
        "the Pareto sweep's runs are in the plan"
    );
    // Every line is plain JSON, self-contained.
    for l in lines.lines() {
        let v: serde_json::Value = serde_json::from_str(l).expect("a JSON line");
        for k in ["id", "drape_version", "fmus", "spec", "scenario", "label"] {
            assert!(v.get(k).is_some(), "{k} missing in {l}");
        }
        assert_eq!(v["fmus"].as_object().unwrap().len(), 4);
    }
    // Nothing ran: no output directory.
    assert!(!Path::new(&planout).exists());

    // Two chunks, the second from stdin; then the first task again (a retry).
    let task = |extra: &[&str], stdin: Option<&[u8]>| {
        let mut a = vec!["task"];
        a.extend_from_slice(extra);
        a.extend_from_slice(&["-o", &part, "--fmu-dir", &fmu_dir, "--quiet"]);
        drape(&a, stdin)
    };
    ok(&task(&[&plan, "--index", "0..10"], None));
    ok(&task(&["-", "--index", "10..=35"], Some(lines.as_bytes())));
    ok(&task(&[&plan, "--index", "0", "--chunk", "4"], None));
    assert_eq!(std::fs::read_dir(&part).unwrap().count(), n);

    ok(&drape(
        &with(&base, &["--merge", &part, "--plan", &plan, "-o", &merged]),
        None,
    ));
    assert!(
        summary_csv(Path::new(&merged)) == summary_csv(Path::new(&local)),
        "merged summary.csv differs from the local one"
    );
    // The Pareto sweep's rows and section: there, and the same as the local survey's.
    let rows = pareto_csv_rows(Path::new(&merged));
    // 4 planners × 7 metrics + 2 λ × 8 metrics (jerk_weight too).
    assert_eq!(rows.len(), 4 * 7 + 2 * 8, "{rows:?}");
    assert_eq!(rows, pareto_csv_rows(Path::new(&local)));
    let section = pareto_md(Path::new(&merged));
    assert!(
        section.contains("λ = 1e6") && section.contains("λ = 1e8"),
        "{section}"
    );
    assert_eq!(section, pareto_md(Path::new(&local)));
    assert!(Path::new(&merged)
        .join("magma_chamber/pareto.png")
        .is_file());

    // A merge with other λ values is refused like any other argument mismatch.
    let lambdas: Vec<&str> = with(&base, &["--merge", &part, "--plan", &plan, "-o", &merged])
        .into_iter()
        .map(|a| if a == "1e6,1e8" { "1e6,1e7" } else { a })
        .collect();
    refused(
        &drape(&lambdas, None),
        &["does not match", "jerk_weight", "10000000.0"],
    );

    // A plan made with other arguments is refused.
    let other = with(&base, &["--merge", &part, "--plan", &plan, "-o", &merged]);
    let other: Vec<&str> = other
        .iter()
        .map(|a| if *a == "2" { "3" } else { a })
        .collect();
    refused(
        &drape(&other, None),
        &["does not match", "36 tasks planned"],
    );

    // A missing run is named; --partial merges anyway and says so.
    let first = lines.lines().next().unwrap();
    let id = serde_json::from_str::<serde_json::Value>(first).unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let file = Path::new(&part).join(format!("{id}.json"));
    let saved = std::fs::read(&file).unwrap();
    std::fs::remove_file(&file).unwrap();
    let merge = with(&base, &["--merge", &part, "--plan", &plan, "-o", &merged]);
    refused(&drape(&merge, None), &["1 of 36 runs", &id, "--partial"]);
    ok(&drape(&with(&merge, &["--partial"]), None));
    let md = std::fs::read_to_string(Path::new(&merged).join("magma_chamber/summary.md")).unwrap();
    assert!(md.contains("partial merge") && md.contains(&id), "{md}");
    // A missing run of the Pareto sweep (the last task) leaves its λ one seed short and the
    // other rows as they were.
    let last = serde_json::from_str::<serde_json::Value>(lines.lines().last().unwrap()).unwrap();
    assert!(
        last["spec"]["extra"].to_string().contains("jerk_weight"),
        "{last}"
    );
    let last_file = Path::new(&part).join(format!("{}.json", last["id"].as_str().unwrap()));
    let last_saved = std::fs::read(&last_file).unwrap();
    std::fs::remove_file(&last_file).unwrap();
    refused(&drape(&merge, None), &["2 of 36 runs", "--partial"]);
    ok(&drape(&with(&merge, &["--partial"]), None));
    let n_of = |label: &str| -> Vec<String> {
        pareto_csv_rows(Path::new(&merged))
            .iter()
            .filter(|r| r.contains(&format!(",{label},")) && r.contains(",std_mgal,"))
            .map(|r| r.split(',').nth(7).unwrap().to_string())
            .collect()
    };
    assert_eq!(n_of("optimal@jerk_weight=1e8"), ["1"]);
    assert_eq!(n_of("optimal@jerk_weight=1e6"), ["2"]);
    std::fs::write(&last_file, &last_saved).unwrap();

    // A corrupt per-run file is refused with its name.
    std::fs::write(&file, &saved[..saved.len() / 2]).unwrap();
    refused(
        &drape(&merge, None),
        &["corrupt per-run file", &file.display().to_string()],
    );
    // A per-run file of another run under this name is refused.
    let second = Path::new(&part).join(format!(
        "{}.json",
        serde_json::from_str::<serde_json::Value>(lines.lines().nth(1).unwrap()).unwrap()["id"]
            .as_str()
            .unwrap()
    ));
    std::fs::copy(&second, &file).unwrap();
    refused(&drape(&merge, None), &["per-run file of another run", &id]);
    std::fs::write(&file, &saved).unwrap();
    ok(&drape(&merge, None));

    // A task from another drape version, or planned with other FMUs, is refused.
    let v: String = first.replacen(
        &format!("\"drape_version\":\"{}\"", env!("CARGO_PKG_VERSION")),
        "\"drape_version\":\"0.0.0-other\"",
        1,
    );
    assert_ne!(v, first);
    refused(
        &task(&["-"], Some(v.as_bytes())),
        &[&id, "drape 0.0.0-other", env!("CARGO_PKG_VERSION")],
    );
    let fmus = serde_json::from_str::<serde_json::Value>(first).unwrap()["fmus"]["planner"]
        .as_str()
        .unwrap()
        .to_string();
    let g = first.replacen(&fmus, "{00000000-0000-0000-0000-000000000000}", 1);
    refused(
        &task(&["-"], Some(g.as_bytes())),
        &[
            &id,
            "`planner`",
            "{00000000-0000-0000-0000-000000000000}",
            &fmus,
        ],
    );
    // --set-file overrides are planned like --set (file first, --set last) and checked at
    // the merge like them.
    let set_file = p("overrides.set");
    std::fs::write(&set_file, "# a comment\nvehicle.tau=0.02\n").unwrap();
    let set_plan = p("set_tasks.jsonl");
    ok(&drape(
        &with(
            &base,
            &[
                "--set-file",
                &set_file,
                "--set",
                "vehicle.substep=0.01",
                "--plan",
                &set_plan,
            ],
        ),
        None,
    ));
    let set_lines = std::fs::read_to_string(&set_plan).unwrap();
    assert_eq!(set_lines.lines().count(), n);
    for l in set_lines.lines() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        let extra = v["spec"]["extra"].as_array().unwrap();
        assert_eq!(
            extra[..2],
            [
                serde_json::json!(["vehicle.tau", "0.02"]),
                serde_json::json!(["vehicle.substep", "0.01"])
            ],
            "{l}"
        );
    }
    refused(
        &drape(
            &with(
                &base,
                &["--merge", &part, "--plan", &set_plan, "-o", &merged],
            ),
            None,
        ),
        &["does not match", "overrides", "vehicle.tau"],
    );
    // An index past the plan is refused.
    refused(&task(&[&plan, "--index", "36"], None), &["none selected"]);
}

#[test]
fn study_plan_task_merge_equals_the_local_study() {
    let Setup {
        tmp: _tmp,
        fmu_dir,
        system,
        local,
        plan,
        part,
        merged,
    } = Setup::new();
    let base: Vec<String> = [
        "study",
        "--seeds",
        "2",
        "--max-values",
        "2",
        "--track-length",
        "400",
        "--sweeps",
        "timing_offset,response_delay",
        "--fmu-dir",
        &fmu_dir,
        "--system",
        &system,
        "--quiet",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    ok(&drape(&with(&base, &["-o", &local]), None));
    ok(&drape(&with(&base, &["--plan", &plan]), None));
    let n = std::fs::read_to_string(&plan).unwrap().lines().count();
    assert_eq!(n, 32, "2 sweeps × 2 values × 4 planners × 2 seeds");
    ok(&drape(
        &["task", &plan, "-o", &part, "--fmu-dir", &fmu_dir, "--quiet"],
        None,
    ));
    ok(&drape(
        &with(&base, &["--merge", &part, "--plan", &plan, "-o", &merged]),
        None,
    ));
    for csv in ["timing_offset.csv", "response_delay.csv"] {
        let read = |d: &str| std::fs::read(Path::new(d).join("magma_chamber/study").join(csv));
        assert!(
            read(&local).unwrap() == read(&merged).unwrap(),
            "{csv} differs"
        );
    }
    // One run missing: named, and --partial says so in the study's summary.md.
    let first = std::fs::read_dir(&part)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    std::fs::remove_file(&first).unwrap();
    let merge = with(&base, &["--merge", &part, "--plan", &plan, "-o", &merged]);
    refused(&drape(&merge, None), &["1 of 32 runs", "--partial"]);
    ok(&drape(&with(&merge, &["--partial"]), None));
    let md =
        std::fs::read_to_string(Path::new(&merged).join("magma_chamber/study/summary.md")).unwrap();
    assert!(md.contains("partial merge"), "{md}");
}

/// `drape task - --serve` (what the Dask runner keeps on each worker): batches ended by a blank
/// line, one JSON answer line each; a bad batch is answered with its error and the next one
/// still runs; the merge of its files equals the local survey.
#[test]
fn task_serve_runs_batches_and_answers_each() {
    let Setup {
        tmp: _tmp,
        fmu_dir,
        system,
        local,
        plan,
        part,
        merged,
    } = Setup::new();
    let base = survey_args(&fmu_dir, &system);
    ok(&drape(&with(&base, &["-o", &local]), None));
    ok(&drape(&with(&base, &["--plan", &plan]), None));
    let text = std::fs::read_to_string(&plan).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut foreign: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    foreign["drape_version"] = "0.0.0-other".into();
    let mut stdin = String::new();
    for (i, batch) in lines.chunks(12).enumerate() {
        if i == 1 {
            stdin.push_str(&format!("{foreign}\n\n"));
        }
        stdin.push_str(&batch.join("\n"));
        stdin.push_str("\n\n");
    }
    let o = drape(
        &[
            "task",
            "-",
            "--serve",
            "-o",
            &part,
            "--fmu-dir",
            &fmu_dir,
            "--quiet",
        ],
        Some(stdin.as_bytes()),
    );
    ok(&o);
    let answers: Vec<serde_json::Value> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON answer line"))
        .collect();
    assert_eq!(answers.len(), 4, "{answers:?}");
    let err = answers[1]["error"].as_str().expect("the bad batch's error");
    assert!(
        err.contains("0.0.0-other") && err.contains(foreign["id"].as_str().unwrap()),
        "{err}"
    );
    for (a, batch) in [&answers[0], &answers[2], &answers[3]]
        .into_iter()
        .zip(lines.chunks(12))
    {
        let files = a["files"].as_array().expect("the files written");
        assert_eq!(files.len(), batch.len());
        for (f, l) in files.iter().zip(batch) {
            let id = serde_json::from_str::<serde_json::Value>(l).unwrap()["id"].clone();
            assert_eq!(
                f.as_str().unwrap(),
                format!("{}.json", id.as_str().unwrap())
            );
        }
    }
    ok(&drape(
        &with(&base, &["--merge", &part, "--plan", &plan, "-o", &merged]),
        None,
    ));
    assert!(
        summary_csv(Path::new(&merged)) == summary_csv(Path::new(&local)),
        "merged summary.csv differs from the local one"
    );
    // --serve reads stdin only.
    refused(
        &drape(&["task", &plan, "--serve", "-o", &part], None),
        &["--serve", "stdin"],
    );
}

/// `drape ARGS` that must end within `secs` (a FIFO must be refused, not waited on).
fn drape_within(args: &[&str], secs: u64) -> Output {
    common::drape_watched(Path::new("."), &[], args, secs)
}

/// A two-run survey (constant depth, estimator on and off, one seed, 400 m, no Pareto
/// sweep): the plan and per-run files the hostile inputs below are made from.
fn small_args(fmu_dir: &str, system: &str) -> Vec<String> {
    [
        "survey",
        "--seeds",
        "1",
        "--track-length",
        "400",
        "--sampling",
        "interval_mean",
        "--planners",
        "constant_depth",
        "--pareto-lambdas",
        "",
        "--fmu-dir",
        fmu_dir,
        "--system",
        system,
        "--quiet",
        "--no-figures",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// The per-run files of a directory, sorted.
fn run_files(dir: &str) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

/// `text` with the number on the `n`-th line after the first line containing `marker`
/// (n = 1: the next line) replaced by `new`, the line's indentation and comma kept.
fn replace_number_after(text: &str, marker: &str, n: usize, new: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let at = lines
        .iter()
        .position(|l| l.contains(marker))
        .unwrap_or_else(|| panic!("no `{marker}` in the per-run file"))
        + n;
    let l = &lines[at];
    let indent = &l[..l.len() - l.trim_start().len()];
    let key = l
        .trim_start()
        .split_once(": ")
        .map(|(k, _)| format!("{k}: "));
    lines[at] = format!("{indent}{}{new},", key.unwrap_or_default());
    lines.join("\n") + "\n"
}

/// Item: `drape survey --merge DIR --plan P` with per-run files of another survey (other
/// scenario, other --track-length, other --responses) merged without a word. Now every task
/// and per-run file carries the plan's identity and the merge compares every field; a per-run
/// file carries a checksum; non-finite reals, FIFOs and devices are refused; an empty folder
/// with --partial is refused.
#[test]
fn a_merge_refuses_per_run_files_of_another_survey_naming_file_and_field() {
    let Setup {
        tmp,
        fmu_dir,
        system,
        plan,
        part,
        merged,
        ..
    } = Setup::new();
    let p = |s: &str| tmp.path().join(s).display().to_string();
    let base = small_args(&fmu_dir, &system);
    ok(&drape(&with(&base, &["--plan", &plan]), None));
    let lines = std::fs::read_to_string(&plan).unwrap();
    assert_eq!(lines.lines().count(), 2);
    // The plan's identity, the system file's and every FMU archive's hash are in each task.
    let first: serde_json::Value = serde_json::from_str(lines.lines().next().unwrap()).unwrap();
    let identity = first["plan"].as_str().unwrap().to_string();
    assert_eq!(identity.len(), 64, "{first}");
    assert_eq!(first["system_sha256"].as_str().unwrap().len(), 64);
    assert_eq!(first["fmu_sha256"].as_object().unwrap().len(), 4);
    for l in lines.lines() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        assert_eq!(v["plan"], first["plan"]);
    }
    let task = |plan: &str, out: &str| {
        drape(
            &["task", plan, "-o", out, "--fmu-dir", &fmu_dir, "--quiet"],
            None,
        )
    };
    ok(&task(&plan, &part));
    let merge = with(&base, &["--merge", &part, "--plan", &plan, "-o", &merged]);
    ok(&drape(&merge, None));

    // Per-run files of another survey, each under the names of this plan's files: refused,
    // naming the file and the field that differs.
    let other = |from: &str, to: &str| -> Vec<String> {
        base.iter()
            .map(|a| if a == from { to.to_string() } else { a.clone() })
            .collect()
    };
    let mut scenario = base.clone();
    scenario.extend(["--scenario".to_string(), "magma_chamber_700m".to_string()]);
    let mut responses = base.clone();
    responses.extend(["--responses".to_string(), "delay".to_string()]);
    for (name, args, field) in [
        ("track", other("400", "600"), "`track_length`"),
        ("scenario", scenario, "`scenario`"),
        ("responses", responses, "`responses`"),
    ] {
        let (oplan, opart) = (p(&format!("{name}.jsonl")), p(&format!("{name}_part")));
        ok(&drape(&with(&args, &["--plan", &oplan]), None));
        ok(&task(&oplan, &opart));
        let foreign = with(&base, &["--merge", &opart, "--plan", &plan, "-o", &merged]);
        let first_file = run_files(&opart)[0].display().to_string();
        refused(
            &drape(&foreign, None),
            &["per-run file of another plan", &first_file, field],
        );
        // Without --plan too (the merge's own arguments make the identity).
        let foreign = with(&base, &["--merge", &opart, "-o", &merged]);
        refused(&drape(&foreign, None), &["another plan", field]);
        // One foreign file among the right ones: that file is named.
        let mixed = p(&format!("{name}_mixed"));
        std::fs::create_dir(&mixed).unwrap();
        for f in run_files(&part) {
            std::fs::copy(&f, Path::new(&mixed).join(f.file_name().unwrap())).unwrap();
        }
        let last = run_files(&opart).pop().unwrap();
        let target = Path::new(&mixed).join(last.file_name().unwrap());
        std::fs::copy(&last, &target).unwrap();
        refused(
            &drape(
                &with(&base, &["--merge", &mixed, "--plan", &plan, "-o", &merged]),
                None,
            ),
            &[&target.display().to_string(), field],
        );
    }

    // A per-run file whose content changed after drape task wrote it: the checksum.
    let files = run_files(&part);
    let victim = files[1].clone();
    let saved = std::fs::read_to_string(&victim).unwrap();
    let edited = replace_number_after(&saved, "three_point: {", 1, "0.5");
    assert_ne!(edited, saved);
    std::fs::write(&victim, &edited).unwrap();
    refused(
        &drape(&merge, None),
        &[
            "corrupt per-run file",
            &victim.display().to_string(),
            "checksum mismatch",
        ],
    );
    // Cut: no checksum line.
    std::fs::write(&victim, &saved[..saved.len() - 100]).unwrap();
    refused(
        &drape(&merge, None),
        &["corrupt per-run file", &victim.display().to_string(), "cut"],
    );
    // -Infinity and 1e400 (which reads as inf), in a file whose checksum agrees: refused
    // naming file, row and column.
    let reseal = |text: &str| {
        let body = text
            .trim_end_matches('\n')
            .rsplit_once('\n')
            .map(|(b, _)| b)
            .unwrap();
        drape::survey::scaleout::seal(body)
    };
    assert_eq!(reseal(&saved), saved, "seal reproduces drape task's file");
    let body_edit = |marker: &str, n: usize, new: &str| {
        let text = replace_number_after(&saved, marker, n, new);
        reseal(&text)
    };
    std::fs::write(&victim, body_edit("three_point: {", 1, "-Infinity")).unwrap();
    refused(
        &drape(&merge, None),
        &[
            &victim.display().to_string(),
            "-inf in field `result.three_point.std`",
            "finite",
        ],
    );
    std::fs::write(&victim, body_edit("delay: [", 2, "1e400")).unwrap();
    refused(
        &drape(&merge, None),
        &[
            &victim.display().to_string(),
            "inf in row 1 of column `result.responses[0].delay`",
        ],
    );
    // A series row (the run keeping its series for the figures).
    let series = files
        .iter()
        .find(|f| {
            std::fs::read_to_string(f)
                .unwrap()
                .contains("\n      z: [\n")
        })
        .expect("a run with its series")
        .clone();
    let series_saved = std::fs::read_to_string(&series).unwrap();
    let lines_of = |t: &str| t.lines().map(str::to_string).collect::<Vec<_>>();
    let at = lines_of(&series_saved)
        .iter()
        .position(|l| l == "      z: [")
        .unwrap();
    let mut l = lines_of(&series_saved);
    l[at + 18] = "        1e400,".into();
    std::fs::write(&series, reseal(&(l.join("\n") + "\n"))).unwrap();
    refused(
        &drape(&merge, None),
        &[
            &series.display().to_string(),
            "inf in row 17 of column `result.series.z`",
        ],
    );
    std::fs::write(&series, &series_saved).unwrap();
    std::fs::write(&victim, &saved).unwrap();
    ok(&drape(&merge, None));

    // A FIFO or a device as a per-run file, and a FIFO as the plan or the task file: refused
    // before anything opens them (so no hang), naming the kind.
    std::fs::remove_file(&victim).unwrap();
    let mkfifo = |path: &str| {
        let st = Command::new("mkfifo").arg(path).status().expect("mkfifo");
        assert!(st.success());
    };
    mkfifo(&victim.display().to_string());
    let o = drape_within(&merge, 60);
    refused(
        &o,
        &[
            &victim.display().to_string(),
            "a FIFO",
            "before it was opened",
        ],
    );
    std::fs::remove_file(&victim).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &victim).unwrap();
    let o = drape_within(&merge, 60);
    refused(&o, &[&victim.display().to_string(), "a character device"]);
    std::fs::remove_file(&victim).unwrap();
    std::fs::write(&victim, &saved).unwrap();
    let fifo = p("fifo.jsonl");
    mkfifo(&fifo);
    let o = drape_within(
        &with(&base, &["--merge", &part, "--plan", &fifo, "-o", &merged]),
        60,
    );
    refused(&o, &[&fifo, "a FIFO"]);
    let o = drape_within(&["task", &fifo, "-o", &p("fifo_part"), "--quiet"], 60);
    refused(&o, &[&fifo, "a FIFO"]);
    assert!(!Path::new(&p("fifo_part")).exists());

    // --partial over an empty folder: nothing to merge is a refusal, not a 0-run summary.
    let empty = p("empty");
    std::fs::create_dir(&empty).unwrap();
    std::fs::remove_dir_all(&merged).unwrap();
    refused(
        &drape(
            &with(
                &base,
                &[
                    "--merge",
                    &empty,
                    "--plan",
                    &plan,
                    "--partial",
                    "-o",
                    &merged,
                ],
            ),
            None,
        ),
        &["none of the 2 runs", &empty, "--partial"],
    );
    assert!(!Path::new(&merged)
        .join("magma_chamber/summary.csv")
        .exists());
    // A missing run is still named without --partial.
    std::fs::remove_file(&victim).unwrap();
    let id = victim.file_stem().unwrap().to_str().unwrap().to_string();
    refused(&drape(&merge, None), &["1 of 2 runs", &id]);
}

/// Items: a task `id` of `../../x` or an absolute path wrote outside `-o`; `"fmus": {}`
/// skipped the GUID check; the first group's file was written before the second group's GUID
/// check failed; `--index 0..=18446744073709551615` wrapped to "0 runs".
#[test]
fn drape_task_writes_only_inside_its_output_directory_and_checks_everything_first() {
    let Setup {
        tmp,
        fmu_dir,
        system,
        plan,
        part,
        ..
    } = Setup::new();
    let p = |s: &str| tmp.path().join(s).display().to_string();
    let base = small_args(&fmu_dir, &system);
    ok(&drape(&with(&base, &["--plan", &plan]), None));
    let text = std::fs::read_to_string(&plan).unwrap();
    let tasks: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let line = |v: &serde_json::Value| format!("{v}\n");
    let task = |file: &str, out: &str| {
        drape(
            &["task", file, "-o", out, "--fmu-dir", &fmu_dir, "--quiet"],
            None,
        )
    };
    // The id names the file: `../../x`, an absolute path, a hidden name are refused, on a
    // task file and on --serve, and nothing is written anywhere.
    let inside = p("deep/er/part");
    let outside = tmp.path().join("deep/x.json");
    for id in [
        "../../x",
        "../x",
        &format!("{}/abs", p("outside")),
        ".hidden",
    ] {
        let mut t = tasks[1].clone();
        t["id"] = id.into();
        let file = p("hostile.jsonl");
        std::fs::write(&file, line(&t)).unwrap();
        refused(&task(&file, &inside), &["not a plain file name", id]);
        let o = drape(
            &[
                "task",
                "-",
                "--serve",
                "-o",
                &inside,
                "--fmu-dir",
                &fmu_dir,
                "--quiet",
            ],
            Some(format!("{}\n", line(&t)).as_bytes()),
        );
        ok(&o);
        let answer: serde_json::Value =
            serde_json::from_slice(o.stdout.split(|&b| b == b'\n').next().unwrap()).unwrap();
        let err = answer["error"].as_str().expect("an error answer");
        assert!(err.contains("not a plain file name"), "{err}");
        assert!(!outside.exists() && !Path::new(&p("outside/abs.json")).exists());
        assert!(run_files(&inside).is_empty());
    }
    // A symlink planted where a per-run file goes is refused, not written through.
    let victim = p("victim.txt");
    std::fs::write(&victim, "keep me").unwrap();
    std::fs::create_dir_all(&part).unwrap();
    let dest = Path::new(&part).join(format!("{}.json", tasks[0]["id"].as_str().unwrap()));
    std::os::unix::fs::symlink(&victim, &dest).unwrap();
    refused(
        &task(&plan, &part),
        &[&dest.display().to_string(), "not a regular file"],
    );
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep me");
    std::fs::remove_file(&dest).unwrap();

    // `"fmus": {}` is refused naming a component; so is an archive hash of another build.
    let mut t = tasks[0].clone();
    t["fmus"] = serde_json::json!({});
    let file = p("nofmus.jsonl");
    std::fs::write(&file, line(&t)).unwrap();
    let out = p("nofmus");
    refused(
        &task(&file, &out),
        &["has no planned FMU GUID", "`fmus` names no component"],
    );
    let mut t = tasks[0].clone();
    t["fmu_sha256"]["vehicle"] = "0".repeat(64).into();
    std::fs::write(&file, line(&t)).unwrap();
    refused(
        &task(&file, &out),
        &["`vehicle`", &"0".repeat(64), "another build"],
    );
    let mut t = tasks[0].clone();
    t["system_sha256"] = "1".repeat(64).into();
    std::fs::write(&file, line(&t)).unwrap();
    refused(&task(&file, &out), &["system file", &"1".repeat(64)]);
    assert!(
        !Path::new(&out).exists(),
        "nothing written by refused tasks"
    );

    // Two groups (another track length loads another survey): the second group's bad GUID
    // stops the batch before the first group's run is written.
    let mut second = tasks[1].clone();
    second["track_length"] = 600.0.into();
    second["fmus"]["planner"] = "{00000000-0000-0000-0000-000000000000}".into();
    let file = p("groups.jsonl");
    std::fs::write(&file, format!("{}{}", line(&tasks[0]), line(&second))).unwrap();
    let out = p("groups");
    refused(
        &task(&file, &out),
        &["`planner`", "{00000000-0000-0000-0000-000000000000}"],
    );
    assert!(
        run_files(&out).is_empty(),
        "the first group wrote {:?}",
        run_files(&out)
    );
    // The same id twice in one batch.
    std::fs::write(&file, format!("{}{}", line(&tasks[0]), line(&tasks[0]))).unwrap();
    refused(&task(&file, &out), &["given twice"]);

    // --index past usize::MAX: refused, not wrapped to "0 runs".
    for index in ["0..=18446744073709551615", "18446744073709551615"] {
        let o = drape(
            &[
                "task",
                &plan,
                "--index",
                index,
                "-o",
                &out,
                "--fmu-dir",
                &fmu_dir,
                "--quiet",
            ],
            None,
        );
        refused(&o, &[index, "overflows"]);
    }
    let o = drape(
        &[
            "task",
            &plan,
            "--index",
            "1..=9223372036854775807",
            "--chunk",
            "4",
            "-o",
            &out,
            "--quiet",
        ],
        None,
    );
    refused(&o, &["overflows", "--chunk 4"]);
    // An empty task file runs nothing and says so.
    let empty = p("empty.jsonl");
    std::fs::write(&empty, "\n").unwrap();
    refused(&task(&empty, &out), &["no tasks"]);
    assert!(run_files(&out).is_empty());
}

/// Item: one non-UTF-8 byte on `--serve`'s stdin ended it with no `{"error"}` answer. Now
/// that batch is answered with an error naming the line and the next batch runs.
#[test]
fn task_serve_answers_a_line_that_is_not_utf8_and_goes_on() {
    let Setup {
        tmp: _tmp,
        fmu_dir,
        system,
        plan,
        part,
        ..
    } = Setup::new();
    let base = small_args(&fmu_dir, &system);
    ok(&drape(&with(&base, &["--plan", &plan]), None));
    let text = std::fs::read_to_string(&plan).unwrap();
    let mut stdin = b"{\"id\": \"\xff\"}\n\n".to_vec();
    stdin.extend_from_slice(text.as_bytes());
    stdin.extend_from_slice(b"\n");
    // A line longer than the limit, then the end of input without a blank line.
    stdin.extend(std::iter::repeat_n(b'x', (1 << 20) + 10));
    let o = drape(
        &[
            "task",
            "-",
            "--serve",
            "-o",
            &part,
            "--fmu-dir",
            &fmu_dir,
            "--quiet",
        ],
        Some(&stdin),
    );
    ok(&o);
    let answers: Vec<serde_json::Value> = String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON answer line"))
        .collect();
    assert_eq!(answers.len(), 3, "{answers:?}");
    let err = answers[0]["error"].as_str().expect("an error answer");
    assert!(
        err.contains("line 1") && err.contains("not UTF-8") && err.contains("0xff"),
        "{err}"
    );
    assert_eq!(answers[1]["files"].as_array().unwrap().len(), 2);
    let err = answers[2]["error"].as_str().expect("an error answer");
    assert!(
        err.contains("line 6") && err.contains("longer than"),
        "{err}"
    );
    assert_eq!(run_files(&part).len(), 2);
}

/// Item: `drape fit-snr --set planner.v_max=0.2` claimed v_max ∈ [0.05 … 0.3] in fit_snr.md
/// and the `.set` header while every run flew 0.2. Now both report the v_max the runs used.
#[test]
fn fit_snr_reports_the_v_max_its_runs_used() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fit");
    let o = drape(
        &[
            "fit-snr",
            "--seeds",
            "3",
            "--track-length",
            "400",
            "--response",
            "none",
            "--set",
            "planner.v_max=0.2",
            "--fmu-dir",
            &common::fmu_dir().display().to_string(),
            "--system",
            &common::auv_system().display().to_string(),
            "-o",
            &out.display().to_string(),
            "-q",
        ],
        None,
    );
    ok(&o);
    let md = std::fs::read_to_string(out.join("fit_snr.md")).unwrap();
    assert!(
        md.contains("`planner.v_max` ∈ [0.2] m/s × seeds 1..=3 = 3 runs"),
        "{md}"
    );
    assert!(
        md.contains("fixes v_max for every run") && md.contains("[0.05, 0.1, 0.2, 0.3]"),
        "{md}"
    );
    let csv = std::fs::read_to_string(out.join("fit_snr.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    for set in std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().path()) {
        if set.extension().is_some_and(|e| e == "set") {
            let text = std::fs::read_to_string(&set).unwrap();
            let header = text.lines().next().unwrap();
            assert!(header.ends_with("planner.v_max [0.2]"), "{header}");
        }
    }
    // A v_max override that is not a velocity is refused before any run.
    let o = drape(
        &[
            "fit-snr",
            "--set",
            "planner.v_max=fast",
            "--fmu-dir",
            &common::fmu_dir().display().to_string(),
            "-o",
            &out.display().to_string(),
            "-q",
        ],
        None,
    );
    refused(
        &o,
        &["planner.v_max=fast", "not a finite positive velocity"],
    );
}

/// The prior map's quality is part of the plan: a plan on a worse map carries it in every
/// task, its per-run files merge under the same `--map-*` arguments (the summary records the
/// quality), and a merge under the default map refuses them.
#[test]
fn a_merge_refuses_per_run_files_of_another_prior_map_quality() {
    let Setup {
        tmp,
        fmu_dir,
        system,
        plan,
        part,
        merged,
        ..
    } = Setup::new();
    let p = |s: &str| tmp.path().join(s).display().to_string();
    let base = small_args(&fmu_dir, &system);
    let worse = with(&base, &["--map-error-rms", "5"]);
    ok(&drape(&with(&worse, &["--plan", &plan]), None));
    let lines = std::fs::read_to_string(&plan).unwrap();
    assert_eq!(lines.lines().count(), 2);
    for l in lines.lines() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        assert_eq!(v["spec"]["prior_map"]["depth_error_rms_m"], 5.0, "{l}");
    }
    // The default plan has no prior_map field (default plans keep their identity) and
    // another identity than the worse map's.
    let dflt_plan = p("default.jsonl");
    ok(&drape(&with(&base, &["--plan", &dflt_plan]), None));
    let dflt = std::fs::read_to_string(&dflt_plan).unwrap();
    assert!(!dflt.contains("prior_map"), "{dflt}");
    let identity = |text: &str| -> String {
        let v: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
        v["plan"].as_str().unwrap().to_string()
    };
    assert_ne!(identity(&lines), identity(&dflt));
    ok(&drape(
        &["task", &plan, "-o", &part, "--fmu-dir", &fmu_dir, "--quiet"],
        None,
    ));
    ok(&drape(
        &with(&worse, &["--merge", &part, "-o", &merged]),
        None,
    ));
    // The workers flew the worse map: the merge equals the local survey on it, not the
    // default map's.
    let local = p("local");
    ok(&drape(&with(&worse, &["-o", &local]), None));
    assert!(summary_csv(Path::new(&merged)) == summary_csv(Path::new(&local)));
    let local_default = p("local_default");
    ok(&drape(&with(&base, &["-o", &local_default]), None));
    assert!(summary_csv(Path::new(&merged)) != summary_csv(Path::new(&local_default)));
    let md = std::fs::read_to_string(Path::new(&merged).join("magma_chamber/summary.md")).unwrap();
    assert!(
        md.contains("| prior map | footprint 50.0 m FWHM, depth error 5.0 m rms"),
        "{md}"
    );
    // The same per-run files under the default map, with or without its plan: refused.
    refused(
        &drape(&with(&base, &["--merge", &part, "-o", &merged]), None),
        &["prior_map"],
    );
    refused(
        &drape(
            &with(&base, &["--merge", &part, "--plan", &plan, "-o", &merged]),
            None,
        ),
        &["does not match"],
    );
    // A quality out of range is refused before planning, naming the parameter.
    refused(
        &drape(
            &with(&base, &["--map-footprint", "0", "--plan", &p("bad.jsonl")]),
            None,
        ),
        &["prior_map.footprint_fwhm_m", "> 0"],
    );
}
