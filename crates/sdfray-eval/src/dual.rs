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

    /// Evaluates `tape` from now on, keeping the registers' allocation where it suffices.
    pub fn set_tape(&mut self, tape: &Tape) {
        self.tape = tape.clone();
        if self.regs.len() < tape.reg_count() {
            self.regs.resize(tape.reg_count(), Dual::konst(0.0));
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

/// Points per chunk of [`GradientBatchEvaluator`].
const GCHUNK: usize = 64;

/// One register of the batch gradient evaluator: value and gradient of
/// `GCHUNK` points, as four arrays.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct DualChunk {
    v: [f32; GCHUNK],
    x: [f32; GCHUNK],
    y: [f32; GCHUNK],
    z: [f32; GCHUNK],
}

impl DualChunk {
    const ZERO: DualChunk = DualChunk {
        v: [0.0; GCHUNK],
        x: [0.0; GCHUNK],
        y: [0.0; GCHUNK],
        z: [0.0; GCHUNK],
    };

    #[inline(always)]
    fn get(&self, i: usize) -> Dual {
        Dual::new(self.v[i], Vec3::new(self.x[i], self.y[i], self.z[i]))
    }

    #[inline(always)]
    fn set(&mut self, i: usize, d: Dual) {
        self.v[i] = d.v;
        self.x[i] = d.g.x;
        self.y[i] = d.g.y;
        self.z[i] = d.g.z;
    }
}

/// Evaluates `f` and its exact gradient at many points: the same dual-number
/// arithmetic as [`GradientEvaluator`] (bit for bit), one instruction over a
/// chunk of points at a time, so the tape is walked once per chunk instead
/// of once per point and the lane loops can vectorize (the AVX-512 or AVX2
/// build is picked at run time, as for [`BatchEvaluator`](crate::BatchEvaluator)).
#[derive(Debug, Clone)]
pub struct GradientBatchEvaluator {
    tape: Tape,
    regs: Vec<DualChunk>,
    scratch: Box<DualChunk>,
    backend: crate::Backend,
}

impl GradientBatchEvaluator {
    #[must_use]
    pub fn new(tape: &Tape) -> Self {
        Self::with_backend(tape, crate::Backend::detect())
    }

    /// An evaluator with a chosen backend (the portable one where the CPU
    /// lacks it).
    #[must_use]
    pub fn with_backend(tape: &Tape, backend: crate::Backend) -> Self {
        Self {
            tape: tape.clone(),
            regs: vec![DualChunk::ZERO; tape.reg_count()],
            scratch: Box::new(DualChunk::ZERO),
            backend: if backend.available() {
                backend
            } else {
                crate::Backend::Portable
            },
        }
    }

    #[must_use]
    pub fn backend(&self) -> crate::Backend {
        self.backend
    }

    /// Evaluates `tape` from now on, keeping the registers' allocation where it suffices.
    pub fn set_tape(&mut self, tape: &Tape) {
        self.tape = tape.clone();
        if self.regs.len() < tape.reg_count() {
            self.regs.resize(tape.reg_count(), DualChunk::ZERO);
        }
    }

    /// Writes `f(points[i])` to `values[i]` and `∇f(points[i])` to `grads[i]`,
    /// as [`GradientEvaluator::eval`] gives them.
    ///
    /// # Panics
    /// When the three slices differ in length (a programming error).
    pub fn eval(&mut self, points: &[Vec3], values: &mut [f32], grads: &mut [Vec3]) {
        assert!(
            points.len() == values.len() && values.len() == grads.len(),
            "GradientBatchEvaluator::eval: slices of different lengths"
        );
        for ((p, v), g) in points
            .chunks(GCHUNK)
            .zip(values.chunks_mut(GCHUNK))
            .zip(grads.chunks_mut(GCHUNK))
        {
            match self.backend {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: the backend is only kept when the CPU reports its features.
                crate::Backend::Avx512 => unsafe { gradient_chunk_avx512(self, p, v, g) },
                #[cfg(target_arch = "x86_64")]
                // SAFETY: as above.
                crate::Backend::Avx2 => unsafe { gradient_chunk_avx2(self, p, v, g) },
                _ => gradient_chunk(self, p, v, g),
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f,avx512bw,avx512dq,avx512vl")]
unsafe fn gradient_chunk_avx512(
    e: &mut GradientBatchEvaluator,
    p: &[Vec3],
    v: &mut [f32],
    g: &mut [Vec3],
) {
    gradient_chunk(e, p, v, g);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn gradient_chunk_avx2(
    e: &mut GradientBatchEvaluator,
    p: &[Vec3],
    v: &mut [f32],
    g: &mut [Vec3],
) {
    gradient_chunk(e, p, v, g);
}

/// `s[i] = f(a[i], b[i], c[i])` for the first `n` lanes.
#[inline(always)]
fn dual_lanes(
    n: usize,
    s: &mut DualChunk,
    a: &DualChunk,
    b: &DualChunk,
    c: &DualChunk,
    f: impl Fn(Dual, Dual, Dual) -> Dual,
) {
    for i in 0..n.min(GCHUNK) {
        s.set(i, f(a.get(i), b.get(i), c.get(i)));
    }
}

/// `Dual::sin`/`cos` over lanes: the branch-free polynomials for every lane
/// (they vectorize), the library function where `trig::sin`/`cos` use it.
#[inline(always)]
fn dual_trig(n: usize, s: &mut DualChunk, a: &DualChunk, sine: bool) {
    let n = n.min(GCHUNK);
    let (mut sv, mut cv) = ([0.0f32; GCHUNK], [0.0f32; GCHUNK]);
    for i in 0..n {
        sv[i] = trig::sin_in_range(a.v[i]);
        cv[i] = trig::cos_in_range(a.v[i]);
    }
    let mut any = false;
    for &x in &a.v[..n] {
        any |= !(x.abs() <= trig::TRIG_REDUCTION_LIMIT);
    }
    if any {
        for i in 0..n {
            let x = a.v[i];
            if !(x.abs() <= trig::TRIG_REDUCTION_LIMIT) {
                sv[i] = x.sin();
                cv[i] = x.cos();
            }
        }
    }
    // Dual::sin = chain(sin v, cos v); Dual::cos = chain(cos v, −sin v).
    for i in 0..n {
        let (v, dv) = if sine {
            (sv[i], cv[i])
        } else {
            (cv[i], -sv[i])
        };
        s.v[i] = v;
        s.x[i] = a.x[i] * dv;
        s.y[i] = a.y[i] * dv;
        s.z[i] = a.z[i] * dv;
    }
}

/// Runs the tape over one chunk of at most `GCHUNK` points.
#[inline(always)]
fn gradient_chunk(
    e: &mut GradientBatchEvaluator,
    p: &[Vec3],
    values: &mut [f32],
    grads: &mut [Vec3],
) {
    use sdfray_tape::{kernels::apply, Op};
    let n = p.len().min(GCHUNK);
    let params = e.tape.params();
    let tables = e.tape.tables();
    let s = &mut *e.scratch;
    for ins in e.tape.instrs() {
        let [ra, rb, rc] = ins.args.map(|r| r as usize);
        let (a, b, c) = (&e.regs[ra], &e.regs[rb], &e.regs[rc]);
        let imm = ins.imm;
        macro_rules! each {
            ($($op:ident),* $(,)?) => {
                match ins.op {
                    Op::VarX | Op::VarY | Op::VarZ => {
                        let (k, unit) = match ins.op {
                            Op::VarX => (0, Vec3::X),
                            Op::VarY => (1, Vec3::Y),
                            _ => (2, Vec3::Z),
                        };
                        for (i, q) in p.iter().enumerate().take(n) {
                            s.set(i, Dual::new(q.to_array()[k], unit));
                        }
                    }
                    Op::Sin => dual_trig(n, s, a, true),
                    Op::Cos => dual_trig(n, s, a, false),
                    $(Op::$op => dual_lanes(n, s, a, b, c, #[inline(always)] |a, b, c| {
                        apply(Op::$op, a, b, c, params, tables, imm)
                    }),)*
                }
            };
        }
        each!(
            Const,
            Neg,
            Abs,
            Sqrt,
            Square,
            Exp,
            Ln,
            Tan,
            Asin,
            Acos,
            Atan,
            Floor,
            Not,
            Add,
            Sub,
            Mul,
            Div,
            Min,
            Max,
            Pow,
            Atan2,
            Mod,
            Lt,
            Gt,
            Le,
            Ge,
            Eq,
            AddC,
            MulC,
            Affine,
            Repeat,
            SmoothMin,
            SmoothMax,
            Sphere,
            Box,
            RoundBox,
            Torus,
            CappedTorus,
            Capsule,
            Cylinder,
            Cone,
            Ellipsoid,
            Octahedron,
            HexPrism,
            TriPrism,
            Blobs,
            Grid,
        );
        let o = &mut e.regs[ins.out as usize];
        o.v[..n].copy_from_slice(&s.v[..n]);
        o.x[..n].copy_from_slice(&s.x[..n]);
        o.y[..n].copy_from_slice(&s.y[..n]);
        o.z[..n].copy_from_slice(&s.z[..n]);
    }
    let out = &e.regs[e.tape.output() as usize];
    for i in 0..n {
        let d = out.get(i);
        values[i] = d.v;
        grads[i] = d.g;
    }
}
