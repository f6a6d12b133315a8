//! URDF loading: links, joints (revolute, continuous, prismatic, fixed), inertials, limits, and
//! Drake's `<drake:rotor_inertia>`/`<drake:gear_ratio>` transmissions as armature.
//! A link's `<visual>` geometry is kept for drawing (boxes, cylinders, spheres, meshes; see
//! [`super::visual`]); collision geometry is ignored.

use std::collections::HashMap;

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::{JointKind, RigidInertia, Shape};
use crate::error::{Error, Result};
use crate::spatial::Pose;

/// What happens to the mass of links beyond the selected chain, whose joints are locked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LockedMass {
    /// Lump the locked links (at q = 0, clamped to their limits) into the body they hang from.
    #[default]
    Merge,
    /// Leave them out of the dynamics (their mass is reported by [`Model::dropped_mass`]).
    Drop,
}

/// Options for [`Model::from_urdf_str`] and [`Model::from_urdf_file`].
#[derive(Clone, Debug)]
pub struct UrdfOptions {
    /// Keep only the chain from the root to this link; other movable joints are locked.
    /// `None`: keep every movable joint (serial chains and trees).
    pub tip: Option<String>,
    /// The mass of locked links.
    pub locked_mass: LockedMass,
    /// Read rotor inertia (armature) from Drake-style transmissions (default true).
    pub armature: bool,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        Self {
            tip: None,
            locked_mass: LockedMass::Merge,
            armature: true,
        }
    }
}

pub(super) struct UrdfLink {
    pub(super) name: String,
    pub(super) inertial: Option<(RigidInertia, u32)>,
    /// Its `<visual>`s: each shape at its origin in the link's frame.
    pub(super) visuals: Vec<(Pose, Shape)>,
}

pub(super) struct UrdfJoint {
    pub(super) name: String,
    pub(super) line: u32,
    pub(super) kind: Option<JointKind>, // None = fixed
    /// The joint this one mimics (`<mimic joint>`).
    pub(super) mimic: Option<String>,

    pub(super) origin: Pose,
    pub(super) axis: Vector3<f64>,
    pub(super) parent: String,
    pub(super) child: String,
    pub(super) lower: f64,
    pub(super) upper: f64,
    pub(super) effort: f64,
    pub(super) velocity: f64,
    pub(super) damping: f64,
    pub(super) friction: f64,
}

struct Ctx<'a> {
    origin: &'a str,
    /// Byte offset at which each line starts: a node's line by binary search (roxmltree's own
    /// position lookup scans the text from its start, quadratic over a long file).
    line_starts: Vec<usize>,
}

impl Ctx<'_> {
    fn line(&self, node: roxmltree::Node) -> u32 {
        self.line_starts
            .partition_point(|&s| s <= node.range().start) as u32
    }

    fn err(&self, node: roxmltree::Node, message: impl Into<String>) -> Error {
        Error::Urdf {
            origin: self.origin.to_owned(),
            line: self.line(node),
            message: message.into(),
        }
    }

    fn numbers<const N: usize>(
        &self,
        node: roxmltree::Node,
        attr: &str,
        default: Option<[f64; N]>,
    ) -> Result<[f64; N]> {
        let Some(text) = node.attribute(attr) else {
            return default.ok_or_else(|| {
                self.err(
                    node,
                    format!("<{}> needs attribute '{attr}'", node.tag_name().name()),
                )
            });
        };
        let parts: Vec<&str> = text.split_whitespace().collect();
        let bad = || {
            self.err(
                node,
                format!(
                    "<{}> attribute '{attr}' = \"{text}\" must be {N} finite number(s)",
                    node.tag_name().name()
                ),
            )
        };
        if parts.len() != N {
            return Err(bad());
        }
        let mut out = [0.0; N];
        for (o, p) in out.iter_mut().zip(parts) {
            *o = p.parse::<f64>().map_err(|_| bad())?;
            if !o.is_finite() {
                return Err(bad());
            }
        }
        Ok(out)
    }

    fn number(&self, node: roxmltree::Node, attr: &str, default: Option<f64>) -> Result<f64> {
        Ok(self.numbers::<1>(node, attr, default.map(|d| [d]))?[0])
    }

    fn origin_pose(&self, parent: roxmltree::Node) -> Result<Pose> {
        match child(parent, "origin") {
            None => Ok(Pose::identity()),
            Some(o) => Ok(Pose::from_xyz_rpy(
                self.numbers(o, "xyz", Some([0.0; 3]))?,
                self.numbers(o, "rpy", Some([0.0; 3]))?,
            )),
        }
    }
}

fn child<'a, 'input>(
    node: roxmltree::Node<'a, 'input>,
    name: &str,
) -> Option<roxmltree::Node<'a, 'input>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == name)
}

/// A link's `<visual>`s; a shape's sizes must be finite and positive (a mesh's scale
/// finite and non-zero), an unknown geometry is refused with its line.
fn parse_visuals(ctx: &Ctx, link: roxmltree::Node, name: &str) -> Result<Vec<(Pose, Shape)>> {
    let mut out = Vec::new();
    for v in link
        .children()
        .filter(|c| c.is_element() && c.tag_name().name() == "visual")
    {
        let origin = ctx.origin_pose(v)?;
        let Some(g) = child(v, "geometry") else {
            return Err(ctx.err(v, format!("link '{name}': <visual> without <geometry>")));
        };
        let Some(shape) = g.children().find(|c| c.is_element()) else {
            return Err(ctx.err(g, format!("link '{name}': <geometry> without a shape")));
        };
        let positive = |x: f64, what: &str| {
            if x > 0.0 {
                Ok(x)
            } else {
                Err(ctx.err(
                    shape,
                    format!(
                        "link '{name}': <{}> {what} {x} must be positive",
                        shape.tag_name().name()
                    ),
                ))
            }
        };
        let s = match shape.tag_name().name() {
            "box" => {
                let size = ctx.numbers::<3>(shape, "size", None)?;
                for x in size {
                    positive(x, "size")?;
                }
                Shape::Box { size }
            }
            "cylinder" => Shape::Cylinder {
                radius: positive(ctx.number(shape, "radius", None)?, "radius")?,
                length: positive(ctx.number(shape, "length", None)?, "length")?,
            },
            "sphere" => Shape::Sphere {
                radius: positive(ctx.number(shape, "radius", None)?, "radius")?,
            },
            "mesh" => {
                let file = shape
                    .attribute("filename")
                    .ok_or_else(|| {
                        ctx.err(shape, format!("link '{name}': <mesh> without a filename"))
                    })?
                    .to_owned();
                let scale = ctx.numbers::<3>(shape, "scale", Some([1.0; 3]))?;
                if scale.contains(&0.0) {
                    return Err(ctx.err(shape, format!("link '{name}': <mesh> scale with a zero")));
                }
                Shape::Mesh {
                    file,
                    scale,
                    triangles: Default::default(),
                    missing: Some("not loaded: the URDF was given as text, not as a file".into()),
                }
            }
            other => {
                return Err(ctx.err(
                    shape,
                    format!("link '{name}': <{other}> is not a box, cylinder, sphere or mesh"),
                ))
            }
        };
        out.push((origin, s));
    }
    Ok(out)
}

fn parse_link(ctx: &Ctx, node: roxmltree::Node) -> Result<UrdfLink> {
    let name = node
        .attribute("name")
        .ok_or_else(|| ctx.err(node, "<link> without a name"))?
        .to_owned();
    let visuals = parse_visuals(ctx, node, &name)?;
    let inertial = match child(node, "inertial") {
        None => None,
        Some(inode) => {
            let pose = ctx.origin_pose(inode)?;
            let mnode = child(inode, "mass").ok_or_else(|| {
                ctx.err(inode, format!("link '{name}': <inertial> without <mass>"))
            })?;
            let mass = ctx.number(mnode, "value", None)?;
            let bad = |message: String| ctx.err(mnode, format!("link '{name}': {message}"));
            if !(mass.is_finite() && mass >= 0.0) {
                return Err(bad(format!(
                    "mass {mass} kg must be finite and not negative"
                )));
            }
            let inode2 = child(inode, "inertia").ok_or_else(|| {
                ctx.err(
                    inode,
                    format!("link '{name}': <inertial> without <inertia>"),
                )
            })?;
            let g = |k: &str| ctx.number(inode2, k, Some(0.0));
            let (ixx, iyy, izz) = (g("ixx")?, g("iyy")?, g("izz")?);
            let (ixy, ixz, iyz) = (g("ixy")?, g("ixz")?, g("iyz")?);
            let i_local = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
            // an explicit zero mass with zero inertia: a massless frame (flanges, tool frames)
            if mass == 0.0 {
                if i_local.amax() != 0.0 {
                    return Err(bad("zero mass with a non-zero inertia".into()));
                }
                return Ok(UrdfLink {
                    name,
                    inertial: None,
                    visuals,
                });
            }
            check_inertia(&name, &i_local, ctx.line(inode2)).map_err(|e| match e {
                Error::BadInertia { link, message } => {
                    ctx.err(inode2, format!("link '{link}': {message}"))
                }
                other => other,
            })?;
            let r = pose.rotation.matrix();
            let i_link = r * i_local * r.transpose();
            Some((
                RigidInertia::from_com(mass, pose.translation, i_link),
                ctx.line(inode),
            ))
        }
    };
    Ok(UrdfLink {
        name,
        inertial,
        visuals,
    })
}

/// An inertia about the centre of mass must be symmetric positive definite; the principal
/// moments should also satisfy the triangle inequality (checked with a tolerance).
pub(crate) fn check_inertia(link: &str, i: &Matrix3<f64>, line: u32) -> Result<()> {
    let scale = i.amax().max(f64::MIN_POSITIVE);
    if (i - i.transpose()).amax() > 1e-12 * scale {
        return Err(Error::BadInertia {
            link: link.to_owned(),
            message: format!("inertia tensor is not symmetric (line {line})"),
        });
    }
    let eig = i.symmetric_eigenvalues();
    if eig.iter().any(|&e| e <= 0.0) {
        return Err(Error::BadInertia {
            link: link.to_owned(),
            message: format!(
                "inertia tensor is not positive definite (principal moments {:.3e}, {:.3e}, {:.3e} kg·m²; line {line})",
                eig[0], eig[1], eig[2]
            ),
        });
    }
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    let tol = 1e-9 * scale;
    if a + b < c - tol || a + c < b - tol || b + c < a - tol {
        return Err(Error::BadInertia {
            link: link.to_owned(),
            message: format!(
                "principal moments {a:.3e}, {b:.3e}, {c:.3e} kg·m² violate the triangle inequality (line {line})"
            ),
        });
    }
    Ok(())
}

fn parse_joint(ctx: &Ctx, node: roxmltree::Node) -> Result<UrdfJoint> {
    let name = node
        .attribute("name")
        .ok_or_else(|| ctx.err(node, "<joint> without a name"))?
        .to_owned();
    let ty = node
        .attribute("type")
        .ok_or_else(|| ctx.err(node, format!("joint '{name}' has no type")))?;
    let (kind, continuous) = match ty {
        "revolute" => (Some(JointKind::Revolute), false),
        "continuous" => (Some(JointKind::Revolute), true),
        "prismatic" => (Some(JointKind::Prismatic), false),
        "fixed" => (None, false),
        other => {
            return Err(ctx.err(
                node,
                format!("joint '{name}': type '{other}' is not supported (revolute, continuous, prismatic, fixed)"),
            ))
        }
    };
    let link_of = |role: &str| -> Result<String> {
        let n = child(node, role)
            .ok_or_else(|| ctx.err(node, format!("joint '{name}' has no <{role}>")))?;
        n.attribute("link")
            .map(str::to_owned)
            .ok_or_else(|| ctx.err(n, format!("joint '{name}': <{role}> without 'link'")))
    };
    let axis = match child(node, "axis") {
        // an axis means nothing on a fixed joint (descriptions often write 0 0 0 there)
        _ if kind.is_none() => Vector3::x(),
        None => Vector3::x(),
        Some(a) => {
            let v = Vector3::from(ctx.numbers::<3>(a, "xyz", Some([1.0, 0.0, 0.0]))?);
            if v.norm() < 1e-9 {
                return Err(ctx.err(a, format!("joint '{name}': zero axis")));
            }
            v.normalize()
        }
    };
    let mimic = child(node, "mimic").and_then(|m| m.attribute("joint").map(str::to_owned));
    if kind.is_some() && !continuous && child(node, "limit").is_none() {
        return Err(ctx.err(
            node,
            format!("joint '{name}': a {ty} joint needs <limit lower upper effort velocity> (the URDF specification requires it)"),
        ));
    }
    let (mut lower, mut upper, mut effort, mut velocity) = (
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::INFINITY,
        f64::INFINITY,
    );
    // a fixed joint's <limit> and <dynamics> mean nothing: real descriptions carry
    // `<limit effort="0" velocity="0"/>` on a mounting joint, so they are not read at all
    let moving = kind.is_some();
    if let Some(l) = child(node, "limit").filter(|_| moving) {
        if !continuous {
            lower = ctx.number(l, "lower", Some(0.0))?;
            upper = ctx.number(l, "upper", Some(0.0))?;
            if lower > upper {
                return Err(ctx.err(
                    l,
                    format!("joint '{name}': lower limit {lower} exceeds upper limit {upper}"),
                ));
            }
        }
        effort = ctx.number(l, "effort", Some(f64::INFINITY))?;
        velocity = ctx.number(l, "velocity", Some(f64::INFINITY))?;
        if effort <= 0.0 || velocity <= 0.0 {
            return Err(ctx.err(
                l,
                format!("joint '{name}': effort and velocity limits must be positive"),
            ));
        }
    }
    let (mut damping, mut friction) = (0.0, 0.0);
    if let Some(d) = child(node, "dynamics").filter(|_| moving) {
        damping = ctx.number(d, "damping", Some(0.0))?;
        friction = ctx.number(d, "friction", Some(0.0))?;
    }
    Ok(UrdfJoint {
        line: ctx.line(node),
        kind,
        mimic,

        origin: ctx.origin_pose(node)?,
        axis,
        parent: link_of("parent")?,
        child: link_of("child")?,
        lower,
        upper,
        effort,
        velocity,
        damping,
        friction,
        name,
    })
}

/// Drake's transmissions: `<actuator>` with `<drake:rotor_inertia value>` and
/// `<drake:gear_ratio value>` gives armature G²·J for the transmission's joint.
fn parse_transmission(ctx: &Ctx, node: roxmltree::Node) -> Result<Option<(String, f64)>> {
    let (Some(j), Some(a)) = (child(node, "joint"), child(node, "actuator")) else {
        return Ok(None);
    };
    let Some(joint) = j.attribute("name") else {
        return Ok(None);
    };
    let rotor = child(a, "rotor_inertia");
    let gear = child(a, "gear_ratio");
    match (rotor, gear) {
        (Some(r), g) => {
            let jr = ctx.number(r, "value", None)?;
            let ratio = match g {
                Some(g) => ctx.number(g, "value", None)?,
                None => 1.0,
            };
            if jr < 0.0 {
                return Err(ctx.err(r, "rotor inertia must be non-negative"));
            }
            Ok(Some((joint.to_owned(), ratio * ratio * jr)))
        }
        _ => Ok(None),
    }
}

/// The rotation taking the z axis to `axis` (unit).
pub(super) fn align_z_to(axis: &Vector3<f64>) -> Rotation3<f64> {
    let z = Vector3::z();
    if axis.dot(&z) < -1.0 + 1e-12 {
        return Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    }
    Rotation3::rotation_between(&z, axis).unwrap_or_else(Rotation3::identity)
}

/// The deepest element nesting a URDF may have (parsing recurses per level).
pub const MAX_XML_DEPTH: usize = 256;

/// The first place (line, depth) where elements nest deeper than `max`, by a scan that skips
/// comments, processing instructions, declarations and CDATA and reads quoted attributes.
fn too_deep(text: &str, max: usize) -> Option<(u32, usize)> {
    let b = text.as_bytes();
    let (mut i, mut depth, mut line) = (0, 0usize, 1u32);
    while i < b.len() {
        match b[i] {
            b'\n' => line += 1,
            b'<' if b[i..].starts_with(b"<!--") => {
                let end = text[i..].find("-->").map_or(b.len(), |e| i + e + 3);
                line += text[i..end].matches('\n').count() as u32;
                i = end;
                continue;
            }
            b'<' if b[i..].starts_with(b"<![CDATA[") => {
                let end = text[i..].find("]]>").map_or(b.len(), |e| i + e + 3);
                line += text[i..end].matches('\n').count() as u32;
                i = end;
                continue;
            }
            b'<' if b.get(i + 1).is_some_and(|c| *c == b'?' || *c == b'!') => {}
            b'<' if b.get(i + 1) == Some(&b'/') => depth = depth.saturating_sub(1),
            b'<' => {
                // an opening tag: to its '>' (outside quotes); `/>` closes it at once
                let mut j = i + 1;
                let mut quote = None;
                while j < b.len() {
                    match (quote, b[j]) {
                        (None, b'"' | b'\'') => quote = Some(b[j]),
                        (Some(q), c) if c == q => quote = None,
                        (None, b'>') => break,
                        (_, b'\n') => line += 1,
                        _ => {}
                    }
                    j += 1;
                }
                if b[j.saturating_sub(1)] != b'/' {
                    depth += 1;
                    if depth > max {
                        return Some((line, depth));
                    }
                }
                i = j + 1;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    None
}

/// A URDF's robot element as parsed: its name, links, joints and the transmissions' rotor
/// inertias by joint.
pub(super) struct Parsed {
    pub(super) name: String,
    pub(super) links: Vec<UrdfLink>,
    pub(super) joints: Vec<UrdfJoint>,
    pub(super) armature: HashMap<String, f64>,
}

/// Parse a URDF's text (`origin` names it in errors): bounded nesting, well-formed XML, a
/// `<robot>` root, and every link, joint and transmission checked as it is read.
pub(super) fn parse(text: &str, origin: &str) -> Result<Parsed> {
    if let Some((line, depth)) = too_deep(text, MAX_XML_DEPTH) {
        return Err(Error::Urdf {
            origin: origin.to_owned(),
            line,
            message: format!(
                "elements nested {depth} deep; a URDF needs a few (at most {MAX_XML_DEPTH})"
            ),
        });
    }
    let doc = roxmltree::Document::parse(text).map_err(|e| Error::Urdf {
        origin: origin.to_owned(),
        line: e.pos().row,
        message: format!("not well-formed XML: {e}"),
    })?;
    let line_starts = std::iter::once(0)
        .chain(text.match_indices('\n').map(|(i, _)| i + 1))
        .collect();
    let ctx = Ctx {
        origin,
        line_starts,
    };
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(ctx.err(robot, "the root element must be <robot>"));
    }
    let mut parsed = Parsed {
        name: robot.attribute("name").unwrap_or("robot").to_owned(),
        links: Vec::new(),
        joints: Vec::new(),
        armature: HashMap::new(),
    };
    for node in robot.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link" => parsed.links.push(parse_link(&ctx, node)?),
            "joint" => parsed.joints.push(parse_joint(&ctx, node)?),
            "transmission" => {
                if let Some((j, a)) = parse_transmission(&ctx, node)? {
                    parsed.armature.insert(j, a);
                }
            }
            _ => {}
        }
    }
    Ok(parsed)
}
