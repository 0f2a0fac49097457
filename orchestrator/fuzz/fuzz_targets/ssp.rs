//! SSP 1.0 SystemStructure.ssd parser: any bytes give a system or a typed error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let base = std::path::Path::new("/nonexistent");
        let _ = drape::ssp::parse_ssd_text(&base.join("SystemStructure.ssd"), text, base);
    }
});
