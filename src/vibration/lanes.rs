//! The number types of the fixed-size kernels: `f64` for one configuration, [`Lanes`] for several
//! evaluated side by side (struct of arrays, one lane per configuration).
//!
//! Every operation of [`Lanes`] is the `f64` operation applied lane by lane: addition,
//! subtraction, multiplication, division and square root are correctly rounded in IEEE 754
//! whatever the instruction width, and nothing is fused, so a lane's bits are those of the
//! scalar path. Branches that depend on the data become [`Lane::select`] of both results.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number type of the kernels: one `f64`, or several in lanes.
pub trait Lane: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> {
    /// One flag per lane.
    type Mask: Copy;
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// `(sin, cos)` of each lane, by `f64::sin_cos`.
    fn sin_cos(self) -> (Self, Self);
    fn ge(self, other: Self) -> Self::Mask;
    fn gt(self, other: Self) -> Self::Mask;
    fn eq(self, other: Self) -> Self::Mask;
    /// Lanes that are NaN or infinite.
    fn not_finite(self) -> Self::Mask;
    /// `a` where the mask is set, else `b`.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    fn not(a: Self::Mask) -> Self::Mask;
    fn none() -> Self::Mask;
    fn all(mask: Self::Mask) -> bool;
}

impl Lane for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn ge(self, other: f64) -> bool {
        self >= other
    }
    #[inline(always)]
    fn gt(self, other: f64) -> bool {
        self > other
    }
    #[inline(always)]
    fn eq(self, other: f64) -> bool {
        self == other
    }
    #[inline(always)]
    fn not_finite(self) -> bool {
        !self.is_finite()
    }
    #[inline(always)]
    fn select(mask: bool, a: f64, b: f64) -> f64 {
        if mask { a } else { b }
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a || b
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a && b
    }
    #[inline(always)]
    fn not(a: bool) -> bool {
        !a
    }
    #[inline(always)]
    fn none() -> bool {
        false
    }
    #[inline(always)]
    fn all(mask: bool) -> bool {
        mask
    }
}

/// `L` values of `f64` side by side, aligned for the widest vector registers.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct Lanes<const L: usize>(pub [f64; L]);

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const L: usize> $trait for Lanes<L> {
            type Output = Lanes<L>;
            #[inline(always)]
            fn $method(self, other: Lanes<L>) -> Lanes<L> {
                let mut out = self.0;
                for (o, b) in out.iter_mut().zip(other.0) {
                    *o = *o $op b;
                }
                Lanes(out)
            }
        }
    };
}

lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Lanes<L>;
    #[inline(always)]
    fn neg(self) -> Lanes<L> {
        Lanes(self.0.map(|x| -x))
    }
}

impl<const L: usize> Lanes<L> {
    #[inline(always)]
    fn compare(self, other: Lanes<L>, test: impl Fn(f64, f64) -> bool) -> [bool; L] {
        std::array::from_fn(|i| test(self.0[i], other.0[i]))
    }
}

impl<const L: usize> Lane for Lanes<L> {
    type Mask = [bool; L];
    #[inline(always)]
    fn splat(x: f64) -> Lanes<L> {
        Lanes([x; L])
    }
    #[inline(always)]
    fn sqrt(self) -> Lanes<L> {
        Lanes(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> Lanes<L> {
        Lanes(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn sin_cos(self) -> (Lanes<L>, Lanes<L>) {
        let (mut s, mut c) = ([0.0; L], [0.0; L]);
        for i in 0..L {
            (s[i], c[i]) = self.0[i].sin_cos();
        }
        (Lanes(s), Lanes(c))
    }
    #[inline(always)]
    fn ge(self, other: Lanes<L>) -> [bool; L] {
        self.compare(other, |a, b| a >= b)
    }
    #[inline(always)]
    fn gt(self, other: Lanes<L>) -> [bool; L] {
        self.compare(other, |a, b| a > b)
    }
    #[inline(always)]
    fn eq(self, other: Lanes<L>) -> [bool; L] {
        self.compare(other, |a, b| a == b)
    }
    #[inline(always)]
    fn not_finite(self) -> [bool; L] {
        self.0.map(|x| !x.is_finite())
    }
    #[inline(always)]
    fn select(mask: [bool; L], a: Lanes<L>, b: Lanes<L>) -> Lanes<L> {
        Lanes(std::array::from_fn(|i| if mask[i] { a.0[i] } else { b.0[i] }))
    }
    #[inline(always)]
    fn or(a: [bool; L], b: [bool; L]) -> [bool; L] {
        std::array::from_fn(|i| a[i] | b[i])
    }
    #[inline(always)]
    fn and(a: [bool; L], b: [bool; L]) -> [bool; L] {
        std::array::from_fn(|i| a[i] & b[i])
    }
    #[inline(always)]
    fn not(a: [bool; L]) -> [bool; L] {
        a.map(|x| !x)
    }
    #[inline(always)]
    fn none() -> [bool; L] {
        [false; L]
    }
    #[inline(always)]
    fn all(mask: [bool; L]) -> bool {
        mask.iter().all(|&m| m)
    }
}

/// A complex number over a [`Lane`] type, with `num_complex`'s formulas (so that a lane's bits
/// are those of [`super::linalg::C64`]).
#[derive(Clone, Copy, Debug)]
pub struct Cx<T> {
    pub re: T,
    pub im: T,
}

impl<T: Lane> Cx<T> {
    #[inline(always)]
    pub fn new(re: T, im: T) -> Cx<T> {
        Cx { re, im }
    }
    #[inline(always)]
    pub fn real(re: T) -> Cx<T> {
        Cx { re, im: T::splat(0.0) }
    }
    #[inline(always)]
    pub fn zero() -> Cx<T> {
        Cx::real(T::splat(0.0))
    }
    #[inline(always)]
    pub fn splat(z: (f64, f64)) -> Cx<T> {
        Cx { re: T::splat(z.0), im: T::splat(z.1) }
    }
    #[inline(always)]
    pub fn add(self, o: Cx<T>) -> Cx<T> {
        Cx { re: self.re + o.re, im: self.im + o.im }
    }
    #[inline(always)]
    pub fn sub(self, o: Cx<T>) -> Cx<T> {
        Cx { re: self.re - o.re, im: self.im - o.im }
    }
    #[inline(always)]
    pub fn neg(self) -> Cx<T> {
        Cx { re: -self.re, im: -self.im }
    }
    #[inline(always)]
    pub fn mul(self, o: Cx<T>) -> Cx<T> {
        Cx { re: self.re * o.re - self.im * o.im, im: self.re * o.im + self.im * o.re }
    }
    #[inline(always)]
    pub fn scale(self, s: T) -> Cx<T> {
        Cx { re: self.re * s, im: self.im * s }
    }
    /// `1/z` with one real division, as [`super::linalg`]'s `recip`.
    #[inline(always)]
    pub fn recip(self) -> Cx<T> {
        let r = T::splat(1.0) / (self.re * self.re + self.im * self.im);
        Cx { re: self.re * r, im: -self.im * r }
    }
    /// `|re| + |im|`.
    #[inline(always)]
    pub fn abs1(self) -> T {
        self.re.abs() + self.im.abs()
    }
    #[inline(always)]
    pub fn select(mask: T::Mask, a: Cx<T>, b: Cx<T>) -> Cx<T> {
        Cx { re: T::select(mask, a.re, b.re), im: T::select(mask, a.im, b.im) }
    }
}
