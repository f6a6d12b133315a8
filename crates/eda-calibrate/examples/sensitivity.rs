//! The ±25 % question: which of the simulated arm's parameters move its predictions?
//!
//! Free-space letters (LASA G and W learned by a DMP) and circles, each at two stiffnesses and
//! two speeds, on a nominal arm (the model's rotors; 0.5 N·m·s/rad viscous, 0.5 N·m Coulomb
//! and 0.5 N·m Stribeck friction per joint; a 1 kg payload 5 cm beyond the flange; a 2 ms
//! torque lag and a 1 ms delay). Each parameter group is set 25 % below and above its nominal
//! value, the others nominal, and the table gives the change of the predicted tracking error
//! (RMS of the flange from its virtual position) and how far the predicted path moves (RMS, as
//! a share of the nominal tracking error).
//!
//! `cargo run --release -p eda-calibrate --example sensitivity` (a few seconds; markdown on
//! standard output, as in docs/calibration.md).

use eda_calibrate::study::{sensitivity, Effect, Factor};
use eda_calibrate::Param;
use eda_sim::TaskSpec;

const N: usize = 7;

/// A task moving the flange (pointing down) along `trajectory` for `duration` s at stiffness k.
fn task(name: &str, trajectory: &str, duration: f64, k: f64) -> TaskSpec {
    let text = format!(
        r#"
name = "{name}"
control_period_s = 0.001
[robot]
home_q_rad = [0.0, 0.6, 0.0, -1.4, 0.0, 1.14, 0.0]
settle_s = 0.5
[[phases]]
name = "move"
duration_s = {duration}
joint_damping = 1.0
max_start_jump_m = 0.05                   # the uncompensated payload sags m g / K
null_space = {{ frame = "flange", stiffness = 20.0, damping = 10.0 }}
[[phases.position]]
frame = "flange"
stiffness = {k}
damping = {b}
trajectory = [{trajectory}]
[[phases.orientation]]
frame = "flange"
stiffness = 50.0
damping = 5.0
matrix = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]
"#,
        b = k / 10.0
    );
    let mut spec = TaskSpec::from_toml(&text, &format!("{name}.toml")).expect("a study task");
    spec.base_dir = std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data"));
    spec
}

fn letter(shape: &str, tau: f64, k: f64) -> TaskSpec {
    let term = format!(
        r#"{{ type = "dmp", demo = "lasa/{shape}_1.csv", size_m = 0.2, centre_m = [0.6, 0.0, 0.41], duration_s = {tau} }}"#
    );
    let speed = if tau < 6.0 { "fast" } else { "slow" };
    task(&format!("{shape} {speed} K={k}"), &term, tau + 1.0, k)
}

fn circle(omega: f64, k: f64) -> TaskSpec {
    let term = format!(
        r#"{{ type = "constant", position_m = [0.6, 0.0, 0.41] }}, {{ type = "oscillation", radius_m = 0.06, omega_rad_s = {omega}, plane = "xy", ramp_s = 0.5 }}"#
    );
    let speed = if omega > 1.5 { "fast" } else { "slow" };
    task(&format!("circle {speed} K={k}"), &term, 6.0, k)
}

fn factors() -> Vec<Factor> {
    let all = |g: &str| Param::group(g, N).expect("a group");
    let f = Factor::uniform;
    vec![
        f("rotor inertia (×1)", all("armature"), 1.0),
        f("viscous friction (0.5 N·m·s/rad)", all("viscous"), 0.5),
        f("Coulomb friction (0.5 N·m)", all("coulomb"), 0.5),
        f("Stribeck friction (0.5 N·m)", all("stribeck"), 0.5),
        f("payload mass (1 kg)", all("payload"), 1.0),
        f(
            "payload centre of mass (5 cm)",
            vec![Param::PayloadCom(2)],
            0.05,
        ),
        f("torque lag (2 ms)", all("lag"), 0.002),
        f("torque delay (1 ms)", all("delay"), 0.001),
    ]
}

fn main() -> Result<(), String> {
    let tasks = [
        letter("GShape", 8.0, 400.0),
        letter("GShape", 4.0, 400.0),
        letter("GShape", 8.0, 1600.0),
        letter("GShape", 4.0, 1600.0),
        letter("WShape", 4.0, 1600.0),
        circle(1.0, 400.0),
        circle(2.0, 400.0),
        circle(1.0, 1600.0),
        circle(2.0, 1600.0),
    ];
    let factors = factors();
    let start = std::time::Instant::now();
    let results: Vec<Vec<Effect>> = tasks
        .iter()
        .map(|t| sensitivity(t, N, &factors, 0.25))
        .collect::<Result<_, _>>()?;
    let names: Vec<&str> = tasks.iter().map(|t| t.name.as_str()).collect();
    let header = |first: &str| {
        println!("| {first} | {} |", names.join(" | "));
        println!("|---|{}", "---|".repeat(names.len()));
    };
    println!("Predicted tracking error of the nominal arm (RMS, mm):\n");
    header("");
    let nominal: Vec<String> = results
        .iter()
        .map(|r| format!("{:.2}", r[0].tracking_nominal_m * 1e3))
        .collect();
    println!("| nominal | {} |", nominal.join(" | "));
    println!("\nChange of the predicted tracking error at −25 % / +25 % of each parameter (%):\n");
    header("parameter");
    for (i, f) in factors.iter().enumerate() {
        let cells: Vec<String> = results
            .iter()
            .map(|r| {
                format!(
                    "{:+.1} / {:+.1}",
                    100.0 * r[i].change[0],
                    100.0 * r[i].change[1]
                )
            })
            .collect();
        println!("| {} | {} |", f.name, cells.join(" | "));
    }
    println!(
        "\nHow far the predicted path moves at ±25 % (RMS, the larger of the two, as a share of the nominal tracking error, %):\n"
    );
    header("parameter");
    for (i, f) in factors.iter().enumerate() {
        let cells: Vec<String> = results
            .iter()
            .map(|r| {
                let e = &r[i];
                format!(
                    "{:.1}",
                    100.0 * e.shift_m[0].max(e.shift_m[1]) / e.tracking_nominal_m
                )
            })
            .collect();
        println!("| {} | {} |", f.name, cells.join(" | "));
    }
    eprintln!(
        "{} tasks × {} runs in {:.1} s",
        tasks.len(),
        2 * factors.len() + 1,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}
