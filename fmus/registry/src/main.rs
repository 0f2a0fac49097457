//! `drape-fmus`: what `cargo xtask` needs from the FMU crates' variable tables.
//!
//! * `drape-fmus list` — one line per FMU: `package lib_file crate_dir model_identifier`
//! * `drape-fmus xml DIR [--check]` — write `DIR/<Id>.xml` (FMI 2.0) and `DIR/fmi3/<Id>.xml`
//!   (FMI 3.0) from each table (with `--check`, only compare and exit 1 naming the files that
//!   drift)
//! * `drape-fmus generate DIR` — write `DIR/<Id>/modelDescription.xml`,
//!   `DIR/<Id>/documentation/index.html`, `DIR/fmi3/<Id>/modelDescription.xml` and
//!   `DIR/fmi3/<Id>/documentation/index.html` (what
//!   `cargo xtask fmus` packages)

use std::path::Path;
use std::process::ExitCode;

/// The committed model descriptions of one FMU: `(path under DIR, XML)` for FMI 2.0
/// (`<Id>.xml`) and FMI 3.0 (`fmi3/<Id>.xml`), both from the one table.
fn descriptions(f: &drape_fmus::FmuCrate) -> Result<[(String, String); 2], String> {
    let id = f.table.model_identifier;
    f.table.validate().map_err(|e| format!("{id}: {e}"))?;
    drape_export::xml3::check(f.table).map_err(|e| format!("{id}: {e}"))?;
    Ok([
        (
            format!("{id}.xml"),
            drape_export::xml::model_description(f.table),
        ),
        (
            format!("fmi3/{id}.xml"),
            drape_export::xml3::model_description(f.table),
        ),
    ])
}

fn xml(dir: &Path, check: bool) -> Result<(), String> {
    let fmi3 = dir.join("fmi3");
    std::fs::create_dir_all(&fmi3).map_err(|e| format!("{}: {e}", fmi3.display()))?;
    let mut drift = Vec::new();
    for f in drape_fmus::fmus() {
        for (rel, xml) in descriptions(&f)? {
            let path = dir.join(rel);
            let old = std::fs::read_to_string(&path).unwrap_or_default();
            if old != xml {
                if check {
                    drift.push(path.display().to_string());
                } else {
                    std::fs::write(&path, &xml).map_err(|e| format!("{}: {e}", path.display()))?;
                    eprintln!("drape-fmus: wrote {}", path.display());
                }
            }
        }
    }
    if drift.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "model descriptions differ from their variable tables (run `cargo xtask xml`): {}",
            drift.join(", ")
        ))
    }
}

fn generate(dir: &Path) -> Result<(), String> {
    for f in drape_fmus::fmus() {
        let id = f.table.model_identifier;
        let [(_, xml2), (_, xml3)] = descriptions(&f)?;
        let docs = dir.join(id).join("documentation");
        std::fs::create_dir_all(&docs).map_err(|e| format!("{}: {e}", docs.display()))?;
        let md = dir.join(id).join("modelDescription.xml");
        std::fs::write(&md, xml2).map_err(|e| format!("{}: {e}", md.display()))?;
        let md3_dir = dir.join("fmi3").join(id);
        std::fs::create_dir_all(&md3_dir).map_err(|e| format!("{}: {e}", md3_dir.display()))?;
        let md3 = md3_dir.join("modelDescription.xml");
        std::fs::write(&md3, xml3).map_err(|e| format!("{}: {e}", md3.display()))?;
        let html = docs.join("index.html");
        std::fs::write(&html, drape_export::docs::index_html(f.table))
            .map_err(|e| format!("{}: {e}", html.display()))?;
        let docs3 = md3_dir.join("documentation");
        std::fs::create_dir_all(&docs3).map_err(|e| format!("{}: {e}", docs3.display()))?;
        let html3 = docs3.join("index.html");
        let page3 = drape_export::docs::index_html_for(f.table, drape_export::docs::Standard::Fmi3);
        std::fs::write(&html3, page3).map_err(|e| format!("{}: {e}", html3.display()))?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let r = match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["list"] => {
            for f in drape_fmus::fmus() {
                println!(
                    "{} {} {} {}",
                    f.package, f.lib_file, f.dir, f.table.model_identifier
                );
            }
            Ok(())
        }
        ["xml", dir] => xml(Path::new(dir), false),
        ["xml", dir, "--check"] => xml(Path::new(dir), true),
        ["generate", dir] => generate(Path::new(dir)),
        _ => Err("usage: drape-fmus list | xml DIR [--check] | generate DIR".to_string()),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drape-fmus: error: {e}");
            ExitCode::FAILURE
        }
    }
}
