//! The files a scene refers to lie under its folder unless allowed, and
//! errors never echo more than a short excerpt of a file that is no scene.

use sdfray_scene::{load, load_allowing, load_str, load_str_allowing, Format, SceneError};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

const SPHERE_VM: &str = "_0 var-x\n_1 var-y\n_2 var-z\n_3 square _0\n_4 square _1\n_5 square _2\n_6 add _3 _4\n_7 add _6 _5\n_8 sqrt _7\n_9 const 1\n_a sub _8 _9\n";

const SECRET: &str = "ghp_0123456789abcdefghijklmnopqrstuvwxyz";

/// A fresh folder, resolved (the checks compare resolved paths).
fn temp_dir(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "sdfray-refs-{tag}-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.canonicalize().unwrap()
}

fn vm_scene(dir: &Path, name: &str, vm_path: &str) -> PathBuf {
    let scene = dir.join(name);
    let json = serde_json_string(vm_path);
    std::fs::write(
        &scene,
        format!(r#"{{"shape": {{"type": "translate", "offset": [0, 0, 0], "shape": {{"type": "vm", "path": {json}}}}}}}"#),
    )
    .unwrap();
    scene
}

fn serde_json_string(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

/// The error is a refusal naming the scene, the node and the file.
fn assert_refused(e: &SceneError, scene: &str, outside: &Path) {
    match e {
        SceneError::Refused {
            file,
            node_path,
            resolved,
            ..
        } => {
            assert_eq!(file, scene);
            assert_eq!(node_path, "shape.shape");
            assert_eq!(resolved, outside);
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{scene}: shape.shape: the file `")),
        "{msg}"
    );
    assert!(msg.contains(&outside.display().to_string()), "{msg}");
    assert!(msg.contains("lies outside the scene's folder"), "{msg}");
    assert!(msg.contains("--allow-path DIR"), "{msg}");
    assert!(msg.contains("allow_paths="), "{msg}");
}

#[test]
fn files_outside_the_scene_folder_are_refused_unless_allowed() {
    let root = temp_dir("outside");
    let scenes = root.join("scenes");
    let models = root.join("models");
    std::fs::create_dir_all(&scenes).unwrap();
    std::fs::create_dir_all(&models).unwrap();
    let outside = models.join("ball.vm");
    std::fs::write(&outside, SPHERE_VM).unwrap();

    let climb = vm_scene(&scenes, "climb.json", "../models/ball.vm");
    let absolute = vm_scene(&scenes, "absolute.json", &outside.display().to_string());
    for scene in [&climb, &absolute] {
        let name = scene.display().to_string();
        assert_refused(&load(scene).unwrap_err(), &name, &outside);
        // Allowing another folder is not enough.
        let e = load_allowing(scene, &[root.join("scenes")]).unwrap_err();
        assert_refused(&e, &name, &outside);
        // Allowing the models' folder, or one above it, is.
        for allowed in [models.clone(), root.clone()] {
            let loaded = load_allowing(scene, &[allowed]).unwrap();
            assert_eq!(loaded.shape.node_count(), 12);
        }
    }

    // A file that does not exist outside is refused too, without saying
    // whether it exists.
    let missing = vm_scene(&scenes, "missing.json", "../models/none.vm");
    assert_refused(
        &load(&missing).unwrap_err(),
        &missing.display().to_string(),
        &models.join("none.vm"),
    );
    // Inside, a missing file is still a read error naming it.
    let absent = vm_scene(&scenes, "absent.json", "sub/absent.vm");
    match load(&absent).unwrap_err() {
        SceneError::Io { path, message } => {
            assert_eq!(path, scenes.join("sub/absent.vm"));
            assert!(message.contains("shape.shape"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn files_inside_the_scene_folder_load() {
    let root = temp_dir("inside");
    std::fs::create_dir_all(root.join("models/deeper")).unwrap();
    std::fs::write(root.join("models/ball.vm"), SPHERE_VM).unwrap();
    // A climb that stays inside is fine.
    for path in [
        "models/ball.vm",
        "./models/ball.vm",
        "models/deeper/../ball.vm",
    ] {
        let scene = vm_scene(&root, "s.json", path);
        assert_eq!(load(&scene).unwrap().shape.node_count(), 12, "{path}");
    }
    // Text with a base folder reads files under it.
    let text = r#"{"shape": {"type": "vm", "path": "models/ball.vm"}}"#;
    assert_eq!(
        load_str(text, Format::Json, &root)
            .unwrap()
            .shape
            .node_count(),
        11
    );
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn text_scenes_follow_the_rule_relative_to_their_base_folder() {
    let root = temp_dir("text");
    let base = root.join("base");
    std::fs::create_dir_all(&base).unwrap();
    std::fs::write(root.join("ball.vm"), SPHERE_VM).unwrap();
    let text = r#"{"shape": {"type": "translate", "offset": [0, 0, 0], "shape": {"type": "vm", "path": "../ball.vm"}}}"#;
    assert_refused(
        &load_str(text, Format::Json, &base).unwrap_err(),
        "<scene>",
        &root.join("ball.vm"),
    );
    let loaded = load_str_allowing(text, Format::Json, &base, std::slice::from_ref(&root)).unwrap();
    assert_eq!(loaded.shape.node_count(), 12);
    // An allowed folder that does not exist is an error naming it.
    let ghost = root.join("ghost");
    match load_str_allowing(text, Format::Json, &base, std::slice::from_ref(&ghost)).unwrap_err() {
        SceneError::Io { path, .. } => assert_eq!(path, ghost),
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&root).unwrap();
}

#[cfg(unix)]
#[test]
fn symbolic_links_leading_out_are_refused() {
    let root = temp_dir("links");
    let scenes = root.join("scenes");
    let secrets = root.join("secrets");
    std::fs::create_dir_all(&scenes).unwrap();
    std::fs::create_dir_all(&secrets).unwrap();
    std::fs::write(secrets.join("ball.vm"), SPHERE_VM).unwrap();
    // A link to a file outside, and a link to a folder outside.
    std::os::unix::fs::symlink(secrets.join("ball.vm"), scenes.join("link.vm")).unwrap();
    std::os::unix::fs::symlink(&secrets, scenes.join("dir")).unwrap();
    for path in ["link.vm", "dir/ball.vm"] {
        let scene = vm_scene(&scenes, "s.json", path);
        let name = scene.display().to_string();
        assert_refused(&load(&scene).unwrap_err(), &name, &secrets.join("ball.vm"));
        let loaded = load_allowing(&scene, std::slice::from_ref(&secrets)).unwrap();
        assert_eq!(loaded.shape.node_count(), 12, "{path}");
    }
    // A link inside the folder to a file inside is fine.
    std::fs::write(scenes.join("real.vm"), SPHERE_VM).unwrap();
    std::os::unix::fs::symlink(scenes.join("real.vm"), scenes.join("alias.vm")).unwrap();
    let scene = vm_scene(&scenes, "s.json", "alias.vm");
    assert_eq!(load(&scene).unwrap().shape.node_count(), 12);
    std::fs::remove_dir_all(&root).unwrap();
}

/// At most 16 characters of the secret, and a cut mark.
fn assert_short(msg: &str) {
    assert!(msg.contains(&SECRET[..16]), "{msg}");
    assert!(!msg.contains(&SECRET[..17]), "{msg}");
    assert!(msg.contains('…'), "{msg}");
}

#[test]
fn errors_quote_at_most_a_short_excerpt_of_a_file() {
    let dir = temp_dir("excerpt");
    // A token file read as a `.vm` model.
    std::fs::write(dir.join("token.vm"), format!("_0 {SECRET}\n")).unwrap();
    let scene = vm_scene(&dir, "s.json", "token.vm");
    let msg = load(&scene).unwrap_err().to_string();
    assert!(msg.contains("unknown opcode"), "{msg}");
    assert_short(&msg);

    // Scene files whose schema errors quote the file: unknown keys, types
    // and values, in TOML and JSON.
    let cases = [
        ("a.toml", format!("{SECRET} = 1\n")),
        ("b.toml", format!("[shape]\ntype = \"{SECRET}\"\n")),
        (
            "c.toml",
            format!("[shape]\ntype = \"sphere\"\nradius = \"{SECRET}\"\n"),
        ),
        ("d.json", format!(r#"{{"{SECRET}": 1}}"#)),
        ("e.json", format!(r#"{{"shape": {{"type": "{SECRET}"}}}}"#)),
        (
            "f.json",
            format!(r#"{{"shape": {{"type": "sphere", "radius": "{SECRET}"}}}}"#),
        ),
        (
            "g.toml",
            format!("[shape]\ntype = \"expr\"\nexpr = \"{SECRET}\"\n"),
        ),
    ];
    for (name, text) in &cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let msg = load(&path).unwrap_err().to_string();
        assert!(msg.starts_with(&path.display().to_string()), "{msg}");
        assert_short(&msg);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn text_fonts_are_files_the_scene_refers_to() {
    let root = temp_dir("fonts");
    let scenes = root.join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let scene = |font: &str| {
        let json = serde_json_string(font);
        format!(r#"{{"shape": {{"type": "text", "text": "Ab", "font": {json}}}}}"#)
    };
    // A font outside the folder is refused like any other file.
    std::fs::write(root.join("face.otf"), sdfray_shape::text::DEFAULT_FONT).unwrap();
    let e = load_str(&scene("../face.otf"), Format::Json, &scenes).unwrap_err();
    assert!(
        e.to_string().contains("lies outside the scene's folder"),
        "{e}"
    );
    // Inside, it is read; a missing one is an error naming it.
    std::fs::copy(root.join("face.otf"), scenes.join("face.otf")).unwrap();
    let s = load_str(&scene("face.otf"), Format::Json, &scenes).unwrap();
    assert_eq!(s.shape.kind(), "outline");
    match load_str(&scene("none.otf"), Format::Json, &scenes).unwrap_err() {
        SceneError::Io { path, message } => {
            assert_eq!(path, scenes.join("none.otf"));
            assert!(message.contains("the `text` file of shape"), "{message}");
        }
        other => panic!("{other}"),
    }
    // A file that is no font: an error naming the file and the node.
    std::fs::write(scenes.join("junk.otf"), SECRET).unwrap();
    let e = load_str(&scene("junk.otf"), Format::Json, &scenes)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("junk.otf") && e.contains("not a TrueType or OpenType font"),
        "{e}"
    );
    assert!(!e.contains(SECRET), "{e}");
    std::fs::remove_dir_all(&root).unwrap();
}
