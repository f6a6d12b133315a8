//! The one error type of the core crate.

use std::path::PathBuf;

/// Everything that can go wrong while building models, primitives and controllers.
///
/// Variants name what went wrong; messages name the element, file, line or key involved.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read.
    #[error("cannot read {path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause (in the message; not a separate source, so that it is said once).
        error: std::io::Error,
    },
    /// The URDF is not well-formed XML or misses a required element or attribute.
    #[error("{origin}:{line}: {message}")]
    Urdf {
        /// The file (or `<string>`).
        origin: String,
        /// 1-based line number of the element.
        line: u32,
        /// What is wrong.
        message: String,
    },
    /// A joint names a parent or child link that does not exist.
    #[error("{origin}: joint '{joint}' names {role} link '{link}', which is not defined{hint}")]
    MissingLink {
        /// The file.
        origin: String,
        /// The joint.
        joint: String,
        /// "parent" or "child".
        role: &'static str,
        /// The missing link.
        link: String,
        /// A suggestion or empty.
        hint: String,
    },
    /// The links do not form a tree (a link with two parents, a loop, or several roots).
    #[error("{origin}: {message}")]
    NotATree {
        /// The file.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// An inertial element is not physical.
    #[error("link '{link}': {message}")]
    BadInertia {
        /// The link.
        link: String,
        /// What is wrong.
        message: String,
    },
    /// A frame or link name that the model does not have.
    #[error("unknown frame '{name}'{hint}")]
    UnknownFrame {
        /// The name asked for.
        name: String,
        /// A suggestion (", did you mean 'x'?") and the frames there are.
        hint: String,
    },
    /// A frame name that already exists.
    #[error("frame '{0}' already exists")]
    DuplicateFrame(String),
    /// A numeric input that is NaN, infinite, or outside its valid range.
    #[error("invalid {what}: {message}")]
    InvalidValue {
        /// The quantity.
        what: String,
        /// What is wrong.
        message: String,
    },
    /// A vector of the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    DimensionMismatch {
        /// The quantity.
        what: String,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// A CSV file with a bad value, header or shape.
    #[error("{path}:{line}: {message}")]
    Csv {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong (names the column).
        message: String,
    },
    /// A least-squares system without a unique solution.
    #[error("singular regression: {0}")]
    SingularRegression(String),
    /// A JSON model that does not parse or is inconsistent.
    #[error("{origin}: {message}")]
    BadModelFile {
        /// The file.
        origin: String,
        /// What is wrong.
        message: String,
    },
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// ", did you mean 'x'?" for the closest candidate within a small edit distance, else "".
pub fn did_you_mean<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    let best = candidates
        .map(|c| (edit_distance(name, c), c))
        .min_by_key(|(d, _)| *d);
    match best {
        Some((d, c)) if d <= 2.max(name.len() / 3) => format!(", did you mean '{c}'?"),
        _ => String::new(),
    }
}

/// Levenshtein distance between two strings (by chars).
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The hint of an unknown frame: the nearest name, then the names there are (the first 40).
pub fn frames_hint<'a>(name: &str, names: impl Iterator<Item = &'a str> + Clone) -> String {
    let near = did_you_mean(name, names.clone());
    let all: Vec<&str> = names.collect();
    let shown = all.iter().take(40).copied().collect::<Vec<_>>().join(", ");
    let more = if all.len() > 40 { ", …" } else { "" };
    format!("{near} (the frames are: {shown}{more})")
}
