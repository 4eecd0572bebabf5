//! Mesh reading, cleaning and baking: winding-number signs on the bunny and on
//! a cube with a hole, all four formats, and bad input.

mod common;

use common::{cube_obj, cube_triangles, data, Rng};
use glam::{DVec3, Vec3};
use sdfray_grid::{bake_mesh, bake_mesh_file, BakeOptions, GridError, Mesh, Storage};
use std::sync::Mutex;

/// Crossings of the ray `o + t·d` (t > 0) with the mesh, Möller–Trumbore in f64.
fn crossings(mesh: &Mesh, o: DVec3, d: DVec3) -> usize {
    let p = mesh.positions();
    let mut n = 0;
    for t in mesh.triangles() {
        let [a, b, c] = t.map(|i| p[i as usize].as_dvec3());
        let e1 = b - a;
        let e2 = c - a;
        let q = d.cross(e2);
        let det = e1.dot(q);
        if det.abs() < 1e-14 {
            continue;
        }
        let s = o - a;
        let u = s.dot(q) / det;
        let r = s.cross(e1);
        let v = d.dot(r) / det;
        let tt = e2.dot(r) / det;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && tt > 0.0 {
            n += 1;
        }
    }
    n
}

/// Inside by majority over three ray directions (parity).
fn parity_inside(mesh: &Mesh, p: Vec3) -> bool {
    let dirs = [
        DVec3::new(1.0, 0.013, 0.007),
        DVec3::new(-0.011, 1.0, 0.017),
        DVec3::new(0.019, -0.005, -1.0),
    ];
    let votes = dirs
        .iter()
        .filter(|d| crossings(mesh, p.as_dvec3(), d.normalize()) % 2 == 1)
        .count();
    votes >= 2
}

#[test]
fn bunny_signs_match_ray_parity() {
    let progress = Mutex::new(Vec::new());
    let (grid, mesh_report, report) =
        bake_mesh_file(data("bunny.obj"), 64, &BakeOptions::default(), &|f| {
            progress.lock().unwrap().push(f)
        })
        .unwrap();
    let (mesh, _) = Mesh::load(data("bunny.obj")).unwrap();
    assert_eq!(mesh_report.triangles, 3674);
    assert!(mesh_report.is_watertight(), "{mesh_report}");
    let progress = progress.into_inner().unwrap();
    assert!(progress.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(progress.last().copied(), Some(1.0));
    assert!(report.exact_nodes > 0 && report.far_boxes > 0 && report.inside_nodes > 0);

    let fine = grid.fine();
    let h = fine.voxel();
    let [nx, ny, nz] = fine.dims();
    let mut rng = Rng(4242);
    let (mut checked, mut inside, mut wrong) = (0, 0, 0);
    while checked < 1500 {
        let idx = [
            (rng.next_f32() * nx as f32) as usize % nx,
            (rng.next_f32() * ny as f32) as usize % ny,
            (rng.next_f32() * nz as f32) as usize % nz,
        ];
        let v = fine.node(idx);
        if v.abs() < 1.5 * h {
            continue;
        }
        let p = fine.node_position(idx);
        let expect = parity_inside(&mesh, p);
        if expect != (v < 0.0) {
            wrong += 1;
        }
        inside += usize::from(expect);
        checked += 1;
    }
    assert!(inside > 50, "only {inside} inside samples");
    assert_eq!(
        wrong, 0,
        "{wrong} of {checked} signs disagree with ray parity"
    );

    // The centroid of the volume (divergence theorem) is inside.
    let p = mesh.positions();
    let (mut vol, mut moment) = (0f64, DVec3::ZERO);
    for t in mesh.triangles() {
        let [a, b, c] = t.map(|i| p[i as usize].as_dvec3());
        let v = a.dot(b.cross(c)) / 6.0;
        vol += v;
        moment += (a + b + c) / 4.0 * v;
    }
    assert!(vol > 0.0, "outward-oriented");
    let centroid = (moment / vol).as_vec3();
    assert!(parity_inside(&mesh, centroid));
    assert!(fine.value(centroid) < 0.0);
    // Far points are outside.
    let b = fine.bounds();
    for corner in [
        b.min,
        b.max,
        Vec3::new(b.min.x, b.max.y, b.min.z),
        b.max * 3.0,
    ] {
        assert!(fine.value(corner) > 0.0);
    }
}

#[test]
fn cube_with_a_hole_keeps_sensible_signs() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("open_cube.obj");
    std::fs::write(&path, cube_obj(true)).unwrap();
    let (grid, report, _) = bake_mesh_file(
        &path,
        32,
        &BakeOptions {
            storage: Storage::F32,
            ..BakeOptions::default()
        },
        &|_| {},
    )
    .unwrap();
    assert_eq!(report.boundary_edges, 4, "{report}");
    assert_eq!(report.triangles, 10);
    let f = grid.fine();
    // Inside, away from the missing top face (y = +0.5).
    for p in [
        Vec3::new(0.0, -0.3, 0.0),
        Vec3::ZERO,
        Vec3::new(0.3, -0.2, -0.3),
        Vec3::new(-0.3, 0.1, 0.3),
    ] {
        assert!(f.value(p) < 0.0, "{p}: {}", f.value(p));
    }
    // Outside, on every side, the hole's side included.
    for p in [
        Vec3::new(0.0, -0.8, 0.0),
        Vec3::new(0.8, 0.0, 0.0),
        Vec3::new(0.0, 0.0, -0.8),
        Vec3::new(0.0, 0.9, 0.0),
    ] {
        assert!(f.value(p) > 0.0, "{p}: {}", f.value(p));
    }
    // Beyond the exact band, a lower bound of the distance to the remaining faces.
    let v = f.value(Vec3::new(0.0, -0.3, 0.0));
    assert!(v >= -0.2 - 1e-5 && v < -0.2 + 3.0 * f.voxel(), "{v}");
}

#[test]
fn all_formats_give_the_same_grid() {
    let dir = tempfile::tempdir().unwrap();
    let (p, t) = cube_triangles(false);
    let obj = dir.path().join("cube.obj");
    std::fs::write(&obj, cube_obj(false)).unwrap();
    let mut off = format!("OFF\n# a cube\n{} {} 0\n", p.len(), t.len());
    let mut ply = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        p.len(),
        t.len()
    );
    let mut stl = String::from("solid cube\n");
    for v in &p {
        off += &format!("{} {} {}\n", v.x, v.y, v.z);
        ply += &format!("{} {} {}\n", v.x, v.y, v.z);
    }
    for f in &t {
        off += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
        ply += &format!("3 {} {} {}\n", f[0], f[1], f[2]);
        let [a, b, c] = f.map(|i| p[i as usize]);
        let n = (b - a).cross(c - a).normalize();
        stl += &format!("facet normal {} {} {}\nouter loop\n", n.x, n.y, n.z);
        for v in [a, b, c] {
            stl += &format!("vertex {} {} {}\n", v.x, v.y, v.z);
        }
        stl += "endloop\nendfacet\n";
    }
    stl += "endsolid cube\n";
    let paths = [
        obj,
        dir.path().join("cube.OFF"),
        dir.path().join("cube.ply"),
        dir.path().join("cube.stl"),
    ];
    std::fs::write(&paths[1], off).unwrap();
    std::fs::write(&paths[2], ply).unwrap();
    std::fs::write(&paths[3], stl).unwrap();
    let options = BakeOptions {
        storage: Storage::F32,
        mips: None,
        ..BakeOptions::default()
    };
    let mut reference: Option<Vec<f32>> = None;
    for path in &paths {
        let (grid, report, _) = bake_mesh_file(path, 16, &options, &|_| {}).unwrap();
        assert!(report.is_watertight(), "{}: {report}", path.display());
        let values = grid.fine().values();
        // The centre is inside by half the cube.
        assert!(
            (grid.fine().value(Vec3::ZERO) + 0.5).abs() < 1e-4,
            "{}",
            path.display()
        );
        match &reference {
            None => reference = Some(values),
            Some(r) => {
                for (a, b) in r.iter().zip(&values) {
                    assert!((a - b).abs() < 1e-5, "{}", path.display());
                }
            }
        }
    }
}

#[test]
fn cleaning_skips_and_counts_bad_triangles() {
    let mut p: Vec<Vec3> = cube_triangles(false).0;
    let (_, mut t) = cube_triangles(false);
    p.push(Vec3::new(f32::NAN, 0.0, 0.0));
    t.push([0, 1, 8]); // non-finite vertex
    t.push([0, 0, 1]); // repeated index
    p.extend([
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(3.0, 0.0, 0.0),
        Vec3::new(4.0, 0.0, 0.0),
    ]);
    t.push([9, 10, 11]); // collinear: zero area
    t.swap(0, 1);
    let flipped = t[2];
    t[2] = [flipped[0], flipped[2], flipped[1]]; // inconsistent winding
    let (mesh, report) = Mesh::new(p, t).unwrap();
    assert_eq!(report.skipped_non_finite, 1);
    assert_eq!(report.skipped_degenerate, 2);
    assert_eq!(report.triangles, 12);
    assert!(report.inconsistent_edges > 0, "{report}");
    assert_eq!(mesh.triangles().len(), 12);
}

fn bad_file(name: &str, content: &[u8]) -> GridError {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, content).unwrap();
    Mesh::load(&path).unwrap_err()
}

#[test]
fn bad_meshes_are_errors() {
    assert!(matches!(bad_file("empty.obj", b""), GridError::BadMesh(_)));
    assert!(matches!(
        bad_file("nan.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
        GridError::BadMesh(_)
    ));
    assert!(matches!(
        bad_file("flat.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"),
        GridError::BadMesh(_)
    ));
    assert!(matches!(
        bad_file("range.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
        GridError::BadMesh(_)
    ));
    assert!(matches!(
        bad_file("short.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n"),
        GridError::Corrupt { .. }
    ));
    assert!(matches!(
        bad_file("words.off", b"OFF\n3 1 0\n0 zero 0\n"),
        GridError::Corrupt { .. }
    ));
    assert!(matches!(
        bad_file("noheader.off", b"3 1 0\n"),
        GridError::Corrupt { .. }
    ));
    assert!(matches!(
        bad_file("garbage.stl", b"\x01\x02 this is not an stl"),
        GridError::Corrupt { .. } | GridError::BadMesh(_)
    ));
    assert!(matches!(
        bad_file(
            "garbage.ply",
            b"ply\nformat ascii 1.0\nelement vertex 2\nend_header\n1 2"
        ),
        GridError::Corrupt { .. }
    ));
    assert!(matches!(
        bad_file("cube.xyz", b""),
        GridError::UnknownFormat { .. }
    ));
    assert!(matches!(
        Mesh::load("/nonexistent/bunny.obj").unwrap_err(),
        GridError::Io { .. } | GridError::Corrupt { .. }
    ));
    assert!(Mesh::new(vec![], vec![]).is_err());
}

#[test]
fn huge_resolutions_are_refused_with_the_memory_they_need() {
    let (p, t) = cube_triangles(false);
    let (mesh, _) = Mesh::new(p, t).unwrap();
    let err = bake_mesh(&mesh, 5000, &BakeOptions::default(), &|_| {}).unwrap_err();
    assert!(matches!(err, GridError::TooLarge { .. }), "{err}");
    assert!(err.to_string().contains("GiB"), "{err}");
    let err = bake_mesh(&mesh, 3, &BakeOptions::default(), &|_| {}).unwrap_err();
    assert!(matches!(err, GridError::InvalidParameter(_)), "{err}");
}

/// The cube with the triangles of `faces` (indices into its six faces) reversed.
fn cube_with_reversed_faces(faces: &[usize]) -> Mesh {
    let (p, mut t) = cube_triangles(false);
    for &f in faces {
        for tri in &mut t[2 * f..2 * f + 2] {
            tri.swap(1, 2);
        }
    }
    Mesh::new(p, t).unwrap().0
}

fn bake_centre(mesh: &Mesh) -> f32 {
    let options = BakeOptions {
        storage: Storage::F32,
        mips: None,
        ..BakeOptions::default()
    };
    let (grid, _) = bake_mesh(mesh, 16, &options, &|_| {}).unwrap();
    grid.fine().value(Vec3::ZERO)
}

#[test]
fn inconsistently_wound_cubes_are_turned_outwards_and_reported() {
    // Half the faces reversed: the winding number alone gave the centre +0.5.
    let (p, mut t) = cube_triangles(false);
    for tri in &mut t[..6] {
        tri.swap(1, 2);
    }
    let (mesh, report) = Mesh::new(p, t).unwrap();
    assert!(report.inconsistent_edges > 0, "{report}");
    assert_eq!(report.unorientable_edges, 0, "{report}");
    assert_eq!(report.reoriented_triangles, 6, "{report}");
    assert!(report.is_watertight(), "{report}");
    assert!(
        report.to_string().contains("inconsistently wound edges"),
        "{report}"
    );
    assert!((bake_centre(&mesh) + 0.5).abs() < 1e-4);
    // Every face reversed (consistent, but inside out), and any single face.
    for faces in [vec![0, 1, 2, 3, 4, 5], vec![3], vec![0, 2, 5]] {
        let mesh = cube_with_reversed_faces(&faces);
        assert!((bake_centre(&mesh) + 0.5).abs() < 1e-4, "{faces:?}");
    }
}

#[test]
fn cavities_keep_facing_inwards() {
    // A hollow cube: the outer cube of side 1 and an inner one of side 0.5
    // facing inwards, as a correct mesh of a shell has it.
    let (mut p, mut t) = cube_triangles(false);
    let (inner_p, inner_t) = cube_triangles(false);
    let base = p.len() as u32;
    p.extend(inner_p.iter().map(|v| *v * 0.5));
    t.extend(
        inner_t
            .iter()
            .map(|tri| [tri[0] + base, tri[2] + base, tri[1] + base]),
    );
    let (mesh, report) = Mesh::new(p.clone(), t.clone()).unwrap();
    assert_eq!(report.reoriented_triangles, 0, "{report}");
    let inside_cavity = bake_centre(&mesh);
    assert!(
        inside_cavity > 0.0,
        "the cavity is outside the solid: {inside_cavity}"
    );
    // The same shell with its outer cube inside out is put right.
    for tri in &mut t[..12] {
        tri.swap(1, 2);
    }
    let (mesh, report) = Mesh::new(p, t).unwrap();
    assert_eq!(report.reoriented_triangles, 12, "{report}");
    assert!((bake_centre(&mesh) - inside_cavity).abs() < 1e-5);
}

#[test]
fn one_sided_surfaces_are_reported_or_refused() {
    // A Möbius strip of 8 quads: open, so it is kept, with its seam reported.
    let segments = 8u32;
    let mut p = Vec::new();
    for i in 0..segments {
        let u = i as f32 / segments as f32 * std::f32::consts::TAU;
        let (s, c) = (u * 0.5).sin_cos();
        let centre = Vec3::new(u.cos(), 0.0, u.sin());
        let across = Vec3::new(c * u.cos(), s, c * u.sin()) * 0.3;
        p.push(centre - across);
        p.push(centre + across);
    }
    let mut t = Vec::new();
    for i in 0..segments {
        let (a, b) = (2 * i, 2 * i + 1);
        // The last quad joins the strip to itself with a half turn.
        let (c, d) = if i + 1 < segments {
            (2 * i + 2, 2 * i + 3)
        } else {
            (1, 0)
        };
        t.push([a, c, b]);
        t.push([b, c, d]);
    }
    let (_, report) = Mesh::new(p, t).unwrap();
    assert_eq!(report.unorientable_edges, 1, "{report}");
    assert!(report.boundary_edges > 0, "{report}");
    assert!(!report.is_watertight());

    // The six-vertex projective plane: closed (every edge shared by two of
    // its ten triangles) and one-sided, so it has no inside to give a sign.
    let p: Vec<Vec3> = (0..6)
        .map(|i| {
            let a = i as f32;
            Vec3::new(a.cos(), (1.7 * a).sin(), 0.3 * a - 0.7)
        })
        .collect();
    let t = vec![
        [0, 1, 2],
        [0, 2, 3],
        [0, 3, 4],
        [0, 4, 5],
        [0, 5, 1],
        [1, 2, 4],
        [2, 3, 5],
        [3, 4, 1],
        [4, 5, 2],
        [5, 1, 3],
    ];
    match Mesh::new(p, t) {
        Err(GridError::BadMesh(m)) => {
            assert!(m.contains("cannot be oriented consistently"), "{m}");
            assert!(m.contains("0 open"), "{m}");
        }
        other => panic!("{other:?}"),
    }
}
