//! `eda.Model`: a rigid-body model with its kinematics and dynamics, one state or a batch.

use eda::dynamics::{forward_dynamics, gravity_torques, inverse_dynamics, mass_matrix};
use eda::kinematics::{forward_kinematics, frame_jacobian, frame_pose};
use eda::model::UrdfOptions;
use eda::{Data, FrameId, Jacobian, Pose};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArray3, PyArrayLike1, PyArrayLike2};
use pyo3::prelude::*;

use crate::{array1, array2, array3, err, matrix, vector, ToolFrame};

/// A robot model: joints (the chain from the root), limits, inertias with the rotors'
/// armature, named frames. Units: rad, m, kg, N·m, s.
#[pyclass(module = "eda")]
pub struct Model {
    pub(crate) model: eda::Model,
    data: Data,
    jacobian: Jacobian,
}

impl Model {
    pub(crate) fn new(model: eda::Model) -> Self {
        let data = Data::new(&model);
        let jacobian = Jacobian::zeros(model.dof());
        Self {
            model,
            data,
            jacobian,
        }
    }

    /// One configuration's `what` (the inputs checked for length and finiteness), refused
    /// when the result is not finite (inputs so large that it overflows).
    fn single(&mut self, what: Batch, inputs: &[Vec<f64>]) -> PyResult<Vec<f64>> {
        let rows: Vec<&[f64]> = inputs.iter().map(Vec::as_slice).collect();
        let mut out = Vec::with_capacity(what.width(self.model.dof()));
        eval(
            &self.model,
            &mut self.data,
            &mut self.jacobian,
            what,
            &rows,
            &mut out,
        );
        match out.iter().all(|x| x.is_finite()) {
            true => Ok(out),
            false => Err(err(format!(
                "{}: the result is not finite (the inputs are too large)",
                what.name()
            ))),
        }
    }

    fn frame(&self, frame: Option<&str>) -> PyResult<FrameId> {
        match frame {
            None => Ok(self.model.tip()),
            Some(f) => self.model.frame_id(f).map_err(err),
        }
    }

    fn q(&self, q: &PyArrayLike1<'_, f64, AllowTypeChange>, what: &str) -> PyResult<Vec<f64>> {
        vector(q, self.model.dof(), what)
    }
}

fn homogeneous(p: &Pose) -> [f64; 16] {
    let r = p.rotation.matrix();
    let t = p.translation;
    [
        r[(0, 0)],
        r[(0, 1)],
        r[(0, 2)],
        t.x,
        r[(1, 0)],
        r[(1, 1)],
        r[(1, 2)],
        t.y,
        r[(2, 0)],
        r[(2, 1)],
        r[(2, 2)],
        t.z,
        0.0,
        0.0,
        0.0,
        1.0,
    ]
}

/// Two matrices returned together (a pose and a Jacobian).
type Matrices<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// What a method computes per configuration, one or a batch.
#[derive(Clone, Copy)]
enum Batch {
    Pose(FrameId),
    Jacobian(FrameId),
    /// The pose and the Jacobian from one forward pass.
    PoseJacobian(FrameId),
    Rnea,
    Aba,
    Gravity,
    Crba,
}

impl Batch {
    /// Numbers per configuration.
    fn width(self, n: usize) -> usize {
        match self {
            Batch::Pose(_) => 16,
            Batch::Jacobian(_) => 6 * n,
            Batch::PoseJacobian(_) => 16 + 6 * n,
            Batch::Crba => n * n,
            Batch::Rnea | Batch::Aba | Batch::Gravity => n,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Batch::Pose(_) => "frame_pose",
            Batch::Jacobian(_) => "frame_jacobian",
            Batch::PoseJacobian(_) => "frame_pose_and_jacobian",
            Batch::Rnea => "rnea",
            Batch::Aba => "aba",
            Batch::Gravity => "gravity",
            Batch::Crba => "crba",
        }
    }
}

/// `what` at one configuration (`row`: q, then q̇ and q̈ or τ as it takes them), appended to
/// `out`: the one code path of the single-state methods and the batches.
fn eval(
    model: &eda::Model,
    data: &mut Data,
    jac: &mut Jacobian,
    what: Batch,
    row: &[&[f64]],
    out: &mut Vec<f64>,
) {
    let n = model.dof();
    match what {
        Batch::Pose(f) | Batch::Jacobian(f) | Batch::PoseJacobian(f) => {
            // one forward pass for the pose, the Jacobian, or both
            forward_kinematics(model, data, row[0]);
            if !matches!(what, Batch::Jacobian(_)) {
                out.extend_from_slice(&homogeneous(&frame_pose(model, data, f)));
            }
            if !matches!(what, Batch::Pose(_)) {
                frame_jacobian(model, data, f, jac);
                for r in 0..6 {
                    out.extend((0..n).map(|c| jac[(r, c)]));
                }
            }
        }
        Batch::Rnea => {
            inverse_dynamics(model, data, row[0], row[1], row[2]);
            out.extend_from_slice(data.tau.as_slice());
        }
        Batch::Aba => {
            forward_dynamics(model, data, row[0], row[1], row[2]);
            out.extend_from_slice(data.ddq.as_slice());
        }
        Batch::Gravity => {
            gravity_torques(model, data, row[0]);
            out.extend_from_slice(data.gravity.as_slice());
        }
        Batch::Crba => {
            mass_matrix(model, data, row[0]);
            let m = &data.mass_matrix;
            out.extend((0..n * n).map(|k| m[(k / n, k % n)]));
        }
    }
}

#[pymethods]
impl Model {
    /// The built-in KUKA LBR iiwa14 (Drake's published model), its rotor inertia included
    /// unless `armature` is False; tip frame `flange`.
    #[staticmethod]
    #[pyo3(signature = (armature = true))]
    fn iiwa14(armature: bool) -> PyResult<Self> {
        let options = UrdfOptions {
            armature,
            ..Default::default()
        };
        eda::Model::from_urdf_str(eda::model::IIWA14_URDF, "iiwa14", &options)
            .map(Self::new)
            .map_err(err)
    }

    /// A model from a URDF file: `tip` keeps the chain from the root to that link (others
    /// locked); `tools` adds frames as (name, parent, xyz in m, rpy in rad).
    #[staticmethod]
    #[pyo3(signature = (path, tip = None, armature = true, tools = None))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        tip: Option<String>,
        armature: bool,
        tools: Option<Vec<ToolFrame>>,
    ) -> PyResult<Self> {
        let options = UrdfOptions {
            tip,
            armature,
            ..Default::default()
        };
        let mut model = py
            .allow_threads(|| eda::Model::from_urdf_file(&path, &options))
            .map_err(err)?;
        for (name, parent, xyz, rpy) in tools.unwrap_or_default() {
            model
                .add_frame(&name, &parent, Pose::from_xyz_rpy(xyz, rpy))
                .map_err(err)?;
        }
        Ok(Self::new(model))
    }

    /// The model's name.
    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    /// Number of joints n.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Whether the dynamics take the revolute-chain path (6 or 7 revolute joints in a chain:
    /// ABA and CRBA sized at build time; equal to the general path to rounding).
    #[getter]
    fn revolute_chain(&self) -> bool {
        self.model.revolute_chain()
    }

    /// Joint names, root to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Lower position limits (rad or m).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.model.joints().iter().map(|j| j.lower).collect())
    }

    /// Upper position limits (rad or m).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(py, self.model.joints().iter().map(|j| j.upper).collect())
    }

    /// Velocity limits (rad/s or m/s).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(
            py,
            self.model
                .joints()
                .iter()
                .map(|j| j.velocity_limit)
                .collect(),
        )
    }

    /// Effort limits (N·m or N).
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array1(
            py,
            self.model.joints().iter().map(|j| j.effort_limit).collect(),
        )
    }

    /// Names of every frame (links and tools).
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.clone()).collect()
    }

    /// The pose of `frame` (default: the tip) at q as a 4×4 homogeneous matrix (world).
    #[pyo3(signature = (q, frame = None))]
    fn frame_pose<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (q, f) = (self.q(&q, "q")?, self.frame(frame)?);
        Ok(array2(py, 4, 4, self.single(Batch::Pose(f), &[q])?))
    }

    /// The world-aligned 6×n Jacobian `[linear; angular]` of `frame` (default: the tip) at q.
    #[pyo3(signature = (q, frame = None))]
    fn frame_jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (q, f) = (self.q(&q, "q")?, self.frame(frame)?);
        let n = self.model.dof();
        Ok(array2(py, 6, n, self.single(Batch::Jacobian(f), &[q])?))
    }

    /// `frame_pose` and `frame_jacobian` from one forward pass: (4×4 pose, 6×n Jacobian), as a
    /// controller's tick needs them (one call instead of two, each with its own pass).
    #[pyo3(signature = (q, frame = None))]
    fn frame_pose_and_jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        frame: Option<&str>,
    ) -> PyResult<Matrices<'py>> {
        let (q, f) = (self.q(&q, "q")?, self.frame(frame)?);
        let n = self.model.dof();
        let mut both = self.single(Batch::PoseJacobian(f), &[q])?;
        let jacobian = both.split_off(16);
        Ok((array2(py, 4, 4, both), array2(py, 6, n, jacobian)))
    }

    /// Inverse dynamics τ = M(q) q̈ + c(q, q̇) + g(q) (RNEA), N·m.
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        qd: PyArrayLike1<'py, f64, AllowTypeChange>,
        qdd: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let inputs = [self.q(&q, "q")?, self.q(&qd, "qd")?, self.q(&qdd, "qdd")?];
        Ok(array1(py, self.single(Batch::Rnea, &inputs)?))
    }

    /// The joint-space inertia M(q) (CRBA, armature included), n×n.
    fn crba<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(&q, "q")?;
        let n = self.model.dof();
        Ok(array2(py, n, n, self.single(Batch::Crba, &[q])?))
    }

    /// Forward dynamics q̈ (ABA) for torque τ at (q, q̇), gravity acting.
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
        qd: PyArrayLike1<'py, f64, AllowTypeChange>,
        tau: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let inputs = [self.q(&q, "q")?, self.q(&qd, "qd")?, self.q(&tau, "tau")?];
        Ok(array1(py, self.single(Batch::Aba, &inputs)?))
    }

    /// The gravity torques g(q), N·m.
    fn gravity<'py>(
        &mut self,
        py: Python<'py>,
        q: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.q(&q, "q")?;
        Ok(array1(py, self.single(Batch::Gravity, &[q])?))
    }

    /// `frame_pose` for every row of Q (N×n): N×4×4. The GIL is released while it runs.
    #[pyo3(signature = (q, frame = None))]
    fn frame_pose_batch<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike2<'py, f64, AllowTypeChange>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let f = self.frame(frame)?;
        let (rows, out) = self.batch(py, Batch::Pose(f), &[&q])?;
        Ok(array3(py, (rows, 4, 4), out))
    }

    /// `frame_jacobian` for every row of Q: N×6×n.
    #[pyo3(signature = (q, frame = None))]
    fn frame_jacobian_batch<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike2<'py, f64, AllowTypeChange>,
        frame: Option<&str>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let f = self.frame(frame)?;
        let (rows, out) = self.batch(py, Batch::Jacobian(f), &[&q])?;
        Ok(array3(py, (rows, 6, self.model.dof()), out))
    }

    /// `rnea` for every row of Q, Q̇, Q̈ (each N×n): N×n.
    fn rnea_batch<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike2<'py, f64, AllowTypeChange>,
        qd: PyArrayLike2<'py, f64, AllowTypeChange>,
        qdd: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (rows, out) = self.batch(py, Batch::Rnea, &[&q, &qd, &qdd])?;
        Ok(array2(py, rows, self.model.dof(), out))
    }

    /// `aba` for every row of Q, Q̇, T (each N×n): N×n.
    fn aba_batch<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike2<'py, f64, AllowTypeChange>,
        qd: PyArrayLike2<'py, f64, AllowTypeChange>,
        tau: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (rows, out) = self.batch(py, Batch::Aba, &[&q, &qd, &tau])?;
        Ok(array2(py, rows, self.model.dof(), out))
    }

    /// `gravity` for every row of Q: N×n.
    fn gravity_batch<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (rows, out) = self.batch(py, Batch::Gravity, &[&q])?;
        Ok(array2(py, rows, self.model.dof(), out))
    }

    /// `crba` for every row of Q: N×n×n.
    fn crba_batch<'py>(
        &self,
        py: Python<'py>,
        q: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let n = self.model.dof();
        let (rows, out) = self.batch(py, Batch::Crba, &[&q])?;
        Ok(array3(py, (rows, n, n), out))
    }

    fn __repr__(&self) -> String {
        format!("Model('{}', {} joints)", self.model.name, self.model.dof())
    }
}

/// The most rows a batch takes (one call's inputs are copied once; the result is bounded by
/// [`crate::MAX_VALUES`] as well).
const MAX_BATCH_ROWS: usize = 10_000_000;

impl Model {
    fn batch(
        &self,
        py: Python<'_>,
        what: Batch,
        inputs: &[&PyArrayLike2<'_, f64, AllowTypeChange>],
    ) -> PyResult<(usize, Vec<f64>)> {
        let n = self.model.dof();
        let mut rows = None;
        let mut columns = Vec::new();
        for (k, a) in inputs.iter().enumerate() {
            // bounded before the input is copied
            let r = a.as_array().dim().0;
            if r > MAX_BATCH_ROWS {
                return Err(err(format!("{r} rows: at most {MAX_BATCH_ROWS} per call")));
            }
            let (r, v) = matrix(a, rows, n, ["q", "qd", "third"][k.min(2)])?;
            rows = Some(r);
            columns.push(v);
        }
        let rows = rows.unwrap_or(0);
        let model = &self.model;
        // the output bounded and reserved before any row is computed
        let mut out = crate::reserve(
            rows.saturating_mul(what.width(n)),
            &format!("{}_batch's result", what.name()),
        )?;
        let out = py.allow_threads(move || {
            let mut data = Data::new(model);
            let mut jac = Jacobian::zeros(n);
            for r in 0..rows {
                let mut row: [&[f64]; 3] = [&[]; 3];
                for (k, c) in columns.iter().enumerate() {
                    row[k] = &c[r * n..(r + 1) * n];
                }
                eval(
                    model,
                    &mut data,
                    &mut jac,
                    what,
                    &row[..columns.len()],
                    &mut out,
                );
            }
            out
        });
        let per = what.width(n);
        if let Some(k) = out.iter().position(|x| !x.is_finite()) {
            return Err(err(format!(
                "{}_batch: the result of row {} is not finite (its inputs are too large)",
                what.name(),
                k / per
            )));
        }
        Ok((rows, out))
    }
}
