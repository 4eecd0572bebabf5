//! Which files a scene may refer to: those under the scene's own folder, or
//! under a folder the user allows. A scene file is input like any other; it
//! must not be able to read `/home/me/.ssh/id_ed25519` or `../../secrets`
//! through a `vm` node.

use crate::error::SceneError;
use std::fs::File;
use std::path::{Component, Path, PathBuf};

/// What a scene refers to a file from, for errors.
pub(crate) struct Reference<'a> {
    /// The scene file, as named in errors.
    pub file: &'a str,
    /// The node, e.g. `shape.children[1]`.
    pub node_path: &'a str,
    /// The node type, e.g. `vm`.
    pub node: &'static str,
    /// The path as the scene writes it.
    pub written: &'a str,
}

/// A file a scene may read: its path resolved and checked, and the folders
/// it was checked against.
pub(crate) struct Allowed {
    /// The file, `..` and symbolic links resolved.
    pub path: PathBuf,
    roots: Vec<PathBuf>,
    base: PathBuf,
}

impl Allowed {
    /// Opens the file (a regular one) and checks again, on the opened file,
    /// that it lies under an allowed folder: a folder on its path replaced by
    /// a symbolic link between the check and the open is caught here. The
    /// second check reads where the open really led (`/proc/self/fd`); where
    /// the system has no such record, the first check stands alone.
    pub(crate) fn open(&self, at: &Reference<'_>) -> Result<File, SceneError> {
        let file = sdfray_shape::files::open_regular(&self.path).map_err(|e| SceneError::Io {
            path: self.path.clone(),
            message: format!("cannot read the file: {e}"),
        })?;
        if let Some(real) = opened_path(&file) {
            if !self.roots.iter().any(|root| real.starts_with(root)) {
                return Err(SceneError::Refused {
                    file: at.file.to_string(),
                    node_path: at.node_path.to_string(),
                    reference: at.written.to_string(),
                    resolved: real,
                    folder: self.base.clone(),
                });
            }
        }
        Ok(file)
    }
}

/// Where an open file really is, when the system keeps that record.
fn opened_path(file: &File) -> Option<PathBuf> {
    #[cfg(target_os = "linux")]
    {
        use std::os::fd::AsRawFd;
        std::fs::read_link(format!("/proc/self/fd/{}", file.as_raw_fd())).ok()
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = file;
        None
    }
}

/// `full` (a file a scene refers to) resolved, `..` and symbolic links
/// included, once checked to lie under `base_dir` or one of `allow`.
///
/// # Errors
/// [`SceneError::Refused`] for a file outside every allowed folder,
/// [`SceneError::Io`] for a file that does not exist (inside them) or an
/// allowed folder that cannot be resolved.
pub(crate) fn check(
    full: &Path,
    base_dir: &Path,
    allow: &[PathBuf],
    at: &Reference<'_>,
) -> Result<Allowed, SceneError> {
    let folder = |dir: &Path, what: &str| {
        dir.canonicalize().map_err(|e| SceneError::Io {
            path: dir.to_path_buf(),
            message: format!(
                "cannot resolve {what} (for the `{}` file of {} in {}): {e}",
                at.node, at.node_path, at.file
            ),
        })
    };
    let base = folder(base_dir, "the scene's folder")?;
    let mut roots = vec![base.clone()];
    for dir in allow {
        roots.push(folder(dir, "an allowed folder")?);
    }
    let (resolved, missing) = match full.canonicalize() {
        Ok(p) => (p, None),
        Err(e) => (resolve_missing(full), Some(e)),
    };
    if !roots.iter().any(|root| resolved.starts_with(root)) {
        return Err(SceneError::Refused {
            file: at.file.to_string(),
            node_path: at.node_path.to_string(),
            reference: at.written.to_string(),
            resolved,
            folder: base,
        });
    }
    match missing {
        // Not read through a path that did not resolve: it could name
        // another file by the time it is opened.
        Some(e) => Err(SceneError::Io {
            path: full.to_path_buf(),
            message: format!(
                "cannot read the file: {e} (the `{}` file of {} in {})",
                at.node, at.node_path, at.file
            ),
        }),
        None => Ok(Allowed {
            path: resolved,
            roots,
            base,
        }),
    }
}

/// Where a path that does not exist would be: its longest existing ancestor
/// resolved, then the rest with `.` and `..` taken lexically.
fn resolve_missing(full: &Path) -> PathBuf {
    let absolute = if full.is_absolute() {
        full.to_path_buf()
    } else {
        std::env::current_dir()
            .unwrap_or_else(|_| PathBuf::from("/"))
            .join(full)
    };
    let clean = lexical(&absolute);
    for ancestor in clean.ancestors().skip(1) {
        if let Ok(real) = ancestor.canonicalize() {
            let rest = clean.strip_prefix(ancestor).unwrap_or(Path::new(""));
            return lexical(&real.join(rest));
        }
    }
    clean
}

/// `.` dropped and `..` taken as the parent, without reading the disk.
fn lexical(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder on the checked path swapped for a link to a folder outside,
    /// after the check and before the open: the open refuses it.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_folder_swapped_after_the_check_is_refused_at_the_open() {
        let root = std::env::temp_dir().join(format!("sdfray-access-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let scene_dir = root.join("scene");
        let outside = root.join("outside");
        std::fs::create_dir_all(scene_dir.join("models")).unwrap();
        std::fs::create_dir_all(&outside).unwrap();
        std::fs::write(scene_dir.join("models/m.vm"), "_0 var-x\n").unwrap();
        std::fs::write(outside.join("m.vm"), "secret\n").unwrap();
        let at = Reference {
            file: "scene.toml",
            node_path: "shape",
            node: "vm",
            written: "models/m.vm",
        };
        let full = scene_dir.join("models/m.vm");
        let allowed = check(&full, &scene_dir, &[], &at).unwrap();
        assert!(allowed.open(&at).is_ok());
        // The swap.
        std::fs::rename(scene_dir.join("models"), root.join("models-old")).unwrap();
        std::os::unix::fs::symlink(&outside, scene_dir.join("models")).unwrap();
        let got = allowed.open(&at);
        let _ = std::fs::remove_dir_all(&root);
        match got {
            Err(SceneError::Refused { resolved, .. }) => {
                assert!(resolved.ends_with("outside/m.vm"), "{resolved:?}");
            }
            other => panic!("{:?}", other.map(|_| ())),
        }
    }

    #[test]
    fn lexical_paths_drop_dots_and_climb() {
        assert_eq!(lexical(Path::new("/a/./b/../c")), PathBuf::from("/a/c"));
        assert_eq!(lexical(Path::new("/a/../../x")), PathBuf::from("/x"));
    }
}
