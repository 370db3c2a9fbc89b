//! Reading what a user names on the command line without trusting it to be a
//! file of sane size: a device such as /dev/zero never ends, and a read into
//! memory of it would take the machine's memory.

use std::io::Read;
use std::path::Path;

/// The most a parameter file may hold.
pub const TEXT_LIMIT: u64 = 16 << 20;

/// Reads at most `limit` bytes of `path` (a file, a pipe such as `<(...)`);
/// more is an error saying so.
pub fn read_limited(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    let mut out = Vec::new();
    std::fs::File::open(path)?
        .take(limit + 1)
        .read_to_end(&mut out)?;
    if out.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!("larger than {} MiB: not a file of this kind", limit >> 20),
        ));
    }
    Ok(out)
}

/// A text file of at most [`TEXT_LIMIT`] bytes, as UTF-8.
pub fn read_text(path: &Path) -> std::io::Result<String> {
    String::from_utf8(read_limited(path, TEXT_LIMIT)?)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}

/// Refuses a path that is not a regular file (a device, a folder), for
/// readers that take a file whole, whatever its size.
pub fn require_regular_file(path: &Path) -> std::io::Result<()> {
    let meta = std::fs::metadata(path)?;
    if meta.is_file() {
        Ok(())
    } else {
        Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            if meta.is_dir() {
                "a folder, not a file"
            } else {
                "not a regular file"
            },
        ))
    }
}
