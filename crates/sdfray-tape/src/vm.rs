//! Writing a tape as Matt Keeter's `.vm` clause format (the format
//! `sdfray_shape::vm` reads): one clause a line, `_<hex id> <opcode>
//! <args...>`, the last clause the output.
//!
//! Each instruction is written out through the kernels themselves: the tape
//! runs once over [`Sym`], a [`Real`] whose operations append clauses, so
//! the fused primitives (spheres, boxes, cones, ...) come out as the very
//! arithmetic every evaluator runs, and the two cannot drift apart.
//! Comparisons become Fidget's `compare` (−1, 0 or 1) with `max`, `neg`
//! and `not`; a choice `a < b ? then : otherwise` becomes `min` and `max`
//! against ±`f32::MAX` masks made from the comparison, which give the
//! chosen branch exactly wherever both are finite. Where a branch is
//! infinite or NaN (only where a fused primitive's coordinates are, or
//! overflow when squared: beyond about 1.8e19) the clauses differ from the
//! tape: a chosen ±∞ comes out as ±`f32::MAX`, and NaN branches are not
//! carried through; `.vm` has no infinite constants or choice opcode that
//! would carry them. `pow` and `mod` are written as
//! sdfray's own opcodes of those names (Fidget has neither). Soft objects,
//! sampled grids and image masks have no clause form: writing them is an
//! error naming them.

use crate::{Op, Real, Tape};
use sdfray_shape::{BlobSet, GridField, ShapeError};
use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt::Write;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The clauses written so far on this thread.
#[derive(Default)]
struct Clauses {
    text: String,
    count: u32,
    /// Each distinct clause once: its opcode and arguments → its id.
    seen: HashMap<String, u32>,
    /// What could not be written, if anything.
    refused: Option<String>,
}

thread_local! {
    static CLAUSES: RefCell<Clauses> = RefCell::new(Clauses::default());
}

/// A value of the `.vm` program being written: the id of its clause.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sym(u32);

fn clause(body: String) -> Sym {
    CLAUSES.with(|c| {
        let mut c = c.borrow_mut();
        if let Some(&id) = c.seen.get(&body) {
            return Sym(id);
        }
        let id = c.count;
        c.count += 1;
        let _ = writeln!(c.text, "_{id:x} {body}");
        c.seen.insert(body, id);
        Sym(id)
    })
}

fn op(name: &str, args: &[Sym]) -> Sym {
    let mut body = name.to_string();
    for a in args {
        let _ = write!(body, " _{:x}", a.0);
    }
    clause(body)
}

fn refuse(what: &str) -> Sym {
    CLAUSES.with(|c| {
        let mut c = c.borrow_mut();
        if c.refused.is_none() {
            c.refused = Some(what.to_string());
        }
    });
    Sym::konst(0.0)
}

impl Add for Sym {
    type Output = Sym;
    fn add(self, o: Sym) -> Sym {
        op("add", &[self, o])
    }
}
impl Sub for Sym {
    type Output = Sym;
    fn sub(self, o: Sym) -> Sym {
        op("sub", &[self, o])
    }
}
impl Mul for Sym {
    type Output = Sym;
    fn mul(self, o: Sym) -> Sym {
        op("mul", &[self, o])
    }
}
impl Div for Sym {
    type Output = Sym;
    fn div(self, o: Sym) -> Sym {
        op("div", &[self, o])
    }
}
impl Neg for Sym {
    type Output = Sym;
    fn neg(self) -> Sym {
        op("neg", &[self])
    }
}

impl Real for Sym {
    fn konst(v: f32) -> Sym {
        if !v.is_finite() {
            return refuse("an infinite constant");
        }
        // Rust prints the shortest text that parses back to the same f32.
        clause(format!("const {v:?}"))
    }
    fn abs(self) -> Sym {
        op("abs", &[self])
    }
    fn sqrt(self) -> Sym {
        op("sqrt", &[self])
    }
    fn square(self) -> Sym {
        op("square", &[self])
    }
    fn min(self, o: Sym) -> Sym {
        op("min", &[self, o])
    }
    fn max(self, o: Sym) -> Sym {
        op("max", &[self, o])
    }
    fn exp(self) -> Sym {
        op("exp", &[self])
    }
    fn ln(self) -> Sym {
        op("ln", &[self])
    }
    fn sin(self) -> Sym {
        op("sin", &[self])
    }
    fn cos(self) -> Sym {
        op("cos", &[self])
    }
    fn tan(self) -> Sym {
        op("tan", &[self])
    }
    fn asin(self) -> Sym {
        op("asin", &[self])
    }
    fn acos(self) -> Sym {
        op("acos", &[self])
    }
    fn atan(self) -> Sym {
        op("atan", &[self])
    }
    fn floor(self) -> Sym {
        op("floor", &[self])
    }
    fn atan2(self, x: Sym) -> Sym {
        op("atan2", &[self, x])
    }
    fn pow(self, exponent: Sym) -> Sym {
        op("pow", &[self, exponent])
    }
    fn modulo(self, m: Sym) -> Sym {
        op("mod", &[self, m])
    }
    /// `max(−compare(a, b), 0)`: 1 where `a < b`.
    fn lt(self, other: Sym) -> Sym {
        let c = op("compare", &[self, other]);
        (-c).max(Sym::konst(0.0))
    }
    /// `1 − max(compare(a, b), 0)`: 1 where `a ≤ b`.
    fn le(self, other: Sym) -> Sym {
        let c = op("compare", &[self, other]);
        Sym::konst(1.0) - c.max(Sym::konst(0.0))
    }
    fn eq_(self, other: Sym) -> Sym {
        op("not", &[op("compare", &[self, other])])
    }
    fn not(self) -> Sym {
        op("not", &[self])
    }
    /// Chosen by `min` and `max` against masks of ±`f32::MAX` (`m = (2c −
    /// 1)·MAX`, `c = a < b`): `max(min(then, m), min(otherwise, −m))` is
    /// `then` or `otherwise` exactly for every finite value, where the
    /// arithmetic `otherwise + c·(then − otherwise)` rounds (to 0 for
    /// `then = 1`, `otherwise = 1e8`) and is NaN for an infinite branch
    /// not taken.
    fn select_lt(a: Sym, b: Sym, then: Sym, otherwise: Sym) -> Sym {
        let c = a.lt(b);
        let mask = (c + c - Sym::konst(1.0)) * Sym::konst(f32::MAX);
        then.min(mask).max(otherwise.min(-mask))
    }
    fn blobs(_set: &BlobSet, _x: Sym, _y: Sym, _z: Sym) -> Sym {
        refuse("soft objects (blobs)")
    }
    fn grid(grid: &dyn GridField, _x: Sym, _y: Sym, _z: Sym) -> Sym {
        refuse(&format!("a sampled grid ({})", grid.describe()))
    }
    /// Infinite repetition needs no clamp (and `.vm` has no infinity).
    fn repeat(self, period: f32, inv: f32, count: f32) -> Sym {
        let cell = (self * Sym::konst(inv) + Sym::konst(0.5)).floor();
        let cell = if count.is_finite() {
            cell.clamp(Sym::konst(-count), Sym::konst(count))
        } else {
            cell
        };
        self - cell * Sym::konst(period)
    }
}

/// The tape as `.vm` text, `what` named in its first line (a comment).
///
/// # Errors
/// [`ShapeError::InvalidStructure`] naming the first part that has no
/// clause form (soft objects, sampled grids and image masks).
pub fn write(tape: &Tape, what: &str) -> Result<String, ShapeError> {
    CLAUSES.with(|c| *c.borrow_mut() = Clauses::default());
    let mut regs = vec![Sym(0); tape.reg_count().max(1)];
    let vars = [op("var-x", &[]), op("var-y", &[]), op("var-z", &[])];
    let arg = |regs: &[Sym], i: u32| regs.get(i as usize).copied().unwrap_or(Sym(0));
    for ins in tape.instrs() {
        let (a, b, c) = (
            arg(&regs, ins.args[0]),
            arg(&regs, ins.args[1]),
            arg(&regs, ins.args[2]),
        );
        let v = match ins.op {
            Op::VarX => vars[0],
            Op::VarY => vars[1],
            Op::VarZ => vars[2],
            op => crate::kernels::apply(op, a, b, c, tape.params(), tape.tables(), ins.imm),
        };
        regs[ins.out as usize] = v;
    }
    let out = arg(&regs, tape.output());
    let done = CLAUSES.with(|c| std::mem::take(&mut *c.borrow_mut()));
    if let Some(what_not) = done.refused {
        return Err(ShapeError::InvalidStructure {
            node: "vm export",
            reason: format!("{what_not} cannot be written as .vm clauses"),
        });
    }
    let mut text = format!(
        "# {what}, written by sdfray as .vm clauses (one a line: _id opcode args; the last is the value)\n"
    );
    text.push_str(&done.text);
    // The output must be the last clause.
    if out.0 + 1 != done.count {
        let _ = writeln!(text, "_{:x} copy _{:x}", done.count, out.0);
    }
    Ok(text)
}
