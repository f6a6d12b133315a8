//! The links' looks for the 3-D replay: the model's visuals (boxes, cylinders, spheres and
//! loaded meshes, each in its body's frame) and each body's orientation per frame, as JSON.

use eda::model::Shape;
use eda_task::record::Replay;

/// `[x, y, z, …]` with 0.1 mm (or 1e-4) resolution.
fn numbers(v: impl Iterator<Item = f64>) -> String {
    let items: Vec<String> = v.map(|x| format!("{x:.4}")).collect();
    format!("[{}]", items.join(","))
}

/// The replay's `visuals` (each: `body` (−1: the world), `p`, `q` (x, y, z, w), `kind` and
/// its sizes, a mesh's scaled triangles as `tri`) and `rot` (per frame, each body's
/// quaternion's x, y, z in thousandths, its w ≥ 0 left for the page to recover: 0.1° is
/// plenty to draw with, and the report stays small). A mesh that was not loaded is left out: its body keeps the stick figure.
pub(crate) fn visuals_json(replay: &Replay) -> (String, String) {
    let visuals: Vec<String> = replay
        .visuals
        .iter()
        .filter_map(|v| {
            let q = nalgebra::UnitQuaternion::from_rotation_matrix(&v.origin.rotation);
            let t = v.origin.translation;
            let shape = match &v.shape {
                Shape::Box { size } => format!(
                    "\"kind\":\"box\",\"size\":{}",
                    numbers(size.iter().copied())
                ),
                Shape::Cylinder { radius, length } => {
                    format!("\"kind\":\"cylinder\",\"radius\":{radius},\"length\":{length}")
                }
                Shape::Sphere { radius } => format!("\"kind\":\"sphere\",\"radius\":{radius}"),
                Shape::Mesh {
                    triangles, scale, ..
                } if !triangles.is_empty() => {
                    let flat = triangles
                        .iter()
                        .flat_map(|t| (0..9).map(move |k| t[k] as f64 * scale[k % 3]));
                    format!("\"kind\":\"mesh\",\"tri\":{}", numbers(flat))
                }
                Shape::Mesh { .. } => return None,
            };
            Some(format!(
                "{{\"body\":{},\"p\":[{:.5},{:.5},{:.5}],\"q\":[{:.6},{:.6},{:.6},{:.6}],{shape}}}",
                v.body.map_or(-1, |b| b as i64),
                t.x,
                t.y,
                t.z,
                q.i,
                q.j,
                q.k,
                q.w
            ))
        })
        .collect();
    let rot: Vec<String> = replay
        .rotations
        .iter()
        .map(|f| {
            let milli: Vec<String> = f
                .iter()
                .flat_map(|q| {
                    // q and −q are one rotation: the one with w ≥ 0
                    let s = if q[3] < 0.0 { -1.0 } else { 1.0 };
                    q[..3].iter().map(move |x| s * x)
                })
                .map(|x| format!("{}", (x * 1000.0).round() as i32))
                .collect();
            format!("[{}]", milli.join(","))
        })
        .collect();
    (
        format!("[{}]", visuals.join(",")),
        format!("[{}]", rot.join(",")),
    )
}
