//! The sparse node grid of dual contouring ([`crate::dual`]) and marching
//! cubes ([`crate::cubes`]): node values
//! kept per brick of [`BRICK`]³ nodes, only for the bricks that the
//! interval bound did not prove, and the window of one brick's nodes (its
//! own and those of its upper faces, from the neighbours) that the brick's
//! cells and edges are read from.
//!
//! The values are those of the dense grid of [`crate::march`] (step 1 there),
//! node for node: a brick proved by its bound gets one value standing for
//! all its nodes, the others their nodes' field values, with the blocks of
//! [`SUB`]³ nodes that the brick's simplified tape proves holding that
//! bound, flagged. So dual contouring and marching cubes on the sparse grid
//! draw the triangles of the dense grid; only the memory and the order of the work change: the
//! cost follows the bricks the surface can cross rather than the grid.

use crate::error::{MeshError, Result};
use crate::march::{NodeGrid, BRICK, SUB};
use rayon::prelude::*;
use sdfray_eval::{BatchEvaluator, IntervalEvaluator};
use sdfray_shape::watch::Watch;
use sdfray_shape::Aabb;
use sdfray_tape::Tape;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Nodes of a brick.
const NODES: usize = BRICK * BRICK * BRICK;

/// Blocks of [`SUB`]³ nodes per side of a brick.
const BLOCKS: usize = BRICK / SUB;

// The bound flags of a brick's blocks are the bits of one `u64`.
const _: () = assert!(BLOCKS * BLOCKS * BLOCKS <= 64);

/// Nodes per side of a brick's window: its own and one more on its upper
/// sides.
pub(crate) const SIDE: usize = BRICK + 1;

/// One brick of the sparse grid.
pub(crate) struct Brick {
    /// The tape simplified over the brick grown by one cell on its upper
    /// sides; `None` where the full tape serves.
    pub(crate) tape: Option<Tape>,
    /// Whether the bound proved every node of the grown brick (see
    /// [`NodeGrid::proven`]): the brick owns no crossed edge and no active
    /// cell.
    pub(crate) proven: bool,
    /// The value of every node when `values` is empty (a brick proved by
    /// its bound).
    fill: f32,
    /// Bit per block of [`SUB`]³ nodes (x fastest) whose values are a bound
    /// standing for the field.
    bound: u64,
    /// The node values, [`BRICK`]³ with x fastest (nodes past the grid's end
    /// unused), or empty.
    values: Vec<f32>,
}

impl Brick {
    /// The value of local node `l` (`i + BRICK·(j + BRICK·k)`).
    #[inline]
    fn value(&self, l: usize) -> f32 {
        if self.values.is_empty() {
            self.fill
        } else {
            self.values[l]
        }
    }

    /// Whether local node `[i, j, k]`'s value is only a bound.
    #[inline]
    fn is_bound(&self, [i, j, k]: [usize; 3]) -> bool {
        let b = i / SUB + BLOCKS * (j / SUB + BLOCKS * (k / SUB));
        self.bound & (1 << b) != 0
    }
}

/// The sparse grid: the bricks, x fastest.
pub(crate) struct Bricks {
    pub(crate) per_axis: [usize; 3],
    pub(crate) bricks: Vec<Brick>,
}

impl Bricks {
    /// Evaluates the grid's nodes brick by brick (step 1 of
    /// [`crate::march`]), keeping the values of the bricks not proved by
    /// their bound.
    ///
    /// Before any brick's values are allocated, the bricks' own bounds are
    /// taken once (a cheap pass, about a sixtieth of the bounds of their
    /// blocks that follow) and the grid is refused when the bricks they do
    /// not prove would take more than `memory_limit` bytes
    /// ([`MeshError::TooLarge`], with the estimate).
    pub(crate) fn evaluate(
        grid: &NodeGrid,
        tape: &Tape,
        memory_limit: u64,
        progress: &dyn Watch,
    ) -> Result<Bricks> {
        check_memory(grid, tape, memory_limit)?;
        let [nx, ny, nz] = grid.dims;
        let per_axis = grid.dims.map(|d| d.div_ceil(BRICK));
        let count = per_axis[0] * per_axis[1] * per_axis[2];
        let prune = tape.choice_count() > 0 || !tape.blobs().is_empty();
        let done = AtomicUsize::new(0);
        let stopped = AtomicBool::new(false);
        let bricks: Vec<Brick> = (0..count)
            .into_par_iter()
            .map_init(
                || {
                    (
                        BatchEvaluator::new(tape),
                        IntervalEvaluator::new(tape),
                        IntervalEvaluator::new(tape),
                        Vec::new(),
                        [(); 4].map(|_| Vec::with_capacity(NODES)),
                        Vec::with_capacity(NODES),
                    )
                },
                |(eval, interval, sub, choices, scratch, at), b| {
                    let empty = Brick {
                        tape: None,
                        proven: true,
                        fill: 1.0,
                        bound: u64::MAX,
                        values: Vec::new(),
                    };
                    if stopped.load(Ordering::Relaxed) {
                        return empty;
                    }
                    if progress.stop() {
                        stopped.store(true, Ordering::Relaxed);
                        return empty;
                    }
                    let i0 = b % per_axis[0] * BRICK;
                    let j0 = b / per_axis[0] % per_axis[1] * BRICK;
                    let k0 = b / (per_axis[0] * per_axis[1]) * BRICK;
                    let (i1, j1, k1) = (
                        (i0 + BRICK).min(nx),
                        (j0 + BRICK).min(ny),
                        (k0 + BRICK).min(nz),
                    );
                    let lo = grid.node([i0, j0, k0]);
                    let hi = grid.node([i1 - 1, j1 - 1, k1 - 1]);
                    // The bound and the tape hold one cell beyond the
                    // brick's upper faces too: on its nodes' edges.
                    let far = grid.node([i1.min(nx - 1), j1.min(ny - 1), k1.min(nz - 1)]);
                    let range = interval.eval_box_choices(tape, &Aabb::new(lo, far), choices);
                    let brick = if let Some(v) = grid.proven(range, lo, hi) {
                        // Proved over the grown box too, so that the scans
                        // may pass over it, unless the clip turns the far
                        // nodes outside (the region's last node).
                        let grown_inside = far.cmplt(grid.clip.max).all();
                        Brick {
                            tape: None,
                            proven: v > 0.0 || grown_inside,
                            fill: v,
                            bound: u64::MAX,
                            values: Vec::new(),
                        }
                    } else {
                        let local = if prune {
                            let local = tape.simplify_in(choices, interval.blob_regions());
                            eval.set_tape(&local);
                            sub.set_tape(&local);
                            (local.len() < tape.len()).then_some(local)
                        } else {
                            None
                        };
                        let mut values = vec![0f32; NODES];
                        let mut bound = 0u64;
                        grid.fill_brick(
                            [i0, j0, k0],
                            [i1, j1, k1],
                            sub,
                            eval,
                            scratch,
                            at,
                            &mut values,
                            |j, k| (j - j0) * BRICK + (k - k0) * BRICK * BRICK,
                            |si, sj, sk| {
                                let block = (si - i0) / SUB
                                    + BLOCKS * ((sj - j0) / SUB + BLOCKS * ((sk - k0) / SUB));
                                bound |= 1 << block;
                            },
                        );
                        Brick {
                            tape: local,
                            proven: false,
                            fill: 0.0,
                            bound,
                            values,
                        }
                    };
                    let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                    progress.progress(0.6 * n as f32 / count as f32);
                    brick
                },
            )
            .collect();
        if stopped.into_inner() {
            return Err(MeshError::Cancelled);
        }
        let grid_bricks = Bricks { per_axis, bricks };
        grid_bricks.check_finite(grid)?;
        Ok(grid_bricks)
    }

    /// The lowest and the highest node of brick `b`, and the node one cell
    /// beyond the highest (clamped to the grid) up to which its bound and
    /// tape must hold.
    fn corners(grid: &NodeGrid, per_axis: [usize; 3], b: usize) -> ([usize; 3], [usize; 3]) {
        let lo = [
            b % per_axis[0] * BRICK,
            b / per_axis[0] % per_axis[1] * BRICK,
            b / (per_axis[0] * per_axis[1]) * BRICK,
        ];
        (lo, [0, 1, 2].map(|a| (lo[a] + BRICK).min(grid.dims[a])))
    }

    /// Refuses a node value that is not finite, naming the first such node
    /// in index order (x fastest), as the dense grid does.
    fn check_finite(&self, grid: &NodeGrid) -> Result<()> {
        let [nx, ny, nz] = grid.dims;
        let first = self
            .bricks
            .par_iter()
            .enumerate()
            .filter_map(|(b, brick)| {
                let finite = if brick.values.is_empty() {
                    brick.fill.is_finite()
                } else {
                    brick.values.iter().fold(true, |ok, v| ok & v.is_finite())
                };
                if finite {
                    return None;
                }
                let [i0, j0, k0] = self.origin(b);
                let mut best: Option<(usize, f32)> = None;
                for k in k0..(k0 + BRICK).min(nz) {
                    for j in j0..(j0 + BRICK).min(ny) {
                        for i in i0..(i0 + BRICK).min(nx) {
                            let l = (i - i0) + BRICK * ((j - j0) + BRICK * (k - k0));
                            let v = brick.value(l);
                            let n = i + nx * (j + ny * k);
                            if !v.is_finite() && best.is_none_or(|(m, _)| n < m) {
                                best = Some((n, v));
                            }
                        }
                    }
                }
                best
            })
            .min_by_key(|&(n, _)| n);
        if let Some((n, value)) = first {
            let p = grid.node(grid.unindex(n));
            return Err(MeshError::NotFinite {
                x: p.x,
                y: p.y,
                z: p.z,
                value,
            });
        }
        Ok(())
    }

    /// The lowest node of brick `b`.
    pub(crate) fn origin(&self, b: usize) -> [usize; 3] {
        let [px, py, _] = self.per_axis;
        [b % px * BRICK, b / px % py * BRICK, b / (px * py) * BRICK]
    }

    /// The brick holding node `[i, j, k]` of the grid, and the node's local
    /// index in it.
    #[inline]
    pub(crate) fn locate(&self, [i, j, k]: [usize; 3]) -> (usize, usize) {
        let [px, py, _] = self.per_axis;
        let b = i / BRICK + px * (j / BRICK + py * (k / BRICK));
        (b, local_index([i % BRICK, j % BRICK, k % BRICK]))
    }
}

/// Refuses a sparse grid whose kept bricks' values (those the bricks' own
/// bounds do not prove) and brick records would exceed `limit` bytes.
fn check_memory(grid: &NodeGrid, tape: &Tape, limit: u64) -> Result<()> {
    let per_axis = grid.dims.map(|d| d.div_ceil(BRICK));
    let count = per_axis
        .iter()
        .try_fold(1u64, |n, &d| n.checked_mul(d as u64));
    let record = std::mem::size_of::<Brick>() as u64;
    let refuse = |kept: u64, count: u64| {
        let needed = kept
            .checked_mul((NODES * std::mem::size_of::<f32>()) as u64)
            .and_then(|v| v.checked_add(count.checked_mul(record)?))
            .unwrap_or(u64::MAX);
        if needed <= limit && usize::try_from(needed).is_ok() {
            return Ok(());
        }
        Err(MeshError::TooLarge {
            nx: grid.dims[0] as u64,
            ny: grid.dims[1] as u64,
            nz: grid.dims[2] as u64,
            kept: format!(
                " ({kept} of its {count} bricks of {BRICK}³ nodes, those its bound does not prove)"
            ),
            needed_bytes: needed,
            needed: crate::error::human_bytes(needed),
            limit: crate::error::human_bytes(limit),
        })
    };
    let Some(count) = count else {
        return refuse(u64::MAX, u64::MAX);
    };
    // The records alone, before the pass that needs one flag per brick.
    refuse(0, count)?;
    let count = count as usize;
    let [nx, ny, nz] = grid.dims;
    let kept = (0..count)
        .into_par_iter()
        .map_init(
            || (IntervalEvaluator::new(tape), Vec::new()),
            |(interval, choices), b| {
                let (lo, hi) = Bricks::corners(grid, per_axis, b);
                let far = grid.node([hi[0].min(nx - 1), hi[1].min(ny - 1), hi[2].min(nz - 1)]);
                let (lo, top) = (grid.node(lo), grid.node(hi.map(|h| h - 1)));
                let range = interval.eval_box_choices(tape, &Aabb::new(lo, far), choices);
                u64::from(grid.proven(range, lo, top).is_none())
            },
        )
        .sum::<u64>();
    refuse(kept, count as u64)
}

/// The local index of a node within its brick.
#[inline]
pub(crate) fn local_index([i, j, k]: [usize; 3]) -> usize {
    i + BRICK * (j + BRICK * k)
}

/// The nodes of one brick's window ([`SIDE`]³: its own and those of its
/// upper faces), read from the sparse grid: values, signs as bit rows, and
/// which values are bounds.
pub(crate) struct Window {
    /// The window's lowest node in the grid.
    pub(crate) origin: [usize; 3],
    /// Nodes of the window within the grid, per axis (≤ [`SIDE`]).
    pub(crate) len: [usize; 3],
    /// Values, x fastest, stride [`SIDE`].
    pub(crate) values: Vec<f32>,
    /// Per row (j + SIDE·k), bit i set when node i is inside.
    pub(crate) inside: Vec<u32>,
    /// Per row, bit i set when node i's value is only a bound.
    pub(crate) bound: Vec<u32>,
}

impl Default for Window {
    fn default() -> Self {
        Window {
            origin: [0; 3],
            len: [0; 3],
            values: vec![0.0; SIDE * SIDE * SIDE],
            inside: vec![0; SIDE * SIDE],
            bound: vec![0; SIDE * SIDE],
        }
    }
}

impl Window {
    /// Reads brick `b`'s window from `grid`.
    pub(crate) fn load(&mut self, grid: &NodeGrid, bricks: &Bricks, b: usize) {
        let origin = bricks.origin(b);
        self.origin = origin;
        self.len = [0, 1, 2].map(|a| (grid.dims[a] - origin[a]).min(SIDE));
        let [lx, ly, lz] = self.len;
        for k in 0..lz {
            for j in 0..ly {
                let row = j + SIDE * k;
                let (mut inside, mut bound) = (0u32, 0u32);
                // The row's own part and, past the brick's x side, the
                // neighbour's first node.
                let mut i = 0;
                while i < lx {
                    let g = [origin[0] + i, origin[1] + j, origin[2] + k];
                    let (nb, l) = bricks.locate(g);
                    let brick = &bricks.bricks[nb];
                    let run = (BRICK - g[0] % BRICK).min(lx - i);
                    let local = [g[0] % BRICK, g[1] % BRICK, g[2] % BRICK];
                    let out = &mut self.values[row * SIDE + i..row * SIDE + i + run];
                    if brick.values.is_empty() {
                        out.fill(brick.fill);
                        bound |= ((1u32 << run) - 1) << i;
                    } else {
                        out.copy_from_slice(&brick.values[l..l + run]);
                        for x in 0..run {
                            let at = [local[0] + x, local[1], local[2]];
                            bound |= u32::from(brick.is_bound(at)) << (i + x);
                        }
                    }
                    for (x, &v) in out.iter().enumerate() {
                        inside |= u32::from(crate::edges::inside(v)) << (i + x);
                    }
                    i += run;
                }
                self.inside[row] = inside;
                self.bound[row] = bound;
            }
        }
    }

    /// The value of window node `[i, j, k]`.
    #[inline]
    pub(crate) fn value(&self, [i, j, k]: [usize; 3]) -> f32 {
        self.values[i + SIDE * (j + SIDE * k)]
    }

    /// Whether window node `[i, j, k]`'s value is only a bound.
    #[inline]
    pub(crate) fn is_bound(&self, [i, j, k]: [usize; 3]) -> bool {
        self.bound[j + SIDE * k] & (1 << i) != 0
    }
}
