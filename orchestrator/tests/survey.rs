//! End-to-end tests of the case study through the real FMUs (`cargo xtask test` builds them
//! and sets DRAPE_FMU_DIR). Short tracks and few seeds keep this to seconds.

mod common;

use drape::survey::runner::Survey;
use drape::survey::scenario::{Scenario, MGAL};
use drape::survey::{survey, SurveyOptions};

fn options(dir: &std::path::Path) -> SurveyOptions {
    SurveyOptions {
        seeds: 2,
        out_dir: dir.to_path_buf(),
        system: common::auv_system(),
        load: common::load_options(),
        track_length: Some(400.0),
        progress: false,
        ..SurveyOptions::default()
    }
}

#[test]
fn short_survey_writes_every_row_and_both_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let sv = Survey::new(
        &common::auv_system(),
        &common::load_options(),
        Scenario::builtin("magma_chamber").unwrap(),
    )
    .unwrap();
    // Every mode of the Planner FMU runs by default, `optimal` included.
    assert!(sv.default_planners().iter().any(|p| p == "optimal"));
    assert_eq!(sv.default_planners(), sv.planner_modes);
    let lambdas = [1e5, 1e9];
    let opt = SurveyOptions {
        pareto_lambdas: lambdas.to_vec(),
        ..options(tmp.path())
    };
    let out = survey(&opt).expect("survey runs");
    let (samplings, planners) = (&sv.sampling_modes, &sv.planner_modes);
    assert!(samplings.len() >= 5 && planners.len() >= 4);
    assert_eq!(out.results.len(), samplings.len() * planners.len() * 2 * 2);
    // The Pareto sweep's runs are kept apart: each λ over the same seeds, headline sampling.
    assert_eq!(out.pareto.len(), lambdas.len());
    for (l, runs) in &out.pareto {
        assert_eq!(runs.iter().map(|r| r.spec.seed).collect::<Vec<_>>(), [1, 2]);
        assert!(runs.iter().all(|r| r.spec.planner == "optimal"
            && r.spec.estimator
            && r.spec.sampling == "interval_mean"
            && r.spec
                .extra
                .contains(&("planner.jerk_weight".into(), format!("{l:?}")))));
        // Every λ keeps the safety floor on the prior map.
        assert!(runs.iter().all(|r| r.min_altitude >= 5.0), "λ {l}");
    }
    // λ changes the path: the extremes of the sweep differ in mean altitude.
    let mean_alt = |i: usize| {
        out.pareto[i]
            .1
            .iter()
            .map(|r| r.mean_altitude_window)
            .sum::<f64>()
    };
    assert!(
        (mean_alt(0) - mean_alt(1)).abs() > 0.1,
        "{} {}",
        mean_alt(0),
        mean_alt(1)
    );
    // summary.csv: every (sampling, planner, estimator) has a finite value over both seeds for
    // each metric, in the ranges docs/case-study.md states: no std below 0.9 × the analytic
    // floor (the zero-offset planners sit on it, −1 %), no true mean beyond the 3.48 mGal peak,
    // every run above the 5 m safety floor and none below the seafloor.
    let text = std::fs::read_to_string(&out.summary_csv).unwrap();
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    let get = |table: &str, s: &str, p: &str, e: &str, st: &str, m: &str| -> (usize, f64) {
        let r = rows
            .iter()
            .find(|r| {
                &r[0] == table
                    && &r[2] == s
                    && &r[3] == p
                    && &r[4] == e
                    && &r[5] == st
                    && &r[6] == m
            })
            .unwrap_or_else(|| panic!("no row {table} {s} {p} {e} {st} {m}"));
        let v: f64 = r[8].parse().unwrap();
        assert!(v.is_finite(), "{table} {s} {p} {e} {st} {m}: {v}");
        (r[7].parse().unwrap(), v)
    };
    let floor_row = rows
        .iter()
        .find(|r| &r[0] == "floor" && &r[5] == "3-point")
        .expect("floor row");
    let floor: f64 = floor_row[8].parse().unwrap();
    assert!((floor - 0.2163).abs() < 5e-5, "floor {floor}");
    for s in samplings {
        for p in planners {
            for e in ["on", "off"] {
                for (table, st) in [("table2", "3-point"), ("stencil", "5-point")] {
                    let (n, std) = get(table, s, p, e, st, "std_mgal");
                    assert_eq!(n, 2, "{s} {p} {e}");
                    assert!(std > 0.9 * floor, "{s} {p} {e} {st}: std {std}");
                    let (_, truth) = get(table, s, p, e, st, "mean_true_mgal");
                    assert!(truth < 0.0 && truth > -3.48, "{s} {p} {e}: {truth}");
                    get(table, s, p, e, st, "mean_mgal");
                }
                let (_, lo) = get("altitude", s, p, e, "", "min_altitude_over_seeds_m");
                assert!(lo > 5.0, "{s} {p} {e}: min altitude {lo}");
                assert_eq!(
                    get("altitude", s, p, e, "", "runs_below_safety_floor").1,
                    0.0
                );
                assert_eq!(get("altitude", s, p, e, "", "runs_below_seafloor").1, 0.0);
                let (_, peak) = get("signal", s, p, e, "3-point", "peak_true_mgal");
                assert!(
                    (-3.48 - 1e-9..0.0).contains(&peak),
                    "{s} {p} {e}: peak {peak}"
                );
                get("signal", s, p, e, "3-point", "recovered_at_peak_mgal");
                let (_, jerk) = get("mechanism", s, p, e, "", "inband_jerk_rms_m_per_s3");
                assert!(jerk > 0.0, "{s} {p} {e}: jerk {jerk}");
            }
            get("ablation", s, p, "on", "3-point", "noise_reduction_pct");
        }
    }
    // Pareto rows: every planner at its default and each λ, with every metric.
    let pareto_planners: Vec<String> = planners
        .iter()
        .cloned()
        .chain(
            lambdas
                .iter()
                .map(|&l| drape::survey::summary::pareto_label(l)),
        )
        .collect();
    for p in &pareto_planners {
        for m in [
            "std_mgal",
            "std_cal:delay_mgal",
            "mean_altitude_m",
            "mean_true_mgal",
            "min_altitude_over_seeds_m",
            "runs_below_safety_floor",
            "runs_below_seafloor",
        ] {
            get("pareto", "interval_mean", p, "on", "3-point", m);
        }
    }
    for r in rows
        .iter()
        .filter(|r| &r[0] == "pareto" && &r[6] == "runs_below_safety_floor")
    {
        assert_eq!(&r[8], "0.0", "{:?}", r);
    }
    // The λ runs add rows only to the `pareto` table: the main rows name no swept λ.
    assert!(rows
        .iter()
        .filter(|r| r[3].contains("jerk_weight"))
        .all(|r| &r[0] == "pareto"));
    // The optimal planner (prior map from the survey) keeps the safety floor and the seafloor.
    assert!(planners.iter().any(|p| p == "optimal"));
    for m in ["runs_below_safety_floor", "runs_below_seafloor"] {
        let below = rows
            .iter()
            .filter(|r| &r[0] == "altitude" && &r[3] == "optimal" && &r[6] == m)
            .map(|r| r[8].parse::<f64>().unwrap())
            .collect::<Vec<_>>();
        assert!(
            !below.is_empty() && below.iter().all(|v| *v == 0.0),
            "{m}: {below:?}"
        );
    }
    // Paper values sit beside ours in Table II.
    assert!(rows.iter().any(|r| &r[0] == "table2"
        && &r[3] == "constant_altitude"
        && &r[4] == "on"
        && &r[6] == "std_mgal"
        && r[11].parse::<f64>().unwrap() == 0.54));
    let md = std::fs::read_to_string(&out.summary_md).unwrap();
    for s in samplings {
        assert!(
            md.contains(&format!("### gravimeter_sampling = `{s}`")),
            "{s}"
        );
    }
    for section in [
        "## Estimator ablation",
        "## 3-point vs 5-point",
        "## Noise floor",
        "## Altitudes",
        "## Pareto",
    ] {
        assert!(md.contains(section), "{section}");
    }
    assert!(md.contains("| optimal, λ = 1e5 |") && md.contains("| optimal, λ = 1e9 |"));
    for f in ["fig5.png", "fig7.png", "pareto.png"] {
        let p = out.dir.join(f);
        let len = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
        assert!(
            len > 10_000,
            "{} missing or empty; warnings: {:?}",
            p.display(),
            out.warnings
        );
    }
}

#[test]
fn runs_are_deterministic_per_seed_and_the_world_matches_the_fmu() {
    let mut sc = Scenario::builtin("magma_chamber").unwrap();
    sc.track.length = 300.0;
    let sv = Survey::new(&common::auv_system(), &common::load_options(), sc).unwrap();
    let mut a = sv.spec(0, "constant_altitude", true, "interval_mean", 7);
    a.keep_series = true;
    let r1 = sv.run(&a).unwrap();
    let r2 = sv.run(&a).unwrap();
    assert_eq!(r1.three_point, r2.three_point);
    assert_eq!(r1.series, r2.series);
    let mut b = a.clone();
    b.seed = 8;
    let r3 = sv.run(&b).unwrap();
    assert_ne!(r1.three_point.std, r3.three_point.std);
    // The in-process world (prior map, Fig. 7's seafloor anomaly) is the FMU's world: the
    // seafloor under the vehicle equals the SensorSuite's true_seafloor_depth.
    let s1 = r1.series.as_ref().unwrap();
    let s3 = r3.series.as_ref().unwrap();
    assert_ne!(
        s1.seafloor, s3.seafloor,
        "the seafloor changes with the seed"
    );
    let desc = sv
        .scenario
        .world_description(0, &sv.scenario.seafloor)
        .unwrap();
    let world = sv.world(&desc, "w.toml".as_ref(), 7).unwrap();
    for (x, d) in s1.x.iter().zip(&s1.seafloor) {
        let want = world.seafloor_depth(*x).unwrap();
        assert!((want - d).abs() < 1e-9, "x {x}: {want} vs {d}");
    }
    // Constant altitude stays near its target; the recovered anomaly is the right size.
    assert!(r1.mean_altitude_window > 15.0 && r1.mean_altitude_window < 25.0);
    let peak = sv.scenario.resolve_case(0).unwrap().peak;
    assert!(
        r1.three_point.mean_true < 0.8 * peak,
        "{}",
        r1.three_point.mean_true / MGAL
    );
}

/// Constant depth holds the prior map's shallowest point minus the survey altitude, not the
/// truth's: the held depth follows the map (which differs from the truth by its seeded error
/// and beam smoothing), and the recorded setpoint is that depth.
#[test]
fn constant_depth_holds_the_prior_maps_shallowest_point() {
    use drape::survey::prior_map;
    use drape::survey::runner::PRIOR_MAP_MARGIN;
    let mut sc = Scenario::builtin("magma_chamber").unwrap();
    sc.track.length = 300.0;
    let sv = Survey::new(&common::auv_system(), &common::load_options(), sc).unwrap();
    let (x0, x1) = sv.scenario.x_range();
    let dir = tempfile::tempdir().unwrap();
    let wf = dir.path().join("w.toml");
    let desc = sv
        .scenario
        .world_description(0, &sv.scenario.seafloor)
        .unwrap();
    desc.write(&wf).unwrap();
    let mut checked = 0;
    for seed in [3, 4] {
        let world = sv.world(&desc, &wf, seed).unwrap();
        let spec = sv.spec(0, "constant_depth", true, "interval_mean", seed);
        let (config, held) = sv.config(&spec, &wf, &world).unwrap();
        let map = prior_map::make(
            &world.seafloor,
            x0,
            x1,
            PRIOR_MAP_MARGIN,
            seed,
            &spec.prior_map,
        );
        let want = prior_map::shallowest(&map, x0, x1) - sv.scenario.survey.altitude;
        assert!((held - want).abs() < 1e-9, "seed {seed}: {held} vs {want}");
        let truth = (0..=(x1 - x0) as usize)
            .map(|i| world.seafloor_depth(x0 + i as f64).unwrap())
            .fold(f64::INFINITY, f64::min)
            - sv.scenario.survey.altitude;
        // The map differs from the truth, so the held depth does too.
        assert!(
            (held - truth).abs() > 0.01,
            "seed {seed}: {held} is the truth's {truth}"
        );
        let given = config
            .overrides
            .iter()
            .find(|(k, _)| k == "planner.prior_shallowest_seafloor_depth")
            .map(|(_, v)| v.parse::<f64>().unwrap())
            .unwrap();
        assert!((given - prior_map::shallowest(&map, x0, x1)).abs() < 1e-9);
        // Another map of the same truth gives another depth.
        let other = prior_map::make(
            &world.seafloor,
            x0,
            x1,
            PRIOR_MAP_MARGIN,
            seed + 100,
            &spec.prior_map,
        );
        assert!(
            (prior_map::shallowest(&other, x0, x1) - sv.scenario.survey.altitude - held).abs()
                > 1e-6
        );
        checked += 1;
    }
    assert_eq!(checked, 2);
    // Through the FMUs: the recorded constant-depth setpoint is the held depth.
    let mut spec = sv.spec(0, "constant_depth", true, "interval_mean", 3);
    spec.keep_series = true;
    let r = sv.run(&spec).unwrap();
    let world = sv.world(&desc, &wf, 3).unwrap();
    let map = prior_map::make(
        &world.seafloor,
        x0,
        x1,
        PRIOR_MAP_MARGIN,
        3,
        &spec.prior_map,
    );
    let want = prior_map::shallowest(&map, x0, x1) - sv.scenario.survey.altitude;
    assert!((r.constant_depth - want).abs() < 1e-9);
    let z = &r.series.as_ref().unwrap().z;
    let settled = z[z.len() / 2];
    assert!(
        (settled - want).abs() < 0.5,
        "vehicle at {settled}, held {want}"
    );
}

/// With zero effective timing offset (stencil_matched, no delay) the real accelerations
/// cancel in g_measured − VIGA, so every planner's std is the same within 10 %, and equal
/// to the analytic stationary floor within 10 %.
#[test]
fn zero_offset_makes_every_planner_equal_to_the_floor() {
    let tmp = tempfile::tempdir().unwrap();
    let opt = SurveyOptions {
        samplings: Some(vec!["stencil_matched".into()]),
        planners: Some(
            ["constant_depth", "constant_altitude", "smoothed", "optimal"]
                .map(String::from)
                .to_vec(),
        ),
        track_length: Some(2000.0),
        figures: false,
        pareto_lambdas: Vec::new(),
        ..options(tmp.path())
    };
    let out = survey(&opt).unwrap();
    use drape::survey::summary::{Metric, Table};
    let floor = out
        .summary
        .rows
        .iter()
        .find(|r| {
            r.key.table == Table::Floor
                && r.key.stencil == Some(drape::reduce::Stencil::ThreePoint)
                && r.key.metric == Metric::NoiseFloorMgal
        })
        .expect("floor row")
        .value
        * MGAL;
    let mut stds = Vec::new();
    for p in ["constant_depth", "constant_altitude", "smoothed", "optimal"] {
        let v: Vec<f64> = out
            .results
            .iter()
            .filter(|r| r.spec.planner == p && r.spec.estimator)
            .map(|r| r.three_point.std)
            .collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        assert!(
            (m / floor - 1.0).abs() < 0.10,
            "{p}: {} vs floor {}",
            m / MGAL,
            floor / MGAL
        );
        stds.push(m);
    }
    let (lo, hi) = stds
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(hi / lo < 1.10, "{stds:?}");
}

/// A tiny `drape study`: every sweep, two values, one seed, a short track.
#[test]
fn tiny_study_writes_each_sweep() {
    use drape::survey::study::{study, StudyOptions, SweepKind, SWEEPS};
    let tmp = tempfile::tempdir().unwrap();
    let opt = StudyOptions {
        seeds: 1,
        out_dir: tmp.path().to_path_buf(),
        system: common::auv_system(),
        load: common::load_options(),
        track_length: Some(400.0),
        max_values: Some(2),
        progress: false,
        ..StudyOptions::default()
    };
    let rows = study(&opt).unwrap();
    let dir = tmp.path().join("magma_chamber").join("study");
    for s in SWEEPS {
        assert!(dir.join(format!("{s}.csv")).is_file(), "{s}.csv");
        assert!(dir.join(format!("{s}.png")).is_file(), "{s}.png");
        // The default planners (constant_depth, constant_altitude, smoothed, optimal).
        // smoothing_time the smoothed planner only, the prior-map sweeps the two on the map,
        // map_clearance the optimal planner on two maps.
        let points = match s {
            "smoothing_time" => 1,
            "prior_map_rms" | "prior_map_footprint" => 2,
            "map_clearance" => 2,
            _ => 4,
        };
        assert_eq!(
            rows.iter().filter(|r| r.sweep.name() == s).count(),
            2 * points,
            "{s}"
        );
    }
    // Timing offset: at d = 25 ms every planner has an excess over its own d = 0 run, and
    // where the path dominates (eq 8's d·rms(jerk) above the floor) the excess is eq 8's
    // prediction within 15 % (docs/case-study.md: within 4 % over the full line).
    let t: Vec<_> = rows
        .iter()
        .filter(|r| r.sweep == SweepKind::TimingOffset && r.value > 0.0)
        .collect();
    assert_eq!(t.len(), 4);
    let mut path_dominated = 0;
    for r in &t {
        assert!(r.excess_mgal > 0.0, "{}: {}", r.planner, r.excess_mgal);
        let predicted = r.value * r.inband_jerk_rms / MGAL;
        assert!((r.predicted_mgal - predicted).abs() <= 1e-12 * predicted);
        if predicted > 1.0 {
            path_dominated += 1;
            let ratio = r.excess_mgal / predicted;
            assert!((ratio - 1.0).abs() < 0.15, "{}: ratio {ratio}", r.planner);
        }
    }
    assert!(path_dominated >= 1, "{t:?}");
    assert!(std::fs::read_to_string(dir.join("summary.md"))
        .unwrap()
        .contains("## roughness"));
    // The prior-map sweeps: constant depth and optimal, each run on its value's map, the
    // runs below the safety floor counted in their own column, which no other sweep has.
    let m: Vec<_> = rows
        .iter()
        .filter(|r| r.sweep == SweepKind::PriorMapRms)
        .collect();
    assert!(m
        .iter()
        .all(|r| r.planner == "constant_depth" || r.planner == "optimal"));
    assert!(m.iter().all(|r| r.below_floor.is_some_and(|b| b <= r.n)));
    assert!(rows
        .iter()
        .filter(|r| !r.sweep.varies_prior_map())
        .all(|r| r.below_floor.is_none()));
    let header = |name: &str| {
        let text = std::fs::read_to_string(dir.join(format!("{name}.csv"))).unwrap();
        text.lines().next().unwrap().to_string()
    };
    assert!(header("prior_map_rms").ends_with(",below_floor"));
    assert!(!header("roughness").contains("below_floor"));
    // map_clearance: the optimal planner at 9 and 10 m on the rms sweep's first two maps (at
    // the default footprint), the map in its own columns, which no other sweep has. At the
    // default 10 m each row is the rms sweep's optimal row on the same map, run for run.
    let c: Vec<_> = rows
        .iter()
        .filter(|r| r.sweep == SweepKind::MapClearance)
        .collect();
    let grid: Vec<(Option<f64>, Option<f64>, f64)> = c
        .iter()
        .map(|r| (r.map_rms_m, r.map_footprint_m, r.value))
        .collect();
    let at = |rms: f64, v: f64| (Some(rms), Some(50.0), v);
    assert_eq!(
        grid,
        [at(1.5, 9.0), at(1.5, 10.0), at(3.0, 9.0), at(3.0, 10.0)]
    );
    assert!(c.iter().all(|r| r.planner == "optimal"));
    for r in c.iter().filter(|r| r.value == 10.0) {
        let twin = m
            .iter()
            .find(|x| x.planner == "optimal" && Some(x.value) == r.map_rms_m)
            .unwrap();
        assert_eq!(
            (r.std_mgal, r.min_altitude_m, r.below_floor),
            (twin.std_mgal, twin.min_altitude_m, twin.below_floor)
        );
    }
    // 1 m less clearance flies another path.
    assert!(c[0].min_altitude_m != c[1].min_altitude_m, "{c:?}");
    assert!(header("map_clearance").ends_with(",below_floor,map_rms_m,map_footprint_m"));
    assert!(!header("prior_map_rms").contains("map_rms_m"));
    let safe = std::fs::read_to_string(dir.join("map_clearance_safe.csv")).unwrap();
    assert_eq!(safe.lines().count(), 3, "{safe}");
    assert!(safe.starts_with("map_rms_m,map_footprint_m,planner,n,map_clearance_m,bound,"));
    // Constant depth holds the map's shallowest point: a worse map moves its clearance.
    let cd: Vec<f64> = m
        .iter()
        .filter(|r| r.planner == "constant_depth")
        .map(|r| r.min_altitude_m)
        .collect();
    assert_eq!(cd.len(), 2);
    assert!((cd[0] - cd[1]).abs() > 1e-6, "{cd:?}");
}

/// `drape reduce` on a CSV written by a run of the shipped system, and its bad-input exit.
#[test]
fn drape_reduce_cli_on_a_run_csv() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("run.csv");
    let system = drape::System::load(&common::auv_system(), &common::load_options()).unwrap();
    let cfg = drape::RunConfig::default().stop_time(200.0);
    system.run_to_csv(&cfg, &csv).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["reduce", "--stencil", "5", "--response", "none"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("5-point") && text.contains("std(recovered − true)"),
        "{text}"
    );
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["reduce", "--stencil", "4"])
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--stencil must be 3 or 5"));
    // 200 s is too short to estimate a response with an interval: a clear error.
    let short = std::process::Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["reduce", "--response", "delay"])
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(short.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&short.stderr).contains("too short to estimate"),
        "{}",
        String::from_utf8_lossy(&short.stderr)
    );
}

/// `drape reduce` (default response fir:5) on a longer run: the estimate and its interval are in the
/// summary and the reduced CSV; the lever arm comes from the recorded parameters, and an
/// explicit value that differs from them is used with a warning.
#[test]
fn drape_reduce_cli_estimates_the_response() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = tmp.path().join("run.csv");
    let system = drape::System::load(&common::auv_system(), &common::load_options()).unwrap();
    let cfg = drape::RunConfig::default()
        .stop_time(900.0)
        .set("planner.mode", "constant_altitude");
    system.run_to_csv(&cfg, &csv).unwrap();
    let reduced = tmp.path().join("reduced.csv");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["reduce", "-o"])
        .arg(&reduced)
        .arg(&csv)
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{stderr}");
    // the default response is fir:5: its equivalent delay, interval and taps
    assert!(stdout.contains("response fir:5, delay "), "{stdout}");
    assert!(stdout.contains("taps from j = -2"), "{stdout}");
    assert!(!stderr.contains("differs from the value"), "{stderr}");
    let text = std::fs::read_to_string(&reduced).unwrap();
    assert!(
        text.starts_with("# response fir:5, delay "),
        "{}",
        &text[..200]
    );
    assert!(text
        .lines()
        .any(|l| l.starts_with("time,") && l.contains("viga_raw")));
    let warn = std::process::Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["reduce", "--response", "none", "--lever", "0.5,0,0.3"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(warn.status.success());
    assert!(
        String::from_utf8_lossy(&warn.stderr).contains("differs from the value the run recorded"),
        "{}",
        String::from_utf8_lossy(&warn.stderr)
    );
    // The whole window (not trimmed to an FFT-friendly length) is another estimate of the
    // same response: a different interval, the same delay within it.
    let line = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_drape"))
            .args(["reduce"])
            .args(args)
            .arg(&csv)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        text.lines()
            .find(|l| l.contains("response fir:5, delay "))
            .unwrap_or_else(|| panic!("{text}"))
            .to_string()
    };
    // "delay 50.12 ms [49.90, 50.34]" -> (50.12, 49.90, 50.34)
    let delay = |l: &str| -> [f64; 3] {
        let rest = &l[l.find("delay ").unwrap() + 6..];
        let nums: Vec<f64> = rest
            .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
            .filter(|t| !t.is_empty())
            .take(3)
            .map(|t| t.parse().unwrap())
            .collect();
        [nums[0], nums[1], nums[2]]
    };
    let (whole, trimmed) = (line(&["--response-whole-window"]), line(&[]));
    assert_ne!(whole, trimmed);
    let (w, t) = (delay(&whole), delay(&trimmed));
    assert!(w[1] <= t[0] && t[0] <= w[2], "{whole} / {trimmed}");
    // `cal:delay` needs a survey's calibration line: refused, naming what to give instead.
    let cal = std::process::Command::new(env!("CARGO_BIN_EXE_drape"))
        .args(["reduce", "--response", "cal:delay"])
        .arg(&csv)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&cal.stderr);
    assert!(!cal.status.success(), "{err}");
    assert!(err.contains("delay=SECONDS"), "{err}");
}

fn dump_name(spec: &drape::survey::RunSpec) -> String {
    let name: String = spec
        .label()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("{name}.csv")
}

/// The gravimeter's delay estimated from the data alone (no truth channel), through the
/// FMUs: `interval_mean` reads 50 ms late (−T/2); δ̂ is within 3 ms of it, its interval
/// holds the delay that minimises the true error (found with the truth, here only), and
/// applying it cuts constant altitude's std at least five-fold.
#[test]
fn delay_estimated_from_the_data_through_the_fmus() {
    use drape::reduce::{self, ResponseModel, Stencil};
    let mut sc = Scenario::builtin("magma_chamber").unwrap();
    sc.track.length = 1200.0;
    let mut sv = Survey::new(&common::auv_system(), &common::load_options(), sc).unwrap();
    let dump = tempfile::tempdir().unwrap();
    sv.dump_dir = Some(dump.path().to_path_buf());
    for planner in ["constant_altitude", "smoothed"] {
        let spec = sv.spec(0, planner, true, "interval_mean", 3);
        let r = sv.run(&spec).unwrap();
        let d = r.responses.iter().find(|x| x.model == "delay").unwrap();
        assert!(d.error.is_none(), "{:?}", d.error);
        let [value, low, high] = d.delay;
        assert!(
            (value - 0.05).abs() < 0.003,
            "{planner}: δ̂ = {value} [{low}, {high}]"
        );
        let (raw, comp) = (r.three_point.std / MGAL, d.stats.std / MGAL);
        if planner == "constant_altitude" {
            assert!(
                raw > 5.0 * comp,
                "{planner}: raw {raw} vs compensated {comp}"
            );
        } else {
            assert!(
                raw > 2.0 * comp,
                "{planner}: raw {raw} vs compensated {comp}"
            );
        }
        // The delay minimising the true error, by golden section on the truth.
        let csv = dump.path().join(dump_name(&spec));
        let true_std = |delay: f64| {
            let mut opt = sv.reduce_options(&sv.sensors, Stencil::ThreePoint);
            opt.response.model = ResponseModel::FixedDelay(delay);
            reduce::reduce_csv(&csv, &opt)
                .unwrap()
                .stats
                .std_residual
                .unwrap()
        };
        let (mut a, mut b) = (0.03, 0.07);
        let g = (5f64.sqrt() - 1.0) / 2.0;
        while b - a > 1e-4 {
            let (c, e) = (b - g * (b - a), a + g * (b - a));
            if true_std(c) < true_std(e) {
                b = e;
            } else {
                a = c;
            }
        }
        let best = 0.5 * (a + b);
        assert!(
            best >= low - 1e-4 && best <= high + 1e-4,
            "{planner}: best true delay {best} outside [{low}, {high}] (δ̂ {value})"
        );
    }
}

/// The estimate does not depend on the anomaly: the same run (constant altitude, which
/// does not use the anomaly, same seed) with the sphere's contrast ×0 (×1e-9: the scenario
/// rejects exactly 0), ×1 and ×10 gives the same δ̂ within its interval.
#[test]
fn delay_estimate_does_not_depend_on_the_anomaly() {
    let mut estimates = Vec::new();
    for k in [1e-9, 1.0, 10.0] {
        let mut sc = Scenario::builtin("magma_chamber").unwrap();
        sc.track.length = 1200.0;
        let c = sc.resolve_case(0).unwrap();
        sc.cases[0].density_contrast = Some(k * c.density_contrast);
        sc.cases[0].peak_mgal = None;
        sc.cases[0].mbsf = Some(c.depth_below_seafloor);
        let sv = Survey::new(&common::auv_system(), &common::load_options(), sc).unwrap();
        let r = sv
            .run(&sv.spec(0, "constant_altitude", true, "interval_mean", 5))
            .unwrap();
        let d = r.responses.iter().find(|x| x.model == "delay").unwrap();
        estimates.push((k, d.delay));
    }
    let [v0, lo0, hi0] = estimates[0].1;
    for (k, [v, lo, hi]) in &estimates {
        assert!(
            *v >= lo0 && *v <= hi0 && v0 >= *lo && v0 <= *hi,
            "×{k}: {v} [{lo}, {hi}] vs ×0: {v0} [{lo0}, {hi0}]"
        );
    }
}

/// `cal:delay`: one delay per gravimeter, estimated once on its calibration line (constant
/// altitude, estimator on, seed 0) and applied to every run of that gravimeter. It equals the
/// `delay` estimate of the calibration line's own run, is the same for every planner and
/// seed, differs between gravimeters (sampling modes), and on the optimal planner's quiet line
/// compensates no worse than the run's own estimate.
#[test]
fn calibrated_delay_is_estimated_once_per_gravimeter() {
    use drape::survey::runner::{CALIBRATION_PLANNER, CALIBRATION_SEED};
    let mut sc = Scenario::builtin("magma_chamber").unwrap();
    sc.track.length = 1200.0;
    let sv = Survey::new(&common::auv_system(), &common::load_options(), sc).unwrap();
    let cal = |r: &drape::survey::RunResult| {
        let c = r.responses.iter().find(|x| x.model == "cal:delay").unwrap();
        assert!(c.error.is_none(), "{:?}", c.error);
        c.clone()
    };
    let line = sv
        .run(&sv.spec(
            0,
            CALIBRATION_PLANNER,
            true,
            "interval_mean",
            CALIBRATION_SEED,
        ))
        .unwrap();
    let own = line.responses.iter().find(|x| x.model == "delay").unwrap();
    assert_eq!(
        cal(&line).delay,
        own.delay,
        "the calibration line's own estimate"
    );
    assert!((own.delay[0] - 0.05).abs() < 0.003, "{:?}", own.delay);
    for (planner, seed) in [("optimal", 2), ("smoothed", 3), ("constant_depth", 2)] {
        let r = sv
            .run(&sv.spec(0, planner, true, "interval_mean", seed))
            .unwrap();
        let c = cal(&r);
        assert_eq!(c.delay, own.delay, "{planner} seed {seed}");
        if planner == "optimal" {
            let d = r.responses.iter().find(|x| x.model == "delay").unwrap();
            assert!(
                c.stats.std <= d.stats.std * 1.01,
                "calibrated {} vs own estimate {}",
                c.stats.std / MGAL,
                d.stats.std / MGAL
            );
        }
    }
    let other = sv
        .run(&sv.spec(0, "constant_depth", true, "stencil_matched", 2))
        .unwrap();
    let c = cal(&other);
    assert!(
        c.delay[0].abs() < 0.003,
        "stencil_matched reads on time: {:?}",
        c.delay
    );
}

/// The SensorSuite parameters the survey shares with the reduction and the noise floor are the
/// loaded FMU's (its variable table's start values), a run's `--set` moves them, and the floor
/// follows: doubling σ_g adds exactly 3·(gravimeter term)² to floor².
#[test]
fn the_survey_reads_the_sensor_suites_parameters_and_the_floor_follows_them() {
    use drape_export::table::Start;
    use sensor_suite::fmu as ss;
    let sc = Scenario::builtin("magma_chamber").unwrap();
    let sv = Survey::new(&common::auv_system(), &common::load_options(), sc).unwrap();
    let start = |v: &drape_export::table::Var| match v.start {
        Start::Real(x) => x,
        _ => panic!("{} is not a Real", v.name),
    };
    let s = sv.sensors;
    assert_eq!(s.lever.x, start(&ss::LEVER_X));
    assert_eq!(s.lever.y, start(&ss::LEVER_Y));
    assert_eq!(s.lever.z, start(&ss::LEVER_Z));
    assert_eq!(s.free_water_gradient, start(&ss::NORMAL_GRADIENT_VAR));
    assert_eq!(s.reference_depth, start(&ss::REFERENCE_DEPTH));
    assert_eq!(s.sample_rate, start(&ss::SAMPLE_RATE));
    assert_eq!(s.gravimeter_sigma, start(&ss::GRAVIMETER_SIGMA));
    assert_eq!(s.rate_sigma, start(&ss::RATE_SIGMA));
    assert_eq!(s.gravimeter_lag, start(&ss::GRAVIMETER_LAG));
    let sz = start(&ss::DEPTH_PPB) * 1e-9 * start(&ss::DEPTH_RANGE);
    assert!(
        (s.depth_sigma - sz).abs() <= 1e-15 * sz,
        "{} vs {sz}",
        s.depth_sigma
    );
    // Overrides as a run gives them.
    let set = |k: &str, v: &str| vec![(format!("sensors.{k}"), v.to_string())];
    let moved = sv.sensor_params(&set("lever_x", "0.75")).unwrap();
    assert_eq!(moved.lever.x, 0.75);
    assert_eq!(moved.lever.z, s.lever.z);
    assert!(sv.sensor_params(&set("no_such_parameter", "1")).is_err());
    let floor = |p: &drape::survey::SensorParams| {
        drape::reduce::noise_floor(&p.noise_floor_spec(drape::reduce::Stencil::ThreePoint, 0.1))
            .unwrap()
    };
    let base = floor(&s);
    let g2 = sv
        .sensor_params(&set(
            "gravimeter_sigma",
            &format!("{:?}", 2.0 * s.gravimeter_sigma),
        ))
        .unwrap();
    let twice = floor(&g2);
    let grown = twice.total.powi(2) - base.total.powi(2);
    let want = 3.0 * base.gravimeter.powi(2);
    assert!((grown / want - 1.0).abs() < 1e-9, "{grown} vs {want}");
    assert_eq!(twice.depth, base.depth);
}

/// A system file without `vehicle.z_ddot_start -> sensors.z_ddot_start` is refused, naming
/// the file and the connection (the survey does not rewire a user's system in memory).
#[test]
fn a_system_without_the_acceleration_connection_is_refused() {
    let text = std::fs::read_to_string(common::auv_system()).unwrap();
    let fmus = common::auv_system()
        .parent()
        .unwrap()
        .join("../target/fmus/");
    let fmus = fmus.canonicalize().unwrap_or(fmus);
    let text = text
        .lines()
        .filter(|l| !l.contains(r#"startConnector="z_ddot_start""#))
        .collect::<Vec<_>>()
        .join("\n")
        .replace(
            r#"source="../target/fmus/"#,
            &format!(r#"source="{}/"#, fmus.display()),
        );
    let tmp = tempfile::tempdir().unwrap();
    let ssd = tmp.path().join("no_start_acceleration.ssd");
    std::fs::write(&ssd, text).unwrap();
    let sc = Scenario::builtin("magma_chamber").unwrap();
    let e = Survey::new(&ssd, &common::load_options(), sc)
        .err()
        .expect("refused");
    let msg = e.to_string();
    assert!(msg.contains("no_start_acceleration.ssd"), "{msg}");
    assert!(
        msg.contains("vehicle.z_ddot_start -> sensors.z_ddot_start"),
        "{msg}"
    );
}

/// A worse prior map (the `--map-*` overrides): the survey runs on it, every run carries its
/// quality, the summary records it, and a quality out of range is refused naming the
/// parameter.
#[test]
fn a_survey_on_a_worse_prior_map_runs_and_records_its_quality() {
    use drape::survey::error::SurveyError;
    use drape::survey::prior_map::{PriorMapOverrides, PriorMapQuality};
    let tmp = tempfile::tempdir().unwrap();
    let worse = PriorMapOverrides {
        depth_error_rms_m: Some(10.0),
        footprint_fwhm_m: Some(200.0),
        error_correlation_m: None,
    };
    let opt = SurveyOptions {
        seeds: 1,
        planners: Some(vec!["constant_depth".into(), "optimal".into()]),
        samplings: Some(vec!["interval_mean".into()]),
        pareto_lambdas: Vec::new(),
        figures: false,
        prior_map: worse,
        ..options(tmp.path())
    };
    let out = survey(&opt).expect("survey on a worse map runs");
    let want = PriorMapQuality {
        depth_error_rms_m: 10.0,
        footprint_fwhm_m: 200.0,
        ..PriorMapQuality::default()
    };
    assert!(!out.results.is_empty());
    assert!(out.results.iter().all(|r| r.spec.prior_map == want));
    let md = std::fs::read_to_string(tmp.path().join("magma_chamber/summary.md")).unwrap();
    assert!(
        md.contains(&format!("| prior map | {} |", want.describe())),
        "{md}"
    );
    // Another map, another held depth: constant depth's differs from the default map's.
    let dflt_dir = tempfile::tempdir().unwrap();
    let dflt = survey(&SurveyOptions {
        prior_map: PriorMapOverrides::default(),
        out_dir: dflt_dir.path().to_path_buf(),
        ..opt.clone()
    })
    .unwrap();
    let held = |o: &drape::survey::report::SurveyOutput| {
        o.results
            .iter()
            .find(|r| r.spec.planner == "constant_depth")
            .map(|r| r.constant_depth)
            .unwrap()
    };
    assert!((held(&out) - held(&dflt)).abs() > 1e-6);
    let md = std::fs::read_to_string(dflt_dir.path().join("magma_chamber/summary.md")).unwrap();
    assert!(!md.contains("| prior map |"), "default map: no row");
    // Out of range: refused before anything runs, naming the parameter.
    let bad = SurveyOptions {
        prior_map: PriorMapOverrides {
            error_correlation_m: Some(0.0),
            ..PriorMapOverrides::default()
        },
        ..opt.clone()
    };
    match survey(&bad) {
        Err(SurveyError::PriorMap(e)) => {
            assert_eq!(e.name, "error_correlation_m");
            assert!(
                e.to_string().contains("prior_map.error_correlation_m"),
                "{e}"
            );
        }
        other => panic!("expected a prior-map error, got {:?}", other.map(|_| ())),
    }
}
