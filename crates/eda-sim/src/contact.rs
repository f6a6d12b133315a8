//! Compliant contact of the table with the tool's points.

use crate::scene::Table;
use nalgebra::Vector3;

/// The force of `table` on a single contact point at `p` moving at `v` (world), zero above the
/// surface: a normal spring-damper (never pulling) and regularised Coulomb friction.
#[inline]
pub fn table_force(table: &Table, p: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let depth = table.height_m - p.z;
    if depth <= 0.0 {
        return Vector3::zeros();
    }
    let fn_ = (table.stiffness_n_per_m * depth - table.damping_n_s_per_m * v.z).max(0.0);
    let vt2 = v.x * v.x + v.y * v.y;
    let k = -table.friction * fn_
        / (vt2 + table.friction_velocity_m_s * table.friction_velocity_m_s).sqrt();
    Vector3::new(k * v.x, k * v.y, fn_)
}
