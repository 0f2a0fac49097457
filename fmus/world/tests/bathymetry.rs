//! The bathymetry readers and line sampler on synthetic maps written here in each format:
//! a plane (bilinear is exact), a Gaussian seamount (against the analytic profile), nodata,
//! holes, a diagonal line, elevation vs depth, and each refusal.

use drape_world::bathymetry::{BathyError, BathymetryMap, Line, VerticalSense};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A synthetic grid: node (col, row) at (x0 + col·cell, y_top − row·cell), rows north first.
struct Synth {
    nx: usize,
    ny: usize,
    x0: f64,
    y_top: f64,
    cell: f64,
}

impl Synth {
    fn node(&self, col: usize, row: usize) -> [f64; 2] {
        [
            self.x0 + col as f64 * self.cell,
            self.y_top - row as f64 * self.cell,
        ]
    }

    /// Node values, rows north first; `None` is nodata.
    fn values(&self, f: impl Fn([f64; 2]) -> Option<f64>) -> Vec<Option<f64>> {
        let mut v = Vec::new();
        for row in 0..self.ny {
            for col in 0..self.nx {
                v.push(f(self.node(col, row)));
            }
        }
        v
    }

    /// An ESRI ASCII grid, corner-registered (the corner half a cell out from the nodes).
    fn write_asc(&self, path: &Path, values: &[Option<f64>]) {
        let mut s = String::new();
        let y_bottom = self.y_top - (self.ny - 1) as f64 * self.cell;
        writeln!(s, "ncols {}\nnrows {}", self.nx, self.ny).unwrap();
        writeln!(
            s,
            "xllcorner {}\nyllcorner {}",
            self.x0 - self.cell / 2.0,
            y_bottom - self.cell / 2.0
        )
        .unwrap();
        writeln!(s, "cellsize {}\nNODATA_value -9999", self.cell).unwrap();
        for row in values.chunks(self.nx) {
            let toks: Vec<String> = row
                .iter()
                .map(|v| v.map_or("-9999".into(), |z| format!("{z}")))
                .collect();
            writeln!(s, "{}", toks.join(" ")).unwrap();
        }
        std::fs::write(path, s).unwrap();
    }
}

fn plane(p: [f64; 2]) -> f64 {
    2000.0 + 0.05 * p[0] - 0.02 * p[1]
}

const SLOPE: Synth = Synth {
    nx: 41,
    ny: 31,
    x0: 1000.0,
    y_top: 5000.0,
    cell: 50.0,
};

fn tmp(name: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    (dir, path)
}

#[test]
fn asc_plane_is_exact_along_a_diagonal_line() {
    let (_d, path) = tmp("slope.asc");
    SLOPE.write_asc(&path, &SLOPE.values(|p| Some(plane(p))));
    let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
    assert_eq!(map.resolution(), 50.0);
    let line: Line = "1010,3510:2980,4990".parse().unwrap();
    let prof = map.sample_line(&line, 7.0).unwrap();
    assert_eq!(prof.distance[0], 0.0);
    assert_eq!(*prof.distance.last().unwrap(), line.length());
    assert!(prof.step <= 7.0 && prof.step > 6.9, "{}", prof.step);
    for (d, z) in prof.distance.iter().zip(&prof.depth) {
        let p = line.point_at(d / line.length());
        assert!((z - plane(p)).abs() < 1e-9, "{d}: {z} vs {}", plane(p));
    }
}

#[test]
fn asc_nodata_is_refused_naming_where() {
    let (_d, path) = tmp("holes.asc");
    // One nodata node at (1500, 4000).
    SLOPE.write_asc(
        &path,
        &SLOPE.values(|p| (p != [1500.0, 4000.0]).then(|| plane(p))),
    );
    let map = BathymetryMap::load(&path, VerticalSense::Auto).unwrap();
    assert!(map.describe().contains("1 nodata"), "{}", map.describe());
    // A line along y = 4020 passes within a cell of the node: refused at x > 1450.
    let e = map
        .sample_line(&"1100,4020:2000,4020".parse().unwrap(), 10.0)
        .unwrap_err();
    match &e {
        BathyError::NoData { distance, x, .. } => {
            assert!(*distance == 360.0 && *x == 1460.0, "{e}")
        }
        _ => panic!("{e}"),
    }
    assert!(e.to_string().contains("360 m along it"), "{e}");
    // A line two cells away is fine.
    map.sample_line(&"1100,4110:2000,4110".parse().unwrap(), 10.0)
        .unwrap();
}

#[test]
fn asc_line_outside_is_refused_naming_the_end() {
    let (_d, path) = tmp("slope.asc");
    SLOPE.write_asc(&path, &SLOPE.values(|p| Some(plane(p))));
    let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
    let e = map
        .sample_line(&"1100,4000:3100,4000".parse().unwrap(), 10.0)
        .unwrap_err();
    assert!(
        matches!(&e, BathyError::OutsideExtent { which, .. } if which == "end"),
        "{e}"
    );
    let e = map
        .sample_line(&"990,4000:2000,4000".parse().unwrap(), 10.0)
        .unwrap_err();
    assert!(
        matches!(&e, BathyError::OutsideExtent { which, .. } if which == "start"),
        "{e}"
    );
    assert!(e.to_string().contains("x 1000..3000"), "{e}");
}
