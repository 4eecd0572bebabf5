//! [`TriMesh`]: an indexed triangle mesh, and what can be said of it without
//! its shape: topology (open, non-manifold and misoriented edges, the Euler
//! characteristic), signed volume and bounds. Files are [`crate::write`]'s.

use glam::{DVec3, Vec3};
use sdfray_shape::Aabb;

/// An indexed triangle mesh. Triangles are counter-clockwise seen from
/// outside: their normals `(b − a) × (c − a)` point out of the solid.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    pub vertices: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

/// How the triangles of a [`TriMesh`] meet along their edges.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Topology {
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges used by one triangle only (holes, open borders).
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Edges of two triangles that traverse them in the same direction.
    pub misoriented_edges: usize,
}

/// How the triangles around each vertex meet: [`TriMesh::vertex_fans`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Fans {
    /// Vertices of at least one triangle.
    pub vertices: usize,
    /// Vertices whose triangles are not one closed fan: two cones meeting
    /// at a point, an open fan (a border), or a fan that folds.
    pub non_manifold_vertices: usize,
    /// Vertices of no triangle.
    pub unused_vertices: usize,
}

impl Topology {
    /// Whether every edge is shared by exactly two triangles that traverse
    /// it in opposite directions: the mesh is closed, edge-manifold and
    /// consistently oriented.
    #[must_use]
    pub fn is_watertight(&self) -> bool {
        self.boundary_edges == 0 && self.non_manifold_edges == 0 && self.misoriented_edges == 0
    }
}

impl TriMesh {
    /// Whether the mesh has no triangle.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The edges and how triangles share them. Indices must be in range
    /// (those of [`crate::mesh_shape`] are); out-of-range ones still count
    /// as edges here.
    #[must_use]
    pub fn topology(&self) -> Topology {
        // Each directed edge as (undirected key, whether it runs low → high).
        let mut edges: Vec<(u64, bool)> = Vec::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                edges.push(((u64::from(lo) << 32) | u64::from(hi), a < b));
            }
        }
        edges.sort_unstable();
        let mut topology = Topology::default();
        for group in edges.chunk_by(|x, y| x.0 == y.0) {
            topology.edges += 1;
            match group {
                [_] => topology.boundary_edges += 1,
                [a, b] if a.1 == b.1 => topology.misoriented_edges += 1,
                [_, _] => {}
                _ => topology.non_manifold_edges += 1,
            }
        }
        topology
    }

    /// Whether the triangles around every vertex form one closed fan: each
    /// triangle `(v, a, b)` at `v` is a step `a → b` of the link of `v`,
    /// and the steps must chain into one cycle through distinct vertices.
    /// With [`TriMesh::is_watertight`], the mesh is a closed, oriented
    /// 2-manifold.
    #[must_use]
    pub fn vertex_fans(&self) -> Fans {
        let n = self.vertices.len();
        // The link steps of each vertex, grouped by vertex (a counting sort).
        let mut start = vec![0u32; n + 1];
        for t in &self.triangles {
            for &v in t {
                if let Some(s) = start.get_mut(v as usize + 1) {
                    *s += 1;
                }
            }
        }
        for v in 1..start.len() {
            start[v] += start[v - 1];
        }
        let mut next = start.clone();
        let mut steps = vec![(0u32, 0u32); start[n] as usize];
        for t in &self.triangles {
            for r in 0..3 {
                let v = t[r] as usize;
                if v < n {
                    steps[next[v] as usize] = (t[(r + 1) % 3], t[(r + 2) % 3]);
                    next[v] += 1;
                }
            }
        }
        let mut fans = Fans::default();
        for v in 0..n {
            let link = &mut steps[start[v] as usize..start[v + 1] as usize];
            if link.is_empty() {
                fans.unused_vertices += 1;
                continue;
            }
            fans.vertices += 1;
            link.sort_unstable();
            // One step from each link vertex, then a walk that must come
            // back to the start after visiting every step.
            let distinct = link.windows(2).all(|w| w[0].0 != w[1].0);
            let closed = distinct && {
                let mut at = link[0].0;
                let mut walked = 0;
                loop {
                    match link.binary_search_by_key(&at, |s| s.0) {
                        Ok(i) => at = link[i].1,
                        Err(_) => break false,
                    }
                    walked += 1;
                    if at == link[0].0 {
                        break walked == link.len();
                    }
                    if walked > link.len() {
                        break false;
                    }
                }
            };
            if !closed {
                fans.non_manifold_vertices += 1;
            }
        }
        fans
    }

    /// Whether the mesh is closed, edge-manifold and consistently oriented
    /// (see [`Topology::is_watertight`]).
    #[must_use]
    pub fn is_watertight(&self) -> bool {
        self.topology().is_watertight()
    }

    /// `V − E + F`: 2 for a closed surface of genus 0 (a sphere), 0 for a
    /// torus, `2 − 2g` for a connected closed surface of genus g.
    #[must_use]
    pub fn euler_characteristic(&self) -> i64 {
        self.vertices.len() as i64 - self.topology().edges as i64 + self.triangles.len() as i64
    }

    /// The volume enclosed, positive when the triangles face outwards:
    /// `Σ a · (b × c) / 6` in f64. Exact for a closed mesh.
    #[must_use]
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize].as_dvec3());
                a.dot(b.cross(c))
            })
            .sum::<f64>()
            / 6.0
    }

    /// The total area of the triangles.
    #[must_use]
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize].as_dvec3());
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// The box of the vertices ([`Aabb::EMPTY`] without any).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.vertices
            .iter()
            .fold(Aabb::EMPTY, |b, &p| Aabb::new(b.min.min(p), b.max.max(p)))
    }

    /// The unit normal of triangle `t` (zero for a degenerate triangle).
    #[must_use]
    pub fn normal(&self, t: [u32; 3]) -> Vec3 {
        let [a, b, c] = t.map(|i| self.vertices[i as usize].as_dvec3());
        let n: DVec3 = (b - a).cross(c - a);
        n.try_normalize().unwrap_or(DVec3::ZERO).as_vec3()
    }
}

/// The triangles of a mesh as corner positions (bits), each turned so that
/// its least corner comes first (keeping its orientation), sorted: equal
/// for two meshes with the same triangles in any order.
#[cfg(test)]
pub(crate) fn triangle_set(mesh: &TriMesh) -> Vec<[[u32; 3]; 3]> {
    let mut out: Vec<[[u32; 3]; 3]> = mesh
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|v| mesh.vertices[v as usize].to_array().map(f32::to_bits));
            let first = (0..3).min_by_key(|&i| p[i]).expect("three corners");
            [p[first], p[(first + 1) % 3], p[(first + 2) % 3]]
        })
        .collect();
    out.sort_unstable();
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit tetrahedron, facing out.
    fn tetrahedron() -> TriMesh {
        TriMesh {
            vertices: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn a_tetrahedron_is_watertight_with_positive_volume() {
        let m = tetrahedron();
        assert!(m.is_watertight(), "{:?}", m.topology());
        assert_eq!(m.euler_characteristic(), 2);
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-12);
        assert_eq!(m.bounds(), Aabb::new(Vec3::ZERO, Vec3::ONE));
    }

    #[test]
    fn holes_flips_and_fins_are_found() {
        let mut open = tetrahedron();
        open.triangles.pop();
        assert_eq!(open.topology().boundary_edges, 3);
        let mut flipped = tetrahedron();
        flipped.triangles[3] = [1, 3, 2];
        assert_eq!(flipped.topology().misoriented_edges, 3);
        let mut fin = tetrahedron();
        fin.vertices.push(Vec3::NEG_Z);
        fin.triangles.push([0, 1, 4]);
        assert_eq!(fin.topology().non_manifold_edges, 1);
        assert!(!fin.is_watertight());
    }

    #[test]
    fn two_tetrahedra_touching_at_a_vertex_are_not_one_fan_there() {
        let one = tetrahedron();
        assert_eq!(
            one.vertex_fans(),
            Fans {
                vertices: 4,
                non_manifold_vertices: 0,
                unused_vertices: 0
            }
        );
        // A copy moved so that its vertex 0 lands on the first's vertex 3:
        // every edge still in two triangles, but vertex 3 has two cones.
        let mut two = one.clone();
        let shift = Vec3::Z;
        two.vertices
            .extend(one.vertices[1..].iter().map(|&p| p + shift));
        let map = |i: u32| if i == 0 { 3 } else { i + 3 };
        two.triangles
            .extend(one.triangles.iter().map(|t| t.map(map)));
        assert!(two.is_watertight(), "{:?}", two.topology());
        let fans = two.vertex_fans();
        assert_eq!(fans.non_manifold_vertices, 1, "{fans:?}");
        let mut open = tetrahedron();
        open.triangles.pop();
        open.vertices.push(Vec3::ONE);
        let fans = open.vertex_fans();
        assert_eq!((fans.non_manifold_vertices, fans.unused_vertices), (3, 1));
    }
}
