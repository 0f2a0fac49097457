//! `drape plan --check` through the survey's scale-out: plan → task → merge writes the local
//! check's check.csv and plan.md byte for byte; the merge refuses per-run files of another
//! flight, of a survey, a missing, duplicated or tampered run, naming the file; `--dask` is
//! refused naming the runner's command; a survey's task lines keep their format-3 shape and
//! identity. A 1200 m ridge and 2 seeds (6 runs) keep it to seconds.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{ok, refused};

/// A ridge: 2000 m ± 30 m, wavelength 600 m, over 1200 m every 5 m (241 rows).
fn ridge_csv(dir: &Path) -> PathBuf {
    let mut s = String::from("x,depth\n");
    for k in 0..=240 {
        let x = k as f64 * 5.0;
        let d = 2000.0 + 30.0 * (2.0 * std::f64::consts::PI * x / 600.0).sin();
        s.push_str(&format!("{x},{d}\n"));
    }
    let p = dir.join("ridge.csv");
    std::fs::write(&p, s).unwrap();
    p
}

/// `drape ARGS` run in `cwd`, with the packaged FMUs.
fn drape_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(args)
        .current_dir(cwd)
        .env("DRAPE_FMU_DIR", common::fmu_dir())
        .output()
        .unwrap()
}

/// `drape survey --plan PLAN` in `cwd`: one seed of a 400 m line, `interval_mean`, these
/// planners, no Pareto sweep.
fn survey_plan_in(cwd: &Path, planners: &str, plan: &str) -> Output {
    drape_in(
        cwd,
        &[
            "survey",
            "--seeds",
            "1",
            "--track-length",
            "400",
            "--sampling",
            "interval_mean",
            "--planners",
            planners,
            "--pareto-lambdas",
            "",
            "--plan",
            plan,
        ],
    )
}

/// The check's arguments (the same for the local run, the plan and the merge), detail rms
/// `rms`; `-o out` is relative, so runs in different directories have the same arguments.
fn check_args(map: &Path, rms: &str) -> Vec<String> {
    let map = map.display().to_string();
    [
        "plan",
        &map,
        "--check",
        "--seeds",
        "2",
        "--detail-rms",
        rms,
        "-o",
        "out",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn with<'a>(base: &'a [String], more: &[&'a str]) -> Vec<&'a str> {
    base.iter()
        .map(String::as_str)
        .chain(more.iter().copied())
        .collect()
}

/// The task lines of a plan file, parsed.
fn task_lines(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// A per-run file's text with `from` replaced by `to` in its body, sealed again (a file whose
/// checksum holds but whose task is not the plan's).
fn resealed(text: &[u8], from: &str, to: &str) -> String {
    let text = std::str::from_utf8(text).unwrap();
    let body = text.trim_end().rsplit_once('\n').unwrap().0;
    assert!(body.contains(from), "{from} not in the file");
    drape::survey::scaleout::seal(&body.replacen(from, to, 1))
}

#[test]
fn plan_task_merge_equals_the_local_check_and_refuses_what_is_not_this_flight() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let map = ridge_csv(t);
    let (local, dask) = (t.join("local"), t.join("dask"));
    std::fs::create_dir(&local).unwrap();
    std::fs::create_dir(&dask).unwrap();
    let args = check_args(&map, "1");
    ok(&drape_in(&local, &with(&args, &[])));

    let plan = t.join("tasks.jsonl").display().to_string();
    ok(&drape_in(&dask, &with(&args, &["--plan", &plan])));
    assert!(!dask.join("out").exists(), "--plan runs nothing");
    let tasks = task_lines(Path::new(&plan));
    assert_eq!(tasks.len(), 6, "3 planners × 2 seeds");
    for v in &tasks {
        // The flight's site and scenario changes travel in the task itself.
        let sc = &v["inline_scenario"];
        assert_eq!(sc["site"]["map"].as_array().unwrap().len(), 241, "{v}");
        assert_eq!(sc["site"]["detail_rms"], 1.0);
        assert_eq!(sc["track"]["length"], 1200.0);
        assert_eq!(v["spec"]["extra"][0][0], "planner.map_bias_window");
    }
    let part = t.join("part").display().to_string();
    let fmu_dir = common::fmu_dir().display().to_string();
    let task = |index: &str| {
        drape_in(
            t,
            &[
                "task",
                &plan,
                "--index",
                index,
                "-o",
                &part,
                "--fmu-dir",
                &fmu_dir,
                "--quiet",
            ],
        )
    };
    ok(&task("0..3"));
    ok(&task("3..=5"));
    let merge = |plan_file: Option<&str>| {
        let mut a = with(&args, &["--merge", &part]);
        if let Some(p) = plan_file {
            a.extend(["--plan", p]);
        }
        drape_in(&dask, &a)
    };
    ok(&merge(Some(&plan)));
    for f in ["check.csv", "plan.md", "trajectory.csv", "plan.png"] {
        let (a, b) = (local.join("out").join(f), dask.join("out").join(f));
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{f} of the merge differs from the local check's"
        );
    }
    let csv = std::fs::read_to_string(dask.join("out/check.csv")).unwrap();
    assert_eq!(csv.lines().filter(|l| l.starts_with("optimal,")).count(), 2);
    // The merge's provenance is the local command's: no --merge, no --plan.
    assert!(
        !csv.contains("--merge") && !csv.contains("tasks.jsonl"),
        "{csv}"
    );

    refusals(t, &map, &tasks, &merge, &task);
}

/// Each refusal of the merge, the per-run directory restored after each.
fn refusals(
    t: &Path,
    map: &Path,
    tasks: &[serde_json::Value],
    merge: &dyn Fn(Option<&str>) -> Output,
    task: &dyn Fn(&str) -> Output,
) {
    let part = t.join("part");
    let id = |i: usize| tasks[i]["id"].as_str().unwrap().to_string();
    let file = |i: usize| part.join(format!("{}.json", id(i)));
    let kept = std::fs::read(file(0)).unwrap();
    let restore = || std::fs::write(file(0), &kept).unwrap();

    // Another flight's per-run file (detail rms 2): named, with the field that differs.
    let other = t.join("other");
    std::fs::create_dir(&other).unwrap();
    let other_plan = t.join("other.jsonl").display().to_string();
    ok(&drape_in(
        &other,
        &with(&check_args(map, "2"), &["--plan", &other_plan]),
    ));
    let other_part = t.join("other_part").display().to_string();
    ok(&drape_in(
        t,
        &[
            "task",
            &other_plan,
            "--index",
            "0",
            "-o",
            &other_part,
            "--quiet",
        ],
    ));
    std::fs::copy(
        Path::new(&other_part).join(format!("{}.json", id(0))),
        file(0),
    )
    .unwrap();
    let name = file(0).display().to_string();
    refused(
        &merge(None),
        &[
            &name,
            "of another plan",
            "inline_scenario.site.detail_rms",
            "2.0",
        ],
    );
    restore();
    // The other flight's plan file against these arguments.
    refused(
        &merge(Some(&other_plan)),
        &["does not match", "inline_scenario.site.detail_rms"],
    );

    // A survey's per-run file under this flight's name.
    let survey_plan = t.join("survey.jsonl").display().to_string();
    ok(&survey_plan_in(t, "optimal", &survey_plan));
    let survey_part = t.join("survey_part");
    let sp = survey_part.display().to_string();
    ok(&drape_in(
        t,
        &["task", &survey_plan, "--index", "0", "-o", &sp, "--quiet"],
    ));
    let survey_file = std::fs::read_dir(&survey_part)
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    std::fs::copy(survey_file.path(), file(0)).unwrap();
    refused(&merge(None), &[&name, "of another plan", "track_length"]);
    restore();

    // The same run twice (run 0's file also under run 1's name).
    std::fs::copy(file(0), file(1)).unwrap();
    refused(
        &merge(None),
        &[&file(1).display().to_string(), "of another run", "`id`"],
    );
    ok(&task("1"));

    // A missing run, named with its index.
    std::fs::remove_file(file(5)).unwrap();
    refused(&merge(None), &["1 of 6 runs", &id(5), "(index 5)"]);
    ok(&task("5"));

    // Tampered: a result changed (the checksum), or the task changed and sealed again.
    let text = String::from_utf8(kept.clone()).unwrap();
    let min = text.find("min_altitude: ").unwrap() + "min_altitude: ".len();
    let mut changed = text.clone().into_bytes();
    changed[min] = if changed[min] == b'9' { b'8' } else { b'9' };
    std::fs::write(file(0), changed).unwrap();
    refused(&merge(None), &[&name, "checksum mismatch"]);
    // Its identity is still this plan's, so it is "of another run"; the field is named.
    std::fs::write(file(0), resealed(&kept, "detail_rms: 1,", "detail_rms: 3,")).unwrap();
    refused(
        &merge(None),
        &[
            &name,
            "per-run file of another run",
            "inline_scenario.site.detail_rms",
            "3.0",
        ],
    );
    restore();
    ok(&merge(None));
}

/// `--dask ADDR` is refused before anything is read, naming the runner's command with these
/// arguments (less `--merge`: the runner merges) and `--scheduler ADDR`.
#[test]
fn dask_is_refused_naming_the_runner_s_command() {
    let tmp = tempfile::tempdir().unwrap();
    let map = ridge_csv(tmp.path());
    let args = check_args(&map, "1");
    let o = drape_in(
        tmp.path(),
        &with(&args, &["--dask", "tcp://sched:8786", "--merge", "part"]),
    );
    let local = args.join(" ");
    refused(
        &o,
        &[
            "drape plan does not talk to Dask",
            &format!("python -m drape_dask {local} --scheduler tcp://sched:8786"),
        ],
    );
    assert!(!tmp.path().join("out").exists());
}

/// A task whose inline scenario cannot be flown (a negative detail rms) is refused by
/// `drape task` before it runs or writes anything.
#[test]
fn a_task_with_a_bad_inline_scenario_is_refused_by_the_worker() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let map = ridge_csv(t);
    let plan = t.join("tasks.jsonl").display().to_string();
    ok(&drape_in(
        t,
        &with(&check_args(&map, "1"), &["--plan", &plan]),
    ));
    let line = std::fs::read_to_string(&plan).unwrap();
    let line = line.lines().next().unwrap();
    let bad = line.replacen("\"detail_rms\":1.0", "\"detail_rms\":-1.0", 1);
    assert_ne!(bad, line);
    let bad_plan = t.join("bad.jsonl");
    std::fs::write(&bad_plan, format!("{bad}\n")).unwrap();
    let part = t.join("part");
    let o = drape_in(
        t,
        &[
            "task",
            common::path_str(&bad_plan),
            "-o",
            common::path_str(&part),
            "--quiet",
        ],
    );
    refused(&o, &["site detail_rms = -1", "must be finite and >= 0"]);
    assert!(!part.exists());
}

/// A survey's task lines are what they were before flights had tasks: no `inline_scenario`
/// key, and the plan's identity is the SHA-256 of the format-3 identity JSON without one.
#[test]
fn a_survey_s_tasks_keep_their_shape_and_identity() {
    use drape::survey::scaleout::Task;
    let tmp = tempfile::tempdir().unwrap();
    let plan = tmp.path().join("tasks.jsonl");
    ok(&survey_plan_in(
        tmp.path(),
        "optimal,constant_depth",
        common::path_str(&plan),
    ));
    let text = std::fs::read_to_string(&plan).unwrap();
    let tasks: Vec<Task> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(tasks.len(), 4);
    for (line, t) in text.lines().zip(&tasks) {
        assert!(!line.contains("inline_scenario"), "{line}");
        assert!(t.inline_scenario.is_none());
        assert_eq!(
            serde_json::to_string(t).unwrap(),
            line,
            "a task line round-trips"
        );
    }
    macro_rules! j {
        ($v:expr) => {
            serde_json::to_string(&$v).unwrap()
        };
    }
    let t = &tasks[0];
    let specs: Vec<_> = tasks.iter().map(|t| t.spec.clone()).collect();
    let identity = format!(
        "{{\"format\":{},\"drape_version\":{},\"scenario\":{},\"track_length\":{},\"system_sha256\":{},\"responses\":{},\"fmus\":{},\"fmu_sha256\":{},\"specs\":{}}}",
        t.format,
        j!(t.drape_version),
        j!(t.scenario),
        j!(t.track_length),
        j!(t.system_sha256),
        j!(t.responses),
        j!(t.fmus),
        j!(t.fmu_sha256),
        j!(specs)
    );
    let sha = drape::fmu::sha256_hex(identity.as_bytes());
    assert!(tasks.iter().all(|t| t.plan == sha), "{identity}");
}
