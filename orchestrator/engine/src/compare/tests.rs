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
    // A different grid is interpolated (linearly: exact for a linear column).
    let half = grid(21, 0.05);
    let lin = table(
        "lin",
        &half,
        &[("y", half.iter().map(|x| 3.0 * x).collect())],
    );
    let rl = table("rl", &t, &[("y", t.iter().map(|x| 3.0 * x).collect())]);
    let c = compare(&rl, &lin, &Spec::default()).unwrap();
    assert_eq!(c.grid, Grid::Interpolated);
    assert!(c.passed(), "{}", render(&c));
    assert!(c.columns[0].max_deviation < 1e-12);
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
    for tol in [Tolerance::default(), tube(0.002)] {
        let c = one(&r, &n, tol);
        assert!(!c.passed, "{c:?}");
        assert!(c.note.is_some());
    }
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
