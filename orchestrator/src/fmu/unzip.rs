//! Safe extraction of FMU and SSP archives.
//!
//! Every entry is checked before anything is written: no absolute paths or `..` components
//! (path traversal), no symbolic links, a bounded number of entries, a bounded size per entry
//! and in total (counted on the bytes actually inflated, not the sizes the archive claims),
//! and a bounded compression ratio for large entries (zip bombs).

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Limits applied while extracting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnzipLimits {
    /// Maximum number of entries.
    pub max_entries: usize,
    /// Maximum inflated size of one entry, bytes.
    pub max_entry_size: u64,
    /// Maximum inflated size of all entries, bytes.
    pub max_total_size: u64,
    /// Maximum inflated/compressed ratio of an entry larger than `ratio_min_size`.
    pub max_ratio: u64,
    /// Entries smaller than this are exempt from the ratio check (tiny files compress well).
    pub ratio_min_size: u64,
}

impl Default for UnzipLimits {
    /// 10 000 entries, 512 MiB per entry, 1 GiB in total, ratio 200:1 above 1 MiB.
    /// Deflate cannot exceed about 1032:1; real FMU binaries and XML compress 3–20:1.
    fn default() -> Self {
        UnzipLimits {
            max_entries: 10_000,
            max_entry_size: 512 << 20,
            max_total_size: 1 << 30,
            max_ratio: 200,
            ratio_min_size: 1 << 20,
        }
    }
}

/// Why an archive was refused.
#[derive(Debug, thiserror::Error)]
pub enum UnzipError {
    #[error("{archive}: cannot read: {source}")]
    Io {
        archive: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{archive}: not a valid zip archive: {source}")]
    Zip {
        archive: PathBuf,
        #[source]
        source: zip::result::ZipError,
    },
    #[error("{archive}: entry {entry:?} would be written outside the extraction directory (path traversal)")]
    PathTraversal { archive: PathBuf, entry: String },
    #[error("{archive}: entry {entry:?} is a symbolic link, which archives may not contain")]
    Symlink { archive: PathBuf, entry: String },
    #[error("{archive}: {count} entries, more than the limit of {limit}")]
    TooManyEntries {
        archive: PathBuf,
        count: usize,
        limit: usize,
    },
    #[error("{archive}: entry {entry:?} inflates to more than {limit} bytes")]
    EntryTooLarge {
        archive: PathBuf,
        entry: String,
        limit: u64,
    },
    #[error("{archive}: the archive inflates to more than {limit} bytes in total")]
    TotalTooLarge { archive: PathBuf, limit: u64 },
    #[error("{archive}: entry {entry:?} claims a compression ratio of {ratio}:1 (limit {limit}:1): refusing a possible zip bomb")]
    ZipBomb {
        archive: PathBuf,
        entry: String,
        ratio: u64,
        limit: u64,
    },
    #[error("{archive}: cannot write {path}: {source}")]
    Write {
        archive: PathBuf,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Extracts `archive` into the existing directory `dest` under `limits`.
/// Returns the relative paths of the files written.
pub fn extract(
    archive: &Path,
    dest: &Path,
    limits: &UnzipLimits,
) -> Result<Vec<PathBuf>, UnzipError> {
    let io = |source| UnzipError::Io {
        archive: archive.to_owned(),
        source,
    };
    let zip_err = |source| UnzipError::Zip {
        archive: archive.to_owned(),
        source,
    };
    let file = File::open(archive).map_err(io)?;
    let mut zip = zip::ZipArchive::new(file).map_err(zip_err)?;
    if zip.len() > limits.max_entries {
        return Err(UnzipError::TooManyEntries {
            archive: archive.to_owned(),
            count: zip.len(),
            limit: limits.max_entries,
        });
    }

    // Pass 1: check every entry's name, type and claimed sizes before writing anything.
    let mut plan = Vec::with_capacity(zip.len());
    for i in 0..zip.len() {
        let entry = zip.by_index_raw(i).map_err(zip_err)?;
        let name = String::from_utf8_lossy(entry.name_raw()).into_owned();
        let rel = match entry.enclosed_name() {
            Some(p) if !name.contains('\\') && !name.starts_with('/') => p,
            _ => {
                return Err(UnzipError::PathTraversal {
                    archive: archive.to_owned(),
                    entry: name,
                })
            }
        };
        if let Some(mode) = entry.unix_mode() {
            if mode & 0o170000 == 0o120000 {
                return Err(UnzipError::Symlink {
                    archive: archive.to_owned(),
                    entry: name,
                });
            }
        }
        let size = entry.size();
        if size > limits.max_entry_size {
            return Err(UnzipError::EntryTooLarge {
                archive: archive.to_owned(),
                entry: name,
                limit: limits.max_entry_size,
            });
        }
        if size >= limits.ratio_min_size {
            let ratio = size / entry.compressed_size().max(1);
            if ratio > limits.max_ratio {
                return Err(UnzipError::ZipBomb {
                    archive: archive.to_owned(),
                    entry: name,
                    ratio,
                    limit: limits.max_ratio,
                });
            }
        }
        plan.push((i, rel, entry.is_dir(), name));
    }

    // Pass 2: inflate, counting the bytes actually produced (claimed sizes may lie).
    let mut total: u64 = 0;
    let mut written = Vec::new();
    for (i, rel, is_dir, name) in plan {
        let out_path = dest.join(&rel);
        let write_err = |source| UnzipError::Write {
            archive: archive.to_owned(),
            path: out_path.clone(),
            source,
        };
        if is_dir {
            std::fs::create_dir_all(&out_path).map_err(write_err)?;
            continue;
        }
        if let Some(parent) = out_path.parent() {
            std::fs::create_dir_all(parent).map_err(write_err)?;
        }
        let entry = zip.by_index(i).map_err(zip_err)?;
        let mut out = File::create(&out_path).map_err(write_err)?;
        let mut limited = entry.take(limits.max_entry_size + 1);
        let mut buf = [0u8; 64 * 1024];
        let mut entry_total: u64 = 0;
        loop {
            let n = limited.read(&mut buf).map_err(io)?;
            if n == 0 {
                break;
            }
            entry_total += n as u64;
            total += n as u64;
            if entry_total > limits.max_entry_size {
                return Err(UnzipError::EntryTooLarge {
                    archive: archive.to_owned(),
                    entry: name,
                    limit: limits.max_entry_size,
                });
            }
            if total > limits.max_total_size {
                return Err(UnzipError::TotalTooLarge {
                    archive: archive.to_owned(),
                    limit: limits.max_total_size,
                });
            }
            out.write_all(&buf[..n]).map_err(write_err)?;
        }
        written.push(rel);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use zip::write::SimpleFileOptions;

    fn make_zip(path: &Path, entries: &[(&str, &[u8])]) {
        let f = File::create(path).unwrap();
        let mut w = zip::ZipWriter::new(f);
        for (name, data) in entries {
            w.start_file(*name, SimpleFileOptions::default()).unwrap();
            w.write_all(data).unwrap();
        }
        w.finish().unwrap();
    }

    #[test]
    fn extracts_a_normal_archive() {
        let dir = tempfile::tempdir().unwrap();
        let zip = dir.path().join("a.zip");
        make_zip(&zip, &[("a/b.txt", b"hello"), ("c.txt", b"x")]);
        let dest = dir.path().join("out");
        std::fs::create_dir(&dest).unwrap();
        let files = extract(&zip, &dest, &UnzipLimits::default()).unwrap();
        assert_eq!(files.len(), 2);
        assert_eq!(std::fs::read(dest.join("a/b.txt")).unwrap(), b"hello");
    }

    #[test]
    fn refuses_path_traversal() {
        let dir = tempfile::tempdir().unwrap();
        for bad in ["../evil.txt", "a/../../evil.txt", "/abs.txt"] {
            let zip = dir.path().join("t.zip");
            make_zip(&zip, &[("ok.txt", b"1"), (bad, b"evil")]);
            let dest = dir.path().join("out");
            std::fs::create_dir_all(&dest).unwrap();
            let err = extract(&zip, &dest, &UnzipLimits::default()).unwrap_err();
            assert!(
                matches!(&err, UnzipError::PathTraversal { entry, .. } if entry == bad),
                "{bad}: {err}"
            );
            // nothing at all was written, not even the good entry
            assert!(!dest.join("ok.txt").exists());
            assert!(!dir.path().join("evil.txt").exists());
        }
    }

    #[test]
    fn refuses_zip_bombs_and_oversize_entries() {
        let dir = tempfile::tempdir().unwrap();
        let zip = dir.path().join("bomb.zip");
        let zeros = vec![0u8; 8 << 20];
        make_zip(&zip, &[("zeros.bin", &zeros)]);
        let dest = dir.path().join("out");
        std::fs::create_dir_all(&dest).unwrap();
        let err = extract(&zip, &dest, &UnzipLimits::default()).unwrap_err();
        assert!(matches!(err, UnzipError::ZipBomb { .. }), "{err}");

        let limits = UnzipLimits {
            max_entry_size: 1000,
            ..UnzipLimits::default()
        };
        let zip2 = dir.path().join("big.zip");
        make_zip(&zip2, &[("big.bin", &[7u8; 2000])]);
        let err = extract(&zip2, &dest, &limits).unwrap_err();
        assert!(matches!(err, UnzipError::EntryTooLarge { .. }), "{err}");

        let limits = UnzipLimits {
            max_total_size: 1500,
            ..UnzipLimits::default()
        };
        let zip3 = dir.path().join("total.zip");
        make_zip(&zip3, &[("a.bin", &[1u8; 1000]), ("b.bin", &[2u8; 1000])]);
        let err = extract(&zip3, &dest, &limits).unwrap_err();
        assert!(matches!(err, UnzipError::TotalTooLarge { .. }), "{err}");
    }

    #[test]
    fn refuses_garbage() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.fmu");
        std::fs::write(&p, b"this is not a zip").unwrap();
        let err = extract(&p, dir.path(), &UnzipLimits::default()).unwrap_err();
        assert!(matches!(err, UnzipError::Zip { .. }), "{err}");
    }
}
