//! Why a task is refused, and the helpers that word it: every error names the file, and the
//! key or the line.

/// Why a task file was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TaskError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A run's output (its streamed log) could not be written or replaced.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax, an unknown or missing key, a wrong type.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong (names the key).
        message: String,
    },
    /// A value that parses but is not valid (names the phase and key).
    #[error("{path}: {key}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// The key, e.g. `phases[0].position[0].stiffness`.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// What names a task in its errors: its file (or the origin given), whatever its world.
pub(crate) trait Origin {
    /// The file or origin, as errors show it.
    fn shown(&self) -> String;
}

/// An [`TaskError::Invalid`] for `key` of `task`.
pub(crate) fn invalid(task: &impl Origin, key: String, e: impl std::fmt::Display) -> TaskError {
    TaskError::Invalid {
        path: task.shown(),
        key,
        message: e.to_string(),
    }
}

/// A [`TaskError::Invalid`] for `key` of `spec`: for a back end that refuses what a task
/// file asks (the file and the key named, as the task layer's own errors name them).
pub fn invalid_key<E: crate::Environment>(
    spec: &crate::TaskSpec<E>,
    key: &str,
    e: impl std::fmt::Display,
) -> TaskError {
    invalid(spec, key.to_owned(), e)
}

/// A number for a message: plain when moderate, in exponent form when huge or tiny.
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Every entry of `v` (the value of `key`) finite.
pub(crate) fn finite(task: &impl Origin, key: &str, v: &[f64]) -> Result<(), TaskError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(invalid(
            task,
            key.into(),
            format!("entry {i} is {}, not a finite number", v[i]),
        )),
    }
}

/// The 1-based line and column of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}
