//! World-description files (the SensorSuite's `scenario`, TOML/JSON): any bytes give a scenario or an error naming the field.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        for name in ["scenario.toml", "scenario.json"] {
            let _ = drape_world::description::WorldDescription::parse(text, std::path::Path::new(name));
        }
    }
});
