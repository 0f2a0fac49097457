//! Parameter files (`--set-file FILE`): one `component.variable=value` per line, the syntax
//! of `--set` (parsed by [`RunConfig::parse_set`]); blank lines and lines starting with `#`
//! are skipped. `drape fit-snr` writes such a file (`planner_snr.set`) for the Planner.
//! Files are read by [`output::read_user_file`](crate::output::read_user_file): a FIFO or
//! device is refused before it is opened, and a file over [`MAX_SET_FILE`] is refused.

use std::path::{Path, PathBuf};

use crate::output::{read_user_file, OutputError};
use crate::RunConfig;

/// Largest parameter file read: 1 MiB (some 20 000 lines; `drape fit-snr` writes five).
pub const MAX_SET_FILE: u64 = 1 << 20;

/// Why a parameter file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SetFileError {
    #[error("--set-file {0}")]
    Read(#[source] OutputError),
    #[error("--set-file {}: not UTF-8 text", path.display())]
    NotText { path: PathBuf },
    #[error("--set-file {}, line {line}: {text:?} is not component.variable=value", path.display())]
    Syntax {
        path: PathBuf,
        line: usize,
        text: String,
    },
}

/// The overrides of a parameter file's text, in order (`path` only names it in errors).
pub fn parse_set_text(path: &Path, text: &str) -> Result<Vec<(String, String)>, SetFileError> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (k, v) = RunConfig::parse_set(line).map_err(|_| SetFileError::Syntax {
            path: path.to_path_buf(),
            line: i + 1,
            text: raw.to_string(),
        })?;
        out.push((k, v.trim().to_string()));
    }
    Ok(out)
}

/// Read a parameter file.
pub fn read_set_file(path: &Path) -> Result<Vec<(String, String)>, SetFileError> {
    let bytes = read_user_file(path, MAX_SET_FILE, "a parameter file (--set-file)")
        .map_err(SetFileError::Read)?;
    let text = String::from_utf8(bytes).map_err(|_| SetFileError::NotText {
        path: path.to_path_buf(),
    })?;
    parse_set_text(path, &text)
}

/// The overrides of several files, in order (later lines win when applied).
pub fn read_set_files(paths: &[PathBuf]) -> Result<Vec<(String, String)>, SetFileError> {
    let mut out = Vec::new();
    for p in paths {
        out.extend(read_set_file(p)?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_blank_lines_and_values_are_read_in_order() {
        let t = "# fitted\n\nplanner.n_indep=4.7e-12\n  planner.n_path_coeff = 1e-9 \nsensors.scenario=a=b.toml\n";
        let v = parse_set_text(Path::new("f.set"), t).unwrap();
        assert_eq!(
            v,
            vec![
                ("planner.n_indep".into(), "4.7e-12".into()),
                ("planner.n_path_coeff".into(), "1e-9".into()),
                ("sensors.scenario".into(), "a=b.toml".into()),
            ]
        );
    }

    #[test]
    fn a_bad_line_is_named_by_file_and_line() {
        for (text, line) in [
            ("planner.n_indep=1\nn_path_coeff=2\n", 2),
            ("# c\n\nplanner.v_max 0.3\n", 3),
            ("=1\n", 1),
        ] {
            let e = parse_set_text(Path::new("dir/p.set"), text).unwrap_err();
            let msg = e.to_string();
            assert!(
                matches!(e, SetFileError::Syntax { line: l, .. } if l == line),
                "{msg}"
            );
            assert!(
                msg.contains("dir/p.set") && msg.contains(&format!("line {line}")),
                "{msg}"
            );
        }
    }

    #[test]
    fn a_missing_file_is_an_io_error_naming_it() {
        let e = read_set_file(Path::new("/nonexistent/x.set")).unwrap_err();
        assert!(matches!(e, SetFileError::Read(OutputError::Io { .. })));
        assert!(e.to_string().contains("/nonexistent/x.set"));
    }

    #[test]
    fn devices_oversize_and_binary_files_are_refused() {
        let e = read_set_file(Path::new("/dev/zero"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("/dev/zero: not a regular file but a character device"),
            "{e}"
        );
        let d = tempfile::tempdir().unwrap();
        let big = d.path().join("big.set");
        std::fs::write(&big, vec![b'#'; MAX_SET_FILE as usize + 1]).unwrap();
        let e = read_set_file(&big).unwrap_err().to_string();
        assert!(e.contains("more than the 1048576 bytes allowed"), "{e}");
        let bin = d.path().join("bin.set");
        std::fs::write(&bin, b"a.b=\xff\n").unwrap();
        let e = read_set_file(&bin).unwrap_err().to_string();
        assert!(e.contains("not UTF-8"), "{e}");
    }
}
