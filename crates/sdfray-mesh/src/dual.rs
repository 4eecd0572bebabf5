//! Manifold dual contouring over the node grid of [`crate::march`]: one
//! vertex per connected piece of surface in a cell (a polygon of the
//! cell's marching cubes case, [`crate::cubes`]), placed by a QEF of the
//! tangent planes at the piece's crossed edges, and one quad per crossed
//! edge joining the vertices of the pieces that hold it in the four cells
//! around it: the dual of the marching cubes surface, as in Nielson's dual
//! marching cubes and the manifold dual contouring of Schaefer, Ju and
//! Warren (2007), on a uniform grid.
//!
//! Steps, on the sparse grid of [`crate::bricks`] (node values only for the
//! bricks the interval bound did not prove, simplified tapes per brick),
//! brick by brick as marching cubes runs:
//!
//! 1. **Cells.** A cell whose eight corners do not all agree in sign is
//!    active. Its case is marching cubes': the inside mask and, for each
//!    face whose corners alternate in sign, the asymptotic decider's
//!    answer, which the two cells sharing the face give alike. Each of the
//!    case's polygons is one piece of surface, with the crossed cube edges
//!    it passes through.
//! 2. **Edges.** Each grid edge along an axis whose nodes disagree in sign
//!    gets the point where the field crosses 0 (linear interpolation then
//!    regula falsi, as in marching tetrahedra) and the exact gradient there
//!    (dual numbers, [`sdfray_eval::GradientBatchEvaluator`]), both with the
//!    simplified tape of the brick of the edge's lower node.
//! 3. **Vertices.** A piece's vertex minimizes the squared distances to the
//!    tangent planes of its edges (the QEF), solved in cell units about the
//!    mean of the crossing points with the eigenvalues below a tenth of the
//!    largest dropped, so that a flat or curved piece sits at that mean
//!    moved onto its planes and a box's edge or corner inside the cell is
//!    found exactly; the vertex is clamped to its cell (a hair inside it).
//! 4. **Quads.** Every crossed edge joins the four vertices of the pieces
//!    that hold it in the four cells around it, in the order that faces
//!    from its inside node to its outside one, split along the shorter
//!    diagonal.
//!
//! What this gives, whatever the field: the marching cubes surface of the
//! same cases is a closed, oriented 2-manifold of polygons (each side a
//! segment on a cell face, shared by the two cells there; each corner on a
//! crossed edge, in the four polygons around it), and this mesh is its
//! dual: a vertex per polygon, a quad per corner, an edge per segment. So
//! each mesh edge is in exactly two triangles, traversed in opposite
//! directions, and the triangles around a vertex are one closed fan (its
//! polygon's corners in order). One case breaks the duality: a face with
//! two segments both held by one polygon on each side (an inside ring
//! about the face's middle, a tube about a cell across) would give the same
//! two vertices two dual edges. There each segment gets a vertex of its
//! own, at the middle of its two crossing points, inserted between the two
//! cells in the rings of the segment's two edges, which are then fans from
//! their first inserted vertex. The mesh is **closed, manifold and
//! consistently oriented** ([`crate::TriMesh::is_watertight`],
//! [`crate::TriMesh::vertex_fans`]; tested on shapes made to break it,
//! `tests/manifold.rs`). The geometry is not so guarded: vertices clamped
//! in their cells may fold the surface where parts thinner than a cell meet.

use crate::bricks::Bricks;
#[cfg(test)]
use crate::cubes::cell_case;
use crate::cubes::{Scratch, Surface, CASES, NO_POLYGON};
#[cfg(test)]
use crate::edges::Crossings;
use crate::error::{MeshError, Result};
#[cfg(test)]
use crate::march::EdgeBatch;
use crate::march::{MeshOptions, NodeGrid, BRICK};
use crate::trimesh::TriMesh;
use glam::{DMat3, DVec3, Vec3};
use rayon::prelude::*;
#[cfg(test)]
use sdfray_eval::{BatchEvaluator, GradientBatchEvaluator};
use sdfray_shape::watch::Watch;
use sdfray_tape::Tape;
use std::sync::atomic::{AtomicBool, Ordering};

/// Eigenvalues of the QEF's matrix below this fraction of the largest are
/// dropped (their directions keep the mean point).
const QEF_TOLERANCE: f64 = 0.1;

/// How far inside its cell a vertex is kept, in cells: clamped vertices of
/// two cells never coincide.
const INSET: f32 = 1e-4;

/// The two corners of cell edge `e` (axis a, then the offsets along the
/// two other axes in cyclic order, `a·4 + o₁ + 2·o₂`), lower first.
pub(crate) fn edge_corners(e: usize) -> (u8, u8) {
    let a = e / 4;
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    let o1 = (e & 1) as u8;
    let o2 = ((e >> 1) & 1) as u8;
    let low = (o1 << b) | (o2 << c);
    (low, low | (1 << a))
}

/// The cube edges on face `f` (axis `f / 2`, side `f % 2`), bit per edge.
fn face_edges(f: usize) -> u16 {
    (0..12)
        .filter(|&e| {
            let a = e / 4;
            let (b, c) = ((a + 1) % 3, (a + 2) % 3);
            (b * 2 + (e & 1)) == f || (c * 2 + ((e >> 1) & 1)) == f
        })
        .fold(0, |m, e| m | 1 << e)
}

/// The dual contouring mesh of the nodes `values` of the dense grid (see
/// the module documentation): what [`contour_sparse`] is checked against.
#[cfg(test)]
pub(crate) fn contour(
    grid: &NodeGrid,
    tape: &Tape,
    values: &[f32],
    refine_steps: u32,
    progress: &dyn Watch,
) -> Result<TriMesh> {
    let cases = &*CASES;
    let [nx, ny, _] = grid.dims;
    let slab = nx * ny;
    let inside = |n: usize| crate::edges::inside(values[n]);
    let axis_step = [1, nx, slab];
    // Steps 1 and 2: the active cells (lowest node, case) and crossed
    // edges, both in index order.
    let crossings = Crossings::scan(grid, values, |n, mask, corner| {
        Some((n, cell_case(mask, corner)))
    })?;
    if progress.stop() {
        return Err(MeshError::Cancelled);
    }
    let vertex_count: u64 = crossings
        .cells
        .iter()
        .flatten()
        .map(|&(_, c)| u64::from(cases[c as usize].polygons))
        .sum();
    // Doubled faces add two vertices each; at most three per cell.
    let most = vertex_count + 6 * crossings.cells.iter().map(|l| l.len() as u64).sum::<u64>();
    if most > u64::from(u32::MAX) {
        return Err(MeshError::TooManyVertices(most));
    }
    // The active cells in index order, the first vertex of each, and by row
    // of nodes (j + ny·k) the first of its cells: a cell is found by a
    // binary search within its row, without an array as large as the grid.
    let cells: Vec<(usize, u16)> = crossings.cells.concat();
    let mut first_vertex = Vec::with_capacity(cells.len());
    let mut v = 0u32;
    for &(_, c) in &cells {
        first_vertex.push(v);
        v += u32::from(cases[c as usize].polygons);
    }
    let mut row_start = vec![0u32; slab / nx * grid.dims[2] + 1];
    for &(n, _) in &cells {
        row_start[n / nx + 1] += 1;
    }
    for r in 1..row_start.len() {
        row_start[r] += row_start[r - 1];
    }
    // The index in `cells` of the active cell with lowest node `n`.
    let find = |n: usize| -> usize {
        let row = n / nx;
        let (from, to) = (row_start[row] as usize, row_start[row + 1] as usize);
        from + cells[from..to]
            .binary_search_by_key(&n, |c| c.0)
            .expect("the cells around a crossed edge are active")
    };
    let names = &crossings.names;
    // Each crossed edge's point and the unit normal there, computed with
    // the simplified tape of the brick of its lower node.
    let placed: Vec<(Vec3, Vec3)> = grid.by_brick(
        tape,
        names,
        || {
            (
                BatchEvaluator::new(tape),
                GradientBatchEvaluator::new(tape),
                EdgeBatch::default(),
                Vec::new(),
                Vec::new(),
                Vec::new(),
            )
        },
        |(eval, gradient, batch, points, f, normals), local, names, out| {
            eval.set_tape(local);
            gradient.set_tape(local);
            points.clear();
            points.resize(names.len(), Vec3::ZERO);
            batch.place(grid, eval, values, names, refine_steps, points);
            f.resize(points.len(), 0.0);
            normals.resize(points.len(), Vec3::ZERO);
            gradient.eval(points, f, normals);
            for ((n, &p), &v) in normals.iter().zip(points.iter()).zip(f.iter()) {
                out.push((p, grid.clipped_gradient(v, *n, p).normalize_or_zero()));
            }
        },
    );
    let (points, normals): (Vec<Vec3>, Vec<Vec3>) = placed.into_iter().unzip();
    if progress.stop() {
        return Err(MeshError::Cancelled);
    }
    progress.progress(0.85);
    // The crossing point of cube edge `e` of the cell with lowest node `node`.
    let crossing = |node: usize, e: usize| -> usize {
        let (c, _) = edge_corners(e);
        let at = node + (c & 1) as usize + ((c >> 1) & 1) as usize * nx + (c >> 2) as usize * slab;
        crossings.edge(at, e / 4)
    };
    // Step 3: one vertex per polygon.
    let cell = grid.cell;
    let mut vertices: Vec<Vec3> = cells
        .par_iter()
        .flat_map_iter(|&(node, c)| {
            let case = &cases[c as usize];
            let lo = grid.node(grid.unindex(node));
            let mut qefs = [Qef::default(); 4];
            for e in 0..12 {
                let p = case.polygon[e];
                if p == NO_POLYGON {
                    continue;
                }
                let x = crossing(node, e);
                qefs[p as usize].add((points[x] - lo) / cell, normals[x]);
            }
            qefs.into_iter()
                .take(case.polygons as usize)
                .map(move |q| lo + q.solve() * cell)
        })
        .collect();
    // Step 3b: faces crossed twice by one polygon on both sides.
    let mut split: Vec<(usize, u32)> = Vec::new();
    for &(node, c) in &cells {
        let case = &cases[c as usize];
        for a in 0..3 {
            if case.doubled & (1 << (2 * a + 1)) == 0 {
                continue;
            }
            let other = cells[find(node + axis_step[a])].1;
            if cases[other as usize].doubled & (1 << (2 * a)) == 0 {
                continue;
            }
            split.push((node * 3 + a, vertices.len() as u32));
            let f = 2 * a + 1;
            let first = case.first_segment[f];
            let second = face_edges(f) & !first;
            for segment in [first, second] {
                let mid = (0..12)
                    .filter(|e| segment & (1 << e) != 0)
                    .map(|e| points[crossing(node, e)])
                    .sum::<Vec3>()
                    * 0.5;
                vertices.push(mid);
            }
        }
    }
    if progress.stop() {
        return Err(MeshError::Cancelled);
    }
    // Step 4: one quad per crossed edge.
    let triangles: Vec<[u32; 3]> = names
        .par_iter()
        .flat_map_iter(|&name| {
            let node = (name / 7) as usize;
            let axis = ((name % 7) + 1).trailing_zeros() as usize;
            let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
            // Cells around the edge counter-clockwise about +axis, by the
            // edge's offsets within each cell along b and c.
            let at = RING.map(|(ob, oc)| find(node - ob * axis_step[b] - oc * axis_step[c]));
            let mut ring = [(0u32, Vec3::ZERO); 4];
            let mut inserted = [None; 4];
            for i in 0..4 {
                let (ob, oc) = RING[i];
                let case = &cases[cells[at[i]].1 as usize];
                let id = first_vertex[at[i]] + u32::from(case.polygon[axis * 4 + ob + 2 * oc]);
                ring[i] = (id, vertices[id as usize]);
                let (lower, d, edge) = shared_face(axis, i);
                let low = &cases[cells[at[lower]].1 as usize];
                if low.doubled & (1 << (2 * d + 1)) == 0 {
                    continue;
                }
                let key = cells[at[lower]].0 * 3 + d;
                if let Ok(s) = split.binary_search_by_key(&key, |x| x.0) {
                    let second = u32::from(low.first_segment[2 * d + 1] & (1 << edge) == 0);
                    inserted[i] = Some(split[s].1 + second);
                }
            }
            let (tris, count) = edge_triangles(ring, inserted, inside(node));
            tris.into_iter().take(count)
        })
        .collect();
    Ok(TriMesh {
        vertices,
        triangles,
    })
}

/// Where each brick's vertices go (step 3 on the sparse grid): per active
/// cell its first vertex, the vertices (the cells' pieces, then the
/// vertices of split faces), and the split faces, `cell · 3 + axis` of the
/// cell below the face, each with its first vertex (two in all, for the
/// face's first segment and its second), ascending.
#[derive(Default)]
struct Placed {
    first: Vec<u32>,
    vertices: Vec<Vec3>,
    split: Vec<(u32, u32)>,
}

/// The dual contouring mesh of `shape`'s tape over `grid` on the sparse
/// grid of [`crate::bricks`], as marching cubes' [`crate::cubes`] runs:
/// brick by brick, each brick's crossed edges refined and their normals
/// taken with its own tape, the cells and edges of neighbouring bricks
/// found by a binary search in their sorted lists. The same mesh as the
/// dense grid's [`contour`], numbered brick by brick. Also says how many
/// bricks there were and how many their bound proved.
pub(crate) fn contour_sparse(
    grid: &NodeGrid,
    tape: &Tape,
    options: &MeshOptions,
    progress: &dyn Watch,
) -> Result<(TriMesh, usize, usize)> {
    let refine_steps = options.refine_steps;
    let cases = &*CASES;
    let bricks = Bricks::evaluate(grid, tape, options.memory_limit, progress)?;
    let count = bricks.bricks.len();
    let skipped = bricks.bricks.iter().filter(|b| b.proven).count();
    progress.progress(0.6);
    let stopped = AtomicBool::new(false);
    let check = || {
        if progress.stop() {
            stopped.store(true, Ordering::Relaxed);
        }
        stopped.load(Ordering::Relaxed)
    };
    // Steps 1 and 2, brick by brick: cells, crossed edges, points, normals.
    let surfaces: Vec<Option<Surface>> = (0..count)
        .into_par_iter()
        .map_init(
            || Scratch::new(tape, true),
            |scratch, b| {
                if bricks.bricks[b].proven || check() {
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
            },
        )
        .collect();
    if stopped.load(Ordering::Relaxed) {
        return Err(MeshError::Cancelled);
    }
    progress.progress(0.8);
    // The brick and the index in its cells of the active cell with lowest
    // node `g` (grid indices).
    let cell_at = |g: [usize; 3]| -> (usize, usize) {
        let (nb, l) = bricks.locate(g);
        let s = surfaces[nb]
            .as_ref()
            .expect("the brick of an active cell holds a surface");
        let x = s
            .cells
            .binary_search_by_key(&(l as u16), |c| c.0)
            .expect("the cells around a crossed edge are active");
        (nb, x)
    };
    // The point and normal of the crossed edge from grid node `g` along
    // `axis`.
    let edge_at = |g: [usize; 3], axis: usize| -> (Vec3, Vec3) {
        let (nb, l) = bricks.locate(g);
        let s = surfaces[nb]
            .as_ref()
            .expect("the brick of a crossed edge holds a surface");
        let x = s
            .codes
            .binary_search(&((l * 3 + axis) as u16))
            .expect("the edge is crossed");
        (s.vertices[x], s.normals[x])
    };
    let cell = grid.cell;
    // Step 3, brick by brick: one vertex per polygon, two per split face.
    let placed: Vec<Placed> = (0..count)
        .into_par_iter()
        .map(|b| {
            let Some(s) = &surfaces[b] else {
                return Placed::default();
            };
            if check() {
                return Placed::default();
            }
            let origin = bricks.origin(b);
            let mut out = Placed {
                first: Vec::with_capacity(s.cells.len()),
                vertices: Vec::with_capacity(s.cells.len()),
                split: Vec::new(),
            };
            for &(l, c) in &s.cells {
                let l = l as usize;
                let g = [
                    origin[0] + l % BRICK,
                    origin[1] + l / BRICK % BRICK,
                    origin[2] + l / (BRICK * BRICK),
                ];
                let case = &cases[c as usize];
                let lo = grid.node(g);
                // The crossing of cube edge `e`.
                let crossing = |e: usize| {
                    let (low, _) = edge_corners(e);
                    let n = [
                        g[0] + (low & 1) as usize,
                        g[1] + ((low >> 1) & 1) as usize,
                        g[2] + (low >> 2) as usize,
                    ];
                    edge_at(n, e / 4)
                };
                out.first.push(out.vertices.len() as u32);
                let mut qefs = [Qef::default(); 4];
                for e in 0..12 {
                    let p = case.polygon[e];
                    if p != NO_POLYGON {
                        let (point, normal) = crossing(e);
                        qefs[p as usize].add((point - lo) / cell, normal);
                    }
                }
                for q in &qefs[..case.polygons as usize] {
                    out.vertices.push(lo + q.solve() * cell);
                }
                for a in 0..3 {
                    if case.doubled & (1 << (2 * a + 1)) == 0 {
                        continue;
                    }
                    let mut up = g;
                    up[a] += 1;
                    let (nb, x) = cell_at(up);
                    let other = surfaces[nb].as_ref().expect("active").cells[x].1;
                    if cases[other as usize].doubled & (1 << (2 * a)) == 0 {
                        continue;
                    }
                    out.split
                        .push(((l * 3 + a) as u32, out.vertices.len() as u32));
                    let f = 2 * a + 1;
                    let first = case.first_segment[f];
                    for segment in [first, face_edges(f) & !first] {
                        let mid = (0..12)
                            .filter(|e| segment & (1 << e) != 0)
                            .map(|e| crossing(e).0)
                            .sum::<Vec3>()
                            * 0.5;
                        out.vertices.push(mid);
                    }
                }
            }
            out
        })
        .collect();
    if stopped.load(Ordering::Relaxed) {
        return Err(MeshError::Cancelled);
    }
    progress.progress(0.9);
    let mut brick_first = Vec::with_capacity(count);
    let mut total = 0u64;
    for p in &placed {
        brick_first.push(total as u32);
        total += p.vertices.len() as u64;
    }
    if total > u64::from(u32::MAX) {
        return Err(MeshError::TooManyVertices(total));
    }
    // Step 4, brick by brick: the triangles of its crossed edges.
    let triangles: Vec<Vec<[u32; 3]>> = (0..count)
        .into_par_iter()
        .map(|b| {
            let Some(s) = &surfaces[b] else {
                return Vec::new();
            };
            let origin = bricks.origin(b);
            let mut out = Vec::with_capacity(s.codes.len() * 2);
            for &code in &s.codes {
                let (l, axis) = (code as usize / 3, code as usize % 3);
                let g = [
                    origin[0] + l % BRICK,
                    origin[1] + l / BRICK % BRICK,
                    origin[2] + l / (BRICK * BRICK),
                ];
                let (bb, cc) = ((axis + 1) % 3, (axis + 2) % 3);
                let at = RING.map(|(ob, oc)| {
                    let mut n = g;
                    n[bb] -= ob;
                    n[cc] -= oc;
                    ((), cell_at(n))
                });
                let case_of = |(nb, x): (usize, usize)| {
                    let c = surfaces[nb].as_ref().expect("active").cells[x];
                    (c.0, c.1, &cases[c.1 as usize])
                };
                let mut ring = [(0u32, Vec3::ZERO); 4];
                let mut inserted = [None; 4];
                for i in 0..4 {
                    let (ob, oc) = RING[i];
                    let (nb, x) = at[i].1;
                    let (_, _, case) = case_of(at[i].1);
                    let local =
                        placed[nb].first[x] + u32::from(case.polygon[axis * 4 + ob + 2 * oc]);
                    ring[i] = (brick_first[nb] + local, placed[nb].vertices[local as usize]);
                    let (lower, d, edge) = shared_face(axis, i);
                    let (ll, _, low) = case_of(at[lower].1);
                    if low.doubled & (1 << (2 * d + 1)) == 0 {
                        continue;
                    }
                    let nb = at[lower].1 .0;
                    let key = u32::from(ll) * 3 + d as u32;
                    if let Ok(x) = placed[nb].split.binary_search_by_key(&key, |x| x.0) {
                        let second = u32::from(low.first_segment[2 * d + 1] & (1 << edge) == 0);
                        inserted[i] = Some(brick_first[nb] + placed[nb].split[x].1 + second);
                    }
                }
                // The lower node's sign, from the case of the cell at
                // offsets (1, 1): the node is its corner 2^b + 2^c.
                let (_, code, _) = case_of(at[0].1);
                let mask = code / 64;
                let inside = mask & (1 << ((1 << bb) | (1 << cc))) != 0;
                let (tris, n) = edge_triangles(ring, inserted, inside);
                out.extend_from_slice(&tris[..n]);
            }
            out
        })
        .collect();
    drop(surfaces);
    drop(bricks);
    let mut vertices = Vec::with_capacity(total as usize);
    for p in placed {
        vertices.extend(p.vertices);
    }
    Ok((
        TriMesh {
            vertices,
            triangles: triangles.concat(),
        },
        count,
        skipped,
    ))
}

/// The cells around a grid edge along axis a, counter-clockwise about +a,
/// by the edge's offsets within each cell along the two other axes b and c
/// (in cyclic order): the cell at offsets (ob, oc) has its lowest node at
/// the edge's lower node minus ob along b and oc along c.
const RING: [(usize, usize); 4] = [(1, 1), (0, 1), (0, 0), (1, 0)];

/// The face between ring cells `i` and `i + 1` around an edge along `axis`
/// (see [`RING`]), seen from its lower side: which of the two cells is
/// below it, the face's axis `d` (the face is that cell's face `2d + 1`),
/// and the edge as a cube edge of that cell.
fn shared_face(axis: usize, i: usize) -> (usize, usize, usize) {
    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
    let ((ob, oc), (nb, _)) = (RING[i], RING[(i + 1) % 4]);
    let next = (i + 1) % 4;
    if ob != nb {
        (if ob == 1 { i } else { next }, b, axis * 4 + 1 + 2 * oc)
    } else {
        (if oc == 1 { i } else { next }, c, axis * 4 + ob + 2)
    }
}

/// The triangles of one crossed edge (step 4): the vertices (and their
/// positions) of the pieces that hold it in its four cells in [`RING`]
/// order, the vertex inserted on the face after each cell where the face is
/// split, and whether the edge's lower node is inside (the ring then faces
/// the right way; else it is turned). A plain quad is split along its
/// shorter diagonal; a ring with inserted vertices is a fan from the first
/// of them.
fn edge_triangles(
    cells: [(u32, Vec3); 4],
    inserted: [Option<u32>; 4],
    inside: bool,
) -> ([[u32; 3]; 6], usize) {
    let mut tris = [[0u32; 3]; 6];
    if inserted.iter().all(Option::is_none) {
        let [v0, v1, v2, v3] = if inside {
            cells
        } else {
            [cells[3], cells[2], cells[1], cells[0]]
        };
        if v0.1.distance_squared(v2.1) <= v1.1.distance_squared(v3.1) {
            tris[0] = [v0.0, v1.0, v2.0];
            tris[1] = [v0.0, v2.0, v3.0];
        } else {
            tris[0] = [v1.0, v2.0, v3.0];
            tris[1] = [v1.0, v3.0, v0.0];
        }
        return (tris, 2);
    }
    let mut ring = [0u32; 8];
    let mut len = 0;
    let mut apex = None;
    for (cell, extra) in cells.iter().zip(inserted) {
        ring[len] = cell.0;
        len += 1;
        if let Some(v) = extra {
            apex.get_or_insert(len);
            ring[len] = v;
            len += 1;
        }
    }
    let ring = &mut ring[..len];
    let mut apex = apex.expect("a vertex was inserted");
    if !inside {
        ring.reverse();
        apex = len - 1 - apex;
    }
    ring.rotate_left(apex);
    for k in 1..len - 1 {
        tris[k - 1] = [ring[0], ring[k], ring[k + 1]];
    }
    (tris, len - 2)
}

/// The planes of one piece of surface, in cell units: `Σ n nᵀ`, `Σ n (n·p)`,
/// `Σ p` and their count.
#[derive(Clone, Copy, Default)]
struct Qef {
    ata: [[f64; 3]; 3],
    atb: DVec3,
    sum: DVec3,
    count: u32,
}

impl Qef {
    fn add(&mut self, p: Vec3, n: Vec3) {
        let p = p.as_dvec3();
        self.sum += p;
        self.count += 1;
        let n = n.as_dvec3();
        if !n.is_finite() || n == DVec3::ZERO {
            return;
        }
        for r in 0..3 {
            for c in 0..3 {
                self.ata[r][c] += n[r] * n[c];
            }
        }
        self.atb += n * n.dot(p);
    }

    /// The point of the unit cell minimizing the squared distances to the
    /// planes (see step 3).
    fn solve(&self) -> Vec3 {
        let mass = self.sum / f64::from(self.count.max(1));
        // Relative to the mean point: AᵀA x = Aᵀb − AᵀA m.
        let a = self.ata;
        let am = DVec3::new(
            a[0][0] * mass.x + a[0][1] * mass.y + a[0][2] * mass.z,
            a[1][0] * mass.x + a[1][1] * mass.y + a[1][2] * mass.z,
            a[2][0] * mass.x + a[2][1] * mass.y + a[2][2] * mass.z,
        );
        let x = truncated_solve(a, self.atb - am);
        let at = (mass + x).as_vec3();
        let at = if at.is_finite() { at } else { mass.as_vec3() };
        at.clamp(Vec3::splat(INSET), Vec3::splat(1.0 - INSET))
    }
}

/// The point of the unit cell minimizing the squared distances to the
/// planes `(point, unit normal)`, in cell units (see step 3).
#[cfg(test)]
fn solve_qef(planes: &[(Vec3, Vec3)]) -> Vec3 {
    let mut q = Qef::default();
    for &(p, n) in planes {
        q.add(p, n);
    }
    q.solve()
}

/// `Σ v (v·r) / λ` over the eigenpairs (λ, v) of the symmetric positive
/// semi-definite `a` with λ above [`QEF_TOLERANCE`] times the largest: the
/// QEF's step from the mean point (step 3), 0 when `a` is 0.
///
/// The eigenvalues come in closed form (the trigonometric solution of the
/// characteristic cubic); then, by how many are kept: all three, `a⁻¹ r`
/// (condition ≤ 1 / [`QEF_TOLERANCE`]); the largest alone, its eigenvector
/// from the cross products of the rows of `a − λ₁ I` (a gap of at least
/// 0.9 λ₁ to the others, so well defined); two, the dropped eigenvector
/// `v₃` the same way and then `(a + (λ₁ − λ₃) v₃ v₃ᵀ)⁻¹ (r − v₃ (v₃·r))`.
/// Where an eigenvector is not well separated from another (nearly equal
/// eigenvalues about the cut), Jacobi rotations ([`eigen_symmetric`])
/// decide. Both give the same point up to rounding (tested).
fn truncated_solve(a: [[f64; 3]; 3], r: DVec3) -> DVec3 {
    let m = DMat3::from_cols_array_2d(&a);
    let trace = a[0][0] + a[1][1] + a[2][2];
    if trace.is_nan() || trace <= 0.0 {
        return DVec3::ZERO;
    }
    let [l1, l2, l3] = eigenvalues(a);
    let cut = QEF_TOLERANCE * l1;
    // The unit vector of the null space of `a − λ I` for a simple λ whose
    // gaps to the others multiply to about `gaps` (none when too small).
    let null_vector = |lambda: f64, gaps: f64| -> Option<DVec3> {
        let b = m - DMat3::from_diagonal(DVec3::splat(lambda));
        let (r0, r1, r2) = (b.row(0), b.row(1), b.row(2));
        let c = [r0.cross(r1), r0.cross(r2), r1.cross(r2)]
            .into_iter()
            .max_by(|x, y| x.length_squared().total_cmp(&y.length_squared()))?;
        let len = c.length();
        (len > 1e-6 * l1 * l1 && len > 0.25 * gaps).then(|| c / len)
    };
    let direct = if l3 > cut {
        Some(m.inverse() * r)
    } else if l2 <= cut {
        null_vector(l1, (l1 - l2) * (l1 - l3)).map(|v| v * (v.dot(r) / l1))
    } else {
        null_vector(l3, (l1 - l3) * (l2 - l3)).map(|v| {
            let b = m + DMat3::from_cols(v * v.x, v * v.y, v * v.z) * (l1 - l3);
            b.inverse() * (r - v * v.dot(r))
        })
    };
    if let Some(x) = direct.filter(|x| x.is_finite()) {
        return x;
    }
    let (lambda, vectors) = eigen_symmetric(a);
    let largest = lambda.iter().fold(0f64, |m, &l| m.max(l));
    let mut x = DVec3::ZERO;
    if largest > 0.0 {
        for (l, v) in lambda.iter().zip(vectors) {
            if *l > QEF_TOLERANCE * largest {
                x += v * (v.dot(r) / l);
            }
        }
    }
    x
}

/// The eigenvalues of a symmetric 3×3 matrix, largest first, in closed form
/// (the trigonometric solution of its characteristic cubic).
fn eigenvalues(a: [[f64; 3]; 3]) -> [f64; 3] {
    let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    let d = [a[0][0] - q, a[1][1] - q, a[2][2] - q];
    let p2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + 2.0 * off;
    if p2 <= 0.0 {
        return [q; 3];
    }
    let p = (p2 / 6.0).sqrt();
    // det((a − q I) / p) / 2, the cosine of three times the angle.
    let b = |r: usize, c: usize| if r == c { d[r] } else { a[r][c] } / p;
    let det = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(1, 2))
        - b(0, 1) * (b(0, 1) * b(2, 2) - b(1, 2) * b(0, 2))
        + b(0, 2) * (b(0, 1) * b(1, 2) - b(1, 1) * b(0, 2));
    let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
    let l1 = q + 2.0 * p * phi.cos();
    let l3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    [l1, 3.0 * q - l1 - l3, l3]
}

/// Eigenvalues and unit eigenvectors of a symmetric 3×3 matrix, by Jacobi
/// rotations.
// The rotations index rows and columns of one matrix by number.
#[allow(clippy::needless_range_loop)]
fn eigen_symmetric(mut a: [[f64; 3]; 3]) -> ([f64; 3], [DVec3; 3]) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..16 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        let scale = a[0][0].abs() + a[1][1].abs() + a[2][2].abs();
        if off <= 1e-14 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // a ← Jᵀ a J with J the rotation in the (p, q) plane.
            for r in 0..3 {
                let (arp, arq) = (a[r][p], a[r][q]);
                a[r][p] = c * arp - s * arq;
                a[r][q] = s * arp + c * arq;
            }
            for r in 0..3 {
                let (apr, aqr) = (a[p][r], a[q][r]);
                a[p][r] = c * apr - s * aqr;
                a[q][r] = s * apr + c * aqr;
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let column = |i: usize| DVec3::new(v[0][i], v[1][i], v[2][i]);
    (
        [a[0][0], a[1][1], a[2][2]],
        [column(0), column(1), column(2)],
    )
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

    /// The sparse grid gives the dense grid's mesh, corner for corner and
    /// bit for bit, on shapes with simplified tapes per brick, a region
    /// that cuts the shape, ambiguous faces and faces split because one
    /// polygon crosses them twice on both sides (a coarse gyroid), which
    /// this also checks are there.
    #[test]
    fn the_sparse_grid_gives_the_mesh_of_the_dense_grid() {
        let gyroid = sdfray_shape::expr::parse(
            "abs(sin(8*x)*cos(8*y) + sin(8*y)*cos(8*z) + sin(8*z)*cos(8*x)) / 8 - 0.03",
        )
        .unwrap()
        .intersection(&Shape::sphere(1.0).unwrap(), 0.0)
        .unwrap();
        let solid =
            sdfray_shape::expr::parse("sin(9*x)*cos(9*y) + sin(9*y)*cos(9*z) + sin(9*z)*cos(9*x)")
                .unwrap();
        let parts = Shape::sphere(0.6)
            .unwrap()
            .union(&Shape::cube(Vec3::splat(0.9)).unwrap())
            .difference(&Shape::infinite_cylinder(0.25).unwrap(), 0.0)
            .unwrap();
        let whole = Aabb::new(Vec3::splat(-1.2), Vec3::splat(1.2));
        let cut = Aabb::new(Vec3::new(-1.2, -1.2, -0.3), Vec3::new(0.4, 1.2, 1.2));
        let rings = rings(0.06);
        let mut split_faces = 0;
        for (shape, region, resolution) in [
            (&gyroid, whole, 67),
            (&gyroid, cut, 13),
            (&solid, whole, 21),
            (&solid, cut, 37),
            (&parts, whole, 40),
            (&rings, whole, 40),
        ] {
            let (origin, cell, dims) = crate::march::layout(&region, resolution).unwrap();
            let tape = Tape::new(shape).unwrap();
            let mut grid = NodeGrid::new(origin, cell, dims.map(|d| d as usize));
            let (sparse, _, _) = contour_sparse(&grid, &tape, &options(4), &|_: f32| {}).unwrap();
            let (values, bound, tapes, proven) = grid.evaluate(&tape, &|_: f32| {}).unwrap();
            grid.bound = bound;
            grid.tapes = tapes;
            grid.proven = proven;
            let dense = contour(&grid, &tape, &values, 4, &|_: f32| {}).unwrap();
            assert!(dense.triangles.len() > 300, "{}", dense.triangles.len());
            assert_eq!(sparse.vertices.len(), dense.vertices.len());
            assert!(sparse.is_watertight(), "{:?}", sparse.topology());
            assert_eq!(sparse.vertex_fans().non_manifold_vertices, 0);
            assert!(
                triangle_set(&sparse) == triangle_set(&dense),
                "{resolution} cells over {region:?}: the triangles differ"
            );
            // Triangles beyond two per crossed edge come from split faces.
            let crossings = Crossings::scan(&grid, &values, |_, _, _| Some(())).unwrap();
            let split = dense.triangles.len() - 2 * crossings.names.len();
            eprintln!("{resolution} cells: {split} triangles more than two per edge");
            split_faces += split;
        }
        assert!(split_faces > 0, "no face was split");
    }

    /// Tori whose tubes are about a cell `cell` across and wind around
    /// cells at random places and angles: inside rings about a face whose
    /// corners alternate in sign, crossed twice by one piece on both sides.
    pub(crate) fn rings(cell: f32) -> Shape {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut random = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f32 / (1u64 << 53) as f32
        };
        let tori = (0..300)
            .map(|_| {
                let centre = Vec3::new(random(), random(), random()) * 1.8 - 0.9;
                let axis = Vec3::new(random(), random(), random()) - 0.5 + 1e-3;
                Shape::torus(cell * (0.6 + 0.6 * random()), cell * (0.3 + 0.2 * random()))
                    .unwrap()
                    .rotate(axis, 360.0 * random())
                    .unwrap()
                    .translate(centre)
                    .unwrap()
            })
            .collect();
        Shape::union_all(tori, 0.0).unwrap()
    }

    /// The closed-form solve against Jacobi rotations on sums of plane
    /// normals: single planes, edges, corners, curved pieces, repeats.
    #[test]
    fn the_closed_form_solve_agrees_with_jacobi_rotations() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut random = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut checked = 0;
        for case in 0..4000 {
            // A few normals about one to three directions, spread by `spread`.
            let groups = 1 + case % 3;
            let spread = [0.0, 1e-3, 0.05, 0.3, 1.0][case % 5];
            let centres: Vec<DVec3> = (0..groups)
                .map(|_| DVec3::new(random(), random(), random()).normalize())
                .collect();
            let mut a = [[0f64; 3]; 3];
            for k in 0..2 + case % 7 {
                let c = centres[k % groups];
                let n = (c + DVec3::new(random(), random(), random()) * spread).normalize();
                for r in 0..3 {
                    for s in 0..3 {
                        a[r][s] += n[r] * n[s];
                    }
                }
            }
            let rhs = DVec3::new(random(), random(), random());
            let (lambda, vectors) = eigen_symmetric(a);
            let largest = lambda.iter().fold(0f64, |m, &l| m.max(l));
            let mut want = DVec3::ZERO;
            for (l, v) in lambda.iter().zip(vectors) {
                if *l > QEF_TOLERANCE * largest {
                    want += v * (v.dot(rhs) / l);
                }
            }
            // Eigenvalues within rounding of the cut may fall either side.
            let near_cut = lambda
                .iter()
                .any(|&l| (l - QEF_TOLERANCE * largest).abs() < 1e-6 * largest);
            if near_cut {
                continue;
            }
            let got = truncated_solve(a, rhs);
            let scale = 1.0 + want.length();
            assert!(
                (got - want).length() < 1e-6 * scale,
                "case {case}: {got} against {want} (eigenvalues {lambda:?})"
            );
            let mut sorted = lambda;
            sorted.sort_by(|x, y| y.total_cmp(x));
            let closed = eigenvalues(a);
            for (x, y) in closed.iter().zip(sorted) {
                assert!((x - y).abs() < 1e-7 * largest, "{closed:?} {sorted:?}");
            }
            checked += 1;
        }
        assert!(checked > 3000, "{checked}");
        assert_eq!(truncated_solve([[0.0; 3]; 3], DVec3::ONE), DVec3::ZERO);
    }

    #[test]
    fn a_corner_of_three_planes_is_found_exactly() {
        let corner = Vec3::new(0.3, 0.55, 0.7);
        let planes = [
            (Vec3::new(0.3, 0.0, 0.0), Vec3::X),
            (Vec3::new(0.3, 1.0, 1.0), Vec3::X),
            (Vec3::new(0.0, 0.55, 0.0), Vec3::Y),
            (Vec3::new(0.0, 0.55, 1.0), Vec3::Y),
            (Vec3::new(1.0, 0.0, 0.7), Vec3::Z),
        ];
        assert!(solve_qef(&planes).distance(corner) < 1e-6);
        // Two planes: on their line, at the mean point's place along it.
        let edge = solve_qef(&planes[..4]);
        assert!((edge.x - 0.3).abs() < 1e-6 && (edge.y - 0.55).abs() < 1e-6);
        // A solution outside the cell is clamped into it.
        let far = [(Vec3::new(1.5, 0.5, -0.5), Vec3::X)];
        let p = solve_qef(&far);
        assert_eq!(p, Vec3::new(1.0 - INSET, 0.5, INSET));
    }
}
