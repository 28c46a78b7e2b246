//! FNV-1a 64 hashes of a dataset's parts: of a value's canonical JSON (the sweep, the model), of a
//! file's bytes, and of bytes as they are copied ([`hash_open`]), written `fnv1a64:` + 16 hex
//! digits. Not cryptographic: they tell a changed or mixed-up file, not a forged one.

use crate::error::{Error, Result};
use serde::Serialize;
use std::io::Write;
use std::path::Path;

/// FNV-1a 64-bit hash of `value`'s JSON (serde_json writes struct fields in declaration order and
/// maps sorted, so the text is canonical for our types).
pub fn hash<T: Serialize>(value: &T) -> String {
    let text = serde_json::to_string(value).unwrap_or_default();
    fnv_text(fnv1a64(FNV_OFFSET, text.as_bytes()))
}

/// FNV-1a 64 offset basis (the hash of nothing).
pub const FNV_OFFSET: u64 = 0xcbf29ce484222325;

/// FNV-1a 64 of `bytes`, continuing from `h` (start at [`FNV_OFFSET`]; feed a stream in pieces).
pub fn fnv1a64(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// The written form of a hash: `fnv1a64:` + 16 hex digits.
pub fn fnv_text(h: u64) -> String {
    format!("fnv1a64:{h:016x}")
}

/// FNV-1a 64 of a file's bytes, streamed.
pub fn file_hash(path: &Path) -> Result<String> {
    let f = std::fs::File::open(path).map_err(Error::io(path))?;
    hash_open(&f, &mut std::io::sink()).map_err(Error::io(path))
}

/// FNV-1a 64 of the bytes of the open file `f` from its start to its end, each byte also
/// written to `w` (so what is copied is what is hashed).
pub fn hash_open(f: &std::fs::File, w: &mut dyn Write) -> std::io::Result<String> {
    use std::io::{Read, Seek};
    let mut r = f;
    r.seek(std::io::SeekFrom::Start(0))?;
    let mut h = FNV_OFFSET;
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = r.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h = fnv1a64(h, &buf[..n]);
        w.write_all(&buf[..n])?;
    }
    Ok(fnv_text(h))
}
