//! The log of a run: one row per control tick, its columns declared once as typed
//! [`Quantity`]s with their units. Column names (`q1_rad`, `p0_x_m`, `fz_n`) are derived from
//! the quantities when a log is written and parsed back into them when it is read; readers look
//! a column up by what it holds ([`Log::find`]), never by its name.

use std::io::Write;

use crate::control::{Controller, ElementKind};
pub use crate::quantity::{Axis, Quantity, Spatial};
use crate::robot::Robot;

/// The columns of a log: for each, its name and, when eda knows it, the quantity it holds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogLayout {
    names: Vec<String>,
    quantities: Vec<Option<Quantity>>,
}

impl LogLayout {
    /// The columns for a controller's elements and a robot's signals, in the order
    /// [`crate::run::run`] writes them: time, phase, q, q̇, τ of every joint, then per position
    /// element p, p0, ṗ, ṗ0 (x, y, z each), per orientation element its error, then the
    /// robot's signals.
    pub fn for_run(controller: &Controller, robot: &dyn Robot) -> Self {
        let n = robot.dof();
        let mut q = vec![Quantity::Time, Quantity::Phase];
        q.extend((0..n).map(Quantity::JointPosition));
        q.extend((0..n).map(Quantity::JointVelocity));
        q.extend((0..n).map(Quantity::JointTorque));
        let (mut np, mut nr, mut nj) = (0, 0, 0);
        for kind in controller.element_kinds() {
            match kind {
                ElementKind::Position => {
                    for signal in Spatial::ALL {
                        q.extend(Axis::ALL.map(|axis| Quantity::Spatial {
                            signal,
                            element: np,
                            axis,
                        }));
                    }
                    np += 1;
                }
                ElementKind::Orientation => {
                    q.push(Quantity::OrientationError { element: nr });
                    nr += 1;
                }
                ElementKind::JointImpedance => {
                    q.extend((0..n).map(|joint| Quantity::JointReference { element: nj, joint }));
                    nj += 1;
                }
                ElementKind::JointDamping
                | ElementKind::JointLimitBarrier
                | ElementKind::NullSpacePosture => {}
            }
        }
        q.extend_from_slice(robot.signal_quantities());
        Self::from_quantities(&q)
    }

    /// Columns holding these quantities.
    pub fn from_quantities(quantities: &[Quantity]) -> Self {
        Self {
            names: quantities.iter().map(Quantity::to_string).collect(),
            quantities: quantities.iter().copied().map(Some).collect(),
        }
    }

    /// Columns of these names (a log read from a file), each parsed into its quantity.
    pub fn from_names(names: Vec<String>) -> Self {
        let quantities = names.iter().map(|n| Quantity::parse(n)).collect();
        Self { names, quantities }
    }

    /// Number of columns.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether there are no columns.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The column names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The column holding `q`.
    pub fn find(&self, q: Quantity) -> Option<usize> {
        self.quantities.iter().position(|c| *c == Some(q))
    }

    /// How many joints the log has (its joint-position columns).
    pub fn joints(&self) -> usize {
        (0..)
            .take_while(|&i| self.find(Quantity::JointPosition(i)).is_some())
            .count()
    }
}

/// A log's rows written to a file as a run goes: every `every` rows (100 ms of robot time,
/// say) the rows not yet written go out and the file is flushed, so that a process that is
/// killed leaves a valid CSV up to its last flushed row. Writing allocates nothing once the
/// stream is open (numbers are formatted straight into the buffer); an I/O error stops the
/// stream and is kept for [`LogStream::finish`].
#[derive(Debug)]
pub struct LogStream {
    writer: std::io::BufWriter<std::fs::File>,
    written: usize,
    every: usize,
    /// Only rows 0, stride, 2·stride, … go to the file.
    stride: usize,
    error: Option<std::io::Error>,
}

impl LogStream {
    /// Create `path` anew (the entry there removed first, a link not followed:
    /// [`crate::output::create_fresh`]), writing every `every` rows (at least 1).
    pub fn create(path: &std::path::Path, every: usize) -> std::io::Result<Self> {
        Ok(Self {
            writer: std::io::BufWriter::with_capacity(1 << 20, crate::output::create_fresh(path)?),
            written: 0,
            every: every.max(1),
            stride: 1,
            error: None,
        })
    }

    /// Write only every `stride`-th row (from the first; at least 1): a smaller file of the
    /// same run, its time column saying which ticks it holds.
    pub fn with_stride(mut self, stride: usize) -> Self {
        self.stride = stride.max(1);
        self
    }

    /// After a row was appended to `log`: write the pending rows when `every` have gathered.
    pub fn append(&mut self, log: &Log) {
        if log.rows() >= self.written + self.every {
            self.write_pending(log);
        }
    }

    /// Write every row not yet written and flush; the first I/O error of the stream, if any.
    pub fn finish(&mut self, log: &Log) -> std::io::Result<()> {
        self.write_pending(log);
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn write_pending(&mut self, log: &Log) {
        if self.error.is_some() {
            return;
        }
        let result = (|| {
            if self.written == 0 && !log.layout.is_empty() && log.rows() > 0 {
                writeln!(self.writer, "{}", log.layout.names().join(","))?;
            }
            let first = self.written.next_multiple_of(self.stride);
            for k in (first..log.rows()).step_by(self.stride) {
                write_row(&mut self.writer, log.row(k))?;
            }
            self.writer.flush()
        })();
        self.written = log.rows();
        if let Err(e) = result {
            self.error = Some(e);
        }
    }
}

/// One CSV row, the numbers as `{}` writes them (the same text as [`Log::write_csv`]).
fn write_row(w: &mut impl Write, row: &[f64]) -> std::io::Result<()> {
    for (i, v) in row.iter().enumerate() {
        if i > 0 {
            w.write_all(b",")?;
        }
        write!(w, "{v}")?;
    }
    w.write_all(b"\n")
}

/// One row per control tick, in the columns of its [`LogLayout`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Log {
    /// The columns.
    pub layout: LogLayout,
    /// Row-major values.
    pub data: Vec<f64>,
}

impl Log {
    /// An empty log with the columns for a controller's elements and a robot's signals.
    pub fn for_run(controller: &Controller, robot: &dyn Robot) -> Self {
        Self {
            layout: LogLayout::for_run(controller, robot),
            data: Vec::new(),
        }
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.layout.len()
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        if self.layout.is_empty() {
            0
        } else {
            self.data.len() / self.width()
        }
    }

    /// One row.
    pub fn row(&self, k: usize) -> &[f64] {
        let w = self.width();
        &self.data[k * w..(k + 1) * w]
    }

    /// The column holding `q`.
    pub fn find(&self, q: Quantity) -> Option<usize> {
        self.layout.find(q)
    }

    /// The values of the column holding `q` (empty when there is none).
    pub fn values(&self, q: Quantity) -> Vec<f64> {
        match self.find(q) {
            Some(i) => (0..self.rows()).map(|k| self.row(k)[i]).collect(),
            None => Vec::new(),
        }
    }

    /// Write as CSV with a header (units are in the column names).
    pub fn write_csv(&self, w: impl Write) -> std::io::Result<()> {
        self.write_csv_every(w, 1)
    }

    /// [`Log::write_csv`] of rows 0, `stride`, 2·`stride`, … only (at least every row).
    pub fn write_csv_every(&self, mut w: impl Write, stride: usize) -> std::io::Result<()> {
        writeln!(w, "{}", self.layout.names().join(","))?;
        for k in (0..self.rows()).step_by(stride.max(1)) {
            write_row(&mut w, self.row(k))?;
        }
        w.flush()
    }

    /// Read a log written by [`Log::write_csv`] or a [`LogStream`]; `origin` names it in
    /// errors. A last row cut short (no newline, too few values: a writer killed in the middle
    /// of a write) is dropped.
    pub fn from_csv_str(text: &str, origin: &str) -> crate::Result<Self> {
        let err = |line: usize, message: String| crate::Error::Csv {
            path: origin.to_owned(),
            line,
            message,
        };
        let mut lines = text.lines().enumerate();
        let (_, header) = lines.next().ok_or_else(|| err(1, "empty log".into()))?;
        let columns: Vec<String> = header.split(',').map(|s| s.trim().to_owned()).collect();
        if columns.first().map(String::as_str) != Some("t_s") {
            return Err(err(
                1,
                format!("the header must start with t_s, found '{header}'"),
            ));
        }
        if let Some(c) = columns
            .iter()
            .enumerate()
            .find_map(|(i, c)| columns[..i].contains(c).then_some(c))
        {
            return Err(err(1, format!("column '{c}' appears twice")));
        }
        let mut data = Vec::new();
        let mut last_t = f64::NEG_INFINITY;
        // a last line without its newline and short of fields was cut by a killed writer
        let cut = !text.ends_with('\n');
        let last = text.lines().count().saturating_sub(1);
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.split(',').collect();
            if cut && i == last && fields.len() < columns.len() {
                break;
            }
            if fields.len() != columns.len() {
                return Err(err(
                    i + 1,
                    format!("{} values for {} columns", fields.len(), columns.len()),
                ));
            }
            for (f, c) in fields.iter().zip(&columns) {
                data.push(
                    f.trim()
                        .parse::<f64>()
                        .map_err(|_| err(i + 1, format!("column '{c}': '{f}' is not a number")))?,
                );
            }
            // the robot's time: each row a tick after the one before
            let t = data[data.len() - columns.len()];
            if !(t > last_t && t.is_finite()) {
                return Err(err(i + 1, format!("t_s = {t} does not follow {last_t}")));
            }
            last_t = t;
        }
        Ok(Self {
            layout: LogLayout::from_names(columns),
            data,
        })
    }
}
