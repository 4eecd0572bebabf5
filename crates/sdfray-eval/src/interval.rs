//! Interval arithmetic: a guaranteed range of `f` over an axis-aligned box
//! ([`Interval`]), and forward-mode intervals that also bound the directional
//! derivative `∇f·u` over a segment ([`DirInterval`]), which is what segment
//! tracing needs (Galin et al. 2020). Bounds are rounded outward.
//!
//! NaN: an interval with `nan = true` may also take NaN values (and then, via
//! `min`, `max` or comparisons, values derived from them); its `[lo, hi]` covers
//! every non-NaN value. Soft objects use the closed forms of the fall-offs over
//! the distance range of each nearby skeleton, found through the set's hierarchy.

use crate::run;
use glam::Vec3;
use sdfray_shape::{Aabb, BlobSet, GridField};
use sdfray_tape::{trig, Choice, Op, Real, Tape};
use std::f32::consts::{FRAC_PI_2, PI, TAU};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A closed range `[lo, hi]`, possibly also NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f32,
    pub hi: f32,
    pub nan: bool,
}

// A result that rounded to a signed zero keeps the sign of its exact value, so
// `+0` needs no widening downward and `−0` none upward (this keeps `x·x ≥ 0`).
#[inline]
pub(crate) fn down(x: f32) -> f32 {
    if x == 0.0 && x.is_sign_positive() || !x.is_finite() {
        x
    } else {
        x.next_down()
    }
}
#[inline]
pub(crate) fn up(x: f32) -> f32 {
    if x == 0.0 && x.is_sign_negative() || !x.is_finite() {
        x
    } else {
        x.next_up()
    }
}
/// Range of `trig::sin`/`cos` values from a range of the true functions whose
/// ends were computed with `trig` too: each side may be off by the stated error
/// (the end's and the point's own), and library values beyond the fast range by ulps.
fn trig_widen(lo: f32, hi: f32, nan: bool) -> Interval {
    let e = 2.0 * trig::TRIG_ERROR;
    let cap = 1.0 + trig::TRIG_ERROR;
    Interval::with_nan(down_n(lo - e).max(-cap), up_n(hi + e).min(cap), nan)
}

/// Widens by a few ulps for library functions that are not correctly rounded.
#[inline]
fn down_n(x: f32) -> f32 {
    down(down(down(down(x))))
}
#[inline]
fn up_n(x: f32) -> f32 {
    up(up(up(up(x))))
}

impl Interval {
    pub const EVERYTHING: Interval = Interval {
        lo: f32::NEG_INFINITY,
        hi: f32::INFINITY,
        nan: true,
    };

    /// `[lo, hi]`; NaN bounds make the interval unbounded and NaN-possible.
    #[inline]
    #[must_use]
    pub fn new(lo: f32, hi: f32) -> Self {
        Self::with_nan(lo, hi, false)
    }

    #[inline]
    fn with_nan(lo: f32, hi: f32, nan: bool) -> Self {
        let mut r = Interval { lo, hi, nan };
        if lo.is_nan() {
            r.lo = f32::NEG_INFINITY;
            r.nan = true;
        }
        if hi.is_nan() {
            r.hi = f32::INFINITY;
            r.nan = true;
        }
        r
    }

    #[inline]
    #[must_use]
    pub fn point(v: f32) -> Self {
        Self::new(v, v)
    }

    /// Whether the value `v` (as a point evaluation would produce it) lies in the interval.
    #[must_use]
    pub fn contains(&self, v: f32) -> bool {
        if v.is_nan() {
            self.nan
        } else {
            self.lo <= v && v <= self.hi
        }
    }

    #[inline]
    #[must_use]
    pub fn hull(self, o: Self) -> Self {
        Interval {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
            nan: self.nan || o.nan,
        }
    }

    #[must_use]
    pub fn width(&self) -> f32 {
        self.hi - self.lo
    }

    #[must_use]
    pub fn magnitude(&self) -> f32 {
        self.lo.abs().max(self.hi.abs())
    }

    fn is_point(&self) -> bool {
        self.lo == self.hi && !self.nan
    }

    /// Range of a monotone increasing function, widened by a few ulps.
    fn increasing(self, f: impl Fn(f32) -> f32) -> Self {
        Self::with_nan(down_n(f(self.lo)), up_n(f(self.hi)), self.nan)
    }

    fn bool_result(definitely_true: bool, definitely_false: bool, nan: bool) -> Self {
        if nan {
            Interval::new(0.0, 1.0)
        } else if definitely_true {
            Interval::point(1.0)
        } else if definitely_false {
            Interval::point(0.0)
        } else {
            Interval::new(0.0, 1.0)
        }
    }

    /// Whether the interval contains `c + k·period` for some integer k.
    fn contains_periodic(&self, c: f32, period: f32) -> bool {
        let k = ((self.lo - c) / period).ceil();
        let x = c + k * period;
        // Slack for rounding in `x`: count near misses as hits (safe: it widens).
        x <= self.hi + 1e-5 * (1.0 + self.hi.abs())
            || (x - period) >= self.lo - 1e-5 * (1.0 + self.lo.abs())
    }
}

impl Add for Interval {
    type Output = Interval;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self::with_nan(down(self.lo + o.lo), up(self.hi + o.hi), self.nan || o.nan)
    }
}
impl Sub for Interval {
    type Output = Interval;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self::with_nan(down(self.lo - o.hi), up(self.hi - o.lo), self.nan || o.nan)
    }
}
impl Mul for Interval {
    type Output = Interval;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        let mut nan = self.nan || o.nan;
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for v in p {
            if v.is_nan() {
                // 0 · ∞ at a bound: the product of values near there is near 0.
                nan = true;
                lo = lo.min(0.0);
                hi = hi.max(0.0);
            } else {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if (self.lo.is_infinite() || self.hi.is_infinite()) && o.lo <= 0.0 && o.hi >= 0.0
            || (o.lo.is_infinite() || o.hi.is_infinite()) && self.lo <= 0.0 && self.hi >= 0.0
        {
            nan = true;
        }
        Self::with_nan(down(lo), up(hi), nan)
    }
}
impl Div for Interval {
    type Output = Interval;
    #[inline]
    fn div(self, o: Self) -> Self {
        if o.lo <= 0.0 && o.hi >= 0.0 {
            let nan = self.nan || o.nan || (self.lo <= 0.0 && self.hi >= 0.0);
            return Interval::with_nan(f32::NEG_INFINITY, f32::INFINITY, nan);
        }
        let p = [
            self.lo / o.lo,
            self.lo / o.hi,
            self.hi / o.lo,
            self.hi / o.hi,
        ];
        let mut nan = self.nan || o.nan;
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for v in p {
            if v.is_nan() {
                nan = true;
                lo = lo.min(0.0);
                hi = hi.max(0.0);
            } else {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        Self::with_nan(down(lo), up(hi), nan)
    }
}
impl Neg for Interval {
    type Output = Interval;
    #[inline]
    fn neg(self) -> Self {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
            nan: self.nan,
        }
    }
}

impl Real for Interval {
    #[inline]
    fn konst(v: f32) -> Self {
        Interval::with_nan(v, v, v.is_nan())
    }
    fn abs(self) -> Self {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            Interval {
                lo: 0.0,
                hi: self.magnitude(),
                nan: self.nan,
            }
        }
    }
    fn sqrt(self) -> Self {
        if self.hi < 0.0 {
            return Interval::EVERYTHING;
        }
        Self::with_nan(
            down(self.lo.max(0.0).sqrt()),
            up(self.hi.sqrt()),
            self.nan || self.lo < 0.0,
        )
    }
    fn square(self) -> Self {
        let a = self.abs();
        Self::with_nan(down(a.lo * a.lo), up(a.hi * a.hi), self.nan)
    }
    fn min(self, o: Self) -> Self {
        let r = Interval {
            lo: self.lo.min(o.lo),
            hi: self.hi.min(o.hi),
            nan: self.nan || o.nan,
        };
        // A NaN operand lets the point evaluation return the other operand.
        if r.nan {
            r.hull(self).hull(o)
        } else {
            r
        }
    }
    fn max(self, o: Self) -> Self {
        let r = Interval {
            lo: self.lo.max(o.lo),
            hi: self.hi.max(o.hi),
            nan: self.nan || o.nan,
        };
        if r.nan {
            r.hull(self).hull(o)
        } else {
            r
        }
    }
    fn exp(self) -> Self {
        let r = self.increasing(f32::exp);
        Interval {
            lo: r.lo.max(0.0),
            ..r
        }
    }
    fn ln(self) -> Self {
        if self.hi < 0.0 {
            return Interval::EVERYTHING;
        }
        let lo = if self.lo <= 0.0 {
            f32::NEG_INFINITY
        } else {
            down_n(self.lo.ln())
        };
        Self::with_nan(lo, up_n(self.hi.ln()), self.nan || self.lo < 0.0)
    }
    fn sin(self) -> Self {
        if !(self.width() < TAU) {
            return Interval::with_nan(
                -1.0,
                1.0,
                self.nan || !self.lo.is_finite() || !self.hi.is_finite(),
            );
        }
        let (a, b) = (trig::sin(self.lo), trig::sin(self.hi));
        let mut lo = a.min(b);
        let mut hi = a.max(b);
        if self.contains_periodic(FRAC_PI_2, TAU) {
            hi = 1.0;
        }
        if self.contains_periodic(-FRAC_PI_2, TAU) {
            lo = -1.0;
        }
        trig_widen(lo, hi, self.nan)
    }
    fn cos(self) -> Self {
        if !(self.width() < TAU) {
            return Interval::with_nan(
                -1.0,
                1.0,
                self.nan || !self.lo.is_finite() || !self.hi.is_finite(),
            );
        }
        let (a, b) = (trig::cos(self.lo), trig::cos(self.hi));
        let mut lo = a.min(b);
        let mut hi = a.max(b);
        if self.contains_periodic(0.0, TAU) {
            hi = 1.0;
        }
        if self.contains_periodic(PI, TAU) {
            lo = -1.0;
        }
        trig_widen(lo, hi, self.nan)
    }
    fn tan(self) -> Self {
        if !(self.width() < PI) || self.contains_periodic(FRAC_PI_2, PI) {
            return Interval::with_nan(f32::NEG_INFINITY, f32::INFINITY, true);
        }
        self.increasing(f32::tan)
    }
    fn asin(self) -> Self {
        let nan = self.nan || self.lo < -1.0 || self.hi > 1.0;
        if self.hi < -1.0 || self.lo > 1.0 {
            return Interval::EVERYTHING;
        }
        let c = Interval::new(self.lo.max(-1.0), self.hi.min(1.0)).increasing(f32::asin);
        Interval { nan, ..c }
    }
    fn acos(self) -> Self {
        let nan = self.nan || self.lo < -1.0 || self.hi > 1.0;
        if self.hi < -1.0 || self.lo > 1.0 {
            return Interval::EVERYTHING;
        }
        let (lo, hi) = (self.lo.max(-1.0), self.hi.min(1.0));
        Interval::with_nan(down_n(hi.acos()).max(0.0), up_n(lo.acos()), nan)
    }
    fn atan(self) -> Self {
        self.increasing(f32::atan)
    }
    fn floor(self) -> Self {
        Interval::with_nan(self.lo.floor(), self.hi.floor(), self.nan)
    }
    fn atan2(self, x: Self) -> Self {
        if x.lo > 0.0 {
            let r = (self / x).atan();
            return Interval::with_nan(r.lo.max(-FRAC_PI_2), r.hi.min(FRAC_PI_2), r.nan || x.nan);
        }
        Interval::with_nan(-up(PI), up(PI), self.nan || x.nan)
    }
    fn pow(self, e: Self) -> Self {
        if e.is_point() && e.lo.fract() == 0.0 && e.lo.abs() <= 64.0 {
            let n = e.lo as i32;
            let base = if n % 2 == 0 { self.abs() } else { self };
            let m = n.unsigned_abs() as i32;
            let (a, b) = (base.lo.powi(m), base.hi.powi(m));
            let mut r = Interval::with_nan(down_n(a.min(b)), up_n(a.max(b)), self.nan);
            if n % 2 == 0 && base.lo == 0.0 {
                r.lo = 0.0;
            }
            if n < 0 {
                r = Interval::point(1.0) / r;
            }
            return r;
        }
        if self.lo > 0.0 {
            return (e * self.ln()).exp();
        }
        Interval::EVERYTHING
    }
    fn lt(self, o: Self) -> Self {
        Interval::bool_result(self.hi < o.lo, self.lo >= o.hi, self.nan || o.nan)
    }
    fn le(self, o: Self) -> Self {
        Interval::bool_result(self.hi <= o.lo, self.lo > o.hi, self.nan || o.nan)
    }
    fn eq_(self, o: Self) -> Self {
        Interval::bool_result(
            self.is_point() && o.is_point() && self.lo == o.lo,
            self.hi < o.lo || o.hi < self.lo,
            self.nan || o.nan,
        )
    }
    fn not(self) -> Self {
        Interval::bool_result(
            self.is_point() && self.lo == 0.0,
            self.lo > 0.0 || self.hi < 0.0,
            self.nan,
        )
    }
    fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        if a.nan || b.nan {
            then.hull(otherwise)
        } else if a.hi < b.lo {
            then
        } else if a.lo >= b.hi {
            otherwise
        } else {
            then.hull(otherwise)
        }
    }
    fn repeat(self, period: f32, inv: f32, count: f32) -> Self {
        if self.nan {
            return Interval::EVERYTHING;
        }
        let cell = |x: f32| (x * inv + 0.5).floor().clamp(-count, count);
        let (k_lo, k_hi) = (cell(self.lo), cell(self.hi));
        if k_lo == k_hi {
            // The cell index is monotone in x: every point shares it.
            return self - Interval::point(k_lo * period);
        }
        if !(k_lo.is_finite() && k_hi.is_finite()) {
            return Interval::EVERYTHING;
        }
        // Interior cells give |q| ≤ P/2 (plus rounding); the end cells reach
        // down to lo − k_lo·P and up to hi − k_hi·P.
        let slack = period.abs() * 4e-7 * (1.0 + k_lo.abs().max(k_hi.abs()));
        let lo = (self.lo - k_lo * period).min(-0.5 * period) - slack;
        let hi = (self.hi - k_hi * period).max(0.5 * period) + slack;
        Interval::new(down(lo), up(hi))
    }
    fn blobs(set: &BlobSet, x: Self, y: Self, z: Self) -> Self {
        let (value, _) = blob_ranges(set, x, y, z, None);
        value
    }
    fn grid(grid: &dyn GridField, x: Self, y: Self, z: Self) -> Self {
        if x.nan || y.nan || z.nan {
            return Interval::EVERYTHING;
        }
        let region = Aabb::new(Vec3::new(x.lo, y.lo, z.lo), Vec3::new(x.hi, y.hi, z.hi));
        let (lo, hi) = grid.range(&region);
        Interval::new(down(lo), up(hi))
    }
}

/// Value range of the blob sum over the box of `(x, y, z)`, and (when the
/// point's derivative magnitude `speed` is given) a bound of `|d f / d t|`.
fn blob_ranges(
    set: &BlobSet,
    x: Interval,
    y: Interval,
    z: Interval,
    speed: Option<f32>,
) -> (Interval, f32) {
    if x.nan || y.nan || z.nan {
        return (Interval::EVERYTHING, f32::INFINITY);
    }
    let region = Aabb::new(Vec3::new(x.lo, y.lo, z.lo), Vec3::new(x.hi, y.hi, z.hi));
    let f = set.falloff;
    let (mut sum_lo, mut sum_hi, mut slope) = (0.0f32, 0.0f32, 0.0f32);
    let mut count = 0u32;
    set.for_each_near(&region, |s| {
        let (dmin, dmax) = s.distance_range(&region);
        let (g_at_far, g_at_near) = (
            f.value(dmax, s.energy, s.radius),
            f.value(dmin, s.energy, s.radius),
        );
        sum_lo += g_at_far.min(g_at_near);
        sum_hi += g_at_far.max(g_at_near);
        if speed.is_some() {
            slope += f.max_slope_on(dmin, dmax, s.energy, s.radius);
        }
        count += 1;
    });
    // Rounding of the sums and of each kernel: a relative margin per term.
    let margin =
        (sum_hi.abs() + set.threshold.abs()) * 4e-7 * (count as f32 + 2.0) + f32::MIN_POSITIVE;
    let value = Interval::new(
        down(set.threshold - sum_hi - margin),
        up(set.threshold - sum_lo + margin),
    );
    let slope = up(slope * (1.0 + 4e-7 * (count as f32 + 2.0)) * speed.unwrap_or(0.0));
    (value, slope)
}

/// A bound of `|d/dt Σ g_i|` along the segment `a → b`: per skeleton, the largest
/// fall-off slope over the segment's exact distance range, times the largest
/// `|cos|` between the segment and the radial direction (monotone along a line
/// for point skeletons, so taken at the ends; 1 for segment skeletons).
pub(crate) fn blob_segment_slope(set: &BlobSet, a: Vec3, b: Vec3) -> f32 {
    let region = Aabb::new(a.min(b), a.max(b));
    let ab = b - a;
    let len = ab.length();
    let u = if len > 0.0 { ab / len } else { Vec3::X };
    let f = set.falloff;
    let mut slope = 0.0f32;
    let mut count = 0u32;
    set.for_each_near(&region, |s| {
        count += 1;
        let (dmin, dmax, cos) = if s.a == s.b {
            let (ca, cb) = (s.a - a, s.a - b);
            let (la, lb) = (ca.length(), cb.length());
            let l = ca.dot(u);
            let dmin = if l <= 0.0 {
                la
            } else if l >= len {
                lb
            } else {
                (la * la - l * l).max(0.0).sqrt()
            };
            let cos_a = if la > 0.0 {
                (u.dot(ca) / la).abs()
            } else {
                1.0
            };
            let cos_b = if lb > 0.0 {
                (u.dot(cb) / lb).abs()
            } else {
                1.0
            };
            (
                down(dmin * (1.0 - 1e-6)),
                up(la.max(lb)),
                cos_a.max(cos_b).min(1.0),
            )
        } else {
            let (lo, hi) = s.distance_range(&region);
            (lo, hi, 1.0)
        };
        slope += f.max_slope_on(dmin, dmax, s.energy, s.radius) * up(cos * (1.0 + 1e-6));
    });
    up(slope * (1.0 + 4e-7 * (count as f32 + 2.0)))
}

/// An interval of values with an interval of derivatives along one direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirInterval {
    pub v: Interval,
    pub d: Interval,
}

impl DirInterval {
    #[must_use]
    pub fn new(v: Interval, d: Interval) -> Self {
        Self { v, d }
    }
    fn chain(self, v: Interval, dv: Interval) -> Self {
        DirInterval { v, d: self.d * dv }
    }
    /// A step function: derivative 0 where it is constant, unbounded where it may jump.
    fn step(self, v: Interval) -> Self {
        let d = if v.is_point() {
            Interval::point(0.0)
        } else {
            Interval::EVERYTHING
        };
        DirInterval { v, d }
    }
}

impl Add for DirInterval {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        DirInterval::new(self.v + o.v, self.d + o.d)
    }
}
impl Sub for DirInterval {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        DirInterval::new(self.v - o.v, self.d - o.d)
    }
}
impl Mul for DirInterval {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        DirInterval::new(self.v * o.v, self.d * o.v + self.v * o.d)
    }
}
impl Div for DirInterval {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        DirInterval::new(self.v / o.v, (self.d * o.v - self.v * o.d) / o.v.square())
    }
}
impl Neg for DirInterval {
    type Output = Self;
    fn neg(self) -> Self {
        DirInterval::new(-self.v, -self.d)
    }
}

fn one() -> Interval {
    Interval::point(1.0)
}

impl Real for DirInterval {
    fn konst(v: f32) -> Self {
        DirInterval::new(Interval::konst(v), Interval::point(0.0))
    }
    fn abs(self) -> Self {
        if self.v.lo >= 0.0 {
            self
        } else if self.v.hi <= 0.0 {
            -self
        } else {
            DirInterval::new(self.v.abs(), self.d.hull(-self.d))
        }
    }
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        if self.d.is_point() && self.d.lo == 0.0 {
            return DirInterval::new(r, self.d);
        }
        self.chain(r, one() / (Interval::point(2.0) * r))
    }
    fn square(self) -> Self {
        DirInterval::new(self.v.square(), Interval::point(2.0) * self.v * self.d)
    }
    fn min(self, o: Self) -> Self {
        if self.v.hi < o.v.lo && !self.v.nan && !o.v.nan {
            self
        } else if o.v.hi < self.v.lo && !self.v.nan && !o.v.nan {
            o
        } else {
            DirInterval::new(self.v.min(o.v), self.d.hull(o.d))
        }
    }
    fn max(self, o: Self) -> Self {
        if self.v.lo > o.v.hi && !self.v.nan && !o.v.nan {
            self
        } else if o.v.lo > self.v.hi && !self.v.nan && !o.v.nan {
            o
        } else {
            DirInterval::new(self.v.max(o.v), self.d.hull(o.d))
        }
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e)
    }
    fn ln(self) -> Self {
        self.chain(self.v.ln(), one() / self.v)
    }
    fn sin(self) -> Self {
        self.chain(self.v.sin(), self.v.cos())
    }
    fn cos(self) -> Self {
        self.chain(self.v.cos(), -self.v.sin())
    }
    fn tan(self) -> Self {
        let t = self.v.tan();
        self.chain(t, one() + t.square())
    }
    fn asin(self) -> Self {
        self.chain(self.v.asin(), one() / (one() - self.v.square()).sqrt())
    }
    fn acos(self) -> Self {
        self.chain(self.v.acos(), -(one() / (one() - self.v.square()).sqrt()))
    }
    fn atan(self) -> Self {
        self.chain(self.v.atan(), one() / (one() + self.v.square()))
    }
    fn floor(self) -> Self {
        self.step(self.v.floor())
    }
    fn atan2(self, x: Self) -> Self {
        let y = self;
        let v = y.v.atan2(x.v);
        // atan2 jumps by 2π across the negative x axis.
        if y.v.lo <= 0.0 && y.v.hi >= 0.0 && x.v.lo <= 0.0 {
            return DirInterval::new(v, Interval::EVERYTHING);
        }
        let r2 = x.v.square() + y.v.square();
        DirInterval::new(v, (y.d * x.v - x.d * y.v) / r2)
    }
    fn pow(self, e: Self) -> Self {
        if e.v.is_point() && e.d.is_point() && e.d.lo == 0.0 {
            let n = e.v.lo;
            let v = self.v.pow(e.v);
            let dv = Interval::point(n) * self.v.pow(Interval::point(n - 1.0));
            return DirInterval::new(v, self.d * dv);
        }
        (e * self.ln()).exp()
    }
    fn lt(self, o: Self) -> Self {
        self.step(self.v.lt(o.v))
    }
    fn le(self, o: Self) -> Self {
        self.step(self.v.le(o.v))
    }
    fn eq_(self, o: Self) -> Self {
        self.step(self.v.eq_(o.v))
    }
    fn not(self) -> Self {
        self.step(Real::not(self.v))
    }
    fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        let c = Interval::select_lt(a.v, b.v, Interval::point(1.0), Interval::point(0.0));
        if c.is_point() {
            if c.lo == 1.0 {
                then
            } else {
                otherwise
            }
        } else {
            DirInterval::new(then.v.hull(otherwise.v), then.d.hull(otherwise.d))
        }
    }
    fn repeat(self, period: f32, inv: f32, count: f32) -> Self {
        // d q / d t = d a / d t between cell planes; across them the repeated
        // field is taken as continuous (see `Real::repeat`).
        DirInterval::new(self.v.repeat(period, inv, count), self.d)
    }
    fn grid(grid: &dyn GridField, x: Self, y: Self, z: Self) -> Self {
        let value = Interval::grid(grid, x.v, y.v, z.v);
        if value.nan {
            return DirInterval::new(value, Interval::EVERYTHING);
        }
        let region = Aabb::new(
            Vec3::new(x.v.lo, y.v.lo, z.v.lo),
            Vec3::new(x.v.hi, y.v.hi, z.v.hi),
        );
        let speed =
            (x.d.magnitude().powi(2) + y.d.magnitude().powi(2) + z.d.magnitude().powi(2)).sqrt();
        let slope = up(grid.slope(&region) * up(speed));
        DirInterval::new(value, Interval::new(-slope, slope))
    }
    fn blobs(set: &BlobSet, x: Self, y: Self, z: Self) -> Self {
        let speed =
            (x.d.magnitude().powi(2) + y.d.magnitude().powi(2) + z.d.magnitude().powi(2)).sqrt();
        let (value, slope) = blob_ranges(set, x.v, y.v, z.v, Some(up(speed)));
        DirInterval::new(value, Interval::new(-slope, slope))
    }
}

/// What the choice site `op` (with parameters `p`) takes everywhere the
/// arguments lie in `a` and `b`, by the rules that make the replacement
/// bit-exact, NaN included (the kernels are `a < b ? a : b` for `min`,
/// `a > b ? a : b` for `max`, and Quilez's polynomial smooth forms):
///
/// - `min`: `b` where `b ≤ a` everywhere (also when either is NaN, since
///   the test `a < b` is then false); `a` where `a < b` and neither is NaN.
/// - `max`: `b` where `a ≤ b` everywhere; `a` where `a > b` and neither is NaN.
/// - smooth `min`/`max` with blend width `k`: the smaller (larger) argument
///   where the two are at least `k` apart and neither is NaN: the blend
///   term is then exactly 0.
/// - `abs`: the argument where it is > 0, its negation where it is < 0, and
///   never NaN (so the sign of a zero and of a NaN cannot differ).
#[must_use]
pub fn choose(op: Op, a: Interval, b: Interval, p: &[f32]) -> Choice {
    let nan = a.nan || b.nan;
    match op {
        Op::Min if b.hi <= a.lo => Choice::Right,
        Op::Min if !nan && a.hi < b.lo => Choice::Left,
        Op::Max if a.hi <= b.lo => Choice::Right,
        Op::Max if !nan && a.lo > b.hi => Choice::Left,
        Op::SmoothMin | Op::SmoothMax if !nan => {
            let k = p[0];
            // The smaller argument's side, at least `k` below the other.
            let a_low = down(b.lo - a.hi) >= k;
            let b_low = down(a.lo - b.hi) >= k;
            match (op == Op::SmoothMin, a_low, b_low) {
                (true, true, _) | (false, _, true) => Choice::Left,
                (true, _, true) | (false, true, _) => Choice::Right,
                _ => Choice::Both,
            }
        }
        Op::Abs if !a.nan && a.lo > 0.0 => Choice::Left,
        Op::Abs if !a.nan && a.hi < 0.0 => Choice::Right,
        _ => Choice::Both,
    }
}

/// Per choice site, for [`prune_trees`].
#[derive(Debug, Clone, Copy, Default)]
struct TreeState {
    /// For a root: the bound its leaves are tested against (`min` trees: the
    /// least upper bound of a leaf; `max` trees: the greatest lower bound),
    /// and whether a leaf may be NaN.
    bound: f32,
    nan: bool,
    /// Bit `j`: every leaf under argument `j` is dropped.
    dead: u8,
}

/// Lipschitz pruning of n-ary trees (Barbier et al. 2025): in a `min` tree
/// (a union of many children, compiled to a chain of binary `min`s), a leaf
/// whose lower bound over the region exceeds another leaf's upper bound is
/// never the smallest there, and is dropped, wherever it sits in the chain;
/// `max` trees alike. A binary rule ([`choose`]) only compares a site's two
/// arguments, so a far child early in a chain survives as long as the
/// partial minimum before it overlaps it.
///
/// Dropping a leaf `x` with `lo(x) > hi(c)` for another leaf `c` keeps the
/// tree's value bit for bit where no leaf is NaN (trees with a leaf that may
/// be NaN are left to the binary rule): along the path from `x` to the root
/// each partial result either stays the same value or is, with and without
/// `x`, a value `≥ x`; the root's is `≤ c < x`, so it is the same value
/// (whichever operand a tie picks, as the selection is by comparison).
/// Sites with one dropped side take the other; the choices of the rest stay
/// those of [`choose`].
fn prune_trees(
    links: &[sdfray_tape::TreeLink],
    args: &[[Interval; 2]],
    state: &mut Vec<TreeState>,
    choices: &mut [Choice],
) {
    const NONE: u32 = u32::MAX;
    state.clear();
    state.resize(links.len(), TreeState::default());
    for (s, link) in links.iter().enumerate() {
        if link.root as usize == s {
            state[s].bound = if link.max {
                f32::NEG_INFINITY
            } else {
                f32::INFINITY
            };
        }
    }
    // The roots' bounds over their leaves.
    for (s, link) in links.iter().enumerate() {
        if link.root == NONE {
            continue;
        }
        let root = &mut state[link.root as usize];
        for (j, a) in args[s].iter().enumerate() {
            if link.inner & (1 << j) != 0 {
                continue;
            }
            root.nan |= a.nan;
            root.bound = if link.max {
                root.bound.max(a.lo)
            } else {
                root.bound.min(a.hi)
            };
        }
    }
    // Dropped sides, children (earlier in program order) before parents.
    for (s, link) in links.iter().enumerate() {
        if link.root == NONE {
            continue;
        }
        let root = state[link.root as usize];
        if root.nan {
            continue;
        }
        let mut dead = state[s].dead;
        for (j, a) in args[s].iter().enumerate() {
            let beyond = if link.max {
                a.hi < root.bound
            } else {
                a.lo > root.bound
            };
            if link.inner & (1 << j) == 0 && beyond {
                dead |= 1 << j;
            }
        }
        state[s].dead = dead;
        match dead {
            1 => choices[s] = Choice::Right,
            2 => choices[s] = Choice::Left,
            3 if link.parent != NONE => {
                state[link.parent as usize].dead |= 1 << link.slot;
            }
            _ => {}
        }
    }
}

/// Interval and segment-bound evaluation.
#[derive(Debug, Clone)]
pub struct IntervalEvaluator {
    tape: Tape,
    /// Argument boxes of the `blobs` instructions, from the last
    /// [`eval_box_choices`](Self::eval_box_choices).
    blob_regions: Vec<Aabb>,
    regs: Vec<Interval>,
    dregs: Vec<DirInterval>,
    var_of: Vec<u8>,
    /// The argument ranges of each choice site, and per-site scratch, for
    /// the pruning of n-ary trees ([`prune_trees`]).
    site_args: Vec<[Interval; 2]>,
    tree_scratch: Vec<TreeState>,
}

impl IntervalEvaluator {
    #[must_use]
    pub fn new(tape: &Tape) -> Self {
        Self {
            tape: tape.clone(),
            blob_regions: Vec::new(),
            regs: vec![Interval::point(0.0); tape.reg_count()],
            dregs: vec![DirInterval::konst(0.0); tape.reg_count()],
            var_of: vec![0; tape.reg_count()],
            site_args: Vec::new(),
            tree_scratch: Vec::new(),
        }
    }

    /// The boxes the arguments of each `blobs` instruction lay in during the
    /// last [`eval_box_choices`](Self::eval_box_choices), for
    /// [`Tape::simplify_in`].
    #[must_use]
    pub fn blob_regions(&self) -> &[Aabb] {
        &self.blob_regions
    }

    /// Evaluates `tape` from now on, keeping the registers' allocations where they suffice.
    pub fn set_tape(&mut self, tape: &Tape) {
        self.tape = tape.clone();
        let n = tape.reg_count();
        if self.regs.len() < n {
            self.regs.resize(n, Interval::point(0.0));
            self.dregs.resize(n, DirInterval::konst(0.0));
            self.var_of.resize(n, 0);
        }
    }

    /// A range holding `f(p)` for every `p` in the box.
    pub fn eval_box(&mut self, b: &Aabb) -> Interval {
        let iv = |lo: f32, hi: f32| Interval::new(lo, hi);
        run(
            &self.tape,
            &mut self.regs,
            iv(b.min.x, b.max.x),
            iv(b.min.y, b.max.y),
            iv(b.min.z, b.max.z),
        )
    }

    /// [`eval_box`](Self::eval_box) for any `tape` (given per call): the
    /// same range as [`eval_box_choices`](Self::eval_box_choices) gives, for
    /// callers that only test it (no choices, no soft-object regions).
    pub fn eval_box_range(&mut self, tape: &Tape, b: &Aabb) -> Interval {
        if self.regs.len() < tape.reg_count() {
            self.regs.resize(tape.reg_count(), Interval::point(0.0));
        }
        let iv = |lo: f32, hi: f32| Interval::new(lo, hi);
        run(
            tape,
            &mut self.regs,
            iv(b.min.x, b.max.x),
            iv(b.min.y, b.max.y),
            iv(b.min.z, b.max.z),
        )
    }

    /// Like [`eval_box`](Self::eval_box) for any `tape` (given per call),
    /// recording in `choices` what each of its choice sites takes over the
    /// box ([`choose`]); [`Tape::simplify`] with them gives a tape whose
    /// values in the box are the full tape's, bit for bit.
    pub fn eval_box_choices(
        &mut self,
        tape: &Tape,
        b: &Aabb,
        choices: &mut Vec<Choice>,
    ) -> Interval {
        choices.clear();
        self.blob_regions.clear();
        if self.regs.len() < tape.reg_count() {
            self.regs.resize(tape.reg_count(), Interval::point(0.0));
        }
        let iv = |lo: f32, hi: f32| Interval::new(lo, hi);
        let (x, y, z) = (
            iv(b.min.x, b.max.x),
            iv(b.min.y, b.max.y),
            iv(b.min.z, b.max.z),
        );
        let params = tape.params();
        let tables = tape.tables();
        let regs = &mut self.regs;
        let regions = &mut self.blob_regions;
        let trees = tape.tree_links();
        let site_args = &mut self.site_args;
        site_args.clear();
        for ins in tape.instrs() {
            let [ra, rb, rc] = ins.args.map(|r| r as usize);
            let v = match ins.op {
                Op::VarX => x,
                Op::VarY => y,
                Op::VarZ => z,
                op => {
                    let (a, b, c) = (regs[ra], regs[rb], regs[rc]);
                    if op.is_choice() {
                        choices.push(choose(op, a, b, &params[ins.imm as usize..]));
                        if trees.is_some() {
                            site_args.push([a, b]);
                        }
                    } else if op == Op::Blobs {
                        // The box the set's arguments lie in.
                        regions.push(if a.nan || b.nan || c.nan {
                            Aabb::INFINITE
                        } else {
                            Aabb::new(Vec3::new(a.lo, b.lo, c.lo), Vec3::new(a.hi, b.hi, c.hi))
                        });
                    }
                    sdfray_tape::kernels::apply(op, a, b, c, params, tables, ins.imm)
                }
            };
            regs[ins.out as usize] = v;
        }
        if let Some(links) = trees {
            prune_trees(links, &self.site_args, &mut self.tree_scratch, choices);
        }
        self.regs[tape.output() as usize]
    }

    /// For the segment from `a` to `b`: a range of `f` on it, and an interval
    /// holding `∇f·u` at every point of it, `u` the unit direction from a to b.
    pub fn eval_segment(&mut self, a: Vec3, b: Vec3) -> DirInterval {
        let u = (b - a).normalize_or_zero();
        dir_walk(
            &self.tape,
            &mut self.dregs,
            &mut self.var_of,
            (a.min(b), a.max(b)),
            u,
            Some((a, b)),
        )
    }

    /// For any `tape` (given per call), over the box `b`: an interval
    /// holding each partial derivative `∂f/∂x`, `∂f/∂y`, `∂f/∂z` at every
    /// point of the box where `f` is differentiable, and a bound of how fast
    /// `f` changes along each axis where it is not (a kink of `abs`, `min`,
    /// `max`); an interval is flagged NaN (`nan`) where no such bound exists
    /// (a pole, a jump, a NaN). So `|f(p) − f(q)| ≤ Σᵢ |pᵢ − qᵢ|·|gᵢ|` for
    /// segments `pq` in the box, and along a unit direction `d` the field
    /// changes at most at `Σᵢ |dᵢ|·|gᵢ|`: a Lipschitz bound of the whole box
    /// (three directional walks, [`DirInterval`]).
    pub fn eval_box_gradient(&mut self, tape: &Tape, b: &Aabb) -> [Interval; 3] {
        let n = tape.reg_count();
        if self.dregs.len() < n {
            self.dregs.resize(n, DirInterval::konst(0.0));
            self.var_of.resize(n, 0);
        }
        [Vec3::X, Vec3::Y, Vec3::Z].map(|u| {
            dir_walk(
                tape,
                &mut self.dregs,
                &mut self.var_of,
                (b.min, b.max),
                u,
                None,
            )
            .d
        })
    }

    /// `λ_seg ≥ max |∇f·u|` on the segment from `a` to `b` (segment tracing's local bound).
    pub fn segment_bound(&mut self, a: Vec3, b: Vec3) -> f32 {
        let d = self.eval_segment(a, b).d;
        if d.nan {
            f32::INFINITY
        } else {
            d.magnitude()
        }
    }
}

/// Walks `tape` in directional intervals over the box `lo..=hi` (the
/// coordinates' ranges), the point moving along the unit direction `u`: a
/// range of `f` and an interval holding `∇f·u` over the box. With
/// `segment` (its ends), blob sets of the world point take the exact
/// distance range of that segment and its direction cosines (Galin et al.
/// 2020); otherwise they, like every other instruction, take their
/// [`DirInterval`] kernel.
fn dir_walk(
    tape: &Tape,
    dregs: &mut [DirInterval],
    var_of: &mut [u8],
    (lo, hi): (Vec3, Vec3),
    u: Vec3,
    segment: Option<(Vec3, Vec3)>,
) -> DirInterval {
    let axis = |i: usize| DirInterval::new(Interval::new(lo[i], hi[i]), Interval::point(u[i]));
    let (x, y, z) = (axis(0), axis(1), axis(2));
    let params = tape.params();
    let blobs = tape.blobs();
    // `var_of` tracks which registers hold the untransformed coordinates
    // (1, 2, 3 = x, y, z), for the blob sets' segment case.
    for ins in tape.instrs() {
        let [ra, rb, rc] = ins.args.map(|r| r as usize);
        let out_var = match ins.op {
            Op::VarX => 1,
            Op::VarY => 2,
            Op::VarZ => 3,
            _ => 0,
        };
        let v = match (ins.op, segment) {
            (Op::VarX, _) => x,
            (Op::VarY, _) => y,
            (Op::VarZ, _) => z,
            (Op::Blobs, Some((a, b))) if (var_of[ra], var_of[rb], var_of[rc]) == (1, 2, 3) => {
                // Blobs of the world point: the exact distance range of the
                // segment itself and the direction cosines (Galin et al. 2020).
                let (pa, pb, pc) = (dregs[ra], dregs[rb], dregs[rc]);
                let set = &blobs[ins.imm as usize];
                let value = Interval::blobs(set, pa.v, pb.v, pc.v);
                let slope = blob_segment_slope(set, a, b);
                DirInterval::new(value, Interval::new(-slope, slope))
            }
            (op, _) => {
                let (pa, pb, pc) = (dregs[ra], dregs[rb], dregs[rc]);
                let mut r =
                    sdfray_tape::kernels::apply(op, pa, pb, pc, params, tape.tables(), ins.imm);
                if op.is_unit_lipschitz() {
                    // 1-Lipschitz in its point: |d f/d t| ≤ |d p/d t|.
                    let s = (pa.d.magnitude().powi(2)
                        + pb.d.magnitude().powi(2)
                        + pc.d.magnitude().powi(2))
                    .sqrt();
                    let s = up(up(s));
                    // Valid whatever the formula's own derivative did (even NaN
                    // from sqrt at 0): the primitive's gradient has norm ≤ 1.
                    let (lo, hi) = if r.d.nan {
                        (-s, s)
                    } else {
                        (r.d.lo.max(-s), r.d.hi.min(s))
                    };
                    r.d = if lo <= hi {
                        Interval::new(lo, hi)
                    } else {
                        Interval::new(-s, s)
                    };
                }
                r
            }
        };
        dregs[ins.out as usize] = v;
        var_of[ins.out as usize] = out_var;
    }
    dregs[tape.output() as usize]
}
