//! Every conformance shape (those of sdfray-eval's conformance tests, every
//! node kind and opcode) and every scene of `scenes/suite`, meshed by
//! marching cubes and dual contouring at a modest resolution: closed,
//! edge-manifold and consistently oriented, facing outwards, every vertex
//! one closed fan of triangles. Shapes whose
//! field is not finite somewhere are refused by the mesher, and left out.

#[path = "../../sdfray-eval/tests/common/mod.rs"]
mod common;

use glam::Vec3;
use sdfray_mesh::{default_region, mesh_shape, Algorithm, MeshError, MeshOptions, Topology};
use sdfray_shape::{Aabb, Shape};
use std::path::Path;

const RESOLUTION: u32 = 40;

/// The region of a bounded shape, or a fixed box around the origin for an
/// unbounded one (a plane, a gyroid).
fn region(shape: &Shape) -> Aabb {
    match default_region(shape, RESOLUTION) {
        Ok(r) => r,
        Err(MeshError::Unbounded { .. }) => Aabb::centered(Vec3::splat(2.0)),
        Err(e) => panic!("{e}"),
    }
}

/// The shapes: conformance shapes and suite scenes, by name.
fn shapes() -> Vec<(String, Shape)> {
    let mut out: Vec<(String, Shape)> = common::all_shapes()
        .into_iter()
        .map(|(name, s)| (name.to_string(), s))
        .collect();
    let suite = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/suite");
    let mut files: Vec<_> = std::fs::read_dir(&suite)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("toml" | "json")
            )
        })
        .collect();
    files.sort();
    assert!(files.len() >= 6, "{files:?}");
    for path in files {
        let scene = sdfray_scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        out.push((name, scene.shape));
    }
    out
}

/// Meshes every shape by `algorithm`; the topology of each that has triangles.
fn sweep(algorithm: Algorithm) -> Vec<(String, Topology, f64)> {
    let options = MeshOptions {
        algorithm,
        ..MeshOptions::default()
    };
    let mut out = Vec::new();
    for (name, shape) in shapes() {
        let m = match mesh_shape(&shape, &region(&shape), RESOLUTION, &options) {
            Ok(m) => m,
            // Fields that are NaN somewhere (the square root of a negative
            // field) are refused with the place, as they should be.
            Err(e @ MeshError::NotFinite { .. }) => {
                eprintln!("{name}: left out: {e}");
                continue;
            }
            Err(e) => panic!("{name}: {e}"),
        };
        assert!(!m.is_empty(), "{name}: no triangles");
        let fans = m.vertex_fans();
        assert_eq!(fans.non_manifold_vertices, 0, "{name}: {fans:?}");
        assert_eq!(fans.unused_vertices, 0, "{name}: {fans:?}");
        out.push((name, m.topology(), m.signed_volume()));
    }
    eprintln!("{} shapes meshed by {}", out.len(), algorithm.name());
    assert!(out.len() > 30, "{} shapes", out.len());
    out
}

#[test]
fn marching_cubes_is_watertight_on_every_conformance_shape_and_suite_scene() {
    for (name, topology, volume) in sweep(Algorithm::MarchingCubes) {
        assert!(topology.is_watertight(), "{name}: {topology:?}");
        assert!(volume > 0.0, "{name}: faces inwards ({volume})");
    }
}

#[test]
fn marching_tetrahedra_is_watertight_on_every_conformance_shape_and_suite_scene() {
    for (name, topology, volume) in sweep(Algorithm::MarchingTetrahedra) {
        assert!(topology.is_watertight(), "{name}: {topology:?}");
        assert!(volume > 0.0, "{name}: faces inwards ({volume})");
    }
}

#[test]
fn dual_contouring_is_watertight_on_every_conformance_shape_and_suite_scene() {
    for (name, topology, volume) in sweep(Algorithm::DualContouring) {
        assert!(topology.is_watertight(), "{name}: {topology:?}");
        assert!(volume > 0.0, "{name}: faces inwards ({volume})");
    }
}
