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
        f32::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        f32::cos(self)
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
