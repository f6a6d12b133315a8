//! The revolute-chain path: algorithms for a chain of `N` revolute joints (joint i the child
//! of joint i − 1, every axis its body's z), their sizes known at build time: arrays of `N` on
//! the stack, no parents to look up, no bounds to check, no joint kind to match.
//!
//! The ABA works in world axes with each body's quantities about its own origin, where the
//! general path works in body frames. A body's articulated inertia then passes to its parent
//! by a translation alone (the lever arm a link's length, as in body frames, so the rounding
//! stays the general path's), not by a rotation and a translation; each rigid inertia is turned
//! into world axes once. The rank-one update goes to the parent after the translation, to the
//! moved U′, which keeps the division off the chain of dependent steps. World axes about the
//! world origin (no translations at all) were tried: 0.70 of the general path's time in one
//! criterion run, but the moments about the origin cost digits (q̈ 9e-13 of its size from the
//! general path's on the UR5, 2e-15 this way).

use nalgebra::{Matrix3, Vector3};

use crate::model::{Data, Model};
use crate::spatial::{Twist, Wrench};

/// A symmetric 3×3 matrix by its upper triangle: xx, xy, xz, yy, yz, zz.
#[derive(Clone, Copy, Default)]
struct Sym([f64; 6]);

/// Index of entry (a, b) of a [`Sym`], a ≤ b or not.
const SYM: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];

/// The (a, b) of a [`Sym`]'s six entries, in their order.
const UPPER: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

impl Sym {
    fn from_matrix(m: &Matrix3<f64>) -> Self {
        Sym([
            m[(0, 0)],
            m[(0, 1)],
            m[(0, 2)],
            m[(1, 1)],
            m[(1, 2)],
            m[(2, 2)],
        ])
    }

    fn scalar(s: f64) -> Self {
        Sym([s, 0.0, 0.0, s, 0.0, s])
    }

    #[inline(always)]
    fn at(&self, a: usize, b: usize) -> f64 {
        self.0[SYM[a][b]]
    }

    #[inline(always)]
    fn mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let m = &self.0;
        Vector3::new(
            m[0] * v.x + m[1] * v.y + m[2] * v.z,
            m[1] * v.x + m[3] * v.y + m[4] * v.z,
            m[2] * v.x + m[4] * v.y + m[5] * v.z,
        )
    }

    /// R S Rᵀ: R S (27 products), then the upper triangle of (R S) Rᵀ (18).
    #[inline(always)]
    fn rotated(&self, r: &Matrix3<f64>) -> Sym {
        let mut rs = [[0.0; 3]; 3];
        for (a, row) in rs.iter_mut().enumerate() {
            for (b, x) in row.iter_mut().enumerate() {
                *x = r[(a, 0)] * self.at(0, b)
                    + r[(a, 1)] * self.at(1, b)
                    + r[(a, 2)] * self.at(2, b);
            }
        }
        let e =
            |a: usize, b: usize| rs[a][0] * r[(b, 0)] + rs[a][1] * r[(b, 1)] + rs[a][2] * r[(b, 2)];
        Sym([e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2)])
    }
}

/// An articulated-body inertia of a chain's body, in 3×3 blocks as
/// [`crate::model::ArticulatedInertia`]: n = A ω + B v, f = Bᵀ ω + C v, A and C symmetric.
#[derive(Clone, Copy, Default)]
struct Articulated {
    a: Sym,
    b: Matrix3<f64>,
    c: Sym,
}

/// ABA on a revolute chain in world axes, each body's quantities about its own origin: only
/// translations between bodies (lever arms of a link's length, as in body frames), no
/// rotations in the backward pass; each rigid inertia is turned into world axes once.
// its own symbol (not inlined into the dispatch): profiles and instruction counts see it
#[inline(never)]
pub(super) fn aba<const N: usize>(model: &Model, data: &mut Data, qd: &[f64], tau: &[f64]) {
    let bodies: &[_; N] = model.bodies().try_into().expect("a chain of N bodies");
    let joints: &[_; N] = model.joints().try_into().expect("a chain of N joints");
    let x: &[_; N] = data.body_pose[..].try_into().expect("N poses");
    let qd: &[f64; N] = qd.try_into().expect("N rates");
    let tau: &[f64; N] = tau.try_into().expect("N torques");
    let mut z = [Vector3::zeros(); N];
    let mut r = [Vector3::zeros(); N];
    let mut c = [Twist::default(); N];
    let mut pa = [Wrench::default(); N];
    let mut ia = [Articulated::default(); N];
    // pass 1: axes, lever arms, velocities, velocity-product accelerations, inertias, biases
    let mut v = Twist::default();
    let mut origin = Vector3::zeros();
    for i in 0..N {
        let rot = x[i].rotation.matrix();
        let zi: Vector3<f64> = rot.column(2).into_owned();
        let ri = x[i].translation - origin;
        origin = x[i].translation;
        v.linear += v.angular.cross(&ri);
        let w = zi * qd[i];
        v.angular += w;
        c[i] = Twist::new(v.angular.cross(&w), v.linear.cross(&w));
        let body = &bodies[i].inertia;
        let h = rot * body.first_moment;
        let a = Sym::from_matrix(&body.rotational).rotated(rot);
        // a RigidInertia for its `apply` (I v written out on the Sym instead ran 8 % slower:
        // 0.80 of the general path against 0.74, `chain_vs_general`, alternating)
        let inertia = crate::model::RigidInertia {
            mass: body.mass,
            first_moment: h,
            rotational: Matrix3::new(
                a.0[0], a.0[1], a.0[2], a.0[1], a.0[3], a.0[4], a.0[2], a.0[4], a.0[5],
            ),
        };
        pa[i] = v.cross_force(&inertia.apply(&v));
        (z[i], r[i]) = (zi, ri);
        ia[i] = Articulated {
            a,
            b: crate::spatial::skew(&h),
            c: Sym::scalar(body.mass),
        };
    }
    // pass 2: articulated inertias from the tip to the root; U = I_A S = (f, n)
    let mut un = [Vector3::zeros(); N];
    let mut uf = [Vector3::zeros(); N];
    let mut d_inv = [0.0; N];
    let mut u = [0.0; N];
    for i in (0..N).rev() {
        let ai = ia[i];
        let zi = &z[i];
        let n = ai.a.mul(zi);
        let f = ai.b.tr_mul(zi);
        let di = 1.0 / (zi.dot(&n) + joints[i].armature);
        let ui = tau[i] - zi.dot(&pa[i].torque);
        (un[i], uf[i], d_inv[i], u[i]) = (n, f, di, ui);
        if i == 0 {
            break;
        }
        let ci = &c[i];
        let k = (ui - (n.dot(&ci.angular) + f.dot(&ci.linear))) * di;
        let pf = pa[i].force + ai.b.tr_mul(&ci.angular) + ai.c.mul(&ci.linear) + f * k;
        let pn = pa[i].torque + ai.a.mul(&ci.angular) + ai.b * ci.linear + n * k;
        let p = &r[i];
        pa[i - 1].force += pf;
        pa[i - 1].torque += pn + p.cross(&pf);
        translate_to_parent(&mut ia[i - 1], &ai, p, &f, &(n + p.cross(&f)), di);
    }
    // pass 3: accelerations from the root to the tip
    let mut a = Twist::new(Vector3::zeros(), -model.gravity);
    for i in 0..N {
        a.linear += a.angular.cross(&r[i]);
        a.angular += c[i].angular;
        a.linear += c[i].linear;
        let qdd = (u[i] - (un[i].dot(&a.angular) + uf[i].dot(&a.linear))) * d_inv[i];
        a.angular += z[i] * qdd;
        data.ddq[i] = qdd;
    }
}

/// `parent += T(child) − d⁻¹ U′U′ᵀ` for a translation by p (the child's origin from the
/// parent's, same axes), U′ = (f, n) already moved to the parent's origin. With P = [p]×:
/// A_λ += A − BP − (BP)ᵀ − P C P, B_λ += B + P C, C_λ += C.
#[inline(always)]
fn translate_to_parent(
    parent: &mut Articulated,
    child: &Articulated,
    p: &Vector3<f64>,
    f: &Vector3<f64>,
    n: &Vector3<f64>,
    d_inv: f64,
) {
    let b = &child.b;
    let bp = [
        b.row(0).transpose().cross(p),
        b.row(1).transpose().cross(p),
        b.row(2).transpose().cross(p),
    ];
    let c = &child.c;
    let row = |k: usize| Vector3::new(c.at(k, 0), c.at(k, 1), c.at(k, 2));
    let w = [row(0).cross(p), row(1).cross(p), row(2).cross(p)];
    let wcol = |j: usize| Vector3::new(w[0][j], w[1][j], w[2][j]);
    let pw = [p.cross(&wcol(0)), p.cross(&wcol(1)), p.cross(&wcol(2))];
    let (fd, nd) = (f * d_inv, n * d_inv);
    for (k, (ra, rb)) in UPPER.into_iter().enumerate() {
        parent.a.0[k] += child.a.0[k] - bp[ra][rb] - bp[rb][ra] - pw[rb][ra] - nd[ra] * n[rb];
        parent.c.0[k] += c.0[k] - fd[ra] * f[rb];
    }
    for ra in 0..3 {
        for rb in 0..3 {
            parent.b[(ra, rb)] += b[(ra, rb)] - w[rb][ra] - nd[ra] * f[rb];
        }
    }
}

/// CRBA on a revolute chain of `N` joints, as [`super::mass_matrix`] after its forward
/// kinematics: in world axes with each composite inertia about its body's origin (passed to
/// the parent by a translation), F = I_c S = (z × h, I z) moved up the chain by its lever arms.
#[inline(never)]
pub(super) fn crba<const N: usize>(model: &Model, data: &mut Data) {
    let bodies: &[_; N] = model.bodies().try_into().expect("a chain of N bodies");
    let joints: &[_; N] = model.joints().try_into().expect("a chain of N joints");
    let x: &[_; N] = data.body_pose[..].try_into().expect("N poses");
    let mut z = [Vector3::zeros(); N];
    let mut r = [Vector3::zeros(); N];
    let (mut m, mut h, mut rot) = ([0.0; N], [Vector3::zeros(); N], [Sym::default(); N]);
    let mut origin = Vector3::zeros();
    for i in 0..N {
        let rm = x[i].rotation.matrix();
        z[i] = rm.column(2).into_owned();
        r[i] = x[i].translation - origin;
        origin = x[i].translation;
        let b = &bodies[i].inertia;
        (m[i], h[i]) = (b.mass, rm * b.first_moment);
        rot[i] = Sym::from_matrix(&b.rotational).rotated(rm);
    }
    // composite inertias from the tip to the root: I_λ += I_i moved by p = p_i − p_λ,
    // I_o' = I_o − [h]×[p]× − [p]×[h]× − m [p]×² (expanded into outer products)
    for i in (1..N).rev() {
        let (p, hi, mi) = (r[i], h[i], m[i]);
        let diag = 2.0 * hi.dot(&p) + mi * p.norm_squared();
        let mp = p * mi;
        for (k, (a, b)) in UPPER.into_iter().enumerate() {
            let d = if a == b { diag } else { 0.0 };
            rot[i - 1].0[k] += rot[i].0[k] - hi[a] * p[b] - hi[b] * p[a] - mp[a] * p[b] + d;
        }
        h[i - 1] += hi + mp;
        m[i - 1] += mi;
    }
    let mm = &mut data.mass_matrix;
    for i in 0..N {
        let f = z[i].cross(&h[i]);
        let mut n = rot[i].mul(&z[i]);
        mm[(i, i)] = z[i].dot(&n) + joints[i].armature;
        for j in (0..i).rev() {
            n += r[j + 1].cross(&f);
            let e = z[j].dot(&n);
            mm[(i, j)] = e;
            mm[(j, i)] = e;
        }
    }
}
