//! Files: PNG (8-bit sRGB), EXR and NPY (f32 depth), JSON (statistics).
//!
//! Every file is written atomically: into a temporary file in the target's
//! folder, flushed, then renamed over the target. If anything fails the
//! temporary file is removed, so no partial file is ever left at the path,
//! and an existing file there is left as it was; a file replaced keeps its
//! permissions. [`all_or_nothing`] extends this to a set of files.

use crate::{Canvas, RenderError};
use std::cell::RefCell;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

fn io_error(path: &Path, e: impl std::fmt::Display) -> RenderError {
    RenderError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// A file written to a temporary file beside its target, not yet renamed
/// over it (see [`all_or_nothing`]). Dropping it removes the temporary file.
struct Staged {
    tmp: tempfile::NamedTempFile,
    path: PathBuf,
}

impl Staged {
    fn commit(self) -> Result<(), RenderError> {
        let path = self.path;
        self.tmp
            .persist(&path)
            .map_err(|e| io_error(&path, e.error))?;
        Ok(())
    }
}

thread_local! {
    /// Files written inside [`all_or_nothing`] on this thread, waiting.
    static STAGED: RefCell<Option<Vec<Staged>>> = const { RefCell::new(None) };
}

/// Runs `write`, in which every file this module writes (on this thread) is
/// only staged; when `write` succeeds all of them are renamed into place,
/// and when it fails none is and their temporary files are removed. So a
/// set of outputs appears together or not at all (a rename itself failing
/// half way, which needs the folder to change under us, can still leave the
/// first ones in place).
pub fn all_or_nothing<T>(write: impl FnOnce() -> Result<T, RenderError>) -> Result<T, RenderError> {
    /// Puts back the staging list of an enclosing call when dropped, also
    /// when `write` panics (the files staged here are then removed).
    struct Restore(Option<Vec<Staged>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let outer = self.0.take();
            STAGED.with(|s| *s.borrow_mut() = outer);
        }
    }
    let restore = Restore(STAGED.with(|s| s.borrow_mut().replace(Vec::new())));
    let result = write();
    let staged = STAGED.with(|s| s.borrow_mut().take());
    drop(restore);
    let value = result?;
    let mut files = staged.unwrap_or_default();
    // Inside another such call, the files wait for that one.
    STAGED.with(|s| {
        if let Some(outer) = s.borrow_mut().as_mut() {
            outer.append(&mut files);
        }
    });
    for file in files {
        file.commit()?;
    }
    Ok(value)
}

/// Writes `path` through `write`, atomically (see the module documentation),
/// keeping the permissions of a file it replaces.
pub fn write_atomically<F>(path: &Path, write: F) -> Result<(), RenderError>
where
    F: FnOnce(&mut BufWriter<&mut File>) -> Result<(), RenderError>,
{
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if path.file_name().is_none() {
        return Err(io_error(path, "not a file name"));
    }
    if path.is_dir() {
        return Err(io_error(path, "is a directory"));
    }
    let mut tmp = tempfile::Builder::new()
        .prefix(".sdfray-")
        .suffix(".part")
        .tempfile_in(dir)
        .map_err(|e| {
            io_error(
                path,
                format!("cannot create a file in {}: {e}", dir.display()),
            )
        })?;
    {
        let mut w = BufWriter::new(tmp.as_file_mut());
        write(&mut w)?;
        w.flush().map_err(|e| io_error(path, e))?;
    }
    sdfray_shape::files::set_replacement_permissions(tmp.path(), path)
        .map_err(|e| io_error(path, e))?;
    let staged = Staged {
        tmp,
        path: path.to_path_buf(),
    };
    let waiting = STAGED.with(|s| match s.borrow_mut().as_mut() {
        Some(list) => {
            list.push(staged);
            None
        }
        None => Some(staged),
    });
    match waiting {
        Some(staged) => staged.commit(),
        None => Ok(()),
    }
}

/// Writes an 8-bit RGB PNG.
pub fn write_png(path: &Path, canvas: &Canvas) -> Result<(), RenderError> {
    use image::ImageEncoder;
    let bytes = canvas.as_bytes();
    write_atomically(path, |w| {
        image::codecs::png::PngEncoder::new(w)
            .write_image(
                &bytes,
                canvas.width,
                canvas.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| io_error(path, e))
    })
}

/// The header of a version 1.0 `.npy` file for a C-order `<f4` array of
/// `shape`, padded with spaces so the data starts at a multiple of 64 bytes.
#[must_use]
pub fn npy_header(shape: &[usize]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut dict = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
    // magic (6) + version (2) + header length (2) + dict + '\n'
    let unpadded = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    dict.push('\n');
    let mut out = Vec::with_capacity(10 + dict.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// Writes a `height × width` f32 array as `.npy`.
pub fn write_npy(path: &Path, width: u32, height: u32, data: &[f32]) -> Result<(), RenderError> {
    write_atomically(path, |w| {
        let mut write = || -> std::io::Result<()> {
            w.write_all(&npy_header(&[height as usize, width as usize]))?;
            for v in data {
                w.write_all(&v.to_le_bytes())?;
            }
            Ok(())
        };
        write().map_err(|e| io_error(path, e))
    })
}

/// Writes a `width × height` f32 image as OpenEXR with one channel `Z`.
pub fn write_exr(path: &Path, width: u32, height: u32, data: &[f32]) -> Result<(), RenderError> {
    use exr::prelude::*;
    let w = width as usize;
    let channels = SpecificChannels::build()
        .with_channel("Z")
        .with_pixel_fn(|p: Vec2<usize>| (data[p.y() * w + p.x()],));
    let image = Image::from_channels((width as usize, height as usize), channels);
    write_atomically(path, |out| {
        image
            .write()
            .to_buffered(out)
            .map_err(|e| io_error(path, e))
    })
}

/// Writes depth by the file's extension: `.exr` or `.npy`.
pub fn write_depth(path: &Path, width: u32, height: u32, data: &[f32]) -> Result<(), RenderError> {
    match DepthFormat::from_path(path)? {
        DepthFormat::Exr => write_exr(path, width, height, data),
        DepthFormat::Npy => write_npy(path, width, height, data),
    }
}

/// The formats depth is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DepthFormat {
    Exr,
    Npy,
}

impl DepthFormat {
    /// The format a path's extension names.
    pub fn from_path(path: &Path) -> Result<DepthFormat, RenderError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("exr") => Ok(DepthFormat::Exr),
            Some("npy") => Ok(DepthFormat::Npy),
            _ => Err(RenderError::UnknownFormat {
                path: path.to_path_buf(),
                expected: "a .exr or .npy file",
            }),
        }
    }
}

/// Checks that a path names a PNG file.
pub fn check_png_path(path: &Path) -> Result<(), RenderError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref() == Some("png") {
        Ok(())
    } else {
        Err(RenderError::UnknownFormat {
            path: path.to_path_buf(),
            expected: "a .png file",
        })
    }
}

/// Writes a value as pretty JSON with a final newline.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), RenderError> {
    write_atomically(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(|e| io_error(path, e))?;
        w.write_all(b"\n").map_err(|e| io_error(path, e))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_padded_to_64_bytes() {
        for shape in [[1usize, 1], [48, 64], [16384, 4096]] {
            let h = npy_header(&shape);
            assert_eq!(h.len() % 64, 0);
            assert_eq!(&h[..8], b"\x93NUMPY\x01\x00");
            let len = u16::from_le_bytes([h[8], h[9]]) as usize;
            assert_eq!(len + 10, h.len());
            let text = std::str::from_utf8(&h[10..]).unwrap();
            assert!(text.ends_with('\n'));
            assert!(text.contains(&format!("'shape': ({}, {})", shape[0], shape[1])));
        }
    }

    #[test]
    fn a_set_of_files_appears_together_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
        std::fs::write(&a, "old\n").unwrap();
        // The second write fails: the first is not renamed into place.
        let e = all_or_nothing(|| {
            write_json(&a, &1)?;
            write_json(&b, &2)?;
            Err::<(), _>(io_error(&b, "failed on purpose"))
        })
        .unwrap_err();
        assert!(e.to_string().contains("failed on purpose"), "{e}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old\n");
        assert!(!b.exists());
        // Only the old file is left (no temporary files).
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // Both succeed: both are there.
        all_or_nothing(|| {
            write_json(&a, &1)?;
            write_json(&b, &2)
        })
        .unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "1\n");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "2\n");
    }

    #[test]
    fn nested_sets_wait_for_the_outer_one_and_a_panic_stages_nothing_after() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
        let e = all_or_nothing(|| {
            all_or_nothing(|| write_json(&a, &1))?;
            Err::<(), _>(io_error(&b, "failed on purpose"))
        });
        assert!(e.is_err());
        assert!(
            !a.exists(),
            "the inner set was committed before the outer one failed"
        );
        let panicked = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            all_or_nothing(|| -> Result<(), RenderError> {
                write_json(&a, &1)?;
                panic!("on purpose")
            })
        }));
        assert!(panicked.is_err());
        assert!(!a.exists());
        // Writes on this thread land at once again.
        write_json(&b, &2).unwrap();
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "2\n");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[cfg(unix)]
    #[test]
    fn replacing_a_file_keeps_its_permissions() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("private.json");
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        write_json(&path, &1).unwrap();
        assert_eq!(mode(&path), 0o644);
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_json(&path, &2).unwrap();
        assert_eq!(mode(&path), 0o600);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "2\n");
    }

    #[test]
    fn npy_round_trips_its_values() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.npy");
        let data = [1.0f32, f32::INFINITY, -2.5, 0.0, 3.0, 4.0];
        write_npy(&path, 3, 2, &data).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let body = &bytes[bytes.len() - 24..];
        let back: Vec<f32> = body
            .chunks(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        assert_eq!(back, data);
        assert_eq!((bytes.len() - 24) % 64, 0);
    }

    #[test]
    fn exr_round_trips_its_values() {
        use exr::prelude::*;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.exr");
        let data: Vec<f32> = (0..12)
            .map(|i| {
                if i == 5 {
                    f32::INFINITY
                } else {
                    i as f32 * 0.5
                }
            })
            .collect();
        write_exr(&path, 4, 3, &data).unwrap();
        let image = read()
            .no_deep_data()
            .largest_resolution_level()
            .specific_channels()
            .required("Z")
            .collect_pixels(
                |res, _| vec![0.0f32; res.width() * res.height()],
                |buf, pos, (z,): (f32,)| buf[pos.y() * 4 + pos.x()] = z,
            )
            .first_valid_layer()
            .all_attributes()
            .from_file(&path)
            .unwrap();
        assert_eq!(image.layer_data.channel_data.pixels, data);
    }

    #[test]
    fn failed_writes_leave_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.png");
        let r = write_atomically(&path, |_| Err(RenderError::InvalidOption("stop".into())));
        assert!(r.is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        let missing = dir.path().join("no/such/dir/out.png");
        assert!(write_png(&missing, &Canvas::new(2, 2, [0; 3])).is_err());
        assert!(!missing.exists());
    }

    #[test]
    fn formats_follow_extensions() {
        assert_eq!(
            DepthFormat::from_path(Path::new("a.EXR")).unwrap(),
            DepthFormat::Exr
        );
        assert_eq!(
            DepthFormat::from_path(Path::new("a.npy")).unwrap(),
            DepthFormat::Npy
        );
        assert!(DepthFormat::from_path(Path::new("a.png")).is_err());
        assert!(check_png_path(Path::new("x/y.png")).is_ok());
        assert!(check_png_path(Path::new("x/y.jpg")).is_err());
    }
}
