//! Scale-out of `drape survey` through the CLI: plan → task → merge gives the local
//! survey's summary.csv byte for byte, and bad inputs are refused naming the culprit.
//! Few seeds, two sampling modes and a 400 m track keep it to seconds.

mod common;

use common::stderr;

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

#[track_caller]
fn ok(o: &Output) {
    assert!(o.status.success(), "drape failed: {}", stderr(o));
}

#[track_caller]
fn refused(o: &Output, needles: &[&str]) {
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
