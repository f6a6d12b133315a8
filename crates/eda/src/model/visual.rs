//! How a robot's links look: a URDF's `<visual>` elements, kept for drawing (the report's 3-D
//! replay) and never used by the dynamics. Boxes, cylinders and spheres as they are; meshes
//! from STL files (binary or ASCII) found beside the URDF, within a bound on their size.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::spatial::Pose;

/// The most triangles a model's meshes may have together (more are not loaded: those links
/// are drawn as capsules).
pub const MAX_TRIANGLES: usize = 300_000;

/// The largest mesh file read (bytes).
const MAX_MESH_BYTES: u64 = 64 << 20;

/// A shape of a link's look.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A box of these edge lengths (m), centred on its origin.
    Box {
        /// x, y, z edge lengths (m).
        size: [f64; 3],
    },
    /// A cylinder along its origin's z axis, centred on it.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A mesh file (`filename` as the URDF gives it), scaled per axis.
    Mesh {
        /// The URDF's `filename`.
        file: String,
        /// Scale per axis.
        scale: [f64; 3],
        /// Its triangles (three vertices, x y z each, in its own frame, unscaled), once loaded;
        /// empty when it was not: `missing` says why.
        triangles: Arc<Vec<[f32; 9]>>,
        /// Why it was not loaded, when it was not.
        missing: Option<String>,
    },
}

/// One `<visual>` of a link: its shape at `origin` in the body the link is fixed to.
#[derive(Clone, Debug, PartialEq)]
pub struct Visual {
    /// The link's name.
    pub link: String,
    /// The body the link moves with; `None` for a link fixed to the world.
    pub body: Option<usize>,
    /// The shape's pose in that body's frame (the world's for `None`).
    pub origin: Pose,
    /// The shape.
    pub shape: Shape,
}

/// Where a mesh's `filename` is on disk, from the URDF's folder `dir`: a plain path relative
/// to it, `file://…`, or `package://NAME/REST` (NAME/REST in `dir` or a folder above it, or
/// REST in a folder named NAME there; eda does not read ROS's package path).
pub fn mesh_path(file: &str, dir: &Path) -> Option<PathBuf> {
    if let Some(rest) = file.strip_prefix("file://") {
        let p = PathBuf::from(rest);
        return p.is_file().then_some(p);
    }
    if let Some(rest) = file.strip_prefix("package://") {
        let (package, inner) = rest.split_once('/').filter(|(p, _)| !p.is_empty())?;
        return dir
            .ancestors()
            .take(4)
            .flat_map(|a| [a.join(package).join(inner), a.join(inner)])
            .find(|p| p.is_file());
    }
    let p = dir.join(file);
    p.is_file().then_some(p)
}

/// The triangles of an STL file (binary or ASCII).
pub fn read_stl(path: &Path) -> Result<Vec<[f32; 9]>, String> {
    let size = std::fs::metadata(path).map_err(|e| e.to_string())?.len();
    if size > MAX_MESH_BYTES {
        return Err(format!("{size} bytes, more than {MAX_MESH_BYTES}"));
    }
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    // binary: an 80-byte header, the count, 50 bytes a triangle (an ASCII file may start with
    // "solid" too: the binary layout decides)
    if bytes.len() >= 84 {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if count.checked_mul(50).and_then(|b| b.checked_add(84)) == Some(bytes.len()) {
            let f =
                |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
            let triangles: Vec<[f32; 9]> = (0..count)
                .map(|t| std::array::from_fn(|k| f(84 + 50 * t + 12 + 4 * k)))
                .collect();
            return check(triangles);
        }
    }
    let text =
        std::str::from_utf8(&bytes).map_err(|_| "neither a binary nor an ASCII STL".to_owned())?;
    if !text.trim_start().starts_with("solid") {
        return Err("neither a binary nor an ASCII STL".into());
    }
    let mut vertices = Vec::new();
    for line in text.lines() {
        let mut words = line.split_whitespace();
        if words.next() == Some("vertex") {
            for w in words.take(3) {
                vertices.push(w.parse::<f32>().map_err(|_| format!("a vertex '{line}'"))?);
            }
        }
    }
    if vertices.len() % 9 != 0 {
        return Err("its vertices are not whole triangles".into());
    }
    check(
        vertices
            .chunks_exact(9)
            .map(|c| std::array::from_fn(|k| c[k]))
            .collect(),
    )
}

fn check(triangles: Vec<[f32; 9]>) -> Result<Vec<[f32; 9]>, String> {
    if triangles.iter().flatten().any(|v| !v.is_finite()) {
        return Err("a vertex that is not a finite number".into());
    }
    if triangles.is_empty() {
        return Err("no triangles".into());
    }
    Ok(triangles)
}

/// Load every mesh of `visuals` found from `dir` ([`mesh_path`]), up to [`MAX_TRIANGLES`] in
/// all; a mesh not loaded says why.
pub(crate) fn load_meshes(visuals: &mut [Visual], dir: &Path) {
    let mut total = 0usize;
    for v in visuals {
        let Shape::Mesh {
            file,
            triangles,
            missing,
            ..
        } = &mut v.shape
        else {
            continue;
        };
        let Some(path) = mesh_path(file, dir) else {
            *missing = Some(format!("{file} not found beside the URDF"));
            continue;
        };
        let is_stl = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("stl"));
        if !is_stl {
            *missing = Some(format!("{file}: only STL meshes are read"));
            continue;
        }
        match read_stl(&path) {
            Ok(t) if total + t.len() <= MAX_TRIANGLES => {
                total += t.len();
                *triangles = Arc::new(t);
                *missing = None;
            }
            Ok(t) => {
                *missing = Some(format!(
                    "{file}: {} triangles would bring the model's meshes over {MAX_TRIANGLES}",
                    t.len()
                ))
            }
            Err(e) => *missing = Some(format!("{}: {e}", path.display())),
        }
    }
}
