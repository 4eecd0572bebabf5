//! Mesh files: binary and ASCII STL, OBJ, binary little-endian PLY, glTF
//! 2.0 binary (`.glb`) and 3MF, chosen by extension ([`MeshFormat::from_path`]) or by name. Writes are
//! atomic: a temporary file in the destination's folder, renamed over the
//! destination once complete, so a failed write leaves nothing behind and an
//! existing file is either kept or replaced whole (with its permissions).
//!
//! Coordinates are written as f32 exactly: raw bits in the binary formats,
//! the shortest decimal that reads back to the same f32 in the text ones.

use crate::error::{MeshError, Result};
use crate::trimesh::TriMesh;
use std::io::Write;
use std::path::Path;

/// The file formats [`TriMesh::save`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// Binary STL: an 80-byte header, the count, 50 bytes per triangle.
    StlBinary,
    /// ASCII STL (`solid … endsolid`).
    StlAscii,
    /// Wavefront OBJ: `v x y z` and `f i j k` lines (1-based indices).
    Obj,
    /// PLY, binary little endian: float x, y, z; a uchar-counted int list.
    Ply,
    /// glTF 2.0 binary (`.glb`): one mesh of one primitive, float positions
    /// and 16-bit indices (32-bit past 65,535 vertices), coordinates as
    /// they are (glTF readers take +y as up).
    Glb,
    /// 3MF (3D Manufacturing Format): a zip of the core XML model, one
    /// object, one unit of the shape read as one millimetre.
    ThreeMf,
}

impl MeshFormat {
    /// Every format.
    pub const ALL: [MeshFormat; 6] = [
        MeshFormat::StlBinary,
        MeshFormat::StlAscii,
        MeshFormat::Obj,
        MeshFormat::Ply,
        MeshFormat::Glb,
        MeshFormat::ThreeMf,
    ];

    /// The format of a file name: `.stl` (binary), `.obj`, `.ply`, `.glb` or
    /// `.3mf`, any case.
    ///
    /// # Errors
    /// [`MeshError::UnknownFormat`] for any other extension.
    pub fn from_path(path: &Path) -> Result<MeshFormat> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        match ext.as_str() {
            "stl" => Ok(MeshFormat::StlBinary),
            "obj" => Ok(MeshFormat::Obj),
            "ply" => Ok(MeshFormat::Ply),
            "glb" => Ok(MeshFormat::Glb),
            "3mf" => Ok(MeshFormat::ThreeMf),
            _ => Err(MeshError::UnknownFormat { path: path.into() }),
        }
    }

    /// The usual extension, without the dot.
    #[must_use]
    pub fn extension(self) -> &'static str {
        match self {
            MeshFormat::StlBinary | MeshFormat::StlAscii => "stl",
            MeshFormat::Obj => "obj",
            MeshFormat::Ply => "ply",
            MeshFormat::Glb => "glb",
            MeshFormat::ThreeMf => "3mf",
        }
    }
}

/// Writes what `write` produces to `path` atomically, keeping the
/// permissions of a file it replaces.
fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    sdfray_shape::files::write_atomic(path, write).map_err(|e| MeshError::io(path, e))
}

impl TriMesh {
    /// Writes the mesh in the format of `path`'s extension (see
    /// [`MeshFormat::from_path`]), atomically.
    ///
    /// # Errors
    /// An unknown extension (before anything is written), or the file
    /// cannot be written.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        self.save_as(path, MeshFormat::from_path(path)?)
    }

    /// Writes the mesh to `path` in `format`, atomically.
    ///
    /// # Errors
    /// The file cannot be written; a binary STL of more than `u32::MAX`
    /// triangles.
    pub fn save_as(&self, path: impl AsRef<Path>, format: MeshFormat) -> Result<()> {
        let path = path.as_ref();
        let count = u32::try_from(self.triangles.len()).map_err(|_| {
            MeshError::InvalidParameter(format!(
                "{}: {} triangles are more than the format can count",
                path.display(),
                self.triangles.len()
            ))
        })?;
        if format == MeshFormat::Glb && self.glb_length().is_none() {
            return Err(MeshError::InvalidParameter(format!(
                "{}: {} triangles are more than a glTF binary file (4 GiB) holds",
                path.display(),
                self.triangles.len()
            )));
        }
        if format == MeshFormat::Ply && i32::try_from(self.vertices.len()).is_err() {
            return Err(MeshError::InvalidParameter(format!(
                "{}: {} vertices are more than PLY's int indices can name",
                path.display(),
                self.vertices.len()
            )));
        }
        write_atomic(path, |w| match format {
            MeshFormat::StlBinary => self.write_stl_binary(w, count),
            MeshFormat::StlAscii => self.write_stl_ascii(w),
            MeshFormat::Obj => self.write_obj(w),
            MeshFormat::Ply => self.write_ply(w, count),
            MeshFormat::Glb => self.write_glb(w),
            MeshFormat::ThreeMf => self.write_3mf(w),
        })
    }

    fn write_stl_binary(&self, w: &mut dyn Write, count: u32) -> std::io::Result<()> {
        let mut header = [b' '; 80];
        let title = b"binary STL written by sdfray";
        header[..title.len()].copy_from_slice(title);
        w.write_all(&header)?;
        w.write_all(&count.to_le_bytes())?;
        let mut record = [0u8; 50];
        for &t in &self.triangles {
            let normal = self.normal(t);
            let points = [normal]
                .into_iter()
                .chain(t.map(|i| self.vertices[i as usize]));
            for (p, slot) in points.zip(record.chunks_exact_mut(12)) {
                for (c, bytes) in p.to_array().iter().zip(slot.chunks_exact_mut(4)) {
                    bytes.copy_from_slice(&c.to_le_bytes());
                }
            }
            // The two attribute bytes stay 0.
            w.write_all(&record)?;
        }
        Ok(())
    }

    fn write_stl_ascii(&self, w: &mut dyn Write) -> std::io::Result<()> {
        writeln!(w, "solid sdfray")?;
        for &t in &self.triangles {
            let n = self.normal(t);
            writeln!(w, "  facet normal {:e} {:e} {:e}", n.x, n.y, n.z)?;
            writeln!(w, "    outer loop")?;
            for i in t {
                let p = self.vertices[i as usize];
                writeln!(w, "      vertex {:e} {:e} {:e}", p.x, p.y, p.z)?;
            }
            writeln!(w, "    endloop")?;
            writeln!(w, "  endfacet")?;
        }
        writeln!(w, "endsolid sdfray")
    }

    fn write_obj(&self, w: &mut dyn Write) -> std::io::Result<()> {
        writeln!(w, "# written by sdfray")?;
        writeln!(
            w,
            "# {} vertices, {} triangles",
            self.vertices.len(),
            self.triangles.len()
        )?;
        for p in &self.vertices {
            writeln!(w, "v {} {} {}", p.x, p.y, p.z)?;
        }
        for t in &self.triangles {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    }

    fn write_ply(&self, w: &mut dyn Write, count: u32) -> std::io::Result<()> {
        write!(
            w,
            "ply\nformat binary_little_endian 1.0\ncomment written by sdfray\n\
             element vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
             element face {count}\nproperty list uchar int vertex_indices\nend_header\n",
            self.vertices.len()
        )?;
        for p in &self.vertices {
            let mut bytes = [0u8; 12];
            for (c, slot) in p.to_array().iter().zip(bytes.chunks_exact_mut(4)) {
                slot.copy_from_slice(&c.to_le_bytes());
            }
            w.write_all(&bytes)?;
        }
        for t in &self.triangles {
            let mut bytes = [3u8; 13];
            for (&i, slot) in t.iter().zip(bytes[1..].chunks_exact_mut(4)) {
                // Below the vertex count, itself checked to fit an i32.
                slot.copy_from_slice(&(i as i32).to_le_bytes());
            }
            w.write_all(&bytes)?;
        }
        Ok(())
    }

    /// The lengths of a `.glb` file's JSON chunk, binary chunk and whole,
    /// for this mesh's JSON `json`; `None` past the format's 32-bit lengths.
    fn glb_lengths(&self, json: &str) -> Option<(u32, u32, u32)> {
        let pad = |n: u64| n.div_ceil(4) * 4;
        let json = pad(json.len() as u64);
        let bin = pad(self.vertices.len() as u64 * 12 + self.index_bytes());
        let total = 12 + 8 + json + if bin > 0 { 8 + bin } else { 0 };
        Some((
            u32::try_from(json).ok()?,
            u32::try_from(bin).ok()?,
            u32::try_from(total).ok()?,
        ))
    }

    fn glb_length(&self) -> Option<u32> {
        self.glb_lengths(&self.glb_json()).map(|(_, _, t)| t)
    }

    /// Bytes of the index buffer: 16-bit indices up to 65,535 vertices
    /// (65,535 itself being the primitive restart value), 32-bit beyond.
    fn index_bytes(&self) -> u64 {
        let size = if self.vertices.len() <= 65_535 { 2 } else { 4 };
        self.triangles.len() as u64 * 3 * size
    }

    fn glb_json(&self) -> String {
        if self.is_empty() {
            return r#"{"asset":{"version":"2.0","generator":"sdfray"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{}]}"#.into();
        }
        let b = self.bounds();
        let positions = self.vertices.len() as u64 * 12;
        let (component, size) = if self.vertices.len() <= 65_535 {
            (5123, 2)
        } else {
            (5125, 4)
        };
        let indices = self.triangles.len() as u64 * 3 * size;
        format!(
            concat!(
                r#"{{"asset":{{"version":"2.0","generator":"sdfray"}},"scene":0,"scenes":[{{"nodes":[0]}}],"#,
                r#""nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1,"mode":4}}]}}],"#,
                r#""accessors":[{{"bufferView":0,"componentType":5126,"count":{v},"type":"VEC3","min":[{x0},{y0},{z0}],"max":[{x1},{y1},{z1}]}},"#,
                r#"{{"bufferView":1,"componentType":{component},"count":{i},"type":"SCALAR"}}],"#,
                r#""bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{pb},"target":34962}},"#,
                r#"{{"buffer":0,"byteOffset":{pb},"byteLength":{ib},"target":34963}}],"#,
                r#""buffers":[{{"byteLength":{total}}}]}}"#
            ),
            v = self.vertices.len(),
            x0 = json_number(b.min.x),
            y0 = json_number(b.min.y),
            z0 = json_number(b.min.z),
            x1 = json_number(b.max.x),
            y1 = json_number(b.max.y),
            z1 = json_number(b.max.z),
            component = component,
            i = self.triangles.len() * 3,
            pb = positions,
            ib = indices,
            total = (positions + indices).div_ceil(4) * 4,
        )
    }

    fn write_glb(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let json = self.glb_json();
        let (json_len, bin_len, total) = self
            .glb_lengths(&json)
            .ok_or_else(|| std::io::Error::other("too large for glTF binary"))?;
        w.write_all(b"glTF")?;
        w.write_all(&2u32.to_le_bytes())?;
        w.write_all(&total.to_le_bytes())?;
        w.write_all(&json_len.to_le_bytes())?;
        w.write_all(b"JSON")?;
        w.write_all(json.as_bytes())?;
        w.write_all(&b"   "[..json_len as usize - json.len()])?;
        if bin_len == 0 {
            return Ok(());
        }
        w.write_all(&bin_len.to_le_bytes())?;
        w.write_all(b"BIN\0")?;
        let mut buf = Vec::with_capacity(1 << 16);
        for p in &self.vertices {
            for c in p.to_array() {
                buf.extend_from_slice(&c.to_le_bytes());
            }
            if buf.len() >= 1 << 16 {
                w.write_all(&buf)?;
                buf.clear();
            }
        }
        let short = self.vertices.len() <= 65_535;
        for &i in self.triangles.iter().flatten() {
            if short {
                buf.extend_from_slice(&(i as u16).to_le_bytes());
            } else {
                buf.extend_from_slice(&i.to_le_bytes());
            }
            if buf.len() >= 1 << 16 {
                w.write_all(&buf)?;
                buf.clear();
            }
        }
        let written = self.vertices.len() as u64 * 12 + self.index_bytes();
        buf.resize(buf.len() + (u64::from(bin_len) - written) as usize, 0);
        w.write_all(&buf)
    }

    fn write_3mf(&self, w: &mut dyn Write) -> std::io::Result<()> {
        use zip::write::SimpleFileOptions;
        let mut model = String::with_capacity(64 * (self.vertices.len() + self.triangles.len()));
        model.push_str(concat!(
            r#"<?xml version="1.0" encoding="UTF-8"?>"#,
            "\n",
            r#"<model unit="millimeter" xml:lang="en-US" xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02">"#,
            "\n",
            r#"<metadata name="Application">sdfray</metadata>"#,
            "\n<resources>\n",
            r#"<object id="1" type="model"><mesh><vertices>"#,
            "\n"
        ));
        use std::fmt::Write as _;
        for p in &self.vertices {
            let _ = writeln!(model, r#"<vertex x="{}" y="{}" z="{}"/>"#, p.x, p.y, p.z);
        }
        model.push_str("</vertices><triangles>\n");
        for t in &self.triangles {
            let _ = writeln!(
                model,
                r#"<triangle v1="{}" v2="{}" v3="{}"/>"#,
                t[0], t[1], t[2]
            );
        }
        model.push_str(concat!(
            "</triangles></mesh></object>\n</resources>\n",
            r#"<build><item objectid="1"/></build>"#,
            "\n</model>\n"
        ));
        let types = concat!(
            r#"<?xml version="1.0" encoding="UTF-8"?>"#,
            "\n",
            r#"<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">"#,
            r#"<Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>"#,
            r#"<Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>"#,
            "</Types>\n"
        );
        let rels = concat!(
            r#"<?xml version="1.0" encoding="UTF-8"?>"#,
            "\n",
            r#"<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">"#,
            r#"<Relationship Target="/3D/3dmodel.model" Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>"#,
            "</Relationships>\n"
        );
        let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
        let options = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .large_file(model.len() as u64 >= u64::from(u32::MAX));
        for (name, text) in [
            ("[Content_Types].xml", types),
            ("_rels/.rels", rels),
            ("3D/3dmodel.model", model.as_str()),
        ] {
            zip.start_file(name, options)
                .map_err(std::io::Error::other)?;
            zip.write_all(text.as_bytes())?;
        }
        let bytes = zip.finish().map_err(std::io::Error::other)?.into_inner();
        w.write_all(&bytes)
    }
}

/// A finite f32 as a JSON number (the shortest decimal that reads back).
fn json_number(x: f32) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "0".into()
    }
}
