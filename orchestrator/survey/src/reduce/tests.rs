//! End-to-end tests of the reduction pipeline: exact recovery on noiseless motion, the CSV
//! path, typed errors, and the analytic noise floor against a Monte Carlo of the pipeline.

use std::io::Write;

use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;

use super::*;

const FS: f64 = 10.0;
const LEVER: LeverArm = LeverArm {
    x: 1.0,
    y: 0.2,
    z: 0.5,
};

fn fnv1a(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// One seeded normal stream per sensor, derived from `seed` by name.
fn stream(seed: u64, name: &str) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed ^ fnv1a(name))
}

/// Owned synthetic record.
struct Record {
    time: Vec<f64>,
    gravimeter: Vec<f64>,
    depth: Vec<f64>,
    pitch: Vec<f64>,
    pitch_rate: Vec<f64>,
    roll: Vec<f64>,
    roll_rate: Vec<f64>,
    truth: Vec<f64>,
    x: Vec<f64>,
}

impl Record {
    fn channels(&self) -> Channels<'_> {
        Channels {
            time: &self.time,
            gravimeter: &self.gravimeter,
            gravimeter_time: None,
            depth: &self.depth,
            attitude: Some(AttitudeSeries {
                pitch: &self.pitch,
                pitch_rate: &self.pitch_rate,
                roll: &self.roll,
                roll_rate: &self.roll_rate,
            }),
            true_anomaly: Some(&self.truth),
            x: Some(&self.x),
        }
    }
}

fn anomaly(x: f64) -> f64 {
    -3.4e-5 * (-((x - 1000.0) / 400.0).powi(2)).exp()
}

/// A noiseless survey at 1 m/s: depth and pitch oscillate, the gravimeter reads
/// `anomaly − z̈_g + Γ·z_g` (docs/conventions.md) with the lever arm `LEVER`.
fn moving_record(n: usize) -> Record {
    let tau = 2.0 * std::f64::consts::PI;
    let (wz, wp, wr) = (tau / 300.0, tau / 60.0, tau / 45.0);
    let gamma = viga::DEFAULT_FREE_WATER_GRADIENT;
    let mut r = Record {
        time: vec![],
        gravimeter: vec![],
        depth: vec![],
        pitch: vec![],
        pitch_rate: vec![],
        roll: vec![],
        roll_rate: vec![],
        truth: vec![],
        x: vec![],
    };
    for i in 0..n {
        let t = i as f64 / FS;
        let z = 1900.0 + 20.0 * (wz * t).sin();
        let zdd = -20.0 * wz * wz * (wz * t).sin();
        let (th, thd, thdd) = (
            -0.1 + 0.05 * (wp * t).sin(),
            0.05 * wp * (wp * t).cos(),
            -0.05 * wp * wp * (wp * t).sin(),
        );
        let (ph, phd, phdd) = (
            0.02 * (wr * t).sin(),
            0.02 * wr * (wr * t).cos(),
            -0.02 * wr * wr * (wr * t).sin(),
        );
        let att = viga::AttitudeState {
            pitch: th,
            roll: ph,
            pitch_rate: thd,
            roll_rate: phd,
            pitch_accel: thdd,
            roll_accel: phdd,
        };
        let zg = z + LEVER.vertical_offset(th, ph);
        let zg_ddot = zdd + LEVER.vertical_acceleration(&att);
        let x = t;
        r.time.push(t);
        r.x.push(x);
        r.depth.push(z);
        r.pitch.push(th);
        r.pitch_rate.push(thd);
        r.roll.push(ph);
        r.roll_rate.push(phd);
        r.truth.push(anomaly(x));
        r.gravimeter.push(anomaly(x) - zg_ddot + gamma * zg);
    }
    r
}

#[test]
fn noiseless_moving_vehicle_recovers_the_anomaly() {
    let rec = moving_record(20_000);
    for (stencil, tol_mgal) in [(Stencil::ThreePoint, 0.02), (Stencil::FivePoint, 1e-3)] {
        let opt = ReduceOptions {
            stencil,
            lever: LEVER,
            ..ReduceOptions::default()
        };
        let r = reduce(&rec.channels(), &opt).unwrap();
        assert!((r.cutoff_hz - 0.1).abs() < 1e-12, "fc from the track speed");
        assert_eq!(r.offset, stencil.half_width());
        assert_eq!(r.window.start, 500 + stencil.half_width());
        assert_eq!(r.window.end, 20_000 - 500 - stencil.half_width());
        let s = r.stats;
        let noise = s.std_residual_filtered_truth.unwrap() / MGAL;
        assert!(noise < tol_mgal, "{stencil:?}: residual {noise} mGal");
        // the 10 m filter barely smooths an 800 m wide anomaly
        assert!(s.std_residual.unwrap() / MGAL < tol_mgal + 0.01);
        assert!((s.mean_recovered - s.mean_true.unwrap()).abs() / MGAL < tol_mgal + 0.01);
        // and the motion was violent enough to matter: VIGA is hundreds of mGal
        let viga_max = r.viga.iter().fold(0.0f64, |a, v| a.max(v.abs())) / MGAL;
        assert!(viga_max > 500.0, "{viga_max}");
    }
    // Without the lever-arm terms the pitch motion leaks through (control).
    let r = reduce(&rec.channels(), &ReduceOptions::default()).unwrap();
    assert!(r.stats.std_residual.unwrap() / MGAL > 1.0);
    // Without the free-water correction the mean is off by ≈ Γ·1900 m ≈ 423 mGal.
    let opt = ReduceOptions {
        lever: LEVER,
        free_water: FreeWater::OFF,
        ..ReduceOptions::default()
    };
    let r = reduce(&rec.channels(), &opt).unwrap();
    let bias = r.stats.mean_residual.unwrap() / MGAL;
    assert!((bias - 0.2225 * 1900.0).abs() < 2.0, "{bias}");
}

fn write_csv(rec: &Record, path: &std::path::Path, skip_row: Option<usize>) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    writeln!(f, "# drape result, test fixture").unwrap();
    writeln!(f, "time,vehicle.x,sensors.depth,sensors.gravimeter,sensors.pitch,sensors.pitch_rate,sensors.roll,sensors.roll_rate,sensors.true_anomaly,planner.mode").unwrap();
    writeln!(f, "# a comment after the header").unwrap();
    for i in 0..rec.time.len() {
        if Some(i) == skip_row {
            continue;
        }
        writeln!(
            f,
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},smoothed",
            rec.time[i],
            rec.x[i],
            rec.depth[i],
            rec.gravimeter[i],
            rec.pitch[i],
            rec.pitch_rate[i],
            rec.roll[i],
            rec.roll_rate[i],
            rec.truth[i]
        )
        .unwrap();
    }
}

#[test]
fn csv_path_equals_in_memory_path() {
    let rec = moving_record(3000);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.csv");
    write_csv(&rec, &path, None);
    let opt = ReduceOptions {
        stencil: Stencil::FivePoint,
        lever: LEVER,
        ..ReduceOptions::default()
    };
    let a = reduce_csv(&path, &opt).unwrap();
    let b = reduce(&rec.channels(), &opt).unwrap();
    assert_eq!(a, b);
    let text = a.summary();
    assert!(
        text.contains("5-point") && text.contains("cutoff 0.1000 Hz"),
        "{text}"
    );
    let std_line = format!(
        "std(recovered − true) {:.4} mGal",
        a.stats.std_residual.unwrap() / MGAL
    );
    assert!(text.contains(&std_line), "{text}");
    // renamed columns are found through ColumnNames
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("sensors.depth", "nav.z");
    let renamed = dir.path().join("renamed.csv");
    std::fs::write(&renamed, text).unwrap();
    assert!(matches!(
        reduce_csv(&renamed, &opt),
        Err(ReduceError::MissingColumn { ref column, .. }) if column == "sensors.depth"
    ));
    let mut opt2 = opt.clone();
    opt2.columns.depth = "nav.z".into();
    assert_eq!(reduce_csv(&renamed, &opt2).unwrap(), b);
    // the written series read back exactly, with the window flagged
    let out = dir.path().join("reduced.csv");
    b.write_csv(&out).unwrap();
    let mut rdr = csv::Reader::from_path(&out).unwrap();
    let head: Vec<String> = rdr.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        head,
        [
            "time",
            "x",
            "viga",
            "free_water",
            "unfiltered",
            "recovered",
            "true_anomaly",
            "in_window"
        ]
    );
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), b.time.len());
    let in_window = rows.iter().filter(|r| &r[7] == "1").count();
    assert_eq!(in_window, b.window.len());
    for (j, r) in rows.iter().enumerate() {
        assert_eq!(r[5].parse::<f64>().unwrap(), b.recovered[j]);
        assert_eq!(&r[7] == "1", b.window_range().contains(&j));
    }
}

#[test]
fn csv_errors_are_typed() {
    let rec = moving_record(3000);
    let dir = tempfile::tempdir().unwrap();
    let opt = ReduceOptions {
        lever: LEVER,
        ..ReduceOptions::default()
    };
    // a dropped row is a non-uniform time axis
    let gap = dir.path().join("gap.csv");
    write_csv(&rec, &gap, Some(1500));
    assert!(matches!(
        reduce_csv(&gap, &opt),
        Err(ReduceError::NonUniformTime { index: 1499, .. })
    ));
    // a bad number names line and column
    let good = dir.path().join("good.csv");
    write_csv(&rec, &good, None);
    let text = std::fs::read_to_string(&good).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let mut fields: Vec<&str> = lines[10].split(',').collect();
    fields[1] = "oops"; // the x field; the column count is kept
    let bad_line = fields.join(",");
    lines[10] = &bad_line;
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    assert!(matches!(
        reduce_csv(&bad, &opt),
        Err(ReduceError::Parse { line: 11, ref column, ref text, .. }) if column == "vehicle.x" && text == "oops"
    ));
    // a missing file
    assert!(matches!(
        reduce_csv(dir.path().join("nope.csv"), &opt),
        Err(ReduceError::Io { .. })
    ));
    // a lever arm needs the attitude columns
    let text = std::fs::read_to_string(&good)
        .unwrap()
        .replace("sensors.roll_rate", "other");
    let noroll = dir.path().join("noroll.csv");
    std::fs::write(&noroll, text).unwrap();
    assert!(matches!(
        reduce_csv(&noroll, &opt),
        Err(ReduceError::MissingColumn { ref column, .. }) if column == "sensors.roll_rate"
    ));
    // ...but not without one
    assert!(reduce_csv(&noroll, &ReduceOptions::default()).is_ok());
}

#[test]
fn short_or_bad_inputs_are_errors_not_panics() {
    let rec = moving_record(1000);
    let opt = ReduceOptions {
        lever: LEVER,
        ..ReduceOptions::default()
    };
    // 1000 samples: filter fine, but 998 − 2·500 discarded leaves nothing → empty window
    let r = reduce(&rec.channels(), &opt);
    assert!(
        matches!(
            r,
            Err(ReduceError::EmptyWindow {
                len: 998,
                discard: 500
            })
        ),
        "{:?}",
        r.err()
    );
    for n in [0, 1, 2, 3, 10, 20] {
        let rec = moving_record(n);
        let r = reduce(&rec.channels(), &opt);
        assert!(
            matches!(r, Err(ReduceError::TooShort { .. })),
            "n = {n}: {:?}",
            r.err()
        );
    }
    // mismatched lengths, NaN, no speed
    let rec = moving_record(1100);
    let mut ch = rec.channels();
    ch.depth = &rec.depth[..1099];
    assert!(matches!(
        reduce(&ch, &opt),
        Err(ReduceError::LengthMismatch { .. })
    ));
    let mut g = rec.gravimeter.clone();
    g[17] = f64::NAN;
    let mut ch = rec.channels();
    ch.gravimeter = &g;
    assert!(matches!(
        reduce(&ch, &opt),
        Err(ReduceError::NonFinite { index: 17, .. })
    ));
    let mut ch = rec.channels();
    ch.x = None;
    assert!(matches!(reduce(&ch, &opt), Err(ReduceError::NoSpeed)));
    let fixed = ReduceOptions {
        cutoff: Cutoff::Resolution {
            resolution: 10.0,
            speed: Speed::Fixed(2.0),
        },
        edge_periods: 1.0,
        ..opt.clone()
    };
    let r = reduce(&ch, &fixed).unwrap();
    assert!((r.cutoff_hz - 0.2).abs() < 1e-12);
    let mut ch = rec.channels();
    ch.attitude = None;
    assert!(matches!(
        reduce(&ch, &opt),
        Err(ReduceError::MissingAttitude)
    ));
    let nyq = ReduceOptions {
        cutoff: Cutoff::Frequency(5.0),
        ..opt
    };
    assert!(matches!(
        reduce(&rec.channels(), &nyq),
        Err(ReduceError::CutoffOutOfRange { .. })
    ));
}

/// Stationary vehicle at depth 1900 m and pitch θ_eq with white sensor noise.
fn stationary_record(n: usize, seed: u64, spec: &NoiseFloorSpec) -> Record {
    let mut rz = stream(seed, "depth");
    let mut rg = stream(seed, "gravimeter");
    let mut rp = stream(seed, "pitch_rate");
    let mut rr = stream(seed, "roll_rate");
    let draw = |r: &mut Xoshiro256PlusPlus, s: f64| s * r.sample::<f64, _>(StandardNormal);
    let gamma = spec.free_water_gradient;
    let true_zg = 1900.0 + spec.lever.vertical_offset(spec.pitch, spec.roll);
    let mut r = Record {
        time: vec![],
        gravimeter: vec![],
        depth: vec![],
        pitch: vec![],
        pitch_rate: vec![],
        roll: vec![],
        roll_rate: vec![],
        truth: vec![],
        x: vec![],
    };
    for i in 0..n {
        let t = i as f64 / spec.sample_rate_hz;
        let a = -3.0e-5;
        r.time.push(t);
        r.x.push(t);
        r.truth.push(a);
        r.depth.push(1900.0 + draw(&mut rz, spec.depth_sigma));
        r.gravimeter
            .push(a + gamma * true_zg + draw(&mut rg, spec.gravimeter_sigma));
        r.pitch.push(spec.pitch);
        r.roll.push(spec.roll);
        r.pitch_rate.push(draw(&mut rp, spec.rate_sigma));
        r.roll_rate.push(draw(&mut rr, spec.rate_sigma));
    }
    r
}

/// Pooled std of (recovered − truth) over `runs` seeded records.
fn monte_carlo(spec: &NoiseFloorSpec, runs: u64) -> f64 {
    monte_carlo_with_edge(spec, runs, butter::DEFAULT_EDGE_PERIODS)
}

fn monte_carlo_with_edge(spec: &NoiseFloorSpec, runs: u64, edge_periods: f64) -> f64 {
    let opt = ReduceOptions {
        edge_periods,
        stencil: spec.stencil,
        lever: spec.lever,
        free_water: FreeWater {
            gradient: spec.free_water_gradient,
            reference_depth: 0.0,
        },
        cutoff: Cutoff::Frequency(spec.cutoff_hz),
        order: spec.order,
        ..ReduceOptions::default()
    };
    let var: f64 = (0..runs)
        .map(|seed| {
            let rec = stationary_record(20_000, 1000 + seed, spec);
            let r = reduce(&rec.channels(), &opt).unwrap();
            r.stats.std_residual.unwrap().powi(2)
        })
        .sum();
    (var / runs as f64).sqrt()
}

fn assert_close(what: &str, mc: f64, analytic: f64, tol: f64) {
    let rel = mc / analytic - 1.0;
    eprintln!(
        "{what}: Monte Carlo {:.5} mGal, analytic {:.5} mGal ({:+.2} %)",
        mc / MGAL,
        analytic / MGAL,
        100.0 * rel
    );
    assert!(
        rel.abs() < tol,
        "{what}: Monte Carlo {:.5} mGal vs analytic {:.5} mGal ({:+.2} %)",
        mc / MGAL,
        analytic / MGAL,
        100.0 * rel
    );
}

#[test]
fn noise_floor_matches_monte_carlo_depth_noise() {
    for stencil in Stencil::ALL {
        let spec = NoiseFloorSpec {
            stencil,
            gravimeter_sigma: 0.0,
            ..NoiseFloorSpec::default()
        };
        let f = noise_floor(&spec).unwrap();
        assert_close(
            &format!("depth, {stencil:?}"),
            monte_carlo(&spec, 24),
            f.depth,
            0.035,
        );
    }
}

#[test]
fn three_period_edge_discard_leaves_the_differentiated_noise_transient() {
    // Control for the edge rule: with 3/fc discarded the window still holds part of the
    // transient from the ~2400 mGal unfiltered end samples, and the std is visibly high.
    let spec = NoiseFloorSpec {
        gravimeter_sigma: 0.0,
        ..NoiseFloorSpec::default()
    };
    let f = noise_floor(&spec).unwrap();
    let mc = monte_carlo_with_edge(&spec, 24, 3.0);
    eprintln!(
        "3-period discard: {:.5} mGal vs floor {:.5} mGal",
        mc / MGAL,
        f.depth / MGAL
    );
    assert!(mc / f.depth > 1.04, "{} vs {}", mc / MGAL, f.depth / MGAL);
}

#[test]
fn noise_floor_matches_monte_carlo_gravimeter_and_rates() {
    let grav = NoiseFloorSpec {
        depth_sigma: 0.0,
        ..NoiseFloorSpec::default()
    };
    let f = noise_floor(&grav).unwrap();
    assert_close("gravimeter", monte_carlo(&grav, 24), f.gravimeter, 0.035);
    let rates = NoiseFloorSpec {
        depth_sigma: 0.0,
        gravimeter_sigma: 0.0,
        lever: LEVER,
        stencil: Stencil::FivePoint,
        ..NoiseFloorSpec::default()
    };
    let f = noise_floor(&rates).unwrap();
    assert!(f.attitude_rate > 0.0);
    assert_close(
        "attitude rates",
        monte_carlo(&rates, 24),
        f.attitude_rate,
        0.035,
    );
}

#[test]
fn noise_floor_matches_monte_carlo_all_sources() {
    let spec = NoiseFloorSpec {
        lever: LEVER,
        ..NoiseFloorSpec::default()
    };
    let f = noise_floor(&spec).unwrap();
    assert_close("all sources", monte_carlo(&spec, 24), f.total, 0.035);
}

#[test]
fn late_gravimeter_is_realigned_by_its_time_tags() {
    // The SensorSuite's after-command and stencil-matched modes output the sample tagged τ
    // one sample after τ, with `gravimeter_time` = τ.
    let n = 6000;
    let rec = moving_record(n);
    let mut late = rec.gravimeter.clone();
    let mut tags = rec.time.clone();
    for i in (1..n).rev() {
        late[i] = rec.gravimeter[i - 1];
        tags[i] = rec.time[i - 1];
    }
    let opt = ReduceOptions {
        stencil: Stencil::FivePoint,
        lever: LEVER,
        ..ReduceOptions::default()
    };
    let mut ch = rec.channels();
    ch.gravimeter = &late;
    ch.gravimeter_time = Some(&tags);
    let aligned = reduce(&ch, &opt).unwrap();
    assert_eq!(aligned.gravimeter_lag, 1);
    // identical to the on-time record without its last row
    let on_time = Record {
        time: rec.time[..n - 1].to_vec(),
        gravimeter: rec.gravimeter[..n - 1].to_vec(),
        depth: rec.depth[..n - 1].to_vec(),
        pitch: rec.pitch[..n - 1].to_vec(),
        pitch_rate: rec.pitch_rate[..n - 1].to_vec(),
        roll: rec.roll[..n - 1].to_vec(),
        roll_rate: rec.roll_rate[..n - 1].to_vec(),
        truth: rec.truth[..n - 1].to_vec(),
        x: rec.x[..n - 1].to_vec(),
    };
    let mut expect = reduce(&on_time.channels(), &opt).unwrap();
    expect.gravimeter_lag = 1;
    assert_eq!(aligned, expect);
    assert!(aligned.stats.std_residual_filtered_truth.unwrap() / MGAL < 1e-3);
    // ignoring the tags, the one-sample offset turns jerk into error (eq 8): ≈ mGal
    ch.gravimeter_time = None;
    let naive = reduce(&ch, &opt).unwrap();
    assert!(naive.stats.std_residual_filtered_truth.unwrap() / MGAL > 0.5);
    // tags that are not a whole number of samples behind are an error
    let half: Vec<f64> = rec.time.iter().map(|t| t - 0.05).collect();
    ch.gravimeter_time = Some(&half);
    assert!(matches!(
        reduce(&ch, &opt),
        Err(ReduceError::GravimeterMisaligned { .. })
    ));
    // and the CSV reader picks the tag column up
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("late.csv");
    let mut text = String::from("time,sensors.gravimeter_time,sensors.gravimeter,sensors.depth,sensors.pitch,sensors.pitch_rate,sensors.roll,sensors.roll_rate,vehicle.x\n");
    for i in 0..n {
        text += &format!(
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            rec.time[i],
            tags[i],
            late[i],
            rec.depth[i],
            rec.pitch[i],
            rec.pitch_rate[i],
            rec.roll[i],
            rec.roll_rate[i],
            rec.x[i]
        );
    }
    std::fs::write(&path, text).unwrap();
    let from_csv = reduce_csv(&path, &opt).unwrap();
    assert_eq!(from_csv.gravimeter_lag, 1);
    assert_eq!(from_csv.recovered, aligned.recovered);
}

#[test]
fn gravimeter_whose_tags_lead_is_realigned_in_reduce() {
    // A delayed gravimeter (delay ≥ one sample): the reading in row i is the sample tagged
    // t_{i+1}. `reduce` uses the value tagged t_i for row i and drops the first row; its
    // indices stay those of the caller's rows.
    let n = 6000;
    let rec = moving_record(n);
    let mut lead = rec.gravimeter.clone();
    let mut tags = rec.time.clone();
    lead[..n - 1].copy_from_slice(&rec.gravimeter[1..]);
    tags[..n - 1].copy_from_slice(&rec.time[1..]);
    tags[n - 1] = rec.time[n - 1] + 1.0 / FS;
    let opt = ReduceOptions {
        lever: LEVER,
        ..ReduceOptions::default()
    };
    let mut ch = rec.channels();
    ch.gravimeter = &lead;
    ch.gravimeter_time = Some(&tags);
    let aligned = reduce(&ch, &opt).unwrap();
    assert_eq!((aligned.gravimeter_lead, aligned.gravimeter_lag), (1, 0));
    assert_eq!(aligned.offset, 1 + Stencil::ThreePoint.half_width());
    // the same as the on-time record without its first row
    let sub = |v: &[f64]| v[1..].to_vec();
    let on_time = Record {
        time: sub(&rec.time),
        gravimeter: sub(&rec.gravimeter),
        depth: sub(&rec.depth),
        pitch: sub(&rec.pitch),
        pitch_rate: sub(&rec.pitch_rate),
        roll: sub(&rec.roll),
        roll_rate: sub(&rec.roll_rate),
        truth: sub(&rec.truth),
        x: sub(&rec.x),
    };
    let expect = reduce(&on_time.channels(), &opt).unwrap();
    assert_eq!(aligned.recovered, expect.recovered);
    assert_eq!(aligned.stats, expect.stats);
    assert_eq!(aligned.window.start, expect.window.start + 1);
    assert_eq!(aligned.window.t_start, expect.window.t_start);
}

#[test]
fn edge_discard_is_not_inflated_by_a_speed_off_by_rounding() {
    // u = 0.9999999999993 m/s at 10 m: fc = 0.09999999999993 Hz, 5·fs/fc = 500.00000000003
    let f = Butterworth::lowpass(5, 0.999_999_999_999_3 / 10.0, 10.0).unwrap();
    assert_eq!(f.edge_samples(5.0).unwrap(), 500);
    let f = Butterworth::lowpass(5, 0.0999, 10.0).unwrap();
    assert_eq!(f.edge_samples(5.0).unwrap(), 501); // 500.5 still rounds up
}

#[test]
fn recorded_parameters_are_read_from_the_csv_header() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("run.csv");
    std::fs::write(
        &p,
        "# drape_version: 0.1.0\n\
         # parameter sensors.lever_x: 0.7 [override]\n\
         # parameter sensors.lever_y: 0 [start value]\n\
         # parameter sensors.lever_z: 0.25 [start value]\n\
         # parameter sensors.normal_gradient: 2.22464e-6 [start value]\n\
         # parameter sensors.normal_gradient_enabled: false [override]\n\
         # parameter sensors.reference_depth: 10 [override]\n\
         # parameter vehicle.u: 1.5 [override]\n\
         time,sensors.gravimeter\n0,0\n",
    )
    .unwrap();
    let r = recorded_parameters(&p).unwrap();
    assert_eq!(r.lever_x, Some(0.7));
    assert_eq!(r.lever_y, Some(0.0));
    assert_eq!(r.lever_z, Some(0.25));
    assert_eq!(r.free_water_gradient, Some(0.0)); // disabled
    assert_eq!(r.reference_depth, Some(10.0));
    assert_eq!(r.speed, Some(1.5));
    std::fs::write(&p, "time,x\n0,0\n").unwrap();
    assert_eq!(
        recorded_parameters(&p).unwrap(),
        RecordedParameters::default()
    );
}

/// The result-CSV reader promises finite values (fuzz target `reduce_csv`): NaN, inf and
/// overflowing numbers are refused where they are, not carried into the reduction.
#[test]
fn the_csv_reader_refuses_non_finite_values_naming_line_and_column() {
    let names = ColumnNames::default();
    let head =
        "# parameter sensors.lever_x: nan [start]\ntime,sensors.gravimeter,sensors.depth\n0,1,2\n";
    for bad in ["NaN", "inf", "-inf", "1e400"] {
        let text = format!("{head}0.1,{bad},2\n");
        let e = read_csv_from(text.as_bytes(), Path::new("r.csv"), &names, false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 4")
                && e.contains("sensors.gravimeter")
                && e.contains("not a finite number"),
            "{bad}: {e}"
        );
    }
    let ok = format!("{head}0.1,1e308,5e-324\n");
    let c = read_csv_from(ok.as_bytes(), Path::new("r.csv"), &names, false).unwrap();
    assert_eq!(c.depth, vec![2.0, 5e-324]);
    // A non-finite recorded parameter counts as not recorded.
    let p = recorded_parameters_from(head.as_bytes(), Path::new("r.csv")).unwrap();
    assert_eq!(p.lever_x, None);
}

#[test]
fn a_reducer_gives_each_reduction_the_bits_of_a_fresh_one() {
    // Motion in the response band (0.025–0.15 Hz at fc = 0.1 Hz) and gravimeter noise, so
    // every response model has something to fit.
    let mut rec = moving_record(12_000);
    let mut rng = stream(7, "gravimeter");
    for (i, (z, g)) in rec.depth.iter_mut().zip(&mut rec.gravimeter).enumerate() {
        let t = i as f64 / FS;
        for (f, a) in [(0.05, 0.04), (0.08, 0.03), (0.12, 0.02)] {
            let w = 2.0 * std::f64::consts::PI * f;
            *z += a * (w * t).sin();
            *g += a * w * w * (w * t).sin();
        }
        *g += 1e-6 * rng.sample::<f64, _>(StandardNormal);
    }
    let with = |model, stencil, band_fractions| ReduceOptions {
        stencil,
        lever: LEVER,
        response: ResponseOptions {
            model,
            band_fractions,
            ..ResponseOptions::default()
        },
        ..ReduceOptions::default()
    };
    let band = ResponseOptions::default().band_fractions;
    let cases = [
        with(ResponseModel::Delay, Stencil::ThreePoint, band),
        with(ResponseModel::Lag, Stencil::ThreePoint, band),
        with(ResponseModel::Fir(5), Stencil::ThreePoint, band),
        with(ResponseModel::None, Stencil::ThreePoint, band),
        with(ResponseModel::None, Stencil::FivePoint, band),
        with(ResponseModel::Fir(6), Stencil::FivePoint, band),
        with(ResponseModel::Delay, Stencil::ThreePoint, [0.3, 1.2]),
        with(ResponseModel::Delay, Stencil::ThreePoint, band),
    ];
    let ch = rec.channels();
    let shared = Reducer::new(ch);
    for opt in &cases {
        let fresh = reduce(&ch, opt).unwrap();
        assert!(fresh.response.is_some() || opt.response.model == ResponseModel::None);
        assert_eq!(
            shared.reduce(opt).unwrap(),
            fresh,
            "{:?}",
            opt.response.model
        );
    }
    // An error is an error each time, and leaves the reducer usable.
    let bad = ReduceOptions {
        time_tolerance: f64::NAN,
        ..cases[0].clone()
    };
    for _ in 0..2 {
        assert!(matches!(
            shared.reduce(&bad),
            Err(ReduceError::InvalidParameter { .. })
        ));
    }
    assert_eq!(
        shared.reduce(&cases[1]).unwrap(),
        reduce(&ch, &cases[1]).unwrap()
    );
}
