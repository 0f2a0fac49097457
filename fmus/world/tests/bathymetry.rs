//! The bathymetry readers and line sampler on synthetic maps written here in each format:
//! a plane (bilinear is exact), a Gaussian seamount (against the analytic profile), nodata,
//! holes, a diagonal line, elevation vs depth, a tiled GeoTIFF, and each refusal.

use drape_world::bathymetry::{BathyError, BathymetryMap, Line, VerticalSense};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tiff::encoder::{colortype, TiffEncoder, TiffValue};
use tiff::tags::Tag;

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

/// Geo tags of a synthetic GeoTIFF.
#[derive(Default)]
struct Geo {
    /// PixelIsPoint (tie point on the first node) instead of PixelIsArea (on its cell corner).
    point: bool,
    /// GDAL_NODATA text.
    nodata: Option<&'static str>,
    /// A ModelTransformation instead of scale + tie point; `None` writes scale + tie point.
    matrix: Option<[f64; 16]>,
    /// Extra GeoKeys [key, 0, 1, value].
    keys: Vec<[u16; 4]>,
}

impl Synth {
    /// A GeoTIFF of `data` (rows north first) with the geo tags of `geo`.
    fn write_tif<C>(&self, path: &Path, data: &[C::Inner], geo: &Geo)
    where
        C: colortype::ColorType,
        [C::Inner]: TiffValue,
    {
        let file = std::fs::File::create(path).unwrap();
        let mut enc = TiffEncoder::new(file).unwrap();
        let mut img = enc.new_image::<C>(self.nx as u32, self.ny as u32).unwrap();
        img.rows_per_strip(4).unwrap(); // several strips
        let half = if geo.point { 0.0 } else { self.cell / 2.0 };
        let e = img.encoder();
        match geo.matrix {
            Some(m) => e.write_tag(Tag::ModelTransformationTag, &m[..]).unwrap(),
            None => {
                e.write_tag(Tag::ModelPixelScaleTag, &[self.cell, self.cell, 0.0][..])
                    .unwrap();
                let tie = [0.0, 0.0, 0.0, self.x0 - half, self.y_top + half, 0.0];
                e.write_tag(Tag::ModelTiepointTag, &tie[..]).unwrap();
            }
        }
        // GeoKeyDirectory: version 1.1.0; GTModelType projected, GTRasterType area or point.
        let mut keys: Vec<[u16; 4]> =
            vec![[1024, 0, 1, 1], [1025, 0, 1, if geo.point { 2 } else { 1 }]];
        keys.extend(&geo.keys);
        let mut dir = vec![1, 1, 0, keys.len() as u16];
        dir.extend(keys.iter().flatten());
        e.write_tag(Tag::GeoKeyDirectoryTag, &dir[..]).unwrap();
        if let Some(nd) = geo.nodata {
            e.write_tag(Tag::GdalNodata, nd).unwrap();
        }
        img.write_data(data).unwrap();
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

fn f64s(v: &[Option<f64>], nodata: f64) -> Vec<f64> {
    v.iter().map(|z| z.unwrap_or(nodata)).collect()
}

/// Samples `line` and checks every depth against `f` within `tol`; returns the largest error.
fn check_profile(
    map: &BathymetryMap,
    line: &Line,
    step: f64,
    f: impl Fn([f64; 2]) -> f64,
    tol: f64,
) -> f64 {
    let prof = map.sample_line(line, step).unwrap();
    assert_eq!(prof.distance.len(), prof.depth.len());
    let mut worst: f64 = 0.0;
    for (d, z) in prof.distance.iter().zip(&prof.depth) {
        let p = line.point_at(d / line.length());
        let err = (z - f(p)).abs();
        assert!(err <= tol, "{d} m: {z} vs {}", f(p));
        worst = worst.max(err);
    }
    worst
}

#[test]
fn tif_plane_is_exact_for_pixel_is_area_and_point() {
    let line: Line = "1010,3510:2980,4990".parse().unwrap();
    for point in [false, true] {
        let (_d, path) = tmp("slope.tif");
        let data = f64s(&SLOPE.values(|p| Some(plane(p))), 0.0);
        SLOPE.write_tif::<colortype::Gray64Float>(
            &path,
            &data,
            &Geo {
                point,
                ..Geo::default()
            },
        );
        let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
        let d = map.describe();
        assert!(
            d.contains(if point { "PixelIsPoint" } else { "PixelIsArea" }),
            "{d}"
        );
        assert!(d.contains("x 1000..3000 y 3500..5000"), "{d}");
        check_profile(&map, &line, 7.0, plane, 1e-9);
    }
}

#[test]
fn tif_model_transformation_and_i16_samples() {
    // An integer plane in i16, georeferenced by a ModelTransformation (PixelIsArea).
    let int_plane =
        |p: [f64; 2]| 1000.0 + 3.0 * (p[0] - 1000.0) / 50.0 - 2.0 * (5000.0 - p[1]) / 50.0;
    let data: Vec<i16> = SLOPE
        .values(|p| Some(int_plane(p)))
        .iter()
        .map(|z| z.unwrap() as i16)
        .collect();
    let c = SLOPE.cell;
    let m = [
        c,
        0.0,
        0.0,
        1000.0 - c / 2.0,
        0.0,
        -c,
        0.0,
        5000.0 + c / 2.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        1.0,
    ];
    let (_d, path) = tmp("int.tiff");
    SLOPE.write_tif::<colortype::GrayI16>(
        &path,
        &data,
        &Geo {
            matrix: Some(m),
            ..Geo::default()
        },
    );
    let map = BathymetryMap::load(&path, VerticalSense::Auto).unwrap();
    assert!(map.describe().contains("i16"), "{}", map.describe());
    check_profile(
        &map,
        &"1000,5000:3000,3500".parse().unwrap(),
        10.0,
        int_plane,
        1e-9,
    );
    // The same with a shear term is refused.
    let mut sheared = m;
    sheared[1] = 0.5;
    SLOPE.write_tif::<colortype::GrayI16>(
        &path,
        &data,
        &Geo {
            matrix: Some(sheared),
            ..Geo::default()
        },
    );
    let e = BathymetryMap::load(&path, VerticalSense::Auto).unwrap_err();
    assert!(e.to_string().contains("rotates or shears"), "{e}");
}

/// A Gaussian seamount: 2000 m deep plain, 500 m high, sigma 400 m, centred at (2000, 4200).
fn seamount(p: [f64; 2]) -> f64 {
    let r2 = (p[0] - 2000.0).powi(2) + (p[1] - 4200.0).powi(2);
    2000.0 - 500.0 * (-r2 / (2.0 * 400.0f64.powi(2))).exp()
}

#[test]
fn tif_seamount_matches_the_analytic_profile_within_the_bilinear_bound() {
    // Bilinear error <= h²/8 (max|f_xx| + max|f_yy|) = h²/4 · A/σ² for the Gaussian (A = 500 m,
    // σ = 400 m), plus f32 rounding (< 2e-4 m at 2000 m).
    let line: Line = "1050,3550:2950,4950".parse().unwrap();
    let mut worst = Vec::new();
    for cell in [25.0, 50.0] {
        let n = (2000.0 / cell) as usize + 1;
        let s = Synth {
            nx: n,
            ny: n,
            x0: 1000.0,
            y_top: 5000.0,
            cell,
        };
        let data: Vec<f32> = s
            .values(|p| Some(seamount(p)))
            .iter()
            .map(|z| z.unwrap() as f32)
            .collect();
        let (_d, path) = tmp("mount.tif");
        s.write_tif::<colortype::Gray32Float>(&path, &data, &Geo::default());
        let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
        let tol = cell * cell / 4.0 * 500.0 / 400.0f64.powi(2) + 2e-4;
        worst.push(check_profile(&map, &line, 5.0, seamount, tol));
    }
    // The error is the interpolation's, not zero: it grows with the cell.
    assert!(worst[0] > 1e-3 && worst[1] > 2.0 * worst[0], "{worst:?}");
}

#[test]
fn tif_gdal_nodata_and_nan_are_refused_where_crossed() {
    for (nodata, fill) in [(Some("-9999"), -9999.0f32), (None, f32::NAN)] {
        let values = SLOPE.values(|p| (p != [2000.0, 4000.0]).then(|| plane(p)));
        let data: Vec<f32> = values
            .iter()
            .map(|z| z.map_or(fill, |v| v as f32))
            .collect();
        let (_d, path) = tmp("nd.tif");
        SLOPE.write_tif::<colortype::Gray32Float>(
            &path,
            &data,
            &Geo {
                nodata,
                ..Geo::default()
            },
        );
        let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
        // A diagonal line through the nodata node: first refused sample inside its cells.
        let e = map
            .sample_line(&"1500,3500:2500,4500".parse().unwrap(), 10.0)
            .unwrap_err();
        let BathyError::NoData { distance, x, y, .. } = e else {
            panic!("{e}")
        };
        assert!(
            x > 1950.0 && x < 2000.0 && y > 3950.0 && y < 4000.0,
            "{x} {y}"
        );
        assert!(
            (distance - ((x - 1500.0) * 2f64.sqrt())).abs() < 1e-6,
            "{distance}"
        );
    }
}

#[test]
fn tif_refusals_name_the_problem() {
    let (_d, path) = tmp("bad.tif");
    let rgb = vec![1.0f32; SLOPE.nx * SLOPE.ny * 3];
    SLOPE.write_tif::<colortype::RGB32Float>(&path, &rgb, &Geo::default());
    let e = BathymetryMap::load(&path, VerticalSense::Depth).unwrap_err();
    assert!(e.to_string().contains("RGB"), "{e}");
    let bytes = vec![7u8; SLOPE.nx * SLOPE.ny];
    SLOPE.write_tif::<colortype::Gray8>(&path, &bytes, &Geo::default());
    let e = BathymetryMap::load(&path, VerticalSense::Depth).unwrap_err();
    assert!(e.to_string().contains("sample format u8"), "{e}");
    let data = vec![1.0f32; SLOPE.nx * SLOPE.ny];
    SLOPE.write_tif::<colortype::Gray32Float>(
        &path,
        &data,
        &Geo {
            keys: vec![[1024, 0, 1, 2]],
            ..Geo::default()
        },
    );
    let e = BathymetryMap::load(&path, VerticalSense::Depth).unwrap_err();
    assert!(e.to_string().contains("geographic"), "{e}");
    SLOPE.write_tif::<colortype::Gray32Float>(
        &path,
        &data,
        &Geo {
            nodata: Some("none"),
            ..Geo::default()
        },
    );
    let e = BathymetryMap::load(&path, VerticalSense::Depth).unwrap_err();
    assert!(e.to_string().contains("GDAL_NODATA"), "{e}");
    // Truncated: the header and tags survive, the strips do not.
    SLOPE.write_tif::<colortype::Gray32Float>(&path, &data, &Geo::default());
    let full = std::fs::read(&path).unwrap();
    for cut in [full.len() / 2, 10, 3] {
        std::fs::write(&path, &full[..cut]).unwrap();
        let e = BathymetryMap::load(&path, VerticalSense::Depth).unwrap_err();
        assert!(
            matches!(
                e,
                BathyError::Tiff { .. } | BathyError::Io { .. } | BathyError::Unsupported { .. }
            ),
            "{cut}: {e}"
        );
    }
}

#[test]
fn elevation_and_depth_senses() {
    let (_d, path) = tmp("elev.asc");
    SLOPE.write_asc(&path, &SLOPE.values(|p| Some(-plane(p))));
    let line: Line = "1100,3600:2900,4900".parse().unwrap();
    for sense in [VerticalSense::Auto, VerticalSense::Elevation] {
        let map = BathymetryMap::load(&path, sense).unwrap();
        assert!(
            map.describe().contains("elevations negated"),
            "{}",
            map.describe()
        );
        check_profile(&map, &line, 20.0, plane, 1e-9);
    }
    let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
    check_profile(&map, &line, 20.0, |p| -plane(p), 1e-9);
    // Mixed signs: Auto refuses, an explicit sense reads.
    SLOPE.write_asc(&path, &SLOPE.values(|p| Some(plane(p) - 2050.0)));
    let e = BathymetryMap::load(&path, VerticalSense::Auto).unwrap_err();
    assert!(matches!(e, BathyError::MixedSense { .. }), "{e}");
    BathymetryMap::load(&path, VerticalSense::Elevation).unwrap();
    // All nodata: refused whatever the sense.
    SLOPE.write_asc(&path, &SLOPE.values(|_| None));
    let e = BathymetryMap::load(&path, VerticalSense::Depth).unwrap_err();
    assert!(matches!(e, BathyError::NoValidDepth { .. }), "{e}");
}

#[test]
fn step_is_refused_outside_zero_to_length() {
    let (_d, path) = tmp("slope.asc");
    SLOPE.write_asc(&path, &SLOPE.values(|p| Some(plane(p))));
    let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
    let line: Line = "1100,4000:1400,4400".parse().unwrap(); // 500 m
    for step in [0.0, -1.0, 500.5, f64::NAN] {
        let e = map.sample_line(&line, step).unwrap_err();
        assert!(matches!(e, BathyError::BadStep { .. }), "{step}: {e}");
    }
    let e = map.sample_line(&line, 1e-6).unwrap_err();
    assert!(matches!(e, BathyError::TooManySamples { .. }), "{e}");
    let nan = Line {
        start: [f64::NAN, 4000.0],
        end: [1400.0, 4400.0],
    };
    assert!(matches!(
        map.sample_line(&nan, 10.0),
        Err(BathyError::BadLine { .. })
    ));
    let prof = map.sample_line(&line, 500.0).unwrap();
    assert_eq!(prof.distance, vec![0.0, 500.0]);
    let prof = map.sample_line(&line, 30.0).unwrap(); // 17 intervals of 29.41 m
    assert_eq!(prof.distance.len(), 18);
    assert!((prof.step - 500.0 / 17.0).abs() < 1e-12, "{}", prof.step);
}

#[test]
fn asc_malformed_headers_and_bodies_are_refused_naming_the_line() {
    let (_d, path) = tmp("bad.asc");
    let head = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 10\n";
    let cases = [
        (format!("{head}1 2 3\n4 5\n"), "truncated"),
        (format!("{head}1 2 3\n4 5 6 7\n"), "more than"),
        (format!("{head}1 2 x\n4 5 6\n"), "line 6"),
        (
            "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2 3\n4 5 6\n".to_string(),
            "no cellsize",
        ),
        (
            "ncols 3.5\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n".to_string(),
            "ncols 3.5",
        ),
        (
            "ncols 100000000\nnrows 100000000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n"
                .to_string(),
            "exceed the limit",
        ),
        (
            "ncols 1\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n2\n".to_string(),
            "2 x 2",
        ),
        (
            "ncols 3\nnrows 2\nxllcorner nan\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n".to_string(),
            "finite",
        ),
        (
            "ncols 3\nnrows 2\nxllcenter 0\nyllcorner 0\ncellsize 1\n1 2 3\n4 5 6\n".to_string(),
            "registration",
        ),
        (String::new(), "header needs"),
    ];
    for (text, want) in cases {
        std::fs::write(&path, &text).unwrap();
        let e = BathymetryMap::load(&path, VerticalSense::Depth).unwrap_err();
        assert!(e.to_string().contains(want), "{want}: {e}");
    }
    let e = BathymetryMap::load(Path::new("map.nc"), VerticalSense::Depth).unwrap_err();
    assert!(matches!(e, BathyError::UnknownFormat { .. }), "{e}");
    let e =
        BathymetryMap::load(Path::new("/nonexistent/map.asc"), VerticalSense::Depth).unwrap_err();
    assert!(matches!(e, BathyError::Io { .. }), "{e}");
}

#[test]
fn asc_centre_registration_puts_nodes_on_the_origin() {
    let (_d, path) = tmp("c.asc");
    // Nodes at x 0, 10, 20 and y 0, 10; values x + y.
    std::fs::write(
        &path,
        "ncols 3\nnrows 2\nxllcenter 0\nyllcenter 0\ncellsize 10\n10 20 30\n0 10 20\n",
    )
    .unwrap();
    let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
    check_profile(
        &map,
        &"0,0:20,10".parse().unwrap(),
        1.0,
        |p| p[0] + p[1],
        1e-12,
    );
}

/// A deterministic jitter in [-1, 1) (splitmix64 of `k`).
fn jitter(k: u64) -> f64 {
    let mut z = k.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Soundings on a `cell` lattice over x 1000..3000, y 3500..5000, jittered by up to
/// `jit`·cell, where `keep` says so; as `x,y,z` lines.
fn soundings(
    cell: f64,
    jit: f64,
    f: impl Fn([f64; 2]) -> f64,
    keep: impl Fn([f64; 2]) -> bool,
) -> String {
    let mut s = String::from("# synthetic soundings\nx,y,z\n");
    let (nx, ny) = ((2000.0 / cell) as u64 + 1, (1500.0 / cell) as u64 + 1);
    for j in 0..ny {
        for i in 0..nx {
            let k = j * nx + i;
            let p = [
                1000.0 + i as f64 * cell + jit * cell * jitter(2 * k),
                3500.0 + j as f64 * cell + jit * cell * jitter(2 * k + 1),
            ];
            if keep(p) {
                writeln!(s, "{},{},{}", p[0], p[1], f(p)).unwrap();
            }
        }
    }
    s
}

#[test]
fn xyz_on_a_lattice_is_a_grid_even_partly_filled() {
    let (_d, path) = tmp("grid.csv");
    std::fs::write(&path, soundings(50.0, 0.0, plane, |_| true)).unwrap();
    let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
    assert!(
        map.describe()
            .contains("regular lattice (1271 of 1271 nodes)"),
        "{}",
        map.describe()
    );
    assert_eq!(map.resolution(), 50.0);
    check_profile(
        &map,
        &"1010,3510:2980,4990".parse().unwrap(),
        7.0,
        plane,
        1e-9,
    );
    // Whitespace-separated, without the node at (2000, 4000): a grid with one nodata node.
    let text = soundings(50.0, 0.0, plane, |p| p != [2000.0, 4000.0]).replace(',', " ");
    let path = path.with_extension("xyz");
    std::fs::write(&path, text).unwrap();
    let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
    assert!(
        map.describe().contains("1270 of 1271 nodes"),
        "{}",
        map.describe()
    );
    let e = map
        .sample_line(&"1500,4000:2500,4000".parse().unwrap(), 10.0)
        .unwrap_err();
    assert!(
        matches!(e, BathyError::NoData { distance, .. } if distance == 460.0),
        "{e}"
    );
}

#[test]
fn xyz_scattered_plane_is_exact_and_seamount_within_the_linear_bound() {
    let (_d, path) = tmp("scatter.txt");
    std::fs::write(&path, soundings(25.0, 0.3, plane, |_| true)).unwrap();
    let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
    assert!(map.describe().contains("scattered"), "{}", map.describe());
    let s = map.resolution();
    assert!(s > 10.0 && s < 25.0, "{s}");
    let line: Line = "1100,3600:2900,4900".parse().unwrap();
    check_profile(&map, &line, 3.0, plane, 1e-9);
    // Linear interpolation on a triangle of diameter h errs by <= h²/2 · max|f''|, with h at
    // most the hole limit 3s and max|f''| = A/σ² for the Gaussian.
    let mut worst = Vec::new();
    for cell in [25.0, 50.0] {
        std::fs::write(&path, soundings(cell, 0.3, seamount, |_| true)).unwrap();
        let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
        let h = 3.0 * map.resolution();
        worst.push(check_profile(
            &map,
            &line,
            5.0,
            seamount,
            h * h / 2.0 * 500.0 / 400.0f64.powi(2),
        ));
    }
    assert!(worst[0] > 1e-3 && worst[1] > 2.0 * worst[0], "{worst:?}");
}

#[test]
fn xyz_holes_and_hull_are_refused() {
    let (_d, path) = tmp("hole.xyz");
    // A 60 m radius gap centred on the line 1000 m along it.
    let gap = |p: [f64; 2]| (p[0] - 2000.0).hypot(p[1] - 4200.0) > 60.0;
    std::fs::write(&path, soundings(25.0, 0.3, seamount, gap)).unwrap();
    let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
    // (Starting inside: the hull's edge triangles are slivers with long edges, holes too.)
    let line: Line = "1100,4200:2900,4200".parse().unwrap();
    // A step longer than the gap: the samples alone could step over it; the walk does not.
    for step in [5.0, 150.0] {
        let e = map.sample_line(&line, step).unwrap_err();
        let BathyError::Hole {
            distance,
            edge,
            limit,
            ..
        } = e
        else {
            panic!("{e}")
        };
        assert!(
            distance > 800.0 && distance < 845.0 && edge > limit,
            "{step}: {distance} {edge} {limit}"
        );
    }
    // A line beside the gap is fine.
    map.sample_line(&"1000,4400:2900,4400".parse().unwrap(), 5.0)
        .unwrap();
    // Outside the hull: the start, the end.
    let e = map
        .sample_line(&"900,4400:2900,4400".parse().unwrap(), 5.0)
        .unwrap_err();
    assert!(
        matches!(&e, BathyError::OutsideExtent { which, .. } if which == "start"),
        "{e}"
    );
    let e = map
        .sample_line(&"1100,4400:1100,5100".parse().unwrap(), 5.0)
        .unwrap_err();
    assert!(
        matches!(&e, BathyError::OutsideExtent { which, .. } if which == "end"),
        "{e}"
    );
    assert!(e.to_string().contains("convex hull"), "{e}");
}

#[test]
fn xyz_malformed_files_are_refused_naming_the_line() {
    let (_d, path) = tmp("bad.xyz");
    let cases = [
        ("x y z\n0 0 1\n1 0 1\nnan 1 1\n", "line 4"),
        ("0 0 1\n1 0 1\n0 1 1\n1 1\n", "line 4"),
        ("0 0 1\n1 0 1\nx y z\n", "line 3"),
        ("0 0 1\n1 0 1\n2 0 1\n", "span no area"),
        ("0 0 1\n1 0 1\n0.5 3 1\n1 0 2\n", "lines 2 and 4"),
        ("# only a comment\n", "span no area"),
        ("0 0 nan\n1 0 nan\n0 1 nan\n1 1 nan\n", "no valid depth"),
    ];
    for (text, want) in cases {
        std::fs::write(&path, text).unwrap();
        let e = BathymetryMap::load(&path, VerticalSense::Depth).unwrap_err();
        assert!(e.to_string().contains(want), "{want}: {e}");
    }
    // Comments, blank lines and a header are fine.
    std::fs::write(
        &path,
        "# a\neasting northing depth\n\n0 0 1 # first\n10 0 2\n3 10 3\n",
    )
    .unwrap();
    let map = BathymetryMap::load(&path, VerticalSense::Depth).unwrap();
    let prof = map.sample_line(&"1,1:5,3".parse().unwrap(), 1.0).unwrap();
    // The plane through the three: z = 1 + x/10 + (2 - 0.3)·y/10 ... checked at both ends.
    let z = |x: f64, y: f64| 1.0 + 0.1 * x + 0.17 * y;
    assert!(
        (prof.depth[0] - z(1.0, 1.0)).abs() < 1e-12,
        "{:?}",
        prof.depth
    );
    assert!(
        (prof.depth.last().unwrap() - z(5.0, 3.0)).abs() < 1e-12,
        "{:?}",
        prof.depth
    );
}

/// A tiled, single-band f32 GeoTIFF (16 × 16 tiles, little-endian, uncompressed), written by
/// hand: the `tiff` encoder writes strips only, and GDAL's default for large grids (and every
/// Cloud-Optimised GeoTIFF) is tiles. The padding of the edge tiles holds `pad`, which a
/// reader must crop away.
fn write_tiled_tif(s: &Synth, path: &Path, data: &[f32], pad: f32) {
    const T: usize = 16;
    let (tx, ty) = (s.nx.div_ceil(T), s.ny.div_ceil(T));
    let tiles = tx * ty;
    let half = s.cell / 2.0;
    let scale = [s.cell, s.cell, 0.0];
    let tie = [0.0, 0.0, 0.0, s.x0 - half, s.y_top + half, 0.0];
    let keys: [u16; 12] = [1, 1, 0, 2, 1024, 0, 1, 1, 1025, 0, 1, 1];
    let n_entries = 15u16;
    let ifd_len = 2 + 12 * n_entries as usize + 4;
    let offsets_at = 8 + ifd_len;
    let counts_at = offsets_at + 4 * tiles;
    let scale_at = counts_at + 4 * tiles;
    let tie_at = scale_at + 24;
    let keys_at = tie_at + 48;
    let data_at = keys_at + 24;
    let tile_bytes = T * T * 4;
    let mut b: Vec<u8> = b"II*\0".to_vec();
    b.extend(8u32.to_le_bytes());
    b.extend(n_entries.to_le_bytes());
    // (tag, type, count, value or offset): SHORT = 3, LONG = 4, DOUBLE = 12.
    let short = |v: u16| u32::from(v);
    let entries: [(u16, u16, u32, u32); 15] = [
        (256, 4, 1, s.nx as u32),
        (257, 4, 1, s.ny as u32),
        (258, 3, 1, short(32)),
        (259, 3, 1, short(1)),
        (262, 3, 1, short(1)),
        (277, 3, 1, short(1)),
        (284, 3, 1, short(1)),
        (322, 3, 1, short(T as u16)),
        (323, 3, 1, short(T as u16)),
        (324, 4, tiles as u32, offsets_at as u32),
        (325, 4, tiles as u32, counts_at as u32),
        (339, 3, 1, short(3)),
        (33550, 12, 3, scale_at as u32),
        (33922, 12, 6, tie_at as u32),
        (34735, 3, 12, keys_at as u32),
    ];
    for (tag, ty, count, value) in entries {
        b.extend(tag.to_le_bytes());
        b.extend(ty.to_le_bytes());
        b.extend(count.to_le_bytes());
        b.extend(value.to_le_bytes());
    }
    b.extend(0u32.to_le_bytes());
    for k in 0..tiles {
        b.extend(((data_at + k * tile_bytes) as u32).to_le_bytes());
    }
    for _ in 0..tiles {
        b.extend((tile_bytes as u32).to_le_bytes());
    }
    scale
        .iter()
        .chain(&tie)
        .for_each(|v| b.extend(v.to_le_bytes()));
    keys.iter().for_each(|v| b.extend(v.to_le_bytes()));
    assert_eq!(b.len(), data_at);
    for trow in 0..ty {
        for tcol in 0..tx {
            for r in 0..T {
                for c in 0..T {
                    let (row, col) = (trow * T + r, tcol * T + c);
                    let v = if row < s.ny && col < s.nx {
                        data[row * s.nx + col]
                    } else {
                        pad
                    };
                    b.extend(v.to_le_bytes());
                }
            }
        }
    }
    std::fs::write(path, b).unwrap();
}

#[test]
fn tif_tiled_grid_reads_as_its_stripped_twin_with_the_edge_tiles_cropped() {
    // 41 × 31 nodes in 16 × 16 tiles: 3 × 2 tiles, the last column and row of tiles mostly
    // padding. The padding is a huge depth, so a reader that did not crop would show it.
    let data: Vec<f32> = SLOPE
        .values(|p| Some(plane(p)))
        .iter()
        .map(|v| v.unwrap_or(0.0) as f32)
        .collect();
    let (_d, tiled) = tmp("tiled.tif");
    write_tiled_tif(&SLOPE, &tiled, &data, 9.0e6);
    let (_e, stripped) = tmp("stripped.tif");
    SLOPE.write_tif::<colortype::Gray32Float>(&stripped, &data, &Geo::default());
    let a = BathymetryMap::load(&tiled, VerticalSense::Depth).unwrap();
    let b = BathymetryMap::load(&stripped, VerticalSense::Depth).unwrap();
    assert!(a.describe().contains("tiled"), "{}", a.describe());
    assert!(a.describe().contains("41 x 31 nodes"), "{}", a.describe());
    assert!(
        a.describe().contains("x 1000..3000 y 3500..5000"),
        "{}",
        a.describe()
    );
    // Corner to corner through the last tile column and row.
    let line: Line = "1000,3500:3000,5000".parse().unwrap();
    let (pa, pb) = (
        a.sample_line(&line, 5.0).unwrap(),
        b.sample_line(&line, 5.0).unwrap(),
    );
    assert_eq!(pa.depth, pb.depth);
    // f32 samples of ~2000 m: bilinear of the plane within their rounding.
    check_profile(&a, &line, 5.0, plane, 1e-3);
}
