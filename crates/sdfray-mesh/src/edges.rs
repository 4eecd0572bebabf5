//! The crossed grid edges and active cells of a grid of node values, shared
//! by dual contouring ([`crate::dual`]) and marching cubes
//! ([`crate::cubes`]): one pass over the nodes, layer by layer in parallel,
//! that names each grid edge along an axis whose nodes disagree in sign
//! (lowest node × 7 + direction − 1, as marching tetrahedra names its
//! edges) and hands each cell whose corners disagree to the algorithm.

use crate::error::{MeshError, Result};
use crate::march::{NodeGrid, BRICK};
use rayon::prelude::*;

/// Whether a node value counts as inside: negative. 0 counts as outside,
/// the same everywhere, so a node on the surface cannot open a hole.
#[inline]
pub(crate) fn inside(value: f32) -> bool {
    value < 0.0
}

/// The crossed edges of a grid and the algorithm's records of its active
/// cells, layer by layer.
pub(crate) struct Crossings<T> {
    /// By node, the axes along which its edges are crossed (bit per axis).
    bits: Vec<u8>,
    /// Per layer of nodes (k), the records of its active cells in index order.
    pub(crate) cells: Vec<Vec<T>>,
    /// The crossed edges' names in index order.
    pub(crate) names: Vec<u64>,
    /// By node, the index of its first crossed edge (0 and never read for
    /// a node without one: zeroed memory that such nodes leave untouched).
    first_edge: Vec<u32>,
}

impl<T: Send + Sync> Crossings<T> {
    /// Scans the grid; `cell(node, mask, corner values)` makes the record of
    /// the active cell with lowest node `node` and inside mask `mask` (bit c
    /// for corner c = x + 2y + 4z), or none.
    pub(crate) fn scan(
        grid: &NodeGrid,
        values: &[f32],
        cell: impl Fn(usize, u8, &[f32; 8]) -> Option<T> + Sync,
    ) -> Result<Self> {
        let [nx, ny, nz] = grid.dims;
        let slab = nx * ny;
        let mut bits = vec![0u8; values.len()];
        let layers: Vec<(Vec<T>, Vec<u64>)> = bits
            .par_chunks_mut(slab)
            .enumerate()
            .map(|(k, bits)| {
                let (mut cells, mut names) = (Vec::new(), Vec::new());
                for j in 0..ny {
                    let mut i = 0;
                    while i < nx {
                        let n = i + j * nx + k * slab;
                        // A brick proved by its bound holds no crossed edge
                        // and no active cell: its row of nodes is passed over.
                        if i % BRICK == 0 && grid.is_proven([i, j, k]) {
                            i += BRICK;
                            continue;
                        }
                        // A run of cells whose four rows of corners agree in
                        // sign has no crossed edge and no active cell: its
                        // nodes keep no bits.
                        if i % RUN == 0 && i + 1 < nx && j + 1 < ny && k + 1 < nz {
                            let end = (i + RUN).min(nx - 1);
                            if uniform(values, n, end - i + 1, nx, slab) {
                                i = end;
                                continue;
                            }
                        }
                        let b = if i + 1 < nx && j + 1 < ny && k + 1 < nz {
                            // The cell's corners hold the node's neighbours
                            // along each axis (corners 1, 2 and 4).
                            let mut corner = [0f32; 8];
                            let mut mask = 0u8;
                            for (c, v) in corner.iter_mut().enumerate() {
                                *v = values[n + (c & 1) + ((c >> 1) & 1) * nx + (c >> 2) * slab];
                                mask |= u8::from(inside(*v)) << c;
                            }
                            if mask == 0 || mask == 0xff {
                                i += 1;
                                continue;
                            }
                            if let Some(record) = cell(n, mask, &corner) {
                                cells.push(record);
                            }
                            let s = mask & 1;
                            u8::from((mask >> 1) & 1 != s)
                                | u8::from((mask >> 2) & 1 != s) << 1
                                | u8::from((mask >> 4) & 1 != s) << 2
                        } else {
                            crossed_bits(grid, values, n)
                        };
                        if b != 0 {
                            bits[n - k * slab] = b;
                        }
                        for axis in 0..3 {
                            if b & (1 << axis) != 0 {
                                names.push(n as u64 * 7 + (1u64 << axis) - 1);
                            }
                        }
                        i += 1;
                    }
                }
                (cells, names)
            })
            .collect();
        let edge_count: usize = layers.iter().map(|(_, names)| names.len()).sum();
        if edge_count > u32::MAX as usize {
            return Err(MeshError::TooManyVertices(edge_count as u64));
        }
        let mut first_edge = vec![0u32; values.len()];
        let mut offsets = Vec::with_capacity(nz);
        let mut e = 0u32;
        for (_, names) in &layers {
            offsets.push(e);
            e += names.len() as u32;
        }
        first_edge
            .par_chunks_mut(slab)
            .zip(layers.par_iter().zip(offsets))
            .enumerate()
            .for_each(|(k, (fe, ((_, names), mut e)))| {
                let mut last = usize::MAX;
                for &name in names {
                    let n = (name / 7) as usize;
                    if n != last {
                        fe[n - k * slab] = e;
                        last = n;
                    }
                    e += 1;
                }
            });
        let (cells, names): (Vec<_>, Vec<_>) = layers.into_iter().unzip();
        Ok(Crossings {
            bits,
            cells,
            names: names.concat(),
            first_edge,
        })
    }
}

impl<T> Crossings<T> {
    /// The index in [`Self::names`] of the crossed edge from `node` along
    /// `axis` (which must be crossed).
    #[inline]
    pub(crate) fn edge(&self, node: usize, axis: usize) -> usize {
        let below = self.bits[node] & ((1 << axis) - 1);
        self.first_edge[node] as usize + below.count_ones() as usize
    }
}

/// Cells per run that [`Crossings::scan`] first checks for a common sign.
const RUN: usize = 16;

/// Whether the `len` nodes from `n` along x, and those of the rows above it
/// along y, z and both, all count as inside or all as outside.
#[inline]
fn uniform(values: &[f32], n: usize, len: usize, nx: usize, slab: usize) -> bool {
    let count = |from: usize| {
        values[from..from + len]
            .iter()
            .map(|&v| usize::from(inside(v)))
            .sum::<usize>()
    };
    let inside_nodes = count(n) + count(n + nx) + count(n + slab) + count(n + nx + slab);
    inside_nodes == 0 || inside_nodes == 4 * len
}

/// The axes along which the edges from node `n` are crossed (bit per axis).
#[inline]
fn crossed_bits(grid: &NodeGrid, values: &[f32], n: usize) -> u8 {
    let [nx, ny, nz] = grid.dims;
    let [i, j, k] = grid.unindex(n);
    let s = inside(values[n]);
    let step = [1, nx, nx * ny];
    let mut bits = 0;
    for (axis, ok) in [i + 1 < nx, j + 1 < ny, k + 1 < nz].into_iter().enumerate() {
        if ok && inside(values[n + step[axis]]) != s {
            bits |= 1 << axis;
        }
    }
    bits
}
