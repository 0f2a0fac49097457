//! `drape plan`: the plan of a synthetic profile, the whole-line QP against the Planner's
//! own receding-horizon run, every refusal, the CSV's columns and provenance, and the
//! binary end to end.

mod common;

use std::path::Path;

use drape::line_plan::cli::{gravimeter, planner_sets};
use drape::line_plan::closed_loop::ClosedLoop;
use drape::line_plan::compute::{self, start_depth};
use drape::line_plan::map::{self, Sense};
use drape::line_plan::print::csv::{header, trajectory_text, CHECK_COLUMNS, TRAJECTORY_COLUMNS};
use drape::line_plan::{Gravimeter, LinePlan, PlanError, PlanRequest, Provenance};
use planner::model::Planner;

/// A ridge: 2000 m ± 30 m, wavelength 600 m, over `length` m every 5 m.
fn ridge_csv(dir: &Path, length: f64) -> std::path::PathBuf {
    let mut s = String::from("x,depth\n");
    let n = (length / 5.0) as usize;
    for k in 0..=n {
        let x = k as f64 * 5.0;
        let d = 2000.0 + 30.0 * (2.0 * std::f64::consts::PI * x / 600.0).sin();
        s.push_str(&format!("{x},{d}\n"));
    }
    let p = dir.join("ridge.csv");
    std::fs::write(&p, s).unwrap();
    p
}

fn shipped_gravimeter() -> (Gravimeter, ClosedLoop) {
    let system = drape::System::load(&common::auv_system(), &common::load_options()).unwrap();
    let g = gravimeter(&system).unwrap();
    let lp = ClosedLoop::read(&system, &g.sensors).unwrap();
    (g, lp)
}

fn request(path: &Path, sets: &[&str]) -> Result<PlanRequest, PlanError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let (gravimeter, closed_loop) = shipped_gravimeter();
    Ok(PlanRequest {
        map: map::load(path, Sense::Auto, None, None)?,
        speed: None,
        planner_sets: planner_sets(&sets)?,
        gravimeter,
        closed_loop,
        gravimeter_sigma_mgal: None,
        timing_uncertainty: Some(0.001),
        lambdas: Vec::new(),
    })
}

fn ridge_plan(dir: &Path) -> LinePlan {
    let p = ridge_csv(dir, 2000.0);
    compute::plan(&request(&p, &[]).unwrap()).unwrap()
}

#[test]
fn plan_of_a_ridge_keeps_the_floor_and_trades_clearance_for_jerk() {
    let dir = tempfile::tempdir().unwrap();
    let plan = ridge_plan(dir.path());
    let (o, cd, ca) = (
        &plan.optimal.stats,
        &plan.constant_depth_plan.stats,
        &plan.constant_altitude.stats,
    );
    let reserve = plan.params.map_error + plan.params.map_clearance;
    // The QP keeps its floor (to its 1 cm back-off) everywhere on the line.
    assert!(o.min_clearance >= reserve - 1e-6, "{o:?}");
    // Constant depth holds the shallowest point − altitude_target: its lowest clearance is
    // altitude_target at the ridge crest, and it has no jerk.
    assert!((plan.constant_depth - (1970.0 - plan.params.altitude_target)).abs() < 1e-9);
    assert!(
        (cd.min_clearance - plan.params.altitude_target).abs() < 1e-6,
        "{cd:?}"
    );
    // (rounding of a constant ~2 km through the filter and a 1/(2Δt³) stencil: ~1e-10)
    assert!(cd.inband_jerk_rms < 1e-8, "{cd:?}");
    // The optimal plan flies closer than constant depth and with less in-band jerk than
    // constant altitude.
    assert!(o.mean_clearance < cd.mean_clearance - 5.0, "{o:?} {cd:?}");
    assert!(o.inband_jerk_rms < ca.inband_jerk_rms, "{o:?} {ca:?}");
    // The loop's noise flies a jerk of its own (the shipped sensors: ~3e-5 m/s³): constant
    // depth's flown jerk is that alone; every flown jerk holds it in quadrature.
    assert!(
        plan.noise_jerk > 1e-5 && plan.noise_jerk < 1e-4,
        "{}",
        plan.noise_jerk
    );
    assert!((cd.flown_jerk_rms - plan.noise_jerk).abs() < 1e-3 * plan.noise_jerk);
    // Predicted std = √(floor² + excess²) with excess = timing · flown jerk.
    for s in [o, cd, ca] {
        assert!(s.flown_jerk_rms >= plan.noise_jerk, "{s:?}");
        let e = plan.timing_raw.abs() * s.flown_jerk_rms / drape::reduce::MGAL;
        assert!((s.excess_raw_mgal - e).abs() <= 1e-12 * e.max(1.0));
        let std = (plan.floor_mgal.powi(2) + e * e).sqrt();
        assert!((s.std_raw_mgal - std).abs() <= 1e-12 * std);
        assert!(s.std_compensated_mgal.unwrap() <= s.std_raw_mgal);
    }
    assert!(plan.floor_mgal > 0.0 && plan.timing_raw > 0.0);
}

/// The fair comparison: the Planner model (the FMU's code) in mode optimal with the whole
/// line as horizon, tracked perfectly (depth = its setpoint, altitude = map − depth: map
/// offset 0), plans at t = 0 the same QP from the same start; until its first replan
/// (replan_period) its setpoint is the whole-line plan.
#[test]
fn whole_line_plan_equals_the_planner_models_first_replan_period() {
    let dir = tempfile::tempdir().unwrap();
    let plan = ridge_plan(dir.path());
    let p = plan.params;
    let prior = compute::prior_map(&plan.map).unwrap();
    let z0 = start_depth(&p, prior.depth_at(0.0));
    let (mut fmu, out) =
        Planner::with_map(p, Some(prior.clone()), 0.0, z0, prior.depth_at(0.0) - z0).unwrap();
    assert_eq!(out.z_goal, plan.optimal.depth[0]);
    let dt = plan.sample_interval;
    let mut z = out.z_goal;
    let mut compared = 0;
    for (k, &t) in plan.optimal.time.iter().enumerate().skip(1) {
        if t >= p.replan_period - 1e-9 {
            break;
        }
        let x = p.speed * t;
        let out = fmu.step(k as f64 * dt, z, prior.depth_at(x) - z).unwrap();
        assert!(
            (out.z_goal - plan.optimal.depth[k]).abs() < 1e-9,
            "t = {t}: {} vs {}",
            out.z_goal,
            plan.optimal.depth[k]
        );
        z = out.z_goal;
        compared += 1;
    }
    assert!(compared > 500, "{compared}");
    assert_eq!(fmu.qp_solves, 1);
}

fn refusal(path: &Path, sets: &[&str]) -> String {
    match request(path, sets).and_then(|r| compute::plan(&r)) {
        Ok(_) => panic!("planned {sets:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn every_refusal_says_which() {
    let dir = tempfile::tempdir().unwrap();
    let short = ridge_csv(dir.path(), 300.0);
    assert!(refusal(&short, &[])
        .contains("shorter than the planner's horizon (planner.horizon_distance = 360 m)"));
    let ridge = ridge_csv(dir.path(), 2000.0);
    let e = refusal(&ridge, &["planner.nope=1"]);
    assert!(
        e.contains("`nope`: the Planner FMU has no such variable"),
        "{e}"
    );
    let e = refusal(&ridge, &["planner.jerk_weight=abc"]);
    assert!(e.contains("`jerk_weight` = `abc`: not a number"), "{e}");
    let e = refusal(&ridge, &["sensors.gravimeter_sigma=1"]);
    assert!(e.contains("planner.NAME=VALUE only"), "{e}");
    let e = refusal(&ridge, &["planner.v_max=-1"]);
    assert!(e.contains("`v_max` = -1 is invalid"), "{e}");
    // A wall the vehicle cannot climb: 200 m, 100 m after the start (v_max gives 30 m).
    let wall = dir.path().join("wall.csv");
    std::fs::write(&wall, "x,depth\n0,2000\n100,2000\n110,1800\n2000,1800\n").unwrap();
    let e = refusal(&wall, &[]);
    assert!(
        e.contains("QP over the whole line") && e.contains("infeasible"),
        "{e}"
    );
    // A jerk bound so small the vehicle cannot leave its start depth: the solver can still
    // report "solved" for the badly scaled problem, with the plan tens of metres below its
    // floor; the plan is checked against its own floor and refused.
    let e = refusal(&ridge, &["planner.j_max=1e-12"]);
    assert!(
        e.contains("QP over the whole line") && e.contains("below its floor"),
        "{e}"
    );
    let empty = dir.path().join("empty.csv");
    std::fs::write(&empty, "x,depth\n").unwrap();
    let e = refusal(&empty, &[]);
    assert!(e.contains("no valid depth along the line"), "{e}");
    let mixed = dir.path().join("mixed.csv");
    std::fs::write(&mixed, "0,10\n1000,-10\n").unwrap();
    assert!(refusal(&mixed, &[]).contains("values of both signs"));
}

#[test]
fn trajectory_csv_has_its_columns_and_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let plan = ridge_plan(dir.path());
    let prov = Provenance {
        command: "drape plan ridge.csv -o out".into(),
        version: "9.9.9".into(),
        seeds: None,
    };
    let text = trajectory_text(&plan, &prov);
    let h = header(&plan, &prov);
    assert!(text.starts_with(&h));
    for want in [
        "# drape plan: drape plan ridge.csv -o out\n",
        "# drape version: 9.9.9\n",
        &format!("# map: {}\n", plan.map.describe),
        "# line: 0,0:2000,0 (length 2000 m, sampled every 5 m), speed 1 m/s\n",
        "# planner overrides: none\n",
        "# seeds: none\n",
    ] {
        assert!(h.contains(want), "{want:?} not in\n{h}");
    }
    assert!(h.contains("# planner parameters (the whole line as horizon): Params { mode: Optimal"));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    assert_eq!(lines.next().unwrap(), TRAJECTORY_COLUMNS.join(","));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|f| f.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    // Every map step (5 m at 1 m/s) from 0 to the line's end.
    assert_eq!(rows.len(), 401);
    assert_eq!(rows[400][0], 2000.0);
    for r in &rows {
        assert_eq!(r.len(), TRAJECTORY_COLUMNS.len());
        assert!((r[5] - (r[4] - r[2])).abs() < 1e-9);
        assert!((r[1] - r[0]).abs() < 1e-9);
    }
    assert!(rows[1..400].iter().all(|r| r[6].is_finite()));
    // The flown depth (the loop's response, from rest on the first setpoint) lags the
    // setpoint by about the loop's ramp constant, (−β − C2)/C1 = 7 s, times the plan's rate.
    assert_eq!(rows[0][7], rows[0][2]);
    let lag = rows.iter().map(|r| (r[7] - r[2]).abs()).fold(0.0, f64::max);
    let rate = rows.iter().map(|r| r[3].abs()).fold(0.0, f64::max);
    assert!(
        lag > 5.0 * rate && lag < 8.0 * rate,
        "{lag} m at {rate} m/s"
    );
}

#[test]
fn the_binary_plans_a_profile_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let map = ridge_csv(dir.path(), 1200.0);
    let out = dir.path().join("out");
    let o = common::drape(&[
        "plan",
        common::path_str(&map),
        "--lambdas",
        "1e6,1e7",
        "--timing-uncertainty",
        "0.002",
        "-o",
        common::path_str(&out),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    for f in [
        "trajectory.csv",
        "plan.md",
        "plan.png",
        "pareto.csv",
        "pareto.png",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let md = std::fs::read_to_string(out.join("plan.md")).unwrap();
    for p in [
        "| optimal |",
        "| constant_depth |",
        "| constant_altitude |",
        "Predicted std",
    ] {
        assert!(md.contains(p), "{p}");
    }
    let pareto = std::fs::read_to_string(out.join("pareto.csv")).unwrap();
    assert_eq!(pareto.lines().filter(|l| !l.starts_with('#')).count(), 3);
    let png = std::fs::read(out.join("plan.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);
    let o = common::drape(&[
        "plan",
        common::path_str(&map),
        "--set",
        "planner.nope=1",
        "-o",
        common::path_str(&out),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(common::stderr(&o).contains("no such variable"));
}

/// The example site of docs/plan.md: a ridge across a 3 km × 1 km grid (25 m cells), as
/// elevations (negative down), in a projected GeoTIFF (scale + tie point, PixelIsArea).
fn site_tif() -> Vec<u8> {
    use tiff::encoder::{colortype, TiffEncoder};
    use tiff::tags::Tag;
    let (nx, ny, cell, x0, y_top) = (121u32, 41u32, 25.0, 0.0, 1000.0);
    let mut data = Vec::new();
    for row in 0..ny {
        for col in 0..nx {
            let (x, y) = (x0 + col as f64 * cell, y_top - row as f64 * cell);
            let ridge = 80.0 * (-((x - 1500.0) / 350.0).powi(2)).exp();
            let ripple = 6.0 * (2.0 * std::f64::consts::PI * x / 240.0).sin() * (y / 1000.0);
            data.push(-(2000.0 - ridge + ripple) as f32);
        }
    }
    let mut buf = std::io::Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut buf).unwrap();
    let mut img = enc.new_image::<colortype::Gray32Float>(nx, ny).unwrap();
    let e = img.encoder();
    e.write_tag(Tag::ModelPixelScaleTag, &[cell, cell, 0.0][..])
        .unwrap();
    let tie = [0.0, 0.0, 0.0, x0 - cell / 2.0, y_top + cell / 2.0, 0.0];
    e.write_tag(Tag::ModelTiepointTag, &tie[..]).unwrap();
    // GeoKeyDirectory 1.1.0: GTModelType projected, GTRasterType PixelIsArea.
    let dir: [u16; 12] = [1, 1, 0, 2, 1024, 0, 1, 1, 1025, 0, 1, 1];
    e.write_tag(Tag::GeoKeyDirectoryTag, &dir[..]).unwrap();
    img.write_data(&data).unwrap();
    buf.into_inner()
}

fn site_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/sites/ridge.tif")
}

/// The committed site is what [`site_tif`] writes (DRAPE_WRITE_SITE=1 rewrites it).
#[test]
fn example_site_is_what_its_generator_writes() {
    let bytes = site_tif();
    if std::env::var_os("DRAPE_WRITE_SITE").is_some() {
        std::fs::create_dir_all(site_path().parent().unwrap()).unwrap();
        std::fs::write(site_path(), &bytes).unwrap();
    }
    assert_eq!(
        std::fs::read(site_path()).unwrap(),
        bytes,
        "regenerate with DRAPE_WRITE_SITE=1"
    );
}

#[test]
fn plan_on_the_example_site_and_its_refusals() {
    let line = "200,500:2800,500";
    let map = map::load(&site_path(), Sense::Auto, Some(line), None).unwrap();
    assert!(
        map.describe.contains("elevations negated"),
        "{}",
        map.describe
    );
    assert_eq!(map.step, 25.0);
    assert_eq!(*map.distance.last().unwrap(), 2600.0);
    let (gravimeter, closed_loop) = shipped_gravimeter();
    let req = PlanRequest {
        map,
        speed: None,
        planner_sets: Vec::new(),
        gravimeter,
        closed_loop,
        gravimeter_sigma_mgal: Some(0.05),
        timing_uncertainty: None,
        lambdas: vec![1e6],
    };
    let plan = compute::plan(&req).unwrap();
    let reserve = plan.params.map_error + plan.params.map_clearance;
    // The QP holds its floor at its nodes (every plan_dt); between them, over the crest's
    // 25 m cells, the plan may cut the map's corners by a little.
    let s = plan.optimal.stats;
    assert!(s.min_clearance >= reserve - 1.0, "{s:?}");
    assert!(
        s.mean_clearance < plan.constant_depth_plan.stats.mean_clearance,
        "{s:?}"
    );
    assert_eq!(plan.gravimeter_sigma_mgal, 0.05);
    assert_eq!(plan.sweep.len(), 1);
    assert!(plan.optimal.stats.std_compensated_mgal.is_none());
    let leaves = map::load(&site_path(), Sense::Auto, Some("200,500:3500,500"), None).unwrap_err();
    assert!(leaves.to_string().contains("ridge.tif"), "{leaves}");
    let no_line = map::load(&site_path(), Sense::Auto, None, None).unwrap_err();
    assert!(no_line.to_string().contains("needs --line"), "{no_line}");
}

/// check.csv and plan.md's check section from a flight's rows, beside the prediction.
#[test]
fn check_rows_are_printed_beside_the_prediction() {
    use drape::flight::{FlightResult, FlightRow};
    use drape::line_plan::print::csv::check_text;
    let dir = tempfile::tempdir().unwrap();
    let mut plan = ridge_plan(dir.path());
    let row = |planner: &str, seed, std_mgal, below_floor| FlightRow {
        planner: planner.into(),
        seed,
        std_mgal,
        min_clearance_m: 12.5,
        below_floor,
        inband_jerk: 1e-6,
    };
    plan.check = Some(FlightResult {
        rows: vec![
            row("optimal", 1, 0.25, false),
            row("optimal", 2, 0.35, true),
        ],
        seeds: vec![1, 2],
        planners: vec!["optimal".into()],
        sampling: "interval_mean".into(),
        detail: "rms 2 m".into(),
        safety_floor_m: 5.0,
        noise_floor_mgal: 0.2,
        overrides: Vec::new(),
    });
    let prov = Provenance {
        command: "drape plan".into(),
        version: "0".into(),
        seeds: Some(1..3),
    };
    let csv = check_text(&plan, &prov);
    assert!(csv.contains("# seeds: 1..3\n"));
    let body: Vec<&str> = csv.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(body[0], CHECK_COLUMNS.join(","));
    let predicted = plan.optimal.stats.std_raw_mgal;
    assert!(
        body[2].starts_with("optimal,2,0.35,12.5,true,0.000001,"),
        "{}",
        body[2]
    );
    assert!(body[2].contains(&format!(",{predicted},")));
    let md = drape::line_plan::print::markdown::text(&plan, &prov);
    assert!(md.contains("| optimal | "), "{md}");
    assert!(md.contains("0.3000 (0.2500 … 0.3500) | "), "{md}");
    assert!(md.contains("| 12.50 | 1 of 2 |"), "{md}");
}

/// `--check` flies the plan through the FMUs and prints check.csv; without `--detail-rms`
/// it is refused before anything runs.
#[test]
fn the_binary_checks_a_plan_in_closed_loop() {
    let dir = tempfile::tempdir().unwrap();
    let map = ridge_csv(dir.path(), 1200.0);
    let out = dir.path().join("out");
    let (m, o) = (common::path_str(&map), common::path_str(&out));
    let refused = common::drape(&["plan", m, "--check", "-o", o]);
    assert_eq!(refused.status.code(), Some(1));
    assert!(common::stderr(&refused).contains("--check needs --detail-rms"));
    let run = common::drape(&[
        "plan",
        m,
        "--check",
        "--seeds",
        "1",
        "--detail-rms",
        "1",
        "-o",
        o,
    ]);
    assert!(run.status.success(), "{}", common::stderr(&run));
    let csv = std::fs::read_to_string(out.join("check.csv")).unwrap();
    assert!(csv.contains("# seeds: 1..2\n"), "{csv}");
    let rows: Vec<&str> = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .collect();
    assert_eq!(rows.len(), 3, "{csv}");
    for (row, planner) in rows
        .iter()
        .zip(["optimal", "constant_depth", "constant_altitude"])
    {
        assert!(row.starts_with(&format!("{planner},1,")), "{row}");
    }
    let md = std::fs::read_to_string(out.join("plan.md")).unwrap();
    assert!(md.contains("## Closed-loop check"));
}

/// The promise of `drape plan --check` on the committed example site: over 20 seeds each
/// planner's simulated mean std is within 10 % of its prediction, and no run passes the
/// safety floor. Without the closed loop in the prediction the optimal plan was 20 % off
/// (0.2170 predicted against 0.2596 flown).
#[test]
fn the_example_site_s_check_flies_the_predicted_std_within_ten_percent() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let site = site_path();
    let run = common::drape(&[
        "plan",
        common::path_str(&site),
        "--line",
        "200,500:2800,500",
        "--check",
        "--seeds",
        "20",
        "--detail-rms",
        "2",
        "-o",
        common::path_str(&out),
    ]);
    assert!(run.status.success(), "{}", common::stderr(&run));
    let csv = std::fs::read_to_string(out.join("check.csv")).unwrap();
    assert!(csv.contains("planner.map_bias_window=0"), "{csv}");
    let col = |name: &str| CHECK_COLUMNS.iter().position(|c| *c == name).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 60);
    for planner in ["optimal", "constant_depth", "constant_altitude"] {
        let mine: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == planner).collect();
        assert_eq!(mine.len(), 20);
        let num = |r: &Vec<&str>, c: &str| r[col(c)].parse::<f64>().unwrap();
        let sim = mine.iter().map(|r| num(r, "std_mgal")).sum::<f64>() / 20.0;
        let pred = num(mine[0], "predicted_std_raw_mgal");
        let rel = sim / pred - 1.0;
        assert!(
            rel.abs() < 0.10,
            "{planner}: simulated {sim} vs predicted {pred} ({rel:+.3})"
        );
        assert!(
            mine.iter().all(|r| r[col("below_floor")] == "false"),
            "{planner}"
        );
    }
}
