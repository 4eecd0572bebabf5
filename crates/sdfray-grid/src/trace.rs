//! Tracing rays against a grid pyramid: sphere tracing on the coarsest level
//! that certifies a step, a cell walk on the fine level near the surface, and
//! the exact ray–trilinear hit in the first cell whose interpolant reaches zero
//! ([`crate::cell_hit`]).
//!
//! Every step is conservative with respect to the rendered surface (the zero
//! set of the fine interpolant `F`):
//!
//! - on a coarse level, `trilerp(|vᵢ|) − (√3/2)·H` is a lower bound of the
//!   distance to that zero set (see [`crate::mips`]);
//! - on the fine level, a cell whose corners share a strict sign holds no zero
//!   and is skipped to its exit, and `|F|/λ` (λ the fine level's Lipschitz
//!   bound) is a sphere step that may skip further;
//! - in the other fine cells, the cubic along the ray is solved exactly.
//!
//! Ascending: after a coarse step of at least two voxels of the next level up,
//! and after a fine cell whose value is at least two coarse voxels. Descending:
//! when a level's bound is below one of its voxels.
//!
//! Rays are clipped to the grid's box and `[t_min, t_max]` of the settings;
//! hits are found inside the box only. Rays that start inside (`F < 0`) look
//! for the first exit. `eps` is not used: hits are exact roots.

use crate::cell_hit::first_root;
use crate::error::{GridError, Result};
use crate::grid::{trilerp, trilerp_gradient, Grid};
use crate::mips::{GridMips, MAX_LEVELS};
use glam::Vec3;
use rayon::prelude::*;
use sdfray_trace::{Outcome, RayResult, Settings};

/// How hit normals are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum GridNormals {
    /// The exact gradient of the trilinear interpolant in the hit cell (faceted
    /// across cell faces).
    #[default]
    Exact,
    /// Trilinear interpolation of node gradients (central differences at the
    /// nodes, one-sided on the box faces): continuous across cells.
    Smooth,
}

/// Options of [`trace_grid_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GridTraceOptions {
    /// Read the coarse levels (when false: the fine level alone).
    pub use_mips: bool,
    /// Compute hit normals (none when `None`).
    pub normals: Option<GridNormals>,
}

impl Default for GridTraceOptions {
    fn default() -> Self {
        GridTraceOptions {
            use_mips: true,
            normals: Some(GridNormals::Exact),
        }
    }
}

/// What [`trace_grid`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct GridTrace {
    /// One result per ray, in ray order. `evals` counts the level reads (a
    /// coarse bound or a fine cell each); `bound_evals` is 0.
    pub rays: Vec<RayResult>,
    /// Unit normals at hits (zero elsewhere); empty when not asked for.
    pub normals: Vec<Vec3>,
    /// Reads per level, fine first (`level_evals.len()` = the pyramid's levels).
    pub level_evals: Vec<u64>,
}

impl GridTrace {
    /// Mean reads per ray.
    #[must_use]
    pub fn evals_per_ray(&self) -> f64 {
        self.level_evals.iter().sum::<u64>() as f64 / self.rays.len().max(1) as f64
    }
}

/// Traces rays (unit directions) with the default options (mips on, exact normals).
pub fn trace_grid(
    mips: &GridMips,
    origins: &[Vec3],
    dirs: &[Vec3],
    settings: &Settings,
) -> Result<GridTrace> {
    trace_grid_with(mips, origins, dirs, settings, &GridTraceOptions::default())
}

/// Traces rays with explicit options.
pub fn trace_grid_with(
    mips: &GridMips,
    origins: &[Vec3],
    dirs: &[Vec3],
    settings: &Settings,
    options: &GridTraceOptions,
) -> Result<GridTrace> {
    settings.validate()?;
    if origins.len() != dirs.len() {
        return Err(GridError::InvalidParameter(format!(
            "{} origins but {} directions",
            origins.len(),
            dirs.len()
        )));
    }
    for (i, (o, d)) in origins.iter().zip(dirs).enumerate() {
        if !o.is_finite() || !d.is_finite() {
            return Err(GridError::InvalidParameter(format!(
                "ray {i}: origin and direction must be finite"
            )));
        }
        if (d.length() - 1.0).abs() > 1e-3 {
            return Err(GridError::InvalidParameter(format!(
                "ray {i}: direction must have unit length (has {})",
                d.length()
            )));
        }
    }
    let tracer = Tracer::new(mips, settings, options);
    const CHUNK: usize = 256;
    let parts: Vec<(Vec<RayResult>, Vec<Vec3>, [u64; MAX_LEVELS])> = origins
        .par_chunks(CHUNK)
        .zip(dirs.par_chunks(CHUNK))
        .map(|(os, ds)| {
            let mut counts = [0u64; MAX_LEVELS];
            let mut rays = Vec::with_capacity(os.len());
            let mut normals = Vec::new();
            for (&o, &d) in os.iter().zip(ds) {
                let (r, hit) = tracer.trace(o, d, &mut counts);
                rays.push(r);
                if let Some(kind) = options.normals {
                    normals.push(hit.map_or(Vec3::ZERO, |h| tracer.normal(&h, kind)));
                }
            }
            (rays, normals, counts)
        })
        .collect();
    let levels = tracer.levels.len();
    let mut out = GridTrace {
        rays: Vec::with_capacity(origins.len()),
        normals: Vec::new(),
        level_evals: vec![0; mips.level_count()],
    };
    for (rays, normals, counts) in parts {
        out.rays.extend(rays);
        out.normals.extend(normals);
        for (total, count) in out.level_evals.iter_mut().zip(&counts[..levels]) {
            *total += count;
        }
    }
    Ok(out)
}

/// Where a ray hit: the fine cell and the point's coordinates in it.
#[derive(Debug, Clone, Copy)]
struct Hit {
    cell: [usize; 3],
    local: Vec3,
}

struct Tracer<'a> {
    levels: &'a [Grid],
    t_min: f32,
    t_max: f32,
    max_steps: u32,
    inv_lipschitz: f32,
}

impl<'a> Tracer<'a> {
    fn new(mips: &'a GridMips, settings: &Settings, options: &GridTraceOptions) -> Tracer<'a> {
        let levels = if options.use_mips {
            mips.levels()
        } else {
            &mips.levels()[..1]
        };
        Tracer {
            levels,
            t_min: settings.t_min,
            t_max: settings.t_max,
            max_steps: settings.max_steps,
            inv_lipschitz: 1.0 / mips.fine().lipschitz(),
        }
    }

    /// The ray's parameter interval inside the box (slab test).
    fn clip(&self, o: Vec3, d: Vec3) -> Option<(f32, f32)> {
        let b = self.levels[0].bounds();
        let mut t0 = self.t_min;
        let mut t1 = self.t_max;
        for a in 0..3 {
            if d[a] == 0.0 {
                if o[a] < b.min[a] || o[a] > b.max[a] {
                    return None;
                }
                continue;
            }
            let inv = 1.0 / d[a];
            let (mut near, mut far) = ((b.min[a] - o[a]) * inv, (b.max[a] - o[a]) * inv);
            if near > far {
                std::mem::swap(&mut near, &mut far);
            }
            t0 = t0.max(near);
            t1 = t1.min(far);
        }
        (t0 <= t1).then_some((t0, t1))
    }

    fn trace(&self, o: Vec3, d: Vec3, counts: &mut [u64; MAX_LEVELS]) -> (RayResult, Option<Hit>) {
        let mut result = RayResult::MISS;
        let Some((t0, t1)) = self.clip(o, d) else {
            return (result, None);
        };
        let fine = &self.levels[0];
        let h = fine.voxel();
        let inv_h = 1.0 / h;
        let cells = fine.cells();
        let top = self.levels.len() - 1;

        // The sign of the start decides which crossing counts.
        let (start_cell, start_local) = fine.locate(o + d * t0);
        let start = trilerp(&fine.corners(start_cell), start_local);
        result.evals += 1;
        counts[0] += 1;
        let sign = if start < 0.0 { -1.0 } else { 1.0 };

        let mut t = t0;
        let mut level = top;
        // The fine cell the walk is in, when known without locating.
        let mut walk_cell: Option<[usize; 3]> = None;
        loop {
            if result.iterations >= self.max_steps {
                result.outcome = Outcome::Exhausted;
                return (result, None);
            }
            if t > t1 {
                result.outcome = Outcome::Miss;
                return (result, None);
            }
            result.iterations += 1;
            let p = o + d * t;
            if level > 0 {
                let grid = &self.levels[level];
                let (cell, f) = grid.locate(p);
                let bound = grid.cell_lower_bound(cell, f);
                result.evals += 1;
                counts[level] += 1;
                t += bound;
                walk_cell = None;
                if bound < grid.voxel() {
                    level -= 1;
                } else if level < top && bound >= 2.0 * self.levels[level + 1].voxel() {
                    level += 1;
                }
                continue;
            }

            // Fine level: one cell.
            let cell = walk_cell.unwrap_or_else(|| fine.locate(p).0);
            let corners = fine.corners(cell);
            result.evals += 1;
            counts[0] += 1;
            let origin = fine.node_position(cell);
            let local = (p - origin) * inv_h;
            let value = sign * trilerp(&corners, local);
            if value <= 0.0 {
                result.t = t;
                result.outcome = Outcome::Hit;
                return (result, Some(Hit { cell, local }));
            }
            // Where the ray leaves the cell, and through which face.
            let mut t_exit = f32::INFINITY;
            let mut exit_axis = 0;
            for a in 0..3 {
                if d[a] != 0.0 {
                    let face = if d[a] > 0.0 { origin[a] + h } else { origin[a] };
                    let te = (face - o[a]) / d[a];
                    if te < t_exit {
                        t_exit = te;
                        exit_axis = a;
                    }
                }
            }
            let t_end = t_exit.min(t1);
            let candidate = !corners.iter().all(|&c| sign * c > 0.0);
            if candidate {
                let signed = corners.map(|c| sign * c);
                let len = (t_end - t).max(0.0);
                if let Some(s) = first_root(&signed, local, d * inv_h, len) {
                    let t_hit = t + s;
                    result.t = t_hit;
                    result.outcome = Outcome::Hit;
                    let local_hit = (o + d * t_hit - origin) * inv_h;
                    return (
                        result,
                        Some(Hit {
                            cell,
                            local: local_hit,
                        }),
                    );
                }
            }
            if t_exit >= t1 {
                result.outcome = Outcome::Miss;
                return (result, None);
            }
            // Skip further when the sphere step |F|/λ reaches past the next cell.
            let sphere = value * self.inv_lipschitz;
            if t + sphere > t_exit + h {
                t += sphere;
                walk_cell = None;
            } else {
                let mut next = cell;
                let step_up = d[exit_axis] > 0.0;
                if step_up {
                    if next[exit_axis] + 1 >= cells[exit_axis] {
                        result.outcome = Outcome::Miss;
                        return (result, None);
                    }
                    next[exit_axis] += 1;
                } else {
                    if next[exit_axis] == 0 {
                        result.outcome = Outcome::Miss;
                        return (result, None);
                    }
                    next[exit_axis] -= 1;
                }
                t = t_exit.max(t);
                walk_cell = Some(next);
            }
            if top > 0 && value >= 2.0 * self.levels[1].voxel() {
                level = 1;
            }
        }
    }

    fn normal(&self, hit: &Hit, kind: GridNormals) -> Vec3 {
        let fine = &self.levels[0];
        let local = hit.local.clamp(Vec3::ZERO, Vec3::ONE);
        let g = match kind {
            GridNormals::Exact => trilerp_gradient(&fine.corners(hit.cell), local).1,
            GridNormals::Smooth => {
                let mut grads = [Vec3::ZERO; 8];
                for (n, g) in grads.iter_mut().enumerate() {
                    let node = [
                        hit.cell[0] + (n & 1),
                        hit.cell[1] + ((n >> 1) & 1),
                        hit.cell[2] + (n >> 2),
                    ];
                    *g = node_gradient(fine, node);
                }
                let mut out = Vec3::ZERO;
                for a in 0..3 {
                    out[a] = trilerp(&grads.map(|g| g[a]), local);
                }
                out
            }
        };
        g.normalize_or_zero()
    }
}

/// Central differences of node values (one-sided on the box faces).
fn node_gradient(grid: &Grid, node: [usize; 3]) -> Vec3 {
    let dims = grid.dims();
    let mut g = Vec3::ZERO;
    for a in 0..3 {
        let mut lo = node;
        let mut hi = node;
        if node[a] > 0 {
            lo[a] -= 1;
        }
        if node[a] + 1 < dims[a] {
            hi[a] += 1;
        }
        let span = (hi[a] - lo[a]) as f32 * grid.voxel();
        g[a] = (grid.node(hi) - grid.node(lo)) / span;
    }
    g
}
