//! One dense grid of distances: nodes at cell corners over a box, sampled
//! trilinearly, with the bounds a tracer and an interval evaluator need.
//!
//! The field of a [`Grid`] is the **trilinear interpolant** `F` of its node
//! values inside the box, and outside it `φ(a, g)` where `a` is the distance to
//! the box and `g = F(clamp(p))` the value at the nearest box point:
//! `φ = √(a² + g²)` for `g ≥ 0` (a valid lower bound of the distance to a
//! surface inside the box, since `|p − s|² ≥ a² + |c − s|²` for the projection
//! `c` of `p` on a convex box) and `φ = g + a` for `g < 0` (only where the
//! surface crosses the box, which bakes avoid by padding).
//!
//! Which queries subtract the conservative margin `m = (√3/2)·h` (the largest
//! amount by which a trilinear interpolant of 1-Lipschitz node values can exceed
//! the function, reached at a cell centre, by Jensen's inequality on
//! `Σ wᵢ|xᵢ − p|`):
//!
//! | query | margin |
//! |---|---|
//! | [`Grid::value`], [`Grid::value_gradient`] | none: the interpolant itself (its zero set is the rendered surface) |
//! | [`Grid::distance_lower_bound`] | `trilerp(|vᵢ|) − m`, a lower bound of the unsigned distance to the surface the nodes sample |
//! | [`GridField::range`] | node range of the overlapped cells widened by `± m`: contains the interpolant and, where nodes are not saturated, the sampled distance |
//! | [`GridField::slope`], [`Grid::lipschitz`] | none: exact per-cell bounds of `|∇F|` |
//!
//! This module knows nothing of mip levels ([`crate::GridMips`]) or files ([`crate::io`]).

use crate::error::{GridError, Result};
use crate::memory::human_bytes;
use crate::storage::{check_clamp, check_steps, Quantizer, Samples, Storage};
use glam::Vec3;
use rayon::prelude::*;
use sdfray_shape::{Aabb, Exactness, GridField};

/// Cells per brick side in the summaries that answer range and slope queries
/// over large boxes.
const BRICK: usize = 8;

/// Largest node count of one grid.
pub const MAX_NODES: u64 = 1 << 31;

/// `√3 / 2`.
pub(crate) const HALF_DIAGONAL: f32 = 0.866_025_4;

/// Largest number of cells scanned one by one by a range or slope query
/// before it falls back to brick summaries.
const DIRECT_SCAN_CELLS: usize = 512;

/// Per-brick minimum and maximum node value and largest cell slope.
#[derive(Debug, Clone, PartialEq)]
struct Bricks {
    counts: [usize; 3],
    min: Vec<f32>,
    max: Vec<f32>,
    slope: Vec<f32>,
    global_slope: f32,
}

/// A dense grid of distances (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    origin: Vec3,
    voxel: f32,
    inv_voxel: f32,
    dims: [usize; 3],
    clamp_voxels: f32,
    quantizer: Quantizer,
    samples: Samples,
    bricks: Bricks,
    boundary_negative: bool,
}

/// The trilinear interpolant of the corners `c` (index `x + 2y + 4z`) at `f ∈ [0,1]³`.
#[inline]
pub(crate) fn trilerp(c: &[f32; 8], f: Vec3) -> f32 {
    let x00 = c[0] + (c[1] - c[0]) * f.x;
    let x10 = c[2] + (c[3] - c[2]) * f.x;
    let x01 = c[4] + (c[5] - c[4]) * f.x;
    let x11 = c[6] + (c[7] - c[6]) * f.x;
    let y0 = x00 + (x10 - x00) * f.y;
    let y1 = x01 + (x11 - x01) * f.y;
    y0 + (y1 - y0) * f.z
}

/// The interpolant and its gradient in cell units (divide by h for world units).
#[inline]
pub(crate) fn trilerp_gradient(c: &[f32; 8], f: Vec3) -> (f32, Vec3) {
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let bilerp =
        |a: f32, b: f32, c2: f32, d: f32, u: f32, v: f32| lerp(lerp(a, b, u), lerp(c2, d, u), v);
    let dx = bilerp(c[1] - c[0], c[3] - c[2], c[5] - c[4], c[7] - c[6], f.y, f.z);
    let dy = bilerp(c[2] - c[0], c[3] - c[1], c[6] - c[4], c[7] - c[5], f.x, f.z);
    let dz = bilerp(c[4] - c[0], c[5] - c[1], c[6] - c[2], c[7] - c[3], f.x, f.y);
    (trilerp(c, f), Vec3::new(dx, dy, dz))
}

/// A bound of `|∇F|` over one cell (world units): each partial derivative is
/// bilinear in the other two coordinates, so its largest magnitude is at one of
/// the four edges along its axis.
#[inline]
pub(crate) fn cell_slope(c: &[f32; 8], inv_voxel: f32) -> f32 {
    let m4 = |a: f32, b: f32, c2: f32, d: f32| a.abs().max(b.abs()).max(c2.abs()).max(d.abs());
    let gx = m4(c[1] - c[0], c[3] - c[2], c[5] - c[4], c[7] - c[6]);
    let gy = m4(c[2] - c[0], c[3] - c[1], c[6] - c[4], c[7] - c[5]);
    let gz = m4(c[4] - c[0], c[5] - c[1], c[6] - c[2], c[7] - c[3]);
    (gx * gx + gy * gy + gz * gz).sqrt() * inv_voxel
}

/// The extension outside the box: `a` the distance to the box, `g` the value at
/// the nearest box point (see the module documentation). Increasing in both.
#[inline]
pub(crate) fn outside(a: f32, g: f32) -> f32 {
    if g >= 0.0 {
        (a * a + g * g).sqrt()
    } else {
        g + a
    }
}

/// Checks a grid's size: every axis ≥ 2 nodes, at most [`MAX_NODES`] nodes, and
/// `bytes_per_node · nodes ≤ limit_bytes`.
pub fn check_grid_size(dims: [u64; 3], bytes_per_node: u64, limit_bytes: u64) -> Result<()> {
    if dims.iter().any(|&n| n < 2) {
        return Err(GridError::InvalidParameter(format!(
            "a grid needs at least 2 nodes per axis (got {}×{}×{})",
            dims[0], dims[1], dims[2]
        )));
    }
    let nodes = dims[0]
        .checked_mul(dims[1])
        .and_then(|n| n.checked_mul(dims[2]));
    let needed = nodes.and_then(|n| n.checked_mul(bytes_per_node));
    let limit = match (nodes, needed) {
        (Some(n), Some(b)) if n <= MAX_NODES && b <= limit_bytes => return Ok(()),
        (Some(n), _) if n > MAX_NODES => "the limit of 2^31 nodes".to_string(),
        (None, _) => "the limit of 2^31 nodes".to_string(),
        _ => format!("the limit of {}", human_bytes(limit_bytes)),
    };
    let needed_bytes = needed.unwrap_or(u64::MAX);
    Err(GridError::TooLarge {
        nx: dims[0],
        ny: dims[1],
        nz: dims[2],
        needed_bytes,
        needed: human_bytes(needed_bytes),
        limit,
    })
}

impl Grid {
    /// A grid from node values in x-fastest order (`values[i + nx·(j + ny·k)]`
    /// at `origin + (i, j, k)·voxel`), stored as `storage` with values clamped to
    /// `±clamp_voxels·voxel` (use [`Storage::default_clamp_voxels`] or
    /// `f32::INFINITY` for floats).
    pub fn from_values(
        origin: Vec3,
        voxel: f32,
        dims: [usize; 3],
        values: &[f32],
        storage: Storage,
        clamp_voxels: f32,
    ) -> Result<Grid> {
        check_geometry(origin, voxel, dims)?;
        check_clamp(storage, clamp_voxels)?;
        check_steps(storage, voxel, clamp_voxels)?;
        let n = dims[0] * dims[1] * dims[2];
        if values.len() != n {
            return Err(GridError::InvalidParameter(format!(
                "{} values given for a {}×{}×{} grid ({n} nodes)",
                values.len(),
                dims[0],
                dims[1],
                dims[2]
            )));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(GridError::InvalidParameter(format!(
                "node value {i} is not a finite number ({})",
                values[i]
            )));
        }
        let quantizer = Quantizer::new(storage, voxel, clamp_voxels);
        let samples = quantizer.encode(values);
        Ok(Grid::assemble(
            origin,
            voxel,
            dims,
            clamp_voxels,
            quantizer,
            samples,
        ))
    }

    /// A grid sampling `f` at every node (in parallel).
    pub fn from_fn(
        origin: Vec3,
        voxel: f32,
        dims: [usize; 3],
        storage: Storage,
        clamp_voxels: f32,
        f: impl Fn(Vec3) -> f32 + Sync,
    ) -> Result<Grid> {
        check_geometry(origin, voxel, dims)?;
        let [nx, ny, _] = dims;
        let n = dims[0] * dims[1] * dims[2];
        let values: Vec<f32> = (0..n)
            .into_par_iter()
            .map(|i| {
                let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
                f(origin + Vec3::new(x as f32, y as f32, z as f32) * voxel)
            })
            .collect();
        Grid::from_values(origin, voxel, dims, &values, storage, clamp_voxels)
    }

    /// A grid from already-encoded samples (file input); checks everything.
    pub(crate) fn from_samples(
        origin: Vec3,
        voxel: f32,
        dims: [usize; 3],
        storage: Storage,
        clamp_voxels: f32,
        samples: Samples,
    ) -> Result<Grid> {
        check_geometry(origin, voxel, dims)?;
        check_clamp(storage, clamp_voxels)?;
        check_steps(storage, voxel, clamp_voxels)?;
        if samples.len() != dims[0] * dims[1] * dims[2] {
            return Err(GridError::InvalidParameter(
                "sample count does not match the dimensions".into(),
            ));
        }
        if !samples.all_finite() {
            return Err(GridError::InvalidParameter(
                "a node value is not a finite number".into(),
            ));
        }
        let quantizer = Quantizer::new(storage, voxel, clamp_voxels);
        Ok(Grid::assemble(
            origin,
            voxel,
            dims,
            clamp_voxels,
            quantizer,
            samples,
        ))
    }

    fn assemble(
        origin: Vec3,
        voxel: f32,
        dims: [usize; 3],
        clamp_voxels: f32,
        quantizer: Quantizer,
        samples: Samples,
    ) -> Grid {
        let mut grid = Grid {
            origin,
            voxel,
            inv_voxel: 1.0 / voxel,
            dims,
            clamp_voxels,
            quantizer,
            samples,
            bricks: Bricks {
                counts: [0; 3],
                min: Vec::new(),
                max: Vec::new(),
                slope: Vec::new(),
                global_slope: 0.0,
            },
            boundary_negative: false,
        };
        grid.bricks = grid.summarize();
        grid.boundary_negative = grid.any_boundary_negative();
        grid
    }

    // ---- geometry ----

    /// Nodes per axis.
    #[must_use]
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Cells per axis (`dims − 1`).
    #[must_use]
    pub fn cells(&self) -> [usize; 3] {
        self.dims.map(|n| n - 1)
    }

    /// The voxel size h (cells are cubes).
    #[must_use]
    pub fn voxel(&self) -> f32 {
        self.voxel
    }

    /// The position of node (0, 0, 0), the box minimum.
    #[must_use]
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// The box spanned by the nodes.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        let cells = self.cells();
        Aabb::new(
            self.origin,
            self.origin + Vec3::new(cells[0] as f32, cells[1] as f32, cells[2] as f32) * self.voxel,
        )
    }

    #[must_use]
    pub fn node_position(&self, index: [usize; 3]) -> Vec3 {
        self.origin + Vec3::new(index[0] as f32, index[1] as f32, index[2] as f32) * self.voxel
    }

    #[must_use]
    pub fn node_count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    #[must_use]
    pub fn storage(&self) -> Storage {
        self.quantizer.storage()
    }

    /// The clamp k in voxels (infinite: unclamped).
    #[must_use]
    pub fn clamp_voxels(&self) -> f32 {
        self.clamp_voxels
    }

    #[must_use]
    pub fn quantizer(&self) -> &Quantizer {
        &self.quantizer
    }

    /// The conservative margin `(√3/2)·h`.
    #[must_use]
    pub fn margin(&self) -> f32 {
        HALF_DIAGONAL * self.voxel
    }

    /// Bytes held: node values plus the brick summaries.
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        self.node_count() * self.storage().bytes_per_value()
            + (self.bricks.min.len() + self.bricks.max.len() + self.bricks.slope.len()) * 4
    }

    /// Whether some node on the box's faces is negative (the surface crosses the box).
    #[must_use]
    pub fn boundary_negative(&self) -> bool {
        self.boundary_negative
    }

    // ---- node access ----

    #[inline]
    pub(crate) fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// The decoded value of node `(i, j, k)`.
    #[must_use]
    pub fn node(&self, index: [usize; 3]) -> f32 {
        self.samples.get(
            self.quantizer.step(),
            self.index(index[0], index[1], index[2]),
        )
    }

    /// Every node value, decoded, x fastest.
    #[must_use]
    pub fn values(&self) -> Vec<f32> {
        self.samples.decode_all(self.quantizer.step())
    }

    pub(crate) fn samples(&self) -> &Samples {
        &self.samples
    }

    /// The eight corner values of cell `c` (index `x + 2y + 4z`).
    #[inline]
    pub(crate) fn corners(&self, c: [usize; 3]) -> [f32; 8] {
        let base = self.index(c[0], c[1], c[2]);
        let sy = self.dims[0];
        let sz = self.dims[0] * self.dims[1];
        self.samples.gather(
            self.quantizer.step(),
            [
                base,
                base + 1,
                base + sy,
                base + sy + 1,
                base + sz,
                base + sz + 1,
                base + sz + sy,
                base + sz + sy + 1,
            ],
        )
    }

    /// The cell holding `p` (clamped to the grid) and `p`'s coordinates in it
    /// (in `[0, 1]³` inside the box).
    #[inline]
    pub(crate) fn locate(&self, p: Vec3) -> ([usize; 3], Vec3) {
        let local = (p - self.origin) * self.inv_voxel;
        let mut cell = [0usize; 3];
        let mut frac = [0f32; 3];
        for a in 0..3 {
            let top = self.dims[a] - 2;
            // Truncation is the floor for the non-negative values kept here
            // (and avoids a libm call); NaN truncates to 0.
            let c = (local[a].max(0.0) as usize).min(top);
            cell[a] = c;
            frac[a] = local[a] - c as f32;
        }
        (cell, Vec3::from(frac))
    }

    /// The nearest point of the box and the distance to it.
    #[inline]
    fn clamp_to_box(&self, p: Vec3) -> (Vec3, f32) {
        let b = self.bounds();
        let c = p.clamp(b.min, b.max);
        (c, (p - c).length())
    }

    // ---- sampling ----

    /// The field at `p`: the trilinear interpolant inside the box, the
    /// extension `φ` outside (see the module documentation). No margin.
    #[must_use]
    pub fn value(&self, p: Vec3) -> f32 {
        let (c, a) = self.clamp_to_box(p);
        let (cell, f) = self.locate(c);
        let g = trilerp(&self.corners(cell), f);
        if a > 0.0 {
            outside(a, g)
        } else {
            g
        }
    }

    /// The field and its exact gradient (the interpolant's, world units).
    #[must_use]
    pub fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        let (c, a) = self.clamp_to_box(p);
        let (cell, f) = self.locate(c);
        let (g, grad_cell) = trilerp_gradient(&self.corners(cell), f);
        let grad = grad_cell * self.inv_voxel;
        if a <= 0.0 {
            return (g, grad);
        }
        // Outside: the clamped coordinates do not move with p.
        let b = self.bounds();
        let mut tangent = grad;
        for axis in 0..3 {
            if p[axis] < b.min[axis] || p[axis] > b.max[axis] {
                tangent[axis] = 0.0;
            }
        }
        let normal = (p - c) / a;
        let value = outside(a, g);
        if g >= 0.0 {
            (value, (normal * a + tangent * g) / value)
        } else {
            (value, normal + tangent)
        }
    }

    /// A lower bound of the unsigned distance from `p` to the surface the nodes
    /// sample, valid when every node value is a toward-zero lower bound of the
    /// distance at its node (as baking makes them): `max(0, trilerp(|vᵢ|) − m)`
    /// inside the box, `√(a² + b²)` outside with `b` the bound at the nearest box
    /// point (the surface lies in the box).
    #[must_use]
    pub fn distance_lower_bound(&self, p: Vec3) -> f32 {
        let (c, a) = self.clamp_to_box(p);
        let (cell, f) = self.locate(c);
        let b = self.cell_lower_bound(cell, f);
        if a > 0.0 {
            (a * a + b * b).sqrt()
        } else {
            b
        }
    }

    /// [`Grid::distance_lower_bound`] inside cell `cell` at local coordinates `f`.
    #[inline]
    pub(crate) fn cell_lower_bound(&self, cell: [usize; 3], f: Vec3) -> f32 {
        let c = self.corners(cell).map(f32::abs);
        (trilerp(&c, f) - self.margin()).max(0.0)
    }

    // ---- bounds ----

    /// A bound of `|∇F|` over cell `c`.
    #[must_use]
    pub fn cell_slope(&self, c: [usize; 3]) -> f32 {
        cell_slope(&self.corners(c), self.inv_voxel)
    }

    /// The global Lipschitz bound of the field, extension included.
    #[must_use]
    pub fn lipschitz(&self) -> f32 {
        self.extension_slope(self.bricks.global_slope)
    }

    /// The slope bound of the extension given the slope `inner` of the
    /// interpolant on the clamped region.
    fn extension_slope(&self, inner: f32) -> f32 {
        if self.boundary_negative {
            (1.0 + inner * inner).sqrt()
        } else {
            inner.max(1.0)
        }
    }

    /// The inclusive cell-index range overlapped by a box clamped to the grid.
    fn cell_span(&self, region: &Aabb) -> ([usize; 3], [usize; 3]) {
        let b = self.bounds();
        let lo = region.min.clamp(b.min, b.max);
        let hi = region.max.clamp(b.min, b.max);
        let mut c0 = [0usize; 3];
        let mut c1 = [0usize; 3];
        for a in 0..3 {
            let top = (self.dims[a] - 2) as f32;
            c0[a] = ((lo[a] - self.origin[a]) * self.inv_voxel)
                .floor()
                .clamp(0.0, top) as usize;
            c1[a] = ((hi[a] - self.origin[a]) * self.inv_voxel)
                .floor()
                .clamp(0.0, top) as usize;
        }
        (c0, c1)
    }

    /// Range of node values and largest slope over the cells of a span.
    fn span_summary(&self, c0: [usize; 3], c1: [usize; 3]) -> (f32, f32, f32) {
        let count: usize = (0..3).map(|a| c1[a] - c0[a] + 1).product();
        let (mut lo, mut hi, mut slope) = (f32::INFINITY, f32::NEG_INFINITY, 0f32);
        if count <= DIRECT_SCAN_CELLS {
            for k in c0[2]..=c1[2] {
                for j in c0[1]..=c1[1] {
                    for i in c0[0]..=c1[0] {
                        let c = self.corners([i, j, k]);
                        for v in c {
                            lo = lo.min(v);
                            hi = hi.max(v);
                        }
                        slope = slope.max(cell_slope(&c, self.inv_voxel));
                    }
                }
            }
        } else {
            let bc = self.bricks.counts;
            for bk in c0[2] / BRICK..=c1[2] / BRICK {
                for bj in c0[1] / BRICK..=c1[1] / BRICK {
                    for bi in c0[0] / BRICK..=c1[0] / BRICK {
                        let b = bi + bc[0] * (bj + bc[1] * bk);
                        lo = lo.min(self.bricks.min[b]);
                        hi = hi.max(self.bricks.max[b]);
                        slope = slope.max(self.bricks.slope[b]);
                    }
                }
            }
        }
        (lo, hi, slope)
    }

    /// Smallest and largest distance from points of `region` to the box.
    fn distance_span(&self, region: &Aabb) -> (f32, f32) {
        let b = self.bounds();
        let gap = |x: f32, a: usize| (b.min[a] - x).max(x - b.max[a]).max(0.0);
        let mut near = Vec3::ZERO;
        let mut far = Vec3::ZERO;
        for a in 0..3 {
            near[a] = (b.min[a] - region.max[a])
                .max(region.min[a] - b.max[a])
                .max(0.0);
            far[a] = gap(region.min[a], a).max(gap(region.max[a], a));
        }
        (near.length(), far.length())
    }

    /// A range holding every value of [`Grid::value`] over `region`, widened by
    /// the margin `± m` (see the module documentation).
    #[must_use]
    pub fn range_over(&self, region: &Aabb) -> (f32, f32) {
        if region.is_empty() || region.min.is_nan() || region.max.is_nan() {
            return (f32::NEG_INFINITY, f32::INFINITY);
        }
        let (c0, c1) = self.cell_span(region);
        let (lo, hi, _) = self.span_summary(c0, c1);
        let (a_near, a_far) = self.distance_span(region);
        let m = self.margin();
        (outside(a_near, lo) - m, outside(a_far, hi) + m)
    }

    /// A bound of `|∇f|` over `region`.
    #[must_use]
    pub fn slope_over(&self, region: &Aabb) -> f32 {
        if region.is_empty() || region.min.is_nan() || region.max.is_nan() {
            return self.lipschitz();
        }
        let (c0, c1) = self.cell_span(region);
        let (_, _, slope) = self.span_summary(c0, c1);
        let (_, a_far) = self.distance_span(region);
        if a_far > 0.0 {
            self.extension_slope(slope)
        } else {
            slope
        }
    }

    // ---- construction helpers ----

    fn summarize(&self) -> Bricks {
        let cells = self.cells();
        let counts = cells.map(|c| c.div_ceil(BRICK));
        let total = counts[0] * counts[1] * counts[2];
        let per_brick: Vec<(f32, f32, f32)> = (0..total)
            .into_par_iter()
            .map(|b| {
                let bi = [
                    b % counts[0],
                    (b / counts[0]) % counts[1],
                    b / (counts[0] * counts[1]),
                ];
                let c0 = bi.map(|x| x * BRICK);
                let c1 = [0, 1, 2].map(|a| ((bi[a] + 1) * BRICK).min(cells[a]) - 1);
                self.brick_summary(c0, c1)
            })
            .collect();
        let mut bricks = Bricks {
            counts,
            min: Vec::with_capacity(total),
            max: Vec::with_capacity(total),
            slope: Vec::with_capacity(total),
            global_slope: 0.0,
        };
        for (lo, hi, s) in per_brick {
            bricks.min.push(lo);
            bricks.max.push(hi);
            bricks.slope.push(s);
            bricks.global_slope = bricks.global_slope.max(s);
        }
        bricks
    }

    /// Decodes a brick's nodes once, then scans its cells.
    fn brick_summary(&self, c0: [usize; 3], c1: [usize; 3]) -> (f32, f32, f32) {
        let n = [0, 1, 2].map(|a| c1[a] - c0[a] + 2);
        let mut local = Vec::with_capacity(n[0] * n[1] * n[2]);
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    local.push(self.samples.get(
                        self.quantizer.step(),
                        self.index(c0[0] + i, c0[1] + j, c0[2] + k),
                    ));
                }
            }
        }
        let (lo, hi) = local
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let at = |i: usize, j: usize, k: usize| local[i + n[0] * (j + n[1] * k)];
        let mut slope = 0f32;
        for k in 0..n[2] - 1 {
            for j in 0..n[1] - 1 {
                for i in 0..n[0] - 1 {
                    let c = [
                        at(i, j, k),
                        at(i + 1, j, k),
                        at(i, j + 1, k),
                        at(i + 1, j + 1, k),
                        at(i, j, k + 1),
                        at(i + 1, j, k + 1),
                        at(i, j + 1, k + 1),
                        at(i + 1, j + 1, k + 1),
                    ];
                    slope = slope.max(cell_slope(&c, self.inv_voxel));
                }
            }
        }
        (lo, hi, slope)
    }

    fn any_boundary_negative(&self) -> bool {
        let [nx, ny, nz] = self.dims;
        let step = self.quantizer.step();
        (0..nz).into_par_iter().any(|k| {
            for j in 0..ny {
                let face = k == 0 || k == nz - 1 || j == 0 || j == ny - 1;
                if face {
                    for i in 0..nx {
                        if self.samples.get(step, self.index(i, j, k)) < 0.0 {
                            return true;
                        }
                    }
                } else if self.samples.get(step, self.index(0, j, k)) < 0.0
                    || self.samples.get(step, self.index(nx - 1, j, k)) < 0.0
                {
                    return true;
                }
            }
            false
        })
    }

    /// One line for `info`.
    #[must_use]
    pub fn describe(&self) -> String {
        let [nx, ny, nz] = self.dims;
        let k = if self.clamp_voxels.is_finite() {
            format!(", k = {}", self.clamp_voxels)
        } else {
            String::new()
        };
        format!(
            "grid {nx}×{ny}×{nz} {} (h = {:.4}{k})",
            self.storage(),
            self.voxel
        )
    }
}

fn check_geometry(origin: Vec3, voxel: f32, dims: [usize; 3]) -> Result<()> {
    if !origin.is_finite() {
        return Err(GridError::InvalidParameter(
            "grid origin must be finite".into(),
        ));
    }
    if !(voxel.is_finite() && voxel > 0.0) {
        return Err(GridError::InvalidParameter(format!(
            "voxel size must be a finite number > 0 (got {voxel})"
        )));
    }
    check_grid_size(dims.map(|d| d as u64), 0, u64::MAX)?;
    let far = origin + Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32) * voxel;
    if !far.is_finite() {
        return Err(GridError::InvalidParameter("grid box is not finite".into()));
    }
    Ok(())
}

impl GridField for Grid {
    fn value(&self, p: Vec3) -> f32 {
        Grid::value(self, p)
    }
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        Grid::value_gradient(self, p)
    }
    fn range(&self, region: &Aabb) -> (f32, f32) {
        self.range_over(region)
    }
    fn slope(&self, region: &Aabb) -> f32 {
        self.slope_over(region)
    }
    fn bounds(&self) -> Aabb {
        Grid::bounds(self)
    }
    fn lipschitz(&self) -> f32 {
        Grid::lipschitz(self)
    }
    fn exactness(&self) -> Exactness {
        Exactness::Bound
    }
    fn describe(&self) -> String {
        Grid::describe(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere_grid(storage: Storage) -> Grid {
        Grid::from_fn(
            Vec3::splat(-1.0),
            0.1,
            [21, 21, 21],
            storage,
            storage.default_clamp_voxels(),
            |p| p.length() - 0.5,
        )
        .unwrap()
    }

    #[test]
    fn interpolant_reproduces_nodes_and_gradient_matches_differences() {
        let g = sphere_grid(Storage::F32);
        assert!((g.value(Vec3::new(0.5, 0.0, 0.0))).abs() < 1e-6);
        for i in 0..200 {
            let p = Vec3::new(
                (i as f32 * 0.37).sin(),
                (i as f32 * 0.73).cos(),
                (i as f32 * 0.11).sin(),
            ) * 1.3;
            let (v, grad) = g.value_gradient(p);
            assert!((v - g.value(p)).abs() < 1e-5);
            let e = 1e-3;
            for a in 0..3 {
                let mut d = Vec3::ZERO;
                d[a] = e;
                let fd = (g.value(p + d) - g.value(p - d)) / (2.0 * e);
                // Cell faces make the interpolant only piecewise smooth.
                let local = (p - g.origin()) / g.voxel();
                let near_face = (local - local.round()).abs().min_element() < 0.02;
                if !near_face {
                    assert!(
                        (fd - grad[a]).abs() < 2e-2,
                        "{p} axis {a}: {fd} vs {}",
                        grad[a]
                    );
                }
            }
        }
    }

    #[test]
    fn range_and_slope_hold_sampled_values() {
        for storage in Storage::ALL {
            let g = sphere_grid(storage);
            for i in 0..60 {
                let c = Vec3::new(
                    (i as f32 * 0.9).sin(),
                    (i as f32 * 0.4).cos(),
                    (i as f32 * 1.7).sin(),
                ) * 1.4;
                let half = Vec3::splat(0.02 + (i % 7) as f32 * 0.15);
                let region = Aabb::new(c - half, c + half);
                let (lo, hi) = g.range_over(&region);
                let slope = g.slope_over(&region);
                assert!(slope <= g.lipschitz() + 1e-6);
                let mut prev: Option<(Vec3, f32)> = None;
                for s in 0..300 {
                    let t = Vec3::new(
                        (s as f32 * 0.13).fract(),
                        (s as f32 * 0.31).fract(),
                        (s as f32 * 0.57).fract(),
                    );
                    let p = region.min + (region.max - region.min) * t;
                    let v = g.value(p);
                    assert!(
                        v >= lo - 1e-5 && v <= hi + 1e-5,
                        "{storage} {v} ∉ [{lo}, {hi}]"
                    );
                    if let Some((q, w)) = prev {
                        assert!((v - w).abs() <= slope * (p - q).length() * 1.0001 + 1e-5);
                    }
                    prev = Some((p, v));
                }
            }
        }
    }

    #[test]
    fn lower_bound_is_below_the_distance() {
        for storage in Storage::ALL {
            let g = sphere_grid(storage);
            for i in 0..2000 {
                let p = Vec3::new(
                    (i as f32 * 0.37).sin(),
                    (i as f32 * 0.71).cos(),
                    (i as f32 * 0.13).sin(),
                ) * 1.6;
                let d = (p.length() - 0.5).abs();
                assert!(g.distance_lower_bound(p) <= d + 1e-6, "{storage} at {p}");
            }
        }
    }

    #[test]
    fn too_large_is_refused_with_the_memory_needed() {
        let e = check_grid_size([4096, 4096, 4096], 4, 16 << 30).unwrap_err();
        let text = e.to_string();
        assert_eq!(
            text,
            "grid of 4096×4096×4096 nodes is too large: it needs 256.0 GiB, \
             more than the limit of 2^31 nodes"
        );
        let e = check_grid_size([1024, 1024, 1024], 4, 1 << 30).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("needs 4.0 GiB, more than the limit of 1.0 GiB"),
            "{e}"
        );
        // No limit prints as a byte count nobody can read.
        let e = check_grid_size([1 << 32; 3], 4, u64::MAX).unwrap_err();
        assert!(!e.to_string().contains("18446744073709551615"), "{e}");
        assert!(check_grid_size([1, 4, 4], 1, 1 << 30).is_err());
        assert!(check_grid_size([64, 64, 64], 4, 16 << 30).is_ok());
    }
}
