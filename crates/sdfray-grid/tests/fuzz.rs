//! Structured fuzzing of the file readers, bounded so that it runs with the
//! tests (48 cases per generator from a fixed seed; `scripts/fuzz.sh` runs
//! many more from random seeds). Generators build valid meshes (boxes,
//! tetrahedra, star-shaped octahedra, tori, open sheets; with polygons,
//! degenerate triangles, duplicate vertices, reversed faces, comments and
//! CRLF line ends) in every format (OBJ, OFF, PLY ascii and binary, STL ascii
//! and binary), lace them with hostile values (lying counts, bad indices,
//! NaN, inf and 1e38 coordinates, unknown PLY properties and list types) and
//! mutate the bytes (truncation, flipped bytes, a wrong magic); and they
//! write `.sdfgrid` and `.npy` files and mutate their headers and bodies.
//! Whatever they make must load or give a clean error, never a panic, a
//! hang or an allocation the file's size does not justify; what loads is
//! baked or sampled and traced, every value must be finite, and untouched
//! closed meshes must be negative inside and positive outside.

use glam::Vec3;
use proptest::prelude::*;
use sdfray_grid::{
    bake_mesh, trace_grid, BakeOptions, Grid, GridError, GridMips, Mesh, MipOptions, Storage,
};
use sdfray_trace::Settings;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

/// 48 cases from a fixed seed in the test suite (the same cases on every
/// run); `PROPTEST_CASES` asks for more, from a random seed
/// (`scripts/fuzz.sh`), and `PROPTEST_RNG_SEED` repeats a run.
fn config() -> ProptestConfig {
    let cases: Option<u32> = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok());
    let seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .map(proptest::test_runner::RngSeed::Fixed);
    ProptestConfig {
        cases: cases.unwrap_or(48),
        rng_seed: seed.unwrap_or(if cases.is_some() {
            proptest::test_runner::RngSeed::Random
        } else {
            proptest::test_runner::RngSeed::Fixed(0x5df_9a1d)
        }),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// A fresh path in the temporary folder, removed when dropped.
struct TempPath(PathBuf);

impl TempPath {
    fn new(ext: &str) -> TempPath {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        TempPath(std::env::temp_dir().join(format!("sdfray-fuzz-{}-{n}.{ext}", std::process::id())))
    }

    fn with(ext: &str, bytes: &[u8]) -> TempPath {
        let p = TempPath::new(ext);
        std::fs::write(&p.0, bytes).unwrap();
        p
    }
}

impl Drop for TempPath {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

// ---------------------------------------------------------------------------
// Meshes

/// A polygon mesh as a generator knows it.
#[derive(Debug, Clone)]
struct Poly {
    positions: Vec<Vec3>,
    faces: Vec<Vec<u32>>,
    /// A point well inside, when the mesh is closed and its faces agree.
    inside: Option<Vec3>,
}

fn cuboid(centre: Vec3, half: Vec3, quads: bool) -> Poly {
    let positions = (0..8)
        .map(|i| {
            let s = Vec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { -1.0 } else { 1.0 },
            );
            centre + half * s
        })
        .collect();
    // Outward quads.
    let q: [[u32; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let faces = if quads {
        q.iter().map(|f| f.to_vec()).collect()
    } else {
        q.iter()
            .flat_map(|f| [vec![f[0], f[1], f[2]], vec![f[0], f[2], f[3]]])
            .collect()
    };
    Poly {
        positions,
        faces,
        inside: Some(centre),
    }
}

fn tetrahedron(scale: f32) -> Poly {
    let positions = vec![
        Vec3::new(1.0, 1.0, 1.0) * scale,
        Vec3::new(1.0, -1.0, -1.0) * scale,
        Vec3::new(-1.0, 1.0, -1.0) * scale,
        Vec3::new(-1.0, -1.0, 1.0) * scale,
    ];
    let faces = vec![vec![0, 1, 2], vec![0, 3, 1], vec![0, 2, 3], vec![1, 3, 2]];
    Poly {
        positions,
        faces,
        inside: Some(Vec3::ZERO),
    }
}

/// An octahedron with each vertex at its own distance: star-shaped around
/// the origin, so closed and simple.
fn star(radii: [f32; 6]) -> Poly {
    let axes = [
        Vec3::X,
        Vec3::NEG_X,
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::Z,
        Vec3::NEG_Z,
    ];
    let positions = axes.iter().zip(radii).map(|(a, r)| *a * r).collect();
    let mut faces = Vec::new();
    for x in [0u32, 1] {
        for y in [2u32, 3] {
            for z in [4u32, 5] {
                // Outward when the signs of x, y, z multiply to +1.
                let positive = (x == 0) ^ (y == 2) ^ (z == 4);
                faces.push(if positive {
                    vec![x, z, y]
                } else {
                    vec![x, y, z]
                });
            }
        }
    }
    let mut p = Poly {
        positions,
        faces,
        inside: Some(Vec3::ZERO),
    };
    // Make sure of the winding by the signed volume.
    let volume: f32 = p
        .faces
        .iter()
        .map(|f| {
            let [a, b, c] = [0, 1, 2].map(|k| p.positions[f[k] as usize]);
            a.dot(b.cross(c))
        })
        .sum();
    if volume < 0.0 {
        for f in &mut p.faces {
            f.reverse();
        }
    }
    p
}

fn torus(segments: u32, sides: u32) -> Poly {
    let m = Mesh::torus(1.0, 0.4, segments, sides);
    Poly {
        positions: m.positions().to_vec(),
        faces: m.triangles().iter().map(|t| t.to_vec()).collect(),
        inside: Some(Vec3::new(1.0, 0.0, 0.0)),
    }
}

/// An open, wavy sheet of `n × n` quads.
fn sheet(n: u32, wave: f32) -> Poly {
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (i as f32 / n as f32, j as f32 / n as f32);
            positions.push(Vec3::new(x, wave * (x * 6.0).sin() * z, z));
        }
    }
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let mut faces = Vec::new();
    for j in 0..n {
        for i in 0..n {
            faces.push(vec![at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    Poly {
        positions,
        faces,
        inside: None,
    }
}

fn base_mesh() -> impl Strategy<Value = Poly> {
    prop_oneof![
        (
            (-2.0f32..2.0, -2.0f32..2.0, -2.0f32..2.0),
            (0.4f32..1.0, 0.4f32..1.0, 0.4f32..1.0),
            any::<bool>()
        )
            .prop_map(|(c, h, quads)| cuboid(c.into(), h.into(), quads)),
        (0.2f32..5.0).prop_map(tetrahedron),
        proptest::array::uniform6(0.8f32..1.2).prop_map(star),
        (12u32..20, 8u32..12).prop_map(|(a, b)| torus(a, b)),
        (1u32..5, 0.0f32..0.3).prop_map(|(n, w)| sheet(n, w)),
    ]
}

/// Changes that keep a mesh valid (and its inside inside).
#[derive(Debug, Clone)]
struct Benign {
    reversed: bool,
    /// Unused copies of vertices appended.
    duplicates: usize,
    /// Extra triangles with a repeated index or a repeated position.
    degenerate: usize,
    subdivided: bool,
}

fn benign() -> impl Strategy<Value = Benign> {
    (
        any::<bool>(),
        0usize..3,
        0usize..3,
        proptest::bool::weighted(0.2),
    )
        .prop_map(|(reversed, duplicates, degenerate, subdivided)| Benign {
            reversed,
            duplicates,
            degenerate,
            subdivided,
        })
}

fn apply_benign(mut p: Poly, b: &Benign) -> Poly {
    if b.subdivided && p.faces.iter().all(|f| f.len() == 3) {
        let triangles = p.faces.iter().map(|f| [f[0], f[1], f[2]]).collect();
        if let Ok((m, _)) = Mesh::new(p.positions.clone(), triangles) {
            let m = m.subdivided();
            p.positions = m.positions().to_vec();
            p.faces = m.triangles().iter().map(|t| t.to_vec()).collect();
        }
    }
    if b.reversed {
        for f in &mut p.faces {
            f.reverse();
        }
    }
    for k in 0..b.duplicates {
        let v = p.positions[k % p.positions.len()];
        p.positions.push(v);
    }
    for k in 0..b.degenerate {
        let f = p.faces[k % p.faces.len()].clone();
        if k % 2 == 0 {
            p.faces.push(vec![f[0], f[0], f[1]]);
        } else {
            // A zero-area triangle: a copy of its first vertex as its third.
            let copy = p.positions[f[0] as usize];
            p.positions.push(copy);
            p.faces.push(vec![f[0], f[1], p.positions.len() as u32 - 1]);
        }
    }
    p
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Obj,
    Off,
    PlyAscii,
    PlyBinary,
    StlAscii,
    StlBinary,
}

impl Format {
    fn ext(self) -> &'static str {
        match self {
            Format::Obj => "obj",
            Format::Off => "off",
            Format::PlyAscii | Format::PlyBinary => "ply",
            Format::StlAscii | Format::StlBinary => "stl",
        }
    }
}

fn format() -> impl Strategy<Value = Format> {
    proptest::sample::select(vec![
        Format::Obj,
        Format::Off,
        Format::PlyAscii,
        Format::PlyBinary,
        Format::StlAscii,
        Format::StlBinary,
    ])
}

/// Hostile values written into an otherwise valid file.
#[derive(Debug, Clone)]
enum Hostile {
    None,
    /// The vertex (or triangle) count in the header: replaced by this text.
    VertexCount(String),
    FaceCount(String),
    /// A face index replaced by this text (face and slot as fractions).
    Index(f32, f32, String),
    /// A coordinate replaced.
    Coordinate(f32, usize, String),
    /// OBJ: a texture coordinate and normal per corner, one of them bad.
    ObjCorner(String),
    /// OBJ: faces by negative (relative) indices.
    ObjRelative,
    /// PLY: an extra property or list type.
    PlyProperty(&'static str),
    /// PLY: the face list with these count and index types.
    PlyListTypes(&'static str, &'static str),
    /// A line of junk (with a secret-looking token) after the header.
    JunkLine,
}

impl Hostile {
    /// Whether the file is still valid and shaped as it was.
    fn keeps_shape(&self) -> bool {
        matches!(self, Hostile::None | Hostile::ObjRelative)
    }
}

fn count_text() -> impl Strategy<Value = String> {
    proptest::sample::select(vec![
        "0",
        "1",
        "2",
        "-1",
        "+1",
        "-3",
        "4000000000",
        "4294967295",
        "4294967296",
        "18446744073709551615",
        "99999999999999999999999",
        "1e9",
        "x",
    ])
    .prop_map(|s| s.to_string())
}

fn index_text() -> impl Strategy<Value = String> {
    proptest::sample::select(vec![
        "-1",
        "-2",
        "-100",
        "0",
        "8",
        "99",
        "4000000000",
        "4294967295",
        "4294967296",
        "-4294967296",
        "9223372036854775807",
        "-9223372036854775808",
        "99999999999999999999",
        "1.5",
        "nan",
        "",
    ])
    .prop_map(|s| s.to_string())
}

fn coordinate_text() -> impl Strategy<Value = String> {
    proptest::sample::select(vec![
        "nan", "NaN", "inf", "-inf", "1e38", "-1e38", "3e38", "1e39", "1e-45", "-0", "0x10", "",
    ])
    .prop_map(|s| s.to_string())
}

fn hostile() -> impl Strategy<Value = Hostile> {
    prop_oneof![
        6 => Just(Hostile::None),
        2 => count_text().prop_map(Hostile::VertexCount),
        2 => count_text().prop_map(Hostile::FaceCount),
        3 => (0.0f32..1.0, 0.0f32..1.0, index_text()).prop_map(|(f, s, t)| Hostile::Index(f, s, t)),
        3 => (0.0f32..1.0, 0usize..3, coordinate_text())
            .prop_map(|(v, c, t)| Hostile::Coordinate(v, c, t)),
        2 => index_text().prop_map(Hostile::ObjCorner),
        2 => Just(Hostile::ObjRelative),
        2 => proptest::sample::select(vec![
            "property float nx",
            "property uchar red",
            "property double w",
            "property list uchar int extra",
            "property list uint float extra",
            "property int128 x",
            "property float x",
        ])
        .prop_map(Hostile::PlyProperty),
        2 => (
            proptest::sample::select(vec!["uchar", "char", "ushort", "int", "uint", "float", "double", "int8", "uint32"]),
            proptest::sample::select(vec!["int", "uint", "short", "ushort", "uchar", "char", "float", "double", "int32"]),
        )
            .prop_map(|(a, b)| Hostile::PlyListTypes(a, b)),
        1 => Just(Hostile::JunkLine),
    ]
}

/// Byte-level damage after writing.
#[derive(Debug, Clone)]
enum Damage {
    None,
    Empty,
    Truncate(f32),
    Flip(f32, u8),
    WrongMagic,
    Append(Vec<u8>),
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        8 => Just(Damage::None),
        1 => Just(Damage::Empty),
        3 => (0.0f32..1.0).prop_map(Damage::Truncate),
        3 => (0.0f32..1.0, any::<u8>()).prop_map(|(a, b)| Damage::Flip(a, b)),
        1 => Just(Damage::WrongMagic),
        1 => proptest::collection::vec(any::<u8>(), 1..64).prop_map(Damage::Append),
    ]
}

const SECRET: &str = "ghp_abcdefghijklmnopqrstuvwxyzABCDEFGHIJ";

fn triangles_of(p: &Poly) -> Vec<[u32; 3]> {
    let mut out = Vec::new();
    for f in &p.faces {
        for k in 1..f.len() - 1 {
            out.push([f[0], f[k], f[k + 1]]);
        }
    }
    out
}

/// Writes `p` in `format` with the hostile value (where the format has a
/// place for it).
fn write_mesh(p: &Poly, format: Format, hostile: &Hostile, crlf: bool, comments: bool) -> Vec<u8> {
    let nv = p.positions.len();
    let coord = |v: usize, c: usize| -> String {
        match hostile {
            Hostile::Coordinate(fv, fc, t)
                if ((fv * nv as f32) as usize).min(nv - 1) == v && *fc == c =>
            {
                t.clone()
            }
            _ => format!("{}", p.positions[v][c]),
        }
    };
    let index_at = |faces: usize| match hostile {
        Hostile::Index(f, s, t) => {
            Some((((f * faces as f32) as usize).min(faces - 1), *s, t.clone()))
        }
        _ => None,
    };
    let mut text = String::new();
    let line = |s: &str, text: &mut String| {
        text.push_str(s);
        text.push_str(if crlf { "\r\n" } else { "\n" });
    };
    match format {
        Format::Obj => {
            if comments {
                line("# a generated mesh", &mut text);
            }
            if let Hostile::VertexCount(t) | Hostile::FaceCount(t) = hostile {
                line(&format!("o {t}"), &mut text);
            }
            for v in 0..nv {
                line(
                    &format!("v {} {} {}", coord(v, 0), coord(v, 1), coord(v, 2)),
                    &mut text,
                );
            }
            let corners = matches!(hostile, Hostile::ObjCorner(_));
            if corners {
                line("vt 0 0", &mut text);
                line("vt 1 0", &mut text);
                line("vn 0 0 1", &mut text);
            }
            if let Hostile::JunkLine = hostile {
                line(&format!("{SECRET} 1 2"), &mut text);
            }
            let bad = index_at(p.faces.len());
            for (i, f) in p.faces.iter().enumerate() {
                let mut s = "f".to_string();
                for (k, &v) in f.iter().enumerate() {
                    let mut item = if let Hostile::ObjRelative = hostile {
                        format!("{}", v as i64 - nv as i64)
                    } else {
                        format!("{}", v + 1)
                    };
                    if let Some((bi, bs, t)) = &bad {
                        if *bi == i && ((bs * f.len() as f32) as usize).min(f.len() - 1) == k {
                            item = t.clone();
                        }
                    }
                    if let Hostile::ObjCorner(t) = hostile {
                        item = if i == 0 && k == 0 {
                            format!("{item}/{t}/1")
                        } else {
                            format!("{item}/{}/1", k % 2 + 1)
                        };
                    }
                    s += " ";
                    s += &item;
                }
                line(&s, &mut text);
            }
            text.into_bytes()
        }
        Format::Off => {
            line("OFF", &mut text);
            if comments {
                line("# a generated mesh", &mut text);
            }
            let nvt = match hostile {
                Hostile::VertexCount(t) => t.clone(),
                _ => nv.to_string(),
            };
            let nft = match hostile {
                Hostile::FaceCount(t) => t.clone(),
                _ => p.faces.len().to_string(),
            };
            line(&format!("{nvt} {nft} 0"), &mut text);
            if let Hostile::JunkLine = hostile {
                line(&format!("1 2 {SECRET}"), &mut text);
            }
            for v in 0..nv {
                line(
                    &format!("{} {} {}", coord(v, 0), coord(v, 1), coord(v, 2)),
                    &mut text,
                );
            }
            let bad = index_at(p.faces.len());
            for (i, f) in p.faces.iter().enumerate() {
                let mut items: Vec<String> = f.iter().map(u32::to_string).collect();
                if let Some((bi, bs, t)) = &bad {
                    if *bi == i {
                        let k = ((bs * f.len() as f32) as usize).min(f.len() - 1);
                        items[k] = t.clone();
                    }
                }
                line(&format!("{} {}", f.len(), items.join(" ")), &mut text);
            }
            text.into_bytes()
        }
        Format::PlyAscii | Format::PlyBinary => {
            let binary = format == Format::PlyBinary;
            let nvt = match hostile {
                Hostile::VertexCount(t) => t.clone(),
                _ => nv.to_string(),
            };
            let nft = match hostile {
                Hostile::FaceCount(t) => t.clone(),
                _ => p.faces.len().to_string(),
            };
            let (count_type, index_type) = match hostile {
                Hostile::PlyListTypes(a, b) => (*a, *b),
                _ => ("uchar", "int"),
            };
            line("ply", &mut text);
            line(
                if binary {
                    "format binary_little_endian 1.0"
                } else {
                    "format ascii 1.0"
                },
                &mut text,
            );
            if comments {
                line("comment a generated mesh", &mut text);
            }
            line(&format!("element vertex {nvt}"), &mut text);
            line("property float x", &mut text);
            line("property float y", &mut text);
            line("property float z", &mut text);
            let extra = match hostile {
                Hostile::PlyProperty(prop) => {
                    line(prop, &mut text);
                    Some(*prop)
                }
                _ => None,
            };
            line(&format!("element face {nft}"), &mut text);
            line(
                &format!("property list {count_type} {index_type} vertex_indices"),
                &mut text,
            );
            if let Hostile::JunkLine = hostile {
                line(&format!("comment {SECRET}"), &mut text);
                line(SECRET, &mut text);
            }
            line("end_header", &mut text);
            let mut bytes = text.into_bytes();
            let bad = index_at(p.faces.len());
            if binary {
                for v in 0..nv {
                    for c in 0..3 {
                        let x: f32 = coord(v, c).parse().unwrap_or(f32::NAN);
                        bytes.extend_from_slice(&x.to_le_bytes());
                    }
                    match extra {
                        Some("property float nx") => bytes.extend_from_slice(&0f32.to_le_bytes()),
                        Some("property uchar red") => bytes.push(7),
                        Some("property double w") => bytes.extend_from_slice(&1f64.to_le_bytes()),
                        Some("property list uchar int extra") => {
                            bytes.push(1);
                            bytes.extend_from_slice(&5i32.to_le_bytes());
                        }
                        Some("property float x") => bytes.extend_from_slice(&9f32.to_le_bytes()),
                        _ => {}
                    }
                }
                for (i, f) in p.faces.iter().enumerate() {
                    push_scalar(&mut bytes, count_type, f.len() as f64);
                    for (k, &v) in f.iter().enumerate() {
                        let mut value = f64::from(v);
                        if let Some((bi, bs, t)) = &bad {
                            if *bi == i && ((bs * f.len() as f32) as usize).min(f.len() - 1) == k {
                                value = t.parse().unwrap_or(-1.0);
                            }
                        }
                        push_scalar(&mut bytes, index_type, value);
                    }
                }
                bytes
            } else {
                let mut text = String::new();
                let mut line = |s: &str| {
                    text.push_str(s);
                    text.push_str(if crlf { "\r\n" } else { "\n" });
                };
                for v in 0..nv {
                    let e = match extra {
                        Some("property float nx") => " 0",
                        Some("property uchar red") => " 7",
                        Some("property double w") => " 1.5",
                        Some("property list uchar int extra") => " 2 5 6",
                        Some("property list uint float extra") => " 1 0.5",
                        Some("property float x") => " 9",
                        Some(_) => " 1",
                        None => "",
                    };
                    line(&format!(
                        "{} {} {}{e}",
                        coord(v, 0),
                        coord(v, 1),
                        coord(v, 2)
                    ));
                }
                for (i, f) in p.faces.iter().enumerate() {
                    let mut items: Vec<String> = f.iter().map(u32::to_string).collect();
                    if let Some((bi, bs, t)) = &bad {
                        if *bi == i {
                            let k = ((bs * f.len() as f32) as usize).min(f.len() - 1);
                            items[k] = t.clone();
                        }
                    }
                    line(&format!("{} {}", f.len(), items.join(" ")));
                }
                bytes.extend_from_slice(text.as_bytes());
                bytes
            }
        }
        Format::StlAscii => {
            line("solid fuzz", &mut text);
            if let Hostile::JunkLine = hostile {
                line(&format!("facet normal 0 0 {SECRET}"), &mut text);
            }
            let triangles = triangles_of(p);
            for t in &triangles {
                line("facet normal 0 0 0", &mut text);
                line("outer loop", &mut text);
                for &v in t {
                    let v = v as usize;
                    line(
                        &format!("vertex {} {} {}", coord(v, 0), coord(v, 1), coord(v, 2)),
                        &mut text,
                    );
                }
                line("endloop", &mut text);
                line("endfacet", &mut text);
            }
            line("endsolid fuzz", &mut text);
            text.into_bytes()
        }
        Format::StlBinary => {
            let triangles = triangles_of(p);
            let mut bytes = vec![0u8; 80];
            bytes[..5].copy_from_slice(b"fuzz ");
            let count: u32 = match hostile {
                Hostile::FaceCount(t) | Hostile::VertexCount(t) => match t.parse::<i64>() {
                    Ok(n) if n < 0 => (triangles.len() as i64 + n).max(0) as u32,
                    Ok(n) => n.min(i64::from(u32::MAX)) as u32,
                    Err(_) => u32::MAX,
                },
                _ => triangles.len() as u32,
            };
            bytes.extend_from_slice(&count.to_le_bytes());
            for t in &triangles {
                bytes.extend_from_slice(&[0u8; 12]);
                for &v in t {
                    for c in 0..3 {
                        let x: f32 = coord(v as usize, c).parse().unwrap_or(f32::NAN);
                        bytes.extend_from_slice(&x.to_le_bytes());
                    }
                }
                bytes.extend_from_slice(&[0, 0]);
            }
            bytes
        }
    }
}

fn push_scalar(bytes: &mut Vec<u8>, ty: &str, v: f64) {
    match ty {
        "char" | "int8" => bytes.push(v as i8 as u8),
        "uchar" | "uint8" => bytes.push(v as u8),
        "short" | "int16" => bytes.extend_from_slice(&(v as i16).to_le_bytes()),
        "ushort" | "uint16" => bytes.extend_from_slice(&(v as u16).to_le_bytes()),
        "int" | "int32" => bytes.extend_from_slice(&(v as i32).to_le_bytes()),
        "uint" | "uint32" => bytes.extend_from_slice(&(v as u32).to_le_bytes()),
        "float" | "float32" => bytes.extend_from_slice(&(v as f32).to_le_bytes()),
        _ => bytes.extend_from_slice(&v.to_le_bytes()),
    }
}

fn apply_damage(mut bytes: Vec<u8>, damage: &Damage) -> Vec<u8> {
    match damage {
        Damage::None => {}
        Damage::Empty => bytes.clear(),
        Damage::Truncate(f) => bytes.truncate((f * bytes.len() as f32) as usize),
        Damage::Flip(f, v) => {
            if !bytes.is_empty() {
                let at = ((f * bytes.len() as f32) as usize).min(bytes.len() - 1);
                bytes[at] = if bytes[at] == *v { !v } else { *v };
            }
        }
        Damage::WrongMagic => {
            for b in bytes.iter_mut().take(4) {
                *b = b'Z';
            }
        }
        Damage::Append(extra) => bytes.extend_from_slice(extra),
    }
    bytes
}

/// The error names the file and quotes at most an excerpt of the secret.
fn check_error(e: &GridError) -> Result<(), TestCaseError> {
    let text = e.to_string();
    prop_assert!(!text.contains(SECRET), "the whole token is quoted: {text}");
    prop_assert!(text.len() < 2000, "a long message: {text}");
    Ok(())
}

/// Bakes a loaded mesh: every value finite; a mesh known to be closed and
/// untouched is negative inside and positive at the grid's corners.
fn check_bake(mesh: &Mesh, inside: Option<Vec3>) -> Result<(), TestCaseError> {
    let options = BakeOptions {
        mips: Some(MipOptions::default()),
        memory_limit: 1 << 28,
        ..BakeOptions::default()
    };
    let (grid, _) = match bake_mesh(mesh, 16, &options, &|_| {}) {
        Ok(g) => g,
        Err(e) => {
            // A mesh with 1e38 coordinates can have no usable extent.
            prop_assert!(inside.is_none(), "a clean mesh did not bake: {e}");
            check_error(&e)?;
            return Ok(());
        }
    };
    let fine = grid.fine();
    prop_assert!(
        fine.values().iter().all(|v| v.is_finite()),
        "a value is not finite"
    );
    if let Some(p) = inside {
        let v = fine.value(p);
        prop_assert!(v < 0.0, "inside point {p} has the value {v}");
        let [nx, ny, nz] = fine.dims();
        for idx in [
            [0, 0, 0],
            [nx - 1, ny - 1, nz - 1],
            [0, ny - 1, 0],
            [nx - 1, 0, nz - 1],
        ] {
            let v = fine.node(idx);
            prop_assert!(v > 0.0, "corner node {idx:?} has the value {v}");
        }
    }
    exercise_grid(&grid)?;
    Ok(())
}

/// Samples and traces a grid a little: no panic, an answer for every ray.
fn exercise_grid(grid: &GridMips) -> Result<(), TestCaseError> {
    let fine = grid.fine();
    let b = fine.bounds();
    let centre = (b.min + b.max) * 0.5;
    let size = (b.max - b.min).length();
    for p in [
        centre,
        b.min,
        b.max,
        centre + Vec3::splat(size),
        Vec3::splat(1e30),
    ] {
        let _ = fine.value(p);
        let _ = fine.value_gradient(p);
        let _ = grid.distance_lower_bound(p);
    }
    let origins = vec![
        centre + Vec3::new(0.1, 0.2, 1.0) * size.max(1e-3) * 2.0,
        centre + Vec3::new(-1.0, 0.05, 0.1) * size.max(1e-3) * 2.0,
        centre,
    ];
    let dirs: Vec<Vec3> = origins
        .iter()
        .map(|o| {
            let d = (centre - *o).normalize_or_zero();
            if d == Vec3::ZERO {
                Vec3::NEG_Z
            } else {
                d
            }
        })
        .collect();
    if !origins.iter().all(|o| o.is_finite()) {
        return Ok(());
    }
    let settings = Settings {
        max_steps: 200,
        ..Settings::default()
    };
    let traced = trace_grid(grid, &origins, &dirs, &settings);
    prop_assert!(traced.is_ok(), "tracing failed: {:?}", traced.err());
    Ok(())
}

// ---------------------------------------------------------------------------
// Grid files

/// A small valid pyramid: a sphere or a plane, in any storage, with or
/// without coarse levels.
fn small_mips() -> impl Strategy<Value = GridMips> {
    (
        proptest::array::uniform3(2usize..12),
        0.05f32..2.0,
        proptest::sample::select(Storage::ALL.to_vec()),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(dims, voxel, storage, sphere, mips)| {
            let centre = Vec3::new(dims[0] as f32, dims[1] as f32, dims[2] as f32) * voxel * 0.5;
            let grid = Grid::from_fn(
                Vec3::new(-1.0, 0.5, 2.0),
                voxel,
                dims,
                storage,
                storage.default_clamp_voxels(),
                |p| {
                    if sphere {
                        (p - Vec3::new(-1.0, 0.5, 2.0) - centre).length() - voxel * 1.5
                    } else {
                        p.y - 0.5 - centre.y
                    }
                },
            )
            .unwrap();
            if mips {
                GridMips::build(grid, &MipOptions::default()).unwrap()
            } else {
                GridMips::single(grid)
            }
        })
}

/// Damage to a `.sdfgrid` file, aimed at its fields.
#[derive(Debug, Clone)]
enum GridDamage {
    /// A u32 at this byte offset (a field of the header or level table).
    U32(usize, u32),
    F32(usize, f32),
    /// A level's data length.
    U64(usize, u64),
    Flip(f32, u8),
    Truncate(f32),
    Append(usize),
}

fn u32_value() -> impl Strategy<Value = u32> {
    prop_oneof![
        Just(0u32),
        Just(1),
        Just(2),
        Just(3),
        Just(4),
        Just(16),
        Just(17),
        Just(1 << 16),
        Just(1 << 31),
        Just(u32::MAX),
        0u32..64,
        any::<u32>(),
    ]
}

fn f32_value() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(f32::NAN),
        Just(f32::INFINITY),
        Just(f32::NEG_INFINITY),
        Just(0.0f32),
        Just(-0.0),
        Just(-1.0),
        Just(1e38),
        Just(1e-38),
        Just(f32::MIN_POSITIVE / 4.0),
        -10.0f32..10.0,
    ]
}

fn grid_damage() -> impl Strategy<Value = GridDamage> {
    // Header u32 fields: version, storage, levels, nx, ny, nz, reserved;
    // level table (first two levels): nx, ny, nz.
    let u32_fields =
        proptest::sample::select(vec![8usize, 12, 20, 24, 28, 32, 60, 64, 68, 72, 88, 92, 96]);
    let f32_fields = proptest::sample::select(vec![16usize, 36, 40, 44, 48, 52, 56, 76, 100]);
    let u64_fields = proptest::sample::select(vec![80usize, 104]);
    prop_oneof![
        4 => (u32_fields, u32_value()).prop_map(|(a, v)| GridDamage::U32(a, v)),
        3 => (f32_fields, f32_value()).prop_map(|(a, v)| GridDamage::F32(a, v)),
        2 => (
            u64_fields,
            prop_oneof![Just(0u64), Just(1), Just(u64::MAX), Just(1 << 32), Just(u64::MAX / 2), 0u64..4096]
        )
            .prop_map(|(a, v)| GridDamage::U64(a, v)),
        4 => (0.0f32..1.0, any::<u8>()).prop_map(|(a, b)| GridDamage::Flip(a, b)),
        2 => (0.0f32..1.0).prop_map(GridDamage::Truncate),
        1 => (1usize..64).prop_map(GridDamage::Append),
    ]
}

fn apply_grid_damage(mut bytes: Vec<u8>, damage: &GridDamage) -> Vec<u8> {
    let put = |bytes: &mut Vec<u8>, at: usize, v: &[u8]| {
        if at + v.len() <= bytes.len() {
            bytes[at..at + v.len()].copy_from_slice(v);
        }
    };
    match damage {
        GridDamage::U32(at, v) => put(&mut bytes, *at, &v.to_le_bytes()),
        GridDamage::F32(at, v) => put(&mut bytes, *at, &v.to_le_bytes()),
        GridDamage::U64(at, v) => put(&mut bytes, *at, &v.to_le_bytes()),
        GridDamage::Flip(_, _) if bytes.is_empty() => {}
        GridDamage::Flip(f, v) => {
            // Half of the flips in the header and level table.
            let span = if f * 2.0 < 1.0 {
                112.min(bytes.len())
            } else {
                bytes.len()
            };
            let at = ((f * 2.0 % 1.0 * span as f32) as usize).min(span - 1);
            bytes[at] = if bytes[at] == *v { !v } else { *v };
        }
        GridDamage::Truncate(f) => bytes.truncate((f * bytes.len() as f32) as usize),
        GridDamage::Append(n) => bytes.extend(std::iter::repeat_n(0u8, *n)),
    }
    bytes
}

/// Damage to a `.npy` file: its header text or bytes.
#[derive(Debug, Clone)]
enum NpyDamage {
    /// The header's dict replaced by this text (the length field fixed up).
    Dict(String),
    /// The header length field set to this value.
    HeaderLength(u16),
    Version(u8),
    Flip(f32, u8),
    Truncate(f32),
}

fn npy_damage() -> impl Strategy<Value = NpyDamage> {
    let shape = proptest::sample::select(vec![
        "(2, 2, 2)",
        "(3, 2, 2)",
        "(0, 2, 2)",
        "(1, 1, 1)",
        "(2, 2)",
        "(2, 2, 2, 2)",
        "(4294967296, 4294967296, 2)",
        "(18446744073709551615, 2, 2)",
        "(99999999999999999999999, 2, 2)",
        "(-2, 2, 2)",
        "(2, 2, 2",
        "()",
        "(ghp_abcdefghijklmnopqrstuvwxyzABCDEFGHIJ, 2, 2)",
    ]);
    let descr = proptest::sample::select(vec![
        "'<f4'",
        "'<f8'",
        "'>f4'",
        "'<i4'",
        "'|u1'",
        "'ghp_abcdefghijklmnopqrstuvwxyzABCDEFGHIJ'",
        "",
    ]);
    let fortran = proptest::sample::select(vec!["False", "True", "0", ""]);
    prop_oneof![
        4 => (descr, fortran, shape).prop_map(|(d, f, s)| NpyDamage::Dict(format!(
            "{{'descr': {d}, 'fortran_order': {f}, 'shape': {s}, }}"
        ))),
        1 => Just(NpyDamage::Dict("{}".into())),
        1 => Just(NpyDamage::Dict("{'descr': '<f4', 'shape': (2, 2, 2)".into())),
        2 => prop_oneof![Just(0u16), Just(1), Just(u16::MAX), 0u16..200].prop_map(NpyDamage::HeaderLength),
        1 => any::<u8>().prop_map(NpyDamage::Version),
        3 => (0.0f32..1.0, any::<u8>()).prop_map(|(a, b)| NpyDamage::Flip(a, b)),
        2 => (0.0f32..1.0).prop_map(NpyDamage::Truncate),
    ]
}

fn apply_npy_damage(mut bytes: Vec<u8>, damage: &NpyDamage) -> Vec<u8> {
    match damage {
        NpyDamage::Dict(dict) => {
            let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
            let data = bytes.split_off(10 + header_len);
            let mut out = bytes[..8].to_vec();
            out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
            out.extend_from_slice(dict.as_bytes());
            out.extend_from_slice(&data);
            return out;
        }
        NpyDamage::HeaderLength(n) => bytes[8..10].copy_from_slice(&n.to_le_bytes()),
        NpyDamage::Version(v) => bytes[6] = *v,
        NpyDamage::Flip(_, _) if bytes.is_empty() => {}
        NpyDamage::Flip(f, v) => {
            let at = ((f * bytes.len() as f32) as usize).min(bytes.len() - 1);
            bytes[at] = if bytes[at] == *v { !v } else { *v };
        }
        NpyDamage::Truncate(f) => bytes.truncate((f * bytes.len() as f32) as usize),
    }
    bytes
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mesh_files_load_or_err_and_what_loads_bakes_finite_values(
        base in base_mesh(),
        benign in benign(),
        format in format(),
        hostile in hostile(),
        damage in damage(),
        crlf in proptest::bool::weighted(0.2),
        comments in any::<bool>(),
    ) {
        let poly = apply_benign(base, &benign);
        let bytes = apply_damage(write_mesh(&poly, format, &hostile, crlf, comments), &damage);
        let file = TempPath::with(format.ext(), &bytes);
        let pristine = hostile.keeps_shape() && matches!(damage, Damage::None);
        match Mesh::load(&file.0) {
            Ok((mesh, report)) => {
                prop_assert!(report.triangles > 0);
                let inside = if pristine { poly.inside } else { None };
                check_bake(&mesh, inside)?;
            }
            Err(e) => {
                prop_assert!(!pristine, "a valid file did not load: {e}");
                check_error(&e)?;
            }
        }
    }

    #[test]
    fn sdfgrid_files_read_or_err_and_what_reads_samples_and_traces(
        mips in small_mips(),
        damages in proptest::collection::vec(grid_damage(), 0..3),
    ) {
        let file = TempPath::new("sdfgrid");
        mips.write(&file.0).unwrap();
        let mut bytes = std::fs::read(&file.0).unwrap();
        for d in &damages {
            bytes = apply_grid_damage(bytes, d);
        }
        std::fs::write(&file.0, &bytes).unwrap();
        match GridMips::read(&file.0) {
            Ok(back) => {
                if damages.is_empty() {
                    prop_assert_eq!(&back, &mips);
                }
                prop_assert!(back.fine().values().iter().all(|v| v.is_finite()));
                exercise_grid(&back)?;
            }
            Err(e) => {
                prop_assert!(!damages.is_empty(), "a valid file did not read: {e}");
                prop_assert!(matches!(e, GridError::Corrupt { .. }), "{e}");
                check_error(&e)?;
            }
        }
    }

    #[test]
    fn npy_files_read_or_err_and_what_reads_samples_and_traces(
        mips in small_mips(),
        damage in proptest::option::weighted(0.8, npy_damage()),
        storage in proptest::sample::select(Storage::ALL.to_vec()),
        voxel in prop_oneof![8 => 0.01f32..2.0, 1 => Just(0.0f32), 1 => Just(f32::NAN), 1 => Just(1e38)],
        origin in prop_oneof![
            8 => Just(Vec3::ZERO),
            1 => Just(Vec3::splat(1e38)),
            1 => Just(Vec3::new(f32::INFINITY, 0.0, 0.0)),
        ],
    ) {
        let file = TempPath::new("npy");
        mips.fine().write_npy(&file.0).unwrap();
        let mut bytes = std::fs::read(&file.0).unwrap();
        if let Some(d) = &damage {
            bytes = apply_npy_damage(bytes, d);
        }
        std::fs::write(&file.0, &bytes).unwrap();
        match Grid::read_npy(&file.0, origin, voxel, storage, storage.default_clamp_voxels()) {
            Ok(grid) => {
                prop_assert!(grid.values().iter().all(|v| v.is_finite()));
                let back = GridMips::build(grid, &MipOptions::default());
                prop_assert!(back.is_ok(), "{:?}", back.err());
                exercise_grid(&back.unwrap())?;
            }
            Err(e) => {
                prop_assert!(
                    damage.is_some() || !(voxel > 0.0 && voxel < 1e30 && origin.x == 0.0),
                    "a valid file did not read: {e}"
                );
                check_error(&e)?;
            }
        }
    }
}

/// Each format with a 40-character secret-looking token where a number
/// belongs: the error quotes at most a short excerpt of it.
#[test]
fn errors_quote_at_most_a_short_excerpt_of_a_token() {
    let cases: Vec<(&str, String)> = vec![
        (
            "obj",
            format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 {SECRET}\n"),
        ),
        (
            "obj",
            format!("v 0 0 {SECRET}\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
        ),
        (
            "off",
            format!("OFF\n3 1 0\n0 0 {SECRET}\n1 0 0\n0 1 0\n3 0 1 2\n"),
        ),
        (
            "off",
            format!("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 {SECRET}\n"),
        ),
        ("off", format!("{SECRET}\n3 1 0\n")),
        ("off", format!("OFF\n{SECRET} 1 0\n")),
        ("ply", format!("{SECRET}\n")),
        (
            "ply",
            format!("ply\nformat ascii 1.0\n{SECRET}\nend_header\n"),
        ),
        (
            "ply",
            format!(
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                 property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                 end_header\n0 0 {SECRET}\n1 0 0\n0 1 0\n3 0 1 2\n"
            ),
        ),
        (
            "ply",
            format!(
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                 property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                 end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 {SECRET}\n"
            ),
        ),
        (
            "stl",
            format!("solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 {SECRET}\n"),
        ),
        ("stl", format!("solid s\n{SECRET}\n")),
    ];
    for (ext, text) in cases {
        let file = TempPath::with(ext, text.as_bytes());
        let e = Mesh::load(&file.0).unwrap_err().to_string();
        assert!(!e.contains(SECRET), "{ext}: {e}");
        // The OBJ reader's messages and the STL reader's for a bad number
        // quote nothing of the file.
        assert!(
            ext == "obj" || text.contains("vertex 0 0 ghp") || e.contains("ghp"),
            "{ext}: the message quotes an excerpt: {e}"
        );
    }
    // .npy: the dtype and the shape.
    for dict in [
        format!("{{'descr': '{SECRET}', 'fortran_order': False, 'shape': (2, 2, 2), }}"),
        format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({SECRET}, 2, 2), }}"),
        format!("{{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2, 2, {SECRET}), }}"),
    ] {
        let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
        bytes.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        bytes.extend_from_slice(dict.as_bytes());
        let file = TempPath::with("npy", &bytes);
        let e = Grid::read_npy(&file.0, Vec3::ZERO, 1.0, Storage::F32, f32::INFINITY)
            .unwrap_err()
            .to_string();
        assert!(!e.contains(SECRET), "npy: {e}");
        assert!(e.contains("ghp"), "npy: the message quotes an excerpt: {e}");
    }
}

/// A `.npy` file read with a fixed-point storage and a voxel size whose clamp
/// `k·h` overflows f32 (every decoded value NaN or infinite) or whose code
/// step underflows to 0 (every value 0) is refused, as is such a grid built
/// from values.
#[test]
fn fixed_point_steps_that_overflow_or_underflow_are_refused() {
    let grid = Grid::from_fn(
        Vec3::ZERO,
        0.5,
        [2, 2, 2],
        Storage::F32,
        f32::INFINITY,
        |p| p.x - 0.25,
    )
    .unwrap();
    let file = TempPath::new("npy");
    grid.write_npy(&file.0).unwrap();
    for storage in [Storage::U8, Storage::U16] {
        for voxel in [1e38f32, 1e-44] {
            let e = Grid::read_npy(&file.0, Vec3::ZERO, voxel, storage, 4.0).unwrap_err();
            assert!(
                e.to_string().contains("code steps"),
                "{storage} {voxel}: {e}"
            );
            let values = [0.0f32; 8];
            assert!(
                Grid::from_values(Vec3::ZERO, voxel, [2, 2, 2], &values, storage, 4.0).is_err()
            );
        }
        assert!(Grid::read_npy(&file.0, Vec3::ZERO, 1e30, storage, 4.0).is_ok());
    }
    // Floats keep the values as they are: a huge voxel size is no trouble.
    let back = Grid::read_npy(&file.0, Vec3::ZERO, 1e38, Storage::F32, 4.0).unwrap();
    assert!(back.values().iter().all(|v| v.is_finite()));
}

/// Inputs the generators turned up that were once a panic: `tobj` multiplied a
/// texture coordinate's or normal's corner index without overflow checks
/// (`f 1/0/1`: index 0 is −1, `usize::MAX`); the OBJ reader now drops the
/// statements distances do not use (`vt`, `vn`, `vp`).
#[test]
fn inputs_found_by_the_generators() {
    for corner in [
        "0",
        "-9223372036854775808",
        "-4294967296",
        "9223372036854775807",
    ] {
        for (vt, vn) in [(corner, "1"), ("1", corner)] {
            let text = format!(
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvn 0 0 1\n\
                 f 1/{vt}/{vn} 3/1/1 2/2/1\nf 1/1/1 2/2/1 4/1/1\nf 1/1/1 4/1/1 3/2/1\n\
                 f 2/1/1 3/2/1 4/1/1\n"
            );
            let file = TempPath::with("obj", text.as_bytes());
            let (mesh, report) = Mesh::load(&file.0).unwrap();
            assert_eq!(report.triangles, 4, "{text}");
            assert!(report.is_watertight(), "{report}");
            check_bake(&mesh, Some(Vec3::splat(0.2))).unwrap();
        }
    }
    // A statement continued on the next line is dropped whole.
    let file = TempPath::with("obj", b"v 0 0 0\nv 1 0 0\nvt 0 \\\n0\nv 0 1 0\nf 1 2 3\n");
    assert_eq!(Mesh::load(&file.0).unwrap().1.vertices, 3);
}
