//! The physical range of every numeric key of the simulated world's section of a task file
//! ([`crate::Scene`]) and of a tool's contact ([`crate::Tool`]), declared once.

use eda_task::ranges::KeyRange;

/// The farthest a canvas may be from the robot's base (m).
const L: f64 = 10.0;

const fn r(key: &'static str, min: f64, max: f64, unit: &'static str) -> KeyRange {
    KeyRange::new(key, min, max, unit)
}

/// The range of every numeric key of the scene and of a tool's contact.
pub(crate) const RANGES: &[KeyRange] = &[
    r("robot.tools[].contact.length_m", 0.0, 2.0, "m"),
    r("robot.tools[].contact.width_m", 0.0, 2.0, "m"),
    r("robot.tools[].contact.points_x", 1.0, 100.0, ""),
    r("robot.tools[].contact.points_y", 1.0, 100.0, ""),
    // the table, the canvas
    r("environment.table.height_m", -3.0, 3.0, "m"),
    r("environment.table.stiffness_n_per_m", 0.0, 1e8, "N/m"),
    r("environment.table.damping_n_s_per_m", 0.0, 1e6, "N·s/m"),
    r("environment.table.friction", 0.0, 10.0, ""),
    r("environment.table.friction_velocity_m_s", 0.0, 10.0, "m/s"),
    r("environment.canvas.origin_m[]", -L, L, "m"),
    r("environment.canvas.size_m[]", 0.0, L, "m"),
    r("environment.canvas.resolution_m", 0.0, 0.1, "m"),
    r("environment.canvas.pen_radius_m", 0.0, 0.1, "m"),
    r("environment.canvas.threshold_n", 0.0, 1e4, "N"),
    // the simulated arm
    r("environment.sim.substeps", 1.0, 1000.0, ""),
    r("environment.sim.viscous_friction", 0.0, 1e3, "N·m·s/rad"),
    r("environment.sim.coulomb_friction", 0.0, 1e3, "N·m"),
    r("environment.sim.coulomb_velocity_rad_s", 0.0, 10.0, "rad/s"),
    r("environment.sim.q_noise_rad", 0.0, 0.1, "rad"),
    r("environment.sim.seed", 0.0, 1.8446744073709552e19, ""),
    r("environment.sim.armature_scale[]", 0.0, 10.0, ""),
    r("environment.sim.joint_armature[]", 0.0, 100.0, "kg·m²"),
    r(
        "environment.sim.joint_viscous_friction[]",
        0.0,
        1e3,
        "N·m·s/rad",
    ),
    r("environment.sim.joint_coulomb_friction[]", 0.0, 1e3, "N·m"),
    r("environment.sim.joint_stribeck_friction[]", 0.0, 1e3, "N·m"),
    r(
        "environment.sim.joint_coulomb_friction_cos[]",
        -1e3,
        1e3,
        "N·m",
    ),
    r(
        "environment.sim.joint_coulomb_friction_sin[]",
        -1e3,
        1e3,
        "N·m",
    ),
    r(
        "environment.sim.stribeck_velocity_rad_s",
        0.0,
        10.0,
        "rad/s",
    ),
    r("environment.sim.payload.mass_kg", 0.0, 50.0, "kg"),
    r("environment.sim.payload.com_m[]", -2.0, 2.0, "m"),
    r("environment.sim.torque_lag_s", 0.0, 0.1, "s"),
    r("environment.sim.joint_torque_offset[]", -50.0, 50.0, "N·m"),
    r(
        "environment.sim.joint_elasticity_nm_per_rad[]",
        100.0,
        1e6,
        "N·m/rad",
    ),
    r(
        "environment.sim.joint_elasticity_damping_nms_per_rad[]",
        0.0,
        1e3,
        "N·m·s/rad",
    ),
    r("environment.sim.torque_delay_s", 0.0, 0.1, "s"),
    r(
        "environment.sim.position_servo.stiffness_nm_per_rad",
        0.0,
        1e7,
        "N·m/rad",
    ),
    r(
        "environment.sim.position_servo.damping_nms_per_rad",
        0.0,
        1e5,
        "N·m·s/rad",
    ),
];
