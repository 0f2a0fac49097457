//! The unpack cache: each FMU archive is extracted once per machine, into a directory named
//! by the archive's SHA-256, and later opens (in this or any other process) reuse it.
//! Unzipping is most of an open (about 5 ms per MB of binary on our CI machine); a cache hit
//! costs the hash, a directory walk and a directory lookup.
//!
//! * Where: `DRAPE_FMU_CACHE` (a directory, or `off`), else `$XDG_CACHE_HOME/drape/fmu`,
//!   else `$HOME/.cache/drape/fmu`; with none of them, no cache.
//! * Safe to share between processes: an archive is extracted (with every check of
//!   [`unzip::extract`]) into a private staging directory, which is then renamed into
//!   place, so a cache directory is complete or absent. Two processes
//!   extracting at once both succeed; one rename wins, the other uses the winner's copy.
//! * Verified before every use ([`verify`]): an entry holds a manifest ([`MANIFEST`]) written
//!   at extraction, naming the archive's SHA-256 and every file and directory with its size,
//!   SHA-256 and stamp (inode, modification and change times). An open walks the entry: it
//!   must hold exactly the manifest's files and directories, all owned by this user and
//!   writable by nobody else, each file of its size and stamp. Any write, truncation,
//!   rename, `chmod` or replacement changes a file's change time, which only the kernel
//!   sets; a file whose stamp differs is hashed and compared with the manifest (equal: the
//!   stamp is renewed, as after copying a cache). A damaged, tampered, foreign or
//!   unverifiable entry is repaired: extracted again into staging and swapped in
//!   ([`unpacked`]), or, when it cannot be moved (another user's entry in a sticky root),
//!   the FMU is extracted privately. Its code never runs.
//! * The root: owned by this user (or root) and not writable by group or others, unless it
//!   has the sticky bit (as `/tmp`), where nobody can rename another's entries. A root this
//!   user owns is made so (`chmod go-w`); any other is not used (private extraction).
//! * Not used for an FMU that declares `canBeInstantiatedOnlyOncePerProcess` (it needs a
//!   private copy per component, see `System::load`), nor under non-default unzip limits.
//! * The FMU's files are shared by every process that opens it: an FMU that writes into its
//!   own resources directory (FMI 2.0 gives it only `fmuResourceLocation` to read) must be
//!   run with `DRAPE_FMU_CACHE=off` (its writes would make the entry be repaired).
//! * Bounded: after each insertion, entries beyond the [`KEEP`] most recently used that were
//!   last used more than [`EVICT_AGE`] ago are removed.
//! * Not covered: a process of this same user that rewrites an entry between its check and
//!   the `dlopen` of its binary (it could as well edit the user's shell profile), or one
//!   that rewrites a file in place, keeping its size, within the same tick of the kernel's
//!   clock as the extraction that stamped it.

use super::error::FmuError;
use super::hash::file_sha256;
use super::unzip::{self, UnzipLimits};
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// Entries always kept (most recently used first).
pub const KEEP: usize = 32;
/// Entries beyond [`KEEP`] are removed only once unused for this long.
pub const EVICT_AGE: Duration = Duration::from_secs(24 * 3600);

/// Where unpacked FMUs are kept.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum UnpackCache {
    /// Every open extracts into its own temporary directory, removed with the `Fmu`.
    Off,
    /// Entries under this directory.
    Dir(PathBuf),
}

impl UnpackCache {
    /// From `DRAPE_FMU_CACHE`, `XDG_CACHE_HOME` and `HOME` (see the module docs).
    pub fn from_env() -> UnpackCache {
        Self::from_vars(|k| std::env::var_os(k))
    }

    fn from_vars(get: impl Fn(&str) -> Option<std::ffi::OsString>) -> UnpackCache {
        let var = |k: &str| get(k).filter(|v| !v.is_empty());
        if let Some(v) = var("DRAPE_FMU_CACHE") {
            return match v.to_str() {
                Some("off" | "0" | "false" | "no") => UnpackCache::Off,
                _ => UnpackCache::Dir(PathBuf::from(v)),
            };
        }
        if let Some(x) = var("XDG_CACHE_HOME") {
            return UnpackCache::Dir(PathBuf::from(x).join("drape").join("fmu"));
        }
        match var("HOME") {
            Some(h) => UnpackCache::Dir(PathBuf::from(h).join(".cache/drape/fmu")),
            None => UnpackCache::Off,
        }
    }
}

/// An unpacked archive: a shared cache entry, or a private directory removed on drop.
#[derive(Debug)]
pub enum Unpacked {
    Cached(PathBuf),
    Private(tempfile::TempDir),
}

impl Unpacked {
    pub fn path(&self) -> &Path {
        match self {
            Unpacked::Cached(p) => p,
            Unpacked::Private(d) => d.path(),
        }
    }
}

/// A private extraction of `archive` into a new temporary directory.
pub fn private(archive: &Path, limits: &UnzipLimits) -> Result<Unpacked, FmuError> {
    let dir = tempfile::Builder::new()
        .prefix("drape-fmu-")
        .tempdir()
        .map_err(|source| FmuError::TempDir {
            path: archive.to_owned(),
            source,
        })?;
    unzip::extract(archive, dir.path(), limits)?;
    Ok(Unpacked::Private(dir))
}

/// `archive` (whose SHA-256 is `sha256`) unpacked under `root`: the existing entry if it
/// passes [`verify`], else a new or repaired one. The cache's own I/O failures (an
/// unwritable root, a full disk while renaming), a root that cannot be trusted and an entry
/// that cannot be replaced fall back to a private extraction; a bad archive is an error
/// either way.
pub fn unpacked(
    root: &Path,
    archive: &Path,
    sha256: &str,
    limits: &UnzipLimits,
) -> Result<Unpacked, FmuError> {
    if !usable_root(root) {
        return private(archive, limits);
    }
    let entry = root.join(sha256);
    if verify(&entry, sha256).is_ok() {
        touch(&entry);
        return Ok(Unpacked::Cached(entry));
    }
    let Ok(staging) = tempfile::Builder::new()
        .prefix(".staging-")
        .tempdir_in(root)
    else {
        return private(archive, limits);
    };
    let written = unzip::extract(archive, staging.path(), limits)?;
    // An archive with a member of the manifest's name cannot be verified: kept private.
    if written.iter().any(|p| p == Path::new(MANIFEST))
        || write_manifest(staging.path(), sha256).is_err()
    {
        return Ok(Unpacked::Private(staging));
    }
    // The rename fails while an entry is in the way: a complete one another process
    // renamed first (used), or a bad one (moved aside, then the rename is tried again).
    for _ in 0..3 {
        if std::fs::rename(staging.path(), &entry).is_ok() {
            // The directory now lives on as the entry; `TempDir` must not remove it.
            let _ = staging.keep();
            prune(root, &entry);
            return Ok(Unpacked::Cached(entry));
        }
        match verify(&entry, sha256) {
            Ok(()) => return Ok(Unpacked::Cached(entry)),
            Err(EntryProblem::Absent) => {}
            Err(_) => {
                if move_aside(root, &entry).is_err() {
                    break;
                }
            }
        }
    }
    Ok(Unpacked::Private(staging))
}

/// The name of the manifest inside an entry (beside the archive's files).
pub const MANIFEST: &str = ".drape-manifest";
const MANIFEST_HEADER: &str = "drape unpack-cache manifest 1";
/// Largest manifest read: 8 MiB (10 000 members of a few hundred bytes each).
const MAX_MANIFEST: u64 = 8 << 20;

/// Why an entry is not used as it is (it is then repaired, see [`unpacked`]).
#[derive(Debug, thiserror::Error)]
pub enum EntryProblem {
    #[error("no entry")]
    Absent,
    #[error("{0}: not a directory")]
    NotDirectory(PathBuf),
    #[error("{path}: owned by uid {owner}, not by this user (uid {user})")]
    Foreign {
        path: PathBuf,
        owner: u32,
        user: u32,
    },
    #[error("{path}: writable by group or others (mode {mode:o})")]
    Writable { path: PathBuf, mode: u32 },
    #[error("{path}: no manifest: {source}")]
    NoManifest {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: unreadable manifest (line {line})")]
    BadManifest { path: PathBuf, line: usize },
    #[error("{path}: the manifest is of archive {found}")]
    OtherArchive { path: PathBuf, found: String },
    #[error("{0}: not in the archive")]
    Extra(PathBuf),
    #[error("{0}: missing")]
    Missing(PathBuf),
    #[error("{0}: not a regular file or directory, or not the kind the archive has")]
    Kind(PathBuf),
    #[error("{path}: {found} bytes, the archive's member has {expected}")]
    Size {
        path: PathBuf,
        expected: u64,
        found: u64,
    },
    #[error("{0}: content differs from the archive's member (SHA-256)")]
    Content(PathBuf),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// What the manifest records of a file: it is unchanged while all of this is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Stamp {
    ino: u64,
    mtime: (i64, i64),
    ctime: (i64, i64),
}

impl Stamp {
    fn of(m: &std::fs::Metadata) -> Stamp {
        use std::os::unix::fs::MetadataExt;
        Stamp {
            ino: m.ino(),
            mtime: (m.mtime(), m.mtime_nsec()),
            ctime: (m.ctime(), m.ctime_nsec()),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
struct FileRecord {
    size: u64,
    sha256: String,
    stamp: Stamp,
}

/// An entry's manifest: the archive it was extracted from, its directories and files
/// (relative paths with `/`).
#[derive(Debug, Default, PartialEq)]
struct Manifest {
    archive: String,
    dirs: std::collections::BTreeSet<String>,
    files: std::collections::BTreeMap<String, FileRecord>,
}

/// A relative path in a manifest line: `%`, control characters and DEL as `%XX`.
fn escape(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    for c in path.chars() {
        if c == '%' || c.is_ascii_control() {
            out.push_str(&format!("%{:02X}", c as u32));
        } else {
            out.push(c);
        }
    }
    out
}

fn unescape(text: &str) -> Option<String> {
    let mut bytes = Vec::with_capacity(text.len());
    let mut it = text.bytes();
    while let Some(b) = it.next() {
        if b == b'%' {
            let hex = [it.next()?, it.next()?];
            let hex = std::str::from_utf8(&hex).ok()?;
            bytes.push(u8::from_str_radix(hex, 16).ok()?);
        } else {
            bytes.push(b);
        }
    }
    String::from_utf8(bytes).ok()
}

/// A manifest path is relative, with no empty, `.` or `..` component.
fn plain_relative(path: &str) -> bool {
    !path.is_empty()
        && path
            .split('/')
            .all(|c| !c.is_empty() && c != "." && c != "..")
}

impl Manifest {
    fn render(&self) -> String {
        let mut out = format!("{MANIFEST_HEADER}\narchive {}\n", self.archive);
        for d in &self.dirs {
            out.push_str(&format!("d {}\n", escape(d)));
        }
        for (path, f) in &self.files {
            let s = f.stamp;
            out.push_str(&format!(
                "f {} {} {} {} {} {} {} {}\n",
                f.size,
                f.sha256,
                s.ino,
                s.mtime.0,
                s.mtime.1,
                s.ctime.0,
                s.ctime.1,
                escape(path)
            ));
        }
        out
    }

    /// Parses [`Manifest::render`]'s text; `Err(line)` names the first unreadable line.
    fn parse(text: &str) -> Result<Manifest, usize> {
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
        let mut m = Manifest::default();
        match lines.next() {
            Some((_, MANIFEST_HEADER)) => {}
            _ => return Err(1),
        }
        match lines.next() {
            Some((_, l)) if l.starts_with("archive ") => m.archive = l[8..].to_string(),
            _ => return Err(2),
        }
        for (n, line) in lines {
            let path = |text: &str| unescape(text).filter(|p| plain_relative(p)).ok_or(n);
            if let Some(rest) = line.strip_prefix("d ") {
                m.dirs.insert(path(rest)?);
                continue;
            }
            let Some(rest) = line.strip_prefix("f ") else {
                return Err(n);
            };
            let fields: Vec<&str> = rest.splitn(8, ' ').collect();
            let [size, sha, ino, ms, mn, cs, cn, p] = fields[..] else {
                return Err(n);
            };
            let int = |t: &str| t.parse::<i64>().map_err(|_| n);
            let record = FileRecord {
                size: size.parse().map_err(|_| n)?,
                sha256: sha.to_string(),
                stamp: Stamp {
                    ino: ino.parse().map_err(|_| n)?,
                    mtime: (int(ms)?, int(mn)?),
                    ctime: (int(cs)?, int(cn)?),
                },
            };
            m.files.insert(path(p)?, record);
        }
        Ok(m)
    }
}

fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// Owned by this user and writable by nobody else.
fn private_to_user(path: &Path, m: &std::fs::Metadata) -> Result<(), EntryProblem> {
    use std::os::unix::fs::MetadataExt;
    if m.uid() != euid() {
        return Err(EntryProblem::Foreign {
            path: path.to_owned(),
            owner: m.uid(),
            user: euid(),
        });
    }
    if m.mode() & 0o022 != 0 {
        return Err(EntryProblem::Writable {
            path: path.to_owned(),
            mode: m.mode() & 0o7777,
        });
    }
    Ok(())
}

/// Can `root` hold entries (created if absent)? Owned by this user or root, and not
/// writable by group or others unless sticky; a root of this user's is made so.
fn usable_root(root: &Path) -> bool {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    if !root.is_dir() {
        let _ = std::fs::DirBuilder::new()
            .recursive(true)
            .mode(0o755)
            .create(root);
    }
    let Ok(m) = std::fs::metadata(root) else {
        return false;
    };
    if !m.is_dir() || (m.uid() != euid() && m.uid() != 0) {
        return false;
    }
    let mode = m.mode();
    if mode & 0o022 == 0 || mode & 0o1000 != 0 {
        return true;
    }
    m.uid() == euid()
        && std::fs::set_permissions(root, std::fs::Permissions::from_mode(mode & 0o7755)).is_ok()
}

/// Checks the entry at `entry` (named by the archive hash `sha256`) against its manifest:
/// `Ok` if it may be used as it is. A file whose stamp differs is hashed; if every such file
/// still has its member's content, the manifest gets the new stamps.
pub fn verify(entry: &Path, sha256: &str) -> Result<(), EntryProblem> {
    let io = |path: &Path| {
        let path = path.to_owned();
        move |source| EntryProblem::Io { path, source }
    };
    let m = match std::fs::symlink_metadata(entry) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(EntryProblem::Absent),
        Err(e) => return Err(io(entry)(e)),
    };
    if !m.is_dir() {
        return Err(EntryProblem::NotDirectory(entry.to_owned()));
    }
    private_to_user(entry, &m)?;
    let mut manifest = read_manifest(entry)?;
    if manifest.archive != sha256 {
        return Err(EntryProblem::OtherArchive {
            path: entry.to_owned(),
            found: manifest.archive,
        });
    }
    let changed = walk(entry, &manifest)?;
    if changed.is_empty() {
        return Ok(());
    }
    for rel in changed {
        let path = entry.join(&rel);
        let sha = file_sha256(&path).map_err(io(&path))?;
        let m = std::fs::symlink_metadata(&path).map_err(io(&path))?;
        match manifest.files.get_mut(&rel) {
            Some(f) if f.sha256 == sha => f.stamp = Stamp::of(&m),
            _ => return Err(EntryProblem::Content(path)),
        }
    }
    // Best effort: if the new stamps cannot be kept, the next open hashes again.
    let _ = save_manifest(entry, &manifest);
    Ok(())
}

fn read_manifest(entry: &Path) -> Result<Manifest, EntryProblem> {
    use std::io::Read;
    let path = entry.join(MANIFEST);
    let no = |source| EntryProblem::NoManifest {
        path: path.clone(),
        source,
    };
    let m = std::fs::symlink_metadata(&path).map_err(no)?;
    if !m.is_file() {
        return Err(EntryProblem::Kind(path));
    }
    private_to_user(&path, &m)?;
    let mut text = String::new();
    std::fs::File::open(&path)
        .map_err(no)?
        .take(MAX_MANIFEST)
        .read_to_string(&mut text)
        .map_err(no)?;
    Manifest::parse(&text).map_err(|line| EntryProblem::BadManifest {
        path: path.clone(),
        line,
    })
}

/// Walks `entry`: every directory and file must be the manifest's, owned by this user and
/// writable by nobody else, each file of its recorded size. Returns the files whose stamp
/// differs from the manifest's.
fn walk(entry: &Path, manifest: &Manifest) -> Result<Vec<String>, EntryProblem> {
    let mut changed = Vec::new();
    let mut seen = 0usize;
    let mut stack = vec![String::new()];
    while let Some(dir) = stack.pop() {
        let abs = if dir.is_empty() {
            entry.to_owned()
        } else {
            entry.join(&dir)
        };
        let list = std::fs::read_dir(&abs).map_err(|source| EntryProblem::Io {
            path: abs.clone(),
            source,
        })?;
        for e in list {
            let e = e.map_err(|source| EntryProblem::Io {
                path: abs.clone(),
                source,
            })?;
            let path = e.path();
            let Some(name) = e.file_name().to_str().map(str::to_owned) else {
                return Err(EntryProblem::Extra(path));
            };
            if dir.is_empty() && name == MANIFEST {
                continue;
            }
            let rel = if dir.is_empty() {
                name
            } else {
                format!("{dir}/{name}")
            };
            // Of the entry itself, not of what a symbolic link points to.
            let m = e.metadata().map_err(|source| EntryProblem::Io {
                path: path.clone(),
                source,
            })?;
            if m.is_dir() && manifest.dirs.contains(&rel) {
                private_to_user(&path, &m)?;
                stack.push(rel);
            } else if let (true, Some(f)) = (m.is_file(), manifest.files.get(&rel)) {
                private_to_user(&path, &m)?;
                if m.len() != f.size {
                    return Err(EntryProblem::Size {
                        path,
                        expected: f.size,
                        found: m.len(),
                    });
                }
                if Stamp::of(&m) != f.stamp {
                    changed.push(rel);
                }
            } else if manifest.dirs.contains(&rel) || manifest.files.contains_key(&rel) {
                return Err(EntryProblem::Kind(path));
            } else {
                return Err(EntryProblem::Extra(path));
            }
            seen += 1;
        }
    }
    if seen != manifest.dirs.len() + manifest.files.len() {
        let missing = manifest
            .dirs
            .iter()
            .chain(manifest.files.keys())
            .find(|p| std::fs::symlink_metadata(entry.join(p)).is_err())
            .map_or_else(|| entry.to_owned(), |p| entry.join(p));
        return Err(EntryProblem::Missing(missing));
    }
    Ok(changed)
}

/// Writes the manifest of the freshly extracted directory `dir` (of archive `sha256`): every
/// directory and file under it, each file hashed and stamped.
fn write_manifest(dir: &Path, sha256: &str) -> std::io::Result<()> {
    let mut m = Manifest {
        archive: sha256.to_string(),
        ..Manifest::default()
    };
    let mut stack = vec![String::new()];
    while let Some(rel_dir) = stack.pop() {
        for e in std::fs::read_dir(dir.join(&rel_dir))? {
            let e = e?;
            let name = e
                .file_name()
                .into_string()
                .map_err(|_| std::io::Error::other("a file name that is not UTF-8"))?;
            let rel = if rel_dir.is_empty() {
                name
            } else {
                format!("{rel_dir}/{name}")
            };
            let t = e.file_type()?;
            if t.is_dir() {
                m.dirs.insert(rel.clone());
                stack.push(rel);
            } else if t.is_file() {
                let sha = file_sha256(&e.path())?;
                let meta = e.metadata()?;
                m.files.insert(
                    rel,
                    FileRecord {
                        size: meta.len(),
                        sha256: sha,
                        stamp: Stamp::of(&meta),
                    },
                );
            } else {
                return Err(std::io::Error::other("not a file or directory"));
            }
        }
    }
    save_manifest(dir, &m)
}

/// Writes `m` as `dir`'s manifest, atomically (a temporary file renamed over it).
fn save_manifest(dir: &Path, m: &Manifest) -> std::io::Result<()> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let tmp = dir.join(format!("{MANIFEST}.{}.tmp", std::process::id()));
    let written = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o644)
        .open(&tmp)
        // Not synced: like the files it describes, a manifest cut by a crash only has the
        // entry repaired at the next open.
        .and_then(|mut f| f.write_all(m.render().as_bytes()))
        .and_then(|()| std::fs::rename(&tmp, dir.join(MANIFEST)));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Moves a bad entry out of the way (renamed to `.stale-*`, then removed).
fn move_aside(root: &Path, entry: &Path) -> std::io::Result<()> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNT: AtomicU64 = AtomicU64::new(0);
    let nanos = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap_or_default()
        .subsec_nanos();
    let stale = root.join(format!(
        ".stale-{}-{nanos}-{}",
        std::process::id(),
        COUNT.fetch_add(1, Ordering::Relaxed)
    ));
    match std::fs::rename(entry, &stale) {
        Ok(()) => {}
        // Another process moved it first.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e),
    }
    remove_stale(&stale);
    Ok(())
}

fn remove_stale(path: &Path) {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => {
            let _ = std::fs::remove_dir_all(path);
        }
        Ok(_) => {
            let _ = std::fs::remove_file(path);
        }
        Err(_) => {}
    }
}

/// Marks an entry as just used (its modification time orders eviction).
fn touch(entry: &Path) {
    if let Ok(f) = std::fs::File::open(entry) {
        let _ = f.set_modified(SystemTime::now());
    }
}

fn is_entry_name(name: &str) -> bool {
    name.len() == 64 && name.bytes().all(|b| b.is_ascii_hexdigit())
}

/// Removes entries beyond the [`KEEP`] most recently used that are older than
/// [`EVICT_AGE`], staging directories left by killed processes, and entries moved aside by
/// a repair. Never `keep` itself.
/// Best effort: errors are ignored (another process may be pruning too).
pub fn prune(root: &Path, keep: &Path) {
    let Ok(list) = std::fs::read_dir(root) else {
        return;
    };
    let now = SystemTime::now();
    let age = |p: &Path| {
        std::fs::metadata(p)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| now.duration_since(t).ok())
            .unwrap_or_default()
    };
    let mut entries = Vec::new();
    for e in list.flatten() {
        let path = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with(".staging-") {
            if age(&path) > EVICT_AGE {
                let _ = std::fs::remove_dir_all(&path);
            }
        } else if name.starts_with(".stale-") {
            // Moved aside by a repair whose removal failed: never used again.
            remove_stale(&path);
        } else if is_entry_name(&name) && path != keep {
            entries.push((age(&path), path));
        }
    }
    entries.sort();
    for (a, path) in entries.into_iter().skip(KEEP.saturating_sub(1)) {
        if a > EVICT_AGE {
            let _ = std::fs::remove_dir_all(&path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn archive(dir: &Path, name: &str, body: &str) -> PathBuf {
        let path = dir.join(name);
        let mut z = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let o = zip::write::SimpleFileOptions::default();
        z.start_file("modelDescription.xml", o).unwrap();
        z.write_all(body.as_bytes()).unwrap();
        z.start_file("resources/data.txt", o).unwrap();
        z.write_all(b"42").unwrap();
        z.finish().unwrap();
        path
    }

    fn sha(p: &Path) -> String {
        super::file_sha256(p).unwrap()
    }

    #[test]
    fn a_second_open_reuses_the_entry_and_a_private_one_is_removed_on_drop() {
        let d = tempfile::tempdir().unwrap();
        let a = archive(d.path(), "a.fmu", "<a/>");
        let root = d.path().join("cache");
        let lim = UnzipLimits::default();
        let first = unpacked(&root, &a, &sha(&a), &lim).unwrap();
        let second = unpacked(&root, &a, &sha(&a), &lim).unwrap();
        assert!(matches!(first, Unpacked::Cached(_)));
        assert_eq!(first.path(), second.path());
        assert_eq!(first.path(), root.join(sha(&a)));
        assert_eq!(
            std::fs::read_to_string(first.path().join("resources/data.txt")).unwrap(),
            "42"
        );
        // Only the entry is left: no staging directory.
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 1);
        let p = private(&a, &lim).unwrap();
        let kept = p.path().to_owned();
        assert!(kept.join("modelDescription.xml").is_file());
        drop(p);
        assert!(!kept.exists());
    }

    #[test]
    fn a_bad_archive_is_an_error_and_leaves_no_entry() {
        let d = tempfile::tempdir().unwrap();
        let bad = d.path().join("bad.fmu");
        std::fs::write(&bad, b"not a zip").unwrap();
        let root = d.path().join("cache");
        let r = unpacked(&root, &bad, &sha(&bad), &UnzipLimits::default());
        assert!(matches!(r, Err(FmuError::Unzip(_))), "{r:?}");
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 0);
    }

    #[test]
    fn an_unwritable_root_falls_back_to_a_private_copy() {
        let d = tempfile::tempdir().unwrap();
        let a = archive(d.path(), "a.fmu", "<a/>");
        // A file where the cache directory should be: create_dir_all fails.
        let root = d.path().join("file");
        std::fs::write(&root, b"").unwrap();
        let u = unpacked(&root, &a, &sha(&a), &UnzipLimits::default()).unwrap();
        assert!(matches!(u, Unpacked::Private(_)));
        assert!(u.path().join("modelDescription.xml").is_file());
    }

    #[test]
    fn threads_unpacking_one_archive_at_once_share_one_complete_entry() {
        let d = tempfile::tempdir().unwrap();
        let a = archive(d.path(), "a.fmu", &"x".repeat(200_000));
        let root = d.path().join("cache");
        let s = sha(&a);
        let paths: Vec<PathBuf> = std::thread::scope(|sc| {
            let hs: Vec<_> = (0..8)
                .map(|_| {
                    sc.spawn(|| {
                        let u = unpacked(&root, &a, &s, &UnzipLimits::default()).unwrap();
                        let text = std::fs::read_to_string(u.path().join("modelDescription.xml"));
                        assert_eq!(text.unwrap().len(), 200_000);
                        u.path().to_owned()
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert!(paths.iter().all(|p| *p == root.join(&s)));
        let left: Vec<_> = std::fs::read_dir(&root).unwrap().flatten().collect();
        assert_eq!(left.len(), 1, "staging directories left: {left:?}");
    }

    #[test]
    fn pruning_keeps_the_most_recent_entries_and_anything_young() {
        let d = tempfile::tempdir().unwrap();
        let root = d.path();
        let old = SystemTime::now() - EVICT_AGE - Duration::from_secs(3600);
        let mut names = Vec::new();
        for i in 0..KEEP + 5 {
            let name = format!("{i:064x}");
            let p = root.join(&name);
            std::fs::create_dir(&p).unwrap();
            // Entry i was last used i minutes before `old` (0 the most recent); the last
            // two are young, used just now.
            if i < KEEP + 3 {
                let t = old - Duration::from_secs(60 * i as u64);
                std::fs::File::open(&p).unwrap().set_modified(t).unwrap();
            }
            names.push(name);
        }
        std::fs::create_dir(root.join("not-an-entry")).unwrap();
        let keep = root.join(&names[KEEP + 2]); // the oldest: kept as the one just added
        prune(root, &keep);
        let exists = |n: &str| root.join(n).exists();
        // The two young ones, the one just added, and the KEEP - 1 most recent old ones.
        assert!(exists(&names[KEEP + 3]) && exists(&names[KEEP + 4]));
        assert!(keep.exists() && exists("not-an-entry"));
        let kept_old = (0..KEEP + 2).filter(|&i| exists(&names[i])).count();
        assert_eq!(
            kept_old,
            KEEP - 3,
            "KEEP - 1 slots minus the two young entries"
        );
        assert!(exists(&names[0]) && !exists(&names[KEEP + 1]));
    }

    #[test]
    fn the_environment_chooses_the_root() {
        let env = |vars: &'static [(&'static str, &'static str)]| {
            UnpackCache::from_vars(move |k| {
                vars.iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| std::ffi::OsString::from(v))
            })
        };
        let dir = |p: &str| UnpackCache::Dir(PathBuf::from(p));
        let all = &[
            ("DRAPE_FMU_CACHE", "/c"),
            ("XDG_CACHE_HOME", "/x"),
            ("HOME", "/h"),
        ];
        assert_eq!(env(all), dir("/c"));
        assert_eq!(
            env(&[("DRAPE_FMU_CACHE", "off"), ("HOME", "/h")]),
            UnpackCache::Off
        );
        assert_eq!(
            env(&[("DRAPE_FMU_CACHE", ""), ("XDG_CACHE_HOME", "/x")]),
            dir("/x/drape/fmu")
        );
        assert_eq!(env(&[("HOME", "/h")]), dir("/h/.cache/drape/fmu"));
        assert_eq!(env(&[]), UnpackCache::Off);
        assert!(is_entry_name(&"a".repeat(64)));
        assert!(!is_entry_name(&"g".repeat(64)) && !is_entry_name(".staging-abc"));
    }

    /// A fresh entry of `a` under `root`, its path and the archive's hash.
    fn fresh(root: &Path, a: &Path) -> (PathBuf, String) {
        let s = sha(a);
        let u = unpacked(root, a, &s, &UnzipLimits::default()).unwrap();
        assert!(matches!(u, Unpacked::Cached(_)), "{u:?}");
        // The stamps taken in staging hold after the rename into place: no file is hashed.
        let m = read_manifest(u.path()).unwrap();
        assert_eq!(walk(u.path(), &m).unwrap(), Vec::<String>::new());
        verify(u.path(), &s).unwrap();
        (u.path().to_owned(), s)
    }

    /// Opens again: the entry must be repaired (the archive's content, verified) in place.
    fn reopened_is_repaired(root: &Path, a: &Path, entry: &Path, s: &str) {
        let u = unpacked(root, a, s, &UnzipLimits::default()).unwrap();
        assert!(matches!(u, Unpacked::Cached(_)), "{u:?}");
        assert_eq!(u.path(), entry);
        verify(entry, s).unwrap();
        assert_eq!(
            std::fs::read_to_string(entry.join("resources/data.txt")).unwrap(),
            "42"
        );
        assert_eq!(
            std::fs::read_to_string(entry.join("modelDescription.xml")).unwrap(),
            "<a/>"
        );
        // Nothing left beside the entry: no staging or stale directory.
        let names: Vec<_> = std::fs::read_dir(root)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from(s)]);
    }

    /// Lets the kernel's clock tick past the extraction's, so that a rewrite gets another
    /// change time (file times are taken from a clock that advances every few ms).
    fn next_tick() {
        std::thread::sleep(Duration::from_millis(30));
    }

    #[test]
    fn a_tampered_damaged_or_extended_entry_is_found_and_repaired() {
        let d = tempfile::tempdir().unwrap();
        let a = archive(d.path(), "a.fmu", "<a/>");
        let root = d.path().join("cache");
        let (entry, s) = fresh(&root, &a);
        let data = entry.join("resources/data.txt");
        // The same size, other bytes: only the stamp and then the hash tell.
        next_tick();
        std::fs::write(&data, b"43").unwrap();
        assert!(matches!(
            verify(&entry, &s),
            Err(EntryProblem::Content(p)) if p == data
        ));
        reopened_is_repaired(&root, &a, &entry, &s);
        // Replaced by another file of the same content (a new inode): hashed, accepted, and
        // the manifest takes the new stamp (the next check needs no hash).
        let before = std::fs::read_to_string(entry.join(MANIFEST)).unwrap();
        next_tick();
        std::fs::remove_file(&data).unwrap();
        std::fs::write(&data, b"42").unwrap();
        verify(&entry, &s).unwrap();
        let after = std::fs::read_to_string(entry.join(MANIFEST)).unwrap();
        assert_ne!(before, after);
        let m = Manifest::parse(&after).unwrap();
        let meta = std::fs::metadata(&data).unwrap();
        assert_eq!(m.files["resources/data.txt"].stamp, Stamp::of(&meta));
        // An empty modelDescription.xml (a full disk, a killed copy).
        let md = entry.join("modelDescription.xml");
        std::fs::write(&md, b"").unwrap();
        assert!(matches!(
            verify(&entry, &s),
            Err(EntryProblem::Size {
                found: 0,
                expected: 4,
                ..
            })
        ));
        reopened_is_repaired(&root, &a, &entry, &s);
        // A missing file, a missing directory, an added file, a symbolic link.
        std::fs::remove_file(&data).unwrap();
        assert!(matches!(verify(&entry, &s), Err(EntryProblem::Missing(p)) if p == data));
        reopened_is_repaired(&root, &a, &entry, &s);
        std::fs::remove_dir_all(entry.join("resources")).unwrap();
        assert!(matches!(verify(&entry, &s), Err(EntryProblem::Missing(_))));
        reopened_is_repaired(&root, &a, &entry, &s);
        let extra = entry.join("resources/libextra.so");
        std::fs::write(&extra, b"").unwrap();
        assert!(matches!(verify(&entry, &s), Err(EntryProblem::Extra(p)) if p == extra));
        reopened_is_repaired(&root, &a, &entry, &s);
        std::fs::remove_file(&data).unwrap();
        std::os::unix::fs::symlink(&md, &data).unwrap();
        assert!(matches!(verify(&entry, &s), Err(EntryProblem::Kind(p)) if p == data));
        reopened_is_repaired(&root, &a, &entry, &s);
        // No manifest (an entry of an earlier drape), or an unreadable one.
        std::fs::remove_file(entry.join(MANIFEST)).unwrap();
        assert!(matches!(
            verify(&entry, &s),
            Err(EntryProblem::NoManifest { .. })
        ));
        reopened_is_repaired(&root, &a, &entry, &s);
        std::fs::write(entry.join(MANIFEST), "drape unpack-cache manifest 1\nx\n").unwrap();
        assert!(matches!(
            verify(&entry, &s),
            Err(EntryProblem::BadManifest { line: 2, .. })
        ));
        reopened_is_repaired(&root, &a, &entry, &s);
    }

    #[test]
    fn an_entry_writable_by_others_or_of_another_archive_is_repaired() {
        use std::os::unix::fs::PermissionsExt;
        let d = tempfile::tempdir().unwrap();
        let a = archive(d.path(), "a.fmu", "<a/>");
        let root = d.path().join("cache");
        let (entry, s) = fresh(&root, &a);
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o7777;
        for p in [
            entry.clone(),
            entry.join("resources"),
            entry.join("resources/data.txt"),
            entry.join(MANIFEST),
        ] {
            let m = mode(&p);
            for extra in [0o002, 0o020] {
                std::fs::set_permissions(&p, std::fs::Permissions::from_mode(m | extra)).unwrap();
                assert!(
                    matches!(verify(&entry, &s), Err(EntryProblem::Writable { path, .. }) if path == p),
                    "{}",
                    p.display()
                );
                reopened_is_repaired(&root, &a, &entry, &s);
                assert_eq!(mode(&p) & 0o022, 0);
            }
        }
        // Another archive's entry under this one's name (entries swapped).
        let b = archive(d.path(), "b.fmu", "<b/>");
        let (other, sb) = fresh(&root, &b);
        std::fs::remove_dir_all(&entry).unwrap();
        std::fs::rename(&other, &entry).unwrap();
        assert!(matches!(
            verify(&entry, &s),
            Err(EntryProblem::OtherArchive { found, .. }) if found == sb
        ));
        reopened_is_repaired(&root, &a, &entry, &s);
        // Not a directory.
        std::fs::remove_dir_all(&entry).unwrap();
        std::os::unix::fs::symlink(d.path(), &entry).unwrap();
        assert!(matches!(
            verify(&entry, &s),
            Err(EntryProblem::NotDirectory(_))
        ));
        reopened_is_repaired(&root, &a, &entry, &s);
    }

    #[test]
    fn an_entry_of_another_user_is_repaired_and_an_untrusted_root_not_used() {
        use std::os::unix::fs::PermissionsExt;
        let d = tempfile::tempdir().unwrap();
        let a = archive(d.path(), "a.fmu", "<a/>");
        let root = d.path().join("cache");
        let (entry, s) = fresh(&root, &a);
        // A root of this user's that others may write is made private (no sticky bit).
        std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o777)).unwrap();
        reopened_is_repaired(&root, &a, &entry, &s);
        let mode = std::fs::metadata(&root).unwrap().permissions().mode() & 0o7777;
        assert_eq!(mode, 0o755);
        // With the sticky bit (as /tmp) it is used as it is.
        std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o1777)).unwrap();
        reopened_is_repaired(&root, &a, &entry, &s);
        std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o755)).unwrap();
        if euid() != 0 {
            eprintln!("skipped the other-user half: it needs root (chown)");
            return;
        }
        let nobody = 65534;
        let chown = |p: &Path| std::os::unix::fs::lchown(p, Some(nobody), Some(nobody)).unwrap();
        // Any part of the entry owned by another user.
        for p in [
            entry.clone(),
            entry.join("resources/data.txt"),
            entry.join(MANIFEST),
        ] {
            chown(&p);
            assert!(
                matches!(
                    verify(&entry, &s),
                    Err(EntryProblem::Foreign { owner: 65534, .. })
                ),
                "{}",
                p.display()
            );
            reopened_is_repaired(&root, &a, &entry, &s);
        }
        // A root owned by another user is not used: a private copy, nothing written there.
        let foreign = d.path().join("foreign");
        std::fs::create_dir(&foreign).unwrap();
        std::fs::set_permissions(&foreign, std::fs::Permissions::from_mode(0o777)).unwrap();
        chown(&foreign);
        let u = unpacked(&foreign, &a, &s, &UnzipLimits::default()).unwrap();
        assert!(matches!(u, Unpacked::Private(_)), "{u:?}");
        assert_eq!(std::fs::read_dir(&foreign).unwrap().count(), 0);
    }

    #[test]
    fn manifest_paths_survive_any_name() {
        let mut m = Manifest {
            archive: "ab".repeat(32),
            ..Manifest::default()
        };
        m.dirs.insert("a dir/with %25 and\nnewline".into());
        m.files.insert(
            "a dir/with %25 and\nnewline/f ü\t.txt".into(),
            FileRecord {
                size: 3,
                sha256: "00".repeat(32),
                stamp: Stamp {
                    ino: 7,
                    mtime: (1, 2),
                    ctime: (-3, 999_999_999),
                },
            },
        );
        let text = m.render();
        assert_eq!(text.lines().count(), 4, "{text}");
        assert_eq!(Manifest::parse(&text).unwrap(), m);
        for bad in ["d ../up", "d /abs", "d a//b", "f 1 x 1 1 1 1 1", "d %zz"] {
            let t = format!("{MANIFEST_HEADER}\narchive x\n{bad}\n");
            assert_eq!(Manifest::parse(&t), Err(3), "{bad}");
        }
    }
}
