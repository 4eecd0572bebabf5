//! The n-ary `min` and `max` trees of a tape: unions (intersections) of many
//! children compile to chains of binary `min` (`max`) instructions, and a
//! region bound prunes such a chain as a whole only if it knows which
//! instructions form one tree.
//!
//! A tree is a maximal set of `min` (or of `max`) choice sites in which every
//! site but the root has its value read exactly once, by another site of the
//! set. Its leaves are the arguments that are not sites of the set.

use crate::{Instr, Op};

/// One choice site's place in its tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TreeLink {
    /// The site (numbered as [`Tape::choice_count`](crate::Tape::choice_count)
    /// numbers them) whose argument this site's value is, or `u32::MAX` for a
    /// root or a site outside any tree.
    pub parent: u32,
    /// The root of this site's tree (itself for a root; `u32::MAX` for a site
    /// outside any tree: not `min`/`max`, or a tree of one site).
    pub root: u32,
    /// Which argument of the parent this site's value is (0 or 1).
    pub slot: u8,
    /// Bit `j` set: argument `j` is the value of another site of the tree.
    pub inner: u8,
    /// A `max` tree (else `min`).
    pub max: bool,
}

const NONE: u32 = u32::MAX;

/// The links of every choice site of `instrs`, and whether any tree has more
/// than one site.
pub(crate) fn links(instrs: &[Instr], output: u32, reg_count: usize) -> (Vec<TreeLink>, bool) {
    // Who wrote each register last, and how often each instruction's value is read.
    let mut writer = vec![u32::MAX; reg_count];
    let mut uses = vec![0u32; instrs.len()];
    let mut reader = vec![u32::MAX; instrs.len()];
    let mut site_of = vec![u32::MAX; instrs.len()];
    let mut sites = 0u32;
    for (k, ins) in instrs.iter().enumerate() {
        for &a in &ins.args[..ins.op.arity()] {
            let w = writer[a as usize];
            if w != u32::MAX {
                uses[w as usize] += 1;
                reader[w as usize] = k as u32;
            }
        }
        if ins.op.is_choice() {
            site_of[k] = sites;
            sites += 1;
        }
        writer[ins.out as usize] = k as u32;
    }
    if let Some(&w) = writer.get(output as usize) {
        if w != u32::MAX {
            uses[w as usize] += 1;
            reader[w as usize] = u32::MAX;
        }
    }
    let tree_op = |op: Op| matches!(op, Op::Min | Op::Max);
    let mut out = vec![
        TreeLink {
            parent: NONE,
            root: NONE,
            slot: 0,
            inner: 0,
            max: false,
        };
        sites as usize
    ];
    // Parents and inner arguments, by the instruction that reads each site once.
    for (k, ins) in instrs.iter().enumerate() {
        // One use, by an instruction (not as the tape's output).
        if !tree_op(ins.op) || uses[k] != 1 || reader[k] == u32::MAX {
            continue;
        }
        let r = reader[k] as usize;
        let p = &instrs[r];
        if p.op != ins.op {
            continue;
        }
        // The argument slot of the reader that holds this value: the register
        // this instruction wrote, read before anything overwrote it (the
        // single use guarantees it is this value).
        let slot = (0..2).find(|&j| p.args[j] == ins.out);
        let Some(slot) = slot else { continue };
        let site = &mut out[site_of[k] as usize];
        site.parent = site_of[r];
        site.slot = slot as u8;
        out[site_of[r] as usize].inner |= 1 << slot;
    }
    // Roots: parents come later in program order, so walk sites backwards.
    let mut any = false;
    for (k, ins) in instrs.iter().enumerate() {
        if ins.op == Op::Max {
            out[site_of[k] as usize].max = true;
        }
    }
    for s in (0..sites as usize).rev() {
        let p = out[s].parent;
        if p != NONE {
            out[s].root = out[p as usize].root;
            any = true;
        } else if out[s].inner != 0 {
            out[s].root = s as u32;
        }
    }
    (out, any)
}
