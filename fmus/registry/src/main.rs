//! `drape-fmus`: what `cargo xtask` needs from the FMU crates' variable tables.
//!
//! * `drape-fmus list` — one line per FMU: `package lib_file crate_dir model_identifier`
//! * `drape-fmus xml DIR [--check]` — write `DIR/<Id>.xml` from each table (with `--check`,
//!   only compare and exit 1 naming the files that drift)
//! * `drape-fmus generate DIR` — write `DIR/<Id>/modelDescription.xml` and
//!   `DIR/<Id>/documentation/index.html` (what `cargo xtask fmus` packages)

use std::path::Path;
use std::process::ExitCode;

fn xml(dir: &Path, check: bool) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut drift = Vec::new();
    for f in drape_fmus::fmus() {
        let id = f.table.model_identifier;
        f.table.validate().map_err(|e| format!("{id}: {e}"))?;
        let path = dir.join(format!("{id}.xml"));
        let xml = drape_export::xml::model_description(f.table);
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
        f.table.validate().map_err(|e| format!("{id}: {e}"))?;
        let docs = dir.join(id).join("documentation");
        std::fs::create_dir_all(&docs).map_err(|e| format!("{}: {e}", docs.display()))?;
        let md = dir.join(id).join("modelDescription.xml");
        std::fs::write(&md, drape_export::xml::model_description(f.table))
            .map_err(|e| format!("{}: {e}", md.display()))?;
        let html = docs.join("index.html");
        std::fs::write(&html, drape_export::docs::index_html(f.table))
            .map_err(|e| format!("{}: {e}", html.display()))?;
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
