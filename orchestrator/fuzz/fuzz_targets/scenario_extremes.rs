//! World-description files (the SensorSuite's `scenario`) parsed and resolved (seafloor built, sources placed) with
//! numeric extremes (see `fuzz/numbers.dict`): 1e308, subnormals, NaN, inf, huge counts.
//! Invariants of a success: a finite seafloor profile with x strictly increasing, and every
//! source's geometry and density finite. CSV seafloors (a file path) are skipped, and
//! synthetic grids above 2^16 points (valid, but seconds per input) are not built.
#![no_main]
use libfuzzer_sys::fuzz_target;
use drape_world::description::{SeafloorSpec, WorldDescription};
use drape_world::rng::NoiseStream;
use drape_world::world::Source;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for name in ["scenario.toml", "scenario.json"] {
        let path = std::path::Path::new(name);
        let Ok(sc) = WorldDescription::parse(text, path) else {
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
        assert!(xs.len() >= 2);
        assert!(xs.iter().chain(ds).all(|v| v.is_finite()), "non-finite seafloor");
        assert!(xs.windows(2).all(|w| w[0] < w[1]));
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
                Source::Prism(p) => {
                    let mut v = p.x.to_vec();
                    v.extend(p.y);
                    v.extend(p.z);
                    v.push(p.density_contrast);
                    v
                }
            };
            assert!(v.iter().all(|x| x.is_finite()), "non-finite source {s:?}");
        }
    }
});
