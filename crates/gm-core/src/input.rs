//! Reading input files: only regular files, and only up to [`MAX_INPUT_BYTES`],
//! so that a device, a FIFO or a huge file is refused at once instead of
//! blocking or exhausting memory.

use std::io::Read as _;
use std::path::Path;

/// The largest scene or plan file, or text, that is read: 64 MiB.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// Why a file was not read.
#[derive(Debug)]
pub enum ReadFailure {
    /// The system could not open or read it (missing, permissions).
    Io(std::io::Error),
    /// It is not something to read as input: not a regular file, too large,
    /// or not UTF-8 text.
    Refused(String),
}

/// Reads the text of the regular file at `path`, at most `limit` bytes.
pub fn read_text(path: &Path, limit: u64) -> Result<String, ReadFailure> {
    // `metadata` does not open the file, so a FIFO without a writer cannot block.
    let meta = std::fs::metadata(path).map_err(ReadFailure::Io)?;
    check_kind(&meta)?;
    check_len(meta.len(), limit)?;
    let file = std::fs::File::open(path).map_err(ReadFailure::Io)?;
    // The path may have been replaced between the two looks.
    let meta = file.metadata().map_err(ReadFailure::Io)?;
    check_kind(&meta)?;
    check_len(meta.len(), limit)?;
    let mut bytes = Vec::new();
    bytes.try_reserve_exact(meta.len() as usize).map_err(|_| {
        ReadFailure::Refused(format!("cannot reserve {} bytes to read it", meta.len()))
    })?;
    // One byte over the limit tells a file that grew while being read.
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(ReadFailure::Io)?;
    check_len(bytes.len() as u64, limit)?;
    String::from_utf8(bytes).map_err(|e| {
        ReadFailure::Refused(format!(
            "is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Refuses text longer than `limit` bytes.
pub fn check_text_len(text: &str, limit: u64) -> Result<(), String> {
    check_len(text.len() as u64, limit).map_err(|e| match e {
        ReadFailure::Refused(r) => r,
        ReadFailure::Io(e) => e.to_string(),
    })
}

fn check_len(len: u64, limit: u64) -> Result<(), ReadFailure> {
    if len > limit {
        Err(ReadFailure::Refused(format!(
            "is over the input limit of {limit} bytes ({len} bytes or more)"
        )))
    } else {
        Ok(())
    }
}

fn check_kind(meta: &std::fs::Metadata) -> Result<(), ReadFailure> {
    if meta.is_file() {
        return Ok(());
    }
    let kind = if meta.is_dir() {
        "a directory"
    } else {
        kind_of_special(meta)
    };
    Err(ReadFailure::Refused(format!(
        "is {kind}, not a regular file"
    )))
}

#[cfg(unix)]
fn kind_of_special(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    let t = meta.file_type();
    if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "a special file"
    }
}

#[cfg(not(unix))]
fn kind_of_special(_: &std::fs::Metadata) -> &'static str {
    "a special file"
}
