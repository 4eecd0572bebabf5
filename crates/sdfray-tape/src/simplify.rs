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
        self.simplify_in(choices, &[])
    }

    /// [`simplify`](Self::simplify), also cutting each soft-object set down to
    /// the skeletons that reach its region: `blob_regions[k]` is the box its
    /// `k`-th [`Op::Blobs`] instruction's arguments lie in (as
    /// `IntervalEvaluator::eval_box_choices` records them; none: no cut).
    /// The cut sets ([`BlobSet::subset`](sdfray_shape::BlobSet::subset)) add
    /// the same terms in the same order at every point of the region.
    ///
    /// # Panics
    /// When `choices.len() != self.choice_count()`.
    #[must_use]
    pub fn simplify_in(&self, choices: &[Choice], blob_regions: &[sdfray_shape::Aabb]) -> Tape {
        assert_eq!(
            choices.len(),
            self.choice_count(),
            "Tape::simplify: one choice per choice site"
        );
        let mut tables: Option<crate::Tables> = None;
        let mut blob_imm: Vec<u32> = Vec::new();
        let mut k = 0;
        for ins in self.instrs() {
            if ins.op != Op::Blobs {
                continue;
            }
            let set = &self.blobs()[ins.imm as usize];
            let imm = match blob_regions.get(k).and_then(|r| set.subset(r)) {
                Some(sub) => {
                    let t = tables.get_or_insert_with(|| self.tables().clone());
                    t.blobs.push(std::sync::Arc::new(sub));
                    t.blobs.len() as u32 - 1
                }
                None => ins.imm,
            };
            blob_imm.push(imm);
            k += 1;
        }
        if tables.is_none() && choices.iter().all(|&c| c == Choice::Both) {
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
        let mut blob = 0;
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
            } else if ins.op == Op::Blobs {
                blob += 1;
                push(&mut ssa, ins.op, args, blob_imm[blob - 1])
            } else {
                push(&mut ssa, ins.op, args, ins.imm)
            };
            bind[ins.out as usize] = value;
        }
        let out = bind[self.output() as usize];
        let (instrs, reg_count, output) = lower(&ssa, out);
        self.with_program(instrs, reg_count, output, tables)
    }
}
