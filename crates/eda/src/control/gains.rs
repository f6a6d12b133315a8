//! Each element's stiffness and damping as the joints see them at a configuration: the
//! linearisation the stability check ([`super::stability`]) closes around M(q).

use nalgebra::DMatrix;

use super::impedance::{Controller, Element, ElementKind};
use crate::kinematics::{forward_kinematics, frame_jacobian};

/// One element's gains seen from the joints ([`Controller::joint_space_gains`]).
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpaceGains {
    /// The element's kind.
    pub kind: ElementKind,
    /// Its stiffness in joint space (N·m/rad), n×n.
    pub stiffness: DMatrix<f64>,
    /// Its damping in joint space (N·m·s/rad), n×n.
    pub damping: DMatrix<f64>,
}

impl Controller {
    /// Every element's stiffness and damping seen from the joints at q, in the order they were
    /// added: Jᵀ K J and Jᵀ B J for task-space elements (the linearisation about a zero error;
    /// the orientation error's geometric term is dropped), K_q and B_q for joint elements. The
    /// stability check ([`super::stability`]) works on these.
    pub fn joint_space_gains(&mut self, q: &[f64]) -> Vec<JointSpaceGains> {
        let n = self.model.dof();
        forward_kinematics(&self.model, &mut self.data, q);
        let mut out = Vec::with_capacity(self.elements.len());
        for e in self.elements.iter_mut() {
            let is_position = matches!(e, Element::Position { .. });
            let (kind, k, b) = match e {
                Element::JointDamping { b } => {
                    (ElementKind::JointDamping, DMatrix::zeros(n, n), b.clone())
                }
                Element::NullSpace(ns) => {
                    let (k, b) = (ns.k.clone(), ns.b.clone());
                    let kk = ns.project_columns(&self.model, q, &k);
                    let bb = ns.project_columns(&self.model, q, &b);
                    (ElementKind::NullSpacePosture, kk, bb)
                }
                // zero away from the limits (its stiffness grows only inside the zone)
                Element::Barrier(_) => (
                    ElementKind::JointLimitBarrier,
                    DMatrix::zeros(n, n),
                    DMatrix::zeros(n, n),
                ),
                Element::JointImpedance { k, b, .. } => {
                    (ElementKind::JointImpedance, k.clone(), b.clone())
                }
                Element::Position { frame, k, b, .. }
                | Element::Orientation { frame, k, b, .. } => {
                    let row = if is_position { 0 } else { 3 };
                    frame_jacobian(&self.model, &self.data, *frame, &mut self.jacobian);
                    let j = DMatrix::from_fn(3, n, |r, c| self.jacobian[(row + r, c)]);
                    let kk = DMatrix::from_fn(3, 3, |r, c| k[(r, c)]);
                    let bb = DMatrix::from_fn(3, 3, |r, c| b[(r, c)]);
                    let kind = if row == 0 {
                        ElementKind::Position
                    } else {
                        ElementKind::Orientation
                    };
                    (kind, j.transpose() * kk * &j, j.transpose() * bb * &j)
                }
            };
            out.push(JointSpaceGains {
                kind,
                stiffness: k,
                damping: b,
            });
        }
        out
    }
}
