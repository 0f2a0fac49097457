//! Output files that never lie and never destroy an earlier result, and runs that end cleanly
//! on a signal.
//!
//! * [`Staged`]: a file is written under a hidden temporary name beside its destination and
//!   renamed over it only when complete, so a crash, `kill -9` or full disk leaves any earlier
//!   file at the destination intact. A run that fails keeps what it wrote as
//!   `<destination>.partial`, cut back to its last complete line and ending with a
//!   `# status:` line that is true ([`Staged::keep_partial`]).
//! * [`Interrupt`]: SIGINT, SIGTERM and SIGHUP set a flag; as an [`Observer`] it stops the run
//!   at the next step boundary, so the CSV gets its status line and temporary directories are
//!   removed as the program unwinds normally. A second signal of the same kind kills at once.
//! * [`write_atomic`], [`read_bounded`]: whole files, written staged, read with a size cap.
//! * [`read_user_file`]: the one reader of files a user names (`--set-file`, a bare
//!   modelDescription): a FIFO, device, socket or directory is refused before it is opened,
//!   and so is a file over the cap.

pub use crate::format::csv_field;
use crate::observer::{Column, Observer, ObserverError, Outcome, Sample};
use std::fs::File;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}: not a regular file (outputs are written beside the destination and renamed into place)")]
    NotRegular(PathBuf),
    #[error("{path}: not a regular file but {kind}; {what} is read from a regular file only (refused without opening it)")]
    NotRegularInput {
        path: PathBuf,
        kind: &'static str,
        what: &'static str,
    },
    #[error("{path}: {size} bytes, more than the {limit} bytes allowed for {what}")]
    TooLarge {
        path: PathBuf,
        size: u64,
        limit: u64,
        what: &'static str,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_owned(),
        source,
    }
}

/// `dest` with `suffix` appended to its file name (`out.csv` → `out.csv.partial`).
pub fn with_suffix(dest: &Path, suffix: &str) -> PathBuf {
    let mut name = dest.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    dest.with_file_name(name)
}

/// A file being written under a temporary name beside its destination.
#[derive(Debug)]
pub struct Staged {
    dest: PathBuf,
    tmp: PathBuf,
    done: bool,
}

/// What [`Staged::keep_partial`] left on disk, for a message that says exactly that.
#[derive(Debug, Clone, PartialEq)]
pub struct Partial {
    /// Where the partial file is (`<destination>.partial`), `None` if it could not be kept.
    pub path: Option<PathBuf>,
    /// Complete data rows in it (the row at t₀ included).
    pub rows: u64,
    /// Its last line, when it is a `# status:` line (else the file has none: disk full).
    pub status: Option<String>,
}

impl std::fmt::Display for Partial {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Some(p) = &self.path else {
            return write!(f, "no partial file could be kept");
        };
        let rows = match self.rows {
            0 => "no data rows".to_string(),
            1 => "1 row (t0, no completed step)".to_string(),
            n => format!("{n} rows (t0 and {} completed steps)", n - 1),
        };
        match &self.status {
            Some(s) => write!(f, "{} holds {rows} and ends with \"{s}\"", p.display()),
            None => write!(
                f,
                "{} holds {rows} and NO status line (it could not be written)",
                p.display()
            ),
        }
    }
}

impl Staged {
    /// Starts writing `dest`: refuses an existing destination that is not a regular file
    /// (a device, a directory), creates the temporary file beside it.
    pub fn create(dest: &Path) -> Result<(Staged, File), OutputError> {
        if let Ok(m) = std::fs::metadata(dest) {
            if !m.is_file() {
                return Err(OutputError::NotRegular(dest.to_owned()));
            }
        }
        let name = dest.file_name().unwrap_or_default().to_string_lossy();
        let tmp = dest.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
        let f = File::create(&tmp).map_err(io_err(&tmp))?;
        Ok((
            Staged {
                dest: dest.to_owned(),
                tmp,
                done: false,
            },
            f,
        ))
    }

    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// The file is complete: flush it to disk and rename it over the destination.
    pub fn commit(mut self) -> Result<(), OutputError> {
        File::open(&self.tmp)
            .and_then(|f| f.sync_all())
            .map_err(io_err(&self.tmp))?;
        std::fs::rename(&self.tmp, &self.dest).map_err(io_err(&self.dest))?;
        self.done = true;
        Ok(())
    }

    /// Removes the temporary file (nothing worth keeping was written).
    pub fn discard(mut self) {
        let _ = std::fs::remove_file(&self.tmp);
        self.done = true;
    }

    /// The run failed (`why`): cut the file back to its last complete line, make sure it ends
    /// with a true `# status:` line, and keep it as `<destination>.partial`. The destination
    /// itself is not touched.
    pub fn keep_partial(mut self, why: &str) -> Partial {
        self.done = true;
        let rows_status = finish_partial_csv(&self.tmp, why);
        let partial = with_suffix(&self.dest, ".partial");
        match rows_status {
            Ok((rows, status)) if std::fs::rename(&self.tmp, &partial).is_ok() => Partial {
                path: Some(partial),
                rows,
                status,
            },
            _ => {
                let _ = std::fs::remove_file(&self.tmp);
                Partial {
                    path: None,
                    rows: 0,
                    status: None,
                }
            }
        }
    }
}

impl Drop for Staged {
    /// Unwinding without a decision (a panic): keep the bytes, under the name that says so.
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::rename(&self.tmp, with_suffix(&self.dest, ".partial"));
        }
    }
}

/// Cuts a result CSV (`# ` header lines, the column line, data rows, maybe a status line)
/// back to its last complete line and appends a status line if it has none. Files written
/// through a `BufWriter` are always a prefix of what was meant, so every complete line is a
/// true one. Returns the number of data rows and the final status line (`None` if it could
/// not be written).
fn finish_partial_csv(path: &Path, why: &str) -> std::io::Result<(u64, Option<String>)> {
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)?;
    let (mut complete, mut rows, mut seen_columns) = (0u64, 0u64, false);
    let mut last_status: Option<String> = None;
    {
        let mut r = BufReader::new(&mut f);
        let mut line = Vec::new();
        loop {
            line.clear();
            let n = r.read_until(b'\n', &mut line)?;
            if n == 0 || line.last() != Some(&b'\n') {
                break;
            }
            complete += n as u64;
            last_status = None;
            if line.starts_with(b"# status:") {
                last_status = Some(String::from_utf8_lossy(&line).trim_end().to_string());
            } else if line.starts_with(b"#") {
            } else if !seen_columns {
                seen_columns = true;
            } else {
                rows += 1;
            }
        }
    }
    f.set_len(complete)?;
    if last_status.is_some() {
        return Ok((rows, last_status));
    }
    let line = match rows {
        0 => format!("# status: failed before the first row: {}", one_line(why)),
        n => format!(
            "# status: failed after {} completed steps: {}",
            n - 1,
            one_line(why)
        ),
    };
    f.seek(SeekFrom::Start(complete))?;
    let written = f
        .write_all(line.as_bytes())
        .and_then(|_| f.write_all(b"\n"))
        .and_then(|_| f.sync_all());
    match written {
        Ok(()) => Ok((rows, Some(line))),
        Err(_) => {
            f.set_len(complete)?;
            Ok((rows, None))
        }
    }
}

fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

/// Writes a whole file staged: `dest` is replaced only once all of `bytes` are on disk.
pub fn write_atomic(dest: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let (staged, mut f) = Staged::create(dest)?;
    if let Err(e) = f.write_all(bytes).and_then(|_| f.flush()) {
        staged.discard();
        return Err(OutputError::Io {
            path: dest.to_owned(),
            source: e,
        });
    }
    drop(f);
    staged.commit()
}

/// Renders with `render` into a temporary file beside `dest` (same extension, so format
/// detection by name keeps working) and renames it over `dest` on success.
pub fn render_atomic<E>(
    dest: &Path,
    render: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<Result<(), E>, OutputError> {
    let name = dest.file_name().unwrap_or_default().to_string_lossy();
    let tmp = dest.with_file_name(format!(".{}.tmp.{name}", std::process::id()));
    if let Err(e) = render(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Ok(Err(e));
    }
    std::fs::rename(&tmp, dest).map_err(io_err(dest))?;
    Ok(Ok(()))
}

/// Reads a user-named file whole: [`read_user_file`].
pub fn read_bounded(path: &Path, limit: u64, what: &'static str) -> Result<Vec<u8>, OutputError> {
    read_user_file(path, limit, what)
}

/// What a file that is not a regular one is, for messages ("a FIFO", "a directory", …).
pub fn file_kind(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

/// Reads a file a user named (`what` says which, for messages) whole, with at most `limit`
/// bytes. A FIFO, device, socket or directory (symlinks are followed) is refused before it
/// is opened: opening a FIFO for reading blocks until a writer comes, where no signal
/// handler can end the wait, and `/dev/zero` never ends. The file is then opened
/// non-blocking and checked again on the open handle (the same regular file), so a name
/// swapped for a FIFO in between cannot block either; the cap is checked on the size and
/// again while reading, so a file growing meanwhile cannot exceed it.
pub fn read_user_file(path: &Path, limit: u64, what: &'static str) -> Result<Vec<u8>, OutputError> {
    use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
    let check = |m: &std::fs::Metadata| {
        if !m.is_file() {
            return Err(OutputError::NotRegularInput {
                path: path.to_owned(),
                kind: file_kind(m.file_type()),
                what,
            });
        }
        if m.len() > limit {
            return Err(OutputError::TooLarge {
                path: path.to_owned(),
                size: m.len(),
                limit,
                what,
            });
        }
        Ok(())
    };
    let before = std::fs::metadata(path).map_err(io_err(path))?;
    check(&before)?;
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
        .open(path)
        .map_err(io_err(path))?;
    let now = f.metadata().map_err(io_err(path))?;
    check(&now)?;
    if (now.dev(), now.ino()) != (before.dev(), before.ino()) {
        return Err(OutputError::Io {
            path: path.to_owned(),
            source: std::io::Error::other("replaced by another file while being opened"),
        });
    }
    let mut buf = Vec::with_capacity(now.len() as usize);
    f.take(limit + 1)
        .read_to_end(&mut buf)
        .map_err(io_err(path))?;
    if buf.len() as u64 > limit {
        return Err(OutputError::TooLarge {
            path: path.to_owned(),
            size: buf.len() as u64,
            limit,
            what,
        });
    }
    Ok(buf)
}

/// Checks a user-named input before it is streamed: a regular file (symlinks followed) of at
/// most `limit` bytes. Returns its size.
pub fn check_input_file(path: &Path, limit: u64, what: &'static str) -> Result<u64, OutputError> {
    let m = std::fs::metadata(path).map_err(io_err(path))?;
    if !m.is_file() {
        return Err(OutputError::NotRegular(path.to_owned()));
    }
    if m.len() > limit {
        return Err(OutputError::TooLarge {
            path: path.to_owned(),
            size: m.len(),
            limit,
            what,
        });
    }
    Ok(m.len())
}

/// The `# status: …` line a result CSV ends with, if its last line is one (only the file's
/// last 64 KiB are read).
pub fn csv_status(path: &Path) -> Result<Option<String>, OutputError> {
    let mut f = File::open(path).map_err(io_err(path))?;
    let len = f.metadata().map_err(io_err(path))?.len();
    let from = len.saturating_sub(64 * 1024);
    f.seek(SeekFrom::Start(from)).map_err(io_err(path))?;
    let mut tail = Vec::new();
    f.read_to_end(&mut tail).map_err(io_err(path))?;
    let text = String::from_utf8_lossy(&tail);
    Ok(text
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .filter(|l| l.starts_with("# status:"))
        .map(|l| l.trim_end().to_string()))
}

/// [`read_bounded`] as UTF-8 text.
pub fn read_text_bounded(
    path: &Path,
    limit: u64,
    what: &'static str,
) -> Result<String, OutputError> {
    let bytes = read_bounded(path, limit, what)?;
    String::from_utf8(bytes).map_err(|e| OutputError::Io {
        path: path.to_owned(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
    })
}

/// The signals that end a run at the next step boundary.
pub const SIGNALS: [(i32, &str); 3] = [
    (signal_hook::consts::SIGINT, "SIGINT"),
    (signal_hook::consts::SIGTERM, "SIGTERM"),
    (signal_hook::consts::SIGHUP, "SIGHUP"),
];

/// Set by SIGINT/SIGTERM/SIGHUP once [`Interrupt::install`]ed; see the module documentation.
#[derive(Debug, Clone)]
pub struct Interrupt {
    got: Arc<AtomicUsize>,
}

impl Interrupt {
    /// Installs the handlers (for the rest of the process). A second signal of a kind that
    /// already arrived takes its default action (terminate), for a user who insists.
    pub fn install() -> std::io::Result<Interrupt> {
        let got = Arc::new(AtomicUsize::new(0));
        for (sig, _) in SIGNALS {
            let flag = Arc::new(std::sync::atomic::AtomicBool::new(false));
            signal_hook::flag::register_conditional_default(sig, Arc::clone(&flag))?;
            signal_hook::flag::register(sig, flag)?;
            signal_hook::flag::register_usize(sig, Arc::clone(&got), sig as usize)?;
        }
        Ok(Interrupt { got })
    }

    /// The name of the signal received, if any.
    pub fn received(&self) -> Option<&'static str> {
        let s = self.got.load(Ordering::Relaxed);
        SIGNALS
            .iter()
            .find(|(sig, _)| *sig as usize == s)
            .map(|(_, name)| *name)
    }
}

impl Observer for Interrupt {
    fn start(&mut self, _: &[Column]) -> Result<(), ObserverError> {
        self.check()
    }
    fn record(&mut self, _: u64, _: f64, _: &Sample<'_>) -> Result<(), ObserverError> {
        self.check()
    }
    fn finish(&mut self, _: &Outcome) -> Result<(), ObserverError> {
        Ok(())
    }
}

impl Interrupt {
    fn check(&self) -> Result<(), ObserverError> {
        match self.received() {
            Some(name) => Err(ObserverError::Interrupted(name)),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commit_replaces_and_failure_never_touches_the_destination() {
        let d = tempfile::tempdir().unwrap();
        let dest = d.path().join("out.csv");
        std::fs::write(&dest, "earlier complete result\n").unwrap();
        let (s, mut f) = Staged::create(&dest).unwrap();
        f.write_all(b"# a: b\ntime,x\n0,1\n1,2\n2,3").unwrap();
        drop(f);
        // Still the earlier file while the new one is written.
        assert_eq!(
            std::fs::read_to_string(&dest).unwrap(),
            "earlier complete result\n"
        );
        let p = s.keep_partial("disk full");
        assert_eq!(
            std::fs::read_to_string(&dest).unwrap(),
            "earlier complete result\n"
        );
        let partial = std::fs::read_to_string(d.path().join("out.csv.partial")).unwrap();
        // The half row "2,3" is cut; the status line counts what is there.
        assert_eq!(
            partial,
            "# a: b\ntime,x\n0,1\n1,2\n# status: failed after 1 completed steps: disk full\n"
        );
        assert_eq!(p.rows, 2);
        assert!(p.to_string().contains("2 rows (t0 and 1 completed steps)"));
        let (s, mut f) = Staged::create(&dest).unwrap();
        f.write_all(b"new\n").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&dest).unwrap(), "new\n");
        // No temporary file left beside it.
        let names: Vec<_> = std::fs::read_dir(d.path()).unwrap().collect();
        assert_eq!(names.len(), 2);
    }

    #[test]
    fn a_status_line_already_written_is_kept_as_it_is() {
        let d = tempfile::tempdir().unwrap();
        let dest = d.path().join("o.csv");
        let (s, mut f) = Staged::create(&dest).unwrap();
        f.write_all(b"time,x\n0,1\n# status: failed after 0 completed steps: boom\n")
            .unwrap();
        let p = s.keep_partial("ignored");
        assert_eq!(
            p.status.as_deref(),
            Some("# status: failed after 0 completed steps: boom")
        );
        assert!(!dest.exists());
    }

    #[test]
    fn devices_and_oversize_files_are_refused() {
        assert!(matches!(
            Staged::create(Path::new("/dev/full")),
            Err(OutputError::NotRegular(_))
        ));
        assert!(matches!(
            read_bounded(Path::new("/dev/zero"), 10, "a test"),
            Err(OutputError::NotRegularInput {
                kind: "a character device",
                ..
            })
        ));
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("big");
        std::fs::write(&p, vec![b'x'; 11]).unwrap();
        let e = read_bounded(&p, 10, "a test").unwrap_err().to_string();
        assert!(
            e.contains("11 bytes, more than the 10 bytes allowed for a test"),
            "{e}"
        );
        assert_eq!(read_bounded(&p, 11, "a test").unwrap().len(), 11);
    }

    #[test]
    fn a_fifo_a_directory_and_a_device_are_refused_without_blocking() {
        let d = tempfile::tempdir().unwrap();
        let fifo = d.path().join("fifo");
        let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        // Through a symlink too: the link is followed, the FIFO is never opened (no writer
        // exists, so an open for reading would block this test forever).
        let link = d.path().join("link.set");
        std::os::unix::fs::symlink(&fifo, &link).unwrap();
        for (p, kind) in [
            (fifo.as_path(), "a FIFO"),
            (link.as_path(), "a FIFO"),
            (d.path(), "a directory"),
            (Path::new("/dev/null"), "a character device"),
        ] {
            let e = read_user_file(p, 1 << 20, "a parameter file").unwrap_err();
            assert!(
                matches!(&e, OutputError::NotRegularInput { kind: k, .. } if *k == kind),
                "{}: {e}",
                p.display()
            );
            let msg = e.to_string();
            assert!(
                msg.contains("not a regular file") && msg.contains("a parameter file"),
                "{msg}"
            );
        }
        let ok = d.path().join("ok");
        std::fs::write(&ok, b"a.b=1\n").unwrap();
        assert_eq!(read_user_file(&ok, 6, "x").unwrap(), b"a.b=1\n");
        assert!(matches!(
            read_user_file(&ok, 5, "x"),
            Err(OutputError::TooLarge { size: 6, .. })
        ));
    }
}
