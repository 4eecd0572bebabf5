//! Dual contouring over the node grid of [`crate::march`]: one vertex per
//! piece of surface in a cell, placed by a QEF of the tangent planes at the
//! cell's crossed edges, and one quad per crossed edge joining the vertices
//! of the four cells around it.
//!
//! Steps, after the nodes are evaluated (step 1 of [`crate::march`], bricks
//! proved by the interval bound skipped, simplified tapes per brick):
//!
//! 1. **Cells.** A cell whose eight corners do not all agree in sign is
//!    active. Its inside corners are grouped by the cell's edges
//!    (6-connectivity of the inside, the rule that also splits a face whose
//!    corners alternate in sign the same way in the two cells that share
//!    it); each group is one piece of surface and gets one vertex, whose
//!    crossed edges are those leaving the group.
//! 2. **Edges.** Each grid edge along an axis whose nodes disagree in sign
//!    gets the point where the field crosses 0 (linear interpolation then
//!    regula falsi, as in marching tetrahedra) and the exact gradient there
//!    (dual numbers, [`GradientBatchEvaluator`]), both with the simplified
//!    tape of the brick of the edge's lower node.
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
//! What this gives, whatever the field: the quads of the edges of one face
//! meet along the dual edge of that face, and every crossed edge has its
//! four cells (the region clip keeps the outermost nodes outside), so the
//! surface is **closed and consistently oriented**. It is **edge-manifold**
//! (each edge in exactly two triangles) except where a face's corners
//! alternate in sign and the two inside corners are joined through both
//! cells that share the face: then four triangles meet along that dual
//! edge. That needs surface features thinner than a cell on both sides of
//! a face; [`crate::TriMesh::topology`] counts such edges. Vertices may be
//! non-manifold (two cones of triangles meeting at one point) where a
//! cell's piece is not a disk, e.g. a tube around a cell's diagonal. This is
//! not the manifold dual contouring of Schaefer, Ju and Warren, which splits
//! such vertices on an octree; that is not done here.

use crate::edges::Crossings;
use crate::error::{MeshError, Result};
use crate::march::{EdgeBatch, NodeGrid};
use crate::trimesh::TriMesh;
use glam::{DMat3, DVec3, Vec3};
use rayon::prelude::*;
use sdfray_eval::{BatchEvaluator, GradientBatchEvaluator};
use sdfray_shape::watch::Watch;
use sdfray_tape::Tape;
use std::sync::LazyLock;

/// Eigenvalues of the QEF's matrix below this fraction of the largest are
/// dropped (their directions keep the mean point).
const QEF_TOLERANCE: f64 = 0.1;

/// How far inside its cell a vertex is kept, in cells: clamped vertices of
/// two cells never coincide.
const INSET: f32 = 1e-4;

/// The pieces of surface of a cell, by the inside mask of its corners
/// (bit c for corner c = x + 2y + 4z): for each of the 12 cell edges
/// (axis a, then the offsets along the two other axes in cyclic order,
/// `a·4 + o₁ + 2·o₂`), the piece that holds it, or `NONE` when the edge is
/// not crossed; and how many pieces there are.
#[derive(Clone, Copy)]
struct CellCase {
    piece: [u8; 12],
    pieces: u8,
}

const NONE: u8 = u8::MAX;

/// The two corners of cell edge `e`, lower first.
pub(crate) fn edge_corners(e: usize) -> (u8, u8) {
    let a = e / 4;
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    let o1 = (e & 1) as u8;
    let o2 = ((e >> 1) & 1) as u8;
    let low = (o1 << b) | (o2 << c);
    (low, low | (1 << a))
}

static CASES: LazyLock<[CellCase; 256]> = LazyLock::new(|| {
    let mut cases = [CellCase {
        piece: [NONE; 12],
        pieces: 0,
    }; 256];
    for (mask, case) in cases.iter_mut().enumerate() {
        let inside = |c: u8| mask & (1 << c) != 0;
        // Groups of inside corners joined by cell edges (union-find).
        let mut group: [u8; 8] = [0, 1, 2, 3, 4, 5, 6, 7];
        fn root(g: &mut [u8; 8], mut c: u8) -> u8 {
            while g[c as usize] != c {
                c = g[c as usize];
            }
            c
        }
        for e in 0..12 {
            let (a, b) = edge_corners(e);
            if inside(a) && inside(b) {
                let (ra, rb) = (root(&mut group, a), root(&mut group, b));
                group[ra.max(rb) as usize] = ra.min(rb);
            }
        }
        let mut label = [NONE; 8];
        for c in 0..8u8 {
            if inside(c) {
                let r = root(&mut group, c) as usize;
                if label[r] == NONE {
                    label[r] = case.pieces;
                    case.pieces += 1;
                }
            }
        }
        for e in 0..12 {
            let (a, b) = edge_corners(e);
            if inside(a) != inside(b) {
                let c = if inside(a) { a } else { b };
                case.piece[e] = label[root(&mut group, c) as usize];
            }
        }
    }
    cases
});

/// The dual contouring mesh of the nodes `values` (see the module
/// documentation).
pub(crate) fn contour(
    grid: &NodeGrid,
    tape: &Tape,
    values: &[f32],
    refine_steps: u32,
    progress: &dyn Watch,
) -> Result<TriMesh> {
    let [nx, ny, _] = grid.dims;
    let slab = nx * ny;
    let inside = |n: usize| crate::edges::inside(values[n]);
    let axis_step = [1, nx, slab];
    // Steps 1 and 2: the active cells (lowest node, inside mask) and
    // crossed edges, both in index order.
    let crossings = Crossings::scan(grid, values, |n, mask, _| Some((n, mask)))?;
    if progress.stop() {
        return Err(MeshError::Cancelled);
    }
    let vertex_count: u64 = crossings
        .cells
        .iter()
        .flatten()
        .map(|&(_, mask)| u64::from(CASES[mask as usize].pieces))
        .sum();
    if vertex_count > u64::from(u32::MAX) {
        return Err(MeshError::TooManyVertices(vertex_count));
    }
    // The active cells in index order, the first vertex of each, and by row
    // of nodes (j + ny·k) the first of its cells: a cell is found by a
    // binary search within its row, without an array as large as the grid.
    let cells: Vec<(usize, u8)> = crossings.cells.concat();
    let mut first_vertex = Vec::with_capacity(cells.len());
    let mut v = 0u32;
    for &(_, mask) in &cells {
        first_vertex.push(v);
        v += u32::from(CASES[mask as usize].pieces);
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
    // Step 3: one vertex per piece.
    let cell = grid.cell;
    let vertices: Vec<Vec3> = cells
        .par_iter()
        .flat_map_iter(|&(node, mask)| {
            let case = &CASES[mask as usize];
            let lo = grid.node(grid.unindex(node));
            let mut qefs = [Qef::default(); 4];
            for e in 0..12 {
                let p = case.piece[e];
                if p == NONE {
                    continue;
                }
                let (c, _) = edge_corners(e);
                let at = node
                    + (c & 1) as usize
                    + ((c >> 1) & 1) as usize * nx
                    + (c >> 2) as usize * slab;
                let x = crossings.edge(at, e / 4);
                qefs[p as usize].add((points[x] - lo) / cell, normals[x]);
            }
            qefs.into_iter()
                .take(case.pieces as usize)
                .map(move |q| lo + q.solve() * cell)
        })
        .collect();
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
            let quad = [(1, 1), (0, 1), (0, 0), (1, 0)].map(|(ob, oc): (usize, usize)| {
                let at = find(node - ob * axis_step[b] - oc * axis_step[c]);
                let piece = CASES[cells[at].1 as usize].piece[axis * 4 + ob + 2 * oc];
                first_vertex[at] + u32::from(piece)
            });
            let [v0, v1, v2, v3] = if inside(node) {
                quad
            } else {
                [quad[3], quad[2], quad[1], quad[0]]
            };
            let d = |x: u32, y: u32| vertices[x as usize].distance_squared(vertices[y as usize]);
            let tris = if d(v0, v2) <= d(v1, v3) {
                [[v0, v1, v2], [v0, v2, v3]]
            } else {
                [[v1, v2, v3], [v1, v3, v0]]
            };
            tris.into_iter()
        })
        .collect();
    Ok(TriMesh {
        vertices,
        triangles,
    })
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

    #[test]
    fn every_crossed_edge_has_one_piece_and_pieces_are_numbered_densely() {
        for (mask, case) in CASES.iter().enumerate() {
            for e in 0..12 {
                let (a, b) = edge_corners(e);
                let crossed = (mask >> a & 1) != (mask >> b & 1);
                assert_eq!(case.piece[e] != NONE, crossed, "{mask:#010b} edge {e}");
                if crossed {
                    assert!(case.piece[e] < case.pieces);
                }
            }
            assert!(case.pieces <= 4);
            assert_eq!(case.pieces == 0, mask == 0, "{mask:#010b}");
        }
        // Two opposite corners inside: two pieces.
        assert_eq!(CASES[0b1000_0001].pieces, 2);
        assert_eq!(CASES[0b0000_0011].pieces, 1);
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
