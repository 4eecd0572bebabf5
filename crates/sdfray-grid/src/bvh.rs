//! A bounding volume hierarchy over a mesh's triangles, answering the two
//! questions a bake asks of every node near the surface:
//!
//! - the exact unsigned distance to the closest triangle (best-first descent,
//!   pruned by box distance; closest point on a triangle after Ericson,
//!   *Real-Time Collision Detection*, §5.1.5);
//! - the generalized winding number (Jacobson, Kavan & Sorkine-Hornung,
//!   "Robust Inside-Outside Segmentation using Generalized Winding Numbers",
//!   SIGGRAPH 2013): the sum of the triangles' signed solid angles over 4π
//!   (Van Oosterom & Strackee's formula), 1 inside a closed outward-oriented
//!   surface, 0 outside, and a smooth value in between across holes. Far
//!   clusters are replaced by their Taylor expansion (Barill, Dickson, Schmidt,
//!   Levin & Jacobson, "Fast Winding Numbers for Soups and Clouds", SIGGRAPH
//!   2018): a dipole of moment `Σ aₜnₜ` at the area-weighted centre (order 1)
//!   plus the quadrupole tensor `Σ (xₜ − p̃) ⊗ aₜnₜ` (order 2), used when the
//!   query is farther than `β·r` from the centre (`r` the cluster's radius).
//!
//! Built once per bake and shared read-only across threads.

use crate::mesh::Mesh;
use glam::{Mat3, Vec3};

/// Triangles per leaf, at most.
const LEAF_SIZE: usize = 4;

/// How the winding number treats far clusters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum WindingApprox {
    /// Every triangle's solid angle (slow; the reference).
    Exact,
    /// Dipole (first-order) far field.
    Order1,
    /// Dipole plus quadrupole (second-order) far field.
    #[default]
    Order2,
}

#[derive(Debug, Clone, Copy)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first triangle; inner: index of the second child (the first is next).
    start: u32,
    /// Leaf: triangle count; inner: 0.
    count: u32,
}

/// The far-field expansion of a node.
#[derive(Debug, Clone, Copy)]
struct Moments {
    centre: Vec3,
    radius: f32,
    /// `Σ aₜnₜ` (half the cross products).
    normal: Vec3,
    /// `Σ (xₜ − centre) ⊗ aₜnₜ`, column j = nₜ component j.
    quadrupole: Mat3,
    area: f32,
}

/// The hierarchy (see the module documentation).
#[derive(Debug, Clone)]
pub struct Bvh {
    nodes: Vec<Node>,
    moments: Vec<Moments>,
    /// Triangles in leaf order: vertices a, b, c.
    tris: Vec<[Vec3; 3]>,
    /// Per triangle (leaf order): its box, a cheap test before the exact distance.
    tri_boxes: Vec<(Vec3, Vec3)>,
}

#[inline]
fn box_distance_squared(q: Vec3, min: Vec3, max: Vec3) -> f32 {
    let d = (min - q).max(q - max).max(Vec3::ZERO);
    d.length_squared()
}

/// Squared distance from `p` to the triangle `abc`.
#[inline]
#[must_use]
pub fn point_triangle_distance_squared(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length_squared();
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length_squared();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (ap - ab * v).length_squared();
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length_squared();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (ap - ac * w).length_squared();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (bp - (c - b) * w).length_squared();
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (ap - ab * v - ac * w).length_squared()
}

/// The signed solid angle of triangle `abc` seen from `q`, over 4π.
#[inline]
#[must_use]
pub fn triangle_winding(q: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let (a, b, c) = (a - q, b - q, c - q);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let num = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    num.atan2(den) * std::f32::consts::FRAC_1_PI * 0.5
}

impl Bvh {
    /// Builds the hierarchy (median split on the longest axis of the centroids).
    #[must_use]
    pub fn new(mesh: &Mesh) -> Bvh {
        let p = mesh.positions();
        let mut tris: Vec<[Vec3; 3]> = mesh
            .triangles()
            .iter()
            .map(|t| t.map(|i| p[i as usize]))
            .collect();
        let mut nodes = Vec::with_capacity(2 * tris.len() / LEAF_SIZE + 1);
        build(&mut tris, 0, &mut nodes);
        let tri_boxes = tris
            .iter()
            .map(|[a, b, c]| (a.min(*b).min(*c), a.max(*b).max(*c)))
            .collect();
        let mut bvh = Bvh {
            nodes,
            moments: Vec::new(),
            tris,
            tri_boxes,
        };
        bvh.moments = vec![
            Moments {
                centre: Vec3::ZERO,
                radius: 0.0,
                normal: Vec3::ZERO,
                quadrupole: Mat3::ZERO,
                area: 0.0,
            };
            bvh.nodes.len()
        ];
        bvh.compute_moments(0);
        bvh
    }

    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    fn compute_moments(&mut self, index: usize) {
        let node = self.nodes[index];
        let m = if node.count > 0 {
            let tris = &self.tris[node.start as usize..(node.start + node.count) as usize];
            let mut area = 0.0;
            let mut weighted = Vec3::ZERO;
            let mut normal = Vec3::ZERO;
            for [a, b, c] in tris {
                let an = 0.5 * (*b - *a).cross(*c - *a);
                let ar = an.length();
                area += ar;
                weighted += (*a + *b + *c) / 3.0 * ar;
                normal += an;
            }
            let centre = if area > 0.0 {
                weighted / area
            } else {
                tris[0][0]
            };
            let mut quadrupole = Mat3::ZERO;
            let mut radius = 0f32;
            for [a, b, c] in tris {
                let an = 0.5 * (*b - *a).cross(*c - *a);
                let x = (*a + *b + *c) / 3.0 - centre;
                quadrupole += outer(x, an);
                for v in [a, b, c] {
                    radius = radius.max((*v - centre).length());
                }
            }
            Moments {
                centre,
                radius,
                normal,
                quadrupole,
                area,
            }
        } else {
            let (l, r) = (index + 1, node.start as usize);
            self.compute_moments(l);
            self.compute_moments(r);
            let (ml, mr) = (self.moments[l], self.moments[r]);
            let area = ml.area + mr.area;
            let centre = if area > 0.0 {
                (ml.centre * ml.area + mr.centre * mr.area) / area
            } else {
                ml.centre
            };
            let quadrupole = ml.quadrupole
                + outer(ml.centre - centre, ml.normal)
                + mr.quadrupole
                + outer(mr.centre - centre, mr.normal);
            Moments {
                centre,
                radius: (ml.radius + (ml.centre - centre).length())
                    .max(mr.radius + (mr.centre - centre).length()),
                normal: ml.normal + mr.normal,
                quadrupole,
                area,
            }
        };
        self.moments[index] = m;
    }

    /// The exact distance from `q` to the mesh and the index (in leaf order)
    /// of the closest triangle, starting from candidate triangles `hints`
    /// (indices in leaf order, such as the answers for nearby points; the
    /// closer the best of them, the less the search visits).
    #[must_use]
    pub fn closest(&self, q: Vec3, hints: &[u32]) -> (f32, u32) {
        let mut best_tri = 0;
        let mut best = f32::INFINITY;
        for &h in hints.iter().chain(std::iter::once(&0)) {
            if let Some(&[a, b, c]) = self.tris.get(h as usize) {
                let d = point_triangle_distance_squared(q, a, b, c);
                if d < best {
                    best = d;
                    best_tri = h;
                }
            }
        }
        // Entries carry their box distance so that a pop needs no recomputation.
        let mut stack = [(0u32, 0f32); 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let (index, distance) = stack[top];
            if distance >= best {
                continue;
            }
            let node = self.nodes[index as usize];
            if node.count > 0 {
                for i in node.start..node.start + node.count {
                    let (lo, hi) = self.tri_boxes[i as usize];
                    if box_distance_squared(q, lo, hi) >= best {
                        continue;
                    }
                    let [a, b, c] = self.tris[i as usize];
                    let d = point_triangle_distance_squared(q, a, b, c);
                    if d < best {
                        best = d;
                        best_tri = i;
                    }
                }
                continue;
            }
            let (l, r) = (index + 1, node.start);
            let (nl, nr) = (&self.nodes[l as usize], &self.nodes[r as usize]);
            let dl = box_distance_squared(q, nl.min, nl.max);
            let dr = box_distance_squared(q, nr.min, nr.max);
            // Push the farther first so that the nearer is searched first.
            let (far, near) = if dl <= dr {
                ((r, dr), (l, dl))
            } else {
                ((l, dl), (r, dr))
            };
            if far.1 < best && top < stack.len() {
                stack[top] = far;
                top += 1;
            }
            if near.1 < best && top < stack.len() {
                stack[top] = near;
                top += 1;
            }
        }
        (best.sqrt(), best_tri)
    }

    /// Appends to `out` every triangle (leaf-order index) whose box comes
    /// within `radius` of `q`.
    pub fn collect_within(&self, q: Vec3, radius: f32, out: &mut Vec<u32>) {
        let r2 = radius * radius;
        let mut stack = [0u32; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let node = self.nodes[stack[top] as usize];
            if box_distance_squared(q, node.min, node.max) > r2 {
                continue;
            }
            if node.count > 0 {
                for i in node.start..node.start + node.count {
                    let (lo, hi) = self.tri_boxes[i as usize];
                    if box_distance_squared(q, lo, hi) <= r2 {
                        out.push(i);
                    }
                }
            } else if top + 2 <= stack.len() {
                stack[top] += 1;
                stack[top + 1] = node.start;
                top += 2;
            }
        }
    }

    /// The closest of the `candidates` (leaf-order indices, not empty) to `q`:
    /// its distance and index.
    #[must_use]
    pub fn closest_among(&self, q: Vec3, candidates: &[u32]) -> (f32, u32) {
        let mut best = f32::INFINITY;
        let mut best_tri = candidates.first().copied().unwrap_or(0);
        for &i in candidates {
            let (lo, hi) = self.tri_boxes[i as usize];
            if box_distance_squared(q, lo, hi) >= best {
                continue;
            }
            let [a, b, c] = self.tris[i as usize];
            let d = point_triangle_distance_squared(q, a, b, c);
            if d < best {
                best = d;
                best_tri = i;
            }
        }
        (best.sqrt(), best_tri)
    }

    /// The generalized winding number at `q` (far clusters by `approx` when
    /// farther than `beta` times their radius).
    #[must_use]
    pub fn winding_number(&self, q: Vec3, approx: WindingApprox, beta: f32) -> f32 {
        const INV_4PI: f32 = 0.25 * std::f32::consts::FRAC_1_PI;
        let mut sum = 0f32;
        let mut stack = [0u32; 64];
        let mut top = 1usize;
        stack[0] = 0;
        while top > 0 {
            top -= 1;
            let index = stack[top] as usize;
            let node = self.nodes[index];
            if approx != WindingApprox::Exact {
                let m = &self.moments[index];
                let r = m.centre - q;
                let d2 = r.length_squared();
                if d2 > (beta * m.radius) * (beta * m.radius) {
                    let d = d2.sqrt();
                    let inv3 = 1.0 / (d2 * d);
                    let mut w = r.dot(m.normal) * inv3;
                    if approx == WindingApprox::Order2 {
                        let inv5 = inv3 / d2;
                        let c = &m.quadrupole;
                        let trace = c.x_axis.x + c.y_axis.y + c.z_axis.z;
                        w += trace * inv3 - 3.0 * r.dot(*c * r) * inv5;
                    }
                    sum += w * INV_4PI;
                    continue;
                }
            }
            if node.count > 0 {
                for i in node.start..node.start + node.count {
                    let [a, b, c] = self.tris[i as usize];
                    sum += triangle_winding(q, a, b, c);
                }
            } else if top + 2 <= stack.len() {
                stack[top] = stack_index(index + 1);
                stack[top + 1] = node.start;
                top += 2;
            }
        }
        sum
    }
}

fn stack_index(i: usize) -> u32 {
    i as u32
}

/// `x ⊗ n` as a matrix `M` with `M_ij = x_i n_j` (so `rᵀ M r = (r·x)(r·n)`).
fn outer(x: Vec3, n: Vec3) -> Mat3 {
    Mat3::from_cols(x * n.x, x * n.y, x * n.z)
}

/// Recursive build over `tris` (reordered in place), `offset` = index of
/// `tris[0]` in the whole array. Returns the node index.
fn build(tris: &mut [[Vec3; 3]], offset: usize, nodes: &mut Vec<Node>) -> usize {
    let mut min = Vec3::splat(f32::INFINITY);
    let mut max = Vec3::splat(f32::NEG_INFINITY);
    let mut cmin = min;
    let mut cmax = max;
    for t in tris.iter() {
        for v in t {
            min = min.min(*v);
            max = max.max(*v);
        }
        let c = (t[0] + t[1] + t[2]) / 3.0;
        cmin = cmin.min(c);
        cmax = cmax.max(c);
    }
    let index = nodes.len();
    nodes.push(Node {
        min,
        max,
        start: offset as u32,
        count: tris.len() as u32,
    });
    if tris.len() <= LEAF_SIZE {
        return index;
    }
    let extent = cmax - cmin;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = tris.len() / 2;
    let key = |t: &[Vec3; 3]| t[0][axis] + t[1][axis] + t[2][axis];
    tris.select_nth_unstable_by(mid, |a, b| key(a).total_cmp(&key(b)));
    let (left, right) = tris.split_at_mut(mid);
    build(left, offset, nodes);
    let r = build(right, offset + mid, nodes);
    nodes[index].start = r as u32;
    nodes[index].count = 0;
    index
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> Mesh {
        let p: Vec<Vec3> = (0..8)
            .map(|i| Vec3::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32) - 0.5)
            .collect();
        // Outward-facing (counter-clockwise seen from outside).
        let quads = [
            [0, 2, 3, 1], // z = −
            [4, 5, 7, 6], // z = +
            [0, 1, 5, 4], // y = −
            [2, 6, 7, 3], // y = +
            [0, 4, 6, 2], // x = −
            [1, 3, 7, 5], // x = +
        ];
        let mut t = Vec::new();
        for q in quads {
            t.push([q[0], q[1], q[2]]);
            t.push([q[0], q[2], q[3]]);
        }
        Mesh::new(p, t).unwrap().0
    }

    #[test]
    fn winding_is_one_inside_zero_outside() {
        let bvh = Bvh::new(&cube());
        for approx in [
            WindingApprox::Exact,
            WindingApprox::Order1,
            WindingApprox::Order2,
        ] {
            let inside = bvh.winding_number(Vec3::new(0.1, -0.2, 0.05), approx, 2.0);
            let outside = bvh.winding_number(Vec3::new(3.0, 1.0, -2.0), approx, 2.0);
            assert!((inside - 1.0).abs() < 1e-3, "{approx:?}: {inside}");
            assert!(outside.abs() < 1e-2, "{approx:?}: {outside}");
        }
    }

    #[test]
    fn closest_matches_brute_force() {
        let mesh = Mesh::torus(1.0, 0.3, 24, 12);
        let bvh = Bvh::new(&mesh);
        for i in 0..300 {
            let q = Vec3::new(
                (i as f32 * 0.37).sin(),
                (i as f32 * 0.91).cos() * 0.6,
                (i as f32 * 0.23).sin(),
            ) * 1.8;
            let brute = mesh
                .triangles()
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|k| mesh.positions()[k as usize]);
                    point_triangle_distance_squared(q, a, b, c)
                })
                .fold(f32::INFINITY, f32::min)
                .sqrt();
            let (d, _) = bvh.closest(q, &[]);
            assert!((d - brute).abs() < 1e-5, "{d} vs {brute}");
        }
    }

    #[test]
    fn gathered_candidates_hold_every_closest_triangle() {
        let mesh = Mesh::torus(1.0, 0.3, 48, 24);
        let bvh = Bvh::new(&mesh);
        let mut candidates = Vec::new();
        for i in 0..200 {
            let c = Vec3::new(
                (i as f32 * 0.37).sin(),
                (i as f32 * 0.91).cos() * 0.5,
                (i as f32 * 0.23).sin(),
            ) * 1.4;
            let half = 0.03;
            let (q, _) = bvh.closest(c, &[]);
            candidates.clear();
            bvh.collect_within(c, q + 2.0 * half * 3f32.sqrt(), &mut candidates);
            for s in 0..8 {
                let p = c + Vec3::new((s & 1) as f32, ((s >> 1) & 1) as f32, (s >> 2) as f32)
                    * (2.0 * half)
                    - half;
                let (d, _) = bvh.closest(p, &[]);
                let (e, _) = bvh.closest_among(p, &candidates);
                assert_eq!(d, e);
            }
        }
    }

    #[test]
    fn fast_winding_tracks_exact_on_a_torus() {
        let mesh = Mesh::torus(1.0, 0.3, 64, 32);
        let bvh = Bvh::new(&mesh);
        let mut worst1 = 0f32;
        let mut worst2 = 0f32;
        for i in 0..400 {
            let q = Vec3::new(
                (i as f32 * 0.37).sin(),
                (i as f32 * 0.91).cos() * 0.5,
                (i as f32 * 0.23).sin(),
            ) * 1.5;
            let exact = bvh.winding_number(q, WindingApprox::Exact, 2.0);
            worst1 = worst1.max((bvh.winding_number(q, WindingApprox::Order1, 2.0) - exact).abs());
            worst2 = worst2.max((bvh.winding_number(q, WindingApprox::Order2, 2.0) - exact).abs());
            let r = (Vec3::new(q.x, 0.0, q.z).length() - 1.0).hypot(q.y);
            if (r - 0.3).abs() > 0.02 {
                assert_eq!(exact > 0.5, r < 0.3, "{q}: {exact}");
            }
        }
        assert!(
            worst2 < 0.02 && worst1 < 0.05,
            "order 1: {worst1}, order 2: {worst2}"
        );
    }
}
