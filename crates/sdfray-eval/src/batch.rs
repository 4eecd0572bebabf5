//! Structure-of-arrays batch evaluation: each instruction runs over a chunk of
//! [`CHUNK`] points before the next, so dispatch is paid once per chunk and the
//! lane loops vectorize (8 lanes of f32 with AVX2). The AVX2+FMA build of the
//! loop is picked at run time; the portable build is the fallback and is tested
//! on every machine. Both run the same kernels as the scalar evaluator in the
//! same order (no fused multiply-adds are introduced), so results are bit-exact.
//!
//! The tape is rewritten once, when the evaluator is made, into a plan of
//! steps over *slots*: scratch registers, constant chunks filled once, the
//! caller's input slices and the caller's output slice. Input and constant
//! instructions disappear (their readers read the caller's `xs`/`ys`/`zs` or the
//! constant directly), and the instruction computing the result writes straight
//! into `out`; only a partial last chunk is copied. Registers are assigned
//! afresh so that no step writes one of its own arguments: every lane loop is a
//! plain element-wise loop over distinct chunks, which LLVM vectorizes for the
//! backend's vector width (runs over the SSE2 and AVX2 builds were checked with
//! `objdump`). Register storage is cache-line aligned.

use sdfray_tape::{kernels, trig, Op, Real, Tables, Tape};

/// Points per chunk (32 AVX2 vectors of 8 lanes). With the registers of a
/// typical tape (about a hundred chunks for `colonnade.vm`, constants
/// included) the working set stays in L1/L2 while dispatch is paid once per
/// 256 points.
pub const CHUNK: usize = 256;

/// A partial chunk is run over a multiple of this many lanes (one AVX2 vector).
const W: usize = 8;

/// Which build of the lane loops runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Backend {
    /// x86-64 AVX2 + FMA, chosen at run time when the CPU has them.
    Avx2,
    /// Plain Rust (SSE2 on x86-64): the fallback.
    Portable,
}

impl Backend {
    /// The fastest backend this CPU supports.
    #[must_use]
    pub fn detect() -> Backend {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return Backend::Avx2;
            }
        }
        Backend::Portable
    }

    /// Whether this CPU can run the backend.
    #[must_use]
    pub fn available(self) -> bool {
        match self {
            Backend::Portable => true,
            Backend::Avx2 => Backend::detect() == Backend::Avx2,
        }
    }
}

/// One register's lanes, as the lane loops see them.
type Chunk = [f32; CHUNK];

/// Storage of one register: cache-line aligned, so vector loads never split lines.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Block(Chunk);

/// Most parameters one instruction reads (capsule).
const MAX_PARAMS: usize = 8;

/// One instruction of the plan: `slot[out] = op(slot[args])`.
#[derive(Debug, Clone, Copy)]
struct Step {
    op: Op,
    out: u32,
    args: [u32; 3],
    /// The instruction's parameters, zero-padded (none for table ops).
    p: [f32; MAX_PARAMS],
    /// For [`Op::Blobs`] and [`Op::Grid`], the index into the tape's tables.
    imm: u32,
}

/// A slot's address for the current chunk. Only meaningful inside `eval`, which
/// rewrites every entry before any is read.
#[derive(Debug, Clone, Copy)]
struct SlotPtr(*mut f32);

// SAFETY: a `SlotPtr` is scratch: it is written at the start of every `eval`
// (which holds `&mut self`) before it is read, and never read outside it, so
// moving or sharing the evaluator never lets a stale pointer be dereferenced.
unsafe impl Send for SlotPtr {}
// SAFETY: as above; `&BatchEvaluator` gives no access to the pointers.
unsafe impl Sync for SlotPtr {}

/// Evaluates `f` over many points at once.
#[derive(Debug, Clone)]
pub struct BatchEvaluator {
    tape: Tape,
    steps: Vec<Step>,
    /// Scratch registers, then constant chunks (filled once).
    buf: Vec<Block>,
    /// Where the result is read when no step writes `out` (a tape whose output
    /// is an input or a constant).
    result: u32,
    /// Addresses of every slot: `buf`'s chunks, then x, y, z, out.
    slots: Vec<SlotPtr>,
    /// Padded copies for a partial last chunk: x, y, z, out.
    tail: Vec<Block>,
    backend: Backend,
}

impl BatchEvaluator {
    /// An evaluator with the fastest backend of this CPU.
    #[must_use]
    pub fn new(tape: &Tape) -> Self {
        Self::with_backend(tape, Backend::detect()).expect("detected backend is available")
    }

    /// An evaluator with a chosen backend; `None` when the CPU lacks it.
    #[must_use]
    pub fn with_backend(tape: &Tape, backend: Backend) -> Option<Self> {
        if !backend.available() {
            return None;
        }
        let (steps, buf, result) = plan(tape);
        let nslots = buf.len() + 4;
        Some(Self {
            tape: tape.clone(),
            steps,
            buf,
            result,
            slots: vec![SlotPtr(std::ptr::null_mut()); nslots],
            tail: vec![Block([0.0; CHUNK]); 4],
            backend,
        })
    }

    #[must_use]
    pub fn backend(&self) -> Backend {
        self.backend
    }

    /// Writes `f(xs[i], ys[i], zs[i])` to `out[i]`. All slices must have one length.
    ///
    /// # Panics
    /// When the slice lengths differ (a programming error).
    pub fn eval(&mut self, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
        assert!(
            xs.len() == ys.len() && ys.len() == zs.len() && zs.len() == out.len(),
            "BatchEvaluator::eval: slices of different lengths"
        );
        match self.backend {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Avx2` is only constructed when the CPU reports AVX2 and FMA.
            Backend::Avx2 => unsafe { eval_avx2(self, xs, ys, zs, out) },
            _ => eval_body(self, xs, ys, zs, out),
        }
    }
}

/// Where a value of the plan lives before registers are assigned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Src {
    /// The value of step `i`.
    Step(u32),
    /// Input 0, 1, 2 (x, y, z).
    Input(u32),
    /// Constant `k` of the constant pool.
    Const(u32),
}

/// Rewrites the tape into steps over slots (see the module documentation).
/// Returns the steps, the buffer (registers then constants, constants filled)
/// and the slot holding the result when no step writes `out`.
///
/// Registers are assigned afresh so that no step's output is one of its own
/// arguments: the lane loops then read and write distinct chunks, which lets
/// them vectorize without run-time overlap checks.
fn plan(tape: &Tape) -> (Vec<Step>, Vec<Block>, u32) {
    let params = tape.params();
    let instrs = tape.instrs();
    // 1. Rename: each tape register holds a `Src` at each point of the program.
    let mut consts: Vec<f32> = Vec::new();
    let mut bind: Vec<Src> = vec![Src::Input(0); tape.reg_count()];
    let mut ops: Vec<(Op, [Src; 3], u32)> = Vec::new();
    for ins in instrs {
        let mut args = [Src::Input(0); 3];
        for (k, &a) in ins.args[..ins.op.arity()].iter().enumerate() {
            args[k] = bind[a as usize];
        }
        bind[ins.out as usize] = match ins.op {
            Op::VarX => Src::Input(0),
            Op::VarY => Src::Input(1),
            Op::VarZ => Src::Input(2),
            Op::Const => {
                let v = params[ins.imm as usize];
                let k = match consts.iter().position(|c| c.to_bits() == v.to_bits()) {
                    Some(k) => k,
                    None => {
                        consts.push(v);
                        consts.len() - 1
                    }
                };
                Src::Const(k as u32)
            }
            op => {
                ops.push((op, args, ins.imm));
                Src::Step(ops.len() as u32 - 1)
            }
        };
    }
    let result = bind[tape.output() as usize];
    // 2. Last reader of each step's value.
    let mut last_use = vec![0usize; ops.len()];
    for (i, (op, args, _)) in ops.iter().enumerate() {
        for a in &args[..op.arity()] {
            if let Src::Step(j) = *a {
                last_use[j as usize] = i;
            }
        }
    }
    // 3. Registers: an output is assigned before the arguments it ends are freed.
    let mut reg_of = vec![u32::MAX; ops.len()];
    let mut free: Vec<u32> = Vec::new();
    let mut nregs = 0u32;
    const OUT: u32 = u32::MAX;
    for (i, (op, args, _)) in ops.iter().enumerate() {
        reg_of[i] = if result == Src::Step(i as u32) {
            OUT
        } else {
            free.pop().unwrap_or_else(|| {
                nregs += 1;
                nregs - 1
            })
        };
        for a in &args[..op.arity()] {
            if let Src::Step(j) = *a {
                let r = reg_of[j as usize];
                if last_use[j as usize] == i && r != OUT && !free.contains(&r) {
                    free.push(r);
                }
            }
        }
    }
    // 4. Slots: registers, constants, then x, y, z, out.
    let nbuf = nregs + consts.len() as u32;
    let slot = |s: Src| match s {
        Src::Step(j) => match reg_of[j as usize] {
            OUT => nbuf + 3,
            r => r,
        },
        Src::Input(k) => nbuf + k,
        Src::Const(k) => nregs + k,
    };
    let steps = ops
        .iter()
        .enumerate()
        .map(|(i, &(op, args, imm))| {
            let mut p = [0.0; MAX_PARAMS];
            if !op.uses_table() {
                let count = op.param_count();
                let at = imm as usize;
                p[..count].copy_from_slice(&params[at..at + count]);
            }
            Step {
                op,
                out: slot(Src::Step(i as u32)),
                args: args.map(slot),
                p,
                imm,
            }
        })
        .collect();
    let mut buf = vec![Block([0.0; CHUNK]); nbuf as usize];
    for (k, &c) in consts.iter().enumerate() {
        buf[nregs as usize + k] = Block([c; CHUNK]);
    }
    (steps, buf, slot(result))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn eval_avx2(e: &mut BatchEvaluator, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
    eval_body(e, xs, ys, zs, out);
}

#[inline(always)]
fn eval_body(e: &mut BatchEvaluator, xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
    let nbuf = e.buf.len();
    for (slot, chunk) in e.slots.iter_mut().zip(e.buf.iter_mut()) {
        *slot = SlotPtr(chunk.0.as_mut_ptr());
    }
    let io = nbuf;
    let out_slot = nbuf + 3;
    let result = e.result as usize;
    let n = xs.len();
    let mut start = 0;
    while start < n {
        let len = CHUNK.min(n - start);
        if len == CHUNK {
            // Reads of x, y, z go to the caller's slices, which no step writes.
            e.slots[io] = SlotPtr(xs[start..].as_ptr().cast_mut());
            e.slots[io + 1] = SlotPtr(ys[start..].as_ptr().cast_mut());
            e.slots[io + 2] = SlotPtr(zs[start..].as_ptr().cast_mut());
            e.slots[out_slot] = SlotPtr(out[start..].as_mut_ptr());
            // SAFETY: every slot points at CHUNK valid f32s for this chunk
            // (buffer chunks or full chunks of the caller's slices); `plan`
            // never makes a step write an input or a constant slot, nor one of
            // its own arguments; `out` is not otherwise used while the steps run.
            unsafe { run_chunk(CHUNK, &e.steps, &e.slots, e.tape.tables()) };
            if result != out_slot {
                // SAFETY: `result` is a buffer chunk or an input slice's chunk,
                // CHUNK f32s that do not overlap `out`.
                let src = unsafe { std::slice::from_raw_parts(e.slots[result].0, CHUNK) };
                out[start..start + CHUNK].copy_from_slice(src);
            }
        } else {
            // A partial chunk: padded copies, run over whole vectors only.
            let lanes = len.div_ceil(W) * W;
            let [tx, ty, tz, to] = &mut e.tail[..] else {
                unreachable!("four tail chunks")
            };
            for (t, s) in [(&mut *tx, xs), (&mut *ty, ys), (&mut *tz, zs)] {
                t.0[..len].copy_from_slice(&s[start..start + len]);
                t.0[len..lanes].fill(0.0);
            }
            e.slots[io] = SlotPtr(tx.0.as_mut_ptr());
            e.slots[io + 1] = SlotPtr(ty.0.as_mut_ptr());
            e.slots[io + 2] = SlotPtr(tz.0.as_mut_ptr());
            e.slots[out_slot] = SlotPtr(to.0.as_mut_ptr());
            // SAFETY: as above, with the tail copies in place of the caller's
            // slices.
            unsafe { run_chunk(lanes, &e.steps, &e.slots, e.tape.tables()) };
            // SAFETY: the slot is a buffer chunk or a tail copy of CHUNK f32s.
            let src = unsafe { std::slice::from_raw_parts(e.slots[result].0, len) };
            out[start..start + len].copy_from_slice(src);
        }
        start += len;
    }
}

/// `o[i] = f(a[i])` for `i < n` (`n ≤ CHUNK`).
#[inline(always)]
fn map1(n: usize, o: &mut Chunk, a: &Chunk, f: impl Fn(f32) -> f32) {
    for (o, &a) in o[..n].iter_mut().zip(&a[..n]) {
        *o = f(a);
    }
}

/// `trig::sin`/`cos` over lanes: the branch-free fast path for all lanes (it
/// vectorizes), then the library function for the rare lanes beyond its range.
#[inline(always)]
fn trig_lanes(
    n: usize,
    o: &mut Chunk,
    a: &Chunk,
    fast: impl Fn(f32) -> f32,
    slow: impl Fn(f32) -> f32,
) {
    map1(n, o, a, fast);
    for (o, &a) in o[..n].iter_mut().zip(&a[..n]) {
        // Beyond the limit, or NaN: where `trig::sin`/`cos` call the library.
        if a.is_nan() || a.abs() > trig::TRIG_REDUCTION_LIMIT {
            *o = slow(a);
        }
    }
}

/// `o[i] = f(a[i], b[i])` for `i < n`.
#[inline(always)]
fn map2(n: usize, o: &mut Chunk, a: &Chunk, b: &Chunk, f: impl Fn(f32, f32) -> f32) {
    for ((o, &a), &b) in o[..n].iter_mut().zip(&a[..n]).zip(&b[..n]) {
        *o = f(a, b);
    }
}

/// `o[i] = f(a[i], b[i], c[i])` for `i < n`.
#[inline(always)]
fn map3(
    n: usize,
    o: &mut Chunk,
    a: &Chunk,
    b: &Chunk,
    c: &Chunk,
    f: impl Fn(f32, f32, f32) -> f32,
) {
    for (((o, &a), &b), &c) in o[..n].iter_mut().zip(&a[..n]).zip(&b[..n]).zip(&c[..n]) {
        *o = f(a, b, c);
    }
}

/// `o[i] = kernel(a[i], b[i], c[i], p)` for `i < n`: the fused primitives.
///
/// The kernel is a function item (not a closure around one) so that its
/// `#[inline(always)]` holds inside the lane loop, which then vectorizes; the
/// parameters are a fixed-size array, so the kernel's indexing needs no checks.
#[inline(always)]
fn prim(
    n: usize,
    o: &mut Chunk,
    a: &Chunk,
    b: &Chunk,
    c: &Chunk,
    p: &[f32; MAX_PARAMS],
    kernel: impl Fn(f32, f32, f32, &[f32]) -> f32,
) {
    for (((o, &a), &b), &c) in o[..n].iter_mut().zip(&a[..n]).zip(&b[..n]).zip(&c[..n]) {
        *o = kernel(a, b, c, p);
    }
}

/// Runs every step over the first `n` lanes (`n ≤ CHUNK`) of one chunk.
///
/// # Safety
/// Every slot points at `CHUNK` f32s that nothing else accesses during the
/// call; no step's output slot is one of its argument slots or an input slot
/// (as `plan` builds them).
#[inline(always)]
unsafe fn run_chunk(n: usize, steps: &[Step], slots: &[SlotPtr], tables: &Tables) {
    for s in steps {
        // SAFETY: the caller's contract: every slot holds CHUNK f32s, and a
        // step's output slot is none of its argument slots (see `plan`).
        let (o, a, b, c) = unsafe {
            (
                &mut *slots[s.out as usize].0.cast::<Chunk>(),
                &*slots[s.args[0] as usize].0.cast_const().cast::<Chunk>(),
                &*slots[s.args[1] as usize].0.cast_const().cast::<Chunk>(),
                &*slots[s.args[2] as usize].0.cast_const().cast::<Chunk>(),
            )
        };
        // A local copy: the compiler need not reload parameters after each store.
        let p = s.p;
        match s.op {
            // Inputs and constants are slots, not steps.
            Op::VarX | Op::VarY | Op::VarZ | Op::Const => unreachable!("planned away"),
            Op::Neg => map1(n, o, a, |a| -a),
            Op::Abs => map1(n, o, a, Real::abs),
            Op::Sqrt => map1(n, o, a, Real::sqrt),
            Op::Square => map1(n, o, a, Real::square),
            Op::Exp => map1(n, o, a, Real::exp),
            Op::Ln => map1(n, o, a, Real::ln),
            Op::Sin => trig_lanes(n, o, a, trig::sin_in_range, f32::sin),
            Op::Cos => trig_lanes(n, o, a, trig::cos_in_range, f32::cos),
            Op::Tan => map1(n, o, a, Real::tan),
            Op::Asin => map1(n, o, a, Real::asin),
            Op::Acos => map1(n, o, a, Real::acos),
            Op::Atan => map1(n, o, a, Real::atan),
            Op::Floor => map1(n, o, a, Real::floor),
            Op::Not => map1(n, o, a, Real::not),
            Op::Add => map2(n, o, a, b, |a, b| a + b),
            Op::Sub => map2(n, o, a, b, |a, b| a - b),
            Op::Mul => map2(n, o, a, b, |a, b| a * b),
            Op::Div => map2(n, o, a, b, |a, b| a / b),
            Op::Min => map2(n, o, a, b, Real::min),
            Op::Max => map2(n, o, a, b, Real::max),
            Op::Pow => map2(n, o, a, b, Real::pow),
            Op::Atan2 => map2(n, o, a, b, Real::atan2),
            Op::Mod => map2(n, o, a, b, Real::modulo),
            Op::Lt => map2(n, o, a, b, Real::lt),
            Op::Gt => map2(n, o, a, b, |a, b| b.lt(a)),
            Op::Le => map2(n, o, a, b, Real::le),
            Op::Ge => map2(n, o, a, b, |a, b| b.le(a)),
            Op::Eq => map2(n, o, a, b, Real::eq_),
            Op::Repeat => map1(n, o, a, |a| a.repeat(p[0], p[1], p[2])),
            Op::AddC => {
                let k = p[0];
                map1(n, o, a, |a| a + k);
            }
            Op::MulC => {
                let k = p[0];
                map1(n, o, a, |a| a * k);
            }
            Op::Affine => {
                let (p0, p1, p2, p3) = (p[0], p[1], p[2], p[3]);
                map3(n, o, a, b, c, |a, b, c| a * p0 + b * p1 + c * p2 + p3);
            }
            Op::SmoothMin => {
                let k = p[0];
                map2(n, o, a, b, |a, b| kernels::smooth_min(a, b, k));
            }
            Op::SmoothMax => {
                let k = p[0];
                map2(n, o, a, b, |a, b| -kernels::smooth_min(-a, -b, k));
            }
            Op::Sphere => prim(n, o, a, b, c, &p, kernels::sphere::<f32>),
            Op::Box => prim(n, o, a, b, c, &p, kernels::cuboid::<f32>),
            Op::RoundBox => prim(n, o, a, b, c, &p, kernels::round_box::<f32>),
            Op::Torus => prim(n, o, a, b, c, &p, kernels::torus::<f32>),
            Op::CappedTorus => {
                prim(n, o, a, b, c, &p, kernels::capped_torus::<f32>);
            }
            Op::Capsule => prim(n, o, a, b, c, &p, kernels::capsule::<f32>),
            Op::Cylinder => prim(n, o, a, b, c, &p, kernels::cylinder::<f32>),
            Op::Cone => prim(n, o, a, b, c, &p, kernels::cone::<f32>),
            Op::Ellipsoid => prim(n, o, a, b, c, &p, kernels::ellipsoid::<f32>),
            Op::Octahedron => prim(n, o, a, b, c, &p, kernels::octahedron::<f32>),
            Op::HexPrism => prim(n, o, a, b, c, &p, kernels::hex_prism::<f32>),
            Op::TriPrism => prim(n, o, a, b, c, &p, kernels::tri_prism::<f32>),
            Op::Blobs => {
                let set = &tables.blobs[s.imm as usize];
                map3(n, o, a, b, c, |a, b, c| apply_blobs(set, a, b, c));
            }
            Op::Grid => {
                let grid = &*tables.grids[s.imm as usize];
                map3(n, o, a, b, c, |a, b, c| apply_grid(grid, a, b, c));
            }
        }
    }
}

#[inline(never)]
fn apply_blobs(set: &sdfray_shape::BlobSet, x: f32, y: f32, z: f32) -> f32 {
    <f32 as Real>::blobs(set, x, y, z)
}

#[inline(never)]
fn apply_grid(grid: &dyn sdfray_shape::GridField, x: f32, y: f32, z: f32) -> f32 {
    <f32 as Real>::grid(grid, x, y, z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use sdfray_shape::Shape;

    fn same(a: f32, b: f32) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Points spread over `[-2, 2]³` by xorshift.
    fn points(n: usize, seed: u64) -> [Vec<f32>; 3] {
        let mut s = seed | 1;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 40) as f32 / (1u64 << 24) as f32 * 4.0 - 2.0
        };
        let mut p = [Vec::new(), Vec::new(), Vec::new()];
        for _ in 0..n {
            for axis in &mut p {
                axis.push(next());
            }
        }
        p
    }

    fn check(shape: &Shape, lengths: &[usize]) {
        let tape = Tape::new(shape).expect("compiles");
        let mut scalar = crate::ScalarEvaluator::new(&tape);
        for backend in [Backend::Portable, Backend::Avx2] {
            let Some(mut batch) = BatchEvaluator::with_backend(&tape, backend) else {
                continue;
            };
            for (k, &n) in lengths.iter().enumerate() {
                let [xs, ys, zs] = points(n, 7 + k as u64);
                let mut out = vec![f32::NAN; n];
                // A clone must not depend on the original's scratch.
                let mut twin = batch.clone();
                batch.eval(&xs, &ys, &zs, &mut out);
                let mut again = vec![0.0; n];
                twin.eval(&xs, &ys, &zs, &mut again);
                for i in 0..n {
                    let s = scalar.eval(xs[i], ys[i], zs[i]);
                    assert!(
                        same(s, out[i]) && same(s, again[i]),
                        "{backend:?}, n = {n}, point {i}: scalar {s}, batch {} / {}",
                        out[i],
                        again[i]
                    );
                }
            }
        }
    }

    const LENGTHS: [usize; 12] = [0, 1, 7, 8, 9, 255, 256, 257, 300, 512, 513, 3];

    #[test]
    fn every_length_matches_the_scalar_evaluator() {
        let v = Vec3::new;
        let parts = vec![
            Shape::sphere(0.7).unwrap(),
            Shape::cube(v(0.5, 0.9, 0.4))
                .unwrap()
                .rotate(v(1.0, 2.0, 0.5), 35.0)
                .unwrap()
                .translate(v(0.4, 0.0, 0.1))
                .unwrap(),
            Shape::torus(0.6, 0.2).unwrap().twist(40.0).unwrap(),
            Shape::cone(0.8, 0.5, 0.1).unwrap().onion(0.05).unwrap(),
        ];
        let u = Shape::union_all(parts.clone(), 0.0).unwrap();
        let s = Shape::union_all(parts, 0.2).unwrap();
        check(&u, &LENGTHS);
        check(
            &s.difference(&u.scale(0.5).unwrap(), 0.1).unwrap(),
            &LENGTHS,
        );
    }

    #[test]
    fn outputs_that_are_inputs_or_constants() {
        check(&Shape::x(), &LENGTHS);
        check(&Shape::z(), &LENGTHS);
        check(&Shape::constant(-1.25).unwrap(), &LENGTHS);
        // A value read by several steps, and an argument used twice.
        let x = Shape::x();
        let xx = Shape::binary(sdfray_shape::BinaryOp::Mul, &x, &x);
        check(
            &Shape::binary(sdfray_shape::BinaryOp::Sub, &xx, &Shape::y()),
            &LENGTHS,
        );
    }

    #[test]
    fn no_step_writes_one_of_its_arguments() {
        let shape = Shape::union_all(
            (0..12)
                .map(|i| {
                    Shape::sphere(0.2)
                        .unwrap()
                        .translate(Vec3::new(i as f32 * 0.3, 0.0, 0.0))
                        .unwrap()
                })
                .collect(),
            0.1,
        )
        .unwrap();
        let (steps, buf, _) = plan(&Tape::new(&shape).unwrap());
        assert!(!steps.is_empty());
        for s in &steps {
            assert!(!s.args[..s.op.arity()].contains(&s.out), "{s:?}");
            assert!(s.out as usize <= buf.len() + 3);
        }
    }

    #[test]
    fn the_evaluator_can_move_between_threads() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<BatchEvaluator>();
    }
}
