//! Every writer's file read back by an independent reader (sdfray-grid's
//! mesh loader, over tobj, stl_io and ply-rs-bw): the same vertices, the
//! same triangles in the same order and orientation; and the refusals.

use glam::Vec3;
use sdfray_grid::Mesh;
use sdfray_mesh::{default_region, mesh_shape, MeshError, MeshFormat, MeshOptions, TriMesh};
use sdfray_shape::Shape;

/// A torus, off the grid's symmetry (no node exactly on the surface, so no
/// zero-area triangle that a reader would drop).
fn torus() -> TriMesh {
    let shape = Shape::torus(0.8, 0.3)
        .unwrap()
        .rotate(Vec3::new(1.0, 0.3, 0.0), 25.0)
        .unwrap()
        .translate(Vec3::new(0.011, 0.017, -0.005))
        .unwrap();
    let region = default_region(&shape, 24).unwrap();
    let mesh = mesh_shape(&shape, &region, 24, &MeshOptions::default()).unwrap();
    assert!(mesh.is_watertight());
    mesh
}

/// The triangles as corner positions, as read and as written.
fn corners(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<[[u32; 3]; 3]> {
    triangles
        .iter()
        .map(|t| t.map(|i| positions[i as usize].to_array().map(f32::to_bits)))
        .collect()
}

#[test]
fn every_format_reads_back_the_same_mesh() {
    let mesh = torus();
    let dir = tempfile::tempdir().unwrap();
    // glTF and 3MF are read back by trimesh in the Python tests.
    for format in &MeshFormat::ALL[..4] {
        let format = *format;
        let path = dir
            .path()
            .join(format!("torus-{format:?}.{}", format.extension()));
        mesh.save_as(&path, format).unwrap();
        let (read, report) = Mesh::load(&path).unwrap();
        assert!(report.is_watertight(), "{format:?}: {report}");
        assert_eq!(report.reoriented_triangles, 0, "{format:?}: {report}");
        assert_eq!(
            report.triangles,
            mesh.triangles.len(),
            "{format:?}: {report}"
        );
        assert_eq!(read.positions().len(), mesh.vertices.len(), "{format:?}");
        // Positions bit for bit, triangles corner by corner (the STL and OBJ
        // readers number the vertices their own way).
        assert!(
            corners(read.positions(), read.triangles()) == corners(&mesh.vertices, &mesh.triangles),
            "{format:?}: the triangles read differ"
        );
        if format == MeshFormat::Ply {
            assert!(
                read.positions() == &mesh.vertices[..],
                "PLY: positions differ"
            );
            assert!(
                read.triangles() == &mesh.triangles[..],
                "PLY: triangles differ"
            );
        }
    }
}

#[test]
fn binary_stl_has_its_exact_size_and_outward_normals() {
    let mesh = torus();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("torus.stl");
    mesh.save(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes.len(), 84 + 50 * mesh.triangles.len());
    let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap());
    assert_eq!(count as usize, mesh.triangles.len());
    let f = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
    let record = 84;
    let normal = Vec3::new(f(record), f(record + 4), f(record + 8));
    assert!((normal.length() - 1.0).abs() < 1e-5);
    assert_eq!(normal, mesh.normal(mesh.triangles[0]));
}

#[test]
fn extensions_choose_the_format_and_unknown_ones_write_nothing() {
    use std::path::Path;
    assert_eq!(
        MeshFormat::from_path(Path::new("a.STL")).unwrap(),
        MeshFormat::StlBinary
    );
    assert_eq!(
        MeshFormat::from_path(Path::new("a.obj")).unwrap(),
        MeshFormat::Obj
    );
    assert_eq!(
        MeshFormat::from_path(Path::new("a.Ply")).unwrap(),
        MeshFormat::Ply
    );
    let dir = tempfile::tempdir().unwrap();
    let mesh = torus();
    for name in ["part.off", "part", "part.stl.tmp"] {
        let path = dir.path().join(name);
        let e = mesh.save(&path).unwrap_err();
        assert!(matches!(e, MeshError::UnknownFormat { .. }), "{e}");
        assert!(
            e.to_string().contains(".stl, .obj, .ply, .glb or .3mf"),
            "{e}"
        );
        assert!(!path.exists());
    }
    // A missing folder: an error naming the file, and nothing left behind.
    let path = dir.path().join("no-such-folder/part.stl");
    let e = mesh.save(&path).unwrap_err();
    assert!(e.to_string().contains("part.stl"), "{e}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn glb_files_have_their_chunks_and_32_bit_indices_past_65535_vertices() {
    let dir = tempfile::tempdir().unwrap();
    let small = torus();
    let shape = Shape::sphere(1.0).unwrap();
    let region = default_region(&shape, 128).unwrap();
    let large = mesh_shape(&shape, &region, 128, &MeshOptions::default()).unwrap();
    assert!(large.vertices.len() > 65_535);
    for (mesh, index_size, component) in [(&small, 2, "5123"), (&large, 4, "5125")] {
        let path = dir.path().join("m.glb");
        mesh.save(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        assert_eq!(&bytes[..4], b"glTF");
        assert_eq!(word(4), 2);
        assert_eq!(word(8), bytes.len());
        let json_len = word(12);
        assert_eq!(&bytes[16..20], b"JSON");
        let json = std::str::from_utf8(&bytes[20..20 + json_len]).unwrap();
        assert!(
            json.contains(&format!("\"componentType\":{component}")),
            "{json}"
        );
        let bin = 20 + json_len;
        assert_eq!(&bytes[bin + 4..bin + 8], b"BIN\0");
        let want = mesh.vertices.len() * 12 + mesh.triangles.len() * 3 * index_size;
        assert_eq!(word(bin), want.div_ceil(4) * 4);
        // The last triangle's indices, at the end of the buffer.
        let last = bin + 8 + want - 3 * index_size;
        let index = |k: usize| {
            let at = last + k * index_size;
            if index_size == 2 {
                u32::from(u16::from_le_bytes([bytes[at], bytes[at + 1]]))
            } else {
                word(at) as u32
            }
        };
        assert_eq!(
            [index(0), index(1), index(2)],
            *mesh.triangles.last().unwrap()
        );
    }
}
