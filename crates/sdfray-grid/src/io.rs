//! Grid files: the `.sdfgrid` format (every level of a pyramid) and NumPy
//! `.npy` arrays (one level, f32). Writes are atomic: a temporary file in the
//! destination's directory, renamed over the destination when complete.
//!
//! # The `.sdfgrid` format, version 1 (all numbers little-endian)
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 8 | magic `SDFGRID\0` |
//! | 8 | 4 | version, u32 = 1 |
//! | 12 | 4 | storage, u32: 0 = f32, 1 = f16, 2 = u16, 3 = u8 |
//! | 16 | 4 | clamp k in voxels, f32 (`+inf`: unclamped, floats only) |
//! | 20 | 4 | level count L, u32, 1 to 16 |
//! | 24 | 12 | level-0 nodes nx, ny, nz, u32 each, ≥ 2 |
//! | 36 | 12 | box min, f32 × 3 |
//! | 48 | 12 | box max, f32 × 3 (= min + (n − 1)·h) |
//! | 60 | 4 | reserved, 0 |
//! | 64 | 24·L | per level: nx, ny, nz (u32 × 3), voxel size h (f32), data bytes (u64) |
//! | 64 + 24·L | … | each level's node values in order, x fastest (`i + nx·(j + ny·k)`) |
//!
//! Fixed-point values are offset binary: code + 128 (u8) or code + 32768
//! (u16), the code counting steps of `k·h / 127` (u8) or `k·h / 32767` (u16).
//! Level `L + 1` has `⌈(n − 1)/2⌉ + 1` nodes per axis, twice the voxel size
//! and the same origin. A reader checks every field, the sizes against the
//! file's length, and that float values are finite.

use crate::error::{GridError, Result};
use crate::grid::{Grid, MAX_NODES};
use crate::mips::{GridMips, MAX_LEVELS};
use crate::storage::{Samples, Storage};
use glam::Vec3;
use std::io::{Read, Write};
use std::path::Path;

/// The magic bytes of `.sdfgrid` files.
pub const MAGIC: [u8; 8] = *b"SDFGRID\0";
/// The version written.
pub const VERSION: u32 = 1;
const HEADER_BYTES: usize = 64;
const LEVEL_BYTES: usize = 24;

/// Writes `bytes` produced by `write` to `path` atomically, keeping the
/// permissions of a file it replaces ([`sdfray_shape::files::write_atomic`]).
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    sdfray_shape::files::write_atomic(path, write).map_err(|e| GridError::io(path, e))
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_bits(u32_at(b, at))
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from(u32_at(b, at)) | (u64::from(u32_at(b, at + 4)) << 32)
}

impl GridMips {
    /// Writes every level to a `.sdfgrid` file (see the module documentation).
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        write_atomic(path.as_ref(), |w| self.write_to(w))
    }

    /// The bytes of the `.sdfgrid` file [`GridMips::write`] writes.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.memory_bytes() + HEADER_BYTES);
        self.write_to(&mut out)
            .expect("writing to memory does not fail");
        out
    }

    /// Writes the `.sdfgrid` bytes to `w`.
    fn write_to(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let fine = self.fine();
        let b = fine.bounds();
        let mut header = Vec::with_capacity(HEADER_BYTES + LEVEL_BYTES * self.level_count());
        header.extend_from_slice(&MAGIC);
        header.extend_from_slice(&VERSION.to_le_bytes());
        header.extend_from_slice(&fine.storage().tag().to_le_bytes());
        header.extend_from_slice(&fine.clamp_voxels().to_le_bytes());
        header.extend_from_slice(&(self.level_count() as u32).to_le_bytes());
        for n in fine.dims() {
            header.extend_from_slice(&(n as u32).to_le_bytes());
        }
        for v in [b.min, b.max] {
            for c in v.to_array() {
                header.extend_from_slice(&c.to_le_bytes());
            }
        }
        header.extend_from_slice(&0u32.to_le_bytes());
        for level in self.levels() {
            for n in level.dims() {
                header.extend_from_slice(&(n as u32).to_le_bytes());
            }
            header.extend_from_slice(&level.voxel().to_le_bytes());
            let bytes = (level.node_count() * level.storage().bytes_per_value()) as u64;
            header.extend_from_slice(&bytes.to_le_bytes());
        }
        w.write_all(&header)?;
        for level in self.levels() {
            w.write_all(&level.samples().to_le_bytes())?;
        }
        Ok(())
    }

    /// Reads a `.sdfgrid` file, checking it (see the module documentation).
    pub fn read(path: impl AsRef<Path>) -> Result<GridMips> {
        let path = path.as_ref();
        let mut file =
            sdfray_shape::files::open_regular(path).map_err(|e| GridError::io(path, e))?;
        let file_len = file.metadata().map_err(|e| GridError::io(path, e))?.len();
        GridMips::read_from(&mut file, file_len, path)
    }

    /// Reads the bytes of a `.sdfgrid` file ([`GridMips::to_bytes`]),
    /// checking them as [`GridMips::read`] checks a file; errors name
    /// `label` as the file.
    pub fn from_bytes(bytes: &[u8], label: impl AsRef<Path>) -> Result<GridMips> {
        GridMips::read_from(&mut &bytes[..], bytes.len() as u64, label.as_ref())
    }

    /// Reads `file_len` bytes of a `.sdfgrid` file from `file`.
    fn read_from(file: &mut dyn Read, file_len: u64, path: &Path) -> Result<GridMips> {
        let corrupt = |why: String| GridError::corrupt(path, why);
        if file_len < HEADER_BYTES as u64 {
            return Err(corrupt(format!(
                "{file_len} bytes is too short for an .sdfgrid header"
            )));
        }
        let mut h = [0u8; HEADER_BYTES];
        file.read_exact(&mut h)
            .map_err(|e| GridError::io(path, e))?;
        if h[..8] != MAGIC {
            return Err(corrupt("not an .sdfgrid file (bad magic)".into()));
        }
        let version = u32_at(&h, 8);
        if version != VERSION {
            return Err(corrupt(format!(
                "unsupported .sdfgrid version {version} (this reader knows {VERSION})"
            )));
        }
        let storage = Storage::from_tag(u32_at(&h, 12))
            .ok_or_else(|| corrupt(format!("unknown storage tag {}", u32_at(&h, 12))))?;
        let k = f32_at(&h, 16);
        crate::storage::check_clamp(storage, k).map_err(|e| corrupt(e.to_string()))?;
        let levels = u32_at(&h, 20) as usize;
        if levels == 0 || levels > MAX_LEVELS {
            return Err(corrupt(format!(
                "level count {levels} is not in 1..={MAX_LEVELS}"
            )));
        }
        let dims0 = [u32_at(&h, 24), u32_at(&h, 28), u32_at(&h, 32)].map(|n| n as usize);
        let min = Vec3::new(f32_at(&h, 36), f32_at(&h, 40), f32_at(&h, 44));
        let max = Vec3::new(f32_at(&h, 48), f32_at(&h, 52), f32_at(&h, 56));
        if !min.is_finite() || !max.is_finite() || !max.cmpgt(min).all() {
            return Err(corrupt(format!(
                "box [{min}, {max}] is not finite and non-empty"
            )));
        }
        let table_len = LEVEL_BYTES * levels;
        if file_len < (HEADER_BYTES + table_len) as u64 {
            return Err(corrupt("the file ends inside the level table".into()));
        }
        let mut table = vec![0u8; table_len];
        file.read_exact(&mut table)
            .map_err(|e| GridError::io(path, e))?;
        let mut expected = (HEADER_BYTES + table_len) as u64;
        let mut entries = Vec::with_capacity(levels);
        for l in 0..levels {
            let at = l * LEVEL_BYTES;
            let dims = [
                u32_at(&table, at),
                u32_at(&table, at + 4),
                u32_at(&table, at + 8),
            ]
            .map(|n| n as u64);
            let voxel = f32_at(&table, at + 12);
            let bytes = u64_at(&table, at + 16);
            if dims.iter().any(|&n| n < 2) {
                return Err(corrupt(format!(
                    "level {l}: {}×{}×{} nodes (at least 2 per axis)",
                    dims[0], dims[1], dims[2]
                )));
            }
            let nodes = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
            if nodes > MAX_NODES {
                return Err(corrupt(format!(
                    "level {l}: {nodes} nodes is over the limit of {MAX_NODES}"
                )));
            }
            if bytes != nodes * storage.bytes_per_value() as u64 {
                return Err(corrupt(format!(
                    "level {l}: {bytes} data bytes for {nodes} {storage} values"
                )));
            }
            if !(voxel.is_finite() && voxel > 0.0) {
                return Err(corrupt(format!(
                    "level {l}: voxel size {voxel} is not a positive number"
                )));
            }
            expected += bytes;
            entries.push((dims.map(|n| n as usize), voxel, bytes as usize));
        }
        if entries[0].0 != dims0 {
            return Err(corrupt(
                "level 0's node counts differ from the header's".into(),
            ));
        }
        let voxel0 = entries[0].1;
        for a in 0..3 {
            let h_axis = (max[a] - min[a]) / (dims0[a] - 1) as f32;
            if (h_axis - voxel0).abs() > 1e-4 * voxel0 {
                return Err(corrupt(format!(
                    "box and node counts give a voxel size of {h_axis} on axis {a}, the level table says {voxel0}"
                )));
            }
        }
        if expected != file_len {
            return Err(corrupt(format!(
                "the header describes {expected} bytes but the file has {file_len}"
            )));
        }
        let mut grids = Vec::with_capacity(levels);
        for (l, (dims, voxel, bytes)) in entries.into_iter().enumerate() {
            let mut data = vec![0u8; bytes];
            file.read_exact(&mut data)
                .map_err(|e| GridError::io(path, e))?;
            let samples = Samples::from_le_bytes(storage, &data);
            let grid = Grid::from_samples(min, voxel, dims, storage, k, samples)
                .map_err(|e| corrupt(format!("level {l}: {e}")))?;
            grids.push(grid);
        }
        GridMips::from_levels(grids).map_err(|e| corrupt(e.to_string()))
    }
}

impl Grid {
    /// Writes the decoded node values as a NumPy `.npy` f32 array of shape
    /// `(nx, ny, nz)` in C order (`a[i, j, k]` is node `(i, j, k)`).
    pub fn write_npy(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let [nx, ny, nz] = self.dims();
        let values = self.values();
        let dict =
            format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({nx}, {ny}, {nz}), }}");
        // Magic (6) + version (2) + length (2) + dict + padding + '\n' ≡ 0 mod 64.
        let unpadded = 10 + dict.len() + 1;
        let padding = unpadded.div_ceil(64) * 64 - unpadded;
        let mut header = Vec::with_capacity(unpadded + padding);
        header.extend_from_slice(b"\x93NUMPY\x01\x00");
        header.extend_from_slice(&((dict.len() + padding + 1) as u16).to_le_bytes());
        header.extend_from_slice(dict.as_bytes());
        header.extend(std::iter::repeat_n(b' ', padding));
        header.push(b'\n');
        write_atomic(path, |w| {
            w.write_all(&header)?;
            let mut row = Vec::with_capacity(nz * 4);
            for i in 0..nx {
                for j in 0..ny {
                    row.clear();
                    for k in 0..nz {
                        row.extend_from_slice(&values[i + nx * (j + ny * k)].to_le_bytes());
                    }
                    w.write_all(&row)?;
                }
            }
            Ok(())
        })
    }

    /// Reads a 3-D `.npy` array of little-endian f32 (or f64) values, C or
    /// Fortran order, `a[i, j, k]` being node `(i, j, k)` at
    /// `origin + (i, j, k)·voxel`, stored as `storage` clamped to `±k` voxels.
    pub fn read_npy(
        path: impl AsRef<Path>,
        origin: Vec3,
        voxel: f32,
        storage: Storage,
        clamp_voxels: f32,
    ) -> Result<Grid> {
        let path = path.as_ref();
        let corrupt = |why: String| GridError::corrupt(path, why);
        let bytes = sdfray_shape::files::read_regular(path).map_err(|e| GridError::io(path, e))?;
        if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
            return Err(corrupt("not a .npy file (bad magic)".into()));
        }
        let (header_len, start) = match bytes[6] {
            1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
            2 | 3 if bytes.len() >= 12 => (u32_at(&bytes, 8) as usize, 12),
            v => return Err(corrupt(format!("unsupported .npy version {v}"))),
        };
        let data_start = start + header_len;
        if bytes.len() < data_start {
            return Err(corrupt("the file ends inside the .npy header".into()));
        }
        let dict = std::str::from_utf8(&bytes[start..data_start])
            .map_err(|_| corrupt("the .npy header is not text".into()))?;
        let descr = npy_field(dict, "descr")
            .ok_or_else(|| corrupt("the .npy header has no 'descr'".into()))?;
        let item = match descr.trim_matches(|c| c == '\'' || c == '"') {
            "<f4" => 4,
            "<f8" => 8,
            d => {
                return Err(corrupt(format!(
                    "dtype `{}` is not supported (expected little-endian f4 or f8)",
                    sdfray_shape::excerpt(d)
                )))
            }
        };
        let fortran = match npy_field(dict, "fortran_order").map(str::trim) {
            Some("False") => false,
            Some("True") => true,
            _ => {
                return Err(corrupt(
                    "the .npy header has no valid 'fortran_order'".into(),
                ))
            }
        };
        let shape_text = npy_field(dict, "shape")
            .ok_or_else(|| corrupt("the .npy header has no 'shape'".into()))?;
        let shape: Vec<usize> = shape_text
            .trim()
            .trim_start_matches('(')
            .trim_end_matches(')')
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| s.parse::<usize>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| {
                corrupt(format!(
                    "bad shape `{}`",
                    sdfray_shape::excerpt(shape_text.trim())
                ))
            })?;
        if shape.len() != 3 {
            return Err(corrupt(format!(
                "expected a 3-D array, the shape `{}` has {} dimensions",
                sdfray_shape::excerpt(shape_text.trim()),
                shape.len()
            )));
        }
        let dims = [shape[0], shape[1], shape[2]];
        crate::grid::check_grid_size(dims.map(|d| d as u64), 4, u64::MAX)
            .map_err(|e| corrupt(e.to_string()))?;
        let n = dims[0] * dims[1] * dims[2];
        if bytes.len() - data_start != n * item {
            return Err(corrupt(format!(
                "{} data bytes for {n} values of {item} bytes",
                bytes.len() - data_start
            )));
        }
        let data = &bytes[data_start..];
        let read = |idx: usize| -> f32 {
            let at = idx * item;
            if item == 4 {
                f32_at(data, at)
            } else {
                f64::from_bits(u64_at(data, at)) as f32
            }
        };
        let [nx, ny, nz] = dims;
        let mut values = vec![0f32; n];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let src = if fortran {
                        i + nx * (j + ny * k)
                    } else {
                        k + nz * (j + ny * i)
                    };
                    values[i + nx * (j + ny * k)] = read(src);
                }
            }
        }
        Grid::from_values(origin, voxel, dims, &values, storage, clamp_voxels)
            .map_err(|e| corrupt(e.to_string()))
    }
}

/// The text of a field of the .npy header's Python dict literal.
fn npy_field<'a>(dict: &'a str, key: &str) -> Option<&'a str> {
    let at = dict.find(&format!("'{key}'"))?;
    let rest = &dict[at + key.len() + 2..];
    let rest = rest.trim_start().strip_prefix(':')?.trim_start();
    let end = if rest.starts_with('(') {
        rest.find(')')? + 1
    } else {
        rest.find([',', '}'])?
    };
    Some(&rest[..end])
}
