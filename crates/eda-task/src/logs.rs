//! The task's log files: the log laid out for a run's phases, streamed to disk as it runs,
//! and the approach's and the hold's beside it.

use crate::environment::Environment;
use std::cell::RefCell;
use std::path::{Path, PathBuf};

use eda::control::Controller;
use eda::log::Quantity;
use eda::robot::Robot;
use eda::run::{Log, LogStream};

use crate::error::{invalid, TaskError};
use crate::options::TaskOptions;
use crate::run_dir::RunFile;
use crate::schema::TaskSpec;

/// The file beside the task's log that the approach streams to.
pub const APPROACH_LOG: &str = RunFile::ApproachLog.name();

/// The file beside the task's log that the hold streams to.
pub const HOLD_LOG: &str = RunFile::HoldLog.name();

/// Write the streamed log's last rows (`path` its file).
pub(crate) fn finish_stream(
    stream: &RefCell<LogStream>,
    log: &Log,
    path: &Path,
) -> Result<(), TaskError> {
    stream
        .borrow_mut()
        .finish(log)
        .map_err(|source| TaskError::Write {
            path: path.display().to_string(),
            source,
        })
}

/// A stream to the file `name` beside the task's log (`options.log_path`), when it has one.
pub(crate) fn side_stream<E: Environment>(
    spec: &TaskSpec<E>,
    options: &TaskOptions,
    name: &str,
) -> Result<Option<(RefCell<LogStream>, PathBuf)>, TaskError> {
    let Some(path) = options.log_path.as_ref().map(|p| p.with_file_name(name)) else {
        return Ok(None);
    };
    let stream = open_stream(spec, &path, options)?;
    Ok(Some((RefCell::new(stream), path)))
}

/// Remove an earlier run's approach and hold logs beside the task's log: this run writes its
/// own, or none. Only in a run folder of eda's ([`crate::run_dir::MARKER`]): eda never deletes
/// a file it did not write.
pub(crate) fn remove_side_logs(options: &TaskOptions) -> Result<(), TaskError> {
    let Some(log) = &options.log_path else {
        return Ok(());
    };
    if !log.with_file_name(crate::run_dir::MARKER).is_file() {
        return Ok(());
    }
    for name in [APPROACH_LOG, HOLD_LOG] {
        let path = log.with_file_name(name);
        match std::fs::remove_file(&path) {
            // no file, or no folder yet (creating the log's says why when it cannot)
            Err(e)
                if !matches!(
                    e.kind(),
                    std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
                ) =>
            {
                return Err(TaskError::Write {
                    path: path.display().to_string(),
                    source: e,
                })
            }
            _ => {}
        }
    }
    Ok(())
}

/// The task's log for phase i's controller: made at the first phase, with room for every
/// phase's rows at once (a run reserving its own would copy the earlier phases'; durations
/// are bounded by validation); later phases must have its layout.
pub(crate) fn fit_log<E: Environment>(
    spec: &TaskSpec<E>,
    options: &TaskOptions,
    i: usize,
    c: &Controller,
    robot: &dyn Robot,
    log: &mut Log,
) -> Result<(), TaskError> {
    if log.layout.is_empty() {
        *log = Log::for_run(c, robot);
        let ticks: f64 = spec
            .phases
            .iter()
            .map(|p| (p.duration_s * options.time_scale / robot.period_s()).round())
            .sum();
        log.data.reserve(ticks as usize * log.width());
    } else if Log::for_run(c, robot).layout != log.layout {
        return Err(invalid(spec, format!("phases[{i}]"), "every phase needs the same kinds of elements in the same order (the log has one layout)"));
    }
    Ok(())
}

/// The measured q and the q̇ estimate of the log's last row, when it has one.
pub(crate) fn last_state(log: &Log, n: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    let row = log.row(log.rows().checked_sub(1)?);
    let q0 = log.find(Quantity::JointPosition(0))?;
    let qd0 = log.find(Quantity::JointVelocity(0))?;
    Some((row[q0..q0 + n].to_vec(), row[qd0..qd0 + n].to_vec()))
}

/// The log's stream to `path` (its folder created), flushed every `stream_every_s`.
pub(crate) fn open_stream<E: Environment>(
    spec: &TaskSpec<E>,
    path: &std::path::Path,
    options: &TaskOptions,
) -> Result<LogStream, TaskError> {
    let io = |source| TaskError::Write {
        path: path.display().to_string(),
        source,
    };
    // a folder the stream makes is a run folder of eda's; one that is there stays as it is
    if let Some(dir) = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty() && !d.exists())
    {
        crate::run_dir::ensure_marked(dir).map_err(io)?;
    }
    let every = (options.stream_every_s / spec.control_period_s).round() as usize;
    Ok(LogStream::create(path, every)
        .map_err(io)?
        .with_stride(options.log_every))
}
