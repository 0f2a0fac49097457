//! `drape plan`'s printers: each turns one [`super::LinePlan`] into files.
//!
//! * [`mod@csv`] writes trajectory.csv (with its provenance header), pareto.csv and check.csv.
//! * [`markdown`] writes plan.md.
//! * [`figure`] draws plan.png and pareto.png (through the survey's `plot` helpers).

pub mod csv;
pub mod figure;
pub mod markdown;

use std::path::{Path, PathBuf};

use super::{LinePlan, PlanError, Provenance};

/// Write every output of `plan` into `dir` (created); returns the files written.
pub fn write_all(
    plan: &LinePlan,
    prov: &Provenance,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlanError> {
    crate::survey::files::create_dir(dir)?;
    let mut out = vec![
        csv::trajectory(plan, prov, &dir.join("trajectory.csv"))?,
        markdown::write(plan, prov, &dir.join("plan.md"))?,
        figure::plan(plan, &dir.join("plan.png"))?,
    ];
    if !plan.sweep.is_empty() {
        out.push(csv::pareto(plan, prov, &dir.join("pareto.csv"))?);
        out.push(figure::pareto(plan, &dir.join("pareto.png"))?);
    }
    if plan.check.is_some() {
        out.push(csv::check(plan, prov, &dir.join("check.csv"))?);
    }
    Ok(out)
}
