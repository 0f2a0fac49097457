//! The Planner's prior map from a grid file and a line (`prior_map_file`, `prior_map_line`,
//! `prior_map_step`, `prior_map_values`): the same plan, to the bit, as the equivalent profile
//! CSV, and the refusals.

use drape_testhost::Fmu;
use drape_world::bathymetry::{BathymetryMap, Line, VerticalSense};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const OK: i32 = 0;
const WARNING: i32 = 1;
const ERROR: i32 = 3;
const OPTIMAL: i32 = 4;

/// Seafloor elevation (negative: a map of elevations) at map (x, y): a slope and a knoll.
fn elevation(x: f64, y: f64) -> f64 {
    let r2 = (x - 1500.0).powi(2) + (y - 1200.0).powi(2);
    -2000.0 + 0.01 * x - 0.005 * y + 40.0 * (-r2 / (2.0 * 150.0f64.powi(2))).exp()
}

/// An ESRI ASCII grid of [`elevation`], 20 m cells over x 0..3000, y 0..2400.
fn write_grid(dir: &Path) -> PathBuf {
    let (nx, ny, cell) = (151, 121, 20.0);
    let mut s = format!(
        "ncols {nx}\nnrows {ny}\nxllcenter 0\nyllcenter 0\ncellsize {cell}\nNODATA_value -9999\n"
    );
    for row in (0..ny).rev() {
        let vals: Vec<String> = (0..nx)
            .map(|c| format!("{}", elevation(c as f64 * cell, row as f64 * cell)))
            .collect();
        writeln!(s, "{}", vals.join(" ")).unwrap();
    }
    let path = dir.join("site.asc");
    std::fs::write(&path, s).unwrap();
    path
}

const LINE: &str = "200,300:2800,2100";
const STEP: f64 = 7.5;

/// The planner FMU in mode optimal with `strings` set, initialised at depth z0, altitude 30.
fn planner<'a>(
    f: &'a Fmu,
    name: &str,
    strings: &[(&str, &str)],
    step: Option<f64>,
    z0: f64,
) -> drape_testhost::Instance<'a> {
    let i = f.instantiate(name, None).unwrap();
    assert_eq!(i.set_integer(f.vr("mode"), OPTIMAL), OK);
    for (var, value) in strings {
        assert_eq!(i.set_string(f.vr(var), value), OK);
    }
    if let Some(s) = step {
        assert_eq!(i.set_real(f.vr("prior_map_step"), s), OK);
    }
    i.set_real(f.vr("depth"), z0);
    i.set_real(f.vr("altitude"), 30.0);
    i
}

#[test]
fn grid_file_plans_equal_the_profile_csv_to_the_bit() {
    let dir = tempfile::tempdir().unwrap();
    let grid = write_grid(dir.path());
    // The equivalent profile CSV: the library's samples, written so they parse back exactly.
    let map = BathymetryMap::load(&grid, VerticalSense::Elevation).unwrap();
    let line: Line = LINE.parse().unwrap();
    let prof = map.sample_line(&line, STEP).unwrap();
    let mut csv = String::from("x,depth\n");
    for (d, z) in prof.distance.iter().zip(&prof.depth) {
        let p = line.point_at(d / line.length());
        // The samples are the map's seafloor (20 m cells: bilinear within 0.2 m of it).
        assert!((z + elevation(p[0], p[1])).abs() < 0.2, "{d}: {z}");
        writeln!(csv, "{d},{z}").unwrap();
    }
    let csv_path = dir.path().join("profile.csv");
    std::fs::write(&csv_path, csv).unwrap();

    let f = Fmu::of_model::<planner::PlannerFmu>();
    let z0 = prof.depth[0] - 30.0;
    let a = planner(
        &f,
        "csv",
        &[("prior_map_csv", csv_path.to_str().unwrap())],
        None,
        z0,
    );
    let file = [
        ("prior_map_file", grid.to_str().unwrap()),
        ("prior_map_line", LINE),
        ("prior_map_values", "elevation"),
    ];
    let b = planner(&f, "grid", &file, Some(STEP), z0);
    assert_eq!(a.init(), OK, "{}", a.log_text());
    assert_eq!(b.init(), OK, "{}", b.log_text());
    let (zg, vg) = (f.vr("z_goal"), f.vr("v_goal"));
    let seafloor = |t: f64| {
        -elevation(
            line.point_at(2.0 * t / line.length())[0],
            line.point_at(2.0 * t / line.length())[1],
        )
    };
    let mut depth = z0;
    let mut moved = 0.0f64;
    for k in 0..1200 {
        let t = k as f64 * 0.1;
        for i in [&a, &b] {
            i.set_real(f.vr("depth"), depth);
            i.set_real(f.vr("altitude"), seafloor(t + 0.1) - depth);
            assert!(i.do_step(t, 0.1) <= WARNING, "{}", i.log_text());
        }
        let (za, zb) = (a.get_real(zg).1, b.get_real(zg).1);
        let (va, vb) = (a.get_real(vg).1, b.get_real(vg).1);
        assert_eq!(
            (za.to_bits(), va.to_bits()),
            (zb.to_bits(), vb.to_bits()),
            "t {t}: {za} {va} vs {zb} {vb}"
        );
        moved = moved.max((zb - z0).abs());
        depth = zb;
    }
    // The plan follows the map (the knoll and slope move it by metres), not a constant.
    assert!(moved > 5.0, "{moved}");
}

#[test]
fn step_zero_takes_the_cell_size() {
    let dir = tempfile::tempdir().unwrap();
    let grid = write_grid(dir.path());
    let f = Fmu::of_model::<planner::PlannerFmu>();
    let i = planner(
        &f,
        "p",
        &[
            ("prior_map_file", grid.to_str().unwrap()),
            ("prior_map_line", LINE),
        ],
        None,
        1900.0,
    );
    assert_eq!(i.init(), OK, "{}", i.log_text());
}

/// String parameters, prior_map_step, and a text the error must contain.
type Case<'a> = (&'a [(&'a str, &'a str)], Option<f64>, &'a str);

#[test]
fn grid_file_refusals_name_the_parameter() {
    let dir = tempfile::tempdir().unwrap();
    let grid = write_grid(dir.path());
    let g = grid.to_str().unwrap();
    let csv = dir.path().join("p.csv");
    std::fs::write(&csv, "x,depth\n0,2000\n10,2000\n").unwrap();
    let c = csv.to_str().unwrap();
    let f = Fmu::of_model::<planner::PlannerFmu>();
    let cases: [Case; 7] = [
        (
            &[
                ("prior_map_csv", c),
                ("prior_map_file", g),
                ("prior_map_line", LINE),
            ],
            None,
            "not both",
        ),
        (&[("prior_map_file", g)], None, "needs prior_map_line"),
        (
            &[("prior_map_file", g), ("prior_map_line", "0,0:10")],
            None,
            "X0,Y0:X1,Y1",
        ),
        (
            &[
                ("prior_map_file", g),
                ("prior_map_line", "200,300:3200,300"),
            ],
            None,
            "end",
        ),
        (
            &[
                ("prior_map_file", g),
                ("prior_map_line", LINE),
                ("prior_map_values", "depth"),
            ],
            None,
            "above the sea surface",
        ),
        (
            &[
                ("prior_map_file", g),
                ("prior_map_line", LINE),
                ("prior_map_values", "up"),
            ],
            None,
            "prior_map_values",
        ),
        (
            &[("prior_map_file", g), ("prior_map_line", LINE)],
            Some(-1.0),
            "prior_map_step",
        ),
    ];
    for (k, (strings, step, want)) in cases.into_iter().enumerate() {
        let i = planner(&f, &format!("p{k}"), strings, step, 1900.0);
        assert!(i.init() >= ERROR, "{want}");
        assert!(i.log_text().contains(want), "{want}: {}", i.log_text());
    }
}
