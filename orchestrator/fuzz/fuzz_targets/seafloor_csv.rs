//! The SensorSuite's seafloor CSV reader (`Profile::from_csv_str`) with numeric extremes
//! (see `fuzz/numbers.dict`). Invariants of a success: at least two points, all finite, x
//! strictly increasing, and the interpolated depth finite everywhere on the profile.
#![no_main]
use libfuzzer_sys::fuzz_target;
use drape_world::seafloor::Profile;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(p) = Profile::from_csv_str(text, std::path::Path::new("fuzz.csv")) else {
        return;
    };
    let (xs, ds) = (p.xs(), p.depths());
    assert!(xs.len() >= 2 && xs.len() == ds.len());
    assert!(xs.iter().chain(ds).all(|v| v.is_finite()));
    assert!(xs.windows(2).all(|w| w[0] < w[1]));
    let (lo, hi) = p.range();
    let mut probes = vec![lo, hi];
    for w in xs.windows(2) {
        probes.push(w[0] + 0.5 * (w[1] - w[0]));
        probes.push(w[0] + 0.25 * (w[1] - w[0]));
    }
    for x in probes {
        let d = p
            .depth_at(x)
            .unwrap_or_else(|e| panic!("depth_at({x}) inside the profile failed: {e}"));
        assert!(d.is_finite(), "depth_at({x}) = {d}");
    }
    assert!(p.depth_at(f64::NAN).is_err());
});
