use nalgebra::{Matrix2, Matrix4, Vector2};

/// The exact one-step map of ẍ = −K x − D ẋ + u(t) over a step h, with u linear between the
/// step's ends (first-order hold): [x, v]ₖ₊₁ = Φ [x, v]ₖ + Γ₀ uₖ + Γ₁ (uₖ₊₁ − uₖ)/h.
/// Computed once from exp of the augmented 4×4 matrix [[A, B, 0], [0, 0, 1], [0, 0, 0]]·h.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SecondOrderStep {
    phi: Matrix2<f64>,
    gamma0: Vector2<f64>,
    gamma1: Vector2<f64>,
    inv_h: f64,
}

impl SecondOrderStep {
    pub(crate) fn new(stiffness: f64, damping: f64, h: f64) -> Self {
        #[rustfmt::skip]
        let m = Matrix4::new(
            0.0, 1.0, 0.0, 0.0,
            -stiffness, -damping, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            0.0, 0.0, 0.0, 0.0,
        ) * h;
        let e = m.exp();
        Self {
            phi: e.fixed_view::<2, 2>(0, 0).into_owned(),
            gamma0: e.fixed_view::<2, 1>(0, 2).into_owned(),
            gamma1: e.fixed_view::<2, 1>(0, 3).into_owned(),
            inv_h: 1.0 / h,
        }
    }

    #[inline]
    pub(crate) fn advance(&self, x: f64, v: f64, u0: f64, u1: f64) -> (f64, f64) {
        let y = self.phi * Vector2::new(x, v)
            + self.gamma0 * u0
            + self.gamma1 * ((u1 - u0) * self.inv_h);
        (y.x, y.y)
    }
}
