//! The unpack cache: each FMU archive is extracted once per machine, into a directory named
//! by the archive's SHA-256, and later opens (in this or any other process) reuse it.
//! Unzipping is most of an open (about 5 ms per MB of binary on our CI machine); a cache hit
//! costs the hash and a directory lookup.
//!
//! * Where: `DRAPE_FMU_CACHE` (a directory, or `off`), else `$XDG_CACHE_HOME/drape/fmu`,
//!   else `$HOME/.cache/drape/fmu`; with none of them, no cache.
//! * Safe to share between processes: an archive is extracted (with every check of
//!   [`unzip::extract`](super::unzip::extract)) into a private staging directory, which is
//!   then renamed into place, so a cache directory is complete or absent. Two processes
//!   extracting at once both succeed; one rename wins, the other uses the winner's copy.
//! * Not used for an FMU that declares `canBeInstantiatedOnlyOncePerProcess` (it needs a
//!   private copy per component, see `System::load`), nor under non-default unzip limits.
//! * The FMU's files are shared by every process that opens it: an FMU that writes into its
//!   own resources directory (FMI 2.0 gives it only `fmuResourceLocation` to read) must be
//!   run with `DRAPE_FMU_CACHE=off`.
//! * Bounded: after each insertion, entries beyond the [`KEEP`] most recently used that were
//!   last used more than [`EVICT_AGE`] ago are removed.

use super::unzip::{self, UnzipLimits};
use super::FmuError;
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

/// `archive` (whose SHA-256 is `sha256`) unpacked under `root`: the existing entry, or a new
/// one. The cache's own I/O failures (an unwritable root, a full disk while renaming) fall
/// back to a private extraction; a bad archive is an error either way.
pub fn unpacked(
    root: &Path,
    archive: &Path,
    sha256: &str,
    limits: &UnzipLimits,
) -> Result<Unpacked, FmuError> {
    let entry = root.join(sha256);
    if entry.join("modelDescription.xml").is_file() {
        touch(&entry);
        return Ok(Unpacked::Cached(entry));
    }
    let staging = std::fs::create_dir_all(root).and_then(|()| {
        tempfile::Builder::new()
            .prefix(".staging-")
            .tempdir_in(root)
    });
    let Ok(staging) = staging else {
        return private(archive, limits);
    };
    unzip::extract(archive, staging.path(), limits)?;
    match std::fs::rename(staging.path(), &entry) {
        Ok(()) => {
            // The directory now lives on as the entry; `TempDir` must not remove it.
            let _ = staging.keep();
            prune(root, &entry);
            Ok(Unpacked::Cached(entry))
        }
        // Another process renamed its copy first (the target exists and is not empty).
        Err(_) if entry.is_dir() => Ok(Unpacked::Cached(entry)),
        Err(_) => Ok(Unpacked::Private(staging)),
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
/// [`EVICT_AGE`], and staging directories left by killed processes. Never `keep` itself.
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
        super::super::file_sha256(p).unwrap()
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
}
