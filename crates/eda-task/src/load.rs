//! Reading task files: TOML text into a [`TaskSpec`], with errors that name the file, the
//! line and the key (and suggest the key meant when one is unknown).

use std::path::{Path, PathBuf};

use crate::schema::TaskSpec;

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

/// An [`TaskError::Invalid`] for `key` of `spec`.
pub(crate) fn invalid(spec: &TaskSpec, key: String, e: impl std::fmt::Display) -> TaskError {
    TaskError::Invalid {
        path: if spec.origin.is_empty() {
            spec.base_dir.display().to_string()
        } else {
            spec.origin.clone()
        },
        key,
        message: e.to_string(),
    }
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
pub(crate) fn finite(spec: &TaskSpec, key: &str, v: &[f64]) -> Result<(), TaskError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(invalid(
            spec,
            key.into(),
            format!("entry {i} is {}, not a finite number", v[i]),
        )),
    }
}

/// The largest task file read (16 MiB; the paper's are 3 kB).
pub const MAX_TASK_BYTES: u64 = 16 << 20;

impl TaskSpec {
    /// A [`TaskError::Invalid`] naming this task's file and `key` (for checks made outside
    /// this crate, such as building a simulated world).
    pub fn invalid(&self, key: &str, e: impl std::fmt::Display) -> TaskError {
        invalid(self, key.to_owned(), e)
    }

    /// Read and parse a task file; relative paths inside resolve against its directory.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, TaskError> {
        let path = path.as_ref();
        let text = eda::io::read_text(path, MAX_TASK_BYTES).map_err(|e| match e {
            eda::Error::Io { error, .. } => TaskError::Io {
                path: path.display().to_string(),
                source: error,
            },
            other => TaskError::Io {
                path: path.display().to_string(),
                source: std::io::Error::other(other.to_string()),
            },
        })?;
        let mut spec = Self::from_toml(&text, &path.display().to_string())?;
        spec.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        if let Some(c) = spec.robot.calibration.clone() {
            spec.apply_calibration(&c)?;
        }
        Ok(spec)
    }

    /// Apply a calibration file (`eda calibrate`'s output; relative to the task's folder): its
    /// `[environment.sim]` rotor-inertia scales, per-joint frictions and payload replace the
    /// task's, and `robot.calibration` names it (the run record says which). Only those keys
    /// are read; any other key in the file is refused.
    pub fn apply_calibration(&mut self, path: &str) -> Result<(), TaskError> {
        let full = self.resolve(path);
        let shown = full.display().to_string();
        let text = eda::io::read_text(&full, MAX_TASK_BYTES)
            .map_err(|e| invalid(self, "robot.calibration".into(), e))?;
        let calibrated = crate::calibration::Calibrated::parse(&text, &shown)?;
        if let Ok(toml::Value::Table(t)) = toml::Value::try_from(&calibrated) {
            self.calibrated_keys.extend(t.keys().cloned());
        }
        calibrated.apply(&mut self.environment.sim);
        self.robot.calibration = Some(shown);
        Ok(())
    }

    /// An error in `[environment.sim]`: blamed on the calibration file and its key when it
    /// names a key the calibration file gave, else on this task's `environment.sim`.
    pub fn sim_invalid(&self, e: impl std::fmt::Display) -> TaskError {
        let message = e.to_string();
        let from_file = self.robot.calibration.as_ref().and_then(|file| {
            let key = self
                .calibrated_keys
                .iter()
                .find(|k| message.contains(k.as_str()))?;
            Some(TaskError::Invalid {
                path: file.clone(),
                key: format!("environment.sim.{key}"),
                message: format!(
                    "{message} (from this calibration file, applied to {})",
                    self.origin
                ),
            })
        });
        from_file.unwrap_or_else(|| invalid(self, "environment.sim".into(), message))
    }

    /// Parse TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, TaskError> {
        let mut spec: TaskSpec = toml::from_str(text).map_err(|e| {
            let (mut line, mut column) = match e.span() {
                Some(span) => line_col(text, span.start),
                None => (1, 1),
            };
            let mut message = e.message().to_owned();
            let hint = suggestion(&message);
            let field = message
                .strip_prefix("unknown field `")
                .and_then(|r| r.split_once('`'))
                .map(|(f, _)| f.to_owned());
            match field.and_then(|f| key_at_or_after(text, line, &f)) {
                // an unknown field inside an inline table or array: its own line and column
                Some(at) => (line, column) = at,
                None => {
                    // name the key of the offending line when the parser's message does not
                    if let Some(key) = text
                        .lines()
                        .nth(line - 1)
                        .and_then(|l| l.split_once('='))
                        .map(|(k, _)| k.trim())
                    {
                        if !key.is_empty() && !message.contains(key) && !key.starts_with('[') {
                            message = format!("key `{key}`: {message}");
                        }
                    }
                }
            }
            if let Some(hint) = hint {
                message = format!("{message}; did you mean `{hint}`?");
            }
            TaskError::Parse {
                path: origin.to_owned(),
                line,
                column,
                message,
            }
        })?;
        spec.origin = origin.to_owned();
        Ok(spec)
    }

    /// The error `e` of reading the file the task names as `given`, in words; a relative path
    /// that cannot be read says what it is relative to (the message shows it resolved).
    pub fn file_error(&self, given: &str, e: eda::Error) -> String {
        match e {
            eda::Error::Io { .. } if Path::new(given).is_relative() => {
                format!("{e} (\"{given}\" is relative to the task file's folder)")
            }
            e => e.to_string(),
        }
    }

    /// Every file the task reads: the task file itself (when `origin` names one), the URDF,
    /// the calibration file, the demonstrations and the sampled trajectories. No command may
    /// write over one of them ([`eda::output::Inputs`]).
    pub fn input_files(&self) -> Vec<PathBuf> {
        let mut files = vec![PathBuf::from(&self.origin)];
        if self.robot.model != "iiwa14" {
            files.push(self.resolve(&self.robot.model));
        }
        files.extend(self.robot.calibration.iter().map(PathBuf::from));
        for phase in &self.phases {
            for element in &phase.position {
                for term in &element.trajectory {
                    match term {
                        crate::schema::TermSpec::Dmp(d) => files.push(self.resolve(&d.demo)),
                        crate::schema::TermSpec::Sampled { file, .. } => {
                            files.push(self.resolve(file))
                        }
                        _ => {}
                    }
                }
            }
        }
        files
    }

    /// [`TaskSpec::input_files`] as identities.
    pub fn inputs(&self) -> eda::output::Inputs {
        eda::output::Inputs::of(self.input_files())
    }

    /// Resolve a path given in the file.
    pub fn resolve(&self, p: &str) -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base_dir.join(p)
        }
    }
}

/// Where `key` is given (`key =` as a whole word) at or after 1-based `line`: (line, column).
fn key_at_or_after(text: &str, line: usize, key: &str) -> Option<(usize, usize)> {
    text.lines()
        .enumerate()
        .skip(line.saturating_sub(1))
        .find_map(|(i, l)| {
            let mut from = 0;
            while let Some(k) = l[from..].find(key) {
                let at = from + k;
                let before = l[..at].chars().next_back();
                let after = l[at + key.len()..].trim_start();
                let word_start = before.is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
                if word_start && after.starts_with('=') {
                    return Some((i + 1, at + 1));
                }
                from = at + key.len();
            }
            None
        })
}

pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// For serde's "unknown field `x`, expected one of `a`, `b`, …": the expected key nearest to
/// `x` (the keys valid where it stands, so the list is the schema's own).
fn suggestion(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    let (unknown, expected) = rest.split_once('`')?;
    let keys = expected.split('`').skip(1).step_by(2);
    // eda's ", did you mean 'x'?" → "x"
    let hint = eda::error::did_you_mean(unknown, keys);
    hint.split('\'').nth(1).map(str::to_owned)
}
