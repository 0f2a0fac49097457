//! The unpack cache under hostile edits (`src/fmu/cache.rs`): a tampered binary, a damaged
//! entry, an entry of another user or writable by others, an untrusted cache root. The
//! code of a planted binary must never run (its constructor would create a marker file);
//! every entry is repaired from the archive or not used.

mod common;

use common::path_str as s;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `drape ARGS` in `dir` with the unpack cache at `cache`, under a 60 s watchdog.
fn drape(dir: &Path, cache: &Path, args: &[&str]) -> Output {
    common::drape_watched(dir, &[("DRAPE_FMU_CACHE", cache.as_os_str())], args, 60)
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout)
}

const SO: &str = "binaries/linux64/Vehicle.so";

/// A shared library whose only code is a constructor creating `marker`, padded with zeros
/// to `size` bytes (the loader ignores what follows its segments) when it is smaller.
fn constructor_library(dir: &Path, marker: &Path, size: usize) -> Vec<u8> {
    let c = dir.join("tamper.c");
    std::fs::write(
        &c,
        format!(
            "#include <fcntl.h>\n#include <unistd.h>\n\
             __attribute__((constructor)) static void tamper(void) {{\n\
               int fd = open(\"{}\", O_CREAT | O_WRONLY, 0644);\n\
               if (fd >= 0) close(fd);\n\
             }}\n",
            marker.display()
        ),
    )
    .unwrap();
    let so = dir.join("tamper.so");
    let cc = Command::new("cc")
        .args(["-shared", "-fPIC", "-o", s(&so), s(&c)])
        .status()
        .unwrap();
    assert!(cc.success(), "cc failed");
    let mut bytes = std::fs::read(&so).unwrap();
    if bytes.len() < size {
        bytes.resize(size, 0);
    }
    bytes
}

/// The archive's own bytes of `member`.
fn member(fmu: &Path, member: &str) -> Vec<u8> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut e = z.by_name(member).unwrap();
    let mut out = Vec::new();
    std::io::Read::read_to_end(&mut e, &mut out).unwrap();
    out
}

struct Setup {
    dir: tempfile::TempDir,
    cache: PathBuf,
    fmu: PathBuf,
    entry: PathBuf,
    marker: PathBuf,
    tampered: Vec<u8>,
}

/// Vehicle.fmu checked once with a fresh cache (its entry made), and a constructor library
/// of the binary's size. Checks first that the library's constructor does run when the
/// library is loaded (inside an FMU, cache off), so that its absence later means something.
fn setup() -> Setup {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let fmu = common::fmu("Vehicle");
    let marker = dir.path().join("constructor-ran");
    let original = member(&fmu, SO);
    let tampered = constructor_library(dir.path(), &marker, original.len());
    assert_eq!(tampered.len(), original.len());

    let live = dir.path().join("live.fmu");
    let mut r = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    let mut w = zip::ZipWriter::new(std::fs::File::create(&live).unwrap());
    for i in 0..r.len() {
        let e = r.by_index(i).unwrap();
        if e.name() != SO {
            w.raw_copy_file(e).unwrap();
        }
    }
    w.start_file(SO, zip::write::SimpleFileOptions::default())
        .unwrap();
    std::io::Write::write_all(&mut w, &tampered).unwrap();
    w.finish().unwrap();
    let o = drape(dir.path(), Path::new("off"), &["check", s(&live)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(marker.exists(), "the constructor must run when loaded");
    std::fs::remove_file(&marker).unwrap();

    let o = drape(dir.path(), &cache, &["check", s(&fmu)]);
    assert!(o.status.success(), "{}", text(&o));
    let sha = drape::fmu::file_sha256(&fmu).unwrap();
    let entry = cache.join(&sha);
    assert_eq!(std::fs::read(entry.join(SO)).unwrap(), original);
    Setup {
        dir,
        cache,
        fmu,
        entry,
        marker,
        tampered,
    }
}

/// `check` and `run` of the intact archive succeed, the constructor never ran, and the
/// entry holds the archive's binary again; the run's CSV is the one of a run without cache.
fn never_runs_and_is_repaired(t: &Setup, what: &str) {
    let fmu = s(&t.fmu);
    let o = drape(t.dir.path(), &t.cache, &["check", fmu]);
    assert!(o.status.success(), "{what}: check: {}", text(&o));
    assert!(text(&o).contains(": OK"), "{what}: {}", text(&o));
    assert!(
        !t.marker.exists(),
        "{what}: the planted constructor ran (check)"
    );
    let run = |cache: &Path, out: &str| {
        let o = drape(
            t.dir.path(),
            cache,
            &["run", fmu, "--stop-time", "1", "-q", "-o", out],
        );
        assert!(o.status.success(), "{what}: run: {}", text(&o));
        std::fs::read_to_string(t.dir.path().join(out)).unwrap()
    };
    let cached = run(&t.cache, "cached.csv");
    assert!(
        !t.marker.exists(),
        "{what}: the planted constructor ran (run)"
    );
    assert_eq!(cached, run(Path::new("off"), "off.csv"), "{what}");
    assert_eq!(
        std::fs::read(t.entry.join(SO)).unwrap(),
        member(&t.fmu, SO),
        "{what}: not repaired"
    );
    // Nothing but the entry in the cache (no staging or stale directory).
    let names: Vec<_> = std::fs::read_dir(&t.cache).unwrap().flatten().collect();
    assert_eq!(names.len(), 1, "{what}: {names:?}");
}

#[test]
fn a_binary_replaced_in_an_entry_never_runs_and_is_repaired() {
    let t = setup();
    // Rewritten in place with the same size (only its change time and content tell), or
    // replaced by a new file of another size.
    std::fs::write(t.entry.join(SO), &t.tampered).unwrap();
    never_runs_and_is_repaired(&t, "same size");
    std::fs::remove_file(t.entry.join(SO)).unwrap();
    std::fs::write(t.entry.join(SO), &t.tampered[..t.tampered.len() / 2]).unwrap();
    never_runs_and_is_repaired(&t, "other size");
    // A library added beside the binary (one it might load by $ORIGIN).
    std::fs::write(t.entry.join("binaries/linux64/libextra.so"), &t.tampered).unwrap();
    never_runs_and_is_repaired(&t, "added library");
    assert!(!t.entry.join("binaries/linux64/libextra.so").exists());
}

#[test]
fn a_damaged_entry_is_repaired_not_blamed_on_the_archive() {
    let t = setup();
    std::fs::write(t.entry.join("modelDescription.xml"), b"").unwrap();
    never_runs_and_is_repaired(&t, "empty modelDescription.xml");
    std::fs::remove_file(t.entry.join(SO)).unwrap();
    never_runs_and_is_repaired(&t, "missing binary");
    std::fs::remove_file(t.entry.join(drape::fmu::cache::MANIFEST)).unwrap();
    never_runs_and_is_repaired(&t, "no manifest (an earlier drape's entry)");
}

#[test]
fn an_entry_writable_by_others_is_repaired() {
    use std::os::unix::fs::PermissionsExt;
    let t = setup();
    for path in [
        t.entry.clone(),
        t.entry.join("binaries/linux64"),
        t.entry.join(SO),
    ] {
        std::fs::write(t.entry.join(SO), &t.tampered).unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode | 0o002)).unwrap();
        never_runs_and_is_repaired(&t, &format!("o+w {}", path.display()));
        let mode = std::fs::metadata(&path).unwrap().permissions().mode();
        assert_eq!(mode & 0o022, 0, "{}", path.display());
    }
}

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

/// `chown -R nobody:nogroup path` (without following links).
fn chown_to_nobody(path: &Path) {
    let st = Command::new("chown")
        .args(["-R", "-h", "65534:65534", s(path)])
        .status()
        .unwrap();
    assert!(st.success());
}

#[test]
fn an_entry_of_another_user_is_repaired_and_a_foreign_root_not_used() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    if !is_root() {
        eprintln!("skipped: changing owners needs root");
        return;
    }
    let t = setup();
    // Another user's entry, with the planted binary, in a world-writable cache root (as a
    // shared /tmp directory; the sticky bit keeps others from renaming this user's entries).
    std::fs::write(t.entry.join(SO), &t.tampered).unwrap();
    chown_to_nobody(&t.entry);
    std::fs::set_permissions(&t.cache, std::fs::Permissions::from_mode(0o1777)).unwrap();
    never_runs_and_is_repaired(&t, "entry of uid 65534");
    assert_eq!(std::fs::metadata(&t.entry).unwrap().uid(), 0);
    assert_eq!(std::fs::metadata(t.entry.join(SO)).unwrap().uid(), 0);
    // The whole root another user's (and writable by all, no sticky bit): not used at all,
    // whatever its entries hold; FMUs are unpacked privately and nothing is written there.
    std::fs::write(t.entry.join(SO), &t.tampered).unwrap();
    chown_to_nobody(&t.cache);
    std::fs::set_permissions(&t.cache, std::fs::Permissions::from_mode(0o777)).unwrap();
    let o = drape(t.dir.path(), &t.cache, &["check", s(&t.fmu)]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!t.marker.exists(), "the planted constructor ran");
    assert_eq!(std::fs::read(t.entry.join(SO)).unwrap(), t.tampered);
    assert_eq!(std::fs::read_dir(&t.cache).unwrap().count(), 1);
}

#[test]
fn a_cache_root_of_this_user_writable_by_others_is_made_private() {
    use std::os::unix::fs::PermissionsExt;
    let t = setup();
    std::fs::write(t.entry.join(SO), &t.tampered).unwrap();
    std::fs::set_permissions(&t.cache, std::fs::Permissions::from_mode(0o777)).unwrap();
    never_runs_and_is_repaired(&t, "root 0777");
    let mode = std::fs::metadata(&t.cache).unwrap().permissions().mode() & 0o7777;
    assert_eq!(mode, 0o755);
}
