//! The number types evaluators run the tape over, and the meaning of each
//! operation on plain `f32` (the reference that every other type must agree with).

use sdfray_shape::{BlobSet, GridField};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number type the tape can be evaluated over: `f32` (values), dual numbers
/// (gradients), intervals (ranges over boxes), intervals with a directional
/// derivative (segment bounds). Primitive formulas are written once against
/// this trait.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant.
    fn konst(v: f32) -> Self;
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    fn square(self) -> Self {
        self * self
    }
    fn min(self, other: Self) -> Self;
    fn max(self, other: Self) -> Self;
    fn exp(self) -> Self;
    fn ln(self) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn tan(self) -> Self;
    fn asin(self) -> Self;
    fn acos(self) -> Self;
    fn atan(self) -> Self;
    fn floor(self) -> Self;
    /// `atan2(self, x)` with `self` the y argument.
    fn atan2(self, x: Self) -> Self;
    fn pow(self, exponent: Self) -> Self;
    /// 1 where `self < other`, else 0 (and so on for the other comparisons).
    fn lt(self, other: Self) -> Self;
    fn le(self, other: Self) -> Self;
    fn eq_(self, other: Self) -> Self;
    /// 1 where `self == 0`, else 0.
    fn not(self) -> Self;
    /// `if a < b { then } else { otherwise }`, for branches of continuous formulas.
    fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self;
    /// Soft objects at the point `(x, y, z)`.
    fn blobs(set: &BlobSet, x: Self, y: Self, z: Self) -> Self;
    /// A sampled grid at the point `(x, y, z)`.
    fn grid(grid: &dyn GridField, x: Self, y: Self, z: Self) -> Self;

    /// The repeated coordinate `self − P·clamp(floor(self/P + ½), −n, n)`
    /// (`inv` = 1/P, `n` may be ∞). The default is exact for values and
    /// gradients; range types override it, treating the repeated field as
    /// continuous across cell planes (true when the child is symmetric about them).
    fn repeat(self, period: f32, inv: f32, count: f32) -> Self {
        let cell = (self * Self::konst(inv) + Self::konst(0.5))
            .floor()
            .clamp(Self::konst(-count), Self::konst(count));
        self - cell * Self::konst(period)
    }

    fn clamp(self, lo: Self, hi: Self) -> Self {
        self.max(lo).min(hi)
    }
    fn modulo(self, m: Self) -> Self {
        self - m * (self / m).floor()
    }
}

impl Real for f32 {
    #[inline(always)]
    fn konst(v: f32) -> Self {
        v
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    // `a < b ? a : b` compiles to one minps/maxps; NaN handling matches in every lane.
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        if self < other {
            self
        } else {
            other
        }
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        if self > other {
            self
        } else {
            other
        }
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f32::exp(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f32::ln(self)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        trig::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        trig::cos(self)
    }
    #[inline(always)]
    fn tan(self) -> Self {
        f32::tan(self)
    }
    #[inline(always)]
    fn asin(self) -> Self {
        f32::asin(self)
    }
    #[inline(always)]
    fn acos(self) -> Self {
        f32::acos(self)
    }
    #[inline(always)]
    fn atan(self) -> Self {
        f32::atan(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f32::floor(self)
    }
    #[inline(always)]
    fn atan2(self, x: Self) -> Self {
        f32::atan2(self, x)
    }
    #[inline(always)]
    fn pow(self, exponent: Self) -> Self {
        f32::powf(self, exponent)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> Self {
        if self < other {
            1.0
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn le(self, other: Self) -> Self {
        if self <= other {
            1.0
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn eq_(self, other: Self) -> Self {
        if self == other {
            1.0
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn not(self) -> Self {
        if self == 0.0 {
            1.0
        } else {
            0.0
        }
    }
    #[inline(always)]
    fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        if a < b {
            then
        } else {
            otherwise
        }
    }
    #[inline]
    fn blobs(set: &BlobSet, x: Self, y: Self, z: Self) -> Self {
        set.value(glam::Vec3::new(x, y, z))
    }
    #[inline]
    fn grid(grid: &dyn GridField, x: Self, y: Self, z: Self) -> Self {
        grid.value(glam::Vec3::new(x, y, z))
    }
}

/// `sin` and `cos` of single precision by Cody–Waite reduction modulo π/2 and
/// minimax polynomials on [−π/4, π/4] (the coefficients of Cephes' `sinf`/`cosf`,
/// S. Moshier), written branch-free so the batch evaluator vectorizes them.
/// Scalar, batch, dual and interval evaluation all use these, so they agree
/// bit for bit. Beyond `|x| > TRIG_REDUCTION_LIMIT` the reduction loses
/// accuracy and the library functions are used instead.
pub mod trig {
    /// Largest `|x|` reduced by the fast path.
    pub const TRIG_REDUCTION_LIMIT: f32 = 8192.0;
    /// A bound of `|sin_fast(x) − sin(x)|` (and of cos) for `|x| ≤ TRIG_REDUCTION_LIMIT`,
    /// checked by the tests against `f64` over the whole range.
    pub const TRIG_ERROR: f32 = 4e-7;

    const FRAC_2_PI: f32 = std::f32::consts::FRAC_2_PI;
    // π/2 split in three parts; the first two have few significant bits so that
    // `j · part` is exact for the |j| of the fast path.
    const PIO2_1: f32 = 1.570_312_5;
    const PIO2_2: f32 = 4.837_513e-4;
    const PIO2_3: f32 = 7.549_79e-8;

    #[inline(always)]
    fn reduce(x: f32) -> (f32, i32) {
        let j = (x * FRAC_2_PI).round();
        let r = ((x - j * PIO2_1) - j * PIO2_2) - j * PIO2_3;
        // `j as i32` without the saturating conversion, which does not
        // vectorize: adding 1.5·2²³ puts the integer j (|j| < 2²² here, or
        // any value for the NaN/huge inputs callers discard) in the low bits.
        // Wrapping: out-of-range inputs give garbage bits, never an overflow.
        let bits = ((j + 12_582_912.0).to_bits() as i32).wrapping_sub(0x4b40_0000);
        (r, bits)
    }

    #[inline(always)]
    fn sin_poly(r: f32) -> f32 {
        let z = r * r;
        let p = (-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1;
        r + r * z * p
    }

    #[inline(always)]
    fn cos_poly(r: f32) -> f32 {
        let z = r * r;
        let p = (2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2;
        1.0 - 0.5 * z + z * z * p
    }

    /// `sin(x)`.
    #[inline(always)]
    #[must_use]
    pub fn sin(x: f32) -> f32 {
        if !(x.abs() <= TRIG_REDUCTION_LIMIT) {
            return x.sin();
        }
        sin_in_range(x)
    }

    /// `sin(x)` for `|x| ≤ TRIG_REDUCTION_LIMIT` (branch-free; callers fix up the rest).
    #[inline(always)]
    #[must_use]
    pub fn sin_in_range(x: f32) -> f32 {
        let (r, j) = reduce(x);
        let (s, c) = (sin_poly(r), cos_poly(r));
        let v = if j & 1 == 0 { s } else { c };
        if j & 2 == 0 {
            v
        } else {
            -v
        }
    }

    /// `cos(x)`.
    #[inline(always)]
    #[must_use]
    pub fn cos(x: f32) -> f32 {
        if !(x.abs() <= TRIG_REDUCTION_LIMIT) {
            return x.cos();
        }
        cos_in_range(x)
    }

    /// `cos(x)` for `|x| ≤ TRIG_REDUCTION_LIMIT` (branch-free; callers fix up the rest).
    #[inline(always)]
    #[must_use]
    pub fn cos_in_range(x: f32) -> f32 {
        let (r, j) = reduce(x);
        let (s, c) = (sin_poly(r), cos_poly(r));
        let v = if j & 1 == 0 { c } else { s };
        if (j + 1) & 2 == 0 {
            v
        } else {
            -v
        }
    }
}
