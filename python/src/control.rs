//! `eda.Controller`: a sum of impedances mapped to joint torque with Jacobian transposes.

use eda::control::{DampingMode, OrientationReference};
use eda::primitives::{SampledTrajectory, VirtualTrajectory};
use nalgebra::{DMatrix, Matrix3, Rotation3, Vector3};
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1, PyArrayLike2};
use pyo3::prelude::*;

use eda_task::validate::{MAX_DAMPING, MAX_STIFFNESS};

use crate::model::Model;
use crate::{array1, err, matrix, vector};

fn mode(name: &str) -> PyResult<DampingMode> {
    match name {
        "velocity_error" => Ok(DampingMode::VelocityError),
        "absolute" => Ok(DampingMode::Absolute),
        other => Err(err(format!(
            "damping_mode '{other}' is not velocity_error or absolute"
        ))),
    }
}

fn square(
    a: &PyArrayLike2<'_, f64, AllowTypeChange>,
    n: usize,
    what: &str,
) -> PyResult<DMatrix<f64>> {
    let (_, v) = matrix(a, Some(n), n, what)?;
    Ok(DMatrix::from_row_slice(n, n, &v))
}

fn matrix3(a: &PyArrayLike2<'_, f64, AllowTypeChange>, what: &str) -> PyResult<Matrix3<f64>> {
    let (_, v) = matrix(a, Some(3), 3, what)?;
    Ok(Matrix3::from_row_slice(&v))
}

/// A gain as task files take it: a number (× identity), a list of `n` (a diagonal) or an
/// `n`×`n` matrix; anything else is a `TypeError` naming the argument.
fn gain(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<DMatrix<f64>> {
    if let Ok(x) = obj.extract::<f64>() {
        if !x.is_finite() {
            return Err(err(format!("{what} is not finite")));
        }
        return Ok(DMatrix::identity(n, n) * x);
    }
    if let Ok(d) = obj.extract::<PyArrayLike1<'_, f64, AllowTypeChange>>() {
        let d = vector(&d, n, what)?;
        return Ok(DMatrix::from_diagonal(&nalgebra::DVector::from_vec(d)));
    }
    match obj.extract::<PyArrayLike2<'_, f64, AllowTypeChange>>() {
        Ok(m) => square(&m, n, what),
        Err(_) => Err(pyo3::exceptions::PyTypeError::new_err(format!(
            "{what}: give a number (× identity), a list of {n} (a diagonal) or an {n}×{n} matrix, not {}",
            obj.get_type().name().map_or_else(|_| "this".into(), |t| t.to_string())
        ))),
    }
}

/// A task-file fragment from Python, for the argument `name`: a dict (a list of them when
/// `list`; one dict is then a list of one), or TOML text of the value as a task file gives
/// it after `name = `. Errors name the argument and the key.
fn fragment<T: serde::de::DeserializeOwned>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    list: bool,
) -> PyResult<T> {
    #[derive(serde::Deserialize)]
    struct Doc<T> {
        value: T,
    }
    if let Ok(text) = obj.extract::<String>() {
        return toml::from_str::<Doc<T>>(&format!("value = {text}"))
            .map(|d| d.value)
            .map_err(|e| err(format!("{name}: {}", e.message())));
    }
    let what = if list { "a list of dicts" } else { "a dict" };
    let json = obj.py().import("json")?;
    let text: String = json
        .call_method1("dumps", (obj,))
        .map_err(|e| {
            pyo3::exceptions::PyTypeError::new_err(format!("{name}: give {what} or TOML text: {e}"))
        })?
        .extract()?;
    let one = list && obj.is_instance_of::<pyo3::types::PyDict>();
    let text = if one { format!("[{text}]") } else { text };
    serde_json::from_str::<T>(&text).map_err(|e| err(format!("{name}: {e}")))
}

/// A 3×3 gain ([`gain`]).
fn gain3(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Matrix3<f64>> {
    let m = gain(obj, 3, what)?;
    Ok(Matrix3::from_iterator(m.iter().copied()))
}

/// Refuse a gain with an entry above the task files' maximum for its kind (`eda_task::validate`:
/// MAX_STIFFNESS, MAX_DAMPING), as a task file's would be.
fn bounded(entries: &[f64], max: f64, unit: &str, what: &str) -> PyResult<()> {
    match entries.iter().find(|x| x.abs() > max) {
        Some(x) => Err(err(format!(
            "{what}: an entry of {x:e} {unit} is above the largest, {max:e} {unit}"
        ))),
        None => Ok(()),
    }
}

/// The paper's Norton-equivalent controller: τ = Σ joint damping + Σ Jᵀ (task-space position
/// impedance) + Σ Jᵀ (SO(3) orientation impedance) + a null-space posture. Gains are checked
/// (symmetric, positive semi-definite, within the task files' largest: 1e5 N/m, 1e4 N·m/rad,
/// 1e4 N·s/m, 1e3 N·m·s/rad) and references (finite, a posture within the joint limits) when
/// added; `step` is the control law (gravity is not in τ: the robot compensates it), and
/// raises rather than return a torque that is not finite.
#[pyclass(module = "eda")]
pub struct Controller {
    c: eda::control::Controller,
}

#[pymethods]
impl Controller {
    /// A controller with no elements for `model`.
    #[new]
    fn new(model: &Model) -> Self {
        Self {
            c: eda::control::Controller::new(model.model.clone()),
        }
    }

    /// Joint damping −B q̇ (N·m·s/rad): a number, a list of n (a diagonal) or an n×n matrix.
    fn add_joint_damping(&mut self, b: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.c.model().dof();
        let b = gain(b, n, "B")?;
        bounded(b.as_slice(), MAX_DAMPING.1, "N·m·s/rad", "B")?;
        self.c.add_joint_damping(b).map_err(err)?;
        Ok(())
    }

    /// Jᵀ [K (p0 − p) + B (ṗ0 − ṗ)] on `frame`; K (N/m), B (N·s/m), each a number, a list
    /// of 3 (a diagonal) or a 3×3 matrix; the virtual
    /// trajectory p0(t) is held at `p0` (m, world), or follows the samples `times` (s,
    /// increasing) × `positions` (len(times) × 3, m) through a C² cubic spline (velocities
    /// from it; held at its ends outside them) — a sum of primitives computed in numpy, say —
    /// or is the sum of `trajectory`'s terms as a task file gives them: a list of dicts
    /// (`{"type": "submovement", "from_m": …, "to_m": …, "start_s": …, "duration_s": …}`,
    /// oscillations, DMPs of a demonstration relative to `base_dir`, sampled files) or the
    /// same as TOML text, checked as a task file's terms are, DMP terms rolled out at
    /// `period_s`; `damping_mode` "velocity_error" (the paper's) or "absolute" (−B ṗ).
    #[pyo3(signature = (frame, k, b, p0 = None, damping_mode = "velocity_error", times = None, positions = None, trajectory = None, period_s = 0.001, base_dir = None))]
    fn add_position(
        &mut self,
        frame: &str,
        k: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        p0: Option<[f64; 3]>,
        damping_mode: &str,
        times: Option<PyArrayLike1<'_, f64, AllowTypeChange>>,
        positions: Option<PyArrayLike2<'_, f64, AllowTypeChange>>,
        trajectory: Option<&Bound<'_, PyAny>>,
        period_s: f64,
        base_dir: Option<std::path::PathBuf>,
    ) -> PyResult<()> {
        let f = self.c.model().frame_id(frame).map_err(err)?;
        let given = (p0, times, positions, trajectory);
        let x0 = match given {
            (None, None, None, Some(terms)) => {
                let terms = fragment(terms, "trajectory", true)?;
                let dir = base_dir.unwrap_or_else(|| ".".into());
                eda_task::fragments::trajectory_from_terms(terms, "trajectory", &dir, period_s)
                    .map_err(err)?
            }
            (Some(p), None, None, None) if p.iter().all(|x| x.is_finite()) => {
                VirtualTrajectory::starting_at(Vector3::from(p))
            }
            (Some(_), None, None, None) => return Err(err("p0 has NaN or infinite entries")),
            (None, Some(t), Some(x), None) => {
                let t = crate::values(&t, "times")?;
                let (rows, v) = matrix(&x, Some(t.len()), 3, "positions")?;
                let pos = (0..rows)
                    .map(|r| Vector3::new(v[3 * r], v[3 * r + 1], v[3 * r + 2]))
                    .collect();
                let spline = SampledTrajectory::from_positions(t, pos).map_err(err)?;
                let mut x0 = VirtualTrajectory::new();
                x0.add(spline);
                x0
            }
            _ => {
                return Err(err(
                    "give one of p0 (a constant), times and positions (samples), or trajectory (terms as a task file gives them)",
                ))
            }
        };
        let (k, b) = (gain3(k, "K")?, gain3(b, "B")?);
        bounded(k.as_slice(), MAX_STIFFNESS.0, "N/m", "K")?;
        bounded(b.as_slice(), MAX_DAMPING.0, "N·s/m", "B")?;
        self.c
            .add_position(f, k, b, mode(damping_mode)?, x0)
            .map_err(err)?;
        Ok(())
    }

    /// J_rᵀ [K R Log(Rᵀ R0) − B ω] on `frame`, R0 (3×3, a rotation) held, or turning from it
    /// as a task file's `turn` gives it (a dict or TOML text: `{"to_rpy_rad": [r, p, y],
    /// "start_s": …, "duration_s": …}`, or `to_matrix`, `to_quaternion`; a minimum-jerk turn
    /// on SO(3)); K (N·m/rad), B (N·m·s/rad), each a number, a list of 3 (a diagonal) or a
    /// 3×3 matrix.
    #[pyo3(signature = (frame, k, b, r0, damping_mode = "absolute", turn = None))]
    fn add_orientation(
        &mut self,
        frame: &str,
        k: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        r0: PyArrayLike2<'_, f64, AllowTypeChange>,
        damping_mode: &str,
        turn: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let f = self.c.model().frame_id(frame).map_err(err)?;
        let r = matrix3(&r0, "R0")?;
        if (r.transpose() * r - Matrix3::identity()).amax() > 1e-6 || r.determinant() < 0.0 {
            return Err(err("R0 is not a rotation (orthonormal, determinant +1)"));
        }
        let r0 = Rotation3::from_matrix_unchecked(r);
        let (k, b) = (gain3(k, "K")?, gain3(b, "B")?);
        bounded(k.as_slice(), MAX_STIFFNESS.1, "N·m/rad", "K")?;
        bounded(b.as_slice(), MAX_DAMPING.1, "N·m·s/rad", "B")?;
        let reference = match turn {
            None => OrientationReference::Constant(r0),
            Some(t) => {
                let t = fragment(t, "turn", false)?;
                eda_task::fragments::orientation_from_turn(r0, t, "turn").map_err(err)?
            }
        };
        self.c
            .add_orientation(f, k, b, mode(damping_mode)?, reference)
            .map_err(err)?;
        Ok(())
    }

    /// A joint impedance K (q0 − q) + B (q̇0 − q̇), K (N·m/rad) and B (N·m·s/rad) each a
    /// number, a list of n or an n×n matrix; q0 starts at `q0` (rad) and follows a task file's
    /// joint submovements `moves` (a list of dicts or TOML text: `{"start_s": …, "duration_s":
    /// …, "amplitude_rad": [...]}` a displacement, or `"to_rad"` a goal), each checked within
    /// the joint limits.
    #[pyo3(signature = (k, b, q0, moves = None))]
    fn add_joint_impedance(
        &mut self,
        k: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        q0: PyArrayLike1<'_, f64, AllowTypeChange>,
        moves: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let n = self.c.model().dof();
        let q0 = vector(&q0, n, "q0")?;
        let moves = match moves {
            Some(m) => fragment(m, "moves", true)?,
            None => Vec::new(),
        };
        let refs =
            eda_task::fragments::joint_references_from_moves(self.c.model(), &q0, moves, "moves")
                .map_err(err)?;
        let (k, b) = (gain(k, n, "K")?, gain(b, n, "B")?);
        bounded(k.as_slice(), MAX_STIFFNESS.1, "N·m/rad", "K")?;
        bounded(b.as_slice(), MAX_DAMPING.1, "N·m·s/rad", "B")?;
        self.c.add_joint_impedance(k, b, refs).map_err(err)?;
        Ok(())
    }

    /// A posture impedance Nᵀ [K (q_n − q) − B q̇] in the null space of `frame`'s pose; K
    /// (N·m/rad) and B (N·m·s/rad) each a number, a list of n or an n×n matrix.
    fn add_null_space_posture(
        &mut self,
        frame: &str,
        k: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        posture: PyArrayLike1<'_, f64, AllowTypeChange>,
    ) -> PyResult<()> {
        let n = self.c.model().dof();
        let f = self.c.model().frame_id(frame).map_err(err)?;
        let q = vector(&posture, n, "posture")?;
        let outside = q
            .iter()
            .zip(self.c.model().joints())
            .position(|(x, j)| *x < j.lower || *x > j.upper);
        if let Some(i) = outside {
            return Err(err(format!(
                "posture: joint {} at {} rad is outside its limits",
                i + 1,
                q[i]
            )));
        }
        let (k, b) = (gain(k, n, "K")?, gain(b, n, "B")?);
        bounded(k.as_slice(), MAX_STIFFNESS.1, "N·m/rad", "K")?;
        bounded(b.as_slice(), MAX_DAMPING.1, "N·m·s/rad", "B")?;
        self.c
            .add_null_space_posture(f, k, b, q.into())
            .map_err(err)?;
        Ok(())
    }

    /// The torque (N·m) at time t (s) for measured q (rad) and q̇ (rad/s).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        qd: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.c.model().dof();
        if !t.is_finite() {
            return Err(err("t is not finite"));
        }
        let (q, qd) = (vector(&q, n, "q")?, vector(&qd, n, "qd")?);
        let tau = self.c.step(t, &q, &qd);
        if tau.iter().any(|x| !x.is_finite()) {
            return Err(err(
                "step: the torque is not finite (q, q̇ or the references are too large)",
            ));
        }
        Ok(array1(py, tau.to_vec()))
    }
}
