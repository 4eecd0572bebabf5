//! Baking distance grids: from triangle meshes ([`bake_mesh`]) and from any
//! sdfray shape through the batch evaluator ([`bake_shape`]).
//!
//! A mesh bake classifies the grid's nodes with an octree over index boxes:
//! a box whose centre is farther from the mesh than its half-diagonal plus the
//! band is *far*; its nodes get the lower bound `q − |x − c|` (q the distance
//! at the centre c) and the sign of the winding number at the centre. Other
//! boxes split down to single nodes, which get the exact distance to the
//! closest triangle ([`Bvh::closest`], seeded with the neighbour's closest
//! triangle) and the sign of the generalized winding number. Beyond the band,
//! float storages get the larger of that bound and an eikonal propagation
//! (see [`crate::mips`] for why it stays a lower bound); fixed-point storages
//! saturate there anyway (the band is at least `k`). Work runs on rayon in
//! batches of boxes; the progress callback is called between batches on the
//! calling thread.

use crate::bvh::{Bvh, WindingApprox};
use crate::eikonal::Eikonal;
use crate::error::{GridError, Result};
use crate::grid::{check_grid_size, Grid};
use crate::memory::{available_memory, human_bytes};
use crate::mesh::{Mesh, MeshReport};
use crate::mips::{surface_distance_bounds, GridMips, MipOptions};
use crate::storage::{check_clamp, Storage};
use glam::Vec3;
use rayon::prelude::*;
use sdfray_eval::{BatchEvaluator, IntervalEvaluator};
use sdfray_shape::{Aabb, Exactness, Shape};
use sdfray_tape::Tape;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Default memory limit of a bake: 16 GiB.
pub const DEFAULT_MEMORY_LIMIT: u64 = 16 << 30;

/// Side of the top-level boxes of the node octree.
const TOP_BOX: usize = 16;

/// Side of the octree's leaf boxes (near the surface, every node is exact).
const LEAF_BOX: usize = 2;

/// Above this many candidates a leaf's nodes search the hierarchy one by one.
const MAX_CANDIDATES: usize = 24;

/// Closest triangles a walk remembers.
const HINTS: usize = 4;

impl Walk {
    fn hint(&mut self, tri: u32) {
        if let Some(at) = self.hints.iter().position(|&h| h == tri) {
            self.hints[..=at].rotate_right(1);
        } else {
            self.hints.rotate_right(1);
            self.hints[0] = tri;
        }
    }
}

/// Decisive winding numbers a walk remembers.
const KNOWN: usize = 8;

/// Knobs of a bake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BakeOptions {
    pub storage: Storage,
    /// Clamp k in voxels; `None` takes [`Storage::default_clamp_voxels`].
    pub clamp_voxels: Option<f32>,
    /// Half-width of the band of exact distances, in voxels (mesh bakes); at
    /// least k is used when k is finite.
    pub band: f32,
    /// Empty voxels between the mesh's box and the grid's faces (mesh bakes).
    pub padding: f32,
    /// Coarse levels to build; `None` for none.
    pub mips: Option<MipOptions>,
    /// Far-field approximation of the winding number.
    pub winding: WindingApprox,
    /// Accuracy parameter β of the fast winding number (Barill et al. use 2).
    pub winding_beta: f32,
    /// Solver beyond the band of a float fine level.
    pub solver: Eikonal,
    /// Largest memory a bake may need, in bytes.
    pub memory_limit: u64,
}

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions {
            storage: Storage::U8,
            clamp_voxels: None,
            band: 4.0,
            padding: 3.0,
            mips: Some(MipOptions::default()),
            winding: WindingApprox::Order2,
            winding_beta: 2.0,
            solver: Eikonal::ExactTransform,
            memory_limit: DEFAULT_MEMORY_LIMIT,
        }
    }
}

impl BakeOptions {
    fn clamp(&self) -> f32 {
        self.clamp_voxels
            .unwrap_or_else(|| self.storage.default_clamp_voxels())
    }

    fn validate(&self) -> Result<()> {
        check_clamp(self.storage, self.clamp())?;
        let bad = |what: &str| Err(GridError::InvalidParameter(what.into()));
        if !(self.band.is_finite() && self.band >= 1.0) {
            return bad("band must be a finite number ≥ 1 (voxels)");
        }
        if !(self.padding.is_finite() && self.padding >= 0.0) {
            return bad("padding must be a finite number ≥ 0 (voxels)");
        }
        if !(self.winding_beta.is_finite() && self.winding_beta >= 1.0) {
            return bad("winding beta must be a finite number ≥ 1");
        }
        Ok(())
    }
}

/// What a mesh bake did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BakeReport {
    pub dims: [usize; 3],
    pub voxel: f32,
    /// Nodes given an exact distance and their own winding number.
    pub exact_nodes: u64,
    /// Octree boxes classified far at once.
    pub far_boxes: u64,
    /// Winding numbers evaluated (the others were reused inside surface-free balls).
    pub winding_evals: u64,
    /// Nodes inside (negative).
    pub inside_nodes: u64,
    pub seconds: f64,
}

/// Bytes a bake of `dims` nodes may hold at once: the f32 working values, the
/// stored fine level and about a seventh more for coarse levels (and their
/// f32 and seed buffers).
fn bake_memory(dims: [u64; 3], storage: Storage, mips: bool) -> u64 {
    let per_node = 4 + storage.bytes_per_value() as u64;
    let nodes = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
    let fine = nodes.saturating_mul(per_node);
    if mips {
        fine.saturating_add(nodes.saturating_mul(9) / 7)
    } else {
        fine
    }
}

/// The grid over `region` with `resolution` cells on its longest axis, centred
/// on the region (the other axes rounded up to whole cells).
fn layout(region: &Aabb, resolution: u32) -> Result<(Vec3, f32, [u64; 3])> {
    if !region.is_finite() || region.is_empty() {
        return Err(GridError::InvalidParameter(
            "the bake region must be a finite, non-empty box".into(),
        ));
    }
    if resolution < 1 {
        return Err(GridError::InvalidParameter("resolution must be ≥ 1".into()));
    }
    let extent = region.max - region.min;
    let longest = extent.max_element();
    if longest.is_nan() || longest <= 0.0 {
        return Err(GridError::InvalidParameter(
            "the bake region has no extent".into(),
        ));
    }
    let voxel = longest / resolution as f32;
    let cells = [0, 1, 2].map(|a| ((extent[a] / voxel - 1e-4).ceil().max(1.0)) as u64);
    let size = Vec3::new(cells[0] as f32, cells[1] as f32, cells[2] as f32) * voxel;
    let origin = (region.min + region.max) * 0.5 - size * 0.5;
    Ok((origin, voxel, cells.map(|c| c + 1)))
}

/// Nodes per side of the bricks a shape bake evaluates with one simplified tape.
const BRICK: usize = 16;

/// Watches a long bake (the fraction done between batches; asked between
/// boxes of nodes whether to stop, giving [`GridError::Cancelled`]).
pub use sdfray_shape::watch::Watch as BakeWatch;

/// Bakes any shape over `region`, `resolution` cells on the longest axis,
/// by evaluating it at every node with the batch evaluator, brick by brick
/// with the tape simplified over each brick (the same values as the full
/// tape's). Fields that are not distance bounds are divided by their
/// Lipschitz bound.
pub fn bake_shape(
    shape: &Shape,
    region: &Aabb,
    resolution: u32,
    options: &BakeOptions,
) -> Result<GridMips> {
    bake_shape_watched(shape, region, resolution, options, &|_| {})
}

/// [`bake_shape`], watched by `watch` (asked between bricks whether to stop).
pub fn bake_shape_watched(
    shape: &Shape,
    region: &Aabb,
    resolution: u32,
    options: &BakeOptions,
    watch: &dyn BakeWatch,
) -> Result<GridMips> {
    options.validate()?;
    let (origin, voxel, dims) = layout(region, resolution)?;
    check_grid_size(dims, options.storage.bytes_per_value() as u64, u64::MAX)?;
    check_memory(dims, options)?;
    let dims = dims.map(|d| d as usize);
    let tape = Tape::new(shape)?;
    let scale = match tape.exactness() {
        Exactness::Exact | Exactness::Bound => 1.0,
        Exactness::Field => {
            let l = tape.lipschitz();
            if l.is_finite() && l > 0.0 {
                1.0 / l
            } else {
                1.0
            }
        }
    };
    let [nx, ny, nz] = dims;
    let slab = nx * ny;
    let mut values = vec![0f32; slab * nz];
    // Bricks of BRICK³ nodes: each is evaluated with the tape simplified
    // over its box (the node coordinates are its corners), whose values
    // there are the full tape's bit for bit.
    let node = |axis: usize, i: usize| origin[axis] + i as f32 * voxel;
    // A tape without choice sites or soft objects has nothing to simplify.
    let prune = tape.choice_count() > 0 || !tape.blobs().is_empty();
    let skipped = AtomicBool::new(false);
    watch.progress(0.0);
    values
        .par_chunks_mut(slab * BRICK)
        .enumerate()
        .for_each_init(
            || {
                (
                    BatchEvaluator::new(&tape),
                    IntervalEvaluator::new(&tape),
                    Vec::new(),
                    [(); 4].map(|_| Vec::with_capacity(BRICK * BRICK)),
                )
            },
            |(eval, interval, choices, [xs, ys, zs, out]), (kb, chunk)| {
                let k0 = kb * BRICK;
                let k1 = (k0 + BRICK).min(nz);
                for j0 in (0..ny).step_by(BRICK) {
                    let j1 = (j0 + BRICK).min(ny);
                    for i0 in (0..nx).step_by(BRICK) {
                        if watch.stop() {
                            skipped.store(true, Ordering::Relaxed);
                            return;
                        }
                        let i1 = (i0 + BRICK).min(nx);
                        let lo = Vec3::new(node(0, i0), node(1, j0), node(2, k0));
                        let hi = Vec3::new(node(0, i1 - 1), node(1, j1 - 1), node(2, k1 - 1));
                        if prune {
                            interval.eval_box_choices(&tape, &Aabb::new(lo, hi), choices);
                            eval.set_tape(&tape.simplify_in(choices, interval.blob_regions()));
                        }
                        for k in k0..k1 {
                            xs.clear();
                            ys.clear();
                            zs.clear();
                            for j in j0..j1 {
                                for i in i0..i1 {
                                    xs.push(node(0, i));
                                    ys.push(node(1, j));
                                    zs.push(node(2, k));
                                }
                            }
                            out.resize(xs.len(), 0.0);
                            eval.eval(xs, ys, zs, out);
                            let mut at = out.iter();
                            for j in j0..j1 {
                                let row = (k - k0) * slab + j * nx;
                                for v in &mut chunk[row + i0..row + i1] {
                                    *v = *at.next().expect("one value per node") * scale;
                                }
                            }
                        }
                    }
                }
            },
        );
    if skipped.into_inner() {
        return Err(GridError::Cancelled);
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        let p = [i % nx, (i / nx) % ny, i / slab];
        return Err(GridError::InvalidParameter(format!(
            "the shape is not finite at node {p:?} ({})",
            values[i]
        )));
    }
    let fine = Grid::from_values(
        origin,
        voxel,
        dims,
        &values,
        options.storage,
        options.clamp(),
    )?;
    drop(values);
    let grid = match &options.mips {
        Some(m) => GridMips::build(fine, m)?,
        None => GridMips::single(fine),
    };
    watch.progress(1.0);
    Ok(grid)
}

/// Checks the memory a bake needs against [`BakeOptions::memory_limit`] and
/// against what this process can still allocate ([`available_memory`]), so
/// that a bake too large for the machine is refused with the figures instead
/// of dying in the allocator.
fn check_memory(dims: [u64; 3], options: &BakeOptions) -> Result<()> {
    check_memory_against(dims, options, available_memory())
}

/// [`check_memory`] with the memory available given (`None`: unknown).
fn check_memory_against(
    dims: [u64; 3],
    options: &BakeOptions,
    available: Option<(u64, &str)>,
) -> Result<()> {
    let needed = bake_memory(dims, options.storage, options.mips.is_some());
    let mut limit = (
        options.memory_limit,
        format!("the bake limit of {}", human_bytes(options.memory_limit)),
    );
    if let Some((room, what)) = available {
        if room < limit.0 {
            limit = (room, format!("{what}, {}", human_bytes(room)));
        }
    }
    if needed <= limit.0 {
        return Ok(());
    }
    Err(GridError::TooLarge {
        nx: dims[0],
        ny: dims[1],
        nz: dims[2],
        needed_bytes: needed,
        needed: human_bytes(needed),
        limit: limit.1,
    })
}

/// Reads and bakes a mesh file (see [`bake_mesh`]).
pub fn bake_mesh_file(
    path: impl AsRef<Path>,
    resolution: u32,
    options: &BakeOptions,
    progress: &dyn BakeWatch,
) -> Result<(GridMips, MeshReport, BakeReport)> {
    let (mesh, mesh_report) = Mesh::load(path)?;
    let (grid, report) = bake_mesh(&mesh, resolution, options, progress)?;
    Ok((grid, mesh_report, report))
}

/// One octree box of node indices `[lo, hi)`.
#[derive(Debug, Clone, Copy)]
struct NodeBox {
    lo: [usize; 3],
    hi: [usize; 3],
}

impl NodeBox {
    fn count(&self) -> usize {
        (0..3).map(|a| self.hi[a] - self.lo[a]).product()
    }
}

/// The shared read-only state of a mesh bake.
struct MeshBaker<'a> {
    bvh: &'a Bvh,
    origin: Vec3,
    voxel: f32,
    band: f32,
    winding: WindingApprox,
    beta: f32,
}

/// Values of one top box, x fastest within the box, and counts.
struct BoxResult {
    values: Vec<f32>,
    exact: u64,
    far: u64,
    winding_evals: u64,
}

/// A winding number farther than this from ½ may be reused in its
/// surface-free ball; closer ones (near holes of open meshes, where the
/// winding number varies smoothly) are computed at every node.
const DECISIVE_WINDING: f32 = 0.3;

/// A winding number known at a point, with the radius of the surface-free
/// ball around it.
#[derive(Debug, Clone, Copy)]
struct Known {
    position: Vec3,
    radius: f32,
    winding: f32,
}

/// What a walk through one top box carries from node to node.
struct Walk {
    /// The last distinct closest triangles, newest first (good first
    /// candidates for the next node).
    hints: [u32; HINTS],
    /// The most recent decisive winding numbers, newest first.
    known: Vec<Known>,
    /// Scratch: candidate triangles of a leaf box.
    candidates: Vec<u32>,
}

impl MeshBaker<'_> {
    fn position(&self, i: usize, j: usize, k: usize) -> Vec3 {
        self.origin + Vec3::new(i as f32, j as f32, k as f32) * self.voxel
    }

    /// The winding number at `p`, reusing the last decisive one when `p` lies
    /// in its surface-free ball (the same component of the complement of the
    /// surface; for a closed mesh the winding number is constant there).
    fn winding(&self, p: Vec3, walk: &mut Walk, out: &mut BoxResult) -> f32 {
        if let Some(k) = walk
            .known
            .iter()
            .find(|k| (p - k.position).length_squared() < k.radius * k.radius)
        {
            return k.winding;
        }
        out.winding_evals += 1;
        self.bvh.winding_number(p, self.winding, self.beta)
    }

    /// Remembers a decisive winding number and the surface-free radius around it.
    fn remember(walk: &mut Walk, position: Vec3, radius: f32, winding: f32) {
        if (winding - 0.5).abs() > DECISIVE_WINDING {
            walk.known.insert(
                0,
                Known {
                    position,
                    radius,
                    winding,
                },
            );
            walk.known.truncate(KNOWN);
        }
    }

    fn bake_box(&self, top: NodeBox) -> BoxResult {
        let mut out = BoxResult {
            values: vec![0.0; top.count()],
            exact: 0,
            far: 0,
            winding_evals: 0,
        };
        let mut walk = Walk {
            hints: [u32::MAX; HINTS],
            known: Vec::with_capacity(KNOWN + 1),
            candidates: Vec::new(),
        };
        self.visit(top, top, &mut out, &mut walk);
        out
    }

    fn visit(&self, top: NodeBox, b: NodeBox, out: &mut BoxResult, walk: &mut Walk) {
        let size = [0, 1, 2].map(|a| top.hi[a] - top.lo[a]);
        let store = |out: &mut BoxResult, i: usize, j: usize, k: usize, v: f32| {
            out.values[(i - top.lo[0]) + size[0] * ((j - top.lo[1]) + size[1] * (k - top.lo[2]))] =
                v;
        };
        let lo = self.position(b.lo[0], b.lo[1], b.lo[2]);
        let hi = self.position(b.hi[0] - 1, b.hi[1] - 1, b.hi[2] - 1);
        let centre = (lo + hi) * 0.5;
        let half_diagonal = (hi - lo).length() * 0.5;
        let (q, tri) = self.bvh.closest(centre, &walk.hints);
        walk.hint(tri);
        if q - half_diagonal > self.band {
            // Far: one sign for the box (the ball of radius q around the centre
            // holds no surface and contains the box).
            let w = self.winding(centre, walk, out);
            Self::remember(walk, centre, q, w);
            let sign = if w > 0.5 { -1.0 } else { 1.0 };
            out.far += 1;
            for k in b.lo[2]..b.hi[2] {
                for j in b.lo[1]..b.hi[1] {
                    for i in b.lo[0]..b.hi[0] {
                        let p = self.position(i, j, k);
                        store(out, i, j, k, sign * (q - (p - centre).length()));
                    }
                }
            }
            return;
        }
        if (0..3).all(|a| b.hi[a] - b.lo[a] <= LEAF_BOX) && b.count() <= LEAF_BOX.pow(3) {
            // A leaf near the surface: exact distances first, then signs from
            // the farthest node inward, so that most nodes reuse the winding
            // number of a neighbour whose surface-free ball holds them.
            let mut nodes =
                [(0usize, 0usize, 0usize, Vec3::ZERO, 0f32); LEAF_BOX * LEAF_BOX * LEAF_BOX];
            // Every node's closest triangle lies within q + 2·(half-diagonal)
            // of the centre: one search gathers the candidates for all nodes.
            let mut candidates = std::mem::take(&mut walk.candidates);
            candidates.clear();
            let reach = q + 2.0 * half_diagonal;
            self.bvh.collect_within(
                centre,
                reach * (1.0 + 1e-5) + 1e-6 * self.voxel,
                &mut candidates,
            );
            let mut n = 0;
            for k in b.lo[2]..b.hi[2] {
                for j in b.lo[1]..b.hi[1] {
                    for i in b.lo[0]..b.hi[0] {
                        let p = self.position(i, j, k);
                        let (d, tri) = if candidates.is_empty() || candidates.len() > MAX_CANDIDATES
                        {
                            self.bvh.closest(p, &walk.hints)
                        } else {
                            self.bvh.closest_among(p, &candidates)
                        };
                        walk.hint(tri);
                        nodes[n] = (i, j, k, p, d);
                        n += 1;
                    }
                }
            }
            walk.candidates = candidates;
            let nodes = &mut nodes[..n];
            nodes.sort_unstable_by(|x, y| y.4.total_cmp(&x.4));
            for &(i, j, k, p, d) in nodes.iter() {
                let reused = walk
                    .known
                    .iter()
                    .find(|kn| (p - kn.position).length_squared() < kn.radius * kn.radius)
                    .map(|kn| kn.winding);
                let w = match reused {
                    Some(w) => w,
                    None => {
                        out.winding_evals += 1;
                        let w = self.bvh.winding_number(p, self.winding, self.beta);
                        Self::remember(walk, p, d, w);
                        w
                    }
                };
                out.exact += 1;
                store(out, i, j, k, if w > 0.5 { -d } else { d });
            }
            return;
        }
        // Split the longest axes in two.
        let mut halves: Vec<NodeBox> = vec![b];
        for a in 0..3 {
            if b.hi[a] - b.lo[a] >= 2 {
                let mid = (b.lo[a] + b.hi[a]) / 2;
                halves = halves
                    .into_iter()
                    .flat_map(|h| {
                        let mut l = h;
                        let mut r = h;
                        l.hi[a] = mid;
                        r.lo[a] = mid;
                        [l, r]
                    })
                    .collect();
            }
        }
        for h in halves {
            self.visit(top, h, out, walk);
        }
    }
}

/// Bakes a mesh: `resolution` cells on the longest axis of the padded box.
/// `progress` receives the fraction done (0 to 1) between batches and is
/// asked between boxes whether to stop.
pub fn bake_mesh(
    mesh: &Mesh,
    resolution: u32,
    options: &BakeOptions,
    progress: &dyn BakeWatch,
) -> Result<(GridMips, BakeReport)> {
    let start = Instant::now();
    options.validate()?;
    let k = options.clamp();
    let band_voxels = if k.is_finite() {
        options.band.max(k)
    } else {
        options.band
    };
    let pad = options.padding;
    if f64::from(resolution) <= 2.0 * f64::from(pad) + 1.0 {
        return Err(GridError::InvalidParameter(format!(
            "resolution {resolution} leaves no room inside a padding of {pad} voxels"
        )));
    }
    let bounds = mesh.bounds();
    let extent = bounds.max - bounds.min;
    let longest = extent.max_element();
    if !(longest > 0.0 && longest.is_finite()) {
        return Err(GridError::BadMesh("the mesh has no extent".into()));
    }
    let voxel = longest / (resolution as f32 - 2.0 * pad);
    let region = bounds.grown(pad * voxel);
    let (origin, voxel, dims) = layout(&region, resolution)?;
    check_grid_size(dims, options.storage.bytes_per_value() as u64, u64::MAX)?;
    check_memory(dims, options)?;
    let dims = dims.map(|d| d as usize);

    // 1. Hierarchy.
    let bvh = Bvh::new(mesh);
    let baker = MeshBaker {
        bvh: &bvh,
        origin,
        voxel,
        band: band_voxels * voxel,
        winding: options.winding,
        beta: options.winding_beta,
    };

    // 2. Top boxes, in batches.
    let tops: Vec<NodeBox> = {
        let counts = dims.map(|d| d.div_ceil(TOP_BOX));
        let mut v = Vec::with_capacity(counts.iter().product());
        for bk in 0..counts[2] {
            for bj in 0..counts[1] {
                for bi in 0..counts[0] {
                    let lo = [bi * TOP_BOX, bj * TOP_BOX, bk * TOP_BOX];
                    let hi = [0, 1, 2].map(|a| (lo[a] + TOP_BOX).min(dims[a]));
                    v.push(NodeBox { lo, hi });
                }
            }
        }
        v
    };
    let [nx, ny, nz] = dims;
    let mut values = vec![0f32; nx * ny * nz];
    let mut report = BakeReport {
        dims,
        voxel,
        ..BakeReport::default()
    };
    let batch = tops.len().div_ceil(32).max(1);
    progress.progress(0.0);
    for (b, chunk) in tops.chunks(batch).enumerate() {
        let results: Vec<Option<BoxResult>> = chunk
            .par_iter()
            .map(|&t| (!progress.stop()).then(|| baker.bake_box(t)))
            .collect();
        let Some(results) = results.into_iter().collect::<Option<Vec<BoxResult>>>() else {
            return Err(GridError::Cancelled);
        };
        for (t, r) in chunk.iter().zip(results) {
            let size = [0, 1, 2].map(|a| t.hi[a] - t.lo[a]);
            for k in 0..size[2] {
                for j in 0..size[1] {
                    let src = size[0] * (j + size[1] * k);
                    let dst = t.lo[0] + nx * ((t.lo[1] + j) + ny * (t.lo[2] + k));
                    values[dst..dst + size[0]].copy_from_slice(&r.values[src..src + size[0]]);
                }
            }
            report.exact_nodes += r.exact;
            report.far_boxes += r.far;
            report.winding_evals += r.winding_evals;
        }
        progress.progress(((b + 1) * batch).min(tops.len()) as f32 / tops.len() as f32 * 0.9);
    }

    // 3. Beyond the band, for float levels that store it.
    if (k * voxel) > baker.band {
        propagate_beyond_band(&mut values, dims, voxel, baker.band, options.solver);
    }
    report.inside_nodes = values.iter().filter(|&&v| v < 0.0).count() as u64;

    // 4. Store and build the pyramid.
    let fine = Grid::from_values(origin, voxel, dims, &values, options.storage, k)?;
    drop(values);
    let grid = match &options.mips {
        Some(m) => GridMips::build(fine, m)?,
        None => GridMips::single(fine),
    };
    progress.progress(1.0);
    report.seconds = start.elapsed().as_secs_f64();
    Ok((grid, report))
}

/// Raises the far nodes' lower bounds (`|v| > band`) by an eikonal solve from
/// the corners of cells that may hold the surface (see [`crate::mips`]).
fn propagate_beyond_band(
    values: &mut [f32],
    dims: [usize; 3],
    voxel: f32,
    band: f32,
    solver: Eikonal,
) {
    let [nx, ny, _] = dims;
    let (sy, sz) = (nx, nx * ny);
    let bounds = surface_distance_bounds(dims, voxel, solver, |[i, j, k]| {
        let b = i + sy * j + sz * k;
        [
            b,
            b + 1,
            b + sy,
            b + sy + 1,
            b + sz,
            b + sz + 1,
            b + sz + sy,
            b + sz + sy + 1,
        ]
        .map(|n| values[n])
    });
    values.par_iter_mut().zip(bounds).for_each(|(v, lb)| {
        if v.abs() > band && lb > v.abs() {
            *v = v.signum() * lb;
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stops once asked `after` times.
    struct StopAfter {
        after: u64,
        asked: std::sync::atomic::AtomicU64,
    }

    impl BakeWatch for StopAfter {
        fn stop(&self) -> bool {
            self.asked.fetch_add(1, Ordering::Relaxed) >= self.after
        }
    }

    #[test]
    fn a_watch_that_stops_cancels_both_bakes() {
        let watch = |after| StopAfter {
            after,
            asked: Default::default(),
        };
        let options = BakeOptions {
            mips: None,
            ..BakeOptions::default()
        };
        let shape = Shape::sphere(1.0).unwrap();
        let region = Aabb::new(Vec3::splat(-1.5), Vec3::splat(1.5));
        for after in [0, 5] {
            let w = watch(after);
            let got = bake_shape_watched(&shape, &region, 64, &options, &w);
            assert!(matches!(got, Err(GridError::Cancelled)), "{after}");
            // Asked once per brick until it said stop, then once per worker.
            assert!(w.asked.into_inner() < 64, "{after}");
        }
        let w = watch(u64::MAX);
        let full = bake_shape_watched(&shape, &region, 64, &options, &w).unwrap();
        assert_eq!(
            full.fine().values(),
            bake_shape(&shape, &region, 64, &options)
                .unwrap()
                .fine()
                .values()
        );

        let mesh = Mesh::torus(1.0, 0.3, 48, 24);
        for after in [0, 5] {
            let got = bake_mesh(&mesh, 48, &options, &watch(after));
            assert!(matches!(got, Err(GridError::Cancelled)), "{after}");
        }
        assert!(bake_mesh(&mesh, 48, &options, &watch(u64::MAX)).is_ok());
    }

    #[test]
    fn bakes_larger_than_the_memory_available_are_refused_with_the_figures() {
        // 1101³ nodes of f32 with mips: about 11.5 GiB, under the 16 GiB limit.
        let dims = [1101; 3];
        let options = BakeOptions {
            storage: Storage::F32,
            ..BakeOptions::default()
        };
        let ample = Some((64u64 << 30, "the memory available (MemAvailable)"));
        assert!(check_memory_against(dims, &options, ample).is_ok());
        assert!(check_memory_against(dims, &options, None).is_ok());
        let scarce = Some((8u64 << 30, "the memory available (MemAvailable)"));
        let e = check_memory_against(dims, &options, scarce).unwrap_err();
        assert_eq!(
            e.to_string(),
            "grid of 1101×1101×1101 nodes is too large: it needs 11.5 GiB, more than \
             the memory available (MemAvailable), 8.0 GiB"
        );
        // Without a machine limit below it, the bake limit is named.
        let tight = BakeOptions {
            memory_limit: 4 << 30,
            ..options
        };
        let e = check_memory_against(dims, &tight, ample).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("more than the bake limit of 4.0 GiB"),
            "{e}"
        );
    }
}
