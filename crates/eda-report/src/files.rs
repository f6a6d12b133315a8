//! A run's files, as `eda run` writes them and `eda.Run.save` from Python: the logs, the run
//! record, the outcome (`metrics.json`), then by [`Level`] the figures and the HTML report.

use eda_task::Environment;
use std::io::Write as _;
use std::path::PathBuf;

use eda_task::{RunDir, RunFile, RunRecord, TaskRun, TaskSpec};

/// What a run writes beside its logs, record and metrics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Level {
    /// Nothing more (sweeps, scripts).
    None,
    /// The figures (SVG).
    Figures,
    /// The figures and the HTML report.
    #[default]
    Full,
}

/// What [`save`] wrote.
pub struct Saved {
    /// The run's folder.
    pub dir: PathBuf,
    /// The run record.
    pub record: RunRecord,
    /// The key figure's file name, when figures were written.
    pub thumbnail: Option<String>,
}

/// A file that could not be written.
#[derive(Debug)]
pub struct SaveError {
    /// The file (or the run's folder).
    pub path: PathBuf,
    /// Why.
    pub source: std::io::Error,
}

impl std::fmt::Display for SaveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write {}: {}", self.path.display(), self.source)
    }
}

impl std::error::Error for SaveError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// Write what `run` of `spec` produced into its folder `dir` (made by [`RunDir::create`], which
/// refused a folder that holds its inputs): the logs first, so that they exist even if a
/// figure fails (a log streamed during the run is there already and kept), the run record
/// (`wall_s` its wall-clock time), the outcome, then as `level` says the figures and the
/// report. The logs hold every `log_every`-th tick (the figures and metrics every tick); with
/// `gzip` each is then replaced by its gzip-compressed copy (`log.csv.gz`). No file is written
/// through a link, and no log is overwritten.
#[allow(clippy::too_many_arguments)]
pub fn save<E: Environment>(
    spec: &TaskSpec<E>,
    run: &TaskRun,
    dir: &RunDir,
    wall_s: f64,
    level: Level,
    log_every: usize,
    gzip: bool,
) -> Result<Saved, SaveError> {
    let at = |path: PathBuf| move |source| SaveError { path, source };
    dir.ensure().map_err(at(dir.dir().to_path_buf()))?;
    let logs = [
        (RunFile::Log, Some(&run.log)),
        (RunFile::ApproachLog, run.approach_log.as_ref()),
        (RunFile::HoldLog, run.hold_log.as_ref()),
    ];
    for (file, log) in logs {
        let path = dir.path(file);
        let (Some(log), false) = (log, path.exists()) else {
            continue;
        };
        let handle = eda::output::create_fresh(&path).map_err(at(path.clone()))?;
        // flushed here: a buffer dropped unflushed would lose a full disk's error
        let mut w = std::io::BufWriter::new(handle);
        log.write_csv_every(&mut w, log_every)
            .and_then(|()| w.flush())
            .map_err(at(path))?;
    }
    // compressed on request once whole (a streamed log stays plain CSV while the run goes,
    // so that a killed run leaves a readable file)
    if gzip {
        for (file, _) in logs {
            let path = dir.path(file);
            if path.exists() {
                eda::output::gzip_replace(&path).map_err(at(path))?;
            }
        }
    }
    let record = run.record(spec, wall_s);
    dir.write_json(RunFile::Record, &record, false)
        .map_err(at(dir.path(RunFile::Record)))?;
    dir.write_json(RunFile::Metrics, &record.outcome, true)
        .map_err(at(dir.path(RunFile::Metrics)))?;
    let saved = |record, thumbnail| Saved {
        dir: dir.dir().to_path_buf(),
        record,
        thumbnail,
    };
    if level == Level::None {
        return Ok(saved(record, None));
    }
    let figures = crate::figures::task_figures(&record, &run.log);
    for (name, svg) in &figures {
        dir.write_file(name, svg.as_bytes())
            .map_err(at(dir.figure(name)))?;
    }
    if level == Level::Full {
        let page = crate::html::report(&record, &run.log, &run.replay, &figures);
        dir.write(RunFile::Report, page.as_bytes())
            .map_err(at(dir.path(RunFile::Report)))?;
    }
    Ok(saved(record, crate::html::key_figure(&figures)))
}
