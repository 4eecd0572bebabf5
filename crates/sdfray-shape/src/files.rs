//! Opening input files: one check for every reader of the workspace.

use std::fs::{File, Metadata};
use std::io;
use std::path::Path;

/// Opens `path` for reading when it is a regular file (symbolic links are
/// followed). FIFOs, sockets, devices and folders are refused *before* they
/// are opened, since opening a FIFO blocks until something writes to it; the
/// opened file is checked again in case the path changed in between.
///
/// The error is an [`io::ErrorKind::InvalidInput`] saying what the path is.
pub fn open_regular(path: &Path) -> io::Result<File> {
    check_regular(&std::fs::metadata(path)?)?;
    let file = File::open(path)?;
    check_regular(&file.metadata()?)?;
    Ok(file)
}

/// Reads the whole of a regular file (see [`open_regular`]).
pub fn read_regular(path: &Path) -> io::Result<Vec<u8>> {
    use std::io::Read;
    let mut file = open_regular(path)?;
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Writes what `write` produces to `path` atomically: into a temporary
/// file in the same folder, synced, given the permissions of the file it
/// replaces ([`set_replacement_permissions`]), then renamed into place.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn io::Write) -> io::Result<()>,
) -> io::Result<()> {
    use std::io::Write as _;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::NamedTempFile::new_in(dir)?;
    {
        let mut w = io::BufWriter::new(tmp.as_file_mut());
        write(&mut w)?;
        w.flush()?;
    }
    tmp.as_file().sync_all()?;
    set_replacement_permissions(tmp.path(), path)?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// A byte count for people: `512 bytes`, `3.2 KiB`, `11.3 GiB`; sizes
/// beyond any real memory (`u64::MAX` and the like) read `more than 16 EiB`.
#[must_use]
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    if bytes == u64::MAX {
        return "more than 16 EiB".into();
    }
    if bytes < 1024 {
        return format!("{bytes} bytes");
    }
    let mut value = bytes as f64 / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// Gives `tmp`, a new file about to be renamed over `target`, the
/// permissions `target` has now, or `rw-r--r--` (0644) when there is no file
/// there yet: temporary files are created private (0600), and replacing a
/// file must not change who may read it.
pub fn set_replacement_permissions(tmp: &Path, target: &Path) -> io::Result<()> {
    match std::fs::metadata(target) {
        Ok(meta) if meta.is_file() => std::fs::set_permissions(tmp, meta.permissions()),
        _ => {
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                std::fs::set_permissions(tmp, std::fs::Permissions::from_mode(0o644))
            }
            #[cfg(not(unix))]
            {
                Ok(())
            }
        }
    }
}

fn check_regular(meta: &Metadata) -> io::Result<()> {
    if meta.is_file() {
        return Ok(());
    }
    Err(io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("it is {}, not a regular file", kind(meta)),
    ))
}

fn kind(meta: &Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_block_device() || t.is_char_device() {
            return "a device";
        }
    }
    "a special file"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_are_refused_and_files_open() {
        let dir = std::env::temp_dir();
        let err = open_regular(&dir).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        assert_eq!(err.to_string(), "it is a folder, not a regular file");
        let file = dir.join(format!("sdfray-files-{}.txt", std::process::id()));
        std::fs::write(&file, b"abc").unwrap();
        assert_eq!(read_regular(&file).unwrap(), b"abc");
        std::fs::remove_file(&file).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn replacements_keep_the_permissions_of_the_file_they_replace() {
        use std::os::unix::fs::PermissionsExt;
        let dir = std::env::temp_dir();
        let id = std::process::id();
        let (tmp, target) = (
            dir.join(format!("sdfray-perm-{id}.tmp")),
            dir.join(format!("sdfray-perm-{id}.out")),
        );
        std::fs::write(&tmp, b"new").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        set_replacement_permissions(&tmp, &target).unwrap();
        assert_eq!(mode(&tmp), 0o644);
        std::fs::write(&target, b"old").unwrap();
        std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o600)).unwrap();
        set_replacement_permissions(&tmp, &target).unwrap();
        assert_eq!(mode(&tmp), 0o600);
        std::fs::remove_file(&tmp).unwrap();
        std::fs::remove_file(&target).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused_without_opening_them() {
        let err = open_regular(Path::new("/dev/null")).unwrap_err();
        assert_eq!(err.to_string(), "it is a device, not a regular file");
    }
}
