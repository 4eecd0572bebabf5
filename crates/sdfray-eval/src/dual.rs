//! Forward-mode automatic differentiation: dual numbers carrying `∂/∂x, ∂/∂y, ∂/∂z`.
//! Exact where the field is smooth; at `min`, `max`, `abs` and branch points the
//! derivative of the active branch is taken; `sqrt(0)` has derivative 0 (the
//! `length(0)` guard).

use crate::run;
use glam::Vec3;
use sdfray_shape::{BlobSet, GridField};
use sdfray_tape::{trig, Real, Tape};
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A value with its gradient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual {
    pub v: f32,
    pub g: Vec3,
}

impl Dual {
    #[must_use]
    pub fn new(v: f32, g: Vec3) -> Self {
        Self { v, g }
    }
    #[inline]
    fn chain(self, v: f32, dv: f32) -> Dual {
        Dual { v, g: self.g * dv }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.v + o.v, self.g + o.g)
    }
}
impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.v - o.v, self.g - o.g)
    }
}
impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.v * o.v, self.g * o.v + o.g * self.v)
    }
}
impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let v = self.v / o.v;
        Dual::new(v, (self.g - o.g * v) / o.v)
    }
}
impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        Dual::new(-self.v, -self.g)
    }
}

impl Real for Dual {
    #[inline]
    fn konst(v: f32) -> Self {
        Dual::new(v, Vec3::ZERO)
    }
    #[inline]
    fn abs(self) -> Self {
        if self.v < 0.0 {
            -self
        } else {
            self
        }
    }
    #[inline]
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        self.chain(r, if r > 0.0 { 0.5 / r } else { 0.0 })
    }
    #[inline]
    // Ties take the first argument: distance formulas write `term.min(0)` and
    // `term.max(0)`, and on a surface the term, not the constant, carries the
    // gradient (otherwise points exactly on a box face get a zero normal).
    fn min(self, o: Self) -> Self {
        if self.v <= o.v {
            self
        } else {
            o
        }
    }
    #[inline]
    fn max(self, o: Self) -> Self {
        if self.v >= o.v {
            self
        } else {
            o
        }
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e)
    }
    fn ln(self) -> Self {
        self.chain(self.v.ln(), 1.0 / self.v)
    }
    fn sin(self) -> Self {
        self.chain(trig::sin(self.v), trig::cos(self.v))
    }
    fn cos(self) -> Self {
        self.chain(trig::cos(self.v), -trig::sin(self.v))
    }
    fn tan(self) -> Self {
        let t = self.v.tan();
        self.chain(t, 1.0 + t * t)
    }
    fn asin(self) -> Self {
        self.chain(self.v.asin(), 1.0 / (1.0 - self.v * self.v).sqrt())
    }
    fn acos(self) -> Self {
        self.chain(self.v.acos(), -1.0 / (1.0 - self.v * self.v).sqrt())
    }
    fn atan(self) -> Self {
        self.chain(self.v.atan(), 1.0 / (1.0 + self.v * self.v))
    }
    fn floor(self) -> Self {
        Dual::konst(self.v.floor())
    }
    fn atan2(self, x: Self) -> Self {
        let y = self;
        let r2 = x.v * x.v + y.v * y.v;
        let g = if r2 > 0.0 {
            (y.g * x.v - x.g * y.v) / r2
        } else {
            Vec3::ZERO
        };
        Dual::new(y.v.atan2(x.v), g)
    }
    fn pow(self, e: Self) -> Self {
        let v = self.v.powf(e.v);
        let mut g = if self.v != 0.0 {
            self.g * (e.v * self.v.powf(e.v - 1.0))
        } else if e.v == 1.0 {
            self.g
        } else {
            Vec3::ZERO
        };
        if self.v > 0.0 && e.g != Vec3::ZERO {
            g += e.g * (v * self.v.ln());
        }
        Dual::new(v, g)
    }
    fn lt(self, o: Self) -> Self {
        Dual::konst(self.v.lt(o.v))
    }
    fn le(self, o: Self) -> Self {
        Dual::konst(self.v.le(o.v))
    }
    fn eq_(self, o: Self) -> Self {
        Dual::konst(self.v.eq_(o.v))
    }
    fn not(self) -> Self {
        Dual::konst(Real::not(self.v))
    }
    #[inline]
    fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        if a.v < b.v {
            then
        } else {
            otherwise
        }
    }
    fn blobs(set: &BlobSet, x: Self, y: Self, z: Self) -> Self {
        let (v, g) = set.value_gradient(Vec3::new(x.v, y.v, z.v));
        Dual::new(v, x.g * g.x + y.g * g.y + z.g * g.z)
    }
    fn grid(grid: &dyn GridField, x: Self, y: Self, z: Self) -> Self {
        let (v, g) = grid.value_gradient(Vec3::new(x.v, y.v, z.v));
        Dual::new(v, x.g * g.x + y.g * g.y + z.g * g.z)
    }
}

/// Evaluates `f` and its exact gradient at single points.
#[derive(Debug, Clone)]
pub struct GradientEvaluator {
    tape: Tape,
    regs: Vec<Dual>,
}

impl GradientEvaluator {
    #[must_use]
    pub fn new(tape: &Tape) -> Self {
        Self {
            tape: tape.clone(),
            regs: vec![Dual::konst(0.0); tape.reg_count()],
        }
    }

    /// `(f(p), ∇f(p))`.
    #[inline]
    pub fn eval(&mut self, p: Vec3) -> (f32, Vec3) {
        let d = run(
            &self.tape,
            &mut self.regs,
            Dual::new(p.x, Vec3::X),
            Dual::new(p.y, Vec3::Y),
            Dual::new(p.z, Vec3::Z),
        );
        (d.v, d.g)
    }
}
