//! Structure-of-arrays batch evaluation: each instruction runs over a chunk of
//! [`CHUNK`] points before the next, so dispatch is paid once per chunk and the
//! lane loops vectorize (8 lanes of f32 with AVX2). The AVX2+FMA build of the
//! loop is picked at run time; the portable build is the fallback and is tested
//! on every machine. Both run the same kernels as the scalar evaluator in the
//! same order (no fused multiply-adds are introduced), so results are bit-exact.

use sdfray_tape::{Op, Real, Tape, kernels};

/// Points per chunk (8 AVX2 vectors of 8 lanes).
pub const CHUNK: usize = 64;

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

/// Evaluates `f` over many points at once.
#[derive(Debug, Clone)]
pub struct BatchEvaluator {
    tape: Tape,
    regs: Vec<[f32; CHUNK]>,
    backend: Backend,
}

type Chunk = [f32; CHUNK];

impl BatchEvaluator {
    /// An evaluator with the fastest backend of this CPU.
    #[must_use]
    pub fn new(tape: &Tape) -> Self {
        Self::with_backend(tape, Backend::detect()).expect("detected backend is available")
    }

    /// An evaluator with a chosen backend; `None` when the CPU lacks it.
    #[must_use]
    pub fn with_backend(tape: &Tape, backend: Backend) -> Option<Self> {
        backend.available().then(|| Self {
            tape: tape.clone(),
            regs: vec![[0.0; CHUNK]; tape.reg_count()],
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
            Backend::Avx2 => unsafe { eval_avx2(&self.tape, &mut self.regs, xs, ys, zs, out) },
            _ => eval_body(&self.tape, &mut self.regs, xs, ys, zs, out),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn eval_avx2(
    tape: &Tape,
    regs: &mut [Chunk],
    xs: &[f32],
    ys: &[f32],
    zs: &[f32],
    out: &mut [f32],
) {
    eval_body(tape, regs, xs, ys, zs, out);
}

#[inline(always)]
fn eval_body(tape: &Tape, regs: &mut [Chunk], xs: &[f32], ys: &[f32], zs: &[f32], out: &mut [f32]) {
    let n = xs.len();
    let mut start = 0;
    while start < n {
        let len = CHUNK.min(n - start);
        let mut x = [0.0f32; CHUNK];
        let mut y = [0.0f32; CHUNK];
        let mut z = [0.0f32; CHUNK];
        x[..len].copy_from_slice(&xs[start..start + len]);
        y[..len].copy_from_slice(&ys[start..start + len]);
        z[..len].copy_from_slice(&zs[start..start + len]);
        run_chunk(tape, regs, &x, &y, &z);
        out[start..start + len].copy_from_slice(&regs[tape.output() as usize][..len]);
        start += len;
    }
}

#[inline(always)]
fn map1(a: &Chunk, f: impl Fn(f32) -> f32) -> Chunk {
    let mut o = [0.0; CHUNK];
    for i in 0..CHUNK {
        o[i] = f(a[i]);
    }
    o
}

#[inline(always)]
fn map2(a: &Chunk, b: &Chunk, f: impl Fn(f32, f32) -> f32) -> Chunk {
    let mut o = [0.0; CHUNK];
    for i in 0..CHUNK {
        o[i] = f(a[i], b[i]);
    }
    o
}

#[inline(always)]
fn map3(a: &Chunk, b: &Chunk, c: &Chunk, f: impl Fn(f32, f32, f32) -> f32) -> Chunk {
    let mut o = [0.0; CHUNK];
    for i in 0..CHUNK {
        o[i] = f(a[i], b[i], c[i]);
    }
    o
}

#[inline(always)]
fn run_chunk(tape: &Tape, regs: &mut [Chunk], x: &Chunk, y: &Chunk, z: &Chunk) {
    let params = tape.params();
    let blobs = tape.blobs();
    for ins in tape.instrs() {
        let [ra, rb, rc] = ins.args;
        let a = &regs[ra as usize];
        let b = &regs[rb as usize];
        let c = &regs[rc as usize];
        let p: &[f32] = if ins.op == Op::Blobs {
            &[]
        } else {
            &params[ins.imm as usize..]
        };
        let v: Chunk = match ins.op {
            Op::VarX => *x,
            Op::VarY => *y,
            Op::VarZ => *z,
            Op::Const => [p[0]; CHUNK],
            Op::Neg => map1(a, |a| -a),
            Op::Abs => map1(a, f32::abs),
            Op::Sqrt => map1(a, f32::sqrt),
            Op::Square => map1(a, |a| a * a),
            Op::Exp => map1(a, f32::exp),
            Op::Ln => map1(a, f32::ln),
            Op::Sin => map1(a, f32::sin),
            Op::Cos => map1(a, f32::cos),
            Op::Tan => map1(a, f32::tan),
            Op::Asin => map1(a, f32::asin),
            Op::Acos => map1(a, f32::acos),
            Op::Atan => map1(a, f32::atan),
            Op::Floor => map1(a, f32::floor),
            Op::Not => map1(a, Real::not),
            Op::Add => map2(a, b, |a, b| a + b),
            Op::Sub => map2(a, b, |a, b| a - b),
            Op::Mul => map2(a, b, |a, b| a * b),
            Op::Div => map2(a, b, |a, b| a / b),
            Op::Min => map2(a, b, Real::min),
            Op::Max => map2(a, b, Real::max),
            Op::Pow => map2(a, b, Real::pow),
            Op::Atan2 => map2(a, b, Real::atan2),
            Op::Mod => map2(a, b, Real::modulo),
            Op::Lt => map2(a, b, Real::lt),
            Op::Gt => map2(a, b, |a, b| b.lt(a)),
            Op::Le => map2(a, b, Real::le),
            Op::Ge => map2(a, b, |a, b| b.le(a)),
            Op::Eq => map2(a, b, Real::eq_),
            Op::AddC => map1(a, |a| a + p[0]),
            Op::MulC => map1(a, |a| a * p[0]),
            Op::Affine => {
                let (p0, p1, p2, p3) = (p[0], p[1], p[2], p[3]);
                map3(a, b, c, |a, b, c| a * p0 + b * p1 + c * p2 + p3)
            }
            Op::SmoothMin => map2(a, b, |a, b| kernels::smooth_min(a, b, p[0])),
            Op::SmoothMax => map2(a, b, |a, b| -kernels::smooth_min(-a, -b, p[0])),
            Op::Sphere => map3(a, b, c, |a, b, c| kernels::sphere(a, b, c, p)),
            Op::Box => map3(a, b, c, |a, b, c| kernels::cuboid(a, b, c, p)),
            Op::RoundBox => map3(a, b, c, |a, b, c| kernels::round_box(a, b, c, p)),
            Op::Torus => map3(a, b, c, |a, b, c| kernels::torus(a, b, c, p)),
            Op::CappedTorus => map3(a, b, c, |a, b, c| kernels::capped_torus(a, b, c, p)),
            Op::Capsule => map3(a, b, c, |a, b, c| kernels::capsule(a, b, c, p)),
            Op::Cylinder => map3(a, b, c, |a, b, c| kernels::cylinder(a, b, c, p)),
            Op::Cone => map3(a, b, c, |a, b, c| kernels::cone(a, b, c, p)),
            Op::Ellipsoid => map3(a, b, c, |a, b, c| kernels::ellipsoid(a, b, c, p)),
            Op::Octahedron => map3(a, b, c, |a, b, c| kernels::octahedron(a, b, c, p)),
            Op::HexPrism => map3(a, b, c, |a, b, c| kernels::hex_prism(a, b, c, p)),
            Op::TriPrism => map3(a, b, c, |a, b, c| kernels::tri_prism(a, b, c, p)),
            Op::Blobs => {
                let set = &blobs[ins.imm as usize];
                map3(a, b, c, |a, b, c| apply_blobs(set, a, b, c))
            }
        };
        regs[ins.out as usize] = v;
    }
}

#[inline(never)]
fn apply_blobs(set: &sdfray_shape::BlobSet, x: f32, y: f32, z: f32) -> f32 {
    <f32 as Real>::blobs(set, x, y, z)
}
