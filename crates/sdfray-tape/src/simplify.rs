//! Tapes simplified over a region: the choice sites an interval evaluation
//! decided are replaced by the argument they take there, and the
//! instructions nothing reads any more are dropped.

use crate::compile::lower;
use crate::{Instr, Op, Tape};

/// What a choice site ([`Op::is_choice`]) takes over a region.
///
/// `Left` and `Right` must only be recorded where they hold for every point
/// of the region, NaN values included (the rules are in
/// `sdfray_eval::choose`): then the simplified tape's values in the region
/// are bit for bit the full tape's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
#[repr(u8)]
pub enum Choice {
    /// Undecided: the instruction stays.
    #[default]
    Both,
    /// `min`, `max` and their smooth forms: the first argument; `abs`: the argument.
    Left,
    /// `min`, `max` and their smooth forms: the second argument; `abs`: its negation.
    Right,
}

impl Tape {
    /// This tape with each choice site replaced as `choices` (one per site,
    /// in program order) says, dead code removed and registers allocated
    /// afresh. Parameters and side tables are shared with `self`; the
    /// shape's properties (bounds, Lipschitz bound, exactness) are kept,
    /// since the simplified tape is only evaluated in the region the
    /// choices hold in.
    ///
    /// # Panics
    /// When `choices.len() != self.choice_count()` (a programming error).
    #[must_use]
    pub fn simplify(&self, choices: &[Choice]) -> Tape {
        assert_eq!(
            choices.len(),
            self.choice_count(),
            "Tape::simplify: one choice per choice site"
        );
        if choices.iter().all(|&c| c == Choice::Both) {
            return self.clone();
        }
        // Back to SSA: `bind[r]` is the value register `r` holds.
        let mut bind = vec![u32::MAX; self.reg_count()];
        let mut ssa: Vec<Instr> = Vec::with_capacity(self.len());
        let mut site = 0;
        let push = |ssa: &mut Vec<Instr>, op: Op, args: [u32; 3], imm: u32| {
            let id = ssa.len() as u32;
            ssa.push(Instr {
                op,
                out: id,
                args,
                imm,
            });
            id
        };
        for ins in self.instrs() {
            let mut args = [0u32; 3];
            for (k, &a) in ins.args[..ins.op.arity()].iter().enumerate() {
                args[k] = bind[a as usize];
            }
            let value = if ins.op.is_choice() {
                let c = choices[site];
                site += 1;
                match (ins.op, c) {
                    (_, Choice::Both) => push(&mut ssa, ins.op, args, ins.imm),
                    (_, Choice::Left) => args[0],
                    (Op::Abs, Choice::Right) => push(&mut ssa, Op::Neg, args, ins.imm),
                    (_, Choice::Right) => args[1],
                }
            } else {
                push(&mut ssa, ins.op, args, ins.imm)
            };
            bind[ins.out as usize] = value;
        }
        let out = bind[self.output() as usize];
        let (instrs, reg_count, output) = lower(&ssa, out);
        self.with_program(instrs, reg_count, output)
    }
}
