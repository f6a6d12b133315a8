//! Where a run's files go: one folder per task in the output folder ([`RunDir`]), and the
//! files in it ([`RunFile`]). Every command that writes a run (run, reproduce, tune's best,
//! the FRI sessions) goes through this, so the rules for a run's folder live here alone.

use std::path::{Path, PathBuf};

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

/// The folder of one task's run inside an output folder: `OUT/<task name>` (the name is a
/// plain folder name, checked when the task is validated).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunDir {
    dir: PathBuf,
}

impl RunDir {
    /// The folder of task `name`'s run in `out`, without the logs of an earlier run (a run
    /// streams its own, and writes an approach or a hold log only when it has one). The folder
    /// itself is created when the first file is written: a run refused before its first tick
    /// leaves nothing.
    pub fn create(out: &Path, name: &str) -> std::io::Result<Self> {
        let this = Self {
            dir: out.join(name),
        };
        for f in [RunFile::Log, RunFile::ApproachLog, RunFile::HoldLog] {
            match std::fs::remove_file(this.path(f)) {
                Err(e)
                    if !matches!(
                        e.kind(),
                        std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                    ) =>
                {
                    return Err(e)
                }
                _ => {}
            }
        }
        Ok(this)
    }

    /// Create the folder (and `out`) when it is not there yet.
    pub fn ensure(&self) -> std::io::Result<()> {
        std::fs::create_dir_all(&self.dir)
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

    /// Write `bytes` as `file` (the folder created first).
    pub fn write(&self, file: RunFile, bytes: &[u8]) -> std::io::Result<()> {
        self.ensure()?;
        std::fs::write(self.path(file), bytes)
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
