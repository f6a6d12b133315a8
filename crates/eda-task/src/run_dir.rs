//! Where a run's files go: one folder per task in the output folder ([`RunDir`]), and the
//! files in it ([`RunFile`]). Every command that writes a run (run, reproduce, tune's best,
//! the FRI sessions) goes through this, so the rules for a run's folder live here alone.

use std::path::{Path, PathBuf};

use eda::output::Inputs;
use serde::Serialize;

/// A file of a run's folder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunFile {
    /// The log of the phases (CSV), streamed as the run goes.
    Log,
    /// The approach's log before phase 0 (CSV), when there was one.
    ApproachLog,
    /// The hold's log after the last phase (CSV), when there was one.
    HoldLog,
    /// The run record (JSON, [`crate::RunRecord`]).
    Record,
    /// The run's outcome (JSON, [`crate::Outcome`]).
    Metrics,
    /// The HTML report.
    Report,
}

impl RunFile {
    /// Every file of a run's folder but the figures.
    pub const ALL: [RunFile; 6] = [
        RunFile::Log,
        RunFile::ApproachLog,
        RunFile::HoldLog,
        RunFile::Record,
        RunFile::Metrics,
        RunFile::Report,
    ];

    /// The file's name in the folder.
    pub const fn name(self) -> &'static str {
        match self {
            RunFile::Log => "log.csv",
            RunFile::ApproachLog => "approach.csv",
            RunFile::HoldLog => "hold.csv",
            RunFile::Record => "record.json",
            RunFile::Metrics => "metrics.json",
            RunFile::Report => "report.html",
        }
    }
}

/// The file that marks a folder as a run folder of eda's: eda replaces its own files in a
/// folder that has it, and refuses a folder that holds other files without it.
pub const MARKER: &str = ".eda-run";

/// Create the run folder `dir` when it is not there (never through a link), and mark it as
/// eda's.
pub(crate) fn ensure_marked(dir: &Path) -> std::io::Result<()> {
    eda::output::create_dir(dir)?;
    let marker = dir.join(MARKER);
    if std::fs::symlink_metadata(&marker).is_err() {
        eda::output::replace(
            &marker,
            b"A run folder of eda's: eda replaces the files it wrote here when the task runs again.\n",
        )?;
    }
    Ok(())
}

/// The folder of one task's run inside an output folder: `OUT/<task name>` (the name is a
/// plain folder name, checked when the task is validated).
///
/// It is eda's when eda made it: it holds the [`MARKER`] file. A folder that is not eda's is
/// used only when it is empty; eda never deletes or replaces a file it did not write, writes
/// no file through a symbolic link, and refuses a run folder that is a link.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunDir {
    dir: PathBuf,
}

impl RunDir {
    /// The folder of task `name`'s run in `out`, without the logs of an earlier run (a run
    /// streams its own, and writes an approach or a hold log only when it has one). The folder
    /// itself is created when the first file is written: a run refused before its first tick
    /// leaves nothing.
    ///
    /// Refused: a folder there that is a symbolic link or a file, a folder that holds files
    /// but is not eda's, and a folder that holds one of `inputs` (the task's own files).
    pub fn create(out: &Path, name: &str, inputs: &Inputs) -> std::io::Result<Self> {
        let this = Self {
            dir: out.join(name),
        };
        let refuse = |why: String| {
            Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("{}: {why}", this.dir.display()),
            ))
        };
        let meta = match std::fs::symlink_metadata(&this.dir) {
            Err(_) => return Ok(this),
            Ok(m) => m,
        };
        if meta.file_type().is_symlink() {
            return refuse("is a symbolic link: a run's files are written only into a folder of its own, never through a link; remove the link or choose another --out".into());
        }
        if !meta.is_dir() {
            return refuse("is a file, not a run folder; choose another --out".into());
        }
        let mut others = Vec::new();
        let mut marked = false;
        for entry in std::fs::read_dir(&this.dir)? {
            let entry = entry?;
            if entry.file_name() == MARKER {
                marked = true;
                continue;
            }
            if let Some(input) = inputs.find(&entry.path()) {
                return refuse(format!(
                    "holds {} (as {}), which this run reads: a run never writes where its inputs are; choose another --out",
                    input.display(),
                    entry.file_name().to_string_lossy()
                ));
            }
            others.push(entry.file_name().to_string_lossy().into_owned());
        }
        if !marked && !others.is_empty() {
            others.sort();
            let shown = others
                .iter()
                .take(3)
                .cloned()
                .collect::<Vec<_>>()
                .join(", ");
            let more = if others.len() > 3 { ", …" } else { "" };
            return refuse(format!(
                "holds files eda did not write ({shown}{more}) and is not a run folder of eda's (no {MARKER}): eda replaces files only in its own folders; move them, or choose another --out"
            ));
        }
        // a previous run's logs, plain or compressed (`--gzip-logs`)
        for f in [RunFile::Log, RunFile::ApproachLog, RunFile::HoldLog] {
            let plain = this.path(f);
            let mut gz = plain.as_os_str().to_owned();
            gz.push(".gz");
            for path in [plain, gz.into()] {
                match std::fs::remove_file(path) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
                    _ => {}
                }
            }
        }
        Ok(this)
    }

    /// Create the folder (and `out`) when it is not there yet, marked as eda's.
    pub fn ensure(&self) -> std::io::Result<()> {
        ensure_marked(&self.dir)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Where `file` goes.
    pub fn path(&self, file: RunFile) -> PathBuf {
        self.dir.join(file.name())
    }

    /// Where the figure `name` (an SVG file name) goes.
    pub fn figure(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Write `bytes` as the file `name` of the folder (created first), replacing what is
    /// there without following a link ([`eda::output::replace`]).
    pub fn write_file(&self, name: &str, bytes: &[u8]) -> std::io::Result<()> {
        self.ensure()?;
        eda::output::replace(&self.dir.join(name), bytes)
    }

    /// Write `bytes` as `file` (the folder created first).
    pub fn write(&self, file: RunFile, bytes: &[u8]) -> std::io::Result<()> {
        self.write_file(file.name(), bytes)
    }
    /// Write `value` as `file` in JSON (indented when `pretty`).
    pub fn write_json<T: Serialize>(
        &self,
        file: RunFile,
        value: &T,
        pretty: bool,
    ) -> std::io::Result<()> {
        let text = if pretty {
            serde_json::to_string_pretty(value)
        } else {
            serde_json::to_string(value)
        };
        self.write(file, text.map_err(std::io::Error::other)?.as_bytes())
    }
}
