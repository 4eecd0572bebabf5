//! Mesh files: binary and ASCII STL, OBJ and binary little-endian PLY,
//! chosen by extension ([`MeshFormat::from_path`]) or by name. Writes are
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
}

impl MeshFormat {
    /// Every format.
    pub const ALL: [MeshFormat; 4] = [
        MeshFormat::StlBinary,
        MeshFormat::StlAscii,
        MeshFormat::Obj,
        MeshFormat::Ply,
    ];

    /// The format of a file name: `.stl` (binary), `.obj` or `.ply`, any case.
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
}
