//! Evaluators over a [`Tape`]: the pipeline's "shape → tape → evaluator" step.
//!
//! | evaluator | number type | what for |
//! |---|---|---|
//! | [`ScalarEvaluator`] | `f32` | one point; the oracle every other evaluator is tested against |
//! | [`BatchEvaluator`] | `f32` × 8 lanes, SoA | many points (columns, or `x y z` rows and f64 split a chunk at a time, checked for NaN); AVX2+FMA at run time, portable fallback |
//! | [`GradientEvaluator`] | [`Dual`] | value and exact gradient (forward-mode AD) |
//! | [`IntervalEvaluator`] | [`Interval`] | a guaranteed range of `f` over a box, and a guaranteed bound of `|∇f·u|` over a segment ([`DirInterval`]) |
//! | [`SegmentBatchEvaluator`] | [`DirInterval`] × 16 lanes, SoA | the same segment bounds for many segments at once, bit for bit (segment tracing's packets) |
//!
//! Each evaluator owns its registers and allocates nothing per call. All of
//! them run the same [`sdfray_tape::kernels::apply`], instantiated for their
//! number type, so an opcode has one definition.

// `!(a <= b)` is used on purpose: it is true for NaN, unlike `a > b`.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod batch;
mod dual;
mod interval;
// Lane loops index several arrays by the lane number: the form LLVM vectorizes.
#[allow(clippy::needless_range_loop)]
mod wide;

pub use batch::{Backend, BatchEvaluator, Coord, NanPoint, CHUNK};
pub use dual::{Dual, GradientBatchEvaluator, GradientEvaluator};
pub use interval::{choose, DirInterval, Interval, IntervalEvaluator};
pub use wide::SegmentBatchEvaluator;

use sdfray_tape::{kernels::apply, Op, Real, Tape};

/// Runs the tape over any number type: the interpreter every per-point
/// evaluator shares. `regs` must hold `tape.reg_count()` values.
#[inline]
pub fn run<T: Real>(tape: &Tape, regs: &mut [T], x: T, y: T, z: T) -> T {
    let params = tape.params();
    let tables = tape.tables();
    for ins in tape.instrs() {
        let [ra, rb, rc] = ins.args;
        let v = match ins.op {
            Op::VarX => x,
            Op::VarY => y,
            Op::VarZ => z,
            op => apply(
                op,
                regs[ra as usize],
                regs[rb as usize],
                regs[rc as usize],
                params,
                tables,
                ins.imm,
            ),
        };
        regs[ins.out as usize] = v;
    }
    regs[tape.output() as usize]
}

/// Evaluates `f` at single points.
#[derive(Debug, Clone)]
pub struct ScalarEvaluator {
    tape: Tape,
    regs: Vec<f32>,
}

impl ScalarEvaluator {
    #[must_use]
    pub fn new(tape: &Tape) -> Self {
        Self {
            tape: tape.clone(),
            regs: vec![0.0; tape.reg_count()],
        }
    }

    #[inline]
    pub fn eval(&mut self, x: f32, y: f32, z: f32) -> f32 {
        run(&self.tape, &mut self.regs, x, y, z)
    }

    #[must_use]
    pub fn tape(&self) -> &Tape {
        &self.tape
    }

    /// Evaluates `tape` from now on, keeping the registers' allocation where it suffices.
    pub fn set_tape(&mut self, tape: &Tape) {
        self.tape = tape.clone();
        if self.regs.len() < tape.reg_count() {
            self.regs.resize(tape.reg_count(), 0.0);
        }
    }
}
