//! `.sdfgrid` and `.npy` files: round trips and corrupt input.

use glam::Vec3;
use sdfray_grid::{bake_shape, BakeOptions, Grid, GridError, GridMips, Storage};
use sdfray_shape::{Aabb, Shape};
use std::path::Path;

fn torus_mips(storage: Storage) -> GridMips {
    bake_shape(
        &Shape::torus(0.6, 0.2).unwrap(),
        &Aabb::new(Vec3::new(-1.0, -0.5, -1.0), Vec3::new(1.0, 0.5, 1.0)),
        40,
        &BakeOptions {
            storage,
            ..BakeOptions::default()
        },
    )
    .unwrap()
}

#[test]
fn sdfgrid_round_trips_every_storage_and_level() {
    let dir = tempfile::tempdir().unwrap();
    for storage in Storage::ALL {
        let mips = torus_mips(storage);
        let path = dir.path().join(format!("torus_{storage}.sdfgrid"));
        mips.write(&path).unwrap();
        let back = GridMips::read(&path).unwrap();
        assert_eq!(back, mips, "{storage}");
        assert!(back.level_count() > 2);
        // No temporary files left behind.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert!(
            names
                .iter()
                .all(|n| n.to_string_lossy().ends_with(".sdfgrid")),
            "{names:?}"
        );
    }
}

#[test]
fn sdfgrid_bytes_are_the_file_and_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let mips = torus_mips(Storage::U16);
    let path = dir.path().join("t.sdfgrid");
    mips.write(&path).unwrap();
    let bytes = mips.to_bytes();
    assert_eq!(bytes, std::fs::read(&path).unwrap());
    assert_eq!(GridMips::from_bytes(&bytes, "bytes").unwrap(), mips);
    // Cut short: an error naming the label, no panic.
    let err = GridMips::from_bytes(&bytes[..bytes.len() - 1], "cut.sdfgrid").unwrap_err();
    assert!(err.to_string().contains("cut.sdfgrid"), "{err}");
}

/// A grid inside a larger graph travels as shape bytes and reads back to a
/// shape with the same value, bit for bit, at random points.
#[test]
fn shapes_holding_grids_turn_into_bytes_and_back() {
    use sdfray_shape::wire;
    use std::sync::Arc;
    let grid = Shape::grid(Arc::new(torus_mips(Storage::U8)));
    let ball = Shape::sphere(0.3)
        .unwrap()
        .translate(Vec3::new(0.0, 0.6, 0.0))
        .unwrap();
    let shape = grid
        .union(&ball)
        .intersection(&grid.translate(Vec3::new(0.1, 0.0, 0.0)).unwrap(), 0.0)
        .unwrap();
    let bytes = wire::encode(&shape).unwrap();
    // The grid, used twice, is written once.
    let one = torus_mips(Storage::U8).to_bytes().len();
    assert!(bytes.len() < one * 2, "{} bytes", bytes.len());
    let read = |b: &[u8]| -> Result<Arc<dyn sdfray_shape::GridField>, String> {
        GridMips::from_bytes(b, "grid")
            .map(|g| Arc::new(g) as Arc<dyn sdfray_shape::GridField>)
            .map_err(|e| e.to_string())
    };
    let back = wire::decode_all_with(&bytes, &read).unwrap().remove(0);
    let mut eval = sdfray_eval::GradientEvaluator::new(&sdfray_tape::Tape::new(&shape).unwrap());
    let mut eval_back =
        sdfray_eval::GradientEvaluator::new(&sdfray_tape::Tape::new(&back).unwrap());
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 40) as f32 / (1u64 << 24) as f32) * 2.4 - 1.2
    };
    for _ in 0..2000 {
        let p = Vec3::new(rnd(), rnd(), rnd());
        let ((v, g), (w, h)) = (eval.eval(p), eval_back.eval(p));
        assert_eq!(v.to_bits(), w.to_bits(), "{p}");
        assert_eq!(
            g.to_array().map(f32::to_bits),
            h.to_array().map(f32::to_bits),
            "{p}"
        );
    }
    // Without a grid reader the bytes are refused with a message, not misread.
    let err = wire::decode_all(&bytes).unwrap_err();
    assert!(err.to_string().contains("grid"), "{err}");
}

#[test]
fn npy_round_trips_and_is_indexed_x_y_z() {
    let dir = tempfile::tempdir().unwrap();
    let grid = Grid::from_fn(
        Vec3::new(-1.0, 0.0, 2.0),
        0.25,
        [5, 4, 3],
        Storage::F32,
        f32::INFINITY,
        |p| p.x * 100.0 + p.y * 10.0 + p.z,
    )
    .unwrap();
    let path = dir.path().join("g.npy");
    grid.write_npy(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!((10 + header_len) % 64, 0);
    let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
    assert!(header.contains("'shape': (5, 4, 3)"), "{header}");
    // C order: the last index (z) varies fastest.
    let first = f32::from_le_bytes(bytes[10 + header_len..14 + header_len].try_into().unwrap());
    let second = f32::from_le_bytes(bytes[14 + header_len..18 + header_len].try_into().unwrap());
    assert_eq!(first, grid.node([0, 0, 0]));
    assert_eq!(second, grid.node([0, 0, 1]));
    let back = Grid::read_npy(
        &path,
        grid.origin(),
        grid.voxel(),
        Storage::F32,
        f32::INFINITY,
    )
    .unwrap();
    assert_eq!(back.values(), grid.values());
}

fn corrupt_read(path: &Path, bytes: &[u8]) -> GridError {
    std::fs::write(path, bytes).unwrap();
    GridMips::read(path).unwrap_err()
}

#[test]
fn corrupt_sdfgrid_files_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let good_path = dir.path().join("good.sdfgrid");
    torus_mips(Storage::F16).write(&good_path).unwrap();
    let good = std::fs::read(&good_path).unwrap();
    let bad = dir.path().join("bad.sdfgrid");
    let with = |at: usize, patch: &[u8]| {
        let mut b = good.clone();
        b[at..at + patch.len()].copy_from_slice(patch);
        b
    };
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty", vec![]),
        ("short", good[..40].to_vec()),
        ("magic", with(0, b"SDFGRIX\0")),
        ("version", with(8, &9u32.to_le_bytes())),
        ("storage", with(12, &7u32.to_le_bytes())),
        ("clamp", with(16, &(-1.0f32).to_le_bytes())),
        ("levels", with(20, &0u32.to_le_bytes())),
        ("too many levels", with(20, &99u32.to_le_bytes())),
        ("dims", with(24, &0u32.to_le_bytes())),
        ("huge dims", with(24, &u32::MAX.to_le_bytes())),
        (
            "huge level dims",
            with(
                64,
                &[
                    u32::MAX.to_le_bytes(),
                    u32::MAX.to_le_bytes(),
                    u32::MAX.to_le_bytes(),
                ]
                .concat(),
            ),
        ),
        ("nan box", with(36, &f32::NAN.to_le_bytes())),
        ("empty box", with(48, &(-5.0f32).to_le_bytes())),
        ("level voxel", with(64 + 12, &0.0f32.to_le_bytes())),
        ("level bytes", with(64 + 16, &3u64.to_le_bytes())),
        ("truncated data", good[..good.len() - 1].to_vec()),
        ("trailing data", [good.clone(), vec![0]].concat()),
    ];
    for (what, bytes) in cases {
        let e = corrupt_read(&bad, &bytes);
        assert!(matches!(e, GridError::Corrupt { .. }), "{what}: {e}");
        assert!(
            e.to_string().contains("bad.sdfgrid"),
            "{what}: the error names the file: {e}"
        );
    }
    // A NaN value in the data.
    let mut b = good.clone();
    let levels = u32::from_le_bytes(good[20..24].try_into().unwrap()) as usize;
    let data = 64 + 24 * levels;
    b[data..data + 2].copy_from_slice(&half::f16::NAN.to_le_bytes());
    assert!(matches!(corrupt_read(&bad, &b), GridError::Corrupt { .. }));
    // Missing file.
    assert!(matches!(
        GridMips::read(dir.path().join("none.sdfgrid")).unwrap_err(),
        GridError::Io { .. }
    ));
}

#[test]
fn corrupt_npy_files_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.npy");
    let read = |bytes: &[u8]| {
        std::fs::write(&path, bytes).unwrap();
        Grid::read_npy(&path, Vec3::ZERO, 1.0, Storage::F32, f32::INFINITY).unwrap_err()
    };
    let header = |dict: &str| {
        let mut h = b"\x93NUMPY\x01\x00".to_vec();
        h.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        h.extend_from_slice(dict.as_bytes());
        h
    };
    assert!(matches!(read(b"not npy"), GridError::Corrupt { .. }));
    assert!(matches!(
        read(&header(
            "{'descr': '<i4', 'fortran_order': False, 'shape': (2, 2, 2), }"
        )),
        GridError::Corrupt { .. }
    ));
    assert!(matches!(
        read(&header(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }"
        )),
        GridError::Corrupt { .. }
    ));
    assert!(matches!(
        read(&header(
            "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2), }"
        )),
        GridError::Corrupt { .. }
    ));
    let mut nan = header("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2), }");
    for i in 0..8 {
        nan.extend_from_slice(&(if i == 3 { f32::NAN } else { 1.0 }).to_le_bytes());
    }
    assert!(matches!(read(&nan), GridError::Corrupt { .. }));
}

#[test]
fn a_write_into_a_missing_directory_is_an_error() {
    let mips = torus_mips(Storage::U8);
    let e = mips.write("/nonexistent/dir/grid.sdfgrid").unwrap_err();
    assert!(matches!(e, GridError::Io { .. }), "{e}");
}

/// FIFOs given as a grid, `.npy` or mesh path are refused before they are
/// opened (opening one waits for a writer).
#[cfg(unix)]
#[test]
fn fifos_are_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let names = ["g.sdfgrid", "g.npy", "m.obj", "m.stl", "m.ply", "m.off"];
    for name in names {
        let made = std::process::Command::new("mkfifo")
            .arg(dir.path().join(name))
            .status()
            .unwrap();
        assert!(made.success());
    }
    let root = dir.path().to_path_buf();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut errors = vec![
            GridMips::read(root.join("g.sdfgrid")).unwrap_err(),
            Grid::read_npy(root.join("g.npy"), Vec3::ZERO, 1.0, Storage::F32, 0.0).unwrap_err(),
        ];
        for mesh in &names[2..] {
            errors.push(sdfray_grid::Mesh::load(root.join(mesh)).unwrap_err());
        }
        tx.send(errors).unwrap();
    });
    let errors = rx
        .recv_timeout(std::time::Duration::from_secs(20))
        .expect("reading a FIFO blocked");
    assert_eq!(errors.len(), names.len());
    for (e, name) in errors.iter().zip(names) {
        assert!(matches!(e, GridError::Io { .. }), "{e:?}");
        let text = e.to_string();
        assert!(text.contains(name), "{text}");
        assert!(
            text.contains("a FIFO (named pipe), not a regular file"),
            "{text}"
        );
    }
}
