//! Meshes of shapes against what is known of them: topology (watertight,
//! oriented, Euler characteristic), vertex distance to the analytic surface,
//! enclosed volume, regions that cut the shape, and refusals.

use glam::Vec3;
use sdfray_mesh::{
    default_region, mesh_shape, mesh_shape_watched, Algorithm, MeshError, MeshOptions, TriMesh,
};
use sdfray_shape::{Aabb, Shape};
use std::f64::consts::PI;

fn mesh(shape: &Shape, resolution: u32) -> TriMesh {
    mesh_with(shape, resolution, &mt())
}

/// Marching tetrahedra's options.
fn mt() -> MeshOptions {
    with(Algorithm::MarchingTetrahedra)
}

fn with(algorithm: Algorithm) -> MeshOptions {
    MeshOptions {
        algorithm,
        ..MeshOptions::default()
    }
}

fn mesh_with(shape: &Shape, resolution: u32, options: &MeshOptions) -> TriMesh {
    let region = default_region(shape, resolution).unwrap();
    mesh_shape(shape, &region, resolution, options).unwrap()
}

/// The cell side of a default region at `resolution`.
fn cell(shape: &Shape, resolution: u32) -> f32 {
    let r = default_region(shape, resolution).unwrap();
    (r.max - r.min).max_element() / resolution as f32
}

fn assert_watertight(name: &str, m: &TriMesh) {
    let t = m.topology();
    assert!(!m.is_empty(), "{name}: no triangles");
    assert!(t.is_watertight(), "{name}: {t:?}");
    assert!(m.signed_volume() > 0.0, "{name}: faces inwards");
    for t in &m.triangles {
        assert!(t.iter().all(|&i| (i as usize) < m.vertices.len()));
    }
}

fn sphere() -> Shape {
    // Off the grid's symmetry so that no node lands exactly on the surface.
    Shape::sphere(1.0)
        .unwrap()
        .translate(Vec3::new(0.013, -0.021, 0.007))
        .unwrap()
}

const SPHERE_CENTRE: Vec3 = Vec3::new(0.013, -0.021, 0.007);

fn sphere_distance(p: Vec3) -> f32 {
    ((p - SPHERE_CENTRE).length() - 1.0).abs()
}

const BOX_SIZE: Vec3 = Vec3::new(1.6, 1.0, 0.7);

fn cuboid() -> Shape {
    Shape::cube(BOX_SIZE).unwrap()
}

fn box_distance(p: Vec3) -> f32 {
    let q = p.abs() - BOX_SIZE * 0.5;
    (q.max(Vec3::ZERO).length() + q.max_element().min(0.0)).abs()
}

#[test]
fn sphere_box_and_torus_are_watertight_with_their_euler_characteristic() {
    let torus = Shape::torus(1.0, 0.35).unwrap();
    for (name, shape, euler) in [
        ("sphere", sphere(), 2),
        ("box", cuboid(), 2),
        ("torus", torus, 0),
    ] {
        for (resolution, algorithm) in [16, 48]
            .into_iter()
            .flat_map(|r| Algorithm::ALL.map(|a| (r, a)))
        {
            let m = mesh_with(&shape, resolution, &with(algorithm));
            let name = format!("{name} by {} at {resolution}", algorithm.name());
            assert_watertight(&name, &m);
            assert_eq!(m.euler_characteristic(), euler, "{name}");
        }
    }
}

#[test]
fn csg_blends_and_thin_parts_are_watertight() {
    let sphere = Shape::sphere(0.8).unwrap();
    let boxed = Shape::cube(Vec3::splat(1.2)).unwrap();
    let drill = Shape::cylinder(0.3, 3.0).unwrap();
    let csg = boxed.union(&sphere).difference(&drill, 0.0).unwrap();
    let blend = sphere
        .smooth_union(&sphere.translate(Vec3::new(1.1, 0.2, 0.0)).unwrap(), 0.3)
        .unwrap();
    // A plate a third of a cell thick and a needle, on a ball: parts the
    // grid resolves only in places.
    let plate = Shape::cube(Vec3::new(2.5, 0.02, 2.5)).unwrap();
    let needle = Shape::capsule(Vec3::ZERO, Vec3::new(0.0, 1.6, 0.3), 0.015).unwrap();
    let thin = Shape::union_all(vec![sphere.clone(), plate, needle], 0.0).unwrap();
    let soft_cut = boxed.difference(&sphere, 0.1).unwrap();
    for (name, shape) in [
        ("union and difference", csg),
        ("smooth union", blend),
        ("thin parts", thin),
        ("smooth difference", soft_cut),
    ] {
        for resolution in [24, 41] {
            for algorithm in Algorithm::ALL {
                let m = mesh_with(&shape, resolution, &with(algorithm));
                assert_watertight(&format!("{name} by {}", algorithm.name()), &m);
            }
        }
    }
}

/// Largest distance of a vertex to the surface, in cells.
fn max_error(m: &TriMesh, distance: impl Fn(Vec3) -> f32, cell: f32) -> f32 {
    m.vertices
        .iter()
        .map(|&p| distance(p) / cell)
        .fold(0.0, f32::max)
}

#[test]
fn vertices_lie_on_the_surface() {
    let resolution = 64;
    for (name, shape, distance) in [
        ("sphere", sphere(), sphere_distance as fn(Vec3) -> f32),
        ("box", cuboid(), box_distance),
    ] {
        let h = cell(&shape, resolution);
        let linear = mesh_with(
            &shape,
            resolution,
            &MeshOptions {
                refine_steps: 0,
                ..mt()
            },
        );
        let refined = mesh(&shape, resolution);
        let (e0, e4) = (
            max_error(&linear, distance, h),
            max_error(&refined, distance, h),
        );
        eprintln!("{name}: max vertex error {e0:.2e} cells linear, {e4:.2e} cells refined");
        assert!(e0 <= 0.5, "{name}: {e0} cells by linear interpolation");
        assert!(e4 <= 1e-4, "{name}: {e4} cells after refinement");
    }
}

#[test]
fn a_sphere_encloses_its_volume() {
    let resolution = 128;
    let start = std::time::Instant::now();
    let m = mesh(&sphere(), resolution);
    let seconds = start.elapsed().as_secs_f64();
    let exact = 4.0 / 3.0 * PI;
    let error = (m.signed_volume() - exact) / exact;
    eprintln!(
        "sphere at {resolution}: {} vertices, {} triangles, volume error {:.3}%, {seconds:.2} s",
        m.vertices.len(),
        m.triangles.len(),
        error * 100.0
    );
    assert!(error.abs() < 0.01, "volume off by {:.3}%", error * 100.0);
    let area = (m.area() - 4.0 * PI) / (4.0 * PI);
    assert!(area.abs() < 0.01, "area off by {:.3}%", area * 100.0);
}

#[test]
fn a_region_that_cuts_the_shape_is_capped_inside_it() {
    // The upper half of a sphere: the cut is closed half a cell above z = 0.
    let region = Aabb::new(Vec3::new(-1.2, -1.2, 0.0), Vec3::new(1.2, 1.2, 1.2));
    for algorithm in Algorithm::ALL {
        let m = mesh_shape(&sphere(), &region, 48, &with(algorithm)).unwrap();
        assert_watertight("half sphere", &m);
        assert_eq!(m.euler_characteristic(), 2);
        let b = m.bounds();
        assert!(
            b.min.z > region.min.z && b.min.z < region.min.z + 2.4 / 48.0,
            "{b:?}"
        );
        let half = 2.0 / 3.0 * PI;
        assert!(m.signed_volume() < half && m.signed_volume() > 0.9 * half);
    }
    // A solid that fills the region: bricks proved inside whose upper
    // neighbour is the region's last node (outside the clip) still close the
    // cap there; 32 and 48 cells put a brick's upper face one node from it.
    let big = Shape::sphere(10.0).unwrap();
    for resolution in [32, 48] {
        for algorithm in Algorithm::ALL {
            let region = Aabb::centered(Vec3::ONE);
            let m = mesh_shape(&big, &region, resolution, &with(algorithm)).unwrap();
            assert_watertight("filled region", &m);
            // The cap is the clip box: the region shrunk by half a cell.
            let side = 2.0 - 2.0 / resolution as f64;
            let v = m.signed_volume();
            assert!(
                (v - side.powi(3)).abs() < 1e-2 * side.powi(3),
                "{resolution} {v}"
            );
        }
    }
    // A plane needs a region: then it is a slab.
    let ground = Shape::plane(Vec3::Y, 0.0).unwrap();
    let e = default_region(&ground, 32).unwrap_err();
    assert!(matches!(e, MeshError::Unbounded { .. }), "{e}");
    assert!(e.to_string().contains("unbounded"), "{e}");
    for algorithm in Algorithm::ALL {
        let slab = mesh_shape(&ground, &Aabb::centered(Vec3::ONE), 16, &with(algorithm)).unwrap();
        assert_watertight("slab", &slab);
    }
}

#[test]
fn exact_zeros_at_nodes_keep_the_mesh_watertight() {
    // A box whose faces pass through grid nodes: many values are exactly 0.
    let shape = Shape::cube(Vec3::splat(1.0)).unwrap();
    let region = Aabb::centered(Vec3::splat(1.0));
    for (algorithm, tolerance) in [
        (Algorithm::MarchingTetrahedra, 1e-5),
        (Algorithm::DualContouring, 2e-4),
        (Algorithm::MarchingCubes, 1e-5),
    ] {
        let m = mesh_shape(&shape, &region, 16, &with(algorithm)).unwrap();
        assert_watertight("box on nodes", &m);
        assert_eq!(m.euler_characteristic(), 2);
        // No two vertices in one place and no triangle of zero area, so that
        // readers that weld by position (STL) or drop degenerate triangles see
        // the same closed surface.
        let mut places: Vec<[u32; 3]> = m
            .vertices
            .iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect();
        places.sort_unstable();
        places.dedup();
        assert_eq!(places.len(), m.vertices.len());
        for t in &m.triangles {
            let [a, b, c] = t.map(|i| m.vertices[i as usize]);
            assert!((b - a).cross(c - a).length_squared() > 0.0, "{t:?}");
        }
        let max_error = m
            .vertices
            .iter()
            .map(|&p| {
                let q = p.abs() - Vec3::splat(0.5);
                (q.max(Vec3::ZERO).length() + q.max_element().min(0.0)).abs()
            })
            .fold(0.0, f32::max);
        assert!(max_error < tolerance, "{}: {max_error}", algorithm.name());
    }
}

#[test]
fn bricks_proven_by_intervals_are_skipped() {
    let shape = sphere();
    let region = default_region(&shape, 96).unwrap();
    let (m, report) =
        mesh_shape_watched(&shape, &region, 96, &MeshOptions::default(), &|_| {}).unwrap();
    assert!(
        report.bricks_skipped > 0 && report.bricks_skipped < report.bricks,
        "{report:?}"
    );
    assert_eq!(report.vertices, m.vertices.len());
    assert_watertight("sphere", &m);
}

#[test]
fn bad_regions_and_oversized_grids_are_refused() {
    let s = sphere();
    let o = MeshOptions::default();
    assert!(mesh_shape(&s, &Aabb::INFINITE, 32, &o).is_err());
    assert!(mesh_shape(&s, &Aabb::EMPTY, 32, &o).is_err());
    assert!(mesh_shape(&s, &Aabb::centered(Vec3::ONE), 0, &o).is_err());
    let small = MeshOptions {
        memory_limit: 1 << 20,
        ..o
    };
    let e = mesh_shape(&s, &Aabb::centered(Vec3::ONE), 200, &small).unwrap_err();
    assert!(matches!(e, MeshError::TooLarge { .. }), "{e}");
    assert!(e.to_string().contains("1.0 MiB"), "{e}");
    // Far beyond any memory: refused before allocating anything.
    for algorithm in Algorithm::ALL {
        let o = with(algorithm);
        let e = mesh_shape(&s, &Aabb::centered(Vec3::ONE), u32::MAX, &o).unwrap_err();
        assert!(matches!(e, MeshError::TooLarge { .. }), "{e}");
    }
}

#[test]
fn the_sparse_grid_is_counted_by_the_bricks_it_keeps() {
    // A small sphere in a large region at 1000 cells: the dense grid needs
    // 4.0 GB, the bricks the surface can cross a few MB.
    let s = Shape::sphere(0.05)
        .unwrap()
        .translate(SPHERE_CENTRE)
        .unwrap();
    let region = Aabb::centered(Vec3::splat(2.0));
    let limit = MeshOptions {
        memory_limit: 256 << 20,
        ..MeshOptions::default()
    };
    for algorithm in [Algorithm::DualContouring, Algorithm::MarchingCubes] {
        let o = MeshOptions { algorithm, ..limit };
        let m = mesh_shape(&s, &region, 1000, &o).unwrap();
        assert_watertight(algorithm.name(), &m);
    }
    let mt = MeshOptions {
        algorithm: Algorithm::MarchingTetrahedra,
        ..limit
    };
    let e = mesh_shape(&s, &region, 1000, &mt).unwrap_err();
    assert!(e.to_string().contains("3.7 GiB"), "{e}");
    // With a limit below the kept bricks, the estimate names them.
    let tiny = MeshOptions {
        memory_limit: 8 << 20,
        ..MeshOptions::default()
    };
    let big = Shape::sphere(0.9).unwrap();
    let e = mesh_shape(&big, &region, 500, &tiny).unwrap_err();
    assert!(matches!(e, MeshError::TooLarge { .. }), "{e}");
    assert!(e.to_string().contains("bricks of 16³ nodes"), "{e}");
}

#[test]
fn fields_that_are_not_finite_are_refused_with_the_place() {
    let nan = sdfray_shape::expr::parse("sqrt(x) - 0.5").unwrap();
    let e = mesh_shape(&nan, &Aabb::centered(Vec3::ONE), 8, &MeshOptions::default()).unwrap_err();
    assert!(matches!(e, MeshError::NotFinite { .. }), "{e}");
}

/// Stops once asked `after` times.
struct StopAfter {
    after: u64,
    asked: std::sync::atomic::AtomicU64,
}

impl sdfray_shape::watch::Watch for StopAfter {
    fn stop(&self) -> bool {
        self.asked
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            >= self.after
    }
}

#[test]
fn a_watch_that_stops_cancels_the_mesh() {
    let s = sphere();
    let region = sdfray_mesh::default_region(&s, 64).unwrap();
    for after in [0, 3, 40] {
        let watch = StopAfter {
            after,
            asked: Default::default(),
        };
        let got = sdfray_mesh::mesh_shape_watched(&s, &region, 64, &MeshOptions::default(), &watch);
        assert!(
            matches!(got, Err(sdfray_mesh::MeshError::Cancelled)),
            "{after}: {:?}",
            got.map(|_| ())
        );
    }
    let never = StopAfter {
        after: u64::MAX,
        asked: Default::default(),
    };
    let (m, _) =
        sdfray_mesh::mesh_shape_watched(&s, &region, 64, &MeshOptions::default(), &never).unwrap();
    assert_eq!(
        m.triangles,
        mesh_with(&s, 64, &MeshOptions::default()).triangles
    );
}

/// The nearest vertex to `p`, in cells.
fn nearest(m: &TriMesh, p: Vec3, cell: f32) -> f32 {
    m.vertices
        .iter()
        .map(|v| v.distance(p) / cell)
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn dual_contouring_keeps_a_boxs_corners_and_edges_sharp() {
    let offset = Vec3::new(0.0123, -0.0071, 0.0049);
    let shape = cuboid().translate(offset).unwrap();
    let distance = |p: Vec3| box_distance(p - offset);
    for resolution in [24, 64] {
        let h = cell(&shape, resolution);
        let m = mesh_with(&shape, resolution, &MeshOptions::default());
        assert_watertight("box", &m);
        assert_eq!(m.euler_characteristic(), 2);
        let worst = (0..8)
            .map(|c| {
                let corner = Vec3::new(
                    if c & 1 == 0 { -0.5 } else { 0.5 },
                    if c & 2 == 0 { -0.5 } else { 0.5 },
                    if c & 4 == 0 { -0.5 } else { 0.5 },
                ) * BOX_SIZE
                    + offset;
                nearest(&m, corner, h)
            })
            .fold(0.0, f32::max);
        let error = max_error(&m, distance, h);
        eprintln!(
            "box at {resolution}: corners within {worst:.2e} cells, vertices within {error:.2e}"
        );
        assert!(
            worst <= 1e-3,
            "a corner is {worst} cells from the nearest vertex"
        );
        // Flat faces and sharp edges: every vertex on the surface.
        assert!(error <= 1e-3, "{error} cells");
        // A box's faces need two triangles per crossed edge, fewer than
        // marching tetrahedra's.
        let mt = mesh_with(&shape, resolution, &mt());
        assert!(m.triangles.len() < mt.triangles.len());
    }
}

#[test]
fn dual_contouring_vertices_lie_near_the_surface_and_enclose_the_volume() {
    let torus = Shape::torus(1.0, 0.35).unwrap();
    let torus_distance =
        |p: Vec3| ((Vec3::new(p.x, 0.0, p.z).length() - 1.0).hypot(p.y) - 0.35).abs();
    for (name, shape, distance) in [
        ("sphere", sphere(), &sphere_distance as &dyn Fn(Vec3) -> f32),
        ("torus", torus.clone(), &torus_distance),
    ] {
        let h = cell(&shape, 48);
        let m = mesh_with(&shape, 48, &MeshOptions::default());
        let error = max_error(&m, distance, h);
        eprintln!("{name}: vertices within {error:.2e} cells");
        assert!(error <= 0.1, "{name}: {error} cells");
    }
    let m = mesh_with(&sphere(), 128, &MeshOptions::default());
    let exact = 4.0 / 3.0 * PI;
    let error = (m.signed_volume() - exact) / exact;
    let mt = mesh(&sphere(), 128);
    eprintln!(
        "sphere at 128: {} triangles (marching tetrahedra: {}), volume error {:.4}%",
        m.triangles.len(),
        mt.triangles.len(),
        error * 100.0
    );
    assert!(error.abs() < 0.01, "volume off by {:.3}%", error * 100.0);
    assert!(m.triangles.len() < mt.triangles.len());
}

#[test]
fn marching_cubes_vertices_lie_near_the_surface_and_enclose_the_volume() {
    let (major, minor) = (1.0, 0.35);
    let torus = Shape::torus(major, minor).unwrap();
    let torus_distance =
        |p: Vec3| ((Vec3::new(p.x, 0.0, p.z).length() - major).hypot(p.y) - minor).abs();
    let mc = with(Algorithm::MarchingCubes);
    for (name, shape, distance, volume) in [
        (
            "sphere",
            sphere(),
            &sphere_distance as &dyn Fn(Vec3) -> f32,
            4.0 / 3.0 * PI,
        ),
        (
            "box",
            cuboid(),
            &box_distance,
            BOX_SIZE.as_dvec3().element_product(),
        ),
        (
            "torus",
            torus.clone(),
            &torus_distance,
            2.0 * PI * PI * f64::from(major) * f64::from(minor).powi(2),
        ),
    ] {
        for resolution in [48, 128] {
            let h = cell(&shape, resolution);
            let m = mesh_with(&shape, resolution, &mc);
            let name = format!("{name} at {resolution}");
            assert_watertight(&name, &m);
            let error = max_error(&m, distance, h);
            let off = (m.signed_volume() - volume) / volume;
            eprintln!(
                "{name}: {} triangles, vertices within {error:.2e} cells, volume off {:.4}%",
                m.triangles.len(),
                off * 100.0
            );
            assert!(error <= 0.5, "{name}: {error} cells");
            if resolution == 128 {
                assert!(
                    off.abs() < 0.01,
                    "{name}: volume off by {:.3}%",
                    off * 100.0
                );
            }
        }
    }
    // About the triangles of dual contouring, a third of marching tetrahedra's.
    let m = mesh_with(&sphere(), 64, &mc);
    let dc = mesh_with(&sphere(), 64, &MeshOptions::default());
    let mt = mesh(&sphere(), 64);
    let (n, d, t) = (m.triangles.len(), dc.triangles.len(), mt.triangles.len());
    assert!(
        n < t / 2 && n.abs_diff(d) < d / 10,
        "mc {n}, dc {d}, mt {t}"
    );
}

#[test]
fn marching_cubes_settles_ambiguous_faces_the_same_way_on_both_sides() {
    // Balls along the diagonals of cells' faces, touching within a cell:
    // many faces whose corners alternate in sign, decided both ways.
    let mut balls = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            let c = Vec3::new(
                i as f32 * 0.31,
                j as f32 * 0.29 + (i % 2) as f32 * 0.15,
                0.0,
            );
            balls.push(Shape::sphere(0.16).unwrap().translate(c).unwrap());
        }
    }
    let shape = Shape::union_all(balls, 0.0).unwrap();
    for resolution in [17, 23, 31, 40] {
        let m = mesh_with(&shape, resolution, &with(Algorithm::MarchingCubes));
        assert_watertight(&format!("balls at {resolution}"), &m);
    }
}
