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

/// Largest inflated size of a description entry (`*.xml`, `*.ssd`, `*.ssv`, `*.ssm`), which
/// is parsed in memory: 16 MiB, 30 times our largest modelDescription.
pub const MAX_XML_ENTRY: u64 = 16 << 20;

/// The size limit of the entry called `name`.
fn entry_limit(name: &str, limits: &UnzipLimits) -> u64 {
    let lower = name.to_ascii_lowercase();
    let xml = [".xml", ".ssd", ".ssv", ".ssm"]
        .iter()
        .any(|e| lower.ends_with(e));
    if xml {
        limits.max_entry_size.min(MAX_XML_ENTRY)
    } else {
        limits.max_entry_size
    }
}

/// The first name listed twice in the archive's central directory. The zip reader keeps one
/// entry per name (the last), so duplicates must be found in the raw directory. Archives
/// too unusual to walk here (ZIP64, multi-disk) return `None`; the reader checks those.
fn duplicate_name(file: &mut File) -> std::io::Result<Option<String>> {
    use std::io::{Seek, SeekFrom};
    let len = file.seek(SeekFrom::End(0))?;
    let tail_len = len.min(65_557);
    file.seek(SeekFrom::Start(len - tail_len))?;
    let mut tail = vec![0u8; tail_len as usize];
    file.read_exact(&mut tail)?;
    let Some(eocd) = (0..tail.len().saturating_sub(21))
        .rev()
        .find(|&i| tail[i..i + 4] == [0x50, 0x4b, 0x05, 0x06])
    else {
        return Ok(None);
    };
    let u16_at = |b: &[u8], i: usize| u64::from(u16::from_le_bytes([b[i], b[i + 1]]));
    let u32_at =
        |b: &[u8], i: usize| u64::from(u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]));
    let (cd_size, cd_offset) = (u32_at(&tail, eocd + 12), u32_at(&tail, eocd + 16));
    if cd_offset == 0xFFFF_FFFF || cd_offset + cd_size > len || cd_size > 64 << 20 {
        return Ok(None);
    }
    file.seek(SeekFrom::Start(cd_offset))?;
    let mut cd = vec![0u8; cd_size as usize];
    file.read_exact(&mut cd)?;
    let mut seen = std::collections::HashSet::new();
    let mut i = 0;
    while i + 46 <= cd.len() && cd[i..i + 4] == [0x50, 0x4b, 0x01, 0x02] {
        let n = u16_at(&cd, i + 28) as usize;
        let skip = n + u16_at(&cd, i + 30) as usize + u16_at(&cd, i + 32) as usize;
        let Some(name) = cd.get(i + 46..i + 46 + n) else {
            break;
        };
        if !seen.insert(name.to_vec()) {
            return Ok(Some(String::from_utf8_lossy(name).into_owned()));
        }
        i += 46 + skip;
    }
    Ok(None)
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
    #[error("{archive}: entry {entry:?} appears more than once (which one counts is ambiguous)")]
    Duplicate { archive: PathBuf, entry: String },
    #[error("{archive}: not a regular file")]
    NotRegular { archive: PathBuf },
    #[error("{archive}: cannot write {path}: {source}")]
    Write {
        archive: PathBuf,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// `archive` exists and is a regular file (not a directory, device or FIFO).
pub fn check_regular(archive: &Path) -> Result<(), UnzipError> {
    let meta = std::fs::metadata(archive).map_err(|source| UnzipError::Io {
        archive: archive.to_owned(),
        source,
    })?;
    if meta.is_file() {
        Ok(())
    } else {
        Err(UnzipError::NotRegular {
            archive: archive.to_owned(),
        })
    }
}

/// Directories are created `rwxr-xr-x` and files `rw-r--r--` (less what the umask takes
/// away), whatever the umask allows: nobody but their owner may change an extracted FMU
/// (the unpack cache refuses entries that others could write).
fn create_dirs(path: &Path) -> std::io::Result<()> {
    use std::os::unix::fs::DirBuilderExt;
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o755)
        .create(path)
}

fn create_file(path: &Path) -> std::io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(0o644)
        .open(path)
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
    check_regular(archive)?;
    // Non-blocking, and checked again on the open handle: a name swapped for a FIFO after
    // the check above cannot make the open wait for a writer.
    let mut file = {
        use std::os::unix::fs::OpenOptionsExt;
        std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
            .open(archive)
            .map_err(io)?
    };
    if !file.metadata().map_err(io)?.is_file() {
        return Err(UnzipError::NotRegular {
            archive: archive.to_owned(),
        });
    }
    if let Some(entry) = duplicate_name(&mut file).map_err(io)? {
        return Err(UnzipError::Duplicate {
            archive: archive.to_owned(),
            entry,
        });
    }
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
    let mut seen = std::collections::HashSet::new();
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
        if !seen.insert(rel.clone()) && !entry.is_dir() {
            return Err(UnzipError::Duplicate {
                archive: archive.to_owned(),
                entry: name,
            });
        }
        let size = entry.size();
        let limit = entry_limit(&name, limits);
        if size > limit {
            return Err(UnzipError::EntryTooLarge {
                archive: archive.to_owned(),
                entry: name,
                limit,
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
            create_dirs(&out_path).map_err(write_err)?;
            continue;
        }
        if let Some(parent) = out_path.parent() {
            create_dirs(parent).map_err(write_err)?;
        }
        let entry = zip.by_index(i).map_err(zip_err)?;
        let mut out = create_file(&out_path).map_err(write_err)?;
        let limit = entry_limit(&name, limits);
        let mut limited = entry.take(limit + 1);
        let mut buf = [0u8; 64 * 1024];
        let mut entry_total: u64 = 0;
        loop {
            let n = limited.read(&mut buf).map_err(io)?;
            if n == 0 {
                break;
            }
            entry_total += n as u64;
            total += n as u64;
            if entry_total > limit {
                return Err(UnzipError::EntryTooLarge {
                    archive: archive.to_owned(),
                    entry: name,
                    limit,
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

    #[test]
    fn refuses_duplicate_entries_oversize_descriptions_and_devices() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("dup.fmu");
        {
            // The zip writer refuses duplicate names: write a second name of the same length
            // and patch it in the local and central headers.
            let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
            let o = zip::write::SimpleFileOptions::default();
            for (name, body) in [
                ("modelDescription.xml", &b"first"[..]),
                ("modelDescription.xmX", b"second"),
            ] {
                w.start_file(name, o).unwrap();
                w.write_all(body).unwrap();
            }
            let bytes = w.finish().unwrap().into_inner();
            let text = bytes
                .windows(20)
                .map(|w| w == b"modelDescription.xmX")
                .collect::<Vec<_>>();
            let mut bytes = bytes.clone();
            for (i, hit) in text.iter().enumerate() {
                if *hit {
                    bytes[i + 19] = b'l';
                }
            }
            std::fs::write(&p, bytes).unwrap();
        }
        let dest = dir.path().join("x");
        std::fs::create_dir(&dest).unwrap();
        let e = extract(&p, &dest, &UnzipLimits::default()).unwrap_err();
        assert!(
            matches!(&e, UnzipError::Duplicate { entry, .. } if entry == "modelDescription.xml"),
            "{e}"
        );
        assert!(
            !dest.join("modelDescription.xml").exists(),
            "nothing written"
        );
        // A description entry is capped at MAX_XML_ENTRY even if other entries may be larger
        // (a 17 MiB modelDescription of blanks compresses well below the ratio limit).
        let p = dir.path().join("big.fmu");
        {
            let mut w = zip::ZipWriter::new(File::create(&p).unwrap());
            let o = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Stored);
            w.start_file("modelDescription.xml", o).unwrap();
            w.write_all(&vec![b' '; (MAX_XML_ENTRY + 1) as usize])
                .unwrap();
            w.finish().unwrap();
        }
        let e = extract(&p, &dest, &UnzipLimits::default()).unwrap_err();
        assert!(
            e.to_string()
                .contains("inflates to more than 16777216 bytes"),
            "{e}"
        );
        let e = extract(Path::new("/dev/zero"), &dest, &UnzipLimits::default()).unwrap_err();
        assert!(matches!(e, UnzipError::NotRegular { .. }), "{e}");
    }
}
