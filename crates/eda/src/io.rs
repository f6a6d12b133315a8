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

/// The text of the regular file at `path`, refused when it is not a regular file or longer
/// than `max_bytes`.
pub fn read_text(path: &Path, max_bytes: u64) -> Result<String> {
    let io = |error| Error::Io {
        path: path.to_owned(),
        error,
    };
    let refuse = |why: String| io(std::io::Error::new(std::io::ErrorKind::InvalidInput, why));
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(refuse("not a regular file".into()));
    }
    if meta.len() > max_bytes {
        return Err(refuse(format!(
            "{} bytes is more than the {max_bytes} an input may have",
            meta.len()
        )));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    // the size may grow after the check: read one byte past the bound at most
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > max_bytes {
        return Err(refuse(format!(
            "more than the {max_bytes} bytes an input may have"
        )));
    }
    String::from_utf8(bytes).map_err(|e| refuse(format!("not UTF-8 text: {e}")))
}
