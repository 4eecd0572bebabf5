//! Marching cubes over the node grid of [`crate::march`]: vertices on the
//! crossed grid edges, shared by the cells around them, and in each cell the
//! polygons that join them, from a case table derived here.
//!
//! Steps, after the nodes are evaluated (step 1 of [`crate::march`], bricks
//! proved by the interval bound skipped, simplified tapes per brick) into
//! the sparse grid of [`crate::bricks`], which keeps values only for the
//! bricks the bound did not prove. Steps 1 and 2 run brick by brick on
//! the brick's window of nodes (its own and its upper faces'), the cells'
//! signs read as bit rows, each brick's crossed edges refined in one batch
//! with its tape; steps 3 and 4 then join each cell's edges, its own
//! brick's through a table, its neighbours' by a search in their sorted
//! lists. The triangles are those of the dense grid, bit for bit
//! (`the_sparse_grid_gives_the_triangles_of_the_dense_grid`).
//!
//! 1. **Cells.** A cell whose eight corners do not all agree in sign is
//!    active. A face of it whose corners alternate in sign (two diagonal
//!    corners inside, two outside) is ambiguous; the asymptotic decider
//!    (Nielson and Hamann, 1991) settles it from the face's four values
//!    alone: the bilinear interpolant's saddle is inside, and the inside
//!    corners joined across the face, when the product of the inside
//!    values exceeds the product of the outside ones. The two cells that
//!    share the face compute the same two products, so they agree.
//! 2. **Vertices.** Each crossed grid edge gets one vertex where the field
//!    crosses 0: linear interpolation then regula falsi, as in marching
//!    tetrahedra ([`crate::march`]).
//! 3. **Polygons.** On each face of a cell the surface is a set of
//!    segments between the face's crossed edges (none, one, or two on an
//!    ambiguous face, as decided), each directed so that the inside lies to
//!    its left seen from outside the cell. Every crossed edge of the cell
//!    lies on two faces, starting a segment on one and ending one on the
//!    other, so the segments chain into closed loops, one polygon each.
//! 4. **Triangles.** A polygon is split into a fan from one of its
//!    vertices, chosen so that no diagonal joins two vertices on a common
//!    face of the cell: such a diagonal could also be drawn by the cell on
//!    the other side. A polygon without such a vertex (it crosses one face
//!    twice) gets a vertex of its own at its mean point instead, joined to
//!    each of its sides.
//!
//! The case table (cells by inside mask and the decisions on their
//! ambiguous faces) is built by these rules when first used, not written
//! out by hand.
//!
//! What this gives, whatever the field: each side of a polygon is a
//! segment on a face, drawn in opposite directions by the two cells that
//! share the face, and every other edge of a triangle is inside one cell;
//! with the region clip keeping the outermost nodes outside, the mesh is
//! **closed, edge-manifold and consistently oriented**, its normals towards
//! positive field. The ambiguity inside a cell (whether two pieces join
//! through its middle) is not decided: the loops are taken as they come,
//! which keeps the mesh watertight but may differ from the trilinear
//! interpolant's topology there.

use crate::bricks::{local_index, Bricks, Window, SIDE};
use crate::dual::edge_corners;
use crate::edges::inside;
#[cfg(test)]
use crate::edges::Crossings;
use crate::error::{MeshError, Result};
use crate::march::{EdgeBatch, MeshOptions, NodeGrid, BRICK};
use crate::trimesh::TriMesh;
use glam::Vec3;
use rayon::prelude::*;
use sdfray_eval::{BatchEvaluator, GradientBatchEvaluator};
use sdfray_shape::watch::Watch;
use sdfray_tape::Tape;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::LazyLock;

/// The most triangles of one cell: its polygons have at most 12 vertices in
/// all, and a polygon of n vertices gives at most n triangles.
const MAX_TRIANGLES: usize = 12;

/// The triangulation of one case: corners are cube edges (0..12, numbered
/// as in [`edge_corners`]) or polygon centres (12 + the centre's number).
#[derive(Clone, Copy)]
pub(crate) struct Case {
    triangles: [[u8; 3]; MAX_TRIANGLES],
    count: u8,
    /// Per centre, the cube edges of its polygon (bit per edge).
    centres: [u16; 4],
    centre_count: u8,
    /// Per cube edge, the polygon (loop of step 3) that holds it, or
    /// [`NO_POLYGON`] when it is not crossed: the connected components of
    /// the cell's surface, one vertex each in dual contouring.
    pub(crate) polygon: [u8; 12],
    /// Polygons of the cell.
    pub(crate) polygons: u8,
    /// Faces (bit per face, numbered as in [`face_corners`]) whose two
    /// segments belong to one polygon: the polygon crosses that face twice.
    pub(crate) doubled: u8,
    /// Per face, the cube edges of its first segment (bit per edge): the
    /// one holding the face's lowest crossed cube edge.
    pub(crate) first_segment: [u16; 6],
}

/// [`Case::polygon`] of a cube edge the surface does not cross.
pub(crate) const NO_POLYGON: u8 = u8::MAX;

impl Case {
    const EMPTY: Case = Case {
        triangles: [[0; 3]; MAX_TRIANGLES],
        count: 0,
        centres: [0; 4],
        centre_count: 0,
        polygon: [NO_POLYGON; 12],
        polygons: 0,
        doubled: 0,
        first_segment: [0; 6],
    };
}

/// The corners of cube face `f` (axis `f / 2`, at coordinate `f % 2` along
/// it), in cyclic order.
pub(crate) fn face_corners(f: usize) -> [u8; 4] {
    let a = f / 2;
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    let base = ((f & 1) as u8) << a;
    [base, base | 1 << b, base | 1 << b | 1 << c, base | 1 << c]
}

/// The cube edge between corners `x` and `y` (differing along one axis).
fn cube_edge(x: u8, y: u8) -> usize {
    let low = x & y;
    let a = (x ^ y).trailing_zeros() as usize;
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    a * 4 + ((low >> b) & 1) as usize + 2 * ((low >> c) & 1) as usize
}

/// The two faces that cube edge `e` lies on.
fn edge_faces(e: usize) -> [usize; 2] {
    let a = e / 4;
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    [b * 2 + (e & 1), c * 2 + ((e >> 1) & 1)]
}

fn corner_point(c: u8) -> Vec3 {
    Vec3::new(f32::from(c & 1), f32::from((c >> 1) & 1), f32::from(c >> 2))
}

fn edge_midpoint(e: usize) -> Vec3 {
    let (a, b) = edge_corners(e);
    (corner_point(a) + corner_point(b)) * 0.5
}

/// The faces of each inside mask whose corners alternate in sign (bit per face).
pub(crate) static AMBIGUOUS: LazyLock<[u8; 256]> = LazyLock::new(|| {
    let mut out = [0u8; 256];
    for (mask, bits) in out.iter_mut().enumerate() {
        for f in 0..6 {
            let q = face_corners(f).map(|c| mask & (1 << c) != 0);
            if q[0] == q[2] && q[1] == q[3] && q[0] != q[1] {
                *bits |= 1 << f;
            }
        }
    }
    out
});

/// Cases by `mask × 64 + joined`, `joined` holding per ambiguous face
/// whether its inside corners are joined across it (other bits 0).
pub(crate) static CASES: LazyLock<Vec<Case>> = LazyLock::new(|| {
    let mut cases = vec![Case::EMPTY; 256 * 64];
    for mask in 0..256usize {
        let ambiguous = AMBIGUOUS[mask];
        for joined in 0..64u8 {
            if joined & !ambiguous == 0 {
                cases[mask * 64 + joined as usize] = derive_case(mask as u8, joined);
            }
        }
    }
    cases
});

/// The segments of one face (step 3): pairs of cube edges, directed.
fn face_segments(mask: u8, joined: bool, f: usize, out: &mut Vec<(usize, usize)>) {
    let q = face_corners(f);
    let ins = q.map(|c| mask & (1 << c) != 0);
    let count = ins.iter().filter(|&&x| x).count();
    if count == 0 || count == 4 {
        return;
    }
    let a = f / 2;
    let mut normal = Vec3::ZERO;
    normal[a] = if f & 1 == 1 { 1.0 } else { -1.0 };
    // A segment from edge p to edge q with `toward` a point on its inside
    // side, directed so that (q − p) × normal points to that side.
    let mut push = |p: usize, e: usize, toward: Vec3| {
        let (pp, pq) = (edge_midpoint(p), edge_midpoint(e));
        let side = (pq - pp).cross(normal).dot(toward - (pp + pq) * 0.5);
        out.push(if side > 0.0 { (p, e) } else { (e, p) });
    };
    // The segment cutting off corner i, of its two face edges.
    let cut = |i: usize| {
        (
            cube_edge(q[(i + 3) % 4], q[i]),
            cube_edge(q[i], q[(i + 1) % 4]),
        )
    };
    // A point on the inside side of the segment cutting off corner i: the
    // corner if inside, else the face's centre.
    let toward = |i: usize| {
        if ins[i] {
            corner_point(q[i])
        } else {
            (corner_point(q[0]) + corner_point(q[2])) * 0.5
        }
    };
    if count != 2 {
        let lone = (0..4)
            .find(|&i| ins[i] == (count == 1))
            .expect("one corner differs");
        let (p, e) = cut(lone);
        push(p, e, toward(lone));
    } else if ins[0] == ins[2] {
        // Ambiguous: cut off the two corners on the side not joined.
        for i in (0..4).filter(|&i| ins[i] != joined) {
            let (p, e) = cut(i);
            push(p, e, toward(i));
        }
    } else {
        let crossed: Vec<usize> = (0..4)
            .filter(|&i| ins[i] != ins[(i + 1) % 4])
            .map(|i| cube_edge(q[i], q[(i + 1) % 4]))
            .collect();
        let centre = (0..4)
            .filter(|&i| ins[i])
            .map(|i| corner_point(q[i]))
            .sum::<Vec3>()
            * 0.5;
        push(crossed[0], crossed[1], centre);
    }
}

/// The triangulation of inside mask `mask` with ambiguous faces decided by
/// `joined` (steps 3 and 4).
fn derive_case(mask: u8, joined: u8) -> Case {
    let mut segments = Vec::new();
    // The segments of each face, as ranges of `segments`.
    let mut on_face = [(0, 0); 6];
    for (f, range) in on_face.iter_mut().enumerate() {
        let from = segments.len();
        face_segments(mask, joined & (1 << f) != 0, f, &mut segments);
        *range = (from, segments.len());
    }
    let mut next = [usize::MAX; 12];
    for &(p, q) in &segments {
        debug_assert_eq!(next[p], usize::MAX, "two segments start at edge {p}");
        next[p] = q;
    }
    let mut case = Case::EMPTY;
    let mut seen = [false; 12];
    for start in 0..12 {
        if next[start] == usize::MAX || seen[start] {
            continue;
        }
        let mut polygon = Vec::new();
        let mut e = start;
        while !seen[e] && e != usize::MAX {
            seen[e] = true;
            polygon.push(e);
            e = next[e];
        }
        for &e in &polygon {
            case.polygon[e] = case.polygons;
        }
        case.polygons += 1;
        let n = polygon.len();
        let shares_face = |x: usize, y: usize| {
            let (fx, fy) = (edge_faces(x), edge_faces(y));
            fx.iter().any(|f| fy.contains(f))
        };
        // A fan apex none of whose diagonals joins two edges of one face.
        let apex =
            (0..n).find(|&i| (2..n - 1).all(|d| !shares_face(polygon[i], polygon[(i + d) % n])));
        let mut push = |t: [u8; 3]| {
            case.triangles[case.count as usize] = t;
            case.count += 1;
        };
        match apex {
            Some(i) => {
                for d in 1..n - 1 {
                    push([
                        polygon[i] as u8,
                        polygon[(i + d) % n] as u8,
                        polygon[(i + d + 1) % n] as u8,
                    ]);
                }
            }
            None => {
                let centre = 12 + case.centre_count;
                case.centres[case.centre_count as usize] =
                    polygon.iter().fold(0u16, |m, &e| m | 1 << e);
                case.centre_count += 1;
                for d in 0..n {
                    push([polygon[d] as u8, polygon[(d + 1) % n] as u8, centre]);
                }
            }
        }
    }
    for (f, &(from, to)) in on_face.iter().enumerate() {
        let bits = |(p, q): (usize, usize)| (1u16 << p) | (1u16 << q);
        match &segments[from..to] {
            [] => {}
            [s] => case.first_segment[f] = bits(*s),
            [s, t] => {
                let (s, t) = if s.0.min(s.1) < t.0.min(t.1) {
                    (s, t)
                } else {
                    (t, s)
                };
                case.first_segment[f] = bits(*s);
                if case.polygon[s.0] == case.polygon[t.0] {
                    case.doubled |= 1 << f;
                }
            }
            _ => unreachable!("a face holds at most two segments"),
        }
    }
    case
}

/// The case of a cell (step 1): its inside mask and the decisions on its
/// ambiguous faces from the corner values.
pub(crate) fn cell_case(mask: u8, corner: &[f32; 8]) -> u16 {
    let ambiguous = AMBIGUOUS[mask as usize];
    let mut joined = 0u8;
    if ambiguous != 0 {
        for f in 0..6 {
            if ambiguous & (1 << f) != 0 {
                let q = face_corners(f).map(|c| corner[c as usize]);
                let (even, odd) = (q[0] * q[2], q[1] * q[3]);
                let joins = if inside(q[0]) { even > odd } else { odd > even };
                joined |= u8::from(joins) << f;
            }
        }
    }
    u16::from(mask) * 64 + u16::from(joined)
}

/// The marching cubes mesh of the nodes `values` of the dense grid (see the
/// module documentation): what [`contour_sparse`] is checked against.
#[cfg(test)]
pub(crate) fn contour(
    grid: &NodeGrid,
    tape: &Tape,
    values: &[f32],
    refine_steps: u32,
    progress: &dyn Watch,
) -> Result<TriMesh> {
    let cases = &*CASES;
    let crossings = Crossings::scan(grid, values, |node, mask, corner| {
        Some((node, cell_case(mask, corner)))
    })?;
    if progress.stop() {
        return Err(MeshError::Cancelled);
    }
    let names = &crossings.names;
    let mut vertices = grid.place_vertices(tape, values, names, refine_steps);
    if progress.stop() {
        return Err(MeshError::Cancelled);
    }
    progress.progress(0.9);
    // Polygon centres are numbered after the edge vertices, layer by layer.
    let mut first_centre = Vec::with_capacity(crossings.cells.len());
    let mut centres = names.len() as u64;
    for layer in &crossings.cells {
        first_centre.push(centres);
        centres += layer
            .iter()
            .map(|&(_, c)| u64::from(cases[c as usize].centre_count))
            .sum::<u64>();
    }
    if centres > u64::from(u32::MAX) {
        return Err(MeshError::TooManyVertices(centres));
    }
    let [nx, ny, _] = grid.dims;
    let slab = nx * ny;
    let layers: Vec<(Vec<[u32; 3]>, Vec<Vec3>)> = crossings
        .cells
        .par_iter()
        .zip(first_centre)
        .map(|(cells, first)| {
            let mut triangles = Vec::new();
            let mut middles = Vec::new();
            for &(node, c) in cells {
                let case = &cases[c as usize];
                // The vertex of each crossed cube edge, looked up once.
                let mask = (c / 64) as u8;
                let mut ids = [0u32; 12];
                for (e, id) in ids.iter_mut().enumerate() {
                    let (low, high) = edge_corners(e);
                    if (mask >> low) & 1 != (mask >> high) & 1 {
                        let at = node
                            + (low & 1) as usize
                            + ((low >> 1) & 1) as usize * nx
                            + (low >> 2) as usize * slab;
                        *id = crossings.edge(at, e / 4) as u32;
                    }
                }
                let vertex = |e: u8| -> u32 { ids[e as usize] };
                let base = first + middles.len() as u64;
                for t in &case.triangles[..case.count as usize] {
                    triangles.push(t.map(|v| {
                        if v < 12 {
                            vertex(v)
                        } else {
                            (base + u64::from(v - 12)) as u32
                        }
                    }));
                }
                for &edges in &case.centres[..case.centre_count as usize] {
                    let (sum, n) = (0..12u8)
                        .filter(|e| edges & (1 << e) != 0)
                        .fold((Vec3::ZERO, 0.0), |(s, n), e| {
                            (s + vertices[vertex(e) as usize], n + 1.0)
                        });
                    middles.push(sum / n);
                }
            }
            (triangles, middles)
        })
        .collect();
    let (triangles, middles): (Vec<_>, Vec<_>) = layers.into_iter().unzip();
    vertices.extend(middles.into_iter().flatten());
    Ok(TriMesh {
        vertices,
        triangles: triangles.concat(),
    })
}

/// The surface of one brick of the sparse grid: its crossed edges (those
/// whose lower node is its own), their vertices and its active cells.
pub(crate) struct Surface {
    /// The crossed edges, `local node · 3 + axis`, ascending.
    pub(crate) codes: Vec<u16>,
    /// Their vertices (the points where the field crosses 0), in that order.
    pub(crate) vertices: Vec<Vec3>,
    /// The unit normals of the clipped field there, when the scratch space
    /// had a gradient evaluator (dual contouring); empty otherwise.
    pub(crate) normals: Vec<Vec3>,
    /// The active cells (lowest node local), and their cases, ascending.
    pub(crate) cells: Vec<(u16, u16)>,
    /// The polygon centres of its cells.
    centres: u32,
}

/// Scratch space of one thread meshing bricks.
pub(crate) struct Scratch {
    pub(crate) eval: BatchEvaluator,
    /// For the normals of dual contouring.
    pub(crate) gradient: Option<GradientBatchEvaluator>,
    pub(crate) batch: EdgeBatch,
    pub(crate) window: Window,
    /// By crossed edge code of a brick, its vertex (valid only for the
    /// brick's own crossed edges, which are all that is read).
    pub(crate) table: Vec<u32>,
    /// Values of the gradient evaluator.
    f: Vec<f32>,
}

impl Scratch {
    pub(crate) fn new(tape: &Tape, normals: bool) -> Scratch {
        Scratch {
            eval: BatchEvaluator::new(tape),
            gradient: normals.then(|| GradientBatchEvaluator::new(tape)),
            batch: EdgeBatch::default(),
            window: Window::default(),
            table: vec![0; BRICK * BRICK * BRICK * 3],
            f: Vec::new(),
        }
    }
}

/// Bits `0..n` of a row.
fn low_bits(n: usize) -> u32 {
    if n >= 32 {
        u32::MAX
    } else {
        (1u32 << n) - 1
    }
}

impl Surface {
    /// The crossed edges, their vertices and the active cells of brick `b`
    /// (steps 1 and 2).
    pub(crate) fn of_brick(
        grid: &NodeGrid,
        tape: &Tape,
        bricks: &Bricks,
        b: usize,
        refine_steps: u32,
        scratch: &mut Scratch,
    ) -> Surface {
        let w = &mut scratch.window;
        w.load(grid, bricks, b);
        let [lx, ly, lz] = w.len;
        let own = [lx.min(BRICK), ly.min(BRICK), lz.min(BRICK)];
        let own_x = low_bits(own[0]);
        // Edges along x and cells: from nodes with a node after them.
        let from_x = low_bits((lx - 1).min(BRICK));
        let mut codes = Vec::new();
        let mut cells = Vec::new();
        let mut centres = 0u32;
        let batch = &mut scratch.batch;
        batch.clear();
        let o = w.origin;
        let node = |l: [usize; 3]| grid.node([o[0] + l[0], o[1] + l[1], o[2] + l[2]]);
        for k in 0..own[2] {
            for j in 0..own[1] {
                let row = |dj: usize, dk: usize| w.inside[j + dj + SIDE * (k + dk)];
                let r = row(0, 0);
                let ex = (r ^ (r >> 1)) & from_x;
                let (up_y, up_z) = (j + 1 < ly, k + 1 < lz);
                let ey = if up_y { (r ^ row(1, 0)) & own_x } else { 0 };
                let ez = if up_z { (r ^ row(0, 1)) & own_x } else { 0 };
                let mut any = ex | ey | ez;
                while any != 0 {
                    let i = any.trailing_zeros() as usize;
                    any &= any - 1;
                    for (axis, bits) in [ex, ey, ez].into_iter().enumerate() {
                        if bits & (1 << i) == 0 {
                            continue;
                        }
                        let a = [i, j, k];
                        let mut c = a;
                        c[axis] += 1;
                        codes.push((local_index(a) * 3 + axis) as u16);
                        batch.push(
                            (node(a), w.value(a), w.is_bound(a)),
                            (node(c), w.value(c), w.is_bound(c)),
                        );
                    }
                }
                if !(up_y && up_z) {
                    continue;
                }
                let rows = [r, row(1, 0), row(0, 1), row(1, 1)];
                let or = rows[0] | rows[1] | rows[2] | rows[3];
                let and = rows[0] & rows[1] & rows[2] & rows[3];
                let mut active = (or | or >> 1) & !(and & and >> 1) & from_x;
                while active != 0 {
                    let i = active.trailing_zeros() as usize;
                    active &= active - 1;
                    let mut mask = 0u8;
                    let mut corner = [0f32; 8];
                    for (c, v) in corner.iter_mut().enumerate() {
                        let x = i + (c & 1);
                        mask |= (((rows[c >> 1] >> x) & 1) as u8) << c;
                        *v = w.value([x, j + ((c >> 1) & 1), k + (c >> 2)]);
                    }
                    let case = cell_case(mask, &corner);
                    centres += u32::from(CASES[case as usize].centre_count);
                    cells.push((local_index([i, j, k]) as u16, case));
                }
            }
        }
        let brick_tape = bricks.bricks[b].tape.as_ref().unwrap_or(tape);
        scratch.eval.set_tape(brick_tape);
        let mut vertices = vec![Vec3::ZERO; codes.len()];
        batch.finish(&grid.clip, &mut scratch.eval, refine_steps, &mut vertices);
        let mut normals = Vec::new();
        if let Some(gradient) = &mut scratch.gradient {
            gradient.set_tape(brick_tape);
            scratch.f.resize(vertices.len(), 0.0);
            normals.resize(vertices.len(), Vec3::ZERO);
            gradient.eval(&vertices, &mut scratch.f, &mut normals);
            for ((n, &p), &v) in normals.iter_mut().zip(&vertices).zip(&scratch.f) {
                *n = grid.clipped_gradient(v, *n, p).normalize_or_zero();
            }
        }
        Surface {
            codes,
            vertices,
            normals,
            cells,
            centres,
        }
    }
}

/// The marching cubes mesh of `shape`'s tape over `grid`, on the sparse grid
/// of [`crate::bricks`]: the same triangles as [`contour`] on the dense grid,
/// numbered brick by brick. Also says how many bricks there were and how
/// many their bound proved.
pub(crate) fn contour_sparse(
    grid: &NodeGrid,
    tape: &Tape,
    options: &MeshOptions,
    progress: &dyn Watch,
) -> Result<(TriMesh, usize, usize)> {
    let refine_steps = options.refine_steps;
    let bricks = Bricks::evaluate(grid, tape, options.memory_limit, progress)?;
    let count = bricks.bricks.len();
    let skipped = bricks.bricks.iter().filter(|b| b.proven).count();
    progress.progress(0.6);
    let stopped = AtomicBool::new(false);
    let new_scratch = || Scratch::new(tape, false);
    // Steps 1 and 2, brick by brick.
    let surfaces: Vec<Option<Surface>> = (0..count)
        .into_par_iter()
        .map_init(new_scratch, |scratch, b| {
            if bricks.bricks[b].proven || stopped.load(Ordering::Relaxed) {
                return None;
            }
            if progress.stop() {
                stopped.store(true, Ordering::Relaxed);
                return None;
            }
            Some(Surface::of_brick(
                grid,
                tape,
                &bricks,
                b,
                refine_steps,
                scratch,
            ))
        })
        .collect();
    if stopped.into_inner() {
        return Err(MeshError::Cancelled);
    }
    progress.progress(0.9);
    // Each brick's vertices: its edges' then its polygon centres.
    let mut first = Vec::with_capacity(count);
    let mut total = 0u64;
    for s in &surfaces {
        first.push(total as u32);
        if let Some(s) = s {
            total += s.vertices.len() as u64 + u64::from(s.centres);
        }
    }
    if total > u64::from(u32::MAX) {
        return Err(MeshError::TooManyVertices(total));
    }
    let cases = &*CASES;
    // Step 3 and 4, brick by brick: triangles and polygon centres.
    let polygons: Vec<(Vec<[u32; 3]>, Vec<Vec3>)> = (0..count)
        .into_par_iter()
        .map_init(new_scratch, |scratch, b| {
            let Some(s) = &surfaces[b] else {
                return (Vec::new(), Vec::new());
            };
            let base = first[b];
            for (x, &code) in s.codes.iter().enumerate() {
                scratch.table[code as usize] = base + x as u32;
            }
            let origin = bricks.origin(b);
            let mut triangles = Vec::with_capacity(s.cells.len() * 2);
            let mut middles = Vec::with_capacity(s.centres as usize);
            let centre_base = base + s.vertices.len() as u32;
            for &(l, c) in &s.cells {
                let l = l as usize;
                let cell = [l % BRICK, l / BRICK % BRICK, l / (BRICK * BRICK)];
                let case = &cases[c as usize];
                let mask = (c / 64) as u8;
                // The vertex of each crossed cube edge and its position.
                let mut ids = [0u32; 12];
                let mut at = [Vec3::ZERO; 12];
                for e in 0..12 {
                    let (low, high) = edge_corners(e);
                    if (mask >> low) & 1 == (mask >> high) & 1 {
                        continue;
                    }
                    let axis = e / 4;
                    let n = [
                        cell[0] + (low & 1) as usize,
                        cell[1] + ((low >> 1) & 1) as usize,
                        cell[2] + (low >> 2) as usize,
                    ];
                    if n.iter().all(|&x| x < BRICK) {
                        let id = scratch.table[local_index(n) * 3 + axis];
                        ids[e] = id;
                        at[e] = s.vertices[(id - base) as usize];
                    } else {
                        // An edge of a neighbour brick.
                        let g = [origin[0] + n[0], origin[1] + n[1], origin[2] + n[2]];
                        let (nb, nl) = bricks.locate(g);
                        let other = surfaces[nb]
                            .as_ref()
                            .expect("the brick of a crossed edge holds a surface");
                        let code = (nl * 3 + axis) as u16;
                        let x = other
                            .codes
                            .binary_search(&code)
                            .expect("the edge is crossed");
                        ids[e] = first[nb] + x as u32;
                        at[e] = other.vertices[x];
                    }
                }
                let centre = centre_base + middles.len() as u32;
                for t in &case.triangles[..case.count as usize] {
                    triangles.push(t.map(|v| {
                        if v < 12 {
                            ids[v as usize]
                        } else {
                            centre + u32::from(v - 12)
                        }
                    }));
                }
                for &edges in &case.centres[..case.centre_count as usize] {
                    let (sum, n) = (0..12)
                        .filter(|e| edges & (1 << e) != 0)
                        .fold((Vec3::ZERO, 0.0), |(s, n), e| (s + at[e], n + 1.0));
                    middles.push(sum / n);
                }
            }
            (triangles, middles)
        })
        .collect();
    drop(bricks);
    let mut vertices = Vec::with_capacity(total as usize);
    let mut triangles = Vec::with_capacity(polygons.iter().map(|p| p.0.len()).sum());
    for (s, (t, m)) in surfaces.into_iter().zip(polygons) {
        if let Some(s) = s {
            vertices.extend(s.vertices);
            vertices.extend(m);
            triangles.extend(t);
        }
    }
    Ok((
        TriMesh {
            vertices,
            triangles,
        },
        count,
        skipped,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(refine_steps: u32) -> MeshOptions {
        MeshOptions {
            refine_steps,
            ..MeshOptions::default()
        }
    }
    use sdfray_shape::{Aabb, Shape};

    use crate::trimesh::triangle_set;

    /// The sparse grid gives the dense grid's triangles, corner for corner
    /// and bit for bit: shapes with choices (simplified tapes per brick),
    /// proved blocks next to crossings, a region that cuts the shape (caps,
    /// the clip), faces through nodes (exact zeros), resolutions that leave
    /// partial bricks, and ambiguous faces (the gyroid).
    #[test]
    fn the_sparse_grid_gives_the_triangles_of_the_dense_grid() {
        let readme = {
            let f = Shape::sphere(1.0)
                .unwrap()
                .intersection(&Shape::cube(Vec3::splat(1.5)).unwrap(), 0.0)
                .unwrap();
            let c = Shape::infinite_cylinder(0.5).unwrap();
            let cx = c.orient(Vec3::X).unwrap();
            let cy = c.orient(Vec3::Y).unwrap();
            let cz = c.orient(Vec3::Z).unwrap();
            f.difference(&cx.union(&cy).union(&cz), 0.0).unwrap()
        };
        let gyroid = sdfray_shape::expr::parse(
            "abs(sin(8*x)*cos(8*y) + sin(8*y)*cos(8*z) + sin(8*z)*cos(8*x)) / 8 - 0.03",
        )
        .unwrap()
        .intersection(&Shape::sphere(1.0).unwrap(), 0.0)
        .unwrap();
        let cube = Shape::cube(Vec3::splat(1.0)).unwrap();
        let whole = Aabb::new(Vec3::splat(-1.2), Vec3::splat(1.2));
        let cut = Aabb::new(Vec3::new(-1.2, -1.2, -0.3), Vec3::new(0.4, 1.2, 1.2));
        let cases = [
            (&readme, whole, 53, 4),
            (&readme, cut, 40, 0),
            (&gyroid, whole, 67, 4),
            (&gyroid, cut, 33, 2),
            // Node spacing 0.1: the cube's faces pass through nodes.
            (&cube, whole, 24, 4),
        ];
        for (shape, region, resolution, refine_steps) in cases {
            let (origin, cell, dims) = crate::march::layout(&region, resolution).unwrap();
            let tape = Tape::new(shape).unwrap();
            let mut grid = NodeGrid::new(origin, cell, dims.map(|d| d as usize));
            let (sparse, bricks, skipped) =
                contour_sparse(&grid, &tape, &options(refine_steps), &|_: f32| {}).unwrap();
            let (values, bound, tapes, proven) = grid.evaluate(&tape, &|_: f32| {}).unwrap();
            assert_eq!(bricks, proven.len());
            assert_eq!(skipped, proven.iter().filter(|&&p| p).count());
            grid.bound = bound;
            grid.tapes = tapes;
            grid.proven = proven;
            let dense = contour(&grid, &tape, &values, refine_steps, &|_: f32| {}).unwrap();
            assert!(dense.triangles.len() > 500, "{}", dense.triangles.len());
            assert_eq!(sparse.vertices.len(), dense.vertices.len());
            assert!(sparse.is_watertight());
            assert!(
                triangle_set(&sparse) == triangle_set(&dense),
                "{resolution} cells over {region:?}: the triangles differ"
            );
        }
    }

    #[test]
    fn cube_edges_faces_and_corners_agree() {
        for e in 0..12 {
            let (a, b) = edge_corners(e);
            assert_eq!(cube_edge(a, b), e);
            assert_eq!(cube_edge(b, a), e);
            for f in edge_faces(e) {
                let q = face_corners(f);
                assert!(q.contains(&a) && q.contains(&b), "edge {e} face {f}");
            }
        }
        for f in 0..6 {
            let q = face_corners(f);
            for i in 0..4 {
                // Cyclic neighbours differ in one bit.
                assert_eq!((q[i] ^ q[(i + 1) % 4]).count_ones(), 1);
            }
        }
    }

    /// Every case: each crossed cube edge is a corner of its polygons
    /// exactly once, the cell's triangle edges on a face are the face's
    /// segments, each used once, and every triangle faces from the inside
    /// corners towards the outside ones.
    #[test]
    fn every_case_is_a_closed_oriented_surface_in_its_cell() {
        for mask in 1..255u8 {
            let ambiguous = AMBIGUOUS[mask as usize];
            for joined in (0..64u8).filter(|j| j & !ambiguous == 0) {
                let case = &CASES[mask as usize * 64 + joined as usize];
                let ins = |c: u8| mask & (1 << c) != 0;
                let tris = &case.triangles[..case.count as usize];
                // Directed edges between cube edges (centres excluded).
                let mut directed = Vec::new();
                for t in tris {
                    for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                        directed.push((a, b));
                    }
                }
                // Each interior edge of the fan pairs with its reverse;
                // the rest are the face segments, once each.
                let mut boundary: Vec<(u8, u8)> = directed
                    .iter()
                    .copied()
                    .filter(|&(a, b)| !directed.contains(&(b, a)))
                    .collect();
                boundary.sort_unstable();
                let mut segments = Vec::new();
                for f in 0..6 {
                    face_segments(mask, joined & (1 << f) != 0, f, &mut segments);
                }
                let mut want: Vec<(u8, u8)> =
                    segments.iter().map(|&(p, q)| (p as u8, q as u8)).collect();
                want.sort_unstable();
                assert_eq!(boundary, want, "mask {mask:#010b} joined {joined:#08b}");
                for e in 0..12 {
                    let (a, b) = edge_corners(e);
                    let uses = want.iter().filter(|s| s.0 as usize == e).count();
                    assert_eq!(uses, usize::from(ins(a) != ins(b)), "{mask:#010b} {e}");
                }
                // Orientation: with vertices at the edge midpoints, the
                // normal points away from the inside end of each edge it
                // touches (the field grows along the normal).
                for t in tris.iter().filter(|t| t.iter().all(|&v| v < 12)) {
                    let [p, q, r] = t.map(|v| edge_midpoint(v as usize));
                    let normal = (q - p).cross(r - p);
                    let mut towards_outside = Vec3::ZERO;
                    for &v in t {
                        let (a, b) = edge_corners(v as usize);
                        let (i, o) = if ins(a) { (a, b) } else { (b, a) };
                        towards_outside += corner_point(o) - corner_point(i);
                    }
                    assert!(
                        normal.dot(towards_outside) > 0.0,
                        "mask {mask:#010b} joined {joined:#08b} {t:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_decider_joins_the_inside_corners_when_their_product_is_larger() {
        // Face z = 0 (corners 0, 1, 3, 2 in cyclic order): 0 and 3 inside.
        let mut corner = [1f32; 8];
        corner[0] = -1.0;
        corner[3] = -1.0;
        corner[1] = 0.5;
        corner[2] = 0.5;
        let mask = 0b1001;
        let face = 4; // axis z, side 0
        assert_ne!(AMBIGUOUS[mask as usize] & (1 << face), 0);
        assert_ne!(cell_case(mask, &corner) & (1 << face), 0);
        corner[1] = 2.0;
        corner[2] = 2.0;
        assert_eq!(cell_case(mask, &corner) & (1 << face), 0);
    }
}
