//! `eda new`: a commented, runnable, minimal task file for a robot, from a template. The start
//! pose is the tip's position at the robot's home configuration (forward kinematics), and the
//! damping follows the arm (a damping ratio for the tool, joint damping the light wrists of a
//! URDF without rotor inertia can take), so that the file passes `eda check` as written.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context};
use eda::kinematics::{forward_kinematics, frame_pose};
use eda::model::UrdfOptions;
use eda::{Data, Model};

use crate::Failure;

/// What the task does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Template {
    /// Hold the tool where it is, compliant.
    Hold,
    /// Move the tool 10 cm sideways and back (minimum-jerk submovements).
    PointToPoint,
    /// Draw a 3 cm circle in the air with a ramped oscillation.
    Circle,
    /// Bend the second and fourth joints and back (joint-space impedance).
    JointMove,
    /// Draw a learned shape in the air: a DMP learned from a LASA demonstration (the G), 10 cm
    /// across in the horizontal plane at the tip's height (the demonstration is written beside
    /// the task, `NAME.demo.csv`).
    Draw,
}

/// The demonstration the draw template learns (LASA Handwriting Dataset, `data/lasa/`, whose
/// README gives its source and terms).
const DRAW_DEMO: &str = include_str!("../../../data/lasa/GShape_1.csv");

/// Arguments of `eda new`.
#[derive(clap::Args)]
pub struct NewArgs {
    /// The template.
    #[arg(value_enum)]
    template: Template,
    /// A URDF (its path is written into the task relative to the task's folder); the built-in
    /// iiwa14 when omitted.
    #[arg(long)]
    robot: Option<PathBuf>,
    /// The URDF's tip link (default: the end of its longest chain).
    #[arg(long)]
    tip: Option<String>,
    /// The home configuration (rad, comma-separated); default: the iiwa's, or for a URDF each
    /// joint at 0, or mid-range when 0 is outside its limits.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    home: Option<Vec<f64>>,
    /// Write the task here (refused when the file exists); standard output without it.
    #[arg(short, long)]
    output: Option<PathBuf>,
}

/// The iiwa's home for the templates: elbow bent, the flange in front of the base.
const IIWA_HOME: [f64; 7] = [0.0, 0.5, 0.0, -1.5, 0.0, 1.0, 0.0];

/// `eda new`.
pub fn new(a: &NewArgs) -> Result<(), Failure> {
    let model = match &a.robot {
        None => Model::iiwa14(),
        Some(u) => Model::from_urdf_file(
            u,
            &UrdfOptions {
                tip: a.tip.clone(),
                ..Default::default()
            },
        )?,
    };
    let home = match (&a.home, &a.robot) {
        (Some(q), _) => q.clone(),
        (None, None) => IIWA_HOME.to_vec(),
        (None, Some(_)) => model
            .joints()
            .iter()
            .map(|j| {
                if (j.lower..=j.upper).contains(&0.0) {
                    0.0
                } else {
                    0.5 * (j.lower + j.upper)
                }
            })
            .collect(),
    };
    model.check_vector("--home", &home)?;
    if let Some((i, j)) = model
        .joints()
        .iter()
        .enumerate()
        .find(|(i, j)| !(j.lower..=j.upper).contains(&home[*i]))
    {
        return Err(Failure::Input(anyhow!(
            "--home: joint {} at {} rad is outside its limits [{}, {}] rad",
            i + 1,
            home[i],
            j.lower,
            j.upper
        )));
    }
    let robot_line = match &a.robot {
        None => "model = \"iiwa14\"".to_owned(),
        Some(u) => {
            let path = relative_to(u, a.output.as_deref())?;
            let tip = a
                .tip
                .as_ref()
                .map_or(String::new(), |t| format!("\ntip = {t:?}"));
            format!("model = {path:?}{tip}")
        }
    };
    let demo = match (a.template, &a.output) {
        (Template::Draw, None) => {
            return Err(Failure::Input(anyhow!(
                "the draw template needs -o FILE: its demonstration is written beside it"
            )))
        }
        (Template::Draw, Some(path)) => {
            let demo = path.with_extension("demo.csv");
            create_new(&demo, DRAW_DEMO)?;
            demo.file_name().map(|n| n.to_string_lossy().into_owned())
        }
        _ => None,
    };
    let text = task_text(a.template, &model, &home, &robot_line, demo.as_deref());
    match &a.output {
        None => print!("{text}"),
        Some(path) => {
            create_new(path, &text)?;
            println!(
                "wrote {}: check it with `eda check {}`, run it with `eda run {}`",
                path.display(),
                path.display(),
                path.display()
            );
        }
    }
    Ok(())
}

/// Write `text` to a new file at `path` (refused when one is there).
fn create_new(path: &Path, text: &str) -> Result<(), Failure> {
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .with_context(|| format!("cannot create {} (it is not overwritten)", path.display()))?;
    file.write_all(text.as_bytes())
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// The URDF's path as the task file will resolve it: relative to the task's folder (absolute
/// when the task goes to standard output).
fn relative_to(urdf: &Path, task: Option<&Path>) -> Result<String, Failure> {
    let urdf = std::fs::canonicalize(urdf)
        .with_context(|| format!("cannot resolve {}", urdf.display()))?;
    let Some(task) = task else {
        return Ok(urdf.display().to_string());
    };
    let dir = task
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let dir = std::fs::canonicalize(dir)
        .with_context(|| format!("cannot resolve the folder of {}", task.display()))?;
    let common = dir
        .components()
        .zip(urdf.components())
        .take_while(|(a, b)| a == b)
        .count();
    let mut rel = PathBuf::new();
    for _ in dir.components().skip(common) {
        rel.push("..");
    }
    for c in urdf.components().skip(common) {
        rel.push(c);
    }
    rel.to_str()
        .map(str::to_owned)
        .ok_or_else(|| Failure::Input(anyhow!("the URDF's path is not UTF-8")))
}

fn list(v: &[f64]) -> String {
    let parts: Vec<String> = v
        .iter()
        .map(|x| format!("{:.4}", if x.abs() < 5e-5 { 0.0 } else { *x }))
        .collect();
    format!("[{}]", parts.join(", "))
}

/// Per joint, gains each joint's inertia M_ii at `q` can take at 1 ms with a period of delay:
/// damping up to a tenth of M_ii/Δt (at most `b_max`) and stiffness up to 0.02 M_ii/Δt² (at
/// most `k_max`). A URDF without rotor inertia has wrists of a few 10⁻⁴ kg·m².
fn joint_gains(model: &Model, q: &[f64], k_max: f64, b_max: f64) -> (Vec<f64>, Vec<f64>) {
    let mut data = Data::new(model);
    eda::dynamics::mass_matrix(model, &mut data, q);
    let dt = 1e-3;
    let round = |x: f64| (x * 1e4).floor() / 1e4;
    (0..model.dof())
        .map(|i| {
            let m = data.mass_matrix[(i, i)];
            (
                round((0.02 * m / (dt * dt)).min(k_max)),
                round((0.1 * m / dt).min(b_max)),
            )
        })
        .unzip()
}

/// The task file of `template` for `model` at `home`.
fn task_text(
    template: Template,
    model: &Model,
    home: &[f64],
    robot_line: &str,
    demo: Option<&str>,
) -> String {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, home);
    let tip = &model.frame(model.tip()).name;
    let p = frame_pose(model, &data, model.tip()).translation;
    let p = [p.x, p.y, p.z];
    let side = [p[0], p[1] + 0.1, p[2]];
    let b = list(&joint_gains(model, home, 30.0, 1.0).1);
    let name = match template {
        Template::Hold => "hold",
        Template::PointToPoint => "point-to-point",
        Template::Circle => "circle",
        Template::JointMove => "joint-move",
        Template::Draw => "draw",
    };
    let mut s = format!(
        "# Written by `eda new {name}` for robot '{}'; docs/task-files.md has every key.\n\
# Units: metres, radians, seconds, newtons. Check it with `eda check FILE`, run it with\n\
# `eda run FILE` (add `--robot fri:ADDR:PORT` for a KUKA over FRI).\n\
name = {name:?}\n\
description = \"A minimal {name} task\"\n\
control_period_s = 0.001\n\n\
[robot]\n\
{robot_line}\n\
# The simulated arm settles here before phase 0 (a real arm starts where it stands).\n\
home_q_rad = {}\n\n\
[[phases]]\n\
name = {name:?}\n\
duration_s = {:.1}\n\
# Joint damping: small enough for the arm's lightest joints at 1 ms.\n\
joint_damping = {b}\n",
        model.name,
        list(home),
        match template {
            Template::Hold => 3.0,
            Template::PointToPoint => 6.0,
            Template::Circle => 8.0,
            Template::JointMove => 6.0,
            Template::Draw => 9.0,
        },
    );
    let position = |s: &mut String, terms: &str| {
        let _ = write!(
            s,
            "\n# The tool, held to its virtual position by a spring and a damper (ζ = 1 from the\n\
# arm's task-space inertia). {tip} is at {} at home_q_rad (`eda model --q …`).\n\
[[phases.position]]\n\
frame = {tip:?}\n\
stiffness = 400.0                     # N/m\n\
damping_ratio = 1.0\n\
trajectory = [\n{terms}]\n",
            list(&p)
        );
    };
    match template {
        Template::Hold => position(
            &mut s,
            &format!("  {{ type = \"constant\", position_m = {} }},\n", list(&p)),
        ),
        Template::PointToPoint => position(
            &mut s,
            &format!(
                "  # there over 2 s from t = 0.5 s, then back: a displacement added to the first\n  {{ type = \"submovement\", from_m = {}, to_m = {}, start_s = 0.5, duration_s = 2.0 }},\n  {{ type = \"submovement\", amplitude_m = [0.0, -0.1, 0.0], start_s = 3.0, duration_s = 2.0 }},\n",
                list(&p),
                list(&side)
            ),
        ),
        Template::Circle => position(
            &mut s,
            &format!(
                "  {{ type = \"constant\", position_m = {} }},\n  # 3 cm, one turn every 2 s in the y-z plane, its radius ramped in over 1 s\n  {{ type = \"oscillation\", radius_m = 0.03, omega_rad_s = 3.1416, plane = \"yz\", start_s = 1.0, ramp_s = 1.0 }},\n",
                list(&p)
            ),
        ),
        Template::Draw => position(
            &mut s,
            &format!(
                "  # the G of the LASA Handwriting Dataset (the paper's shape), 10 cm across, drawn\n  # over 7 s from t = 1 s in the horizontal plane through the tip; `eda learn` shows the fit\n  {{ type = \"dmp\", demo = {:?}, size_m = 0.1, centre_m = {}, duration_s = 7.0, start_s = 1.0, smooth_window_s = 0.165 }},\n",
                demo.unwrap_or("demo.csv"),
                list(&p)
            ),
        ),
        Template::JointMove => {
            let n = model.dof();
            let mut bend = vec![0.0; n];
            let mut back = vec![0.0; n];
            for j in [1usize, 3].into_iter().filter(|&i| i < n) {
                let room = (model.joints()[j].upper - home[j]).min(0.3);
                bend[j] = room;
                back[j] = -room;
            }
            let _ = write!(
                s,
                "\n# Each joint held to its reference by a spring and a damper; the reference starts where\n\
# the arm is and moves by the amplitudes (minimum jerk).\n\
[[phases.joint_impedance]]\n\
stiffness = {}     # N·m/rad, per joint (the light ones softer)\n\
damping_ratio = 1.0\n\
moves = [\n\
  {{ start_s = 0.5, duration_s = 2.0, amplitude_rad = {} }},\n\
  {{ start_s = 3.0, duration_s = 2.0, amplitude_rad = {} }},\n\
]\n",
                list(&joint_gains(model, home, 30.0, 1.0).0),
                list(&bend),
                list(&back)
            );
        }
    }
    s
}
