//! `eda model`: load a robot description and print what eda makes of it.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Context};
use eda::dynamics::{forward_dynamics, gravity_torques, inverse_dynamics, mass_matrix};
use eda::kinematics::{forward_kinematics, frame_jacobian, frame_pose};
use eda::model::{JointKind, LockedMass, UrdfOptions};
use eda::spatial::so3;
use eda::{Data, FrameId, Jacobian, Model, Pose};
use nalgebra::{DMatrix, Vector3};
use serde::Deserialize;
use serde_json::{json, Value};

use crate::Failure;

/// Arguments of `eda model`.
#[derive(clap::Args)]
pub struct ModelArgs {
    /// A URDF file; the built-in KUKA LBR iiwa14 when omitted.
    urdf: Option<PathBuf>,
    /// Keep only the chain from the root to this link (other joints are locked).
    #[arg(long)]
    tip: Option<String>,
    /// Drop the mass of locked links instead of merging it into their parent body.
    #[arg(long)]
    drop_locked_mass: bool,
    /// Ignore rotor inertia (armature).
    #[arg(long)]
    no_armature: bool,
    /// Attach a tool frame to the tip: NAME=x,y,z (m) or NAME=x,y,z,roll,pitch,yaw (rad).
    #[arg(long, value_name = "NAME=x,y,z")]
    tool: Vec<String>,
    /// A JSON list of states {q, qd, qdd, tau} (qd, qdd, tau default to zeros).
    #[arg(long, value_name = "STATES.json")]
    states: Option<PathBuf>,
    /// Print the tip's (and the tools') pose at this configuration (rad, comma-separated) in a
    /// task file's keys: position_m, rpy_rad and quaternion, ready to paste.
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        value_name = "q1,…"
    )]
    q: Option<Vec<f64>>,
    /// Write everything as JSON to standard output.
    #[arg(long)]
    json: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    q: Vec<f64>,
    #[serde(default)]
    qd: Option<Vec<f64>>,
    #[serde(default)]
    qdd: Option<Vec<f64>>,
    #[serde(default)]
    tau: Option<Vec<f64>>,
}

/// Parse `NAME=x,y,z[,roll,pitch,yaw]`.
pub fn parse_tool(spec: &str) -> anyhow::Result<(String, Pose)> {
    let (name, nums) = spec
        .split_once('=')
        .with_context(|| format!("--tool '{spec}': expected NAME=x,y,z"))?;
    let v: Vec<f64> = nums
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--tool '{spec}': '{nums}' is not a list of numbers"))?;
    if v.iter().any(|x| !x.is_finite()) {
        bail!("--tool '{spec}': numbers must be finite");
    }
    match v.as_slice() {
        [x, y, z] => Ok((
            name.to_owned(),
            Pose::from_translation(Vector3::new(*x, *y, *z)),
        )),
        [x, y, z, r, p, w] => Ok((
            name.to_owned(),
            Pose::from_xyz_rpy([*x, *y, *z], [*r, *p, *w]),
        )),
        _ => bail!("--tool '{spec}': expected 3 (x,y,z) or 6 (x,y,z,roll,pitch,yaw) numbers"),
    }
}

fn matrix_rows(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|r| json!((0..m.ncols()).map(|c| m[(r, c)]).collect::<Vec<_>>()))
            .collect(),
    )
}

fn pose_json(x: &Pose) -> Value {
    let r = x.rotation.matrix();
    json!({
        "position_m": [x.translation.x, x.translation.y, x.translation.z],
        "rotation": (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect::<Vec<_>>(),
        "rotation_vector_rad": so3::log(&x.rotation).as_slice(),
    })
}

fn fmt_vec(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:10.4}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn fmt_limit(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "none".into()
    }
}

/// Run `eda model`.
pub fn run(args: &ModelArgs) -> Result<(), Failure> {
    let mut model = load_model(args)?;
    let tip_name = model.frame(model.tip()).name.clone();
    let mut reported: Vec<FrameId> = vec![model.tip()];
    for spec in &args.tool {
        let (name, offset) = parse_tool(spec)?;
        reported.push(model.add_frame(&name, &tip_name, offset)?);
    }
    let states: Vec<State> = match &args.states {
        None => Vec::new(),
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("cannot read {}", path.display()))?;
            serde_json::from_str(&text).map_err(|e| {
                anyhow::anyhow!("{}:{}:{}: {e}", path.display(), e.line(), e.column())
            })?
        }
    };
    let mut text = summary(&model, &tip_name);
    let poses = match &args.q {
        Some(q) => poses_at(&model, &reported, q, &mut text)?,
        None => Vec::new(),
    };
    let mut out_states = Vec::new();
    for (k, st) in states.iter().enumerate() {
        out_states.push(state_report(&model, &reported, k, st, &mut text)?);
    }
    if args.json {
        let joints: Vec<Value> = model
            .joints()
            .iter()
            .zip(model.bodies())
            .map(|(j, b)| {
                let lim = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
                json!({
                    "name": j.name, "kind": j.kind, "lower": lim(j.lower), "upper": lim(j.upper),
                    "velocity_limit": lim(j.velocity_limit), "effort_limit": lim(j.effort_limit),
                    "armature": j.armature, "body": b.name, "body_mass_kg": b.inertia.mass,
                    "body_com_m": b.inertia.com().as_slice(),
                })
            })
            .collect();
        let frames: Vec<&str> = model.frames().iter().map(|f| f.name.as_str()).collect();
        let doc = json!({
            "robot": model.name, "dof": model.dof(), "joints": joints,
            "total_mass_kg": model.total_mass(), "moving_mass_kg": model.moving_mass(),
            "dropped_mass_kg": model.dropped_mass(), "revolute_chain": model.revolute_chain(),
            "frames": frames, "tip": tip_name, "states": out_states, "poses_at_q": poses,
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&doc).context("serialising JSON")?
        );
    } else {
        print!("{text}");
    }
    Ok(())
}

/// The URDF given (the built-in iiwa14 without one), with the options of the command line.
fn load_model(args: &ModelArgs) -> Result<Model, Failure> {
    let options = UrdfOptions {
        tip: args.tip.clone(),
        locked_mass: if args.drop_locked_mass {
            LockedMass::Drop
        } else {
            LockedMass::Merge
        },
        armature: !args.no_armature,
    };
    Ok(match &args.urdf {
        Some(path) => Model::from_urdf_file(path, &options)?,
        None if args.tip.is_some() => {
            Model::from_urdf_str(eda::model::IIWA14_URDF, "models/iiwa14.urdf", &options)?
        }
        None => {
            let mut m = Model::iiwa14();
            if args.no_armature {
                m.set_armature(&vec![0.0; m.dof()])?;
            }
            m
        }
    })
}

/// The text summary of a model: joints, limits, armature, masses, frames.
fn summary(model: &Model, tip_name: &str) -> String {
    let mut text = String::new();
    let _ = writeln!(
        text,
        "robot '{}': {} degrees of freedom",
        model.name,
        model.dof()
    );
    let _ = writeln!(
        text,
        "{:<16} {:<9} {:>9} {:>9} {:>10} {:>10} {:>9} {:>9}",
        "joint", "kind", "lower", "upper", "vel limit", "effort", "armature", "mass kg"
    );
    for (j, b) in model.joints().iter().zip(model.bodies()) {
        let kind = match j.kind {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
        };
        let _ = writeln!(
            text,
            "{:<16} {:<9} {:>9} {:>9} {:>10} {:>10} {:>9.4} {:>9.4}",
            j.name,
            kind,
            fmt_limit(j.lower),
            fmt_limit(j.upper),
            fmt_limit(j.velocity_limit),
            fmt_limit(j.effort_limit),
            j.armature,
            b.inertia.mass
        );
    }
    let _ = writeln!(
        text,
        "total mass {:.4} kg (moving {:.4} kg, dropped {:.4} kg)",
        model.total_mass(),
        model.moving_mass(),
        model.dropped_mass()
    );
    let frames: Vec<&str> = model.frames().iter().map(|f| f.name.as_str()).collect();
    let _ = writeln!(text, "frames: {}", frames.join(", "));
    let _ = writeln!(text, "tip: {tip_name}");
    let _ = writeln!(text, "dynamics: {}", dynamics_path(model));
    let _ = writeln!(text, "{}", visuals_line(model));
    text
}

/// Which path the rigid-body algorithms take on this model.
fn dynamics_path(model: &Model) -> String {
    if model.revolute_chain() {
        format!(
            "the revolute-chain path ({} revolute joints in a chain: ABA and CRBA sized at build time)",
            model.dof()
        )
    } else {
        "the general path (the revolute-chain path needs 6 or 7 revolute joints in a chain)".into()
    }
}

/// How many visuals the replay draws, and the meshes it could not load (their links keep the
/// stick figure).
fn visuals_line(model: &Model) -> String {
    let v = model.visuals();
    let missing: Vec<String> = v
        .iter()
        .filter_map(|v| match &v.shape {
            eda::model::Shape::Mesh {
                missing: Some(why), ..
            } => Some(format!("{} ({why})", v.link)),
            _ => None,
        })
        .collect();
    let mut line = format!("visuals: {} for the replay", v.len() - missing.len());
    if !missing.is_empty() {
        line.push_str(&format!(
            "; not loaded, drawn as capsules: {}",
            missing.join("; ")
        ));
    }
    line
}

/// State `k`: the reported frames' poses and Jacobians, M(q), g(q), RNEA and ABA, appended to
/// `text` and returned as JSON.
fn state_report(
    model: &Model,
    reported: &[FrameId],
    k: usize,
    st: &State,
    text: &mut String,
) -> Result<Value, Failure> {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut jac = Jacobian::zeros(n);
    let zeros = vec![0.0; n];
    let qd = st.qd.as_deref().unwrap_or(&zeros);
    let qdd = st.qdd.as_deref().unwrap_or(&zeros);
    let tau = st.tau.as_deref().unwrap_or(&zeros);
    model.check_vector(&format!("state {k}: q"), &st.q)?;
    model.check_vector(&format!("state {k}: qd"), qd)?;
    model.check_vector(&format!("state {k}: qdd"), qdd)?;
    model.check_vector(&format!("state {k}: tau"), tau)?;
    forward_kinematics(model, &mut data, &st.q);
    let _ = writeln!(text, "\nstate {k}: q = [{}]", fmt_vec(&st.q));
    let mut frames_json = Vec::new();
    for &f in reported {
        let x = frame_pose(model, &data, f);
        frame_jacobian(model, &data, f, &mut jac);
        let name = &model.frame(f).name;
        let p = x.translation;
        let _ = writeln!(
            text,
            "  {name} position [{:.6}, {:.6}, {:.6}] m, rotation vector [{}] rad",
            p.x,
            p.y,
            p.z,
            fmt_vec(so3::log(&x.rotation).as_slice())
        );
        let _ = writeln!(
            text,
            "  {name} Jacobian (6×{n}, world-aligned, [linear; angular]):"
        );
        for r in 0..6 {
            let row: Vec<f64> = (0..n).map(|c| jac[(r, c)]).collect();
            let _ = writeln!(text, "    {}", fmt_vec(&row));
        }
        let jm = DMatrix::from_fn(6, n, |r, c| jac[(r, c)]);
        frames_json
            .push(json!({"frame": name, "pose": pose_json(&x), "jacobian": matrix_rows(&jm)}));
    }
    mass_matrix(model, &mut data, &st.q);
    let m = data.mass_matrix.clone();
    gravity_torques(model, &mut data, &st.q);
    let g = data.gravity.as_slice().to_vec();
    inverse_dynamics(model, &mut data, &st.q, qd, qdd);
    let rnea = data.tau.as_slice().to_vec();
    forward_dynamics(model, &mut data, &st.q, qd, tau);
    let aba = data.ddq.as_slice().to_vec();
    let _ = writeln!(text, "  M(q) (kg·m²):");
    for r in 0..n {
        let row: Vec<f64> = (0..n).map(|c| m[(r, c)]).collect();
        let _ = writeln!(text, "    {}", fmt_vec(&row));
    }
    let _ = writeln!(text, "  g(q) (N·m):            [{}]", fmt_vec(&g));
    let _ = writeln!(text, "  RNEA(q, qd, qdd) (N·m): [{}]", fmt_vec(&rnea));
    let _ = writeln!(text, "  ABA(q, qd, tau) (rad/s²): [{}]", fmt_vec(&aba));
    Ok(json!({
        "q": st.q, "qd": qd, "qdd": qdd, "tau": tau,
        "frames": frames_json,
        "mass_matrix": matrix_rows(&m),
        "gravity": g, "rnea": rnea, "aba": aba,
    }))
}

/// The reported frames' poses at `q` in a task file's keys, appended to `text` as lines to
/// paste; the same as JSON values.
fn poses_at(
    model: &Model,
    frames: &[FrameId],
    q: &[f64],
    text: &mut String,
) -> Result<Vec<Value>, Failure> {
    model.check_vector("--q", q)?;
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q);
    let mut out = Vec::new();
    for &f in frames {
        let x = frame_pose(model, &data, f);
        let p = x.translation;
        let (roll, pitch, yaw) = x.rotation.euler_angles();
        let u = nalgebra::UnitQuaternion::from_rotation_matrix(&x.rotation);
        let quat = [u.w, u.i, u.j, u.k];
        let name = &model.frame(f).name;
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{:.6}", if x.abs() < 5e-7 { 0.0 } else { *x }))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            text,
            "frame '{name}' at --q (paste into a task file):\n  position_m = [{}]\n  rpy_rad = [{}]\n  quaternion = [{}]",
            list(&[p.x, p.y, p.z]),
            list(&[roll, pitch, yaw]),
            list(&quat)
        );
        out.push(json!({
            "frame": name, "position_m": [p.x, p.y, p.z], "rpy_rad": [roll, pitch, yaw],
            "quaternion": quat,
        }));
    }
    Ok(out)
}
