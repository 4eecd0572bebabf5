//! Which node values count as inside, and (for the tests that check the
//! sparse grid against the dense one) the crossed grid edges and active
//! cells of the dense grid of node values, shared by dual contouring
//! ([`crate::dual`]) and marching cubes ([`crate::cubes`]): one pass over the nodes, layer by layer in parallel,
//! that names each grid edge along an axis whose nodes disagree in sign
//! (lowest node × 7 + direction − 1, as marching tetrahedra names its
//! edges) and hands each cell whose corners disagree to the algorithm.

#[cfg(test)]
use crate::error::{MeshError, Result};
#[cfg(test)]
use crate::march::{NodeGrid, BRICK};
#[cfg(test)]
use rayon::prelude::*;

/// Whether a node value counts as inside: negative. 0 counts as outside,
/// the same everywhere, so a node on the surface cannot open a hole.
#[inline]
pub(crate) fn inside(value: f32) -> bool {
    value < 0.0
}

/// The crossed edges of a grid and the algorithm's records of its active
/// cells, layer by layer.
#[cfg(test)]
pub(crate) struct Crossings<T> {
    /// Per layer of nodes (k), the records of its active cells in index order.
    pub(crate) cells: Vec<Vec<T>>,
    /// The crossed edges' names in index order.
    pub(crate) names: Vec<u64>,
    /// By row of nodes (j + ny·k), the index in `names` of its first
    /// crossed edge; one more entry at the end. A row holds few crossed
    /// edges, so one is found by a binary search within its row, and no
    /// array as large as the grid is needed.
    row_start: Vec<u32>,
    /// Nodes per row.
    nx: usize,
}

#[cfg(test)]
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
        let layers: Vec<(Vec<T>, Vec<u64>, Vec<u32>)> = (0..nz)
            .into_par_iter()
            .map(|k| {
                let (mut cells, mut names) = (Vec::new(), Vec::new());
                let mut rows = Vec::with_capacity(ny);
                for j in 0..ny {
                    rows.push(names.len() as u32);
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
                        // sign has no crossed edge and no active cell.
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
                        for axis in 0..3 {
                            if b & (1 << axis) != 0 {
                                names.push(n as u64 * 7 + (1u64 << axis) - 1);
                            }
                        }
                        i += 1;
                    }
                }
                (cells, names, rows)
            })
            .collect();
        let edge_count: usize = layers.iter().map(|(_, names, _)| names.len()).sum();
        if edge_count > u32::MAX as usize {
            return Err(MeshError::TooManyVertices(edge_count as u64));
        }
        let mut row_start = Vec::with_capacity(ny * nz + 1);
        let mut e = 0u32;
        for (_, names, rows) in &layers {
            row_start.extend(rows.iter().map(|&r| e + r));
            e += names.len() as u32;
        }
        row_start.push(e);
        let mut cells = Vec::with_capacity(nz);
        let mut names = Vec::with_capacity(edge_count);
        for (c, n, _) in layers {
            cells.push(c);
            names.extend(n);
        }
        Ok(Crossings {
            cells,
            names,
            row_start,
            nx,
        })
    }
}

#[cfg(test)]
impl<T> Crossings<T> {
    /// The index in [`Self::names`] of the crossed edge from `node` along
    /// `axis` (which must be crossed).
    #[inline]
    pub(crate) fn edge(&self, node: usize, axis: usize) -> usize {
        let row = node / self.nx;
        let (from, to) = (
            self.row_start[row] as usize,
            self.row_start[row + 1] as usize,
        );
        let name = node as u64 * 7 + (1u64 << axis) - 1;
        let at = self.names[from..to]
            .binary_search(&name)
            .expect("the edge is crossed");
        from + at
    }
}

/// Cells per run that [`Crossings::scan`] first checks for a common sign.
#[cfg(test)]
const RUN: usize = 16;

/// Whether the `len` nodes from `n` along x, and those of the rows above it
/// along y, z and both, all count as inside or all as outside.
#[cfg(test)]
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
#[cfg(test)]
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
