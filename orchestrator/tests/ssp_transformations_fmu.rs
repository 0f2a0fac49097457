//! The four SSP 1.0 connection transformations end to end with real FMUs of every type:
//! `drape run` of `tests/foreign/systems/transformations.ssd` (two instances of the foreign
//! `Types` FMU, built by `cargo xtask fmus` into `target/fmus/foreign`), under Gauss-Seidel
//! and Jacobi, checked row by row against the closed form of each transformation (exact):
//!
//! * `src.r_src` [km] → `dst.r_in` [m]: ×1000, then `LinearTransformation` 2·x + 0.5;
//! * `src.b_src` → `dst.b_in`: `BooleanMappingTransformation` true → false, false → true;
//! * `src.i_src` → `dst.i_in`: `IntegerMappingTransformation` 0 → 10, 1 → 11, 2 → 12, 3 kept;
//! * `src.e_src` → `dst.e_in`: `EnumerationMappingTransformation` slow → fast, fast → stop,
//!   stop kept (Mode: slow = 1, fast = 2, stop = 3).
//!
//! `tests/test_ssp_transformations_fmu.py` runs the same file through a master written with
//! fmpy and compares it with drape column by column.

mod common;

use common::{drape, path_str as s, stderr, Csv};
use std::path::{Path, PathBuf};

const STEPS: usize = 20; // stop 2 s, base step 0.1 s (the file's DefaultExperiment)
const H: f64 = 0.1;

fn system() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/foreign/systems/transformations.ssd")
}

fn foreign_dir() -> PathBuf {
    let dir = common::fmu_dir().join("foreign");
    assert!(
        dir.join("Types.fmu").is_file(),
        "{} is missing: run `cargo xtask fmus` first",
        dir.join("Types.fmu").display()
    );
    dir
}

fn run(dir: &Path, jacobi: bool) -> Csv {
    let out = dir.join(if jacobi { "jacobi.csv" } else { "gs.csv" });
    let (fmus, ssd) = (foreign_dir(), system());
    let mut args = vec!["run", s(&ssd), "--fmu-dir", s(&fmus), "-o", s(&out), "-q"];
    if jacobi {
        args.push("--jacobi");
    }
    let o = drape(&args);
    assert!(o.status.success(), "drape {args:?}: {}", stderr(&o));
    Csv::read(&out)
}

// The closed forms, written from SSP 1.0 §4.5.2 (not from drape's code).

/// km → m through SI (1 km = 1000 m), then the linear transformation (after the conversion).
fn linear(km: f64) -> f64 {
    2.0 * (1000.0 * km) + 0.5
}

fn boolean(b: bool) -> bool {
    match b {
        true => false,
        false => true,
    }
}

fn integer(i: i32) -> i32 {
    match i {
        0 => 10,
        1 => 11,
        2 => 12,
        other => other, // no entry: kept
    }
}

const SLOW: i32 = 1;
const FAST: i32 = 2;
const STOP: i32 = 3;

fn enumeration(e: i32) -> i32 {
    match e {
        SLOW => FAST,
        FAST => STOP,
        other => other, // stop has no entry: it keeps its name, and dst's Mode has it (3)
    }
}

fn bit(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

fn check(csv: &Csv, jacobi: bool) {
    let what = if jacobi { "jacobi" } else { "gauss-seidel" };
    let vars = [
        "r_out", "b_out", "i_out", "e_out", "r_src", "b_src", "i_src", "e_src",
    ];
    let mut names = vec!["time".to_string()];
    for c in ["src", "dst"] {
        names.extend(vars.iter().map(|v| format!("{c}.{v}")));
    }
    assert_eq!(csv.names, names, "{what}");
    assert_eq!(csv.rows.len(), STEPS + 1, "{what}");
    assert_eq!(
        csv.comments.last().map(String::as_str),
        Some("# status: completed (20 steps)"),
        "{what}"
    );
    let time = csv.column("time");
    let col = |n: &str| csv.column(n);
    let (r, b, i, e) = (
        col("src.r_src"),
        col("src.b_src"),
        col("src.i_src"),
        col("src.e_src"),
    );
    for k in 0..=STEPS {
        // src's sources after k steps; r_src is the FMU's own time, the communication point
        // plus the step size once it has stepped
        let r_want = if k == 0 { 0.0 } else { time[k - 1] + H };
        let src = [r_want, bit(k % 2 == 1), (k % 4) as f64, (1 + k % 3) as f64];
        assert_eq!(
            [r[k], b[k], i[k], e[k]],
            src,
            "{what}: src's sources at row {k}"
        );
        for (v, x) in ["r_src", "b_src", "i_src", "e_src"].iter().zip(src) {
            assert_eq!(col(&format!("dst.{v}"))[k], x, "{what}: dst.{v} at row {k}");
        }
        // src's inputs are unconnected: its pass-throughs give their start values
        for (v, x) in [
            ("r_out", 0.0),
            ("b_out", 0.0),
            ("i_out", 0.0),
            ("e_out", 1.0),
        ] {
            assert_eq!(col(&format!("src.{v}"))[k], x, "{what}: src.{v} at row {k}");
        }
        // dst receives src's outputs of the same row (Gauss-Seidel: src steps first) or of the
        // previous row (Jacobi); the t_0 row is initialization, in stepping order under both
        let j = if jacobi { k.saturating_sub(1) } else { k };
        let want = [
            linear(r[j]),
            bit(boolean(b[j] == 1.0)),
            f64::from(integer(i[j] as i32)),
            f64::from(enumeration(e[j] as i32)),
        ];
        let got = [
            col("dst.r_out")[k],
            col("dst.b_out")[k],
            col("dst.i_out")[k],
            col("dst.e_out")[k],
        ];
        assert_eq!(
            got, want,
            "{what}: dst's outputs at row {k} (t = {})",
            time[k]
        );
        // drape composes the conversion and the transformation into 2000·x + 0.5: the same
        // double, since ×2 is exact
        assert_eq!(got[0], 2000.0 * r[j] + 0.5, "{what}: row {k}");
    }
    // every entry of each map and every unmapped value crossed a connection
    let seen = |c: &[f64]| {
        let mut v: Vec<i64> = c.iter().map(|&x| x as i64).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    assert_eq!(seen(&b), [0, 1]);
    assert_eq!(seen(&i), [0, 1, 2, 3]);
    assert_eq!(seen(&e), [1, 2, 3]);
    assert_eq!(seen(&col("dst.i_out")), [3, 10, 11, 12]);
    assert_eq!(seen(&col("dst.e_out")), [FAST as i64, STOP as i64]);
}

#[test]
fn the_system_passes_drape_check_under_both_algorithms() {
    let (fmus, ssd) = (foreign_dir(), system());
    for extra in [None, Some("--jacobi")] {
        let mut args = vec!["check", s(&ssd)];
        args.extend(["--fmu-dir", s(&fmus)]);
        args.extend(extra);
        let o = drape(&args);
        assert!(o.status.success(), "drape {args:?}: {}", stderr(&o));
    }
}

#[test]
fn gauss_seidel_applies_each_transformation_to_the_same_row() {
    let dir = tempfile::tempdir().unwrap();
    check(&run(dir.path(), false), false);
}

#[test]
fn jacobi_applies_each_transformation_one_step_later() {
    let dir = tempfile::tempdir().unwrap();
    check(&run(dir.path(), true), true);
}

/// The first rows, written out: what the closed forms above give.
#[test]
fn the_first_rows_as_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let csv = run(dir.path(), false);
    let dst = |k: usize| -> Vec<f64> { csv.rows[k][9..13].to_vec() };
    assert_eq!(dst(0), [0.5, 1.0, 10.0, 2.0]); // src: 0 km, false, 0, slow
    assert_eq!(dst(1), [200.5, 0.0, 11.0, 3.0]); // 0.1 km, true, 1, fast
    assert_eq!(dst(2), [400.5, 1.0, 12.0, 3.0]); // 0.2 km, false, 2, stop (kept)
    assert_eq!(dst(3)[1..], [0.0, 3.0, 2.0]); // true, 3 (kept), slow
}
