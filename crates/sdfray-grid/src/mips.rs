//! Mip pyramids of distance bounds (Claybook-style, see `techniques.md` §6 of
//! the project): level 0 is the sampled field, each coarser level doubles the
//! voxel size and stores its own clamped **lower bound** of the distance, so a
//! tracer can take long certified steps far from the surface.
//!
//! Building the coarse levels of a fine level with node values `vᵢ`:
//!
//! 1. A fine cell is *free* (holds no surface) when its corners share a strict
//!    sign (so the interpolant `F` has no zero in it) and the balls of radius
//!    `|vᵢ|` around its corners cover it: every `|vᵢ| > (√3/2)·h`. Every point
//!    of a cell lies within `(√3/2)·h` of one of its corners.
//! 2. Seeds: the corners of the fine cells that are not free. Every surface
//!    point (of the sampled distance and of `F`) lies in such a cell, so the
//!    distance to the surface is at least `dist(x, seeds) − (√3/2)·h`.
//! 3. One eikonal solve on the fine grid ([`Eikonal`]; seeded from the fine
//!    level near the surface, propagated beyond its clamped band) gives the
//!    distance `u` to the seeds, overestimated by at most `E`, so
//!    `u − E − (√3/2)·h` is a lower bound at every fine node.
//! 4. A coarse node is a fine node (or lies outside the fine box, where the
//!    bound is `√(a² + b²)` from the nearest box node's bound b): it takes that
//!    bound with the fine node's sign, quantized toward zero and clamped to
//!    `±k·H` in its own voxel size H.
//!
//! Solving once at the fine resolution keeps the loss of every level to
//! `(√3/2)·h + E` at its nodes (plus the `(√3/2)·H` of trilinear sampling),
//! instead of a few coarse voxels, which matters when each level is clamped
//! to `k = 4` of its voxels. The max over levels of valid lower bounds is a
//! valid lower bound, so the tracer ([`crate::trace_grid`]) may read any level.
//! This module does not trace and does not read files.

use crate::eikonal::{seed_distance, Eikonal};
use crate::error::{GridError, Result};
use crate::grid::{Grid, HALF_DIAGONAL};
use glam::Vec3;
use rayon::prelude::*;
use sdfray_shape::{Aabb, Exactness, GridField};

/// Most levels of a pyramid, the fine one included.
pub const MAX_LEVELS: usize = 16;

/// Nodes on the longest axis of the coarsest level built automatically.
pub const AUTO_COARSEST: usize = 16;

/// How many coarse levels to build, and with which solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MipOptions {
    /// Coarse levels to add; `None` adds levels until the coarsest has at most
    /// [`AUTO_COARSEST`] nodes on its longest axis (coarser ones would rarely
    /// certify a step of one of their voxels inside the box).
    pub levels: Option<usize>,
    pub solver: Eikonal,
}

impl Default for MipOptions {
    fn default() -> Self {
        MipOptions {
            levels: None,
            solver: Eikonal::ExactTransform,
        }
    }
}

/// A fine grid and its coarse bound levels (`levels()[0]` is the field).
#[derive(Debug, Clone, PartialEq)]
pub struct GridMips {
    levels: Vec<Grid>,
}

/// The node counts of the level above one of `dims` nodes.
#[must_use]
pub fn coarser_dims(dims: [usize; 3]) -> [usize; 3] {
    dims.map(|n| (n - 1).div_ceil(2) + 1)
}

impl GridMips {
    /// A pyramid of the fine grid alone (no coarse levels).
    #[must_use]
    pub fn single(fine: Grid) -> GridMips {
        GridMips { levels: vec![fine] }
    }

    /// Builds coarse levels over `fine` (see the module documentation).
    pub fn build(fine: Grid, options: &MipOptions) -> Result<GridMips> {
        let wanted = match options.levels {
            Some(n) if n + 1 > MAX_LEVELS => {
                return Err(GridError::InvalidParameter(format!(
                    "at most {} coarse levels (asked for {n})",
                    MAX_LEVELS - 1
                )));
            }
            Some(n) => n,
            None => {
                let mut dims = fine.dims();
                let mut n = 0;
                while dims.iter().copied().max().unwrap_or(0) > AUTO_COARSEST && n + 1 < MAX_LEVELS
                {
                    dims = coarser_dims(dims);
                    n += 1;
                }
                n
            }
        };
        if wanted == 0 {
            return Ok(GridMips::single(fine));
        }
        let bounds = fine_distance_bounds(&fine, options.solver);
        let mut levels = Vec::with_capacity(wanted + 1);
        for level in 1..=wanted {
            levels.push(coarse_level(&fine, &bounds, level)?);
        }
        levels.insert(0, fine);
        Ok(GridMips { levels })
    }

    /// A pyramid from stored levels (file input): checks that each level has
    /// twice the voxel size of the one below, the same origin and the node counts
    /// of [`coarser_dims`], and the same storage and clamp.
    pub fn from_levels(levels: Vec<Grid>) -> Result<GridMips> {
        if levels.is_empty() || levels.len() > MAX_LEVELS {
            return Err(GridError::InvalidParameter(format!(
                "a pyramid has 1 to {MAX_LEVELS} levels (got {})",
                levels.len()
            )));
        }
        for pair in levels.windows(2) {
            let (fine, coarse) = (&pair[0], &pair[1]);
            let same_origin = (fine.origin() - coarse.origin()).abs().max_element()
                <= 1e-6 * (1.0 + fine.origin().abs().max_element());
            let doubled = (coarse.voxel() - 2.0 * fine.voxel()).abs() <= 1e-5 * coarse.voxel();
            if !same_origin
                || !doubled
                || coarse.dims() != coarser_dims(fine.dims())
                || coarse.storage() != fine.storage()
                || coarse.clamp_voxels().to_bits() != fine.clamp_voxels().to_bits()
            {
                return Err(GridError::InvalidParameter(
                    "mip levels do not nest (origin, doubled voxel size, node counts, storage and clamp must match)".into(),
                ));
            }
        }
        Ok(GridMips { levels })
    }

    /// The fine level (the field).
    #[must_use]
    pub fn fine(&self) -> &Grid {
        &self.levels[0]
    }

    /// All levels, fine first.
    #[must_use]
    pub fn levels(&self) -> &[Grid] {
        &self.levels
    }

    #[must_use]
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Bytes held by all levels.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        self.levels.iter().map(Grid::memory_bytes).sum()
    }

    /// The best lower bound of the unsigned distance at `p` over all levels.
    #[must_use]
    pub fn distance_lower_bound(&self, p: Vec3) -> f32 {
        self.levels
            .iter()
            .map(|l| l.distance_lower_bound(p))
            .fold(0.0, f32::max)
    }

    /// One line naming every level's node counts (`"grid 257×251×198 u8 … ; levels 257×251×198, 129×126×100, …"`).
    #[must_use]
    pub fn describe_levels(&self) -> String {
        let dims: Vec<String> = self
            .levels
            .iter()
            .map(|l| {
                let [x, y, z] = l.dims();
                format!("{x}×{y}×{z}")
            })
            .collect();
        format!("{}; levels {}", self.fine().describe(), dims.join(", "))
    }

    /// The pyramid without its coarse levels.
    #[must_use]
    pub fn into_fine(mut self) -> Grid {
        self.levels.truncate(1);
        self.levels.pop().expect("the fine level")
    }
}

/// Lower bounds of the distance to the surface (of the sampled field and of
/// the interpolant) at every fine node, by steps 1–3 of the module documentation.
#[must_use]
pub fn fine_distance_bounds(fine: &Grid, solver: Eikonal) -> Vec<f32> {
    surface_distance_bounds(fine.dims(), fine.voxel(), solver, |c| fine.corners(c))
}

/// [`fine_distance_bounds`] over any grid of `dims` nodes spaced `voxel`,
/// given each cell's corner values (index `x + 2y + 4z`).
pub(crate) fn surface_distance_bounds(
    dims: [usize; 3],
    voxel: f32,
    solver: Eikonal,
    corners: impl Fn([usize; 3]) -> [f32; 8] + Sync,
) -> Vec<f32> {
    let cells = dims.map(|n| n - 1);
    let margin = HALF_DIAGONAL * voxel;
    let not_free: Vec<bool> = (0..cells[0] * cells[1] * cells[2])
        .into_par_iter()
        .map(|c| {
            let v = corners([
                c % cells[0],
                (c / cells[0]) % cells[1],
                c / (cells[0] * cells[1]),
            ]);
            let covered = v.iter().all(|x| x.abs() > margin);
            let one_sign = v.iter().all(|&x| x > 0.0) || v.iter().all(|&x| x < 0.0);
            !(covered && one_sign)
        })
        .collect();
    let seeds: Vec<bool> = (0..dims[0] * dims[1] * dims[2])
        .into_par_iter()
        .map(|n| {
            let p = [
                n % dims[0],
                (n / dims[0]) % dims[1],
                n / (dims[0] * dims[1]),
            ];
            (0..8).any(|s| {
                let mut c = [0usize; 3];
                for a in 0..3 {
                    let off = (s >> a) & 1;
                    if p[a] < off || p[a] - off >= cells[a] {
                        return false;
                    }
                    c[a] = p[a] - off;
                }
                not_free[c[0] + cells[0] * (c[1] + cells[1] * c[2])]
            })
        })
        .collect();
    drop(not_free);
    let solved = seed_distance(dims, voxel, &seeds, solver);
    let shrink = solved.excess + margin;
    let mut bounds = solved.distance;
    bounds
        .par_iter_mut()
        .for_each(|u| *u = (*u - shrink).max(0.0));
    bounds
}

/// Level `level` (≥ 1) from the fine grid and its node bounds.
fn coarse_level(fine: &Grid, bounds: &[f32], level: usize) -> Result<Grid> {
    let fdims = fine.dims();
    let mut dims = fdims;
    for _ in 0..level {
        dims = coarser_dims(dims);
    }
    let stride = 1usize << level;
    let voxel = fine.voxel() * stride as f32;
    let h = fine.voxel();
    let values: Vec<f32> = (0..dims[0] * dims[1] * dims[2])
        .into_par_iter()
        .map(|n| {
            let p = [
                n % dims[0],
                (n / dims[0]) % dims[1],
                n / (dims[0] * dims[1]),
            ];
            let f = p.map(|x| x * stride);
            // The nearest fine node (the clamp to the box) and the distance to it.
            let c = [0, 1, 2].map(|a| f[a].min(fdims[a] - 1));
            let a2: f32 = (0..3).map(|a| ((f[a] - c[a]) as f32 * h).powi(2)).sum();
            let b = bounds[c[0] + fdims[0] * (c[1] + fdims[1] * c[2])];
            if a2 > 0.0 {
                // Outside the fine box the distance is positive.
                return (a2 + b * b).sqrt();
            }
            let v = fine.node(c);
            if v == 0.0 {
                0.0
            } else {
                v.signum() * b
            }
        })
        .collect();
    Grid::from_values(
        fine.origin(),
        voxel,
        dims,
        &values,
        fine.storage(),
        fine.clamp_voxels(),
    )
}

impl GridField for GridMips {
    fn value(&self, p: Vec3) -> f32 {
        self.fine().value(p)
    }
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        self.fine().value_gradient(p)
    }
    fn range(&self, region: &Aabb) -> (f32, f32) {
        self.fine().range_over(region)
    }
    fn slope(&self, region: &Aabb) -> f32 {
        self.fine().slope_over(region)
    }
    fn bounds(&self) -> Aabb {
        self.fine().bounds()
    }
    fn lipschitz(&self) -> f32 {
        self.fine().lipschitz()
    }
    fn exactness(&self) -> Exactness {
        Exactness::Bound
    }
    fn describe(&self) -> String {
        format!(
            "{}, {} mip levels",
            self.fine().describe(),
            self.levels.len()
        )
    }
    fn to_bytes(&self) -> Option<Vec<u8>> {
        Some(GridMips::to_bytes(self))
    }
}
