//! Replays the committed corpora of the parser fuzz targets (orchestrator/fuzz) so CI keeps
//! every input the fuzzers found interesting: each must parse or fail with an error, never panic,
//! and what parses keeps the invariant its target asserts (rectangular, finite values).

use std::path::{Path, PathBuf};

fn corpus(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| e.path())
        .collect();
    v.sort();
    assert!(!v.is_empty(), "empty corpus {}", dir.display());
    v
}

fn texts(target: &str) -> impl Iterator<Item = (PathBuf, String)> {
    corpus(target).into_iter().filter_map(|p| {
        let bytes = std::fs::read(&p).ok()?;
        String::from_utf8(bytes).ok().map(|t| (p, t))
    })
}

#[test]
fn model_description_corpus() {
    let mut parsed = 0;
    for (_, t) in texts("model_description") {
        if drape::fmu::parse_model_description(&t).is_ok() {
            parsed += 1;
        }
    }
    assert!(parsed >= 5, "the seeds (our own XMLs) parse: {parsed}");
}

#[test]
fn ssp_corpus() {
    let base = Path::new("/nonexistent");
    let path = base.join("SystemStructure.ssd");
    let (mut parsed, mut refused) = (0, 0);
    for (p, t) in texts("ssp") {
        match drape::ssp::parse_ssd_text(&path, &t, base) {
            // Every refusal names the file it refuses.
            Err(e) => {
                refused += 1;
                let msg = e.to_string();
                assert!(
                    msg.starts_with(&path.display().to_string()),
                    "{}: {msg}",
                    p.display()
                );
            }
            // What parses has finite times and step sizes where it gives them (a zero or
            // negative step parses and is refused by the master's options check).
            Ok(sys) => {
                parsed += 1;
                let mut times = [sys.start_time, sys.stop_time].into_iter().flatten();
                assert!(times.all(f64::is_finite), "{}", p.display());
                let steps = sys.components.iter().filter_map(|c| c.step_size_hint);
                let mut steps = steps.chain(sys.base_step);
                assert!(steps.all(f64::is_finite), "{}", p.display());
            }
        }
    }
    assert!(
        parsed >= 1 && refused >= 1,
        "parsed {parsed}, refused {refused}"
    );
}

#[test]
fn scenario_corpus() {
    for (_, t) in texts("scenario") {
        for name in ["scenario.toml", "scenario.json"] {
            let _ = drape_world::description::WorldDescription::parse(&t, Path::new(name));
        }
    }
}

/// Every corpus file as bytes (the CSV targets take any bytes).
fn bytes(target: &str) -> impl Iterator<Item = (PathBuf, Vec<u8>)> {
    corpus(target)
        .into_iter()
        .filter_map(|p| std::fs::read(&p).ok().map(|b| (p, b)))
}

#[test]
fn reduce_csv_corpus() {
    use drape::reduce::{read_csv_from, recorded_parameters_from, ColumnNames};
    let names = ColumnNames::default();
    let mut read = 0;
    for (p, b) in bytes("reduce_csv") {
        for need_attitude in [false, true] {
            if let Ok(c) = read_csv_from(b.as_slice(), &p, &names, need_attitude) {
                read += 1;
                let n = c.time.len();
                let mut cols: Vec<&[f64]> = vec![&c.time, &c.gravimeter, &c.depth];
                if let Some(a) = &c.attitude {
                    cols.extend(a.iter().map(|v| v.as_slice()));
                }
                for v in [&c.gravimeter_time, &c.true_anomaly, &c.x]
                    .into_iter()
                    .flatten()
                {
                    cols.push(v);
                }
                for col in cols {
                    assert_eq!(col.len(), n, "{}", p.display());
                    assert!(col.iter().all(|v| v.is_finite()), "{}", p.display());
                }
            }
        }
        if let Ok(r) = recorded_parameters_from(b.as_slice(), &p) {
            for v in [
                r.lever_x,
                r.lever_y,
                r.lever_z,
                r.free_water_gradient,
                r.reference_depth,
                r.speed,
            ]
            .into_iter()
            .flatten()
            {
                assert!(v.is_finite(), "{}: {v}", p.display());
            }
        }
    }
    assert!(read >= 1, "the seed (a drape run CSV) is read");
}

#[test]
fn seafloor_csv_corpus() {
    use drape_world::seafloor::Profile;
    let mut read = 0;
    for (p, t) in texts("seafloor_csv") {
        let Ok(prof) = Profile::from_csv_str(&t, &p) else {
            continue;
        };
        read += 1;
        let (xs, ds) = (prof.xs(), prof.depths());
        assert!(
            xs.iter().chain(ds).all(|v| v.is_finite()),
            "{}",
            p.display()
        );
        assert!(xs.windows(2).all(|w| w[0] < w[1]), "{}", p.display());
        for w in xs.windows(2) {
            for x in [w[0], w[0] + 0.5 * (w[1] - w[0]), w[1]] {
                let d = prof.depth_at(x).unwrap();
                assert!(d.is_finite(), "{}: depth_at({x}) = {d}", p.display());
            }
        }
    }
    assert!(read >= 1, "the seed (the example profile) is read");
}

#[test]
fn scenario_extremes_corpus() {
    use drape_world::description::{SeafloorSpec, WorldDescription};
    use drape_world::rng::NoiseStream;
    use drape_world::world::Source;
    for (p, t) in texts("scenario_extremes") {
        for name in ["scenario.toml", "scenario.json"] {
            let path = Path::new(name);
            let Ok(sc) = WorldDescription::parse(&t, path) else {
                continue;
            };
            match &sc.seafloor {
                SeafloorSpec::Csv { .. } => continue,
                SeafloorSpec::Synthetic {
                    x_min,
                    x_max,
                    dx,
                    length,
                    ..
                } => {
                    let points = (x_max - x_min) / dx + 10.0 * length / dx;
                    if points.is_finite() && points > 65536.0 {
                        continue;
                    }
                }
                SeafloorSpec::Flat { .. } => {}
            }
            let mut stream = NoiseStream::new(1, "seafloor");
            let Ok(r) = sc.resolve(path, None, &mut stream, 0.0) else {
                continue;
            };
            let (xs, ds) = (r.seafloor.xs(), r.seafloor.depths());
            assert!(
                xs.iter().chain(ds).all(|v| v.is_finite()),
                "{}",
                p.display()
            );
            for s in &r.sources {
                let v: Vec<f64> = match s {
                    Source::Sphere(s) => {
                        let mut v = s.centre.to_vec();
                        v.extend([s.radius, s.density_contrast]);
                        v
                    }
                    Source::Cylinder(c) => {
                        let mut v = vec![c.x, c.y, c.radius, c.top, c.density_contrast];
                        v.extend(c.bottom);
                        v
                    }
                    Source::Prism(b) => {
                        let mut v = b.x.to_vec();
                        v.extend(b.y);
                        v.extend(b.z);
                        v.push(b.density_contrast);
                        v
                    }
                };
                assert!(v.iter().all(|x| x.is_finite()), "{}: {s:?}", p.display());
            }
        }
    }
}
