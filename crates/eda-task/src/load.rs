//! Reading task files: TOML text into a [`TaskSpec`], with errors that name the file, the
//! line and the key (and suggest the key meant when one is unknown).

use std::path::{Path, PathBuf};

use crate::environment::Environment;
use crate::error::{invalid, Origin};
pub use crate::error::{line_col, TaskError};
use crate::schema::TaskSpec;

impl<E: Environment> Origin for TaskSpec<E> {
    fn shown(&self) -> String {
        if self.origin.is_empty() {
            self.base_dir.display().to_string()
        } else {
            self.origin.clone()
        }
    }
}

/// The largest task file read (16 MiB; the paper's are 3 kB).
pub const MAX_TASK_BYTES: u64 = 16 << 20;

impl<E: Environment> TaskSpec<E> {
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
    /// world merges the values it gives into this task's section
    /// ([`Environment::calibrate`]), and `robot.calibration` names it (the run record says
    /// which).
    pub fn apply_calibration(&mut self, path: &str) -> Result<(), TaskError> {
        let full = self.resolve(path);
        let shown = full.display().to_string();
        let text = eda::io::read_text(&full, MAX_TASK_BYTES)
            .map_err(|e| invalid(self, "robot.calibration".into(), e))?;
        let applied = self.environment.calibrate(&text, &shown)?;
        self.calibrated_keys.extend(applied.keys);
        self.calibration_caveat = applied.caveat;
        self.robot.calibration = Some(shown);
        Ok(())
    }

    /// An error `e` in the world's section at `key`: blamed on the calibration file and its
    /// key when the message names a key under `key` that the calibration file gave, else on
    /// this task's `key`.
    pub fn world_invalid(&self, key: &str, e: impl std::fmt::Display) -> TaskError {
        let message = e.to_string();
        let from_file = self.robot.calibration.as_ref().and_then(|file| {
            let given = self.calibrated_keys.iter().find(|k| {
                let name = k.rsplit('.').next().unwrap_or(k);
                k.starts_with(key) && message.contains(name)
            })?;
            Some(TaskError::Invalid {
                path: file.clone(),
                key: given.clone(),
                message: format!(
                    "{message} (from this calibration file, applied to {})",
                    self.origin
                ),
            })
        });
        from_file.unwrap_or_else(|| invalid(self, key.to_owned(), message))
    }

    /// Parse TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, TaskError> {
        let mut spec: TaskSpec<E> = toml::from_str(text).map_err(|e| {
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
