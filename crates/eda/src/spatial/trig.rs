//! Sines and cosines of a chain's joint angles, several at once.
//!
//! Forward kinematics needs the sine and cosine of every revolute joint: seven libm calls for
//! the iiwa, each a function call with its own range reduction and branches. Here the angles
//! of up to
//! [`LANES`] joints are reduced and evaluated together, in straight-line code the compiler
//! turns into vector instructions: a reduction by π/2 in two parts (Cody and Waite), then the
//! minimax polynomials of fdlibm's `__kernel_sin` and `__kernel_cos` on [−π/4, π/4] (their
//! coefficients are taken from fdlibm, © Sun Microsystems, 1993), and the quadrant's swap and
//! signs by bit operations. Over |x| ≤ 100 the results differ from libm's by at most 1.1e−16
//! (the tests hold them to 2.3e−16, one unit in the last place near 1). On baseline x86-64
//! (SSE2) the loop runs two lanes per instruction. An angle beyond ±10⁵ rad, or one that is not
//! finite, sends the whole batch to libm. Measured against the libm calls (BENCHMARKS.md):
//! forward kinematics with the tool's Jacobian 9.5 % faster, about 14 ns for the iiwa.

// the coefficients written as fdlibm publishes them, with more digits than an f64 holds
#![allow(clippy::excessive_precision)]

/// The most angles one call evaluates.
pub const LANES: usize = 8;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;
/// π/2 in two parts: the first with 33 significant bits (so n · PIO2_HI is exact for
/// |n| < 2²⁰), the second the rest.
const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;
/// 1.5 · 2⁵²: adding it rounds a number below 2⁵¹ to an integer (to nearest, ties to even),
/// whose low bits are then the mantissa's.
const ROUND: f64 = 6_755_399_441_055_744.0;
/// Beyond this the two-part reduction loses accuracy.
const MAX_REDUCED: f64 = 1e5;

/// (sin x, cos x) of `x[k]` into `s[k]`, `c[k]` for every k < `x.len()` (at most [`LANES`]);
/// the entries beyond are overwritten with unspecified values (every lane is computed, so that
/// the loop has no length to check).
#[inline]
pub fn sin_cos_lanes(x: &[f64], s: &mut [f64; LANES], c: &mut [f64; LANES]) {
    let n = x.len();
    assert!(n <= LANES, "at most {LANES} angles at once");
    let mut a = [0.0; LANES];
    a[..n].copy_from_slice(x);
    // one branch for the batch: |x| ≤ 1e5 and finite (a NaN fails the comparison)
    if !a.iter().all(|v| v.abs() <= MAX_REDUCED) {
        for k in 0..n {
            (s[k], c[k]) = x[k].sin_cos();
        }
        return;
    }
    for k in 0..LANES {
        let v = a[k];
        let t = v * std::f64::consts::FRAC_2_PI + ROUND;
        let quadrant = t.to_bits();
        let m = t - ROUND;
        let r = (v - m * PIO2_HI) - m * PIO2_LO;
        let z = r * r;
        let sp = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
        let cp = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
        // quadrant 0: (s, c); 1: (c, −s); 2: (−s, −c); 3: (−c, s)
        let swap = quadrant & 1 == 1;
        let (u, w) = if swap { (cp, sp) } else { (sp, cp) };
        let sign_s = (quadrant & 2) << 62;
        let sign_c = (quadrant.wrapping_add(1) & 2) << 62;
        s[k] = f64::from_bits(u.to_bits() ^ sign_s);
        c[k] = f64::from_bits(w.to_bits() ^ sign_c);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(x: &[f64]) -> f64 {
        let (mut s, mut c) = ([0.0; LANES], [0.0; LANES]);
        sin_cos_lanes(x, &mut s, &mut c);
        let mut worst: f64 = 0.0;
        for (k, &v) in x.iter().enumerate() {
            let (rs, rc) = v.sin_cos();
            worst = worst.max((s[k] - rs).abs()).max((c[k] - rc).abs());
        }
        worst
    }

    /// Within 2.3e−16 of libm over |x| ≤ 100, at the quadrants' edges and inside them.
    #[test]
    fn sines_and_cosines_equal_libms_to_one_ulp_near_one() {
        let mut worst: f64 = 0.0;
        let mut x = -100.0;
        while x < 100.0 {
            let batch: Vec<f64> = (0..LANES).map(|k| x + k as f64 * 1.37e-3).collect();
            worst = worst.max(check(&batch));
            x += 0.0117;
        }
        for k in -64..=64 {
            let edge = f64::from(k) * std::f64::consts::FRAC_PI_4;
            worst = worst.max(check(&[edge, edge + 1e-12, edge - 1e-12, -edge, 0.0, -0.0]));
        }
        // measured 1.1e−16: half a unit in the last place of a value near 1
        assert!(worst <= 2.3e-16, "worst absolute difference {worst:e}");
    }

    /// Large, infinite and NaN angles go to libm.
    #[test]
    fn the_rest_goes_to_libm() {
        assert_eq!(check(&[1e6, 0.5, -3.0]), 0.0);
        let (mut s, mut c) = ([7.0; LANES], [7.0; LANES]);
        sin_cos_lanes(&[f64::NAN, 1.0], &mut s, &mut c);
        assert!(s[0].is_nan() && c[0].is_nan() && s[1] == 1f64.sin() && s[2] == 7.0);
        sin_cos_lanes(&[f64::INFINITY], &mut s, &mut c);
        assert!(s[0].is_nan() && c[0].is_nan());
    }
}
