//! The JUnit XML report (the common subset Jenkins, GitLab and GitHub test reporters read):
//! one `<testsuite>`, one `<testcase>` per case; a regression or a changed FMU is a
//! `<failure>`, a worker that did not produce results an `<error>`; the comparison table
//! goes to `<system-out>`.

use std::path::Path;

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
use quick_xml::Writer;

use super::error::RegressError;
use super::outcome::{Outcome, Status};

/// XML 1.0 allows only `#x9 | #xA | #xD | [#x20-#xD7FF] | [#xE000-#xFFFD] |
/// [#x10000-#x10FFFF]`, even escaped: anything else (C0 controls but tab and newline,
/// U+FFFE, U+FFFF) becomes U+FFFD, and so do the C1 controls (allowed but invisible);
/// carriage returns are dropped.
pub fn clean(s: &str) -> String {
    s.chars()
        .filter_map(|c| match c {
            '\t' | '\n' => Some(c),
            '\r' => None,
            '\u{FFFE}' | '\u{FFFF}' => Some('\u{FFFD}'),
            c if c.is_control() => Some('\u{FFFD}'),
            c => Some(c),
        })
        .collect()
}

fn xml(o: &Outcome) -> std::io::Result<Vec<u8>> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let n = o.results.len().to_string();
    let failures = (o.count(&Status::Fail) + o.count(&Status::Provenance)).to_string();
    let errors = o.count(&Status::Error).to_string();
    let time = format!("{:.3}", o.seconds);
    let name = clean(&o.suite);
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let attrs = [
        ("name", name.as_str()),
        ("tests", n.as_str()),
        ("failures", failures.as_str()),
        ("errors", errors.as_str()),
        ("time", time.as_str()),
    ];
    w.write_event(Event::Start(
        BytesStart::new("testsuites").with_attributes(attrs),
    ))?;
    let attrs = [
        ("name", name.as_str()),
        ("tests", n.as_str()),
        ("failures", failures.as_str()),
        ("errors", errors.as_str()),
        ("skipped", "0"),
        ("time", time.as_str()),
    ];
    w.write_event(Event::Start(
        BytesStart::new("testsuite").with_attributes(attrs),
    ))?;
    let classname = format!("regress.{name}");
    for r in &o.results {
        let t = format!("{:.3}", r.seconds);
        let case = clean(&r.name);
        let attrs = [
            ("name", case.as_str()),
            ("classname", classname.as_str()),
            ("time", t.as_str()),
        ];
        w.write_event(Event::Start(
            BytesStart::new("testcase").with_attributes(attrs),
        ))?;
        let tag = match r.status {
            Status::Fail => Some(("failure", "regression")),
            Status::Provenance => Some(("failure", "changed-fmu")),
            Status::Error => Some(("error", "run-error")),
            Status::Pass | Status::Updated => None,
        };
        if let Some((tag, ty)) = tag {
            let msg = clean(&r.summary);
            let attrs = [("message", msg.as_str()), ("type", ty)];
            w.write_event(Event::Start(BytesStart::new(tag).with_attributes(attrs)))?;
            w.write_event(Event::Text(BytesText::new(&clean(&r.details))))?;
            w.write_event(Event::End(BytesEnd::new(tag)))?;
        }
        let mut out = clean(&r.summary);
        if r.status.ok() && !r.details.is_empty() {
            out = format!("{out}\n{}", clean(&r.details));
        } else if let Some(c) = r.comparison.as_ref().filter(|_| r.status.ok()) {
            out = format!("{out}\n{}", clean(&crate::compare::render(c)));
        }
        for wmsg in &r.warnings {
            out.push_str(&format!("\nwarning: {}", clean(wmsg)));
        }
        w.write_event(Event::Start(BytesStart::new("system-out")))?;
        w.write_event(Event::Text(BytesText::new(&out)))?;
        w.write_event(Event::End(BytesEnd::new("system-out")))?;
        w.write_event(Event::End(BytesEnd::new("testcase")))?;
    }
    w.write_event(Event::End(BytesEnd::new("testsuite")))?;
    w.write_event(Event::End(BytesEnd::new("testsuites")))?;
    let mut v = w.into_inner();
    v.push(b'\n');
    Ok(v)
}

/// Writes the report to `path` (staged and renamed into place).
pub fn write(o: &Outcome, path: &Path) -> Result<(), RegressError> {
    let io = |source| RegressError::Io {
        path: path.to_path_buf(),
        source,
    };
    let bytes = xml(o).map_err(io)?;
    if let Some(p) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(p).map_err(io)?;
    }
    crate::output::write_atomic(path, &bytes)?;
    Ok(())
}
