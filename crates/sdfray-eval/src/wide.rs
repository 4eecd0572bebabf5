//! Segment bounds for many segments at once: [`DirInterval`] arithmetic over
//! 16 lanes in structure-of-arrays form, so that segment tracing's local
//! Lipschitz bounds cost one tape walk per 16 rays instead of one per ray.
//! (16 lanes: with 8, LLVM unrolls the lane loops fully and then fails to
//! vectorize them; 32 doubles the copies of each wide value.)
//!
//! Every lane gives the same bits as [`IntervalEvaluator::segment_bound`]: the
//! hot operations (add, sub, mul, div, neg, abs, sqrt, square, min, max, sin,
//! cos and the constant-fused forms) have branch-free lane loops that follow
//! the scalar definitions step by step, taken when every lane's operands are
//! finite and NaN-free; any other case, and every other operation, runs the
//! scalar [`DirInterval`] code lane by lane.

#[cfg(test)]
use crate::interval::down;
use crate::interval::{blob_segment_slope, up, DirInterval, Interval, IntervalEvaluator};
use crate::Backend;
use glam::Vec3;
use sdfray_shape::{BlobSet, GridField};
use sdfray_tape::{kernels, trig, Op, Real, Tape};
use std::f32::consts::{FRAC_PI_2, PI, TAU};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes per wide value.
pub const LANES: usize = 16;

/// `LANES` intervals.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WInterval {
    lo: [f32; LANES],
    hi: [f32; LANES],
    nan: [u32; LANES],
}

/// `LANES` intervals of values, each with an interval of directional derivatives.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WDir {
    v: WInterval,
    d: WInterval,
}

// Branch-free forms of `interval::down`/`up` for values that are not NaN:
// the same bits (`next_down`/`next_up`, zeros and infinities kept as there).
#[inline(always)]
fn down_bf(x: f32) -> f32 {
    let b = x.to_bits() as i32;
    let stepped = if b > 0 {
        b.wrapping_sub(1)
    } else {
        b.wrapping_add(1)
    };
    let keep = b == 0 || (b & 0x7f80_0000) == 0x7f80_0000;
    f32::from_bits(if keep { b } else { stepped } as u32)
}
#[inline(always)]
fn up_bf(x: f32) -> f32 {
    let b = x.to_bits() as i32;
    let stepped = if b >= 0 {
        b.wrapping_add(1)
    } else {
        b.wrapping_sub(1)
    };
    let keep = b == i32::MIN || (b & 0x7f80_0000) == 0x7f80_0000;
    f32::from_bits(if keep { b } else { stepped } as u32)
}
/// `ceil` without a library call for the values `contains_periodic` sees.
#[inline(always)]
fn ceil_bf(x: f32) -> f32 {
    x.ceil()
}

impl WInterval {
    #[inline(always)]
    fn splat(i: Interval) -> Self {
        WInterval {
            lo: [i.lo; LANES],
            hi: [i.hi; LANES],
            nan: [i.nan as u32; LANES],
        }
    }
    #[inline(always)]
    fn lane(&self, k: usize) -> Interval {
        Interval {
            lo: self.lo[k],
            hi: self.hi[k],
            nan: self.nan[k] != 0,
        }
    }
    #[inline(always)]
    fn set_lane(&mut self, k: usize, i: Interval) {
        self.lo[k] = i.lo;
        self.hi[k] = i.hi;
        self.nan[k] = i.nan as u32;
    }
    /// Every lane finite and NaN-free: the lane loops' precondition.
    #[inline(always)]
    fn nice(&self) -> bool {
        let mut ok = true;
        for k in 0..LANES {
            ok &= self.lo[k].is_finite() & self.hi[k].is_finite() & (self.nan[k] == 0);
        }
        ok
    }
    #[cold]
    #[inline(never)]
    fn map1(self, f: impl Fn(Interval) -> Interval) -> Self {
        let mut r = self;
        for k in 0..LANES {
            r.set_lane(k, f(self.lane(k)));
        }
        r
    }
    #[inline(always)]
    fn is_point_zero(&self) -> bool {
        let mut ok = true;
        for k in 0..LANES {
            ok &= (self.lo[k] == 0.0) & (self.hi[k] == 0.0) & (self.nan[k] == 0);
        }
        ok
    }

    // `add`, `sub`, `mul` and `div` follow the scalar forms for every input
    // (infinite bounds and NaN flags included), branch-free.
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut r = self;
        for k in 0..LANES {
            let (l, h) = (self.lo[k] + o.lo[k], self.hi[k] + o.hi[k]);
            let (ln, hn) = (l.is_nan(), h.is_nan());
            r.lo[k] = if ln { f32::NEG_INFINITY } else { down_bf(l) };
            r.hi[k] = if hn { f32::INFINITY } else { up_bf(h) };
            r.nan[k] = self.nan[k] | o.nan[k] | (ln | hn) as u32;
        }
        r
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut r = self;
        for k in 0..LANES {
            let (l, h) = (self.lo[k] - o.hi[k], self.hi[k] - o.lo[k]);
            let (ln, hn) = (l.is_nan(), h.is_nan());
            r.lo[k] = if ln { f32::NEG_INFINITY } else { down_bf(l) };
            r.hi[k] = if hn { f32::INFINITY } else { up_bf(h) };
            r.nan[k] = self.nan[k] | o.nan[k] | (ln | hn) as u32;
        }
        r
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut r = self;
        for k in 0..LANES {
            let (a, b, c, d) = (self.lo[k], self.hi[k], o.lo[k], o.hi[k]);
            let p = [a * c, a * d, b * c, b * d];
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            let mut nan = false;
            for v in p {
                // 0 · ∞ at a bound: the product of values near there is near 0.
                let vn = v.is_nan();
                let v = if vn { 0.0 } else { v };
                lo = lo.min(v);
                hi = hi.max(v);
                nan |= vn;
            }
            let s_inf = a.is_infinite() | b.is_infinite();
            let o_inf = c.is_infinite() | d.is_infinite();
            nan |= s_inf & (c <= 0.0) & (d >= 0.0);
            nan |= o_inf & (a <= 0.0) & (b >= 0.0);
            r.lo[k] = down_bf(lo);
            r.hi[k] = up_bf(hi);
            r.nan[k] = self.nan[k] | o.nan[k] | nan as u32;
        }
        r
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let mut r = self;
        for k in 0..LANES {
            let (a, b, c, d) = (self.lo[k], self.hi[k], o.lo[k], o.hi[k]);
            let p = [a / c, a / d, b / c, b / d];
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            let mut nan = false;
            for v in p {
                let vn = v.is_nan();
                let v = if vn { 0.0 } else { v };
                lo = lo.min(v);
                hi = hi.max(v);
                nan |= vn;
            }
            // A divisor range holding 0: everything (NaN too if 0/0 is possible).
            let straddle = (c <= 0.0) & (d >= 0.0);
            r.lo[k] = if straddle {
                f32::NEG_INFINITY
            } else {
                down_bf(lo)
            };
            r.hi[k] = if straddle { f32::INFINITY } else { up_bf(hi) };
            let nan = if straddle {
                (a <= 0.0) & (b >= 0.0)
            } else {
                nan
            };
            r.nan[k] = self.nan[k] | o.nan[k] | nan as u32;
        }
        r
    }
    #[inline(always)]
    fn neg(self) -> Self {
        let mut r = self;
        for k in 0..LANES {
            r.lo[k] = -self.hi[k];
            r.hi[k] = -self.lo[k];
        }
        r
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // Valid for NaN flags too: the scalar form only compares the bounds.
        let mut ok = true;
        for k in 0..LANES {
            ok &= !self.lo[k].is_nan() & !self.hi[k].is_nan();
        }
        if !ok {
            return self.map1(Real::abs);
        }
        let mut r = self;
        for k in 0..LANES {
            let (lo, hi) = (self.lo[k], self.hi[k]);
            let mag = lo.abs().max(hi.abs());
            let (nlo, nhi) = if lo >= 0.0 {
                (lo, hi)
            } else if hi <= 0.0 {
                (-hi, -lo)
            } else {
                (0.0, mag)
            };
            r.lo[k] = nlo;
            r.hi[k] = nhi;
        }
        r
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let mut r = self;
        for k in 0..LANES {
            let (lo, hi) = (self.lo[k], self.hi[k]);
            let none = hi < 0.0;
            r.lo[k] = if none {
                f32::NEG_INFINITY
            } else {
                down_bf(lo.max(0.0).sqrt())
            };
            r.hi[k] = if none {
                f32::INFINITY
            } else {
                up_bf(hi.sqrt())
            };
            r.nan[k] = self.nan[k] | (none | (lo < 0.0)) as u32;
        }
        r
    }
    #[inline(always)]
    fn square(self) -> Self {
        let a = self.abs();
        let mut r = self;
        for k in 0..LANES {
            r.lo[k] = down_bf(a.lo[k] * a.lo[k]);
            r.hi[k] = up_bf(a.hi[k] * a.hi[k]);
        }
        r
    }
    /// `Interval::min` (`MAX = false`) or `max`: a NaN operand lets the
    /// point evaluation return the other operand, so then the hull of both.
    #[inline(always)]
    fn min_max<const MAX: bool>(self, o: Self) -> Self {
        let h = self.hull(o);
        let mut r = self;
        for k in 0..LANES {
            let nan = self.nan[k] | o.nan[k];
            let (lo, hi) = if MAX {
                (self.lo[k].max(o.lo[k]), self.hi[k].max(o.hi[k]))
            } else {
                (self.lo[k].min(o.lo[k]), self.hi[k].min(o.hi[k]))
            };
            r.lo[k] = if nan != 0 { lo.min(h.lo[k]) } else { lo };
            r.hi[k] = if nan != 0 { hi.max(h.hi[k]) } else { hi };
            r.nan[k] = nan;
        }
        r
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.min_max::<false>(o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.min_max::<true>(o)
    }
    /// Lane by lane: `a` where `c`, else `b`.
    #[inline(always)]
    fn select(c: &[bool; LANES], a: &Self, b: &Self) -> Self {
        let mut r = *b;
        for k in 0..LANES {
            r.lo[k] = if c[k] { a.lo[k] } else { b.lo[k] };
            r.hi[k] = if c[k] { a.hi[k] } else { b.hi[k] };
            r.nan[k] = if c[k] { a.nan[k] } else { b.nan[k] };
        }
        r
    }
    #[inline(always)]
    fn hull(self, o: Self) -> Self {
        let mut r = self;
        for k in 0..LANES {
            r.lo[k] = self.lo[k].min(o.lo[k]);
            r.hi[k] = self.hi[k].max(o.hi[k]);
            r.nan[k] = self.nan[k] | o.nan[k];
        }
        r
    }
    /// Lanes where the fast sine/cosine path applies.
    #[inline(always)]
    fn trig_ok(&self) -> bool {
        // Lanes of width ≥ 2π give [−1, 1] whatever their ends.
        let mut ok = self.nice();
        for k in 0..LANES {
            ok &= !((self.hi[k] - self.lo[k]) < TAU)
                | ((self.lo[k].abs() <= trig::TRIG_REDUCTION_LIMIT)
                    & (self.hi[k].abs() <= trig::TRIG_REDUCTION_LIMIT));
        }
        ok
    }
    /// `Interval::sin` (`cos = false`) or `Interval::cos`, lane by lane.
    #[inline(always)]
    fn trig(self, cos: bool) -> Self {
        if !self.trig_ok() {
            return if cos {
                self.map1(Real::cos)
            } else {
                self.map1(Real::sin)
            };
        }
        // Where the function reaches +1 and −1.
        let (c_max, c_min) = if cos {
            (0.0, PI)
        } else {
            (FRAC_PI_2, -FRAC_PI_2)
        };
        // Simple loops, each of which vectorizes: the ends, then the extrema.
        let (mut fa, mut fb) = ([0.0f32; LANES], [0.0f32; LANES]);
        if cos {
            for k in 0..LANES {
                fa[k] = trig::cos_in_range(self.lo[k]);
            }
            for k in 0..LANES {
                fb[k] = trig::cos_in_range(self.hi[k]);
            }
        } else {
            for k in 0..LANES {
                fa[k] = trig::sin_in_range(self.lo[k]);
            }
            for k in 0..LANES {
                fb[k] = trig::sin_in_range(self.hi[k]);
            }
        }
        let mut r = self;
        for k in 0..LANES {
            let (x0, x1) = (self.lo[k], self.hi[k]);
            let mut lo = fa[k].min(fb[k]);
            let mut hi = fa[k].max(fb[k]);
            if contains_periodic(x0, x1, c_max) {
                hi = 1.0;
            }
            if contains_periodic(x0, x1, c_min) {
                lo = -1.0;
            }
            // `trig_widen`, branch-free.
            let e = 2.0 * trig::TRIG_ERROR;
            let cap = 1.0 + trig::TRIG_ERROR;
            let wide = !((x1 - x0) < TAU);
            r.lo[k] = if wide {
                -1.0
            } else {
                down_bf(down_bf(down_bf(down_bf(lo - e)))).max(-cap)
            };
            r.hi[k] = if wide {
                1.0
            } else {
                up_bf(up_bf(up_bf(up_bf(hi + e)))).min(cap)
            };
            r.nan[k] = 0;
        }
        r
    }
}

/// `Interval::contains_periodic(c, TAU)` over `[lo, hi]`, branch-free.
#[inline(always)]
fn contains_periodic(lo: f32, hi: f32, c: f32) -> bool {
    let k = ceil_bf((lo - c) / TAU);
    let x = c + k * TAU;
    (x <= hi + 1e-5 * (1.0 + hi.abs())) | ((x - TAU) >= lo - 1e-5 * (1.0 + lo.abs()))
}

impl WDir {
    #[inline(always)]
    fn lane(&self, k: usize) -> DirInterval {
        DirInterval::new(self.v.lane(k), self.d.lane(k))
    }
    #[inline(always)]
    fn set_lane(&mut self, k: usize, x: DirInterval) {
        self.v.set_lane(k, x.v);
        self.d.set_lane(k, x.d);
    }
    #[cold]
    #[inline(never)]
    fn map1(self, f: impl Fn(DirInterval) -> DirInterval) -> Self {
        let mut r = self;
        for k in 0..LANES {
            r.set_lane(k, f(self.lane(k)));
        }
        r
    }
    #[cold]
    #[inline(never)]
    fn map2(self, o: Self, f: impl Fn(DirInterval, DirInterval) -> DirInterval) -> Self {
        let mut r = self;
        for k in 0..LANES {
            r.set_lane(k, f(self.lane(k), o.lane(k)));
        }
        r
    }
    #[cold]
    #[inline(never)]
    fn map4(
        a: Self,
        b: Self,
        c: Self,
        d: Self,
        f: impl Fn(DirInterval, DirInterval, DirInterval, DirInterval) -> DirInterval,
    ) -> Self {
        let mut r = a;
        for k in 0..LANES {
            r.set_lane(k, f(a.lane(k), b.lane(k), c.lane(k), d.lane(k)));
        }
        r
    }
    /// Lane by lane: `a` where `c1`, else `b` where `c2`, else `m`.
    #[inline(always)]
    fn select3(c1: &[bool; LANES], a: &Self, c2: &[bool; LANES], b: &Self, m: &Self) -> Self {
        WDir {
            v: WInterval::select(c1, &a.v, &WInterval::select(c2, &b.v, &m.v)),
            d: WInterval::select(c1, &a.d, &WInterval::select(c2, &b.d, &m.d)),
        }
    }
    #[inline(always)]
    fn two() -> WInterval {
        WInterval::splat(Interval::point(2.0))
    }
}

impl Add for WDir {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        WDir {
            v: self.v.add(o.v),
            d: self.d.add(o.d),
        }
    }
}
impl Sub for WDir {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        WDir {
            v: self.v.sub(o.v),
            d: self.d.sub(o.d),
        }
    }
}
impl Mul for WDir {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        WDir {
            v: self.v.mul(o.v),
            d: self.d.mul(o.v).add(self.v.mul(o.d)),
        }
    }
}
impl Div for WDir {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        WDir {
            v: self.v.div(o.v),
            d: self.d.mul(o.v).sub(self.v.mul(o.d)).div(o.v.square()),
        }
    }
}
impl Neg for WDir {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        WDir {
            v: self.v.neg(),
            d: self.d.neg(),
        }
    }
}

impl WDir {
    #[inline(always)]
    fn abs_w(self) -> Self {
        // Interval bounds are never NaN, so the three cases cover every lane.
        let (pos, neg) = (self, -self);
        let mid = WDir {
            v: self.v.abs(),
            d: self.d.hull(self.d.neg()),
        };
        let (mut c1, mut c2) = ([false; LANES], [false; LANES]);
        for k in 0..LANES {
            c1[k] = self.v.lo[k] >= 0.0;
            c2[k] = self.v.hi[k] <= 0.0;
        }
        Self::select3(&c1, &pos, &c2, &neg, &mid)
    }
    #[inline(always)]
    fn sqrt_w(self) -> Self {
        let r = self.v.sqrt();
        if self.d.is_point_zero() {
            return WDir { v: r, d: self.d };
        }
        let one = WInterval::splat(Interval::point(1.0));
        let chained = self.d.mul(one.div(Self::two().mul(r)));
        // Lanes whose derivative is exactly 0 keep it (the scalar shortcut).
        let mut zero = [false; LANES];
        for k in 0..LANES {
            zero[k] = (self.d.lo[k] == 0.0) & (self.d.hi[k] == 0.0) & (self.d.nan[k] == 0);
        }
        let d = WInterval::select(&zero, &self.d, &chained);
        WDir { v: r, d }
    }
    #[inline(always)]
    fn square_w(self) -> Self {
        WDir {
            v: self.v.square(),
            d: Self::two().mul(self.v).mul(self.d),
        }
    }
    #[inline(always)]
    fn min_w(self, o: Self) -> Self {
        let mid = WDir {
            v: self.v.min(o.v),
            d: self.d.hull(o.d),
        };
        let (mut c1, mut c2) = ([false; LANES], [false; LANES]);
        for k in 0..LANES {
            let clean = (self.v.nan[k] | o.v.nan[k]) == 0;
            c1[k] = clean & (self.v.hi[k] < o.v.lo[k]);
            c2[k] = clean & (o.v.hi[k] < self.v.lo[k]);
        }
        Self::select3(&c1, &self, &c2, &o, &mid)
    }
    #[inline(always)]
    fn max_w(self, o: Self) -> Self {
        let mid = WDir {
            v: self.v.max(o.v),
            d: self.d.hull(o.d),
        };
        let (mut c1, mut c2) = ([false; LANES], [false; LANES]);
        for k in 0..LANES {
            let clean = (self.v.nan[k] | o.v.nan[k]) == 0;
            c1[k] = clean & (self.v.lo[k] > o.v.hi[k]);
            c2[k] = clean & (o.v.lo[k] > self.v.hi[k]);
        }
        Self::select3(&c1, &self, &c2, &o, &mid)
    }
    #[inline(always)]
    fn sin_w(self) -> Self {
        WDir {
            v: self.v.trig(false),
            d: self.d.mul(self.v.trig(true)),
        }
    }
    #[inline(always)]
    fn cos_w(self) -> Self {
        WDir {
            v: self.v.trig(true),
            d: self.d.mul(self.v.trig(false).neg()),
        }
    }
}

impl Real for WDir {
    #[inline]
    fn konst(v: f32) -> Self {
        WDir {
            v: WInterval::splat(Interval::konst(v)),
            d: WInterval::splat(Interval::point(0.0)),
        }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.abs_w()
    }
    // Always inlined: the fused sphere's hot build calls it.
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.sqrt_w()
    }
    #[inline(always)]
    fn square(self) -> Self {
        self.square_w()
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.min_w(o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.max_w(o)
    }
    #[inline]
    fn sin(self) -> Self {
        self.sin_w()
    }
    #[inline]
    fn cos(self) -> Self {
        self.cos_w()
    }
    fn exp(self) -> Self {
        self.map1(Real::exp)
    }
    fn ln(self) -> Self {
        self.map1(Real::ln)
    }
    fn tan(self) -> Self {
        self.map1(Real::tan)
    }
    fn asin(self) -> Self {
        self.map1(Real::asin)
    }
    fn acos(self) -> Self {
        self.map1(Real::acos)
    }
    fn atan(self) -> Self {
        self.map1(Real::atan)
    }
    fn floor(self) -> Self {
        self.map1(Real::floor)
    }
    fn atan2(self, x: Self) -> Self {
        self.map2(x, Real::atan2)
    }
    fn pow(self, e: Self) -> Self {
        self.map2(e, Real::pow)
    }
    fn lt(self, o: Self) -> Self {
        self.map2(o, Real::lt)
    }
    fn le(self, o: Self) -> Self {
        self.map2(o, Real::le)
    }
    fn eq_(self, o: Self) -> Self {
        self.map2(o, Real::eq_)
    }
    fn not(self) -> Self {
        self.map1(Real::not)
    }
    fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        Self::map4(a, b, then, otherwise, DirInterval::select_lt)
    }
    fn repeat(self, period: f32, inv: f32, count: f32) -> Self {
        self.map1(|x| x.repeat(period, inv, count))
    }
    fn modulo(self, m: Self) -> Self {
        self.map2(m, Real::modulo)
    }
    fn blobs(set: &BlobSet, x: Self, y: Self, z: Self) -> Self {
        Self::map4(x, y, z, x, |a, b, c, _| DirInterval::blobs(set, a, b, c))
    }
    fn grid(grid: &dyn GridField, x: Self, y: Self, z: Self) -> Self {
        Self::map4(x, y, z, x, |a, b, c, _| DirInterval::grid(grid, a, b, c))
    }
}

/// Segment bounds for many segments: the same values as
/// [`IntervalEvaluator::segment_bound`](crate::IntervalEvaluator::segment_bound),
/// `LANES` segments per walk of the tape.
#[derive(Debug, Clone)]
pub struct SegmentBatchEvaluator {
    tape: Tape,
    /// Boxed, so that a result built in `scratch` is moved in by a pointer swap.
    #[allow(clippy::vec_box)]
    regs: Vec<Box<WDir>>,
    scratch: Box<WDir>,
    sin: Box<WInterval>,
    cos: Box<WInterval>,
    var_of: Vec<u8>,
    backend: Backend,
    /// Groups of at most [`SCALAR_GROUP`] segments go through this one
    /// segment at a time (the same bits, for less work than 16 lanes).
    single: IntervalEvaluator,
}

/// Largest group bounded one segment at a time.
const SCALAR_GROUP: usize = 3;

impl SegmentBatchEvaluator {
    #[must_use]
    pub fn new(tape: &Tape) -> Self {
        Self::with_backend(tape, Backend::detect())
    }

    /// An evaluator with a chosen backend (falls back to portable where the
    /// CPU lacks it).
    #[must_use]
    pub fn with_backend(tape: &Tape, backend: Backend) -> Self {
        let zero = WDir::konst(0.0);
        Self {
            tape: tape.clone(),
            regs: vec![Box::new(zero); tape.reg_count()],
            scratch: Box::new(zero),
            sin: Box::new(zero.v),
            cos: Box::new(zero.v),
            var_of: vec![0; tape.reg_count()],
            single: IntervalEvaluator::new(tape),
            backend: if backend.available() {
                backend
            } else {
                Backend::Portable
            },
        }
    }

    #[must_use]
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Bounds segments of `tape` from now on, keeping the backend and allocations.
    pub fn set_tape(&mut self, tape: &Tape) {
        let zero = WDir::konst(0.0);
        self.tape = tape.clone();
        self.single.set_tape(tape);
        if self.regs.len() < tape.reg_count() {
            self.regs.resize_with(tape.reg_count(), || Box::new(zero));
            self.var_of.resize(tape.reg_count(), 0);
        }
    }

    /// `out[i] ≥ max |∇f·u|` on the segment from `a[i]` to `b[i]` (`u` its
    /// unit direction); `∞` where no finite bound was found.
    ///
    /// # Panics
    /// If the three slices differ in length.
    pub fn bounds(&mut self, a: &[Vec3], b: &[Vec3], out: &mut [f32]) {
        self.walk(a, b, out, None);
    }

    /// [`bounds`](Self::bounds), and in `range[i]` an interval holding `f`
    /// at every point of segment `i` (NaN-flagged where `f` may be NaN there).
    ///
    /// # Panics
    /// If the four slices differ in length.
    pub fn bounds_and_ranges(
        &mut self,
        a: &[Vec3],
        b: &[Vec3],
        out: &mut [f32],
        range: &mut [Interval],
    ) {
        assert_eq!(range.len(), out.len());
        self.walk(a, b, out, Some(range));
    }

    fn walk(
        &mut self,
        a: &[Vec3],
        b: &[Vec3],
        out: &mut [f32],
        mut range: Option<&mut [Interval]>,
    ) {
        assert!(a.len() == b.len() && a.len() == out.len());
        for (g, ((a, b), out)) in a
            .chunks(LANES)
            .zip(b.chunks(LANES))
            .zip(out.chunks_mut(LANES))
            .enumerate()
        {
            if a.len() <= SCALAR_GROUP {
                for (k, (o, (&a, &b))) in out.iter_mut().zip(a.iter().zip(b)).enumerate() {
                    let r = self.single.eval_segment(a, b);
                    *o = if r.d.nan {
                        f32::INFINITY
                    } else {
                        r.d.magnitude()
                    };
                    if let Some(range) = range.as_deref_mut() {
                        range[g * LANES + k] = r.v;
                    }
                }
                continue;
            }
            // A partial group repeats its first segment in the spare lanes.
            let mut ga = [a[0]; LANES];
            let mut gb = [b[0]; LANES];
            ga[..a.len()].copy_from_slice(a);
            gb[..b.len()].copy_from_slice(b);
            let r = self.group(&ga, &gb);
            for (k, o) in out.iter_mut().enumerate() {
                let d = r.d.lane(k);
                *o = if d.nan { f32::INFINITY } else { d.magnitude() };
            }
            if let Some(range) = range.as_deref_mut() {
                for (k, v) in range[g * LANES..g * LANES + out.len()]
                    .iter_mut()
                    .enumerate()
                {
                    *v = r.v.lane(k);
                }
            }
        }
    }

    fn group(&mut self, a: &[Vec3; LANES], b: &[Vec3; LANES]) -> WDir {
        let avx2 = self.backend.has_avx2();
        group_body(self, avx2, a, b)
    }
}

/// A hot operation over wide operands: `(a, b, c, parameters)`.
type WideFn = unsafe fn(&WDir, &WDir, &WDir, &[f32], &mut WDir);

// Each hot operation exists twice, out of line: built for AVX2 + FMA and
// portable. Small functions keep the many wide temporaries in registers,
// which one function inlining the whole tape could not.
macro_rules! wide_ops {
    ($($name:ident => |$a:ident, $b:ident, $c:ident, $p:ident| $body:expr;)*) => {
        #[cfg(target_arch = "x86_64")]
        #[allow(non_snake_case)]
        mod avx2_ops {
            use super::*;
            $(
                #[target_feature(enable = "avx2,fma")]
                #[inline(never)]
                #[allow(unused_variables)]
                pub(super) unsafe fn $name($a: &WDir, $b: &WDir, $c: &WDir, $p: &[f32], out: &mut WDir) {
                    *out = $body;
                }
            )*
        }
        #[allow(non_snake_case)]
        mod portable_ops {
            use super::*;
            $(
                #[inline(never)]
                #[allow(unused_variables)]
                pub(super) fn $name($a: &WDir, $b: &WDir, $c: &WDir, $p: &[f32], out: &mut WDir) {
                    *out = $body;
                }
            )*
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        #[inline(never)]
        unsafe fn sincos_avx2(a: &WInterval, s: &mut WInterval, c: &mut WInterval) {
            *s = a.trig(false);
            *c = a.trig(true);
        }
        #[inline(never)]
        fn sincos_portable(a: &WInterval, s: &mut WInterval, c: &mut WInterval) {
            *s = a.trig(false);
            *c = a.trig(true);
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        #[inline(never)]
        unsafe fn chain_avx2(a: &WDir, v: &WInterval, dv: &WInterval, out: &mut WDir) {
            *out = WDir { v: *v, d: a.d.mul(*dv) };
        }
        #[inline(never)]
        fn chain_portable(a: &WDir, v: &WInterval, dv: &WInterval, out: &mut WDir) {
            *out = WDir { v: *v, d: a.d.mul(*dv) };
        }
        /// `{v, a.d · dv}`: the chain rule of `sin_w`/`cos_w`.
        fn chain(avx2: bool, a: &WDir, v: &WInterval, dv: &WInterval, out: &mut WDir) {
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: `avx2` is set only where the CPU has AVX2 and FMA.
                return unsafe { chain_avx2(a, v, dv, out) };
            }
            chain_portable(a, v, dv, out)
        }
        /// The sine and cosine ranges of `a`, in the backend's build.
        fn sincos(avx2: bool, a: &WInterval, s: &mut WInterval, c: &mut WInterval) {
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: `avx2` is set only where the CPU has AVX2 and FMA.
                return unsafe { sincos_avx2(a, s, c) };
            }
            sincos_portable(a, s, c)
        }
        /// The out-of-line build of a hot operation, if `op` is one.
        fn hot_fn(op: Op, avx2: bool) -> Option<WideFn> {
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                return match op {
                    $(Op::$name => Some(avx2_ops::$name as WideFn),)*
                    _ => None,
                };
            }
            let _ = avx2;
            match op {
                $(Op::$name => Some(portable_ops::$name as WideFn),)*
                _ => None,
            }
        }
    };
}

// Spelled as `kernels::apply` spells each operation, so that results agree.
wide_ops! {
    Add => |a, b, c, p| *a + *b;
    Sub => |a, b, c, p| *a - *b;
    Mul => |a, b, c, p| *a * *b;
    Div => |a, b, c, p| *a / *b;
    Neg => |a, b, c, p| -*a;
    Abs => |a, b, c, p| a.abs_w();
    Sqrt => |a, b, c, p| a.sqrt_w();
    Square => |a, b, c, p| a.square_w();
    Min => |a, b, c, p| a.min_w(*b);
    Max => |a, b, c, p| a.max_w(*b);
    Sin => |a, b, c, p| a.sin_w();
    Cos => |a, b, c, p| a.cos_w();
    Const => |a, b, c, p| WDir::konst(p[0]);
    AddC => |a, b, c, p| *a + WDir::konst(p[0]);
    MulC => |a, b, c, p| *a * WDir::konst(p[0]);
    Affine => |a, b, c, p| *a * WDir::konst(p[0])
        + *b * WDir::konst(p[1])
        + *c * WDir::konst(p[2])
        + WDir::konst(p[3]);
    Sphere => |a, b, c, p| clamp_unit(kernels::sphere(*a, *b, *c, p), a, b, c);
    Box => |a, b, c, p| clamp_unit(kernels::cuboid(*a, *b, *c, p), a, b, c);
    RoundBox => |a, b, c, p| clamp_unit(kernels::round_box(*a, *b, *c, p), a, b, c);
    Torus => |a, b, c, p| clamp_unit(kernels::torus(*a, *b, *c, p), a, b, c);
    Capsule => |a, b, c, p| clamp_unit(kernels::capsule(*a, *b, *c, p), a, b, c);
    Cylinder => |a, b, c, p| clamp_unit(kernels::cylinder(*a, *b, *c, p), a, b, c);
}

/// One walk of the tape over `LANES` segments: the value range and the
/// directional derivative of the output.
fn group_body(
    e: &mut SegmentBatchEvaluator,
    avx2: bool,
    a: &[Vec3; LANES],
    b: &[Vec3; LANES],
) -> WDir {
    let mut axes = [WDir::konst(0.0); 3];
    for k in 0..LANES {
        let u = (b[k] - a[k]).normalize_or_zero();
        let lo = a[k].min(b[k]);
        let hi = a[k].max(b[k]);
        for (i, axis) in axes.iter_mut().enumerate() {
            axis.set_lane(
                k,
                DirInterval::new(Interval::new(lo[i], hi[i]), Interval::point(u[i])),
            );
        }
    }
    let tape = &e.tape;
    let params = tape.params();
    let tables = tape.tables();
    let regs = &mut e.regs;
    let var_of = &mut e.var_of;
    let out = &mut e.scratch;
    // The register whose sine and cosine ranges `e.sin`/`e.cos` hold: a tape
    // with sin(a) and cos(a) (a gyroid) computes them once.
    let mut trig_of = usize::MAX;
    for ins in tape.instrs() {
        let [ra, rb, rc] = ins.args.map(|r| r as usize);
        let imm = ins.imm as usize;
        let out_var = match ins.op {
            Op::VarX => 1,
            Op::VarY => 2,
            Op::VarZ => 3,
            _ => 0,
        };
        let (pa, pb, pc) = (&*regs[ra], &*regs[rb], &*regs[rc]);
        match ins.op {
            Op::VarX => **out = axes[0],
            Op::VarY => **out = axes[1],
            Op::VarZ => **out = axes[2],
            Op::Sin | Op::Cos => {
                if trig_of != ra {
                    sincos(avx2, &pa.v, &mut e.sin, &mut e.cos);
                    trig_of = ra;
                }
                // As `sin_w`/`cos_w`: d·cos and d·(−sin).
                if ins.op == Op::Sin {
                    chain(avx2, pa, &e.sin, &e.cos, out);
                } else {
                    let minus_sin = e.sin.neg();
                    chain(avx2, pa, &e.cos, &minus_sin, out);
                }
            }
            Op::Blobs if (var_of[ra], var_of[rb], var_of[rc]) == (1, 2, 3) => {
                // As `IntervalEvaluator::eval_segment`: the exact distance
                // range of the segment itself and the direction cosines.
                let set = &tables.blobs[imm];
                let mut r = *pa;
                for l in 0..LANES {
                    let value = Interval::blobs(set, pa.v.lane(l), pb.v.lane(l), pc.v.lane(l));
                    let slope = blob_segment_slope(set, a[l], b[l]);
                    r.set_lane(l, DirInterval::new(value, Interval::new(-slope, slope)));
                }
                **out = r;
            }
            op => match hot_fn(op, avx2) {
                // SAFETY: `hot_fn` gives AVX2 builds only when the backend is
                // Avx2, which `with_backend` allows only where the CPU has it.
                Some(f) => unsafe { f(pa, pb, pc, params.get(imm..).unwrap_or(&[]), out) },
                None => {
                    let r = apply_other(op, pa, pb, pc, params, tables, ins.imm);
                    **out = if op.is_unit_lipschitz() {
                        clamp_unit(r, pa, pb, pc)
                    } else {
                        r
                    };
                }
            },
        }
        let o = ins.out as usize;
        std::mem::swap(&mut regs[o], out);
        if o == trig_of {
            trig_of = usize::MAX;
        }
        var_of[o] = out_var;
    }
    *regs[tape.output() as usize]
}

/// Every other operation, through the shared kernels (out of line: the
/// fused primitives expand to many wide operations each).
#[inline(never)]
fn apply_other(
    op: Op,
    a: &WDir,
    b: &WDir,
    c: &WDir,
    params: &[f32],
    tables: &sdfray_tape::Tables,
    imm: u32,
) -> WDir {
    kernels::apply(op, *a, *b, *c, params, tables, imm)
}

/// A 1-Lipschitz primitive's derivative lies within `±|d p/d t|` whatever its
/// formula gave (as `IntervalEvaluator::eval_segment` does, lane by lane).
#[inline(always)]
fn clamp_unit(mut r: WDir, pa: &WDir, pb: &WDir, pc: &WDir) -> WDir {
    for k in 0..LANES {
        let m = |w: &WDir| w.d.lane(k).magnitude().powi(2);
        let s = (m(pa) + m(pb) + m(pc)).sqrt();
        let s = up(up(s));
        let d = r.d.lane(k);
        let (lo, hi) = if d.nan {
            (-s, s)
        } else {
            (d.lo.max(-s), d.hi.min(s))
        };
        let c = if lo <= hi {
            Interval::new(lo, hi)
        } else {
            Interval::new(-s, s)
        };
        r.d.set_lane(k, c);
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::IntervalEvaluator;

    fn xorshift(s: &mut u32) -> f32 {
        *s ^= *s << 13;
        *s ^= *s >> 17;
        *s ^= *s << 5;
        (*s as f32 / u32::MAX as f32) * 2.0 - 1.0
    }

    #[test]
    fn rounding_helpers_match_scalar() {
        let specials = [
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::from_bits(1),
            -f32::from_bits(1),
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            3.5e-20,
            -7.25e12,
        ];
        for x in specials {
            assert_eq!(down_bf(x).to_bits(), down(x).to_bits(), "down({x:e})");
            assert_eq!(up_bf(x).to_bits(), up(x).to_bits(), "up({x:e})");
        }
        let mut s = 0x1234_5678u32;
        for _ in 0..10_000 {
            let x = f32::from_bits(s);
            xorshift(&mut s);
            if x.is_nan() {
                continue;
            }
            assert_eq!(down_bf(x).to_bits(), down(x).to_bits(), "down({x:e})");
            assert_eq!(up_bf(x).to_bits(), up(x).to_bits(), "up({x:e})");
        }
    }

    fn check_same(shape: &sdfray_shape::Shape, scale: f32, n: usize) {
        let tape = Tape::new(shape).unwrap();
        let mut scalar = IntervalEvaluator::new(&tape);
        let mut s = 0x9e37_79b9u32;
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for i in 0..n {
            let p = Vec3::new(xorshift(&mut s), xorshift(&mut s), xorshift(&mut s)) * scale;
            // Segments of every length, from degenerate to the whole region.
            let len = [0.0, 1e-4, 0.01, 0.3, 2.0][i % 5];
            let d = Vec3::new(xorshift(&mut s), xorshift(&mut s), xorshift(&mut s));
            a.push(p);
            b.push(p + d.normalize_or_zero() * len * scale);
        }
        for backend in [Backend::Portable, Backend::Avx2] {
            if !backend.available() {
                continue;
            }
            let mut wide = SegmentBatchEvaluator::with_backend(&tape, backend);
            let mut out = vec![0.0; n];
            wide.bounds(&a, &b, &mut out);
            for i in 0..n {
                let want = scalar.segment_bound(a[i], b[i]);
                assert_eq!(
                    out[i].to_bits(),
                    want.to_bits(),
                    "{backend:?} segment {i}: {:?} → {:?}: batch {} scalar {}",
                    a[i],
                    b[i],
                    out[i],
                    want
                );
            }
        }
    }

    #[test]
    fn gyroid_sphere_matches_scalar_bit_for_bit() {
        let gyroid = sdfray_shape::expr::parse(
            "abs(sin(8*x)*cos(8*y) + sin(8*y)*cos(8*z) + sin(8*z)*cos(8*x)) / 8 - 0.03",
        )
        .unwrap();
        let shape = sdfray_shape::Shape::sphere(1.0)
            .unwrap()
            .intersection(&gyroid, 0.0)
            .unwrap();
        check_same(&shape, 1.5, 2_003);
    }

    #[test]
    fn expressions_with_fallback_ops_match_scalar() {
        for src in [
            "sqrt(x*x + y*y) - 0.5 + exp(z) * 0.01",
            "max(abs(x) - 0.3, min(y / (z*z + 1), atan2(y, x)))",
            "x / y + tan(z)",
            "sqrt(x) + ln(y) - floor(3*z)",
            "sin(5000*x) * cos(9000*y) + 1e30 * x * y",
            // Unbounded and NaN-flagged ranges through every wide operation.
            "min(x / y, sqrt(z)) * (1 / x) + max(ln(x), -1 / y)",
            "abs(1 / z) - (x / y) * (y / z) + sqrt(y / x) * sin(1 / x)",
            "max(min(1e38 * x * x * 1e38, -1e38 * y * 1e38), cos(x / z))",
        ] {
            let shape = sdfray_shape::expr::parse(src).unwrap();
            check_same(&shape, 2.0, 1_001);
        }
    }
}
