//! The joints' sines and cosines for the projection's iterations, written once over
//! [`Lane`] so that one `f64` and a vector register of them take the same operations and give
//! the same bits.
//!
//! libm's `sin_cos` is called lane by lane (and sets and restores the rounding mode on every
//! call); here every lane is reduced and summed at once:
//! - `k = round(x · 2/π)`, `x − k π/2` as the pair `hi + lo` (π/2 in a 33-bit head, exact
//!   times `k`, and a 53-bit tail);
//! - the Taylor series of `sin` to `r¹⁷` and of `cos` to `r¹⁶` at `r = hi + lo`, `|r| ≤ π/4`,
//!   where the first term left out is below 10⁻¹⁸ of the value;
//! - the quadrant `k mod 4` swaps and negates them.
//!
//! Outside `|x| ≤` [`REDUCED_LIMIT`] (and for NaN and the infinities) a lane takes libm's value;
//! below 2⁻²⁷ it gives `(x, 1)`, as libm does. The result is within 1 ulp of libm's everywhere
//! the value is at least 2⁻³⁰, and within 2⁻⁷⁰ of it where it is smaller (next to a multiple of
//! π/2, where the reduction's absolute error is what remains); the tests check both.
//!
//! These are not libm's bits, so two places use them, where a last bit decides nothing:
//! - the projection onto a hole, whose iterations stop at a tolerance of 0.1 mm; what is
//!   reported of the configuration it ends at (the hole's error, `d`) is computed again with
//!   libm;
//! - the collision checks' placements of the bodies ([`super::body_placements_into`], and the
//!   steps of a motion placed in lanes, [`super::lanes`]), whose answers move only where a pair
//!   is within a rounding error of the margin; the final validation of a motion places the
//!   shapes with libm's.

use crate::vibration::lanes::Lane;

/// The largest `|x|` reduced here; `k` stays below 2¹⁶.
pub const REDUCED_LIMIT: f64 = 1.0e5;

const TWO_OVER_PI: f64 = 0.6366197723675814;
/// π/2 to 33 significant bits: `k` times it is exact for `|k| < 2²⁰`.
const PIO2_HEAD: f64 = 1.5707963267341256;
/// π/2 − [`PIO2_HEAD`], rounded.
const PIO2_TAIL: f64 = 6.077100506506192e-11;
/// `(y + 1.5·2⁵²) − 1.5·2⁵²` is `y` rounded to an integer (ties to even) for `|y| < 2⁵¹`.
const ROUNDER: f64 = 6755399441055744.0;
/// Below this `|x|`, `sin x = x` and `cos x = 1` to the last bit.
const TINY: f64 = 7.450580596923828e-9;

/// `(−1)ⁿ / (2n + 1)!`, n = 1 … 8.
const SIN: [f64; 8] = [
    -0.16666666666666666,
    0.008333333333333333,
    -0.0001984126984126984,
    2.7557319223985893e-6,
    -2.505210838544172e-8,
    1.6059043836821613e-10,
    -7.647163731819816e-13,
    2.8114572543455206e-15,
];
/// `(−1)ⁿ / (2n)!`, n = 2 … 8.
const COS: [f64; 7] = [
    0.041666666666666664,
    -0.001388888888888889,
    2.48015873015873e-5,
    -2.755731922398589e-7,
    2.08767569878681e-9,
    -1.1470745597729725e-11,
    4.779477332387385e-14,
];

/// `(sin x, cos x)` of every lane.
#[inline(always)]
pub fn sin_cos<T: Lane>(x: T) -> (T, T) {
    let c = T::splat;
    let k = (x * c(TWO_OVER_PI) + c(ROUNDER)) - c(ROUNDER);
    let t = x - k * c(PIO2_HEAD);
    let w = k * c(PIO2_TAIL);
    let hi = t - w;
    let lo = (t - hi) - w;
    let z = hi * hi;

    let mut sp = c(SIN[7]);
    for &a in SIN[..7].iter().rev() {
        sp = c(a) + z * sp;
    }
    // sin(hi + lo) = hi + lo cos(hi) + (sin(hi) − hi).
    let sin_r = hi + (lo * (c(1.0) - c(0.5) * z) + hi * z * sp);

    let mut cp = c(COS[6]);
    for &a in COS[..6].iter().rev() {
        cp = c(a) + z * cp;
    }
    // cos(hi + lo) = 1 − z/2 + z² (…) − lo sin(hi), with the rounding of 1 − z/2 carried.
    let half = c(0.5) * z;
    let head = c(1.0) - half;
    let cos_r = head + (((c(1.0) - head) - half) + (z * z * cp - hi * lo));

    // The quadrant n = k mod 4 from j = k − 4 round(k/4) ∈ {−2, …, 2}.
    let j = k - c(4.0) * ((k * c(0.25) + c(ROUNDER)) - c(ROUNDER));
    let is = |v: f64| j.eq(c(v));
    let odd = T::or(is(1.0), is(-1.0));
    let (s, co) = (T::select(odd, cos_r, sin_r), T::select(odd, sin_r, cos_r));
    let s = T::select(T::or(is(2.0), T::or(is(-2.0), is(-1.0))), -s, s);
    let co = T::select(T::or(is(1.0), T::or(is(2.0), is(-2.0))), -co, co);

    let a = x.abs();
    let tiny = c(TINY).gt(a);
    let (mut s, mut co) = (T::select(tiny, x, s), T::select(tiny, c(1.0), co));
    let outside = T::not(c(REDUCED_LIMIT).ge(a));
    if !T::all(T::not(outside)) {
        let (ls, lc) = x.sin_cos();
        s = T::select(outside, ls, s);
        co = T::select(outside, lc, co);
    }
    (s, co)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Units in the last place of `b` between `a` and `b`.
    fn ulps(a: f64, b: f64) -> f64 {
        let ulp = f64::from_bits(b.abs().to_bits() + 1) - b.abs();
        (a - b).abs() / ulp
    }

    fn inputs() -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut xs: Vec<f64> = (0..400_000).map(|_| rng.random_range(-8.0..8.0)).collect();
        xs.extend((0..100_000).map(|_| rng.random_range(-REDUCED_LIMIT..REDUCED_LIMIT)));
        xs.extend((0..20_000).map(|_| rng.random_range(-1e-6..1e-6)));
        // Next to the multiples of π/4 up to 200 π, and the doubles around them.
        for k in -800i32..=800 {
            let m = k as f64 * std::f64::consts::FRAC_PI_4;
            let mut x = m;
            for _ in 0..4 {
                xs.push(x);
                x = f64::from_bits(x.to_bits() + 1);
            }
            xs.push(m * (1.0 + 1e-12));
            xs.push(m * (1.0 - 1e-12));
        }
        for x in [0.0, -0.0, TINY, -TINY, TINY * (1.0 - 1e-16), f64::MIN_POSITIVE, 5e-324, -5e-324, REDUCED_LIMIT, -REDUCED_LIMIT, 1.5e5, -3e8, 1e300] {
            xs.push(x);
        }
        xs
    }

    #[test]
    fn the_reduced_sine_and_cosine_are_within_an_ulp_of_libms() {
        let (mut worst, mut same) = (0.0f64, 0usize);
        let xs = inputs();
        for &x in &xs {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            for (ours, libm) in [(s, ls), (c, lc)] {
                if libm.abs() >= 2f64.powi(-30) {
                    let e = ulps(ours, libm);
                    assert!(e <= 1.0, "x = {x:e}: {ours:e} against libm's {libm:e}, {e} ulp");
                    worst = worst.max(e);
                } else {
                    assert!((ours - libm).abs() <= 2f64.powi(-70), "x = {x:e}: {ours:e} against libm's {libm:e}");
                }
                same += usize::from(ours.to_bits() == libm.to_bits());
            }
        }
        eprintln!("{same} of {} the same, worst {worst} ulp", 2 * xs.len());
        // Most values are libm's to the bit; far fewer would be with a wrong reduction or series.
        assert!(same as f64 > 0.9 * 2.0 * xs.len() as f64, "{same} of {} the same, worst {worst} ulp", 2 * xs.len());
    }

    #[test]
    fn signs_zeros_and_the_values_outside_the_reduction_are_libms() {
        assert_eq!(sin_cos(-0.0f64).0.to_bits(), (-0.0f64).to_bits());
        assert_eq!(sin_cos(0.0f64).0.to_bits(), 0.0f64.to_bits());
        assert_eq!(sin_cos(-0.0f64).1, 1.0);
        for x in [1.5e5, -3e8, 1e300, f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            assert_eq!((s.to_bits(), c.to_bits()), (ls.to_bits(), lc.to_bits()), "x = {x}");
        }
        // Exact at the quadrant's signs: sin and cos of ±π/2, ±π, ±3π/2 in the right direction.
        for (x, sin_sign, cos_sign) in [(1.0, 1.0, 1.0), (2.0, 1.0, -1.0), (4.0, -1.0, -1.0), (5.0, -1.0, 1.0), (-1.0, -1.0, 1.0), (-2.0, -1.0, -1.0), (-4.0, 1.0, -1.0), (-5.0, 1.0, 1.0)] {
            let (s, c) = sin_cos(x);
            assert_eq!((s.signum(), c.signum()), (sin_sign, cos_sign), "x = {x}");
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn lanes_give_the_scalar_bits() {
        use crate::vibration::lanes::{Wide, F64x2, F64x4, F64x8};
        use crate::vibration::Simd;
        fn check<T: Wide>(xs: &[f64]) {
            for chunk in xs.chunks_exact(T::LANES) {
                let (s, c) = sin_cos(T::load(chunk));
                let (mut sv, mut cv) = ([0.0; 8], [0.0; 8]);
                s.store(&mut sv);
                c.store(&mut cv);
                for (l, &x) in chunk.iter().enumerate() {
                    let (ss, sc) = sin_cos(x);
                    assert_eq!((sv[l].to_bits(), cv[l].to_bits()), (ss.to_bits(), sc.to_bits()), "x = {x:e}, {} lanes", T::LANES);
                }
            }
        }
        #[target_feature(enable = "avx2")]
        unsafe fn four(xs: &[f64]) {
            check::<F64x4>(xs)
        }
        #[target_feature(enable = "avx512f")]
        unsafe fn eight(xs: &[f64]) {
            check::<F64x8>(xs)
        }
        // Every lane position sees the special values, NaN and the infinities.
        let mut xs = inputs();
        xs.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.3, -0.0, 2e5, 0.1, 1e-12]);
        xs.truncate(xs.len() / 8 * 8);
        check::<F64x2>(&xs);
        let simd = Simd::detected();
        // SAFETY: the features were detected on this processor.
        if simd.lanes() >= 4 {
            unsafe { four(&xs) };
        }
        if simd.lanes() >= 8 {
            unsafe { eight(&xs) };
        }
    }
}
