//! Reading input files with bounds: a regular file, at most so many bytes, UTF-8. A FIFO, a
//! device (`/dev/zero`) or a file larger than the bound is refused before it is read.

use std::io::Read;
use std::path::Path;

use crate::{Error, Result};

/// The largest input file (task, demonstration, URDF, model) eda reads: 256 MiB.
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// The largest log eda reads back (`eda plot`, `eda calibrate`): 2 GiB (a run's longest log,
/// a million ticks of some 80 columns, is under 1 GiB).
pub const MAX_LOG_BYTES: u64 = 2 << 30;

/// A log's text (`eda plot`, `eda calibrate`): the file at `path` as [`read_text`] reads it
/// with [`MAX_LOG_BYTES`], or, when its name ends in `.gz`, gunzipped (`eda run --gzip-logs`
/// writes `log.csv.gz`; `gzip log.csv` does too), the decompressed text bounded the same.
pub fn read_log(path: &Path) -> Result<String> {
    if path.extension().is_none_or(|e| e != "gz") {
        return read_text(path, MAX_LOG_BYTES);
    }
    let refuse = |why: String| refused(path, why);
    let (file, _) = open_regular(path)?;
    let mut bytes = Vec::new();
    // a gzip bomb stops one byte past the bound
    flate2::read::GzDecoder::new(file.take(MAX_LOG_BYTES + 1))
        .take(MAX_LOG_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| refuse(format!("not a whole gzip file: {e}")))?;
    if bytes.len() as u64 > MAX_LOG_BYTES {
        return Err(refuse(format!(
            "more than the {MAX_LOG_BYTES} bytes a log may have, decompressed"
        )));
    }
    String::from_utf8(bytes).map_err(|e| refuse(format!("not UTF-8 text once gunzipped: {e}")))
}

/// The text of the regular file at `path`, refused when it is not a regular file or longer
/// than `max_bytes`.
pub fn read_text(path: &Path, max_bytes: u64) -> Result<String> {
    let refuse = |why: String| refused(path, why);
    let (file, len) = open_regular(path)?;
    if len > max_bytes {
        return Err(refuse(format!(
            "{len} bytes is more than the {max_bytes} an input may have"
        )));
    }
    // the size may grow after the check: read one byte past the bound at most
    let mut bytes = Vec::with_capacity(len as usize);
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|error| Error::Io {
            path: path.to_owned(),
            error,
        })?;
    if bytes.len() as u64 > max_bytes {
        return Err(refuse(format!(
            "more than the {max_bytes} bytes an input may have"
        )));
    }
    String::from_utf8(bytes).map_err(|e| refuse(format!("not UTF-8 text: {e}")))
}

/// The regular file at `path`, open for reading, and its length; a FIFO, a device or a folder
/// is refused before it is opened.
fn open_regular(path: &Path) -> Result<(std::fs::File, u64)> {
    let io = |error| Error::Io {
        path: path.to_owned(),
        error,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(refused(path, "not a regular file".into()));
    }
    Ok((std::fs::File::open(path).map_err(io)?, meta.len()))
}

/// Input at `path` refused for `why`.
fn refused(path: &Path, why: String) -> Error {
    Error::Io {
        path: path.to_owned(),
        error: std::io::Error::new(std::io::ErrorKind::InvalidInput, why),
    }
}
