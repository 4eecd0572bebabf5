//! The tape: a shape graph compiled to one flat, immutable program of
//! register instructions that every evaluator runs.
//!
//! The graph is walked once; identical subexpressions (shared subtrees, or
//! repeated structure) become one instruction, constant operands are folded or
//! fused (`add-c`, `mul-c`, `affine`), primitives are single fused
//! instructions, and registers are reused as soon as a value is dead, so the
//! working set of a batch evaluator stays in cache. [`Op`] is the one list of
//! opcodes; [`kernels::apply`] gives each its meaning over any [`Real`].
//!
//! A [`Tape`] is cheap to share between threads (`Arc` inside); evaluators keep
//! their own scratch registers.

// `!(a <= b)` is used on purpose: it is true for NaN, unlike `a > b`.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod compile;
pub mod kernels;
mod op;
mod real;
mod simplify;
mod trees;
pub mod vm;

pub use compile::{compile, MAX_DEPTH, MAX_INSTRUCTIONS};
pub use op::Op;
pub use real::{trig, Real};
pub use simplify::Choice;
pub use trees::TreeLink;

use sdfray_shape::{Aabb, BlobSet, Exactness, GridField, Shape};
use std::sync::Arc;

/// One instruction: `regs[out] = op(regs[args[0]], regs[args[1]], regs[args[2]])`,
/// reading `op.param_count()` parameters from `params[imm..]` (or, for
/// [`Op::Blobs`], the blob set `blobs[imm]`). Unused argument slots are 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Instr {
    pub op: Op,
    pub out: u32,
    pub args: [u32; 3],
    pub imm: u32,
}

/// Side tables that instructions index by their immediate.
#[derive(Debug, Default, Clone)]
pub struct Tables {
    pub blobs: Vec<Arc<BlobSet>>,
    pub grids: Vec<Arc<dyn GridField>>,
}

#[derive(Debug)]
struct TapeData {
    instrs: Vec<Instr>,
    /// Shared with the tapes simplified from this one.
    params: Arc<[f32]>,
    tables: Arc<Tables>,
    reg_count: usize,
    /// Instructions with a choice ([`Op::is_choice`]), in program order.
    choice_count: usize,
    /// Each choice site's place in its `min`/`max` tree; empty when no tree
    /// has more than one site.
    trees: Vec<TreeLink>,
    output: u32,
    exactness: Exactness,
    lipschitz: f32,
    bounds: Aabb,
}

fn tree_links(instrs: &[Instr], output: u32, reg_count: usize) -> Vec<TreeLink> {
    match trees::links(instrs, output, reg_count) {
        (links, true) => links,
        _ => Vec::new(),
    }
}

/// A compiled shape. Clones share the program.
#[derive(Debug, Clone)]
pub struct Tape(Arc<TapeData>);

impl Tape {
    fn from_parts(
        instrs: Vec<Instr>,
        params: Arc<[f32]>,
        tables: Arc<Tables>,
        reg_count: usize,
        output: u32,
        shape: &Shape,
    ) -> Tape {
        Tape(Arc::new(TapeData {
            choice_count: instrs.iter().filter(|i| i.op.is_choice()).count(),
            trees: tree_links(&instrs, output, reg_count),
            instrs,
            params,
            tables,
            reg_count,
            output,
            exactness: shape.exactness(),
            lipschitz: shape.lipschitz(),
            bounds: shape.bounds(),
        }))
    }

    /// A tape with this one's parameters, tables and properties and another
    /// program (a simplification of this one's).
    fn with_program(
        &self,
        instrs: Vec<Instr>,
        reg_count: usize,
        output: u32,
        tables: Option<Tables>,
    ) -> Tape {
        let d = &self.0;
        Tape(Arc::new(TapeData {
            choice_count: instrs.iter().filter(|i| i.op.is_choice()).count(),
            trees: tree_links(&instrs, output, reg_count),
            instrs,
            params: d.params.clone(),
            tables: tables.map_or_else(|| d.tables.clone(), Arc::new),
            reg_count,
            output,
            exactness: d.exactness,
            lipschitz: d.lipschitz,
            bounds: d.bounds,
        }))
    }

    /// Whether `other` is this very tape (a clone of it), not merely an equal one.
    #[must_use]
    pub fn is(&self, other: &Tape) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }

    /// Number of choice sites: the instructions for which [`Op::is_choice`]
    /// holds, numbered in program order. [`Tape::simplify`] takes one
    /// [`Choice`] per site.
    #[must_use]
    pub fn choice_count(&self) -> usize {
        self.0.choice_count
    }

    /// Where each choice site sits in the n-ary `min`/`max` trees of the
    /// tape (one [`TreeLink`] per site, in program order), or `None` when no
    /// tree has more than one site.
    #[must_use]
    pub fn tree_links(&self) -> Option<&[TreeLink]> {
        if self.0.trees.is_empty() {
            None
        } else {
            Some(&self.0.trees)
        }
    }

    /// Compiles a shape (same as [`compile`]).
    pub fn new(shape: &Shape) -> Result<Tape, sdfray_shape::ShapeError> {
        compile(shape)
    }

    #[must_use]
    pub fn instrs(&self) -> &[Instr] {
        &self.0.instrs
    }
    #[must_use]
    pub fn params(&self) -> &[f32] {
        &self.0.params
    }
    #[must_use]
    pub fn blobs(&self) -> &[Arc<BlobSet>] {
        &self.0.tables.blobs
    }
    #[must_use]
    pub fn grids(&self) -> &[Arc<dyn GridField>] {
        &self.0.tables.grids
    }
    /// The side tables (blob sets, grids) for [`kernels::apply`].
    #[must_use]
    pub fn tables(&self) -> &Tables {
        &self.0.tables
    }
    /// Registers an evaluator must provide.
    #[must_use]
    pub fn reg_count(&self) -> usize {
        self.0.reg_count
    }
    /// Register holding the result after the last instruction.
    #[must_use]
    pub fn output(&self) -> u32 {
        self.0.output
    }
    #[must_use]
    pub fn len(&self) -> usize {
        self.0.instrs.len()
    }
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.0.instrs.is_empty()
    }
    #[must_use]
    pub fn exactness(&self) -> Exactness {
        self.0.exactness
    }
    #[must_use]
    pub fn lipschitz(&self) -> f32 {
        self.0.lipschitz
    }
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.0.bounds
    }

    /// A readable listing, one instruction a line.
    #[must_use]
    pub fn listing(&self) -> String {
        let mut s = String::new();
        for ins in self.instrs() {
            let args: Vec<String> = ins.args[..ins.op.arity()]
                .iter()
                .map(|a| format!("r{a}"))
                .collect();
            let params = if ins.op.uses_table() {
                format!("{}#{}", ins.op.name(), ins.imm)
            } else {
                let p = &self.params()[ins.imm as usize..ins.imm as usize + ins.op.param_count()];
                p.iter()
                    .map(|v| format!("{v}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            s.push_str(&format!(
                "r{} = {} {} {}\n",
                ins.out,
                ins.op.name(),
                args.join(" "),
                params
            ));
        }
        s
    }
}
