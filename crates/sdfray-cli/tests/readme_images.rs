//! The README's images are what the code renders now: every image under
//! docs/images is rendered again by `scripts/make_readme_images.sh` with this
//! build into a temporary folder and compared byte for byte (rendering is
//! deterministic: results never depend on the thread count or the CPU's
//! vector width).

use std::path::{Path, PathBuf};
use std::process::Command;

fn pngs(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(pngs(&path));
        } else if path.extension().is_some_and(|e| e == "png") {
            out.push(path);
        }
    }
    out.sort();
    out
}

#[test]
fn readme_images_are_what_the_code_renders() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let committed = root.join("docs/images");
    let fresh = tempfile::tempdir().unwrap();
    let status = Command::new("bash")
        .arg(root.join("scripts/make_readme_images.sh"))
        .arg(env!("CARGO_BIN_EXE_sdfray"))
        .arg(fresh.path())
        .status()
        .expect("bash runs the script");
    assert!(
        status.success(),
        "scripts/make_readme_images.sh failed: {status}"
    );
    let expected = pngs(&committed);
    let made = pngs(fresh.path());
    let rel = |base: &Path, p: &[PathBuf]| -> Vec<PathBuf> {
        p.iter()
            .map(|x| x.strip_prefix(base).unwrap().to_path_buf())
            .collect()
    };
    assert_eq!(
        rel(&committed, &expected),
        rel(fresh.path(), &made),
        "docs/images holds other images than the script makes"
    );
    let stale: Vec<String> = expected
        .iter()
        .zip(&made)
        .filter(|(a, b)| std::fs::read(a).unwrap() != std::fs::read(b).unwrap())
        .map(|(a, _)| a.strip_prefix(&root).unwrap().display().to_string())
        .collect();
    assert!(
        stale.is_empty(),
        "stale README images (run scripts/make_readme_images.sh): {stale:?}"
    );
}
