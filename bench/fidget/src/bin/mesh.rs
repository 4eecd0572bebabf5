//! Fidget 0.5.1's mesher (`fidget::mesh::Octree::build` + `walk_dual`,
//! manifold dual contouring on an octree, JIT evaluator) against sdfray's
//! dual contouring (`sdfray_mesh::mesh_shape`) on Fidget's own colonnade
//! model (`scenes/suite/colonnade.vm`), in one process, on 2 threads each.
//!
//! Both mesh the region [−1, 1]³ with 2^depth cells per side: Fidget's
//! octree covers [−1, 1]³ and subdivides to `depth`; sdfray gets the same
//! region and `resolution = 2^depth`. The runs alternate (Fidget, sdfray,
//! Fidget, …) after one warm-up of each, and the median and min–max of the
//! wall times are printed, with each mesh's vertex and triangle counts and
//! its topology (the same checks for both: every edge shared by exactly two
//! triangles that traverse it in opposite directions, and every vertex's
//! triangles forming one fan). Fidget's JIT compilation is done once,
//! outside the timings; sdfray's tape compilation is inside them.
//!
//! Usage: `mesh [--runs N] [DEPTH ...]` (default 5 runs, depths 7 and 8).

use fidget::{jit::JitShape, mesh, render::ThreadPool};
use glam::Vec3;
use sdfray_mesh::{mesh_shape, Algorithm, MeshOptions, TriMesh};
use sdfray_shape::Aabb;
use std::path::Path;
use std::time::Instant;

const THREADS: usize = 2;

/// What the mesh's edges and vertices look like.
struct Check {
    vertices: usize,
    triangles: usize,
    boundary_edges: usize,
    non_manifold_edges: usize,
    misoriented_edges: usize,
    /// Vertices whose triangles form more than one fan (pinched), or an
    /// open one; also counts vertices on no triangle.
    singular_vertices: usize,
    /// Triangles with two equal corners.
    degenerate: usize,
    volume: f64,
}

impl Check {
    fn of(mesh: &TriMesh) -> Check {
        let t = mesh.topology();
        let degenerate = mesh
            .triangles
            .iter()
            .filter(|[a, b, c]| a == b || b == c || a == c)
            .count();
        Check {
            vertices: mesh.vertices.len(),
            triangles: mesh.triangles.len(),
            boundary_edges: t.boundary_edges,
            non_manifold_edges: t.non_manifold_edges,
            misoriented_edges: t.misoriented_edges,
            singular_vertices: singular_vertices(mesh),
            degenerate,
            volume: mesh.signed_volume(),
        }
    }

    fn watertight(&self) -> bool {
        self.boundary_edges == 0 && self.non_manifold_edges == 0 && self.misoriented_edges == 0
    }

    fn manifold(&self) -> bool {
        self.watertight() && self.singular_vertices == 0 && self.degenerate == 0
    }

    fn line(&self) -> String {
        format!(
            "{} vertices, {} triangles; watertight {} (boundary edges {}, non-manifold edges {}, \
             misoriented edges {}), manifold {} (singular vertices {}, degenerate triangles {}); \
             signed volume {:.5}",
            self.vertices,
            self.triangles,
            yes(self.watertight()),
            self.boundary_edges,
            self.non_manifold_edges,
            self.misoriented_edges,
            yes(self.manifold()),
            self.singular_vertices,
            self.degenerate,
            self.volume
        )
    }
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// Vertices around which the triangles do not form exactly one closed
/// fan: each triangle (a, b, c) gives a the link edge b → c; a manifold
/// vertex's link edges form one cycle.
fn singular_vertices(mesh: &TriMesh) -> usize {
    let mut links: Vec<(u32, u32, u32)> = Vec::with_capacity(mesh.triangles.len() * 3);
    for &[a, b, c] in &mesh.triangles {
        links.push((a, b, c));
        links.push((b, c, a));
        links.push((c, a, b));
    }
    links.sort_unstable();
    let mut used = vec![false; mesh.vertices.len()];
    let mut singular = 0;
    for group in links.chunk_by(|x, y| x.0 == y.0) {
        used[group[0].0 as usize] = true;
        // group is sorted by the link edge's start; follow the cycle.
        let next = |from: u32| -> Option<u32> {
            let i = group.partition_point(|e| e.1 < from);
            (i < group.len() && group[i].1 == from).then(|| group[i].2)
        };
        let starts_unique = group.windows(2).all(|w| w[0].1 != w[1].1);
        let start = group[0].1;
        let mut at = start;
        let mut steps = 0;
        let closed = starts_unique
            && loop {
                match next(at) {
                    Some(n) => {
                        steps += 1;
                        at = n;
                        if at == start {
                            break true;
                        }
                        if steps > group.len() {
                            break false;
                        }
                    }
                    None => break false,
                }
            };
        if !closed || steps != group.len() {
            singular += 1;
        }
    }
    singular + used.iter().filter(|u| !**u).count()
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn fidget_mesh(shape: &JitShape, depth: u8, pool: &ThreadPool) -> mesh::Mesh {
    let bound = shape
        .clone()
        .try_into()
        .expect("no variables besides x, y, z");
    let settings = mesh::Settings {
        depth,
        threads: Some(pool),
        ..Default::default()
    };
    mesh::Octree::build(&bound, &settings)
        .expect("not cancelled")
        .walk_dual()
}

fn to_trimesh(m: &mesh::Mesh) -> TriMesh {
    TriMesh {
        vertices: m
            .vertices
            .iter()
            .map(|v| Vec3::new(v.x, v.y, v.z))
            .collect(),
        triangles: m
            .triangles
            .iter()
            .map(|t| [t.x as u32, t.y as u32, t.z as u32])
            .collect(),
    }
}

fn main() {
    let mut runs = 5;
    let mut depths: Vec<u8> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--runs" {
            runs = args.next().and_then(|n| n.parse().ok()).expect("--runs N");
        } else {
            depths.push(a.parse().expect("a depth (an integer)"));
        }
    }
    if depths.is_empty() {
        depths = vec![7, 8];
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let file = root.join("scenes/suite/colonnade.vm");
    let text = std::fs::read_to_string(&file).expect("reads colonnade.vm");
    let (ctx, node) = fidget::Context::from_text(text.as_bytes()).expect("Fidget parses it");
    let theirs = JitShape::new(&ctx, node).expect("Fidget compiles it");
    let ours = sdfray_shape::vm::parse(&text, "colonnade.vm").expect("sdfray parses it");
    let b = ours.bounds();
    println!(
        "colonnade.vm: sdfray's bounds ({:.3}, {:.3}, {:.3}) .. ({:.3}, {:.3}, {:.3}); \
         {THREADS} threads each, {runs} alternating runs after one warm-up",
        b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z
    );

    let rayon_pool = rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build()
        .expect("thread pool");
    let fidget_pool = ThreadPool::Custom(
        rayon::ThreadPoolBuilder::new()
            .num_threads(THREADS)
            .build()
            .expect("thread pool"),
    );
    let region = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let options = MeshOptions {
        algorithm: Algorithm::DualContouring,
        ..MeshOptions::default()
    };
    let ours_mesh = |depth: u8| {
        rayon_pool
            .install(|| mesh_shape(&ours, &region, 1 << depth, &options).expect("sdfray meshes it"))
    };

    for depth in depths {
        let f = fidget_mesh(&theirs, depth, &fidget_pool);
        let s = ours_mesh(depth);
        let (mut ft, mut st) = (Vec::new(), Vec::new());
        for _ in 0..runs {
            let t = Instant::now();
            std::hint::black_box(fidget_mesh(&theirs, depth, &fidget_pool));
            ft.push(t.elapsed().as_secs_f64());
            let t = Instant::now();
            std::hint::black_box(ours_mesh(depth));
            st.push(t.elapsed().as_secs_f64());
        }
        let (fmin, fmax) = (
            ft.iter().cloned().fold(f64::MAX, f64::min),
            ft.iter().cloned().fold(0.0, f64::max),
        );
        let (smin, smax) = (
            st.iter().cloned().fold(f64::MAX, f64::min),
            st.iter().cloned().fold(0.0, f64::max),
        );
        let (fm, sm) = (median(&mut ft), median(&mut st));
        println!(
            "depth {depth} ({}³ cells): Fidget {fm:.3} s ({fmin:.3}–{fmax:.3}), \
             sdfray dc {sm:.3} s ({smin:.3}–{smax:.3}), Fidget / sdfray {:.2}×",
            1u32 << depth,
            fm / sm
        );
        println!("  Fidget: {}", Check::of(&to_trimesh(&f)).line());
        println!("  sdfray: {}", Check::of(&s).line());
    }
}
