use std::path::Path;

use super::*;

fn table(name: &str, t: &[f64], cols: &[(&str, Vec<f64>)]) -> Table {
    let mut s = String::from("# drape_version: test\ntime");
    for (n, _) in cols {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (i, x) in t.iter().enumerate() {
        s.push_str(&format!("{x}"));
        for (_, v) in cols {
            s.push_str(&format!(",{}", v[i]));
        }
        s.push('\n');
    }
    s.push_str("# status: completed\n");
    Table::parse(Path::new(name), &s).unwrap()
}

fn grid(n: usize, h: f64) -> Vec<f64> {
    (0..n).map(|i| i as f64 * h).collect()
}

/// A smooth step (tanh) at `t0`: what a shifted event looks like.
fn step(t: &[f64], t0: f64) -> Vec<f64> {
    t.iter()
        .map(|&x| 5.0 * (1.0 + ((x - t0) / 0.3).tanh()))
        .collect()
}

fn tube(tol: f64) -> Tolerance {
    Tolerance {
        tube: Some(tol),
        atol: 0.0,
        ..Tolerance::default()
    }
}

fn one(reference: &Table, new: &Table, tol: Tolerance) -> ColumnReport {
    let spec = Spec {
        default: tol,
        ..Spec::default()
    };
    let c = compare(reference, new, &spec).unwrap();
    assert_eq!(c.columns.len(), 1);
    c.columns[0].clone()
}

#[test]
fn time_shift_within_tube_passes_and_pointwise_fails() {
    let t = grid(1001, 0.1); // 0..100 s; tol 0.01 -> dx = 1 s
    let r = table("ref", &t, &[("y", step(&t, 50.0))]);
    let n = table("new", &t, &[("y", step(&t, 50.6))]);
    let c = one(&r, &n, tube(0.01));
    assert!(c.passed, "{c:?}");
    let s = c.tube.unwrap();
    assert!(
        (s.dx - 1.0).abs() < 1e-12 && (s.dy - 0.1).abs() < 1e-9,
        "{s:?}"
    );
    // The same shift point by point is a big deviation at the event.
    assert!(c.max_deviation > 5.0, "{c:?}");
    let p = one(&r, &n, Tolerance::default());
    assert!(!p.passed);
    // A shift beyond the tube's half-width fails.
    let far = table("far", &t, &[("y", step(&t, 51.5))]);
    assert!(!one(&r, &far, tube(0.01)).passed);
}

#[test]
fn spike_outside_fails_at_the_spike() {
    let t = grid(1001, 0.1);
    let y: Vec<f64> = t.iter().map(|&x| (x / 10.0).sin()).collect();
    let mut z = y.clone();
    z[700] += 0.5; // t = 70 s; dy = 0.01 * 2 = 0.02
    let r = table("ref", &t, &[("y", y)]);
    let n = table("new", &t, &[("y", z)]);
    let c = one(&r, &n, tube(0.01));
    assert!(!c.passed);
    assert_eq!(c.failed_points, 1);
    assert_eq!(c.first_failure, Some(70.0));
    assert_eq!(c.worst_at, Some(70.0));
    assert!((c.max_deviation - 0.5).abs() < 1e-12);
    assert!(c.worst_excess > 0.4 && c.worst_excess < 0.5, "{c:?}");
}

#[test]
fn slow_drift_fails_where_it_leaves_the_tube() {
    // Reference y = t on [0, 100]: tol 0.01 -> dx = dy = 1, so the tube at t is
    // [t - 2, t + 2] inside the range. New = t + 0.05 t leaves it after t = 40 s.
    let t = grid(1001, 0.1);
    let r = table("ref", &t, &[("y", t.clone())]);
    let n = table("new", &t, &[("y", t.iter().map(|x| x * 1.05).collect())]);
    let c = one(&r, &n, tube(0.01));
    assert!(!c.passed);
    let first = c.first_failure.unwrap();
    assert!(first > 40.0 && first <= 40.1 + 1e-9, "{first}");
    assert_eq!(c.failed_points, 600); // t = 40.1 ..= 100
    assert_eq!(c.worst_at, Some(100.0));
}

#[test]
fn equal_grids_need_no_interpolation() {
    let t = grid(11, 0.1);
    // fmpy's grid: start + n*interval, 0.30000000000000004 and so on.
    let t2: Vec<f64> = (0..11).map(|i| 0.0 + i as f64 * 0.1).collect();
    let t3: Vec<f64> = t.iter().map(|x| x + 1e-13).collect();
    assert!(equal_grids(&t, &t2) && equal_grids(&t, &t3));
    // Row by row: a value that interpolation would change is compared as it is.
    let y: Vec<f64> = t.iter().map(|x| x * x).collect();
    let r = table("ref", &t, &[("y", y.clone())]);
    let n = table("new", &t3, &[("y", y)]);
    let c = compare(&r, &n, &Spec::default()).unwrap();
    assert_eq!(c.grid, Grid::Equal);
    assert_eq!(c.columns[0].max_deviation, 0.0);
    // A different grid is not interpolated point-wise: the rows without a partner fail,
    // named; the common ones are compared.
    let half = grid(21, 0.05);
    let lin = table(
        "lin",
        &half,
        &[("y", half.iter().map(|x| 3.0 * x).collect())],
    );
    let rl = table("rl", &t, &[("y", t.iter().map(|x| 3.0 * x).collect())]);
    let c = compare(&rl, &lin, &Spec::default()).unwrap();
    assert_eq!(c.grid, Grid::Different);
    assert!(!c.passed(), "{}", render(&c));
    assert!(c.columns[0].passed && c.columns[0].points == 11);
    let out = render(&c);
    assert!(
        out.contains("NEW has 10 rows at times the reference does not have: NEW rows 2, 4, 6, 8, and 6 more runs"),
        "{out}"
    );
    // The tube evaluates NEW at its own times: that passes.
    assert!(compare(
        &rl,
        &lin,
        &Spec {
            default: tube(0.002),
            ..Spec::default()
        }
    )
    .unwrap()
    .passed());
}

#[test]
fn identical_files_give_zero_deviation() {
    let t = grid(501, 0.1);
    let cols = [
        ("a.x", t.iter().map(|x| x.sin()).collect::<Vec<_>>()),
        ("a.b", t.iter().map(|x| f64::from(*x > 20.0)).collect()),
    ];
    let r = table("ref", &t, &cols);
    let n = table("new", &t, &cols);
    for tol in [Tolerance::default(), tube(0.002)] {
        let c = compare(
            &r,
            &n,
            &Spec {
                default: tol,
                ..Spec::default()
            },
        )
        .unwrap();
        assert!(c.passed());
        for col in &c.columns {
            assert_eq!(col.max_deviation, 0.0);
            assert_eq!(col.worst_excess, 0.0);
            assert_eq!(col.points, 501);
        }
    }
}

#[test]
fn a_run_that_ended_early_fails() {
    let t = grid(101, 0.1);
    let short: Vec<f64> = t[..60].to_vec();
    let r = table("ref", &t, &[("y", t.clone())]);
    let n = table("new", &short, &[("y", short.clone())]);
    let c = compare(&r, &n, &Spec::default()).unwrap();
    assert!(!c.passed());
    assert!(
        c.row_problems[0].contains("NEW has no row at 41 of the reference's 101 times: reference rows 61–101 (t = 6 … 10 s)"),
        "{:?}",
        c.row_problems
    );
    let c = one(&r, &n, tube(0.002));
    assert!(!c.passed, "{c:?}");
    assert_eq!(c.missing.len(), 41);
    assert!(c.note.unwrap().contains("reference rows 61–101"));
}

#[test]
fn nan_equals_nan_only() {
    let t = grid(3, 1.0);
    let r = table("ref", &t, &[("y", vec![1.0, f64::NAN, 2.0])]);
    let same = table("n1", &t, &[("y", vec![1.0, f64::NAN, 2.0])]);
    let diff = table("n2", &t, &[("y", vec![1.0, 1.5, 2.0])]);
    assert!(one(&r, &same, Tolerance::default()).passed);
    assert!(!one(&r, &diff, Tolerance::default()).passed);
    assert!(!one(&diff, &r, tube(0.1)).passed);
}

#[test]
fn reads_drape_and_fmpy_csvs() {
    let drape = "# drape_version: 0.1.0\n# component v: fmu=x guid={1} sha256=ab step=0.1\n\
                 time,v.x,v.name,v.on\n0,1.5,\"a\",1\n0.1,2.5,\"b\",0\n# status: completed (1 steps)\n";
    let t = Table::parse(Path::new("d.csv"), drape).unwrap();
    assert_eq!(t.time, vec![0.0, 0.1]);
    assert_eq!(t.column("v.x").unwrap(), &[1.5, 2.5]);
    assert_eq!(t.column("v.on").unwrap(), &[1.0, 0.0]);
    assert_eq!(t.numeric_names(), vec!["v.x", "v.on"]);
    assert_eq!(t.meta("status"), Some("completed (1 steps)"));
    assert!(t.meta("component v").unwrap().contains("sha256=ab"));
    let e = t.column("v.name").unwrap_err().to_string();
    assert!(e.contains("\"v.name\"") && e.contains("not numeric"), "{e}");
    let e = t.column("v.y").unwrap_err().to_string();
    assert!(
        e.contains("d.csv") && e.contains("\"v.y\"") && e.contains("v.x"),
        "{e}"
    );

    let fmpy = "\"time\",\"h\",\"flag\"\n0.0,1.0,True\n0.30000000000000004,0.5,False\n";
    let f = Table::parse(Path::new("f.csv"), fmpy).unwrap();
    assert_eq!(f.time_name, "time");
    assert_eq!(f.column("h").unwrap(), &[1.0, 0.5]);
    assert_eq!(f.column("flag").unwrap(), &[1.0, 0.0]);

    let bad = "time,y\n0,1\n1,2\n0.5,3\n";
    let e = Table::parse(Path::new("b.csv"), bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("b.csv line 4") && e.contains("before"), "{e}");
    let e = Table::parse(Path::new("e.csv"), "# only: comments\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("e.csv"), "{e}");
}

#[test]
fn mismatched_columns_name_the_column() {
    let t = grid(3, 1.0);
    let r = table("ref.csv", &t, &[("a", vec![1.0; 3]), ("b", vec![2.0; 3])]);
    let n = table("new.csv", &t, &[("a", vec![1.0; 3]), ("c", vec![2.0; 3])]);
    let e = compare(&r, &n, &Spec::default()).unwrap_err().to_string();
    assert!(e.contains("new.csv") && e.contains("\"b\""), "{e}");
    let c = compare(
        &r,
        &n,
        &Spec {
            columns: vec!["a".into()],
            ..Spec::default()
        },
    )
    .unwrap();
    assert!(c.passed());
    assert_eq!(c.extra, vec!["c".to_string()]);
}

#[test]
fn tube_bounds_of_a_polyline() {
    // Triangle 0 -> 1 -> 0 on t = 0, 1, 2; dx = 0.5, dy = 0.1.
    let (t, y) = ([0.0, 1.0, 2.0], [0.0, 1.0, 0.0]);
    let s = TubeSize { dx: 0.5, dy: 0.1 };
    let (lo, hi) = tube::bounds(&t, &y, s, &[0.0, 0.25, 1.0, 2.0, 2.4, 2.6]);
    let want_hi = [0.6, 0.85, 1.1, 0.6, 0.2, f64::NAN];
    let want_lo = [-0.1, -0.1, 0.4, -0.1, -0.1, f64::NAN];
    for k in 0..5 {
        assert!((hi[k] - want_hi[k]).abs() < 1e-12, "hi {k}: {}", hi[k]);
        assert!((lo[k] - want_lo[k]).abs() < 1e-12, "lo {k}: {}", lo[k]);
    }
    assert!(hi[5].is_nan() && lo[5].is_nan());
}

#[test]
fn bad_tolerances_are_rejected() {
    let t = grid(3, 1.0);
    let r = table("ref", &t, &[("y", vec![1.0; 3])]);
    let spec = Spec {
        per_column: vec![(
            "y".into(),
            Tolerance {
                rtol: -1.0,
                ..Tolerance::default()
            },
        )],
        ..Spec::default()
    };
    let e = compare(&r, &r, &spec).unwrap_err().to_string();
    assert!(e.contains("\"y\"") && e.contains("rtol"), "{e}");
}

#[test]
fn failing_column_plot_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let t = grid(201, 0.1);
    let r = table("ref", &t, &[("v.y", t.iter().map(|x| x.sin()).collect())]);
    let n = table(
        "new",
        &t,
        &[("v.y", t.iter().map(|x| x.sin() + 0.01 * x).collect())],
    );
    let c = compare(
        &r,
        &n,
        &Spec {
            default: tube(0.01),
            ..Spec::default()
        },
    )
    .unwrap();
    let col = c.failed_columns().next().unwrap();
    let p = plot::column(dir.path(), "v.y", &r, &n, col).unwrap();
    assert!(std::fs::metadata(&p).unwrap().len() > 1000);
}

/// A drape CSV as `drape run` writes it: header, rows, and `status` (None: no line).
fn drape_csv(t: &[f64], y: &[f64], status: Option<&str>) -> String {
    let mut s = String::from("# drape_version: 0.1.0\n# steps: 600\ntime,v.y\n");
    for (a, b) in t.iter().zip(y) {
        s.push_str(&format!("{a},{b}\n"));
    }
    if let Some(st) = status {
        s.push_str(&format!("# status: {st}\n"));
    }
    s
}

fn parse(name: &str, text: &str) -> Table {
    Table::parse(Path::new(name), text).unwrap()
}

fn spec(tol: Tolerance, allow_partial: bool) -> Spec {
    Spec {
        default: tol,
        allow_partial,
        ..Spec::default()
    }
}

#[test]
fn nan_and_inf_in_the_reference_pass_only_where_new_holds_the_same() {
    let t = grid(101, 0.1);
    let mut y: Vec<f64> = t.iter().map(|x| (x / 3.0).sin()).collect();
    y[40] = f64::NAN;
    y[41] = f64::NAN;
    y[70] = f64::INFINITY;
    let r = table("ref", &t, &[("y", y.clone())]);
    for tol in [Tolerance::default(), tube(0.01)] {
        // The same file passes; NEW = 1e6 where the reference is NaN or inf fails there.
        assert!(one(&r, &r, tol).passed, "{tol:?}");
        for k in [40, 70] {
            let mut z = y.clone();
            z[k] = 1e6;
            let c = one(&r, &table("new", &t, &[("y", z)]), tol);
            assert!(!c.passed, "{tol:?} {k}: {c:?}");
            assert_eq!(c.first_failure, Some(t[k]), "{tol:?} {k}: {c:?}");
        }
        // NaN where the reference has inf (and the reverse) is no match either.
        let mut z = y.clone();
        z[70] = f64::NAN;
        assert!(!one(&r, &table("new", &t, &[("y", z)]), tol).passed);
    }
    // A tube over NEW on another grid that skips the NaN rows: they are not matched.
    let other: Vec<f64> = (0..67).map(|i| f64::from(i) * 0.15).collect();
    let z: Vec<f64> = other.iter().map(|x| (x / 3.0).sin()).collect();
    let c = one(&r, &table("new", &other, &[("y", z)]), tube(0.01));
    assert!(!c.passed, "{c:?}");
    assert!(
        c.note
            .as_deref()
            .unwrap()
            .contains("t = 4 s: reference NaN, NEW has no row"),
        "{c:?}"
    );
}

#[test]
fn a_reference_holding_1e308_never_makes_the_tube_infinite() {
    let t = grid(101, 0.1);
    let mut y: Vec<f64> = t.iter().map(|x| x.sin()).collect();
    y[30] = 1e308;
    y[60] = -1e308;
    let r = table("ref", &t, &[("y", y.clone())]);
    // NEW far from the reference everywhere: with an infinite tube it passed.
    let n = table("new", &t, &[("y", vec![1e6; 101])]);
    let c = one(&r, &n, tube(0.002));
    assert!(!c.passed, "{c:?}");
    assert!(c.tube.unwrap().dy.is_finite());
    assert!(
        c.note
            .as_deref()
            .unwrap()
            .contains("overflows, so no finite tube exists"),
        "{c:?}"
    );
    // A range that fits: a finite tube, bounds within ±f64::MAX, inf outside it.
    let mut y2 = y.clone();
    y2[60] = 0.0;
    let r2 = table("ref", &t, &[("y", y2.clone())]);
    let big = one(&r2, &r2, tube(0.9));
    assert!(big.passed && big.tube.unwrap().dy.is_finite(), "{big:?}");
    let (lo, hi) = tube::bounds(&t, &y2, big.tube.unwrap(), &t);
    assert!(lo.iter().chain(&hi).all(|v| v.is_finite()));
    let mut z = y2.clone();
    z[30] = f64::INFINITY;
    assert!(!one(&r2, &table("new", &t, &[("y", z)]), tube(0.9)).passed);
    // Point-wise, 1e308 against -1e308 overflows |Δ| to inf: a failure, not a NaN pass.
    let mut z = y.clone();
    z[30] = -1e308;
    assert!(!one(&r, &table("new", &t, &[("y", z)]), Tolerance::default()).passed);
}

#[test]
fn a_one_row_reference_passes_no_new() {
    let r = parse("one.csv", "time,v.y\n0,1\n");
    let t = grid(601, 0.1);
    for (name, n) in [
        ("same", parse("n.csv", "time,v.y\n0,1\n")),
        ("longer", table("n", &t, &[("v.y", vec![1.0; 601])])),
        ("wild", table("n", &t, &[("v.y", vec![1e6; 601])])),
    ] {
        for tol in [Tolerance::default(), tube(0.002)] {
            let c = compare(&r, &n, &spec(tol, false)).unwrap();
            assert!(!c.passed(), "{name} {tol:?}: {}", render(&c));
            assert!(
                c.reference_problems[0]
                    .contains("has 1 row (t = 0 s): a single row checks nothing"),
                "{:?}",
                c.reference_problems
            );
        }
    }
}

#[test]
fn new_rows_past_the_reference_are_compared_or_reported() {
    let t = grid(101, 0.1);
    let long = grid(201, 0.1);
    let r = table("ref", &t, &[("y", t.clone())]);
    // Up to 10 s NEW equals the reference; after it, 1e6.
    let z: Vec<f64> = long
        .iter()
        .map(|&x| if x <= 10.0 { x } else { 1e6 })
        .collect();
    let n = table("new", &long, &[("y", z)]);
    let c = compare(&r, &n, &Spec::default()).unwrap();
    assert!(!c.passed());
    assert!(
        c.row_problems[0]
            .contains("NEW has 100 rows at times the reference does not have: NEW rows 102–201"),
        "{:?}",
        c.row_problems
    );
    let c = one(&r, &n, tube(0.002));
    assert!(!c.passed);
    assert_eq!(c.extra.len(), 100);
    assert!(c
        .note
        .unwrap()
        .contains("outside the reference's time range [0, 10] s"));
}

#[test]
fn duplicate_columns_and_times_are_refused() {
    let e = Table::parse(Path::new("d.csv"), "time,a,a\n0,1,1\n1,1,5\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("d.csv") && e.contains("\"a\" appears twice (columns 2 and 3)"),
        "{e}"
    );
    let e = Table::parse(Path::new("d.csv"), "Time,time,a\n0,0,1\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("appears twice"), "{e}");
    // A second row at t = 1 holding 1e6: interpolation saw only the first.
    let e = Table::parse(Path::new("n.csv"), "time,a\n0,1\n1,1\n1,1e6\n2,1\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("n.csv line 4: a second row at time 1"), "{e}");
}

#[test]
fn the_status_lines_of_both_files_are_read() {
    let t = grid(601, 0.1);
    let y: Vec<f64> = t.iter().map(|x| x.sin()).collect();
    let full = parse("ref.csv", &drape_csv(&t, &y, Some("completed (600 steps)")));
    assert_eq!(full.run_status(), RunStatus::Completed(Some(600)));
    assert!(full.incomplete().is_none());
    // A truncated baseline (100 of 601 rows, no status line) against a NEW of 100 rows.
    let cut = parse("cut.csv", &drape_csv(&t[..100], &y[..100], None));
    for tol in [Tolerance::default(), tube(0.002)] {
        let c = compare(&cut, &cut, &spec(tol, false)).unwrap();
        assert!(!c.passed(), "{}", render(&c));
        assert!(
            c.reference_problems[0].contains("without a `# status:` line")
                && c.new_problems[0].contains("without a `# status:` line"),
            "{c:?}"
        );
    }
    // A failed status in either file fails; --allow-partial compares the common range.
    let failed = parse(
        "f.csv",
        &drape_csv(
            &t[..100],
            &y[..100],
            Some("failed after 99 completed steps: boom"),
        ),
    );
    for (r, n) in [(&full, &failed), (&failed, &full)] {
        let c = compare(r, n, &Spec::default()).unwrap();
        assert!(!c.passed(), "{}", render(&c));
        assert!(render(&c).contains("its run did not complete: \"# status: failed after 99"));
        let c = compare(r, n, &spec(Tolerance::default(), true)).unwrap();
        assert!(c.passed(), "{}", render(&c));
        assert!(
            c.notes[0].contains("compared up to its last row at t = 9.9 s"),
            "{:?}",
            c.notes
        );
    }
    // "completed (600 steps)" over 100 rows: damaged, even with --allow-partial.
    let lying = parse(
        "l.csv",
        &drape_csv(&t[..100], &y[..100], Some("completed (600 steps)")),
    );
    let c = compare(&lying, &full, &spec(Tolerance::default(), true)).unwrap();
    assert!(!c.passed());
    assert!(
        c.reference_problems[0].contains("says 600 steps (601 rows) but it holds 100 rows"),
        "{c:?}"
    );
    // A plain CSV (fmpy's) has no status line and is taken as complete.
    let mut plain = String::from("\"time\",\"v.y\"\n");
    for (a, b) in t.iter().zip(&y) {
        plain.push_str(&format!("{a},{b}\n"));
    }
    let p = parse("p.csv", &plain);
    assert!(compare(&p, &full, &Spec::default()).unwrap().passed());
    assert!(compare(&full, &p, &Spec::default()).unwrap().passed());
    // Terminated by an FMU: complete.
    let term = parse(
        "t.csv",
        &drape_csv(&t[..100], &y[..100], Some("terminated by v at t = 9.9")),
    );
    assert!(compare(&term, &term, &Spec::default()).unwrap().passed());
    // Rows after the status line: refused.
    let e = Table::parse(
        Path::new("a.csv"),
        "time,v.y\n0,1\n# status: completed (1 steps)\n1,2\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("a.csv line 4: rows after the status line"),
        "{e}"
    );
}

#[cfg(unix)]
#[test]
fn fifos_and_devices_are_refused_before_they_are_opened() {
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("f.csv");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    for p in [fifo.as_path(), Path::new("/dev/zero")] {
        let e = Table::read(p).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
}

#[test]
fn row_lists_are_described_as_runs() {
    let rows = Rows((0..10).chain([20, 22]).map(|k| (k, k as f64)).collect());
    assert_eq!(rows.describe(), "rows 1–10, 21, 23 (t = 0 … 22 s)");
    assert_eq!(Rows(vec![(4, 0.5)]).describe(), "row 5 (t = 0.5 s)");
}
