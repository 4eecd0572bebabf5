//! Dual contouring's manifold guarantee on shapes built to break a dual
//! contouring with one vertex per cell or per group of inside corners:
//! spheres touching within a cell, slabs and plates thinner than a cell,
//! a gyroid so coarse that its sign pattern is nearly a checkerboard, and
//! random constructive solid geometry. Every mesh must be closed, with
//! every edge in exactly two triangles of opposite orientation, every
//! vertex one closed fan of triangles and no vertex left unused; marching
//! cubes and marching tetrahedra are held to the same.

use glam::Vec3;
use sdfray_mesh::{mesh_shape, Algorithm, MeshOptions, TriMesh};
use sdfray_shape::{Aabb, Shape};

/// Closed, oriented and manifold; for parts thicker than a cell, also
/// enclosing a positive volume (thinner ones may fold: the two sides of a
/// plate within one cell can cross, which leaves the topology intact).
fn check(name: &str, m: &TriMesh) {
    assert!(!m.is_empty(), "{name}: no triangles");
    check_topology(name, m);
    assert!(m.signed_volume() > 0.0, "{name}: faces inwards");
}

/// Closed, oriented and manifold; parts thinner than a cell may also
/// vanish where no node falls inside them.
fn check_topology(name: &str, m: &TriMesh) {
    let t = m.topology();
    assert!(t.is_watertight(), "{name}: {t:?}");
    let fans = m.vertex_fans();
    assert_eq!(fans.non_manifold_vertices, 0, "{name}: {fans:?}");
    assert_eq!(fans.unused_vertices, 0, "{name}: {fans:?}");
}

fn mesh_all(name: &str, shape: &Shape, region: &Aabb, resolutions: &[u32]) {
    let triangles = mesh_all_with(name, shape, region, resolutions, check);
    assert!(triangles > 0, "{name}: no triangles at any resolution");
}

fn mesh_all_with(
    name: &str,
    shape: &Shape,
    region: &Aabb,
    resolutions: &[u32],
    check: fn(&str, &TriMesh),
) -> usize {
    let mut triangles = 0;
    for &resolution in resolutions {
        for algorithm in Algorithm::ALL {
            let options = MeshOptions {
                algorithm,
                ..MeshOptions::default()
            };
            let m = mesh_shape(shape, region, resolution, &options)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            check(
                &format!("{name} at {resolution} by {}", algorithm.name()),
                &m,
            );
            triangles += m.triangles.len();
        }
    }
    triangles
}

#[test]
fn spheres_touching_within_a_cell() {
    // Gaps from a hundredth of a cell to a cell, along an axis, a face
    // diagonal and the body diagonal of the grid.
    let region = Aabb::centered(Vec3::splat(2.4));
    for resolution in [9, 13, 20, 31] {
        let cell = 2.4 / resolution as f32;
        for direction in [Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::ONE] {
            let d = direction.normalize();
            for gap in [0.01, 0.2, 0.5, 0.9] {
                let r = 0.45;
                let offset = d * (r + 0.5 * gap * cell);
                let centre = Vec3::new(0.011, -0.007, 0.003);
                let a = Shape::sphere(r)
                    .unwrap()
                    .translate(centre + offset)
                    .unwrap();
                let b = Shape::sphere(r)
                    .unwrap()
                    .translate(centre - offset)
                    .unwrap();
                let name = format!("spheres {direction} gap {gap}");
                mesh_all(&name, &a.union(&b), &region, &[resolution]);
            }
        }
    }
}

#[test]
fn slabs_and_plates_thinner_than_a_cell() {
    let region = Aabb::centered(Vec3::splat(2.4));
    let mut triangles = 0;
    for resolution in [10, 17, 24] {
        let cell = 2.4 / resolution as f32;
        for thickness in [0.05, 0.3, 0.7] {
            let t = thickness * cell;
            let plate = Shape::cube(Vec3::new(1.6, t, 1.4)).unwrap();
            // Tilted so that it crosses cells at every angle, and a cross of
            // two plates whose thin parts meet.
            let tilted = plate.rotate(Vec3::new(1.0, 0.3, 0.2), 37.0).unwrap();
            let other = Shape::cube(Vec3::new(t, 1.5, 1.3))
                .unwrap()
                .rotate(Vec3::new(0.2, 1.0, 0.1), 23.0)
                .unwrap();
            let cross = tilted.union(&other);
            // Two parallel plates less than a cell apart.
            let pair = plate
                .translate(Vec3::new(0.0, 0.6 * cell, 0.0))
                .unwrap()
                .union(&plate.translate(Vec3::new(0.0, -0.6 * cell, 0.0)).unwrap())
                .rotate(Vec3::new(0.3, 0.1, 1.0), 11.0)
                .unwrap();
            for (name, shape) in [
                ("tilted plate", &tilted),
                ("cross", &cross),
                ("pair", &pair),
            ] {
                triangles += mesh_all_with(
                    &format!("{name} {thickness} cell"),
                    shape,
                    &region,
                    &[resolution],
                    check_topology,
                );
            }
        }
    }
    assert!(triangles > 5000, "{triangles} triangles");
}

#[test]
fn a_coarse_gyroid_is_nearly_a_checkerboard() {
    // At 8 to 20 cells over [−1.2, 1.2]³ the gyroid's period (0.79) spans
    // 2.6 to 6.6 cells and its walls (0.06 thick) far less than a cell.
    let gyroid = |f: f32, t: f32| {
        sdfray_shape::expr::parse(&format!(
            "abs(sin({f}*x)*cos({f}*y) + sin({f}*y)*cos({f}*z) + sin({f}*z)*cos({f}*x)) / {f} - {t}"
        ))
        .unwrap()
        .intersection(&Shape::sphere(1.0).unwrap(), 0.0)
        .unwrap()
    };
    let region = Aabb::centered(Vec3::splat(2.4));
    for (f, t) in [(8.0, 0.03), (11.0, 0.01), (5.0, 0.05)] {
        let n = mesh_all_with(
            &format!("gyroid {f} {t}"),
            &gyroid(f, t),
            &region,
            &[8, 11, 14, 20, 27],
            check_topology,
        );
        assert!(n > 1000, "gyroid {f} {t}: {n} triangles");
    }
    // The solid gyroid (no shell): sign changes at every cell.
    let solid =
        sdfray_shape::expr::parse("sin(9*x)*cos(9*y) + sin(9*y)*cos(9*z) + sin(9*z)*cos(9*x)")
            .unwrap()
            .intersection(&Shape::sphere(1.0).unwrap(), 0.0)
            .unwrap();
    let n = mesh_all_with(
        "solid gyroid",
        &solid,
        &region,
        &[9, 12, 16, 21],
        check_topology,
    );
    assert!(n > 1000, "solid gyroid: {n} triangles");
}

#[test]
fn rings_about_a_cell_across() {
    // Tori whose tubes wind around single cells: inside rings about a face
    // whose corners alternate in sign, which a vertex per piece of a cell
    // alone cannot close without four triangles on one edge.
    let region = Aabb::centered(Vec3::splat(2.4));
    for resolution in [40, 43] {
        let cell = 2.4 / resolution as f32;
        let mut seed = 0x2545_f491_4f6c_dd1du64 + u64::from(resolution);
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
        let shape = Shape::union_all(tori, 0.0).unwrap();
        let n = mesh_all_with("rings", &shape, &region, &[resolution], check_topology);
        assert!(n > 1000, "rings: {n} triangles");
    }
}

#[test]
fn random_constructive_solid_geometry() {
    // A fixed xorshift sequence: the same shapes on every run.
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut random = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f32 / (1u64 << 53) as f32
    };
    let region = Aabb::centered(Vec3::splat(2.4));
    for case in 0..24 {
        let mut shape: Option<Shape> = None;
        for _ in 0..6 {
            let centre = Vec3::new(random(), random(), random()) * 1.4 - 0.7;
            let size = 0.05 + 0.4 * random();
            let part = match (random() * 3.0) as u32 {
                0 => Shape::sphere(size).unwrap(),
                1 => Shape::cube(Vec3::new(size, 0.02 + size * random(), size * 2.0)).unwrap(),
                _ => Shape::torus(size, 0.02 + 0.1 * random()).unwrap(),
            }
            .rotate(
                Vec3::new(random(), random(), random()) + 0.01,
                360.0 * random(),
            )
            .unwrap()
            .translate(centre)
            .unwrap();
            shape = Some(match shape {
                None => part,
                Some(s) if random() < 0.7 => s.union(&part),
                Some(s) => s.difference(&part, 0.0).unwrap(),
            });
        }
        let shape = shape.unwrap();
        let resolution = 9 + (random() * 24.0) as u32;
        let options = MeshOptions::default();
        let m = match mesh_shape(&shape, &region, resolution, &options) {
            Ok(m) if !m.is_empty() => m,
            // A difference may leave nothing at a coarse grid.
            Ok(_) => continue,
            Err(e) => panic!("case {case}: {e}"),
        };
        check(&format!("case {case} at {resolution}"), &m);
        let mc = MeshOptions {
            algorithm: Algorithm::MarchingCubes,
            ..options
        };
        check(
            &format!("case {case} at {resolution} by mc"),
            &mesh_shape(&shape, &region, resolution, &mc).unwrap(),
        );
    }
}
