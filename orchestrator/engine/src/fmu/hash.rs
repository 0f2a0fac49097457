//! Content hashes, SHA-256 in lower-case hex: of files (the unpack cache's keys, the archives'
//! identities in plans) and of bytes (the scale-out's plan identity and per-run checksums).

use std::path::Path;

use sha2::Digest;

/// SHA-256 of a file.
pub fn file_sha256(path: &Path) -> std::io::Result<String> {
    let mut hasher = sha2::Sha256::new();
    let mut f = std::fs::File::open(path)?;
    std::io::copy(&mut f, &mut hasher)?;
    Ok(hex(&hasher.finalize()))
}

/// SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&sha2::Sha256::digest(bytes))
}

fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        let _ = write!(s, "{b:02x}");
    }
    s
}
