//! How results are written as text: reals exact and short, CSV fields quoted when needed.
//! Used by the observers, the slave values' `Display` and the survey's files.

/// Formats reals for result files: the shorter of Rust's shortest round-trip decimal
/// (`1000.5`, `-0`) and its shortest round-trip exponent form (`1e300`, `2.2e-308`), the
/// decimal on a tie. Both parse back to the same bits, and a subnormal stays ~10 characters
/// instead of the 300+ digits of the plain decimal. Holds two scratch buffers so the hot
/// path does not allocate.
#[derive(Debug, Default)]
pub struct RealFormat {
    plain: String,
    exp: String,
}

impl RealFormat {
    pub fn format(&mut self, x: f64) -> &str {
        use std::fmt::Write as _;
        self.plain.clear();
        self.exp.clear();
        // Writing to a String cannot fail.
        let _ = write!(self.plain, "{x}");
        let _ = write!(self.exp, "{x:e}");
        if self.exp.len() < self.plain.len() {
            &self.exp
        } else {
            &self.plain
        }
    }
}

/// [`RealFormat::format`] as a new String (outside hot paths).
pub fn fmt_real(x: f64) -> String {
    RealFormat::default().format(x).to_owned()
}

/// One CSV field as RFC 4180 wants it: quoted (inner quotes doubled) when it holds a comma,
/// a quote or a line break, else as it is.
pub fn csv_field(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"")).into()
    } else {
        s.into()
    }
}
