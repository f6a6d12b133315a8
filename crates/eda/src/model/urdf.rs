//! URDF loading: links, joints (revolute, continuous, prismatic, fixed), inertials, limits, and
//! Drake's `<drake:rotor_inertia>`/`<drake:gear_ratio>` transmissions as armature.
//! Geometry (visual, collision, meshes, `package://` paths) is ignored.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use super::{Body, Frame, FrameId, Joint, JointKind, Model, RigidInertia, STANDARD_GRAVITY};
use crate::error::{did_you_mean, Error, Result};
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

struct UrdfLink {
    name: String,
    inertial: Option<(RigidInertia, u32)>,
}

struct UrdfJoint {
    name: String,
    line: u32,
    kind: Option<JointKind>, // None = fixed

    origin: Pose,
    axis: Vector3<f64>,
    parent: String,
    child: String,
    lower: f64,
    upper: f64,
    effort: f64,
    velocity: f64,
    damping: f64,
    friction: f64,
}

struct Ctx<'a> {
    origin: &'a str,
    doc: &'a roxmltree::Document<'a>,
}

impl Ctx<'_> {
    fn line(&self, node: roxmltree::Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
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

fn parse_link(ctx: &Ctx, node: roxmltree::Node) -> Result<UrdfLink> {
    let name = node
        .attribute("name")
        .ok_or_else(|| ctx.err(node, "<link> without a name"))?
        .to_owned();
    let inertial = match child(node, "inertial") {
        None => None,
        Some(inode) => {
            let pose = ctx.origin_pose(inode)?;
            let mnode = child(inode, "mass").ok_or_else(|| {
                ctx.err(inode, format!("link '{name}': <inertial> without <mass>"))
            })?;
            let mass = ctx.number(mnode, "value", None)?;
            if mass <= 0.0 {
                return Err(Error::BadInertia {
                    link: name,
                    message: format!("non-positive mass {mass} kg (line {})", ctx.line(mnode)),
                });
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
            check_inertia(&name, &i_local, ctx.line(inode2))?;
            let r = pose.rotation.matrix();
            let i_link = r * i_local * r.transpose();
            Some((
                RigidInertia::from_com(mass, pose.translation, i_link),
                ctx.line(inode),
            ))
        }
    };
    Ok(UrdfLink { name, inertial })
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
        None => Vector3::x(),
        Some(a) => {
            let v = Vector3::from(ctx.numbers::<3>(a, "xyz", Some([1.0, 0.0, 0.0]))?);
            if v.norm() < 1e-9 {
                return Err(ctx.err(a, format!("joint '{name}': zero axis")));
            }
            v.normalize()
        }
    };
    let (mut lower, mut upper, mut effort, mut velocity) = (
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::INFINITY,
        f64::INFINITY,
    );
    if let Some(l) = child(node, "limit") {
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
    if let Some(d) = child(node, "dynamics") {
        damping = ctx.number(d, "damping", Some(0.0))?;
        friction = ctx.number(d, "friction", Some(0.0))?;
    }
    Ok(UrdfJoint {
        line: ctx.line(node),
        kind,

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
fn align_z_to(axis: &Vector3<f64>) -> Rotation3<f64> {
    let z = Vector3::z();
    if axis.dot(&z) < -1.0 + 1e-12 {
        return Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    }
    Rotation3::rotation_between(&z, axis).unwrap_or_else(Rotation3::identity)
}

impl Model {
    /// Load a URDF file. Errors name the file, the line and the element.
    pub fn from_urdf_file(path: impl AsRef<Path>, options: &UrdfOptions) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_urdf_str(&text, &path.display().to_string(), options)
    }

    /// Load a URDF from text; `origin` names it in error messages.
    pub fn from_urdf_str(text: &str, origin: &str, options: &UrdfOptions) -> Result<Self> {
        let doc = roxmltree::Document::parse(text).map_err(|e| Error::Urdf {
            origin: origin.to_owned(),
            line: e.pos().row,
            message: format!("not well-formed XML: {e}"),
        })?;
        let ctx = Ctx { origin, doc: &doc };
        let robot = doc.root_element();
        if robot.tag_name().name() != "robot" {
            return Err(ctx.err(robot, "the root element must be <robot>"));
        }
        let mut links = Vec::new();
        let mut joints = Vec::new();
        let mut armature = HashMap::new();
        for node in robot.children().filter(|n| n.is_element()) {
            match node.tag_name().name() {
                "link" => links.push(parse_link(&ctx, node)?),
                "joint" => joints.push(parse_joint(&ctx, node)?),
                "transmission" => {
                    if let Some((j, a)) = parse_transmission(&ctx, node)? {
                        armature.insert(j, a);
                    }
                }
                _ => {}
            }
        }
        build(
            origin,
            robot.attribute("name").unwrap_or("robot"),
            links,
            joints,
            &armature,
            options,
        )
    }
}

fn build(
    origin: &str,
    name: &str,
    links: Vec<UrdfLink>,
    joints: Vec<UrdfJoint>,
    armature: &HashMap<String, f64>,
    options: &UrdfOptions,
) -> Result<Model> {
    let not_tree = |message: String| Error::NotATree {
        origin: origin.to_owned(),
        message,
    };
    let mut link_index = HashMap::new();
    for (i, l) in links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(not_tree(format!("link '{}' is defined twice", l.name)));
        }
    }
    let names = || links.iter().map(|l| l.name.as_str());
    // parent joint of each link, children joints of each link
    let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (ji, j) in joints.iter().enumerate() {
        let find = |link: &str, role: &'static str| {
            link_index
                .get(link)
                .copied()
                .ok_or_else(|| Error::MissingLink {
                    origin: format!("{origin}:{}", j.line),
                    joint: j.name.clone(),
                    role,
                    link: link.to_owned(),
                    hint: did_you_mean(link, names()),
                })
        };
        let p = find(&j.parent, "parent")?;
        let c = find(&j.child, "child")?;
        if let Some(other) = parent_joint[c] {
            return Err(not_tree(format!(
                "link '{}' is the child of two joints, '{}' and '{}' (joint loop or duplicate)",
                j.child, joints[other].name, j.name
            )));
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    let roots: Vec<usize> = (0..links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    let root = match roots.as_slice() {
        [r] => *r,
        [] => {
            return Err(not_tree(
                "every link has a parent joint: the joints form a loop".into(),
            ))
        }
        many => {
            return Err(not_tree(format!(
                "several root links ({}): the links must form one tree",
                many.iter()
                    .map(|&i| links[i].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )))
        }
    };

    // Links on the path root → tip, when a tip is selected.
    let on_chain: Option<Vec<bool>> = match &options.tip {
        None => None,
        Some(tip) => {
            let t = *link_index
                .get(tip.as_str())
                .ok_or_else(|| Error::UnknownFrame {
                    name: tip.clone(),
                    hint: did_you_mean(tip, names()),
                })?;
            let mut mark = vec![false; links.len()];
            let mut l = t;
            mark[l] = true;
            while let Some(j) = parent_joint[l] {
                l = link_index[joints[j].parent.as_str()];
                mark[l] = true;
            }
            Some(mark)
        }
    };

    let mut model = Model {
        name: name.to_owned(),
        gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
        joints: Vec::new(),
        bodies: Vec::new(),
        frames: Vec::new(),
        tip: FrameId(0),
        fixed_mass: 0.0,
        dropped_mass: 0.0,
    };
    // Depth-first from the root: (link, body it is fixed to, X_body_link, locked?)
    let mut stack = vec![(root, None::<usize>, Pose::identity(), false)];
    let mut visited = vec![false; links.len()];
    let mut last_leaf = 0;
    while let Some((li, body, x_bl, locked)) = stack.pop() {
        visited[li] = true;
        let link = &links[li];
        if let Some((inertia, _)) = &link.inertial {
            match body {
                _ if locked && options.locked_mass == LockedMass::Drop => {
                    model.dropped_mass += inertia.mass
                }
                None => model.fixed_mass += inertia.mass,
                Some(b) => model.bodies[b].inertia += inertia.transformed(&x_bl),
            }
        }
        model.frames.push(Frame {
            name: link.name.clone(),
            body,
            placement: x_bl,
        });
        let frame_id = model.frames.len() - 1;
        if children[li].is_empty() {
            last_leaf = frame_id;
        }
        // push in reverse so that children are visited in document order
        for &ji in children[li].iter().rev() {
            let j = &joints[ji];
            let ci = link_index[j.child.as_str()];
            let active = j.kind.is_some() && !locked && on_chain.as_ref().is_none_or(|m| m[ci]);
            if let (true, Some(kind)) = (active, j.kind) {
                let r_axis = align_z_to(&j.axis);
                let placement = x_bl * j.origin * Pose::new(r_axis, Vector3::zeros());
                model.joints.push(Joint {
                    name: j.name.clone(),
                    kind,
                    parent: body,
                    placement,
                    lower: j.lower,
                    upper: j.upper,
                    velocity_limit: j.velocity,
                    effort_limit: j.effort,
                    armature: if options.armature {
                        armature.get(&j.name).copied().unwrap_or(0.0)
                    } else {
                        0.0
                    },
                    damping: j.damping,
                    friction: j.friction,
                });
                model.bodies.push(Body {
                    name: j.child.clone(),
                    inertia: RigidInertia::zero(),
                });
                let b = model.bodies.len() - 1;
                stack.push((
                    ci,
                    Some(b),
                    Pose::new(r_axis.inverse(), Vector3::zeros()),
                    false,
                ));
            } else {
                // fixed, or locked at 0 clamped into its limits
                let q = if j.kind.is_some() {
                    0.0_f64.clamp(j.lower, j.upper)
                } else {
                    0.0
                };
                let motion = match j.kind {
                    Some(JointKind::Revolute) => Pose::new(
                        Rotation3::from_axis_angle(&Unit::new_unchecked(j.axis), q),
                        Vector3::zeros(),
                    ),
                    Some(JointKind::Prismatic) => Pose::from_translation(j.axis * q),
                    None => Pose::identity(),
                };
                let now_locked = locked || j.kind.is_some();
                stack.push((ci, body, x_bl * j.origin * motion, now_locked));
            }
        }
    }
    if let Some(i) = visited.iter().position(|v| !v) {
        return Err(not_tree(format!(
            "link '{}' is not reachable from the root '{}' (joint loop)",
            links[i].name, links[root].name
        )));
    }
    model.tip = match &options.tip {
        Some(t) => model.frame_id(t)?,
        None => FrameId(last_leaf),
    };
    // A moving body without mass and inertia makes M(q) singular.
    for (i, b) in model.bodies.iter().enumerate() {
        let has_descendant_mass = model.bodies[i..]
            .iter()
            .enumerate()
            .any(|(k, bb)| bb.inertia.mass > 0.0 && is_ancestor(&model, i, i + k));
        if !has_descendant_mass && model.joints[i].armature == 0.0 {
            return Err(Error::BadInertia {
                link: b.name.clone(),
                message: format!(
                    "joint '{}' moves no mass and has no armature: the mass matrix would be singular",
                    model.joints[i].name
                ),
            });
        }
    }
    Ok(model)
}

/// Whether body `a` is `b` or an ancestor of `b`.
pub(crate) fn is_ancestor(model: &Model, a: usize, b: usize) -> bool {
    let mut k = Some(b);
    while let Some(i) = k {
        if i == a {
            return true;
        }
        k = model.joints()[i].parent;
    }
    false
}
