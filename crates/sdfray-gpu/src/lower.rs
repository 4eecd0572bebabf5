//! Lowering a [`Tape`] to straight-line shader code: one `let` per value,
//! no registers, no interpreter loop.
//!
//! The opcodes get their meaning from [`sdfray_tape::kernels::apply`], the
//! same generic kernels every CPU evaluator runs: this module only provides
//! two more number types for them, [`Sym`] (an `f32` value in the shader)
//! and [`DualSym`] (a value with its gradient as a `vec3`, forward-mode
//! automatic differentiation with the rules of `sdfray_eval::Dual`). Running
//! `apply` over them writes the code instead of computing numbers, so an
//! opcode is lowered by the very formula the CPU evaluates. Soft-object
//! sets ([`Op::Blobs`]) become calls of `sdf_blobs` (`blobs.wgsl`), which
//! walks the set's hierarchy in storage buffers ([`blob_buffers`]) in the
//! CPU's order, and in the segment bound of `di_blobs`
//! (`blobs_interval.wgsl`; WGSL only: GLSL and exported shaders refuse them,
//! [`check_without_blobs`]). Grids
//! ([`Op::Grid`]) are refused with an error naming them
//! ([`LowerError::Unsupported`]).
//!
//! The code is written for WGSL or GLSL ([`Lang`]); the two differ only in
//! declarations, `select` and a few builtin names.

use sdfray_shape::{BlobSet, GridField};
use sdfray_tape::{kernels, Instr, Op, Real, Tape};
use std::cell::RefCell;
use std::fmt::Write as _;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Shading languages the lowering writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lang {
    Wgsl,
    /// GLSL ES 3.0 / GLSL 4.5 (the common subset Shadertoy runs).
    Glsl,
}

/// Largest tape lowered: each instruction becomes up to a few dozen lines
/// of shader code, and shader compilers slow down sharply past this.
pub const MAX_GPU_INSTRUCTIONS: usize = 20_000;

/// Why a tape cannot be lowered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LowerError {
    /// The tape holds an op the GPU backend does not implement yet.
    #[error(
        "the GPU backend does not support `{op}` nodes yet (instruction {index} of the tape): \
         use --device cpu"
    )]
    Unsupported { op: &'static str, index: usize },
    /// The tape is longer than [`MAX_GPU_INSTRUCTIONS`].
    #[error(
        "the model has {len} tape instructions, more than the GPU backend's limit of {limit}: \
         use --device cpu"
    )]
    TooLong { len: usize, limit: usize },
    /// The op lowers for values and gradients but not for the segment
    /// bound (interval arithmetic), nor in exported shaders.
    #[error(
        "`{op}` nodes (instruction {index} of the tape) are evaluated on the GPU but not in \
         {what} yet: use --device cpu"
    )]
    Partly {
        op: &'static str,
        index: usize,
        what: &'static str,
    },
}

/// Checks that every instruction of `tape` can be lowered.
pub fn check(tape: &Tape) -> Result<(), LowerError> {
    if tape.len() > MAX_GPU_INSTRUCTIONS {
        return Err(LowerError::TooLong {
            len: tape.len(),
            limit: MAX_GPU_INSTRUCTIONS,
        });
    }
    for (index, ins) in tape.instrs().iter().enumerate() {
        if !supported(ins.op) && ins.op != Op::Blobs {
            return Err(LowerError::Unsupported {
                op: ins.op.name(),
                index,
            });
        }
    }
    Ok(())
}

/// [`check`], and that the tape holds no blob set: what GLSL and exported
/// shaders (`what`), which have no storage buffers for them, need.
pub fn check_without_blobs(tape: &Tape, what: &'static str) -> Result<(), LowerError> {
    check(tape)?;
    match tape.instrs().iter().position(|i| i.op == Op::Blobs) {
        Some(index) => Err(LowerError::Partly {
            op: Op::Blobs.name(),
            index,
            what,
        }),
        None => Ok(()),
    }
}

/// Whether the tape holds a blob set (its shaders then bind [`blob_buffers`]).
#[must_use]
pub fn has_blobs(tape: &Tape) -> bool {
    tape.instrs().iter().any(|i| i.op == Op::Blobs)
}

/// The blob sets of a tape as the two storage buffers of `blobs.wgsl`:
/// `floats` (per set its nodes' boxes, two `vec4` a node, then its
/// skeletons, `(a, radius)` and `(b, energy)`) and `ints` (per set its
/// nodes' `start`, `count`, `right`, then its leaf order), and where each
/// set begins in them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BlobBuffers {
    pub floats: Vec<[f32; 4]>,
    pub ints: Vec<u32>,
    sets: Vec<BlobRef>,
}

/// Where one set lies in [`BlobBuffers`], and its constants.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BlobRef {
    /// `Arc` address of the set in the tape's tables.
    key: usize,
    node_f: u32,
    node_u: u32,
    skel_f: u32,
    order_u: u32,
    skeletons: u32,
    nodes: u32,
    falloff: u32,
    threshold: f32,
}

/// The nodes of the set's hierarchy in depth-first order, the left subtree
/// before the right one (the order in which `BlobSet::for_each_near` meets
/// the leaves), each with the position of the first node after its subtree:
/// so the shader walks them without a stack, going on to the next node to
/// enter a node and to `skip` to pass it by.
fn blob_preorder(set: &BlobSet) -> Vec<(usize, u32)> {
    fn visit(set: &BlobSet, i: usize, out: &mut Vec<(usize, u32)>) {
        let at = out.len();
        out.push((i, 0));
        let n = &set.nodes[i];
        if n.count == 0 {
            visit(set, n.start as usize, out);
            visit(set, n.right as usize, out);
        }
        out[at].1 = out.len() as u32;
    }
    let mut out = Vec::with_capacity(set.nodes.len());
    if !set.nodes.is_empty() {
        visit(set, 0, &mut out);
    }
    out
}

/// The buffers of the tape's blob sets (each at least one element: empty
/// bindings are invalid).
#[must_use]
pub fn blob_buffers(tape: &Tape) -> BlobBuffers {
    let mut out = BlobBuffers::default();
    for set in &tape.tables().blobs {
        let nodes = blob_preorder(set);
        let r = BlobRef {
            key: std::sync::Arc::as_ptr(set) as usize,
            node_f: out.floats.len() as u32,
            node_u: out.ints.len() as u32,
            skel_f: (out.floats.len() + 2 * nodes.len()) as u32,
            order_u: (out.ints.len() + 3 * nodes.len()) as u32,
            skeletons: set.skeletons.len() as u32,
            nodes: nodes.len() as u32,
            falloff: match set.falloff {
                sdfray_shape::Falloff::Cubic => 0,
                sdfray_shape::Falloff::Quartic => 1,
                sdfray_shape::Falloff::Cauchy => 2,
            },
            threshold: set.threshold,
        };
        for (i, skip) in nodes {
            let n = &set.nodes[i];
            let (lo, hi) = (n.bounds.min, n.bounds.max);
            out.floats.push([lo.x, lo.y, lo.z, 0.0]);
            out.floats.push([hi.x, hi.y, hi.z, 0.0]);
            let start = if n.count > 0 { n.start } else { 0 };
            out.ints.extend([start, n.count, skip]);
        }
        for k in &set.skeletons {
            out.floats.push([k.a.x, k.a.y, k.a.z, k.radius]);
            out.floats.push([k.b.x, k.b.y, k.b.z, k.energy]);
        }
        out.ints.extend(&set.order);
        out.sets.push(r);
    }
    if out.floats.is_empty() {
        out.floats.push([0.0; 4]);
    }
    if out.ints.is_empty() {
        out.ints.push(0);
    }
    out
}

/// The soft-object code (`blobs.wgsl`: its buffers at bindings 3 and 4 of
/// group 0 and `sdf_blobs`), to put after [`prelude`] when [`has_blobs`].
#[must_use]
pub fn blobs_prelude() -> &'static str {
    include_str!("blobs.wgsl")
}

thread_local! {
    /// The blob sets of the tape being lowered.
    static BLOB_SETS: RefCell<Vec<BlobRef>> = const { RefCell::new(Vec::new()) };
}

/// The set's place in the buffers, as the arguments that follow the point in
/// `sdf_blobs` and `di_blobs`: `None` for a set not registered.
fn blob_ref(set: &BlobSet) -> Option<BlobRef> {
    let key = set as *const BlobSet as usize;
    BLOB_SETS.with(|b| b.borrow().iter().find(|r| r.key == key).copied())
}

impl BlobRef {
    /// `node_f, node_u, skel_f, order_u, skeletons, nodes, kind`.
    fn walk_args(&self) -> String {
        format!(
            "{}u, {}u, {}u, {}u, {}u, {}u, {}u",
            self.node_f,
            self.node_u,
            self.skel_f,
            self.order_u,
            self.skeletons,
            self.nodes,
            self.falloff
        )
    }
}

/// The call of `sdf_blobs` for `set` at `(x, y, z)`: a `vec4` of the
/// gradient and the value.
fn blob_call(set: &BlobSet, x: Sym, y: Sym, z: Sym) -> Sym {
    let Some(r) = blob_ref(set) else {
        // `field_functions` registers every set of the tape first.
        return emit(Ty::Vec4, "vec4<f32>(sdf_nan())");
    };
    emit(
        Ty::Vec4,
        &format!(
            "sdf_blobs(vec3<f32>({}, {}, {}), {}, {})",
            x.code(),
            y.code(),
            z.code(),
            r.walk_args(),
            literal(r.threshold)
        ),
    )
}

/// Whether the lowering handles `op` (everything but the ops over side tables).
#[must_use]
pub fn supported(op: Op) -> bool {
    !op.uses_table()
}

/// The code being written: one builder per thread, taken by [`with_builder`].
struct Builder {
    lang: Lang,
    code: String,
    next: u32,
    indent: &'static str,
}

thread_local! {
    static BUILDER: RefCell<Option<Builder>> = const { RefCell::new(None) };
}

/// Runs `f` with a fresh builder for `lang` and returns what it wrote.
fn with_builder<R>(lang: Lang, f: impl FnOnce() -> R) -> (R, String) {
    BUILDER.with(|b| {
        *b.borrow_mut() = Some(Builder {
            lang,
            code: String::new(),
            next: 0,
            indent: "    ",
        })
    });
    let r = f();
    let code = BUILDER.with(|b| b.borrow_mut().take().map(|b| b.code).unwrap_or_default());
    (r, code)
}

fn lang() -> Lang {
    BUILDER.with(|b| b.borrow().as_ref().map_or(Lang::Wgsl, |b| b.lang))
}

/// The type of a value in the shader.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Ty {
    F32,
    Vec3,
    Vec4,
}

/// Declares a new value `vN = expr` of type `ty`.
fn emit(ty: Ty, expr: &str) -> Sym {
    BUILDER.with(|b| {
        let mut b = b.borrow_mut();
        let b = b.as_mut().expect("lowering outside with_builder");
        let n = b.next;
        b.next += 1;
        let decl = match (b.lang, ty) {
            (Lang::Wgsl, _) => "let",
            (Lang::Glsl, Ty::F32) => "float",
            (Lang::Glsl, Ty::Vec3) => "vec3",
            (Lang::Glsl, Ty::Vec4) => "vec4",
        };
        let _ = writeln!(b.code, "{}{decl} v{n} = {expr};", b.indent);
        Sym::Var(n)
    })
}

/// A value in the shader: a named `let`, a literal, or the zero vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sym {
    Var(u32),
    Lit(f32),
    ZeroVec,
}

fn literal(v: f32) -> String {
    float_literal(lang(), v)
}

/// A float literal of `lang` that reads back as `v` exactly (`1.5f` in
/// WGSL; non-finite values by the [`prelude`]'s helper functions).
#[must_use]
pub fn float_literal(lang: Lang, v: f32) -> String {
    let wgsl = lang == Lang::Wgsl;
    if v.is_nan() {
        return "sdf_nan()".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "sdf_inf()" } else { "(-sdf_inf())" }.into();
    }
    let mut s = format!("{v:?}");
    if !s.contains(['.', 'e']) {
        s.push_str(".0");
    }
    if s.contains('e') && !s.contains('.') {
        // `1e-7` → `1.0e-7` (GLSL needs the point or an exponent; both are fine).
        let (m, e) = s.split_once('e').unwrap_or((&s, ""));
        s = format!("{m}.0e{e}");
    }
    if wgsl {
        s.push('f');
    }
    if v.is_sign_negative() {
        format!("({s})")
    } else {
        s
    }
}

impl Sym {
    fn code(self) -> String {
        match self {
            Sym::Var(n) => format!("v{n}"),
            Sym::Lit(v) => literal(v),
            Sym::ZeroVec => match lang() {
                Lang::Wgsl => "vec3<f32>(0.0)".into(),
                Lang::Glsl => "vec3(0.0)".into(),
            },
        }
    }
}

fn f(expr: String) -> Sym {
    emit(Ty::F32, &expr)
}
fn v3(expr: String) -> Sym {
    emit(Ty::Vec3, &expr)
}
fn call1(name: &str, a: Sym) -> Sym {
    f(format!("{name}({})", a.code()))
}
fn bin(op: &str, a: Sym, b: Sym) -> Sym {
    f(format!("{} {op} {}", a.code(), b.code()))
}
/// `cond ? then : otherwise` over values of type `ty`.
fn select(ty: Ty, cond: &str, then: Sym, otherwise: Sym) -> Sym {
    let expr = match lang() {
        Lang::Wgsl => format!("select({}, {}, {cond})", otherwise.code(), then.code()),
        Lang::Glsl => format!("(({cond}) ? {} : {})", then.code(), otherwise.code()),
    };
    emit(ty, &expr)
}
fn cmp(a: Sym, op: &str, b: Sym) -> String {
    format!("{} {op} {}", a.code(), b.code())
}
/// 1 where `cond`, else 0.
fn indicator(cond: &str) -> Sym {
    select(Ty::F32, cond, Sym::Lit(1.0), Sym::Lit(0.0))
}

impl Add for Sym {
    type Output = Sym;
    fn add(self, o: Sym) -> Sym {
        bin("+", self, o)
    }
}
impl Sub for Sym {
    type Output = Sym;
    fn sub(self, o: Sym) -> Sym {
        bin("-", self, o)
    }
}
impl Mul for Sym {
    type Output = Sym;
    fn mul(self, o: Sym) -> Sym {
        bin("*", self, o)
    }
}
impl Div for Sym {
    type Output = Sym;
    fn div(self, o: Sym) -> Sym {
        bin("/", self, o)
    }
}
impl Neg for Sym {
    type Output = Sym;
    fn neg(self) -> Sym {
        f(format!("-{}", self.code()))
    }
}

/// The repeated coordinate, as [`Real::repeat`]'s default but without the
/// clamp when the count is infinite (shader languages have no infinity
/// literal, and the clamp does nothing to finite values then).
fn repeat<T: Real>(a: T, period: f32, inv: f32, count: f32) -> T {
    let cell = (a * T::konst(inv) + T::konst(0.5)).floor();
    let cell = if count.is_finite() {
        cell.clamp(T::konst(-count), T::konst(count))
    } else {
        cell
    };
    a - cell * T::konst(period)
}

impl Real for Sym {
    fn konst(v: f32) -> Self {
        Sym::Lit(v)
    }
    fn abs(self) -> Self {
        call1("abs", self)
    }
    fn sqrt(self) -> Self {
        call1("sqrt", self)
    }
    // As the CPU's `a < b ? a : b`: the second argument where either is NaN.
    fn min(self, o: Self) -> Self {
        select(Ty::F32, &cmp(self, "<", o), self, o)
    }
    fn max(self, o: Self) -> Self {
        select(Ty::F32, &cmp(self, ">", o), self, o)
    }
    fn exp(self) -> Self {
        call1("exp", self)
    }
    fn ln(self) -> Self {
        call1("log", self)
    }
    fn sin(self) -> Self {
        call1("sin", self)
    }
    fn cos(self) -> Self {
        call1("cos", self)
    }
    fn tan(self) -> Self {
        call1("tan", self)
    }
    fn asin(self) -> Self {
        call1("asin", self)
    }
    fn acos(self) -> Self {
        call1("acos", self)
    }
    fn atan(self) -> Self {
        call1("atan", self)
    }
    fn floor(self) -> Self {
        call1("floor", self)
    }
    fn atan2(self, x: Self) -> Self {
        // WGSL `atan2(y, x)`, GLSL `atan(y, x)`.
        let name = match lang() {
            Lang::Wgsl => "atan2",
            Lang::Glsl => "atan",
        };
        f(format!("{name}({}, {})", self.code(), x.code()))
    }
    fn pow(self, e: Self) -> Self {
        f(format!("sdf_pow({}, {})", self.code(), e.code()))
    }
    fn lt(self, o: Self) -> Self {
        indicator(&cmp(self, "<", o))
    }
    fn le(self, o: Self) -> Self {
        indicator(&cmp(self, "<=", o))
    }
    fn eq_(self, o: Self) -> Self {
        indicator(&cmp(self, "==", o))
    }
    fn not(self) -> Self {
        indicator(&cmp(self, "==", Sym::Lit(0.0)))
    }
    fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        select(Ty::F32, &cmp(a, "<", b), then, otherwise)
    }
    fn blobs(set: &BlobSet, x: Self, y: Self, z: Self) -> Self {
        let r = blob_call(set, x, y, z);
        f(format!("{}.w", r.code()))
    }
    fn grid(_: &dyn GridField, _: Self, _: Self, _: Self) -> Self {
        Sym::Lit(f32::NAN)
    }
    fn repeat(self, period: f32, inv: f32, count: f32) -> Self {
        repeat(self, period, inv, count)
    }
    fn modulo(self, m: Self) -> Self {
        self - m * (self / m).floor()
    }
}

/// A value and its gradient in the shader (a scalar and a `vec3`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualSym {
    pub v: Sym,
    pub g: Sym,
}

impl DualSym {
    fn new(v: Sym, g: Sym) -> DualSym {
        DualSym { v, g }
    }
    /// `g · dv` (the zero vector stays symbolic, so constants cost nothing).
    fn scale(g: Sym, dv: Sym) -> Sym {
        if g == Sym::ZeroVec {
            Sym::ZeroVec
        } else {
            v3(format!("{} * {}", g.code(), dv.code()))
        }
    }
    fn chain(self, v: Sym, dv: Sym) -> DualSym {
        DualSym::new(v, DualSym::scale(self.g, dv))
    }
    fn vadd(a: Sym, b: Sym, op: &str) -> Sym {
        match (a, b, op) {
            (Sym::ZeroVec, Sym::ZeroVec, _) => Sym::ZeroVec,
            (g, Sym::ZeroVec, _) => g,
            (Sym::ZeroVec, g, "+") => g,
            (Sym::ZeroVec, g, _) => v3(format!("-{}", g.code())),
            (a, b, op) => v3(format!("{} {op} {}", a.code(), b.code())),
        }
    }
    fn vselect(cond: &str, then: Sym, otherwise: Sym) -> Sym {
        if then == Sym::ZeroVec && otherwise == Sym::ZeroVec {
            Sym::ZeroVec
        } else {
            select(Ty::Vec3, cond, then, otherwise)
        }
    }
    /// `cond ? then : otherwise` for both parts.
    fn pick(cond: &str, then: DualSym, otherwise: DualSym) -> DualSym {
        DualSym::new(
            select(Ty::F32, cond, then.v, otherwise.v),
            DualSym::vselect(cond, then.g, otherwise.g),
        )
    }
}

impl Add for DualSym {
    type Output = DualSym;
    fn add(self, o: DualSym) -> DualSym {
        DualSym::new(self.v + o.v, DualSym::vadd(self.g, o.g, "+"))
    }
}
impl Sub for DualSym {
    type Output = DualSym;
    fn sub(self, o: DualSym) -> DualSym {
        DualSym::new(self.v - o.v, DualSym::vadd(self.g, o.g, "-"))
    }
}
impl Mul for DualSym {
    type Output = DualSym;
    fn mul(self, o: DualSym) -> DualSym {
        let g = DualSym::vadd(
            DualSym::scale(self.g, o.v),
            DualSym::scale(o.g, self.v),
            "+",
        );
        DualSym::new(self.v * o.v, g)
    }
}
impl Div for DualSym {
    type Output = DualSym;
    fn div(self, o: DualSym) -> DualSym {
        let v = self.v / o.v;
        let num = DualSym::vadd(self.g, DualSym::scale(o.g, v), "-");
        let g = if num == Sym::ZeroVec {
            Sym::ZeroVec
        } else {
            v3(format!("{} / {}", num.code(), o.v.code()))
        };
        DualSym::new(v, g)
    }
}
impl Neg for DualSym {
    type Output = DualSym;
    fn neg(self) -> DualSym {
        DualSym::new(-self.v, DualSym::vadd(Sym::ZeroVec, self.g, "-"))
    }
}

/// The rules of `sdfray_eval::Dual`, written as shader code.
impl Real for DualSym {
    fn konst(v: f32) -> Self {
        DualSym::new(Sym::Lit(v), Sym::ZeroVec)
    }
    fn abs(self) -> Self {
        let c = cmp(self.v, "<", Sym::Lit(0.0));
        DualSym::pick(&c, -self, self)
    }
    fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        let dv = select(
            Ty::F32,
            &cmp(r, ">", Sym::Lit(0.0)),
            Sym::Lit(0.5) / r,
            Sym::Lit(0.0),
        );
        self.chain(r, dv)
    }
    // Ties take the first argument (see `sdfray_eval::Dual::min`).
    fn min(self, o: Self) -> Self {
        DualSym::pick(&cmp(self.v, "<=", o.v), self, o)
    }
    fn max(self, o: Self) -> Self {
        DualSym::pick(&cmp(self.v, ">=", o.v), self, o)
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e)
    }
    fn ln(self) -> Self {
        let d = Sym::Lit(1.0) / self.v;
        self.chain(self.v.ln(), d)
    }
    fn sin(self) -> Self {
        let d = self.v.cos();
        self.chain(self.v.sin(), d)
    }
    fn cos(self) -> Self {
        let d = -self.v.sin();
        self.chain(self.v.cos(), d)
    }
    fn tan(self) -> Self {
        let t = self.v.tan();
        let d = Sym::Lit(1.0) + t * t;
        self.chain(t, d)
    }
    fn asin(self) -> Self {
        let d = Sym::Lit(1.0) / (Sym::Lit(1.0) - self.v * self.v).sqrt();
        self.chain(self.v.asin(), d)
    }
    fn acos(self) -> Self {
        let d = Sym::Lit(-1.0) / (Sym::Lit(1.0) - self.v * self.v).sqrt();
        self.chain(self.v.acos(), d)
    }
    fn atan(self) -> Self {
        let d = Sym::Lit(1.0) / (Sym::Lit(1.0) + self.v * self.v);
        self.chain(self.v.atan(), d)
    }
    fn floor(self) -> Self {
        DualSym::new(self.v.floor(), Sym::ZeroVec)
    }
    fn atan2(self, x: Self) -> Self {
        let y = self;
        let r2 = x.v * x.v + y.v * y.v;
        let num = DualSym::vadd(DualSym::scale(y.g, x.v), DualSym::scale(x.g, y.v), "-");
        let g = if num == Sym::ZeroVec {
            Sym::ZeroVec
        } else {
            let q = v3(format!("{} / {}", num.code(), r2.code()));
            DualSym::vselect(&cmp(r2, ">", Sym::Lit(0.0)), q, Sym::ZeroVec)
        };
        DualSym::new(y.v.atan2(x.v), g)
    }
    fn pow(self, e: Self) -> Self {
        let v = self.v.pow(e.v);
        // d/dx x^e = e·x^(e−1), 0 at x = 0 unless e = 1.
        let slope = DualSym::scale(self.g, e.v * self.v.pow(e.v - Sym::Lit(1.0)));
        let at_zero = DualSym::vselect(&cmp(e.v, "==", Sym::Lit(1.0)), self.g, Sym::ZeroVec);
        let mut g = DualSym::vselect(&cmp(self.v, "!=", Sym::Lit(0.0)), slope, at_zero);
        if e.g != Sym::ZeroVec {
            let de = DualSym::scale(e.g, v * self.v.ln());
            let de = DualSym::vselect(&cmp(self.v, ">", Sym::Lit(0.0)), de, Sym::ZeroVec);
            g = DualSym::vadd(g, de, "+");
        }
        DualSym::new(v, g)
    }
    fn lt(self, o: Self) -> Self {
        DualSym::new(self.v.lt(o.v), Sym::ZeroVec)
    }
    fn le(self, o: Self) -> Self {
        DualSym::new(self.v.le(o.v), Sym::ZeroVec)
    }
    fn eq_(self, o: Self) -> Self {
        DualSym::new(self.v.eq_(o.v), Sym::ZeroVec)
    }
    fn not(self) -> Self {
        DualSym::new(Real::not(self.v), Sym::ZeroVec)
    }
    fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        DualSym::pick(&cmp(a.v, "<", b.v), then, otherwise)
    }
    // As `sdfray_eval::Dual`: the set's own gradient, chained through the
    // gradients of its point.
    fn blobs(set: &BlobSet, x: Self, y: Self, z: Self) -> Self {
        let r = blob_call(set, x.v, y.v, z.v).code();
        let mut g = Sym::ZeroVec;
        for (d, c) in [(x.g, "x"), (y.g, "y"), (z.g, "z")] {
            if d != Sym::ZeroVec {
                g = if g == Sym::ZeroVec {
                    v3(format!("{} * {r}.{c}", d.code()))
                } else {
                    v3(format!("{} + {} * {r}.{c}", g.code(), d.code()))
                };
            }
        }
        DualSym::new(f(format!("{r}.w")), g)
    }
    fn grid(_: &dyn GridField, _: Self, _: Self, _: Self) -> Self {
        DualSym::konst(f32::NAN)
    }
    fn repeat(self, period: f32, inv: f32, count: f32) -> Self {
        repeat(self, period, inv, count)
    }
    fn modulo(self, m: Self) -> Self {
        self - m * (self / m).floor()
    }
}

/// A forward-mode interval in the shader (a `DIv` of `interval.wgsl`: a
/// range of the value and one of its derivative along a segment): the
/// number type of `sdfray_eval::DirInterval`, whose rules `interval.wgsl`
/// holds. WGSL only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IvSym {
    Var(u32),
    Lit(f32),
}

impl IvSym {
    fn code(self) -> String {
        match self {
            IvSym::Var(n) => format!("v{n}"),
            IvSym::Lit(v) => format!("di_k({})", literal(v)),
        }
    }
    fn emit(expr: String) -> IvSym {
        match emit(Ty::F32, &expr) {
            Sym::Var(n) => IvSym::Var(n),
            _ => unreachable!("emit names its value"),
        }
    }
    fn call(name: &str, args: &[IvSym]) -> IvSym {
        let args: Vec<String> = args.iter().map(|a| a.code()).collect();
        IvSym::emit(format!("di_{name}({})", args.join(", ")))
    }
}

impl Add for IvSym {
    type Output = IvSym;
    fn add(self, o: IvSym) -> IvSym {
        IvSym::call("add", &[self, o])
    }
}
impl Sub for IvSym {
    type Output = IvSym;
    fn sub(self, o: IvSym) -> IvSym {
        IvSym::call("sub", &[self, o])
    }
}
impl Mul for IvSym {
    type Output = IvSym;
    fn mul(self, o: IvSym) -> IvSym {
        IvSym::call("mul", &[self, o])
    }
}
impl Div for IvSym {
    type Output = IvSym;
    fn div(self, o: IvSym) -> IvSym {
        IvSym::call("div", &[self, o])
    }
}
impl Neg for IvSym {
    type Output = IvSym;
    fn neg(self) -> IvSym {
        IvSym::call("neg", &[self])
    }
}

/// `sdfray_eval::DirInterval`'s methods, each a call of its WGSL twin
/// (`clamp` and `modulo` are `Real`'s defaults there too).
impl Real for IvSym {
    fn konst(v: f32) -> Self {
        IvSym::Lit(v)
    }
    fn abs(self) -> Self {
        IvSym::call("abs", &[self])
    }
    fn sqrt(self) -> Self {
        IvSym::call("sqrt", &[self])
    }
    fn square(self) -> Self {
        IvSym::call("square", &[self])
    }
    fn min(self, o: Self) -> Self {
        IvSym::call("min", &[self, o])
    }
    fn max(self, o: Self) -> Self {
        IvSym::call("max", &[self, o])
    }
    fn exp(self) -> Self {
        IvSym::call("exp", &[self])
    }
    fn ln(self) -> Self {
        IvSym::call("ln", &[self])
    }
    fn sin(self) -> Self {
        IvSym::call("sin", &[self])
    }
    fn cos(self) -> Self {
        IvSym::call("cos", &[self])
    }
    fn tan(self) -> Self {
        IvSym::call("tan", &[self])
    }
    fn asin(self) -> Self {
        IvSym::call("asin", &[self])
    }
    fn acos(self) -> Self {
        IvSym::call("acos", &[self])
    }
    fn atan(self) -> Self {
        IvSym::call("atan", &[self])
    }
    fn floor(self) -> Self {
        IvSym::call("floor", &[self])
    }
    fn atan2(self, x: Self) -> Self {
        IvSym::call("atan2", &[self, x])
    }
    fn pow(self, e: Self) -> Self {
        IvSym::call("pow", &[self, e])
    }
    fn lt(self, o: Self) -> Self {
        IvSym::call("lt", &[self, o])
    }
    fn le(self, o: Self) -> Self {
        IvSym::call("le", &[self, o])
    }
    fn eq_(self, o: Self) -> Self {
        IvSym::call("eq", &[self, o])
    }
    fn not(self) -> Self {
        IvSym::call("not", &[self])
    }
    fn select_lt(a: Self, b: Self, then: Self, otherwise: Self) -> Self {
        IvSym::call("select_lt", &[a, b, then, otherwise])
    }
    fn blobs(set: &BlobSet, x: Self, y: Self, z: Self) -> Self {
        let Some(r) = blob_ref(set) else {
            // `segment_function` registers every set of the tape first.
            return IvSym::emit("DIv(iv_all(), iv_all())".into());
        };
        IvSym::emit(format!(
            "di_blobs({}, {}, {}, {}, {})",
            x.code(),
            y.code(),
            z.code(),
            r.walk_args(),
            literal(r.threshold)
        ))
    }
    fn grid(_: &dyn GridField, _: Self, _: Self, _: Self) -> Self {
        IvSym::Lit(f32::NAN)
    }
    fn repeat(self, period: f32, inv: f32, count: f32) -> Self {
        IvSym::emit(format!(
            "di_repeat({}, {}, {}, {})",
            self.code(),
            literal(period),
            literal(inv),
            literal(count)
        ))
    }
}

/// The interval arithmetic the segment bound runs on (`interval.wgsl`), to
/// put after [`prelude`] (WGSL).
#[must_use]
pub fn interval_prelude() -> &'static str {
    include_str!("interval.wgsl")
}

/// The blob sets' bounds for the segment bound (`blobs_interval.wgsl`), to
/// put after [`interval_prelude`] and [`blobs_prelude`] when [`has_blobs`].
#[must_use]
pub fn blobs_interval_prelude() -> &'static str {
    include_str!("blobs_interval.wgsl")
}

/// `sdf_segment(a, b) -> DIv`: the value range of the field over the box of
/// the segment from `a` to `b`, and a range of its derivative along the
/// segment's unit direction, as `sdfray_eval::IntervalEvaluator::eval_segment`
/// computes them (primitives 1-Lipschitz in their point clamped to the
/// point's speed; blob sets of the world point bounded by the segment's
/// exact distance ranges), after [`prelude`] and [`interval_prelude`] (and
/// [`blobs_prelude`] and [`blobs_interval_prelude`] when [`has_blobs`]).
/// WGSL only; `tape` must pass [`check`].
pub fn segment_function(tape: &Tape) -> Result<String, LowerError> {
    check(tape)?;
    let sets = blob_buffers(tape).sets;
    BLOB_SETS.with(|b| *b.borrow_mut() = sets);
    let (value, code) = with_builder(Lang::Wgsl, || {
        let axis = |i: usize| {
            IvSym::emit(format!(
                "DIv(iv(lo[{i}], hi[{i}], false), iv_point(u[{i}]))"
            ))
        };
        let (x, y, z) = (axis(0), axis(1), axis(2));
        body_with(tape, x, y, z, |ins, v, [a, b, c]| {
            if ins.op.is_unit_lipschitz() {
                IvSym::call("unit", &[v, a, b, c])
            } else if ins.op == Op::Blobs && [a, b, c] == [x, y, z] {
                // A set of the world point: the segment's own distance
                // ranges and direction cosines bound its slope, as
                // `IntervalEvaluator::eval_segment` bounds it.
                match blob_ref(&tape.tables().blobs[ins.imm as usize]) {
                    Some(r) => IvSym::emit(format!(
                        "di_blobs_world({}, a, b, {})",
                        v.code(),
                        r.walk_args()
                    )),
                    None => v,
                }
            } else {
                v
            }
        })
        .code()
    });
    let mut out = String::new();
    let _ = writeln!(
        out,
        "fn sdf_segment(a: vec3<f32>, b: vec3<f32>) -> DIv {{
    let ab = b - a;
    let len = length(ab);
    var u = vec3<f32>(0.0);
    if (len > 0.0 && iv_finite(1.0 / len)) {{
        u = ab * (1.0 / len);
    }}
    let lo = min(a, b);
    let hi = max(a, b);"
    );
    out.push_str(&code);
    let _ = writeln!(
        out,
        "    return {value};
}}"
    );
    Ok(out)
}

/// Runs the tape over symbolic values: the body of a function of `p`.
fn body<T: Real>(tape: &Tape, x: T, y: T, z: T) -> T {
    body_with(tape, x, y, z, |_, v, _| v)
}

/// [`body`], each instruction's value passed through `after(op, value,
/// arguments)` (the segment bound's clamp of unit-Lipschitz primitives).
fn body_with<T: Real>(tape: &Tape, x: T, y: T, z: T, after: impl Fn(&Instr, T, [T; 3]) -> T) -> T {
    let params = tape.params();
    let tables = tape.tables();
    let mut regs: Vec<Option<T>> = vec![None; tape.reg_count()];
    let zero = T::konst(0.0);
    let get = |regs: &[Option<T>], r: u32| regs[r as usize].unwrap_or(zero);
    for ins in tape.instrs() {
        let [ra, rb, rc] = ins.args;
        let v = match ins.op {
            Op::VarX => x,
            Op::VarY => y,
            Op::VarZ => z,
            op => {
                let args = [get(&regs, ra), get(&regs, rb), get(&regs, rc)];
                let v = kernels::apply(op, args[0], args[1], args[2], params, tables, ins.imm);
                after(ins, v, args)
            }
        };
        regs[ins.out as usize] = Some(v);
    }
    get(&regs, tape.output())
}

/// Helper functions the lowered code calls: `pow` with the CPU's meaning for
/// negative bases (WGSL's and GLSL's are undefined there), and the
/// non-finite constants.
#[must_use]
pub fn prelude(lang: Lang) -> &'static str {
    match lang {
        Lang::Wgsl => {
            "fn sdf_inf() -> f32 { return bitcast<f32>(0x7f800000u); }
fn sdf_nan() -> f32 { return bitcast<f32>(0x7fc00000u); }
fn sdf_is_nan(v: f32) -> bool { return (bitcast<u32>(v) & 0x7fffffffu) > 0x7f800000u; }
// powf: x^e for x < 0 only for whole e (sign from its parity), 1 for e = 0.
fn sdf_pow(x: f32, e: f32) -> f32 {
    if (e == 0.0) { return 1.0; }
    let m = pow(abs(x), e);
    if (x >= 0.0) { return m; }
    if (floor(e) != e) { return sdf_nan(); }
    let odd = abs(e) < 16777216.0 && (i32(abs(e)) & 1) == 1;
    return select(m, -m, odd);
}
"
        }
        Lang::Glsl => {
            "float sdf_inf() { return uintBitsToFloat(0x7f800000u); }
float sdf_nan() { return uintBitsToFloat(0x7fc00000u); }
bool sdf_is_nan(float v) { return (floatBitsToUint(v) & 0x7fffffffu) > 0x7f800000u; }
// powf: x^e for x < 0 only for whole e (sign from its parity), 1 for e = 0.
float sdf_pow(float x, float e) {
    if (e == 0.0) { return 1.0; }
    float m = pow(abs(x), e);
    if (x >= 0.0) { return m; }
    if (floor(e) != e) { return sdf_nan(); }
    bool odd = abs(e) < 16777216.0 && (int(abs(e)) & 1) == 1;
    return odd ? -m : m;
}
"
        }
    }
}

/// The field and its gradient as two functions, `sdf_field(p) -> f32` and
/// `sdf_gradient(p) -> vec4` (`xyz` the gradient, `w` the value), after
/// [`prelude`]. `tape` must pass [`check`].
pub fn field_functions(tape: &Tape, lang: Lang) -> Result<String, LowerError> {
    if lang == Lang::Glsl {
        check_without_blobs(tape, "GLSL")?;
    } else {
        check(tape)?;
    }
    let sets = blob_buffers(tape).sets;
    BLOB_SETS.with(|b| *b.borrow_mut() = sets);
    let mut out = String::new();
    let (value, code) = with_builder(lang, || {
        body(
            tape,
            emit(Ty::F32, "p.x"),
            emit(Ty::F32, "p.y"),
            emit(Ty::F32, "p.z"),
        )
        .code()
    });
    match lang {
        Lang::Wgsl => {
            let _ = writeln!(out, "fn sdf_field(p: vec3<f32>) -> f32 {{");
            out.push_str(&code);
            let _ = writeln!(out, "    return {value};\n}}\n");
        }
        Lang::Glsl => {
            let _ = writeln!(out, "float sdf_field(vec3 p) {{");
            out.push_str(&code);
            let _ = writeln!(out, "    return {value};\n}}\n");
        }
    }
    let ((value, grad), code) = with_builder(lang, || {
        let (ex, ey, ez) = match lang {
            Lang::Wgsl => (
                "vec3<f32>(1.0, 0.0, 0.0)",
                "vec3<f32>(0.0, 1.0, 0.0)",
                "vec3<f32>(0.0, 0.0, 1.0)",
            ),
            Lang::Glsl => (
                "vec3(1.0, 0.0, 0.0)",
                "vec3(0.0, 1.0, 0.0)",
                "vec3(0.0, 0.0, 1.0)",
            ),
        };
        let x = DualSym::new(emit(Ty::F32, "p.x"), emit(Ty::Vec3, ex));
        let y = DualSym::new(emit(Ty::F32, "p.y"), emit(Ty::Vec3, ey));
        let z = DualSym::new(emit(Ty::F32, "p.z"), emit(Ty::Vec3, ez));
        let d = body(tape, x, y, z);
        (d.v.code(), d.g.code())
    });
    match lang {
        Lang::Wgsl => {
            let _ = writeln!(out, "fn sdf_gradient(p: vec3<f32>) -> vec4<f32> {{");
            out.push_str(&code);
            let _ = writeln!(out, "    return vec4<f32>({grad}, {value});\n}}");
        }
        Lang::Glsl => {
            let _ = writeln!(out, "vec4 sdf_gradient(vec3 p) {{");
            out.push_str(&code);
            let _ = writeln!(out, "    return vec4({grad}, {value});\n}}");
        }
    }
    Ok(out)
}

/// The lowering of one opcode alone, over arguments `a`, `b`, `c` and the
/// parameters `params` (for tests and listings).
pub fn lower_op(op: Op, params: &[f32], lang: Lang) -> Result<String, LowerError> {
    if !supported(op) {
        return Err(LowerError::Unsupported {
            op: op.name(),
            index: 0,
        });
    }
    let tables = sdfray_tape::Tables::default();
    let (v, code) = with_builder(lang, || {
        let (a, b, c) = (emit(Ty::F32, "a"), emit(Ty::F32, "b"), emit(Ty::F32, "c"));
        kernels::apply(op, a, b, c, params, &tables, 0).code()
    });
    Ok(format!("{code}    return {v};\n"))
}
