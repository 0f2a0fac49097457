//! `--report DIR`: `report.md` and `report.html` (cases, verdicts, the comparison of every
//! case that did not pass, its plots), next to the worker CSVs (`cases/`) and the plots
//! (`plots/<case>/<column>.png`).

use std::path::Path;

use super::error::RegressError;
use super::outcome::{Outcome, Status};

fn rel(p: &Path, dir: &Path) -> String {
    p.strip_prefix(dir).unwrap_or(p).display().to_string()
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

pub fn markdown(o: &Outcome) -> String {
    let mut s = format!(
        "# Regression report: {}\n\n{}.\n\n{}| case | verdict | time [s] | summary |\n|---|---|---|---|\n",
        o.suite,
        o.tally(),
        o.interrupted.map_or(String::new(), |sig| format!(
            "**Interrupted by {sig}**: running workers were stopped, no further case was started; this is no verdict.\n\n"
        ))
    );
    for r in &o.results {
        s.push_str(&format!(
            "| {} | {} | {:.1} | {} |\n",
            md_cell(&r.name),
            r.status.label(),
            r.seconds,
            md_cell(&r.summary)
        ));
    }
    for r in o
        .results
        .iter()
        .filter(|r| !r.status.ok() || !r.warnings.is_empty())
    {
        s.push_str(&format!(
            "\n## {} ({})\n\n{}\n\n",
            r.name,
            r.status.label(),
            r.summary
        ));
        for w in &r.warnings {
            s.push_str(&format!("- warning: {w}\n"));
        }
        if !r.details.is_empty() {
            s.push_str(&format!("```\n{}\n```\n", r.details.trim_end()));
        }
        for p in &r.plots {
            let f = rel(p, &o.report_dir);
            s.push_str(&format!("\n![{f}]({f})\n"));
        }
    }
    s
}

pub fn html(o: &Outcome) -> String {
    let mut s = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>Regression report: {0}</title>\n<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #bbb;padding:4px 8px;text-align:left}}.ok{{color:#161}}.bad{{color:#b11;font-weight:bold}}pre{{background:#f4f4f4;padding:8px;overflow-x:auto}}img{{max-width:100%}}</style></head><body>\n<h1>Regression report: {0}</h1>\n<p>{1} cases: {2} passed, {3} failed, {4} errors, {5} changed FMU, {6} updated ({7:.1} s).</p>\n<table><tr><th>case</th><th>verdict</th><th>time [s]</th><th>summary</th></tr>\n",
        html_escape(&o.suite),
        o.results.len(),
        o.count(&Status::Pass),
        o.count(&Status::Fail),
        o.count(&Status::Error),
        o.count(&Status::Provenance),
        o.count(&Status::Updated),
        o.seconds
    );
    for r in &o.results {
        let class = if r.status.ok() { "ok" } else { "bad" };
        s.push_str(&format!(
            "<tr><td><a href=\"#{0}\">{0}</a></td><td class=\"{class}\">{1}</td><td>{2:.1}</td><td>{3}</td></tr>\n",
            html_escape(&r.name),
            r.status.label(),
            r.seconds,
            html_escape(&r.summary)
        ));
    }
    s.push_str("</table>\n");
    for r in o
        .results
        .iter()
        .filter(|r| !r.status.ok() || !r.warnings.is_empty())
    {
        s.push_str(&format!(
            "<h2 id=\"{0}\">{0} ({1})</h2>\n<p>{2}</p>\n",
            html_escape(&r.name),
            r.status.label(),
            html_escape(&r.summary)
        ));
        for w in &r.warnings {
            s.push_str(&format!("<p>warning: {}</p>\n", html_escape(w)));
        }
        if !r.details.is_empty() {
            s.push_str(&format!(
                "<pre>{}</pre>\n",
                html_escape(r.details.trim_end())
            ));
        }
        for p in &r.plots {
            let f = html_escape(&rel(p, &o.report_dir));
            s.push_str(&format!("<p><img src=\"{f}\" alt=\"{f}\"></p>\n"));
        }
    }
    s.push_str("</body></html>\n");
    s
}

/// Writes `report.md` and `report.html` into `dir` (each staged and renamed into place).
pub fn write(o: &Outcome, dir: &Path) -> Result<(), RegressError> {
    for (name, text) in [("report.md", markdown(o)), ("report.html", html(o))] {
        crate::output::write_atomic(&dir.join(name), text.as_bytes())?;
    }
    Ok(())
}
