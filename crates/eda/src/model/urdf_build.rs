//! Assembling a [`Model`] from the parsed links and joints of a URDF ([`Model::from_urdf_file`]): the link tree, the chain
//! to a selected tip, bodies for the moving joints (fixed and locked joints merge their child
//! into the parent body), frames for every link.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Rotation3, Unit, Vector3};

use super::urdf::{align_z_to, parse, LockedMass, UrdfJoint, UrdfLink, UrdfOptions};
use super::{Body, Frame, FrameId, Joint, JointKind, Model, RigidInertia, STANDARD_GRAVITY};
use crate::error::{did_you_mean, Error, Result};
use crate::spatial::Pose;

/// The links as a tree: each link's parent joint and child joints, and the root.
struct Tree<'a> {
    link_index: HashMap<&'a str, usize>,
    parent_joint: Vec<Option<usize>>,
    children: Vec<Vec<usize>>,
    root: usize,
}

fn tree<'a>(origin: &str, links: &'a [UrdfLink], joints: &[UrdfJoint]) -> Result<Tree<'a>> {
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
    let mut joint_names = std::collections::HashSet::new();
    for j in joints {
        if !joint_names.insert(j.name.as_str()) {
            return Err(not_tree(format!(
                "joint '{}' is defined twice (line {})",
                j.name, j.line
            )));
        }
    }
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
    Ok(Tree {
        link_index,
        parent_joint,
        children,
        root,
    })
}

/// The links on the path root → `tip` (every link may move when no tip is selected).
fn chain_to(
    tree: &Tree,
    links: &[UrdfLink],
    joints: &[UrdfJoint],
    tip: Option<&String>,
) -> Result<Option<Vec<bool>>> {
    let Some(tip) = tip else {
        return Ok(None);
    };
    let t = *tree
        .link_index
        .get(tip.as_str())
        .ok_or_else(|| Error::UnknownFrame {
            name: tip.clone(),
            hint: crate::error::frames_hint(tip, links.iter().map(|l| l.name.as_str())),
        })?;
    let mut mark = vec![false; links.len()];
    let mut l = t;
    mark[l] = true;
    while let Some(j) = tree.parent_joint[l] {
        l = tree.link_index[joints[j].parent.as_str()];
        mark[l] = true;
    }
    Ok(Some(mark))
}

/// The model of the URDF's links and joints (named `name`; `origin` names the file in errors).
pub(super) fn build(
    origin: &str,
    name: &str,
    links: Vec<UrdfLink>,
    joints: Vec<UrdfJoint>,
    armature: &HashMap<String, f64>,
    options: &UrdfOptions,
) -> Result<Model> {
    let tree = tree(origin, &links, &joints)?;
    let on_chain = chain_to(&tree, &links, &joints, options.tip.as_ref())?;
    let mut model = Model {
        name: name.to_owned(),
        gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY),
        joints: Vec::new(),
        bodies: Vec::new(),
        frames: Vec::new(),
        tip: FrameId(0),
        fixed_mass: 0.0,
        dropped_mass: 0.0,
        visuals: Vec::new(),
        chain: false,
    };
    // Depth-first from the root: (link, body it is fixed to, X_body_link, locked?)
    // (…, and the number of moving joints above it)
    let mut stack = vec![(tree.root, None::<usize>, Pose::identity(), false, 0usize)];
    let mut visited = vec![false; links.len()];
    // the default tip: the end of the longest chain (the most moving joints; the later leaf
    // on a tie), a UR5's tool0 rather than its fixed `base` frame
    let (mut tip_leaf, mut tip_depth) = (0, 0);
    while let Some((li, body, x_bl, locked, depth)) = stack.pop() {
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
        // a locked link's look where it is locked, with its body
        for (origin, shape) in &link.visuals {
            model.visuals.push(super::Visual {
                link: link.name.clone(),
                body,
                origin: x_bl * *origin,
                shape: shape.clone(),
            });
        }
        if tree.children[li].is_empty() && depth >= tip_depth {
            (tip_leaf, tip_depth) = (model.frames.len() - 1, depth);
        }
        // push in reverse so that children are visited in document order
        for &ji in tree.children[li].iter().rev() {
            let j = &joints[ji];
            let ci = tree.link_index[j.child.as_str()];
            let active = j.kind.is_some() && !locked && on_chain.as_ref().is_none_or(|m| m[ci]);
            if let (true, Some(m)) = (active, &j.mimic) {
                return Err(Error::NotATree {
                    origin: format!("{origin}:{}", j.line),
                    message: format!(
                        "joint '{}' mimics '{m}': coupled joints are not modelled; select a chain without it (--tip), or make it fixed",
                        j.name
                    ),
                });
            }
            match (active, j.kind) {
                (true, Some(kind)) => {
                    let (b, x_child) =
                        add_joint(&mut model, j, kind, body, &x_bl, armature, options);
                    stack.push((ci, Some(b), x_child, false, depth + 1));
                }
                _ => stack.push((
                    ci,
                    body,
                    x_bl * j.origin * locked_motion(j),
                    locked || j.kind.is_some(),
                    depth,
                )),
            }
        }
    }
    if let Some(i) = visited.iter().position(|v| !v) {
        return Err(Error::NotATree {
            origin: origin.to_owned(),
            message: format!(
                "link '{}' is not reachable from the root '{}' (joint loop)",
                links[i].name, links[tree.root].name
            ),
        });
    }
    model.tip = match &options.tip {
        Some(t) => model.frame_id(t)?,
        None => FrameId(tip_leaf),
    };
    check_moving_mass(&model)?;
    model.chain = model.is_revolute_chain();
    Ok(model)
}

/// Add the moving joint `j` (its axis turned onto the body's z) and the body it moves, on
/// `parent` at X_parent_link = `x_bl`; returns the body and X_body_child-link.
fn add_joint(
    model: &mut Model,
    j: &UrdfJoint,
    kind: JointKind,
    parent: Option<usize>,
    x_bl: &Pose,
    armature: &HashMap<String, f64>,
    options: &UrdfOptions,
) -> (usize, Pose) {
    let r_axis = align_z_to(&j.axis);
    let placement = *x_bl * j.origin * Pose::new(r_axis, Vector3::zeros());
    model.joints.push(Joint {
        name: j.name.clone(),
        kind,
        parent,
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
    (
        model.bodies.len() - 1,
        Pose::new(r_axis.inverse(), Vector3::zeros()),
    )
}

/// The motion of a fixed joint (none), or of a locked one at 0 clamped into its limits.
fn locked_motion(j: &UrdfJoint) -> Pose {
    let q = if j.kind.is_some() {
        0.0_f64.clamp(j.lower, j.upper)
    } else {
        0.0
    };
    match j.kind {
        Some(JointKind::Revolute) => Pose::new(
            Rotation3::from_axis_angle(&Unit::new_unchecked(j.axis), q),
            Vector3::zeros(),
        ),
        Some(JointKind::Prismatic) => Pose::from_translation(j.axis * q),
        None => Pose::identity(),
    }
}

/// A moving body without mass and inertia (its own or its descendants') and without armature
/// makes M(q) singular: refused.
fn check_moving_mass(model: &Model) -> Result<()> {
    for (i, b) in model.bodies.iter().enumerate() {
        let has_descendant_mass = model.bodies[i..]
            .iter()
            .enumerate()
            .any(|(k, bb)| bb.inertia.mass > 0.0 && is_ancestor(model, i, i + k));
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
    Ok(())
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

impl Model {
    /// Load a URDF file. Errors name the file, the line and the element.
    pub fn from_urdf_file(path: impl AsRef<Path>, options: &UrdfOptions) -> Result<Self> {
        let path = path.as_ref();
        let text = crate::io::read_text(path, crate::io::MAX_INPUT_BYTES)?;
        let mut model = Self::from_urdf_str(&text, &path.display().to_string(), options)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        super::visual::load_meshes(&mut model.visuals, dir);
        Ok(model)
    }

    /// Load a URDF from text; `origin` names it in error messages.
    pub fn from_urdf_str(text: &str, origin: &str, options: &UrdfOptions) -> Result<Self> {
        let p = parse(text, origin)?;
        build(origin, &p.name, p.links, p.joints, &p.armature, options)
    }
}
