//! Marching tetrahedra over a grid of field values: [`mesh_shape`].
//!
//! Steps:
//!
//! 1. **Nodes.** The region is covered by a grid of cubic cells; the field
//!    is evaluated at its nodes brick by brick ([`BRICK`]³ nodes). A brick
//!    whose interval bound is entirely positive, or entirely negative and
//!    away from the region's faces, gets that bound's sign without any
//!    point evaluation. In the others, the tape is simplified over the brick
//!    (the same values as the full tape's, bit for bit), its interval bound
//!    proves blocks of [`SUB`]³ nodes the same way, and the nodes of the
//!    remaining blocks go through the batch evaluator in one batch per
//!    brick. Which nodes hold a bound rather than the field is kept, so
//!    that crossed edges re-evaluate only those ends. The field is clipped by the region: `max(f, box)`, the box being
//!    the region shrunk by half a cell, so that the outermost nodes are
//!    outside and the surface closes where the region cuts the shape.
//! 2. **Signs.** A node is inside when its value is negative; 0 counts as
//!    outside, the same everywhere, so a node on the surface cannot open a
//!    hole.
//! 3. **Tetrahedra.** Every cell is split into the six tetrahedra of the
//!    Freudenthal (Kuhn) triangulation, one per order of the axes, walking
//!    from the cell's lowest corner to its highest one. Neighbouring cells
//!    split their shared faces along the same diagonal, so the tetrahedra
//!    fill the region face to face. Within a tetrahedron the surface is one
//!    triangle (one corner apart from the other three) or one quad (two and
//!    two), its corners on the tetrahedron's crossed edges.
//! 4. **Welding.** Corners are named by their grid edge (lower node × 7
//!    directions), so neighbours share them; the names are sorted, and each
//!    distinct one becomes one vertex.
//! 5. **Vertices.** Each crossed edge's vertex is found from the field at
//!    its two nodes by linear interpolation, then refined by a few steps of
//!    regula falsi (Illinois) on the field along the edge, bracketing the
//!    root. Positions never leave their edge, so refinement cannot change
//!    the topology, and keep [`KEEP_ULPS`] roundings away from its nodes,
//!    so that no two vertices coincide even where the surface passes
//!    through a node. The edges are grouped by the brick of their lower
//!    node, and each group is refined with that brick's simplified tape
//!    (simplified over the brick grown by one cell on its upper sides, so
//!    that it holds along the brick's edges; the full tape's values bit for
//!    bit there), or the full tape for bricks proven by their bound.
//!
//! The piecewise-linear surface of a sign assignment on a triangulation is
//! a closed 2-manifold that separates inside nodes from outside ones; the
//! triangles are oriented from the tetrahedron's own orientation, so the
//! mesh is watertight and faces outwards by construction, whatever the
//! field (thin parts, sharp edges, exact zeros).

use crate::error::{human_bytes, MeshError, Result};
use crate::trimesh::TriMesh;
use glam::Vec3;
use rayon::prelude::*;
use sdfray_eval::{BatchEvaluator, IntervalEvaluator};
use sdfray_shape::watch::Watch;
use sdfray_shape::{Aabb, Shape};
use sdfray_tape::Tape;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// Default memory limit of the node grid: 8 GiB.
pub const DEFAULT_MEMORY_LIMIT: u64 = 8 << 30;

/// Nodes per side of the bricks evaluated with one simplified tape.
pub(crate) const BRICK: usize = 16;

/// Nodes per side of the blocks within a brick that the interval bound of
/// the brick's tape may prove without point evaluations.
pub(crate) const SUB: usize = 4;

/// Bytes of the node grid per node (one f32). The surface comes on top,
/// growing with the square of the resolution rather than its cube: for a
/// sphere at 256 cells, 67 MB of nodes, 85 MB of edge names while welding
/// and a mesh of 32 MB.
const BYTES_PER_NODE: u64 = 4;

/// How far a vertex stays from the nodes of its edge, in units of f32
/// rounding of the coordinates.
const KEEP_ULPS: f32 = 16.0;

/// Crossed edges whose vertices are refined with one batch of evaluations.
pub(crate) const VERTEX_BATCH: usize = 4096;

/// How the surface is extracted from the node values.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum Algorithm {
    /// Manifold dual contouring ([`crate::dual`]): one vertex per piece of
    /// surface in a cell, placed by a QEF from exact gradients, so that a
    /// shape's edges and corners stay sharp; closed, oriented and manifold;
    /// about a third of the triangles of marching tetrahedra.
    #[default]
    DualContouring,
    /// Marching tetrahedra (this module): vertices on grid edges, always
    /// watertight and manifold, smooth (edges and corners are cut off).
    MarchingTetrahedra,
    /// Marching cubes ([`crate::cubes`]): vertices on grid edges, polygons
    /// per cell with ambiguous faces settled by the asymptotic decider;
    /// watertight and manifold, smooth, with about the triangles of dual
    /// contouring.
    MarchingCubes,
}

impl Algorithm {
    /// Every algorithm.
    pub const ALL: [Algorithm; 3] = [
        Algorithm::DualContouring,
        Algorithm::MarchingTetrahedra,
        Algorithm::MarchingCubes,
    ];

    /// The short name: `dc`, `mt` or `mc`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::DualContouring => "dc",
            Algorithm::MarchingTetrahedra => "mt",
            Algorithm::MarchingCubes => "mc",
        }
    }
}

impl std::str::FromStr for Algorithm {
    type Err = MeshError;

    /// `dc` (or `dual-contouring`), `mt` (or `marching-tetrahedra`) and
    /// `mc` (or `marching-cubes`).
    fn from_str(s: &str) -> Result<Algorithm> {
        match s.to_ascii_lowercase().as_str() {
            "dc" | "dual-contouring" => Ok(Algorithm::DualContouring),
            "mt" | "marching-tetrahedra" => Ok(Algorithm::MarchingTetrahedra),
            "mc" | "marching-cubes" => Ok(Algorithm::MarchingCubes),
            _ => Err(MeshError::InvalidParameter(format!(
                "unknown algorithm {s:?} (expected dc, mt or mc)"
            ))),
        }
    }
}

/// Knobs of [`mesh_shape`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshOptions {
    /// The surface extraction.
    pub algorithm: Algorithm,
    /// Steps of regula falsi on the field along each crossed edge; 0 keeps
    /// the linear interpolation of the two node values.
    pub refine_steps: u32,
    /// Largest memory the node grid may take, in bytes.
    pub memory_limit: u64,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            algorithm: Algorithm::default(),
            refine_steps: 4,
            memory_limit: DEFAULT_MEMORY_LIMIT,
        }
    }
}

/// What meshing did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshReport {
    /// Nodes per axis.
    pub dims: [usize; 3],
    /// Side of a cell.
    pub cell: f32,
    /// Bricks of nodes in all.
    pub bricks: usize,
    /// Bricks whose sign the interval bound decided without point evaluations.
    pub bricks_skipped: usize,
    /// Vertices of the mesh (grid edges the surface crosses for marching
    /// tetrahedra, pieces of surface in cells for dual contouring).
    pub vertices: usize,
    /// Seconds spent.
    pub seconds: f64,
}

/// The grid over `region` with `resolution` cells on its longest axis,
/// centred on the region (the other axes rounded up to whole cells):
/// origin, cell side and nodes per axis.
pub(crate) fn layout(region: &Aabb, resolution: u32) -> Result<(Vec3, f32, [u64; 3])> {
    if !region.is_finite() || region.is_empty() {
        return Err(MeshError::InvalidParameter(
            "the region must be a finite, non-empty box".into(),
        ));
    }
    if resolution < 1 {
        return Err(MeshError::InvalidParameter("resolution must be ≥ 1".into()));
    }
    let extent = region.max - region.min;
    let longest = extent.max_element();
    if longest.is_nan() || longest <= 0.0 {
        return Err(MeshError::InvalidParameter(
            "the region has no extent".into(),
        ));
    }
    let cell = longest / resolution as f32;
    let cells = [0, 1, 2].map(|a| ((extent[a] / cell - 1e-4).ceil().max(1.0)) as u64);
    let size = Vec3::new(cells[0] as f32, cells[1] as f32, cells[2] as f32) * cell;
    let origin = (region.min + region.max) * 0.5 - size * 0.5;
    Ok((origin, cell, cells.map(|c| c + 1)))
}

/// The region [`mesh_shape`] needs for a whole bounded shape at
/// `resolution`: its bounds grown by three cells on every side.
///
/// # Errors
/// [`MeshError::Unbounded`] when the bounds are infinite (a plane, a
/// gyroid), [`MeshError::Empty`] when they are empty.
pub fn default_region(shape: &Shape, resolution: u32) -> Result<Aabb> {
    let bounds = shape.bounds();
    if bounds.is_empty() {
        return Err(MeshError::Empty);
    }
    if !bounds.is_finite() {
        let v = |p: Vec3| format!("({}, {}, {})", p.x, p.y, p.z);
        return Err(MeshError::Unbounded {
            bounds: format!("{} .. {}", v(bounds.min), v(bounds.max)),
        });
    }
    if resolution < 7 {
        return Err(MeshError::InvalidParameter(
            "resolution must be ≥ 7 to leave three cells around the shape".into(),
        ));
    }
    // Three cells of the final grid on each side: the longest side L of the
    // bounds plus 6 cells is `resolution` cells.
    let longest = (bounds.max - bounds.min)
        .max_element()
        .max(f32::MIN_POSITIVE);
    let cell = longest / (resolution - 6) as f32;
    Ok(bounds.grown(3.0 * cell))
}

/// The triangle mesh of `shape`'s surface (its zero set) within `region`,
/// with `resolution` cells on the region's longest axis, by marching
/// tetrahedra (see the module documentation). Where the region cuts the
/// shape, the mesh is closed by caps half a cell inside the region.
///
/// # Errors
/// A region that is not a finite box, a grid over
/// [`MeshOptions::memory_limit`], a shape that does not compile or is not
/// finite at a node, more than `u32::MAX` vertices.
pub fn mesh_shape(
    shape: &Shape,
    region: &Aabb,
    resolution: u32,
    options: &MeshOptions,
) -> Result<TriMesh> {
    mesh_shape_watched(shape, region, resolution, options, &|_| {}).map(|(mesh, _)| mesh)
}

/// [`mesh_shape`], telling `progress` the fraction done (0 to 1, from any
/// thread) and asking it between bricks and stages whether to stop
/// ([`MeshError::Cancelled`]), and saying what it did.
pub fn mesh_shape_watched(
    shape: &Shape,
    region: &Aabb,
    resolution: u32,
    options: &MeshOptions,
    progress: &dyn Watch,
) -> Result<(TriMesh, MeshReport)> {
    let start = Instant::now();
    let (origin, cell, dims) = layout(region, resolution)?;
    // Marching tetrahedra's dense grid is counted here; the sparse grid of
    // dual contouring and marching cubes (crate::bricks) counts the bricks
    // its interval bound cannot prove before it allocates their values.
    if options.algorithm == Algorithm::MarchingTetrahedra {
        check_memory(dims, options.memory_limit)?;
    }
    let tape = Tape::new(shape)?;
    let mut grid = NodeGrid::new(origin, cell, dims.map(|d| d as usize));
    let check = || {
        if progress.stop() {
            Err(MeshError::Cancelled)
        } else {
            Ok(())
        }
    };
    progress.progress(0.0);
    let (mesh, bricks, bricks_skipped) = if options.algorithm == Algorithm::MarchingCubes {
        crate::cubes::contour_sparse(&grid, &tape, options, progress)?
    } else if options.algorithm == Algorithm::DualContouring {
        crate::dual::contour_sparse(&grid, &tape, options, progress)?
    } else {
        let (values, bound, tapes, proven) = grid.evaluate(&tape, progress)?;
        let bricks = proven.len();
        let bricks_skipped = proven.iter().filter(|&&p| p).count();
        grid.bound = bound;
        grid.tapes = tapes;
        grid.proven = proven;
        check()?;
        progress.progress(0.6);
        // Marching cubes and dual contouring took the sparse path above.
        let corners = grid.triangles(&values);
        check()?;
        progress.progress(0.8);
        let mesh = grid.weld(&tape, &values, corners, options.refine_steps)?;
        (mesh, bricks, bricks_skipped)
    };
    check()?;
    progress.progress(1.0);
    let report = MeshReport {
        dims: grid.dims,
        cell,
        bricks,
        bricks_skipped,
        vertices: mesh.vertices.len(),
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok((mesh, report))
}

/// Refuses a grid whose node values would exceed `limit` bytes.
fn check_memory(dims: [u64; 3], limit: u64) -> Result<()> {
    let needed = dims[0]
        .checked_mul(dims[1])
        .and_then(|n| n.checked_mul(dims[2]))
        .and_then(|n| n.checked_mul(BYTES_PER_NODE))
        .unwrap_or(u64::MAX);
    if needed <= limit && usize::try_from(needed).is_ok() {
        return Ok(());
    }
    Err(MeshError::TooLarge {
        nx: dims[0],
        ny: dims[1],
        nz: dims[2],
        kept: String::new(),
        needed_bytes: needed,
        needed: human_bytes(needed),
        limit: human_bytes(limit),
    })
}

/// The exact signed distance to the box `b`, negative inside.
fn box_distance(b: &Aabb, p: Vec3) -> f32 {
    let q = (p - b.center()).abs() - (b.max - b.min) * 0.5;
    q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
}

/// The gradient of the clipped field at `p`, from the shape's value `value`
/// and gradient `gradient` there: the clip box's where it is the larger.
fn clip_gradient(clip: &Aabb, value: f32, gradient: Vec3, p: Vec3) -> Vec3 {
    if value.is_nan() || box_distance(clip, p) <= value {
        return gradient;
    }
    let d = p - clip.center();
    let q = d.abs() - (clip.max - clip.min) * 0.5;
    let sign = Vec3::select(d.cmplt(Vec3::ZERO), Vec3::NEG_ONE, Vec3::ONE);
    if q.max_element() > 0.0 {
        (q.max(Vec3::ZERO) * sign).normalize_or_zero()
    } else {
        let axis = if q.x >= q.y && q.x >= q.z {
            0
        } else if q.y >= q.z {
            1
        } else {
            2
        };
        let mut g = Vec3::ZERO;
        g[axis] = sign[axis];
        g
    }
}

/// The grid of nodes and the region clip.
pub(crate) struct NodeGrid {
    pub(crate) origin: Vec3,
    pub(crate) cell: f32,
    pub(crate) dims: [usize; 3],
    pub(crate) clip: Aabb,
    /// By block of [`SUB`]³ nodes (x fastest), whether its values are an
    /// interval bound standing for them rather than the field itself.
    pub(crate) bound: Vec<bool>,
    /// By brick (x fastest), the tape simplified over the brick grown by one
    /// cell on its upper sides, so that it holds on every grid edge from a
    /// node of the brick; `None` where the full tape serves (bricks proven
    /// by their bound, or a tape with nothing to simplify).
    pub(crate) tapes: Vec<Option<Tape>>,
    /// By brick (x fastest), whether its interval bound proved the sign of
    /// every node of the brick grown by one cell on its upper sides: such a
    /// brick holds no crossed edge and no active cell of its own (its
    /// lowest nodes), so the scans pass over it.
    pub(crate) proven: Vec<bool>,
}

/// Corners of the six Freudenthal tetrahedra of a cell, as corner numbers
/// (bit 0: +x, bit 1: +y, bit 2: +z), and whether each is positively
/// oriented (`det(v1 − v0, v2 − v0, v3 − v0) > 0`): one per order of the
/// axes, the sign of that permutation.
const TETRAHEDRA: [([u8; 4], bool); 6] = {
    const ORDERS: [([u8; 3], bool); 6] = [
        ([0, 1, 2], true),
        ([1, 2, 0], true),
        ([2, 0, 1], true),
        ([0, 2, 1], false),
        ([2, 1, 0], false),
        ([1, 0, 2], false),
    ];
    let mut out = [([0u8; 4], true); 6];
    let mut i = 0;
    while i < 6 {
        let ([a, b, _], positive) = ORDERS[i];
        let v1 = 1u8 << a;
        let v2 = v1 | (1u8 << b);
        out[i] = ([0, v1, v2, 7], positive);
        i += 1;
    }
    out
};

impl NodeGrid {
    /// The grid of `dims` nodes from `origin`, `cell` apart, clipped half a
    /// cell inside its outer nodes, with nothing evaluated yet.
    pub(crate) fn new(origin: Vec3, cell: f32, dims: [usize; 3]) -> Self {
        let far = origin + Vec3::from_array(dims.map(|d| (d - 1) as f32)) * cell;
        Self {
            origin,
            cell,
            dims,
            clip: Aabb::new(origin, far).grown(-0.5 * cell),
            bound: Vec::new(),
            tapes: Vec::new(),
            proven: Vec::new(),
        }
    }

    pub(crate) fn node(&self, [i, j, k]: [usize; 3]) -> Vec3 {
        self.origin + Vec3::new(i as f32, j as f32, k as f32) * self.cell
    }

    fn index(&self, [i, j, k]: [usize; 3]) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// The gradient of the clipped field at `p` (see [`clip_gradient`]).
    pub(crate) fn clipped_gradient(&self, value: f32, gradient: Vec3, p: Vec3) -> Vec3 {
        clip_gradient(&self.clip, value, gradient, p)
    }

    /// Whether the brick of node `[i, j, k]` was proved by its bound (see
    /// [`NodeGrid::proven`]).
    #[cfg(test)]
    #[inline]
    pub(crate) fn is_proven(&self, [i, j, k]: [usize; 3]) -> bool {
        let [bx, by, _] = self.dims.map(|d| d.div_ceil(BRICK));
        self.proven
            .get(i / BRICK + bx * (j / BRICK + by * (k / BRICK)))
            .copied()
            .unwrap_or(false)
    }

    /// Whether the value of node `[i, j, k]` is a bound standing for the
    /// field (see [`NodeGrid::bound`]).
    pub(crate) fn is_bound(&self, [i, j, k]: [usize; 3]) -> bool {
        let [bx, by, _] = self.dims.map(|d| d.div_ceil(SUB));
        self.bound
            .get(i / SUB + bx * (j / SUB + by * (k / SUB)))
            .copied()
            .unwrap_or(true)
    }

    pub(crate) fn unindex(&self, n: usize) -> [usize; 3] {
        let [nx, ny, _] = self.dims;
        [n % nx, (n / nx) % ny, n / (nx * ny)]
    }

    /// The value standing for every node of the box from `lo` to `hi` when
    /// the bound `range` proves their sign: the bound's end nearest 0
    /// (inside only where the clip cannot turn a node outside).
    pub(crate) fn proven(&self, range: sdfray_eval::Interval, lo: Vec3, hi: Vec3) -> Option<f32> {
        if range.nan {
            None
        } else if range.lo > 0.0 {
            Some(range.lo)
        } else if range.hi < 0.0 && self.clip.min.cmplt(lo).all() && hi.cmplt(self.clip.max).all() {
            Some(range.hi)
        } else {
            None
        }
    }

    /// Step 1 for a brick `lo ..= hi - 1` (node indices, `hi` exclusive)
    /// whose own bound proved nothing: each block of SUB³ nodes that `sub`
    /// (set to the brick's tape) proves gets the proven value and is passed,
    /// by its first node, to `proven_block`; the other nodes are evaluated
    /// in one batch by `eval` and clipped. Node `(i, j, k)` goes to
    /// `values[row(j, k) + i - lo[0]]`. `scratch` and `at` are reused
    /// buffers.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn fill_brick(
        &self,
        [i0, j0, k0]: [usize; 3],
        [i1, j1, k1]: [usize; 3],
        sub: &mut IntervalEvaluator,
        eval: &mut BatchEvaluator,
        [xs, ys, zs, out]: &mut [Vec<f32>; 4],
        at: &mut Vec<usize>,
        values: &mut [f32],
        row: impl Fn(usize, usize) -> usize,
        mut proven_block: impl FnMut(usize, usize, usize),
    ) {
        xs.clear();
        ys.clear();
        zs.clear();
        at.clear();
        for sk in (k0..k1).step_by(SUB) {
            let sk1 = (sk + SUB).min(k1);
            for sj in (j0..j1).step_by(SUB) {
                let sj1 = (sj + SUB).min(j1);
                for si in (i0..i1).step_by(SUB) {
                    let si1 = (si + SUB).min(i1);
                    let lo = self.node([si, sj, sk]);
                    let hi = self.node([si1 - 1, sj1 - 1, sk1 - 1]);
                    let proven = self.proven(sub.eval_box(&Aabb::new(lo, hi)), lo, hi);
                    if proven.is_some() {
                        proven_block(si, sj, sk);
                    }
                    for k in sk..sk1 {
                        for j in sj..sj1 {
                            let r = row(j, k);
                            if let Some(v) = proven {
                                values[r + si - i0..r + si1 - i0].fill(v);
                                continue;
                            }
                            for i in si..si1 {
                                let p = self.node([i, j, k]);
                                xs.push(p.x);
                                ys.push(p.y);
                                zs.push(p.z);
                                at.push(r + i - i0);
                            }
                        }
                    }
                }
            }
        }
        out.resize(xs.len(), 0.0);
        eval.eval(xs, ys, zs, out);
        for (n, &a) in at.iter().enumerate() {
            let p = Vec3::new(xs[n], ys[n], zs[n]);
            values[a] = clipped(out[n], &self.clip, p);
        }
    }

    /// The field at every node (step 1), which blocks hold a bound, the
    /// bricks' simplified tapes and which bricks their bound proved (see
    /// the fields of [`NodeGrid`]).
    #[allow(clippy::type_complexity)]
    pub(crate) fn evaluate(
        &self,
        tape: &Tape,
        progress: &dyn Watch,
    ) -> Result<(Vec<f32>, Vec<bool>, Vec<Option<Tape>>, Vec<bool>)> {
        let [nx, ny, nz] = self.dims;
        let slab = nx * ny;
        let mut values = vec![0f32; slab * nz];
        let [bx, by, bz] = self.dims.map(|d| d.div_ceil(SUB));
        let block_slab = bx * by;
        let mut bound = vec![false; block_slab * bz];
        let prune = tape.choice_count() > 0 || !tape.blobs().is_empty();
        let per_axis = self.dims.map(|d| d.div_ceil(BRICK));
        let bricks = per_axis[0] * per_axis[1] * per_axis[2];
        let done = AtomicUsize::new(0);
        let stopped = AtomicBool::new(false);
        let layers: Vec<Vec<(Option<Tape>, bool)>> = values
            .par_chunks_mut(slab * BRICK)
            .zip(bound.par_chunks_mut(block_slab * (BRICK / SUB)))
            .enumerate()
            .map_init(
                || {
                    (
                        BatchEvaluator::new(tape),
                        IntervalEvaluator::new(tape),
                        IntervalEvaluator::new(tape),
                        Vec::new(),
                        [(); 4].map(|_| Vec::with_capacity(BRICK * BRICK * BRICK)),
                        Vec::with_capacity(BRICK * BRICK * BRICK),
                    )
                },
                |(eval, interval, sub, choices, scratch, at), (kb, (chunk, flags))| {
                    // Per brick of the layer: its tape, and whether proven.
                    let mut tapes = Vec::with_capacity(per_axis[0] * per_axis[1]);
                    // Marks the block of node (i, j, k) as holding a bound.
                    let mut mark = |i: usize, j: usize, k: usize| {
                        flags[(k - kb * BRICK) / SUB * block_slab + j / SUB * bx + i / SUB] = true;
                    };
                    let k0 = kb * BRICK;
                    let k1 = (k0 + BRICK).min(nz);
                    for j0 in (0..ny).step_by(BRICK) {
                        let j1 = (j0 + BRICK).min(ny);
                        for i0 in (0..nx).step_by(BRICK) {
                            if progress.stop() {
                                stopped.store(true, Ordering::Relaxed);
                                return tapes;
                            }
                            let i1 = (i0 + BRICK).min(nx);
                            let lo = self.node([i0, j0, k0]);
                            let hi = self.node([i1 - 1, j1 - 1, k1 - 1]);
                            // The bound and the tape hold one cell beyond the
                            // brick's upper faces too: on its nodes' edges.
                            let far = self.node([i1.min(nx - 1), j1.min(ny - 1), k1.min(nz - 1)]);
                            let range =
                                interval.eval_box_choices(tape, &Aabb::new(lo, far), choices);
                            if let Some(v) = self.proven(range, lo, hi) {
                                for k in k0..k1 {
                                    for j in j0..j1 {
                                        let row = (k - k0) * slab + j * nx;
                                        chunk[row + i0..row + i1].fill(v);
                                    }
                                }
                                for k in (k0..k1).step_by(SUB) {
                                    for j in (j0..j1).step_by(SUB) {
                                        for i in (i0..i1).step_by(SUB) {
                                            mark(i, j, k);
                                        }
                                    }
                                }
                                // Proved over the grown box too, so that the
                                // scans may pass over it, unless the clip turns
                                // the far nodes outside (the region's last node).
                                let grown_inside = far.cmplt(self.clip.max).all();
                                tapes.push((None, v > 0.0 || grown_inside));
                            } else {
                                if prune {
                                    let local = tape.simplify_in(choices, interval.blob_regions());
                                    eval.set_tape(&local);
                                    sub.set_tape(&local);
                                    tapes
                                        .push(((local.len() < tape.len()).then_some(local), false));
                                } else {
                                    tapes.push((None, false));
                                }
                                self.fill_brick(
                                    [i0, j0, k0],
                                    [i1, j1, k1],
                                    sub,
                                    eval,
                                    scratch,
                                    at,
                                    chunk,
                                    |j, k| (k - k0) * slab + j * nx + i0,
                                    &mut mark,
                                );
                            }
                            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                            progress.progress(0.6 * n as f32 / bricks as f32);
                        }
                    }
                    tapes
                },
            )
            .collect();
        if stopped.into_inner() {
            return Err(MeshError::Cancelled);
        }
        // Chunks checked without an early exit (which vectorizes); the first
        // bad value searched for only in a chunk that has one.
        let bad = values
            .par_chunks(1 << 16)
            .enumerate()
            .find_map_first(|(c, chunk)| {
                let finite = chunk.iter().fold(true, |ok, v| ok & v.is_finite());
                (!finite)
                    .then(|| chunk.iter().position(|v| !v.is_finite()))
                    .flatten()
                    .map(|i| (c << 16) + i)
            });
        if let Some(n) = bad {
            let p = self.node(self.unindex(n));
            return Err(MeshError::NotFinite {
                x: p.x,
                y: p.y,
                z: p.z,
                value: values[n],
            });
        }
        let (tapes, proven) = layers.into_iter().flatten().unzip();
        Ok((values, bound, tapes, proven))
    }

    /// The triangles of every cell (step 3), their corners named by grid edge.
    fn triangles(&self, values: &[f32]) -> Vec<[u64; 3]> {
        let [nx, ny, nz] = self.dims;
        let layers: Vec<Vec<[u64; 3]>> = (0..nz - 1)
            .into_par_iter()
            .map(|k| {
                let mut out = Vec::new();
                for j in 0..ny - 1 {
                    for i in 0..nx - 1 {
                        let base = self.index([i, j, k]);
                        let corner_node = |c: u8| {
                            base + (c & 1) as usize
                                + ((c >> 1) & 1) as usize * nx
                                + ((c >> 2) & 1) as usize * nx * ny
                        };
                        let mut inside = 0u8;
                        for c in 0..8u8 {
                            if values[corner_node(c)] < 0.0 {
                                inside |= 1 << c;
                            }
                        }
                        if inside == 0 || inside == 0xff {
                            continue;
                        }
                        // The grid edge between two corners of one
                        // tetrahedron: one's bits hold the other's.
                        let edge = |a: u8, b: u8| -> u64 {
                            let low = a & b;
                            let direction = (a ^ b) - 1;
                            corner_node(low) as u64 * 7 + u64::from(direction)
                        };
                        for (corners, positive) in TETRAHEDRA {
                            let flags = corners.map(|c| inside & (1 << c) != 0);
                            tetrahedron(corners, positive, flags, &edge, &mut out);
                        }
                    }
                }
                out
            })
            .collect();
        layers.concat()
    }

    /// The brick (x fastest) of node `n`.
    fn brick_of(&self, n: usize) -> usize {
        let [i, j, k] = self.unindex(n);
        let [bx, by, _] = self.dims.map(|d| d.div_ceil(BRICK));
        i / BRICK + bx * (j / BRICK + by * (k / BRICK))
    }

    /// `f(state, tape, names, out)` over the grid edges `names`, in groups
    /// of at most [`VERTEX_BATCH`] edges whose lower nodes share a brick,
    /// `tape` being that brick's simplified tape (the full `tape` where it
    /// has none), in parallel; `f` pushes one item per name to `out`, and
    /// the items come back in the order of `names`. The simplified tapes
    /// give the full tape's values bit for bit on those edges, so the result
    /// does not depend on the grouping.
    pub(crate) fn by_brick<S, T, I, F>(&self, tape: &Tape, names: &[u64], init: I, f: F) -> Vec<T>
    where
        S: Send,
        T: Send + Copy + Default,
        I: Fn() -> S + Sync + Send,
        F: Fn(&mut S, &Tape, &[u64], &mut Vec<T>) + Sync + Send,
    {
        // The names' indices grouped by brick (a counting sort), each
        // brick's in the order of `names`.
        let bricks: Vec<u32> = names
            .par_iter()
            .map(|&name| self.brick_of((name / 7) as usize) as u32)
            .collect();
        let [bx, by, bz] = self.dims.map(|d| d.div_ceil(BRICK));
        let mut start = vec![0u32; bx * by * bz + 1];
        for &b in &bricks {
            start[b as usize + 1] += 1;
        }
        for b in 1..start.len() {
            start[b] += start[b - 1];
        }
        let mut order = vec![0u32; names.len()];
        let mut next = start.clone();
        for (x, &b) in bricks.iter().enumerate() {
            order[next[b as usize] as usize] = x as u32;
            next[b as usize] += 1;
        }
        let groups: Vec<(usize, &[u32])> = start
            .windows(2)
            .enumerate()
            .filter(|(_, w)| w[0] < w[1])
            .flat_map(|(b, w)| {
                order[w[0] as usize..w[1] as usize]
                    .chunks(VERTEX_BATCH)
                    .map(move |g| (b, g))
            })
            .collect();
        let results: Vec<Vec<T>> = groups
            .par_iter()
            .map_init(
                || (init(), Vec::new()),
                |(state, group_names), &(brick, group)| {
                    group_names.clear();
                    group_names.extend(group.iter().map(|&x| names[x as usize]));
                    let local = self
                        .tapes
                        .get(brick)
                        .and_then(Option::as_ref)
                        .unwrap_or(tape);
                    let mut out = Vec::with_capacity(group.len());
                    f(state, local, group_names, &mut out);
                    debug_assert_eq!(out.len(), group.len());
                    out
                },
            )
            .collect();
        let mut all = vec![T::default(); names.len()];
        for ((_, group), items) in groups.iter().zip(results) {
            for (&x, item) in group.iter().zip(items) {
                all[x as usize] = item;
            }
        }
        all
    }

    /// The vertex of each grid edge of `names` on its edge (step 5).
    pub(crate) fn place_vertices(
        &self,
        tape: &Tape,
        values: &[f32],
        names: &[u64],
        refine_steps: u32,
    ) -> Vec<Vec3> {
        self.by_brick(
            tape,
            names,
            || (BatchEvaluator::new(tape), EdgeBatch::default()),
            |(eval, batch), local, names, out| {
                eval.set_tape(local);
                out.resize(names.len(), Vec3::ZERO);
                batch.place(self, eval, values, names, refine_steps, out);
            },
        )
    }

    /// The two nodes of a grid edge name, lower first.
    #[cfg(test)]
    fn edge_nodes(&self, name: u64) -> (usize, usize) {
        let node = (name / 7) as usize;
        let direction = (name % 7) as u8 + 1;
        let [i, j, k] = self.unindex(node);
        let other = [
            i + (direction & 1) as usize,
            j + ((direction >> 1) & 1) as usize,
            k + ((direction >> 2) & 1) as usize,
        ];
        (node, self.index(other))
    }

    /// One vertex per distinct edge name (step 4), placed on its edge (step 5).
    fn weld(
        &self,
        tape: &Tape,
        values: &[f32],
        corners: Vec<[u64; 3]>,
        refine_steps: u32,
    ) -> Result<TriMesh> {
        let mut names: Vec<u64> = corners.iter().flatten().copied().collect();
        names.par_sort_unstable();
        names.dedup();
        if names.len() > u32::MAX as usize {
            return Err(MeshError::TooManyVertices(names.len() as u64));
        }
        let triangles: Vec<[u32; 3]> = corners
            .par_iter()
            .map(|t| {
                t.map(|name| {
                    names
                        .binary_search(&name)
                        .expect("every corner's edge is among the names") as u32
                })
            })
            .collect();
        drop(corners);
        let vertices = self.place_vertices(tape, values, &names, refine_steps);
        Ok(TriMesh {
            vertices,
            triangles,
        })
    }
}

/// The field clipped by the region's box; NaN stays NaN (`f32::max` would
/// drop it), for the check that refuses it.
pub(crate) fn clipped(value: f32, clip: &Aabb, p: Vec3) -> f32 {
    if value.is_nan() {
        value
    } else {
        value.max(box_distance(clip, p))
    }
}

/// The triangles of one tetrahedron (`corners`, positively oriented or
/// not, `inside` per corner), pushed as triples of edge names.
///
/// For a positively oriented tetrahedron (a, b, c, d), the face (b, c, d)
/// read in that order faces away from a. So with a alone inside, the
/// triangle (ab, ac, ad) — that face moved towards a — faces outwards;
/// with a alone outside, (ab, ad, ac) does. With a and b inside, the quad
/// (ac, ad, bd, bc) faces from the edge ab towards cd. Any order of the
/// corners is brought to one of these by an even permutation (keeping the
/// orientation) with the lone or inside corners first.
fn tetrahedron(
    corners: [u8; 4],
    positive: bool,
    inside: [bool; 4],
    edge: &impl Fn(u8, u8) -> u64,
    out: &mut Vec<[u64; 3]>,
) {
    let count = inside.iter().filter(|&&x| x).count();
    if count == 0 || count == 4 {
        return;
    }
    // Positions 0..4 with the lone corner (or the two inside ones) first.
    let lone_is_inside = count == 1;
    let first = |p: usize| {
        if count == 2 {
            inside[p]
        } else {
            inside[p] == lone_is_inside
        }
    };
    let mut order = [0usize; 4];
    let mut n = 0;
    for p in (0..4).filter(|&p| first(p)) {
        order[n] = p;
        n += 1;
    }
    for p in (0..4).filter(|&p| !first(p)) {
        order[n] = p;
        n += 1;
    }
    let mut inversions = 0;
    for x in 0..4 {
        for y in x + 1..4 {
            if order[x] > order[y] {
                inversions += 1;
            }
        }
    }
    // Odd permutation or negative tetrahedron (not both): swap the last two,
    // which lie in the same group in every case.
    if (inversions % 2 == 1) == positive {
        order.swap(2, 3);
    }
    let [a, b, c, d] = order.map(|p| corners[p]);
    match count {
        1 => out.push([edge(a, b), edge(a, c), edge(a, d)]),
        3 => out.push([edge(a, b), edge(a, d), edge(a, c)]),
        _ => {
            let (ac, ad, bd, bc) = (edge(a, c), edge(a, d), edge(b, d), edge(b, c));
            out.push([ac, ad, bd]);
            out.push([ac, bd, bc]);
        }
    }
}

/// Scratch space to place a batch of vertices on their edges.
#[derive(Default)]
pub(crate) struct EdgeBatch {
    /// Inside end (negative value) and outside end of each edge.
    inner: Vec<Vec3>,
    outer: Vec<Vec3>,
    /// The node values at the two ends (inside end first), as stored.
    stored: Vec<(f32, f32)>,
    /// Ends whose stored value is only a bound: (edge, inner end?).
    again: Vec<(u32, bool)>,
    /// The bracket: parameters from inner to outer, the field there, and
    /// the weights (the field, halved by Illinois' rule) that choose the
    /// next point.
    t_in: Vec<f32>,
    t_out: Vec<f32>,
    f_in: Vec<f32>,
    f_out: Vec<f32>,
    w_in: Vec<f32>,
    w_out: Vec<f32>,
    /// The evaluated point closest to the surface so far (smallest |f|).
    best_t: Vec<f32>,
    best_f: Vec<f32>,
    /// Which end the last step replaced (for Illinois' halving).
    last_side: Vec<i8>,
    t: Vec<f32>,
    /// The edges still being refined.
    active: Vec<u32>,
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    values: Vec<f32>,
}

/// Refinement of an edge's vertex stops once a step moves it by less than
/// this fraction of the edge (a millionth of a cell, well below the f32
/// rounding of most coordinates' last digits that matter: vertices are
/// promised within 10⁻⁴ cell).
const SETTLED: f32 = 1e-6;

impl EdgeBatch {
    /// Evaluates the clipped field at the points `xs`, `ys`, `zs` into
    /// `values`.
    fn eval_points(&mut self, clip: &Aabb, eval: &mut BatchEvaluator) {
        let n = self.xs.len();
        self.values.resize(n, 0.0);
        eval.eval(&self.xs, &self.ys, &self.zs, &mut self.values);
        for i in 0..n {
            let p = Vec3::new(self.xs[i], self.ys[i], self.zs[i]);
            self.values[i] = clipped(self.values[i], clip, p);
        }
    }

    /// Places the vertices of the edges `names` into `out` (step 5).
    pub(crate) fn place(
        &mut self,
        grid: &NodeGrid,
        eval: &mut BatchEvaluator,
        values: &[f32],
        names: &[u64],
        refine_steps: u32,
        out: &mut [Vec3],
    ) {
        let [nx, ny, _] = grid.dims;
        let slab = nx * ny;
        self.clear();
        for &name in names {
            let a = (name / 7) as usize;
            let direction = (name % 7) as usize + 1;
            let ia = grid.unindex(a);
            let ib = [
                ia[0] + (direction & 1),
                ia[1] + ((direction >> 1) & 1),
                ia[2] + (direction >> 2),
            ];
            let b = a + (direction & 1) + ((direction >> 1) & 1) * nx + (direction >> 2) * slab;
            self.push(
                (grid.node(ia), values[a], grid.is_bound(ia)),
                (grid.node(ib), values[b], grid.is_bound(ib)),
            );
        }
        self.finish(&grid.clip, eval, refine_steps, out);
    }

    /// Empties the batch.
    pub(crate) fn clear(&mut self) {
        self.inner.clear();
        self.outer.clear();
        self.stored.clear();
        self.again.clear();
    }

    /// Adds the edge between two nodes, each given as its point, its stored
    /// value and whether that value is only a bound; their values must
    /// disagree in sign.
    #[inline]
    pub(crate) fn push(
        &mut self,
        (pa, va, ba): (Vec3, f32, bool),
        (pb, vb, bb): (Vec3, f32, bool),
    ) {
        let e = self.inner.len() as u32;
        let (inner_bound, outer_bound) = if va < 0.0 {
            self.inner.push(pa);
            self.outer.push(pb);
            self.stored.push((va, vb));
            (ba, bb)
        } else {
            self.inner.push(pb);
            self.outer.push(pa);
            self.stored.push((vb, va));
            (bb, ba)
        };
        if inner_bound {
            self.again.push((e, true));
        }
        if outer_bound {
            self.again.push((e, false));
        }
    }

    /// Places the vertices of the edges pushed since the last
    /// [`EdgeBatch::clear`] into `out`, in their order, on the field clipped
    /// by `clip`.
    // The loops index several arrays of the batch by the edge number.
    #[allow(clippy::needless_range_loop)]
    pub(crate) fn finish(
        &mut self,
        clip: &Aabb,
        eval: &mut BatchEvaluator,
        refine_steps: u32,
        out: &mut [Vec3],
    ) {
        let n = self.inner.len();
        self.f_in.clear();
        self.f_out.clear();
        self.f_in.extend(self.stored.iter().map(|s| s.0));
        self.f_out.extend(self.stored.iter().map(|s| s.1));
        // The field at the ends whose values are only bounds (skipped
        // bricks and blocks); the others hold it already.
        if !self.again.is_empty() {
            self.xs.clear();
            self.ys.clear();
            self.zs.clear();
            for &(e, inner) in &self.again {
                let e = e as usize;
                let p = if inner { self.inner[e] } else { self.outer[e] };
                self.xs.push(p.x);
                self.ys.push(p.y);
                self.zs.push(p.z);
            }
            self.eval_points(clip, eval);
            for (x, &(e, inner)) in self.again.iter().enumerate() {
                let v = self.values[x];
                if inner {
                    self.f_in[e as usize] = v;
                } else {
                    self.f_out[e as usize] = v;
                }
            }
        }
        for i in 0..n {
            // Should the evaluation disagree with the proven sign (rounding
            // at an exact zero), the stored values still bracket the root.
            if !(self.f_in[i] < 0.0 && self.f_out[i] >= 0.0) {
                (self.f_in[i], self.f_out[i]) = self.stored[i];
            }
        }
        self.t_in.clear();
        self.t_in.resize(n, 0.0);
        self.t_out.clear();
        self.t_out.resize(n, 1.0);
        self.last_side.clear();
        self.last_side.resize(n, 0);
        self.t.resize(n, 0.0);
        self.w_in.clone_from(&self.f_in);
        self.w_out.clone_from(&self.f_out);
        // The root of the line through (t0, f0) and (t1, f1), in [t0, t1].
        let secant = |t0: f32, f0: f32, t1: f32, f1: f32| {
            let w = f0 / (f0 - f1);
            let t = t0 + (t1 - t0) * if w.is_finite() { w } else { 0.5 };
            t.clamp(t0, t1)
        };
        for i in 0..n {
            self.t[i] = secant(0.0, self.f_in[i], 1.0, self.f_out[i]);
        }
        // Without refinement, the linear interpolation is the answer.
        self.best_t.clone_from(&self.t);
        self.best_f.clear();
        self.best_f.resize(n, f32::INFINITY);
        self.active.clear();
        self.active.extend(0..n as u32);
        for _ in 0..refine_steps {
            if self.active.is_empty() {
                break;
            }
            self.xs.clear();
            self.ys.clear();
            self.zs.clear();
            for &i in &self.active {
                let i = i as usize;
                let p = self.inner[i].lerp(self.outer[i], self.t[i]);
                self.xs.push(p.x);
                self.ys.push(p.y);
                self.zs.push(p.z);
            }
            self.eval_points(clip, eval);
            let mut kept = 0;
            for x in 0..self.active.len() {
                let i = self.active[x] as usize;
                let (t, f) = (self.t[i], self.values[x]);
                if f.abs() < self.best_f[i] {
                    self.best_t[i] = t;
                    self.best_f[i] = f.abs();
                }
                if f == 0.0 {
                    // On the surface: settled.
                    self.t_in[i] = t;
                    self.t_out[i] = t;
                    continue;
                }
                let side = if f < 0.0 { -1 } else { 1 };
                if side < 0 {
                    self.t_in[i] = t;
                    self.f_in[i] = f;
                    self.w_in[i] = f;
                    if self.last_side[i] < 0 {
                        self.w_out[i] *= 0.5;
                    }
                } else {
                    self.t_out[i] = t;
                    self.f_out[i] = f;
                    self.w_out[i] = f;
                    if self.last_side[i] > 0 {
                        self.w_in[i] *= 0.5;
                    }
                }
                self.last_side[i] = side;
                let next = secant(self.t_in[i], self.w_in[i], self.t_out[i], self.w_out[i]);
                self.t[i] = next;
                // An edge whose next step would hardly move its point is
                // settled (its best point so far stands).
                if (next - t).abs() > SETTLED {
                    self.active[kept] = i as u32;
                    kept += 1;
                }
            }
            self.active.truncate(kept);
        }
        // A vertex keeps a few units of f32 rounding away from both nodes of
        // its edge: the edges of a node on (or within rounding of) the
        // surface then give distinct vertices, not copies of the node
        // (which readers of STL merge, making the mesh non-manifold).
        for i in 0..n {
            let (a, b) = (self.inner[i], self.outer[i]);
            let length = (b - a).length();
            let scale = a.abs().max(b.abs()).max_element().max(length);
            let keep = (KEEP_ULPS * f32::EPSILON * scale / length).min(0.25);
            out[i] = a.lerp(b, self.best_t[i].clamp(keep, 1.0 - keep));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tetrahedra_fill_the_cube_with_their_orientation() {
        let corner = |c: u8| Vec3::new((c & 1) as f32, ((c >> 1) & 1) as f32, (c >> 2) as f32);
        let mut volume = 0.0;
        for (v, positive) in TETRAHEDRA {
            let [a, b, c, d] = v.map(corner);
            let det = (b - a).dot((c - a).cross(d - a));
            assert_eq!(det > 0.0, positive, "{v:?}");
            volume += det.abs() / 6.0;
        }
        assert!((volume - 1.0).abs() < 1e-6);
    }

    #[test]
    fn every_case_of_a_tetrahedron_faces_from_inside_to_outside() {
        let corner = |c: u8| Vec3::new((c & 1) as f32, ((c >> 1) & 1) as f32, (c >> 2) as f32);
        for (corners, positive) in TETRAHEDRA {
            for mask in 1..15u8 {
                let inside = [0, 1, 2, 3].map(|p| mask & (1 << p) != 0);
                // Edge names: the midpoint, as a code of the two corners.
                let edge = |a: u8, b: u8| u64::from(a.min(b)) * 8 + u64::from(a.max(b));
                let mut out = Vec::new();
                tetrahedron(corners, positive, inside, &edge, &mut out);
                let mid = |e: u64| (corner((e / 8) as u8) + corner((e % 8) as u8)) * 0.5;
                let centre = |want: bool| {
                    let ps: Vec<Vec3> = (0..4)
                        .filter(|&p| inside[p] == want)
                        .map(|p| corner(corners[p]))
                        .collect();
                    ps.iter().copied().sum::<Vec3>() / ps.len() as f32
                };
                let outward = centre(false) - centre(true);
                assert_eq!(out.len(), if mask.count_ones() == 2 { 2 } else { 1 });
                for t in out {
                    let [a, b, c] = t.map(mid);
                    let normal = (b - a).cross(c - a);
                    assert!(normal.dot(outward) > 0.0, "{corners:?} {mask:#b}");
                }
            }
        }
    }

    #[test]
    fn brick_tapes_place_the_vertices_of_the_full_tape() {
        // A shape with choices (unions, a difference) so that bricks get
        // simplified tapes; 40 cells so that edges cross brick boundaries.
        let a = Shape::sphere(0.6).unwrap();
        let b = Shape::cube(Vec3::splat(0.9)).unwrap();
        let c = Shape::infinite_cylinder(0.25).unwrap();
        let shape = a.union(&b).difference(&c, 0.0).unwrap();
        let region = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let (origin, cell, dims) = layout(&region, 40).unwrap();
        let tape = Tape::new(&shape).unwrap();
        let mut grid = NodeGrid::new(origin, cell, dims.map(|d| d as usize));
        let (values, bound, tapes, proven) = grid.evaluate(&tape, &|_: f32| {}).unwrap();
        grid.bound = bound;
        grid.proven = proven;
        let simplified = tapes
            .iter()
            .flatten()
            .filter(|t| t.len() < tape.len())
            .count();
        assert!(simplified > 0, "no brick got a shorter tape");
        let crossings = crate::edges::Crossings::scan(&grid, &values, |n, _, _| Some(n)).unwrap();
        let names = &crossings.names;
        assert!(names.len() > 1000, "{} crossed edges", names.len());
        let full = grid.place_vertices(&tape, &values, names, 4);
        grid.tapes = tapes;
        let by_brick = grid.place_vertices(&tape, &values, names, 4);
        assert_eq!(full.len(), names.len());
        for (i, (p, q)) in full.iter().zip(&by_brick).enumerate() {
            assert_eq!(
                p.to_array().map(f32::to_bits),
                q.to_array().map(f32::to_bits),
                "edge {i}"
            );
        }
        // And each vertex lies on its own edge.
        for (&name, p) in names.iter().zip(&by_brick) {
            let (a, b) = grid.edge_nodes(name);
            let (pa, pb) = (grid.node(grid.unindex(a)), grid.node(grid.unindex(b)));
            let t = (*p - pa).dot(pb - pa) / (pb - pa).length_squared();
            assert!((0.0..=1.0).contains(&t), "{name}: {t}");
            assert!(
                (pa.lerp(pb, t) - *p).length() < 1e-5 * cell,
                "{name} off its edge"
            );
        }
    }

    #[test]
    fn oversized_grids_are_refused_with_the_figure() {
        let e = check_memory([1001, 1001, 1001], 1 << 30).unwrap_err();
        assert!(e.to_string().contains("3.7 GiB"), "{e}");
        assert!(check_memory([u64::MAX, 2, 2], 1 << 30).is_err());
    }
}
