//! The number types of the fixed-size kernels: `f64` for one configuration, vector registers of
//! several (`F64x2`, `F64x4`, `F64x8`: struct of arrays, one lane per configuration).
//!
//! Every operation of a lane type is the `f64` operation applied lane by lane: addition,
//! subtraction, multiplication, division and square root are correctly rounded in IEEE 754
//! whatever the instruction width, and nothing is fused, so a lane's bits are those of the
//! scalar path. Branches that depend on the data become [`Lane::select`] of both results.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number type of the kernels: one `f64`, or several in lanes.
pub trait Lane: Copy + 'static + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> {
    /// One flag per lane.
    type Mask: Copy + 'static;
    /// Whether a branch taken alike by every lane is worth testing for (rather than computing
    /// both sides and selecting).
    const BRANCHES: bool;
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
    const BRANCHES: bool = true;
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

/// A lane type held in one vector register (or two), loaded from and stored to `f64` arrays.
pub trait Wide: Lane {
    const LANES: usize;
    /// Lanes `0..LANES` of `x`.
    fn load(x: &[f64]) -> Self;
    fn store(self, out: &mut [f64]);
    /// Bit `l` set where lane `l` of the mask is.
    fn bits(mask: Self::Mask) -> u32;
}

#[cfg(target_arch = "x86_64")]
pub use x86::{F64x2, F64x4, F64x8};

/// Lane types over `core::arch` vectors, so that every lane operation is one instruction on all
/// lanes. Built only by the kernel's batch entry points for the features detected at run time.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Lane, Wide};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    /// A binary operator of a lane type as one instruction on all its lanes.
    macro_rules! lane_op {
        ($name:ident, $trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for $name {
                type Output = $name;
                #[inline(always)]
                fn $method(self, o: $name) -> $name {
                    $name(unsafe { $intrinsic(self.0, o.0) })
                }
            }
        };
    }

    macro_rules! wide {
        ($name:ident, $vector:ty, $lanes:literal, $mask:ty,
         set1: $set1:ident, add: $add:ident, sub: $sub:ident, mul: $mul:ident, div: $div:ident, sqrt: $sqrt:ident,
         load: $load:ident, store: $store:ident) => {
            /// `f64` lanes in one vector register.
            #[derive(Clone, Copy, Debug)]
            pub struct $name(pub $vector);

            lane_op!($name, Add, add, $add);
            lane_op!($name, Sub, sub, $sub);
            lane_op!($name, Mul, mul, $mul);
            lane_op!($name, Div, div, $div);
            impl Neg for $name {
                type Output = $name;
                #[inline(always)]
                fn neg(self) -> $name {
                    self.flip_sign()
                }
            }
            impl $name {
                #[inline(always)]
                fn to_array(self) -> [f64; $lanes] {
                    let mut out = [0.0; $lanes];
                    unsafe { $store(out.as_mut_ptr(), self.0) };
                    out
                }
                #[inline(always)]
                fn from_array(x: &[f64; $lanes]) -> $name {
                    $name(unsafe { $load(x.as_ptr()) })
                }
            }
            impl Wide for $name {
                const LANES: usize = $lanes;
                #[inline(always)]
                fn load(x: &[f64]) -> $name {
                    let x: &[f64; $lanes] = x[..$lanes].try_into().unwrap();
                    $name::from_array(x)
                }
                #[inline(always)]
                fn store(self, out: &mut [f64]) {
                    out[..$lanes].copy_from_slice(&self.to_array());
                }
                #[inline(always)]
                fn bits(mask: $mask) -> u32 {
                    $name::mask_bits(mask)
                }
            }
            impl $name {
                #[inline(always)]
                fn splat_value(x: f64) -> $name {
                    $name(unsafe { $set1(x) })
                }
                #[inline(always)]
                fn sqrt_value(self) -> $name {
                    $name(unsafe { $sqrt(self.0) })
                }
                #[inline(always)]
                fn sin_cos_value(self) -> ($name, $name) {
                    let x = self.to_array();
                    let (mut s, mut c) = ([0.0; $lanes], [0.0; $lanes]);
                    for i in 0..$lanes {
                        (s[i], c[i]) = x[i].sin_cos();
                    }
                    ($name::from_array(&s), $name::from_array(&c))
                }
            }
        };
    }

    wide!(F64x8, __m512d, 8, u8, set1: _mm512_set1_pd, add: _mm512_add_pd, sub: _mm512_sub_pd, mul: _mm512_mul_pd,
        div: _mm512_div_pd, sqrt: _mm512_sqrt_pd, load: _mm512_loadu_pd, store: _mm512_storeu_pd);
    wide!(F64x4, __m256d, 4, F64x4, set1: _mm256_set1_pd, add: _mm256_add_pd, sub: _mm256_sub_pd, mul: _mm256_mul_pd,
        div: _mm256_div_pd, sqrt: _mm256_sqrt_pd, load: _mm256_loadu_pd, store: _mm256_storeu_pd);
    wide!(F64x2, __m128d, 2, F64x2, set1: _mm_set1_pd, add: _mm_add_pd, sub: _mm_sub_pd, mul: _mm_mul_pd,
        div: _mm_div_pd, sqrt: _mm_sqrt_pd, load: _mm_loadu_pd, store: _mm_storeu_pd);

    impl F64x8 {
        #[inline(always)]
        fn flip_sign(self) -> F64x8 {
            F64x8(unsafe { _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(self.0), _mm512_set1_epi64(i64::MIN))) })
        }
        #[inline(always)]
        fn mask_bits(mask: u8) -> u32 {
            mask as u32
        }
    }

    impl Lane for F64x8 {
        type Mask = u8;
        const BRANCHES: bool = false;
        #[inline(always)]
        fn splat(x: f64) -> F64x8 {
            F64x8::splat_value(x)
        }
        #[inline(always)]
        fn sqrt(self) -> F64x8 {
            self.sqrt_value()
        }
        #[inline(always)]
        fn abs(self) -> F64x8 {
            F64x8(unsafe { _mm512_castsi512_pd(_mm512_and_si512(_mm512_castpd_si512(self.0), _mm512_set1_epi64(i64::MAX))) })
        }
        #[inline(always)]
        fn sin_cos(self) -> (F64x8, F64x8) {
            self.sin_cos_value()
        }
        #[inline(always)]
        fn ge(self, o: F64x8) -> u8 {
            unsafe { _mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn gt(self, o: F64x8) -> u8 {
            unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn eq(self, o: F64x8) -> u8 {
            unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn not_finite(self) -> u8 {
            unsafe { _mm512_cmp_pd_mask::<_CMP_NLT_UQ>(self.abs().0, _mm512_set1_pd(f64::INFINITY)) }
        }
        #[inline(always)]
        fn select(mask: u8, a: F64x8, b: F64x8) -> F64x8 {
            F64x8(unsafe { _mm512_mask_blend_pd(mask, b.0, a.0) })
        }
        #[inline(always)]
        fn or(a: u8, b: u8) -> u8 {
            a | b
        }
        #[inline(always)]
        fn and(a: u8, b: u8) -> u8 {
            a & b
        }
        #[inline(always)]
        fn not(a: u8) -> u8 {
            !a
        }
        #[inline(always)]
        fn none() -> u8 {
            0
        }
        #[inline(always)]
        fn all(mask: u8) -> bool {
            mask == u8::MAX
        }
    }

    /// AVX2 and SSE2 masks are vectors of all-ones or all-zero lanes.
    macro_rules! vector_mask {
        ($name:ident, $lanes:literal, cmp: $cmp:ident, and: $and:ident, or: $or:ident, xor: $xor:ident, andnot: $andnot:ident,
         movemask: $movemask:ident, set1: $set1:ident, blend: $blend:expr) => {
            impl $name {
                #[inline(always)]
                fn flip_sign(self) -> $name {
                    $name(unsafe { $xor(self.0, $set1(-0.0)) })
                }
                #[inline(always)]
                fn mask_bits(mask: $name) -> u32 {
                    unsafe { $movemask(mask.0) as u32 }
                }
            }
            impl Lane for $name {
                type Mask = $name;
                const BRANCHES: bool = false;
                #[inline(always)]
                fn splat(x: f64) -> $name {
                    $name::splat_value(x)
                }
                #[inline(always)]
                fn sqrt(self) -> $name {
                    self.sqrt_value()
                }
                #[inline(always)]
                fn abs(self) -> $name {
                    $name(unsafe { $andnot($set1(-0.0), self.0) })
                }
                #[inline(always)]
                fn sin_cos(self) -> ($name, $name) {
                    self.sin_cos_value()
                }
                #[inline(always)]
                fn ge(self, o: $name) -> $name {
                    $cmp!(GE, self, o)
                }
                #[inline(always)]
                fn gt(self, o: $name) -> $name {
                    $cmp!(GT, self, o)
                }
                #[inline(always)]
                fn eq(self, o: $name) -> $name {
                    $cmp!(EQ, self, o)
                }
                #[inline(always)]
                fn not_finite(self) -> $name {
                    let infinity = $name::splat_value(f64::INFINITY);
                    $cmp!(NLT, self.abs(), infinity)
                }
                #[inline(always)]
                fn select(mask: $name, a: $name, b: $name) -> $name {
                    $name(unsafe { $blend(mask.0, a.0, b.0) })
                }
                #[inline(always)]
                fn or(a: $name, b: $name) -> $name {
                    $name(unsafe { $or(a.0, b.0) })
                }
                #[inline(always)]
                fn and(a: $name, b: $name) -> $name {
                    $name(unsafe { $and(a.0, b.0) })
                }
                #[inline(always)]
                fn not(a: $name) -> $name {
                    // All ones: zero equals zero.
                    let zero = $name(unsafe { $set1(0.0) });
                    let ones = $cmp!(EQ, zero, zero);
                    $name(unsafe { $xor(a.0, ones.0) })
                }
                #[inline(always)]
                fn none() -> $name {
                    $name(unsafe { $set1(0.0) })
                }
                #[inline(always)]
                fn all(mask: $name) -> bool {
                    $name::mask_bits(mask) == (1u32 << $lanes) - 1
                }
            }
        };
    }

    macro_rules! cmp256 {
        (GE, $a:expr, $b:expr) => { F64x4(unsafe { _mm256_cmp_pd::<_CMP_GE_OQ>($a.0, $b.0) }) };
        (GT, $a:expr, $b:expr) => { F64x4(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>($a.0, $b.0) }) };
        (EQ, $a:expr, $b:expr) => { F64x4(unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>($a.0, $b.0) }) };
        (NLT, $a:expr, $b:expr) => { F64x4(unsafe { _mm256_cmp_pd::<_CMP_NLT_UQ>($a.0, $b.0) }) };
    }
    macro_rules! cmp128 {
        (GE, $a:expr, $b:expr) => { F64x2(unsafe { _mm_cmpge_pd($a.0, $b.0) }) };
        (GT, $a:expr, $b:expr) => { F64x2(unsafe { _mm_cmpgt_pd($a.0, $b.0) }) };
        (EQ, $a:expr, $b:expr) => { F64x2(unsafe { _mm_cmpeq_pd($a.0, $b.0) }) };
        (NLT, $a:expr, $b:expr) => { F64x2(unsafe { _mm_cmpnlt_pd($a.0, $b.0) }) };
    }

    #[inline(always)]
    unsafe fn blend256(mask: __m256d, a: __m256d, b: __m256d) -> __m256d {
        unsafe { _mm256_blendv_pd(b, a, mask) }
    }
    #[inline(always)]
    unsafe fn blend128(mask: __m128d, a: __m128d, b: __m128d) -> __m128d {
        unsafe { _mm_or_pd(_mm_and_pd(mask, a), _mm_andnot_pd(mask, b)) }
    }

    vector_mask!(F64x4, 4, cmp: cmp256, and: _mm256_and_pd, or: _mm256_or_pd, xor: _mm256_xor_pd, andnot: _mm256_andnot_pd,
        movemask: _mm256_movemask_pd, set1: _mm256_set1_pd, blend: blend256);
    vector_mask!(F64x2, 2, cmp: cmp128, and: _mm_and_pd, or: _mm_or_pd, xor: _mm_xor_pd, andnot: _mm_andnot_pd,
        movemask: _mm_movemask_pd, set1: _mm_set1_pd, blend: blend128);
}

/// How many operations of each kind a kernel run performs, counted by [`Counted`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct OperationCounts {
    /// Additions and subtractions.
    pub add: u64,
    pub mul: u64,
    pub div: u64,
    pub sqrt: u64,
    /// `sin_cos` calls.
    pub sin_cos: u64,
    /// Comparisons, selections, absolute values and negations (no rounding).
    pub other: u64,
}

thread_local! {
    static COUNTS: std::cell::Cell<OperationCounts> = const { std::cell::Cell::new(OperationCounts { add: 0, mul: 0, div: 0, sqrt: 0, sin_cos: 0, other: 0 }) };
}

/// An `f64` that counts the operations done on it (per thread), for the kernel's operation
/// bound; it computes exactly what `f64` does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Counted(pub f64);

impl Counted {
    fn count(f: impl FnOnce(&mut OperationCounts)) {
        COUNTS.with(|c| {
            let mut v = c.get();
            f(&mut v);
            c.set(v);
        });
    }

    /// The counts since the last call, and a fresh start.
    pub fn take() -> OperationCounts {
        COUNTS.with(|c| c.replace(OperationCounts::default()))
    }

    /// Adds `counts` to the running ones.
    pub(crate) fn add(counts: OperationCounts) {
        Counted::count(|c| *c = c.plus(&counts));
    }
}

impl OperationCounts {
    /// Both counts together.
    pub fn plus(&self, o: &OperationCounts) -> OperationCounts {
        OperationCounts {
            add: self.add + o.add,
            mul: self.mul + o.mul,
            div: self.div + o.div,
            sqrt: self.sqrt + o.sqrt,
            sin_cos: self.sin_cos + o.sin_cos,
            other: self.other + o.other,
        }
    }
}

macro_rules! counted {
    ($trait:ident, $method:ident, $op:tt, $field:ident) => {
        impl $trait for Counted {
            type Output = Counted;
            fn $method(self, o: Counted) -> Counted {
                Counted::count(|c| c.$field += 1);
                Counted(self.0 $op o.0)
            }
        }
    };
}

counted!(Add, add, +, add);
counted!(Sub, sub, -, add);
counted!(Mul, mul, *, mul);
counted!(Div, div, /, div);

impl Neg for Counted {
    type Output = Counted;
    fn neg(self) -> Counted {
        Counted::count(|c| c.other += 1);
        Counted(-self.0)
    }
}

impl Lane for Counted {
    type Mask = bool;
    const BRANCHES: bool = true;
    fn splat(x: f64) -> Counted {
        Counted(x)
    }
    fn sqrt(self) -> Counted {
        Counted::count(|c| c.sqrt += 1);
        Counted(self.0.sqrt())
    }
    fn abs(self) -> Counted {
        Counted::count(|c| c.other += 1);
        Counted(self.0.abs())
    }
    fn sin_cos(self) -> (Counted, Counted) {
        Counted::count(|c| c.sin_cos += 1);
        let (s, c) = self.0.sin_cos();
        (Counted(s), Counted(c))
    }
    fn ge(self, o: Counted) -> bool {
        Counted::count(|c| c.other += 1);
        self.0 >= o.0
    }
    fn gt(self, o: Counted) -> bool {
        Counted::count(|c| c.other += 1);
        self.0 > o.0
    }
    fn eq(self, o: Counted) -> bool {
        Counted::count(|c| c.other += 1);
        self.0 == o.0
    }
    fn not_finite(self) -> bool {
        Counted::count(|c| c.other += 1);
        !self.0.is_finite()
    }
    fn select(mask: bool, a: Counted, b: Counted) -> Counted {
        Counted::count(|c| c.other += 1);
        if mask { a } else { b }
    }
    fn or(a: bool, b: bool) -> bool {
        a || b
    }
    fn and(a: bool, b: bool) -> bool {
        a && b
    }
    fn not(a: bool) -> bool {
        !a
    }
    fn none() -> bool {
        false
    }
    fn all(mask: bool) -> bool {
        mask
    }
}
