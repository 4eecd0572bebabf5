//! Triangle meshes for baking: reading OBJ (`tobj`), STL (`stl_io`), PLY
//! (`ply-rs-bw`) and OFF (by hand), and cleaning what was read.
//!
//! Cleaning skips, and counts, triangles with a non-finite vertex and
//! degenerate triangles (repeated indices or zero area); a mesh with no
//! triangle left is refused. Topology is reported (open edges, non-manifold
//! edges, edges whose two triangles disagree on orientation) and winding is
//! made consistent, since the generalized winding number used for signs
//! tolerates holes and self-intersections but gives a region bounded by
//! flipped triangles the opposite sign: within each connected component
//! (triangles joined by edges shared by exactly two of them) triangles are
//! turned to agree with their neighbours, breadth first; then each closed
//! component is turned to face out of what it bounds (positive signed
//! volume, or negative for a cavity: a component inside an odd number of
//! other closed components). A closed component whose triangles cannot all
//! agree (a one-sided surface) is refused. Polygons are fan-triangulated.

use crate::error::{short_quotes, GridError, Result};
use glam::Vec3;
use sdfray_shape::{excerpt, Aabb};
use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// A triangle mesh: positions and index triples.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
}

/// What reading and cleaning a mesh found.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MeshReport {
    pub vertices: usize,
    /// Triangles read (after fan triangulation).
    pub triangles_read: usize,
    /// Triangles kept.
    pub triangles: usize,
    /// Skipped: a vertex was NaN or infinite.
    pub skipped_non_finite: usize,
    /// Skipped: repeated vertex or zero area.
    pub skipped_degenerate: usize,
    /// Edges used by one triangle only (holes, open borders).
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Edges whose two triangles traverse them in the same direction
    /// (inconsistent winding), as read.
    pub inconsistent_edges: usize,
    /// Triangles turned over to make the winding consistent and closed
    /// components face outwards.
    pub reoriented_triangles: usize,
    /// Edges whose two triangles still disagree after reorientation (open
    /// one-sided surfaces such as a Möbius strip).
    pub unorientable_edges: usize,
}

impl MeshReport {
    /// Whether the mesh is closed, manifold and (after reorientation)
    /// consistently oriented.
    #[must_use]
    pub fn is_watertight(&self) -> bool {
        self.boundary_edges == 0 && self.non_manifold_edges == 0 && self.unorientable_edges == 0
    }
}

impl std::fmt::Display for MeshReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} vertices, {} of {} triangles kept ({} non-finite, {} degenerate skipped); \
             {} open, {} non-manifold, {} inconsistently wound edges; \
             {} triangles turned over",
            self.vertices,
            self.triangles,
            self.triangles_read,
            self.skipped_non_finite,
            self.skipped_degenerate,
            self.boundary_edges,
            self.non_manifold_edges,
            self.inconsistent_edges,
            self.reoriented_triangles
        )
    }
}

impl Mesh {
    /// A mesh from positions and triangles, cleaned (see the module
    /// documentation). Out-of-range indices are an error.
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<(Mesh, MeshReport)> {
        let mut report = MeshReport {
            vertices: positions.len(),
            triangles_read: triangles.len(),
            ..MeshReport::default()
        };
        if positions.is_empty() || triangles.is_empty() {
            return Err(GridError::BadMesh(
                "the mesh is empty (no vertices or no triangles)".into(),
            ));
        }
        let n = positions.len();
        if let Some((i, t)) = triangles
            .iter()
            .enumerate()
            .find(|(_, t)| t.iter().any(|&v| v as usize >= n))
        {
            return Err(GridError::BadMesh(format!(
                "triangle {i} refers to vertex {} but there are only {n} vertices",
                t.iter().copied().max().unwrap_or(0)
            )));
        }
        let mut kept = Vec::with_capacity(triangles.len());
        for t in triangles {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                report.skipped_non_finite += 1;
                continue;
            }
            let repeated = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
            let cross = (b - a).cross(c - a);
            if repeated || cross.length_squared() == 0.0 || !cross.is_finite() {
                report.skipped_degenerate += 1;
                continue;
            }
            kept.push(t);
        }
        if kept.is_empty() {
            return Err(GridError::BadMesh(format!(
                "no usable triangle: {} had a non-finite vertex, {} were degenerate",
                report.skipped_non_finite, report.skipped_degenerate
            )));
        }
        report.triangles = kept.len();
        topology(&kept, &mut report);
        let orientation = orient(&positions, &mut kept);
        report.reoriented_triangles = orientation.turned;
        report.unorientable_edges = orientation.conflicts;
        if orientation.closed_conflicts > 0 {
            return Err(GridError::BadMesh(format!(
                "a closed part of the mesh cannot be oriented consistently (a one-sided \
                 surface): {} of its edges disagree however its triangles are turned; \
                 inside and outside are undefined ({report})",
                orientation.closed_conflicts
            )));
        }
        Ok((
            Mesh {
                positions,
                triangles: kept,
            },
            report,
        ))
    }

    /// Reads a mesh; the format is chosen by the extension (`.obj`, `.stl`,
    /// `.ply`, `.off`, any case).
    pub fn load(path: impl AsRef<Path>) -> Result<(Mesh, MeshReport)> {
        let path = path.as_ref();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        let (positions, triangles) = match ext.as_str() {
            "obj" => read_obj(path)?,
            "stl" => read_stl(path)?,
            "ply" => read_ply(path)?,
            "off" => read_off(path)?,
            _ => return Err(GridError::UnknownFormat { path: path.into() }),
        };
        Mesh::new(positions, triangles).map_err(|e| match e {
            GridError::BadMesh(m) => GridError::BadMesh(format!("{}: {m}", path.display())),
            e => e,
        })
    }

    #[must_use]
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    #[must_use]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The box of the vertices used by triangles.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for t in &self.triangles {
            for &i in t {
                let p = self.positions[i as usize];
                b = Aabb::new(b.min.min(p), b.max.max(p));
            }
        }
        b
    }

    /// Each triangle split into four at its edge midpoints (the same surface,
    /// four times the triangles; shared edges share their midpoint).
    #[must_use]
    pub fn subdivided(&self) -> Mesh {
        let mut positions = self.positions.clone();
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *midpoints.entry(key).or_insert_with(|| {
                positions.push((positions[a as usize] + positions[b as usize]) * 0.5);
                (positions.len() - 1) as u32
            })
        };
        let mut triangles = Vec::with_capacity(self.triangles.len() * 4);
        for &[a, b, c] in &self.triangles {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            triangles.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        Mesh {
            positions,
            triangles,
        }
    }

    /// A closed torus around the y axis (ring in the xz plane), `segments`
    /// around the ring and `sides` around the tube: `2·segments·sides`
    /// triangles, outward-facing.
    #[must_use]
    pub fn torus(major: f32, minor: f32, segments: u32, sides: u32) -> Mesh {
        let (segments, sides) = (segments.max(3), sides.max(3));
        let mut positions = Vec::with_capacity((segments * sides) as usize);
        for i in 0..segments {
            let u = i as f32 / segments as f32 * std::f32::consts::TAU;
            for j in 0..sides {
                let v = j as f32 / sides as f32 * std::f32::consts::TAU;
                let r = major + minor * v.cos();
                positions.push(Vec3::new(r * u.cos(), minor * v.sin(), r * u.sin()));
            }
        }
        let at = |i: u32, j: u32| (i % segments) * sides + (j % sides);
        let mut triangles = Vec::with_capacity((2 * segments * sides) as usize);
        for i in 0..segments {
            for j in 0..sides {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                triangles.push([a, c, b]);
                triangles.push([a, d, c]);
            }
        }
        Mesh {
            positions,
            triangles,
        }
    }
}

/// Counts open, non-manifold and inconsistently oriented edges.
fn topology(triangles: &[[u32; 3]], report: &mut MeshReport) {
    // Per undirected edge: uses in the (low → high) and (high → low) directions.
    let mut edges: HashMap<(u32, u32), (u32, u32)> = HashMap::with_capacity(triangles.len() * 2);
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_insert((0, 0));
            if a < b {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
        }
    }
    for &(forward, backward) in edges.values() {
        match forward + backward {
            1 => report.boundary_edges += 1,
            2 if forward == 1 => {}
            2 => report.inconsistent_edges += 1,
            _ => report.non_manifold_edges += 1,
        }
    }
}

type Parts = (Vec<Vec3>, Vec<[u32; 3]>);

/// Fan-triangulates a polygon given by vertex indices.
fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..poly.len().saturating_sub(1) {
        out.push([poly[0], poly[k], poly[k + 1]]);
    }
}

fn read_obj(path: &Path) -> Result<Parts> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let file = sdfray_shape::files::open_regular(path).map_err(|e| GridError::io(path, e))?;
    let mut bytes = Vec::new();
    BufReader::new(file)
        .read_to_end(&mut bytes)
        .map_err(|e| GridError::io(path, e))?;
    let mut reader = std::io::Cursor::new(without_texcoords_and_normals(&bytes));
    // Materials are irrelevant to distances: never open .mtl files.
    let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| {
        GridError::corrupt(
            path,
            format!("not a readable OBJ file: {}", short_quotes(&e.to_string())),
        )
    })?;
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for model in models {
        let base = positions.len() as u32;
        let m = &model.mesh;
        positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2])),
        );
        triangles.extend(
            m.indices
                .chunks_exact(3)
                .map(|c| [c[0] + base, c[1] + base, c[2] + base]),
        );
    }
    Ok((positions, triangles))
}

/// OBJ text without its `vt`, `vn` and `vp` statements (and their
/// continuation lines), which distances do not use: `tobj` overflows on
/// corner indices of texture coordinates and normals such as `f 1/0/1`.
fn without_texcoords_and_normals(bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len());
    let mut skipping = false;
    for line in bytes.split_inclusive(|&b| b == b'\n') {
        let content = line.strip_suffix(b"\n").unwrap_or(line);
        let content = content.strip_suffix(b"\r").unwrap_or(content);
        let continued = content.ends_with(b"\\");
        if !skipping {
            let mut words = content
                .split(u8::is_ascii_whitespace)
                .filter(|w| !w.is_empty());
            skipping = matches!(words.next(), Some(b"vt" | b"vn" | b"vp"));
        }
        if !skipping {
            out.extend_from_slice(line);
        }
        skipping &= continued;
    }
    out
}

fn read_stl(path: &Path) -> Result<Parts> {
    let mut file = sdfray_shape::files::open_regular(path).map_err(|e| GridError::io(path, e))?;
    let mesh = stl_io::read_stl(&mut file).map_err(|e| {
        GridError::corrupt(
            path,
            format!("not a readable STL file: {}", short_quotes(&e.to_string())),
        )
    })?;
    let positions = mesh
        .vertices
        .iter()
        .map(|v| Vec3::new(v.0[0], v.0[1], v.0[2]))
        .collect();
    let triangles = mesh
        .faces
        .iter()
        .map(|f| f.vertices.map(|i| i as u32))
        .collect();
    Ok((positions, triangles))
}

fn read_ply(path: &Path) -> Result<Parts> {
    use ply_rs_bw::parser::Parser;
    use ply_rs_bw::ply::{DefaultElement, Property};
    let mut file = sdfray_shape::files::open_regular(path).map_err(|e| GridError::io(path, e))?;
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut file)
        .map_err(|e| {
            GridError::corrupt(
                path,
                format!("not a readable PLY file: {}", short_quotes(&e.to_string())),
            )
        })?;
    let scalar = |p: &Property| -> Option<f32> {
        Some(match *p {
            Property::Char(v) => f32::from(v),
            Property::UChar(v) => f32::from(v),
            Property::Short(v) => f32::from(v),
            Property::UShort(v) => f32::from(v),
            Property::Int(v) => v as f32,
            Property::UInt(v) => v as f32,
            Property::Float(v) => v,
            Property::Double(v) => v as f32,
            _ => return None,
        })
    };
    let list = |p: &Property| -> Option<Vec<i64>> {
        Some(match p {
            Property::ListChar(v) => v.iter().map(|&x| i64::from(x)).collect(),
            Property::ListUChar(v) => v.iter().map(|&x| i64::from(x)).collect(),
            Property::ListShort(v) => v.iter().map(|&x| i64::from(x)).collect(),
            Property::ListUShort(v) => v.iter().map(|&x| i64::from(x)).collect(),
            Property::ListInt(v) => v.iter().map(|&x| i64::from(x)).collect(),
            Property::ListUInt(v) => v.iter().map(|&x| i64::from(x)).collect(),
            _ => return None,
        })
    };
    let vertices = ply
        .payload
        .get("vertex")
        .ok_or_else(|| GridError::corrupt(path, "PLY file has no `vertex` element"))?;
    let mut positions = Vec::with_capacity(vertices.len());
    for (i, v) in vertices.iter().enumerate() {
        let coord = |name: &str| v.get(name).and_then(scalar);
        match (coord("x"), coord("y"), coord("z")) {
            (Some(x), Some(y), Some(z)) => positions.push(Vec3::new(x, y, z)),
            _ => {
                return Err(GridError::corrupt(
                    path,
                    format!("PLY vertex {i} lacks numeric x, y and z properties"),
                ));
            }
        }
    }
    let faces = ply
        .payload
        .get("face")
        .ok_or_else(|| GridError::corrupt(path, "PLY file has no `face` element"))?;
    let mut triangles = Vec::with_capacity(faces.len());
    for (i, f) in faces.iter().enumerate() {
        let indices = f
            .get("vertex_indices")
            .or_else(|| f.get("vertex_index"))
            .and_then(list)
            .ok_or_else(|| {
                GridError::corrupt(
                    path,
                    format!("PLY face {i} has no integer list `vertex_indices`"),
                )
            })?;
        let poly: Vec<u32> = indices
            .iter()
            .map(|&x| {
                u32::try_from(x)
                    .map_err(|_| GridError::corrupt(path, format!("PLY face {i}: bad index {x}")))
            })
            .collect::<Result<_>>()?;
        fan(&poly, &mut triangles);
    }
    Ok((positions, triangles))
}

/// Object File Format: `OFF`, then `nv nf ne`, `nv` lines `x y z`, `nf` lines
/// `n i₁ … iₙ` (extra values such as colours ignored); `#` starts a comment.
fn read_off(path: &Path) -> Result<Parts> {
    let file = sdfray_shape::files::open_regular(path).map_err(|e| GridError::io(path, e))?;
    let mut lines = Vec::new();
    for (number, line) in BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|e| GridError::io(path, e))?;
        let content = line.split('#').next().unwrap_or("").trim().to_string();
        if !content.is_empty() {
            lines.push((number + 1, content));
        }
    }
    let bad = |line: usize, what: &str| GridError::corrupt(path, format!("line {line}: {what}"));
    let mut it = lines.into_iter();
    let (first_line, header) = it
        .next()
        .ok_or_else(|| GridError::corrupt(path, "empty OFF file"))?;
    let mut tokens: Vec<&str> = header.split_whitespace().collect();
    if !tokens.first().is_some_and(|t| t.ends_with("OFF")) {
        return Err(bad(
            first_line,
            &format!(
                "expected the `OFF` keyword, found `{}`",
                excerpt(tokens.first().copied().unwrap_or(""))
            ),
        ));
    }
    if tokens
        .first()
        .is_some_and(|t| *t != "OFF" && *t != "COFF" && *t != "NOFF" && *t != "CNOFF")
    {
        return Err(bad(
            first_line,
            &format!(
                "unsupported OFF variant `{}` (expected OFF, COFF, NOFF or CNOFF)",
                excerpt(tokens[0])
            ),
        ));
    }
    tokens.remove(0);
    let counts_line;
    let counts_text;
    if tokens.is_empty() {
        let (l, text) = it
            .next()
            .ok_or_else(|| bad(first_line, "missing vertex and face counts"))?;
        counts_line = l;
        counts_text = text;
    } else {
        counts_line = first_line;
        counts_text = tokens.join(" ");
    }
    let counts: Vec<usize> = counts_text
        .split_whitespace()
        .take(2)
        .map(|t| {
            t.parse::<usize>().map_err(|_| {
                bad(
                    counts_line,
                    &format!("expected vertex and face counts, found `{}`", excerpt(t)),
                )
            })
        })
        .collect::<Result<_>>()?;
    if counts.len() < 2 {
        return Err(bad(counts_line, "expected vertex and face counts"));
    }
    let (nv, nf) = (counts[0], counts[1]);
    // Guard allocations against absurd counts in a corrupt header.
    let mut positions = Vec::with_capacity(nv.min(1 << 24));
    for _ in 0..nv {
        let (l, text) = it.next().ok_or_else(|| {
            GridError::corrupt(path, format!("expected {nv} vertices, the file ends early"))
        })?;
        let c: Vec<f32> = text
            .split_whitespace()
            .take(3)
            .map(|t| {
                t.parse::<f32>()
                    .map_err(|_| bad(l, &format!("`{}` is not a vertex coordinate", excerpt(t))))
            })
            .collect::<Result<_>>()?;
        if c.len() < 3 {
            return Err(bad(l, "expected three vertex coordinates"));
        }
        positions.push(Vec3::new(c[0], c[1], c[2]));
    }
    let mut triangles = Vec::with_capacity(nf.min(1 << 24));
    for _ in 0..nf {
        let (l, text) = it.next().ok_or_else(|| {
            GridError::corrupt(path, format!("expected {nf} faces, the file ends early"))
        })?;
        let mut t = text.split_whitespace();
        let first = t.next().unwrap_or("");
        let n: usize = first.parse().map_err(|_| {
            bad(
                l,
                &format!("expected a face's vertex count, found `{}`", excerpt(first)),
            )
        })?;
        let poly: Vec<u32> = t
            .take(n)
            .map(|x| {
                x.parse::<u32>()
                    .map_err(|_| bad(l, &format!("`{}` is not a vertex index", excerpt(x))))
            })
            .collect::<Result<_>>()?;
        if poly.len() < n || n < 3 {
            return Err(bad(l, "a face needs at least 3 vertex indices"));
        }
        fan(&poly, &mut triangles);
    }
    Ok((positions, triangles))
}

/// What [`orient`] did.
struct Orientation {
    /// Triangles whose winding was reversed.
    turned: usize,
    /// Edges shared by two triangles that still disagree.
    conflicts: usize,
    /// Those of `conflicts` in closed components.
    closed_conflicts: usize,
}

/// Most closed components whose nesting is worked out (pairwise box tests);
/// beyond it closed components are made consistent and keep the orientation
/// of their first triangle.
const MAX_NESTED_COMPONENTS: usize = 20_000;

/// Makes the winding consistent and turns closed components outwards (see
/// the module documentation).
fn orient(positions: &[Vec3], triangles: &mut [[u32; 3]]) -> Orientation {
    let n = triangles.len();
    // Per undirected edge: its number of uses and its first two triangles.
    let mut edges: HashMap<(u32, u32), (u32, u32, u32)> = HashMap::with_capacity(n * 2);
    for (i, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_insert((0, 0, 0));
            match e.0 {
                0 => e.1 = i as u32,
                1 => e.2 = i as u32,
                _ => {}
            }
            e.0 += 1;
        }
    }
    let traverses = |t: &[u32; 3], a: u32, b: u32| (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b);

    const NONE: u32 = u32::MAX;
    let mut flip = vec![false; n];
    let mut component = vec![NONE; n];
    // Per component: closed, conflicting edge sightings (two per edge).
    let mut components: Vec<(bool, usize)> = Vec::new();
    let mut queue = std::collections::VecDeque::new();
    for start in 0..n {
        if component[start] != NONE {
            continue;
        }
        let c = components.len() as u32;
        let (mut closed, mut seen_conflicts) = (true, 0usize);
        component[start] = c;
        queue.push_back(start);
        while let Some(i) = queue.pop_front() {
            let t = triangles[i];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (uses, first, second) = edges[&(a.min(b), a.max(b))];
                if uses != 2 {
                    closed = false;
                    continue;
                }
                let j = if first as usize == i { second } else { first } as usize;
                // As read, `i` runs a → b; `j` agrees when it runs b → a.
                let want = flip[i] ^ traverses(&triangles[j], a, b);
                if component[j] == NONE {
                    component[j] = c;
                    flip[j] = want;
                    queue.push_back(j);
                } else if flip[j] != want {
                    seen_conflicts += 1;
                }
            }
        }
        components.push((closed, seen_conflicts));
    }
    for (t, &f) in triangles.iter_mut().zip(&flip) {
        if f {
            t.swap(1, 2);
        }
    }

    // Closed, consistent components face out of what they bound.
    let m = components.len();
    let mut volume = vec![0f64; m];
    let mut boxes = vec![Aabb::EMPTY; m];
    let mut sample = vec![None; m];
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); m];
    for (i, t) in triangles.iter().enumerate() {
        let c = component[i] as usize;
        if !(components[c].0 && components[c].1 == 0) {
            continue;
        }
        let [a, b, d] = t.map(|v| positions[v as usize]);
        volume[c] += a.as_dvec3().dot(b.as_dvec3().cross(d.as_dvec3()));
        boxes[c] = Aabb::new(
            boxes[c].min.min(a.min(b).min(d)),
            boxes[c].max.max(a.max(b).max(d)),
        );
        sample[c].get_or_insert((a + b + d) / 3.0);
        members[c].push(i as u32);
    }
    let closed: Vec<usize> = (0..m).filter(|&c| sample[c].is_some()).collect();
    let nested = closed.len() <= MAX_NESTED_COMPONENTS;
    let mut turn = vec![false; m];
    for &c in &closed {
        let Some(p) = sample[c] else { continue };
        let depth = if nested {
            closed
                .iter()
                .filter(|&&d| {
                    d != c
                        && box_contains(&boxes[d], &boxes[c])
                        && winding(positions, triangles, &members[d], p).abs() > 0.5
                })
                .count()
        } else {
            0
        };
        let outward = volume[c] > 0.0;
        let wanted = depth % 2 == 0;
        turn[c] = volume[c] != 0.0 && outward != wanted;
    }
    let mut turned = 0;
    for (i, t) in triangles.iter_mut().enumerate() {
        let c = component[i] as usize;
        if turn[c] {
            t.swap(1, 2);
        }
        if flip[i] != turn[c] {
            turned += 1;
        }
    }
    let conflicts = components.iter().map(|c| c.1).sum::<usize>() / 2;
    let closed_conflicts = components
        .iter()
        .filter(|c| c.0)
        .map(|c| c.1)
        .sum::<usize>()
        / 2;
    Orientation {
        turned,
        conflicts,
        closed_conflicts,
    }
}

/// The winding number at `p` of the triangles `members` (solid angles, van
/// Oosterom and Strackee 1983), in f64.
fn winding(positions: &[Vec3], triangles: &[[u32; 3]], members: &[u32], p: Vec3) -> f64 {
    let p = p.as_dvec3();
    let mut total = 0.0;
    for &i in members {
        let [a, b, c] = triangles[i as usize].map(|v| positions[v as usize].as_dvec3() - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let det = a.dot(b.cross(c));
        let div = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2.0 * det.atan2(div);
    }
    total / (4.0 * std::f64::consts::PI)
}

fn box_contains(outer: &Aabb, inner: &Aabb) -> bool {
    outer.min.cmple(inner.min).all() && inner.max.cmple(outer.max).all()
}
