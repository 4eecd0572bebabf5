//! Scene files end to end: both formats, round trips, every node type, errors.

use sdfray_scene::{
    load, load_str, Camera, Format, Light, LightKind, RenderSettings, SceneError, SceneFile,
    ShapeDesc, EXAMPLE_JSON, EXAMPLE_TOML, MAX_DEPTH, MAX_FILE_SIZE,
};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh, empty folder under the system's temporary folder.
fn temp_dir(tag: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let dir = std::env::temp_dir().join(format!(
        "sdfray-scene-{tag}-{}-{}-{nanos}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn parse_err(text: &str, format: Format, name: &str) -> SceneError {
    SceneFile::parse_named(text, format, name).expect_err("the text should be rejected")
}

#[test]
fn json_and_toml_of_one_scene_are_equal() {
    let json = SceneFile::parse(EXAMPLE_JSON, Format::Json).unwrap();
    let toml = SceneFile::parse(EXAMPLE_TOML, Format::Toml).unwrap();
    assert_eq!(json, toml);
    // A few values, to be sure the parse means what the text says.
    let camera = json.camera.unwrap();
    assert_eq!(camera.position, [0.0, 2.0, 6.0]);
    assert_eq!(camera.up_vector(), [0.0, 1.0, 0.0]);
    assert_eq!(camera.fov, 40.0);
    let lights = json.lights.as_ref().unwrap();
    assert_eq!(lights.len(), 2);
    assert_eq!(lights[0].color, [1.0, 1.0, 1.0]);
    assert_eq!(lights[1].position, Some([3.0, 4.0, 2.0]));
    assert_eq!(json.render.method.as_deref(), Some("segment"));
    assert_eq!(json.render.eps, None);
    assert_eq!(json.shape.type_name(), "union");
    assert_eq!(json.shape.children().len(), 4);
    assert_eq!(json.shape.children()[0].color(), Some([0.8, 0.3, 0.2]));
}

#[test]
fn round_trips_are_exact() {
    for (text, format) in [(EXAMPLE_JSON, Format::Json), (EXAMPLE_TOML, Format::Toml)] {
        let first = SceneFile::parse(text, format).unwrap();
        for out in [Format::Json, Format::Toml] {
            let written = first.to_string_as(out).unwrap();
            let second = SceneFile::parse(&written, out)
                .unwrap_or_else(|e| panic!("{e}\n--- written {}:\n{written}", out.name()));
            assert_eq!(first, second, "{} → {}", format.name(), out.name());
            // Writing again gives the same text.
            assert_eq!(second.to_string_as(out).unwrap(), written);
        }
    }
    let every = SceneFile::parse(&every_node_json("m.vm"), Format::Json).unwrap();
    let json = every.to_json_string().unwrap();
    assert_eq!(SceneFile::parse(&json, Format::Json).unwrap(), every);
    let toml = every.to_toml_string().unwrap();
    assert_eq!(SceneFile::parse(&toml, Format::Toml).unwrap(), every);
}

const SPHERE_VM: &str = "# unit sphere\n_0 var-x\n_1 var-y\n_2 var-z\n_3 square _0\n_4 square _1\n_5 square _2\n_6 add _3 _4\n_7 add _6 _5\n_8 sqrt _7\n_9 const 1\n_a sub _8 _9\n";

/// One node of every type (and each variant of the flexible fields), as a JSON
/// union; the `vm` node reads `vm_path`.
fn every_node_json(vm_path: &str) -> String {
    let s = r#"{"type": "sphere", "radius": 0.5}"#;
    let nodes = [
        s.to_string(),
        r#"{"type": "box", "size": 1}"#.into(),
        r#"{"type": "box", "size": [1, 2, 3]}"#.into(),
        r#"{"type": "round_box", "size": [1, 2, 3], "radius": 0.2}"#.into(),
        r#"{"type": "torus", "major": 1, "minor": 0.25}"#.into(),
        r#"{"type": "capped_torus", "major": 1, "minor": 0.25, "angle": 120}"#.into(),
        r#"{"type": "capsule", "a": [0, 0, 0], "b": [1, 1, 0], "radius": 0.3}"#.into(),
        r#"{"type": "cylinder", "radius": 0.5, "height": 2}"#.into(),
        r#"{"type": "cone", "height": 2, "bottom": 1, "top": 0}"#.into(),
        r#"{"type": "plane", "normal": [0, 2, 0], "offset": -1}"#.into(),
        r#"{"type": "plane", "normal": [0, 1, 0]}"#.into(),
        r#"{"type": "ellipsoid", "radii": [1, 0.5, 0.25]}"#.into(),
        r#"{"type": "octahedron", "size": 1}"#.into(),
        r#"{"type": "hex_prism", "radius": 0.5, "height": 1}"#.into(),
        r#"{"type": "tri_prism", "radius": 0.5, "height": 1}"#.into(),
        format!(r#"{{"type": "union", "k": 0.2, "children": [{s}, {s}]}}"#),
        format!(r#"{{"type": "intersection", "children": [{s}, {s}, {s}]}}"#),
        format!(r#"{{"type": "difference", "k": 0.1, "children": [{s}, {s}]}}"#),
        format!(r#"{{"type": "round", "radius": 0.1, "shape": {s}}}"#),
        format!(r#"{{"type": "onion", "thickness": 0.1, "shape": {s}}}"#),
        format!(r#"{{"type": "elongate", "amount": [1, 0, 0], "shape": {s}}}"#),
        format!(r#"{{"type": "translate", "offset": [1, 2, 3], "shape": {s}}}"#),
        format!(r#"{{"type": "rotate", "axis": [0, 1, 0], "degrees": 45, "shape": {s}}}"#),
        format!(r#"{{"type": "rotate", "euler": [10, 20, 30], "shape": {s}}}"#),
        format!(r#"{{"type": "scale", "factor": 2, "shape": {s}}}"#),
        format!(r#"{{"type": "scale", "factor": [1, 2, 3], "shape": {s}}}"#),
        format!(r#"{{"type": "mirror", "axes": "xz", "shape": {s}}}"#),
        format!(r#"{{"type": "mirror", "axes": ["y"], "shape": {s}}}"#),
        format!(r#"{{"type": "repeat", "period": [2, 0, 2], "shape": {s}}}"#),
        format!(r#"{{"type": "repeat", "period": 3, "count": [1, 2, 3], "shape": {s}}}"#),
        format!(r#"{{"type": "twist", "rate": 30, "shape": {s}}}"#),
        format!(r#"{{"type": "bend", "rate": 10, "shape": {s}}}"#),
        format!(r#"{{"type": "taper", "rate": 0.2, "shape": {s}}}"#),
        format!(
            r#"{{"type": "displace", "amplitude": 0.05, "lipschitz": 3, "shape": {s},
                "by": {{"type": "expr", "expr": "0.05*sin(10*x)"}}}}"#
        ),
        r#"{"type": "blobs", "points": [[0, 0, 0], [1, 0, 0]], "radius": 1, "threshold": 0.5}"#
            .into(),
        r#"{"type": "blobs", "segments": [[[0, 0, 0], [1, 0, 0]]], "radius": 1, "energy": 2,
            "threshold": 0.5, "falloff": "cauchy"}"#
            .into(),
        r#"{"type": "expr", "expr": "sqrt(x*x + y*y + z*z) - 1"}"#.into(),
        format!(r#"{{"type": "vm", "path": "{vm_path}", "color": [0, 1, 0]}}"#),
        r#"{"type": "blobs", "points": [[0, 0, 0], [1, 0, 0]], "segments": [[[0, 1, 0], [0, 2, 0]]],
            "radius": [1, 0.5, 0.75], "energy": [1, 2, 3], "threshold": 0.4}"#
            .into(),
        r#"{"type": "infinite_cylinder", "radius": 0.5}"#.into(),
        r#"{"type": "slab", "x0": -1, "x1": 1, "z1": 0.5, "k": 0.1}"#.into(),
        format!(r#"{{"type": "dilate", "radius": 0.1, "shape": {s}}}"#),
        format!(r#"{{"type": "erode", "radius": 0.1, "shape": {s}}}"#),
        format!(r#"{{"type": "orient", "axis": [1, 0, 0], "shape": {s}}}"#),
        format!(r#"{{"type": "circular_array", "count": 6, "offset": 1, "shape": {s}}}"#),
        r#"{"type": "rectangle", "size": [1, 2]}"#.into(),
        r#"{"type": "polygon", "points": [[0, 0], [1, 0], [0, 1]]}"#.into(),
        r#"{"type": "outline", "loops": [[[0, 0], [2, 0], [0, 2]], [[0.2, 0.2], [1, 0.2], [0.2, 1]]]}"#
            .into(),
        r#"{"type": "text", "text": "Hi\nyo", "size": 0.5}"#.into(),
        r#"{"type": "text", "text": "ok", "font": "fonts/face.otf", "tolerance": 0.01}"#.into(),
        r#"{"type": "extrude", "height": 0.5, "shape": {"type": "rectangle", "size": [1, 2]}}"#
            .into(),
        r#"{"type": "revolve", "offset": 1, "shape": {"type": "rectangle", "size": [0.2, 0.4]}}"#
            .into(),
        format!(
            r#"{{"type": "bend_linear", "p0": [0, 0, 0], "p1": [1, 0, 0], "v": [0, 1, 0], "ease": "in_quad", "shape": {s}}}"#
        ),
        format!(r#"{{"type": "bend_radial", "r0": 0, "r1": 1, "dz": 0.5, "shape": {s}}}"#),
        format!(r#"{{"type": "wrap_around", "x0": -1, "x1": 1, "shape": {s}}}"#),
        format!(r#"{{"type": "transition_linear", "ease": "out_sine", "children": [{s}, {s}]}}"#),
        format!(r#"{{"type": "transition_radial", "r1": 2, "children": [{s}, {s}]}}"#),
        r#"{"type": "rounded_x", "width": 1.2, "radius": 0.1}"#.into(),
        r#"{"type": "vesica", "radius": 1, "distance": 0.4}"#.into(),
        r#"{"type": "line", "normal": [0, 1], "point": [0, -1]}"#.into(),
        r#"{"type": "image", "path": "models/mask.png", "width": 2, "threshold": 0.4, "invert": true}"#
            .into(),
        r#"{"type": "rounded_rectangle", "size": [2, 1], "radius": [0.1, 0.2, 0.3, 0.4]}"#.into(),
        r#"{"type": "pie", "radius": 1, "angle": 120}"#.into(),
        r#"{"type": "arc", "radius": 1, "thickness": 0.2, "angle": 270}"#.into(),
        r#"{"type": "moon", "radius": 1, "cut": 0.8, "distance": 0.5}"#.into(),
        r#"{"type": "heart", "height": 1.5}"#.into(),
        r#"{"type": "egg", "bottom": 1, "top": 0.3}"#.into(),
        r#"{"type": "regular_polygon", "sides": 5, "radius": 1}"#.into(),
        r#"{"type": "star", "points": 5, "outer": 1, "inner": 0.4}"#.into(),
        r#"{"type": "cross", "length": 2, "thickness": 0.5}"#.into(),
        r#"{"type": "trapezoid", "bottom": 1, "top": 0.5, "height": 1}"#.into(),
        r#"{"type": "parallelogram", "width": 1, "height": 0.5, "skew": 0.2}"#.into(),
        r#"{"type": "horseshoe", "radius": 1, "angle": 120, "length": 0.5, "thickness": 0.2}"#
            .into(),
        r#"{"type": "rounded_cross", "width": 2, "height": 1}"#.into(),
        r#"{"type": "quadratic_bezier", "a": [-1, 0], "b": [0, 1], "c": [1, 0], "thickness": 0.1}"#
            .into(),
        r#"{"type": "hexagram", "radius": 1}"#.into(),
        r#"{"type": "ellipse", "radii": [1, 0.5]}"#.into(),
        r#"{"type": "parabola", "k": -0.5}"#.into(),
        r#"{"type": "parabola_segment", "width": 2, "height": 1}"#.into(),
        r#"{"type": "cubic_bezier", "a": [-1, 0], "b": [0, 1], "c": [1, -1], "d": [2, 0], "thickness": 0.1}"#
            .into(),
    ];
    format!(
        r#"{{"shape": {{"type": "union", "children": [{}]}}}}"#,
        nodes.join(",\n")
    )
}

/// The shape-graph kind each node of [`every_node_json`] builds to.
const EVERY_KIND: &[&str] = &[
    "sphere",
    "box",
    "box",
    "round_box",
    "torus",
    "capped_torus",
    "capsule",
    "cylinder",
    "cone",
    "plane",
    "plane",
    "ellipsoid",
    "octahedron",
    "hex_prism",
    "tri_prism",
    "union",
    "intersection",
    "difference",
    "round",
    "onion",
    "elongate",
    "translate",
    "rotate",
    "rotate",
    "scale",
    "scale_xyz",
    "mirror",
    "mirror",
    "repeat",
    "repeat",
    "twist",
    "bend",
    "taper",
    "displace",
    "blobs",
    "blobs",
    "binary",
    "color",
    "blobs",
    "infinite_cylinder",
    "intersection",
    "round",
    "round",
    "rotate",
    "union",
    "rectangle",
    "polygon",
    "outline",
    "outline",
    "outline",
    "extrude",
    "revolve",
    "bend_linear",
    "bend_radial",
    "wrap_around",
    "transition_linear",
    "transition_radial",
    "rounded_x",
    "vesica",
    "plane",
    "image",
    "rounded_rectangle",
    "pie",
    "arc",
    "moon",
    "heart",
    "egg",
    "polygon",
    "polygon",
    "polygon",
    "polygon",
    "polygon",
    "horseshoe",
    "rounded_cross",
    "quadratic_bezier",
    "polygon",
    "ellipse",
    "parabola",
    "parabola_segment",
    "cubic_bezier",
];

/// A 4 × 3 mask, dark in its middle row (inside, with `invert`).
fn write_mask(path: &Path) {
    image::GrayImage::from_fn(4, 3, |_, y| image::Luma([if y == 1 { 0 } else { 255 }]))
        .save(path)
        .unwrap();
}

#[test]
fn every_node_type_builds() {
    let dir = temp_dir("every");
    std::fs::create_dir_all(dir.join("models")).unwrap();
    std::fs::write(dir.join("models/ball.vm"), SPHERE_VM).unwrap();
    std::fs::create_dir_all(dir.join("fonts")).unwrap();
    std::fs::write(dir.join("fonts/face.otf"), sdfray_shape::text::DEFAULT_FONT).unwrap();
    write_mask(&dir.join("models/mask.png"));
    let path = dir.join("every.json");
    std::fs::write(&path, every_node_json("models/ball.vm")).unwrap();

    let scene = load(&path).unwrap();
    let children = scene.shape.children();
    let kinds: Vec<&str> = children.iter().map(|c| c.kind()).collect();
    assert_eq!(kinds, EVERY_KIND);

    // Every `type` of the schema appears in the test scene.
    let desc = &scene.description.shape;
    let mut seen: Vec<&str> = desc.children().iter().map(|c| c.type_name()).collect();
    seen.push(desc.type_name());
    for name in ShapeDesc::TYPE_NAMES {
        assert!(seen.contains(name), "no `{name}` node in the test scene");
    }

    // Spot checks of parameters reaching the constructors.
    use sdfray_shape::Node;
    match children[2].node() {
        Node::Box { size } => assert_eq!(size.to_array(), [1.0, 2.0, 3.0]),
        other => panic!("{other:?}"),
    }
    match children[1].node() {
        Node::Box { size } => assert_eq!(size.to_array(), [1.0; 3]),
        other => panic!("{other:?}"),
    }
    match children[9].node() {
        Node::Plane { normal, offset } => {
            assert_eq!(normal.to_array(), [0.0, 1.0, 0.0]);
            assert_eq!(*offset, -1.0);
        }
        other => panic!("{other:?}"),
    }
    match children[27].node() {
        Node::Mirror { x, y, z, .. } => assert_eq!((*x, *y, *z), (false, true, false)),
        other => panic!("{other:?}"),
    }
    match children[29].node() {
        Node::Repeat { period, count, .. } => {
            assert_eq!(period.to_array(), [3.0; 3]);
            assert_eq!(*count, Some([1, 2, 3]));
        }
        other => panic!("{other:?}"),
    }
    match children[35].node() {
        Node::Blobs(set) => {
            assert_eq!(set.skeletons.len(), 1);
            assert_eq!(set.skeletons[0].energy, 2.0);
            assert_eq!(set.falloff, sdfray_shape::Falloff::Cauchy);
        }
        other => panic!("{other:?}"),
    }
    // One radius and energy per skeleton, points first.
    match children[38].node() {
        Node::Blobs(set) => {
            let each: Vec<(f32, f32)> =
                set.skeletons.iter().map(|s| (s.radius, s.energy)).collect();
            assert_eq!(each, [(1.0, 1.0), (0.5, 2.0), (0.75, 3.0)]);
            assert_eq!(set.skeletons[2].b.to_array(), [0.0, 2.0, 0.0]);
        }
        other => panic!("{other:?}"),
    }
    // The `.vm` sphere, wrapped in its colour.
    match children[37].node() {
        Node::Color { shape, rgb } => {
            assert_eq!(rgb.to_array(), [0.0, 1.0, 0.0]);
            assert_eq!(shape.node_count(), 11);
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_same_scene_builds_from_toml() {
    let dir = temp_dir("toml");
    std::fs::write(dir.join("ball.vm"), SPHERE_VM).unwrap();
    std::fs::create_dir_all(dir.join("fonts")).unwrap();
    std::fs::write(dir.join("fonts/face.otf"), sdfray_shape::text::DEFAULT_FONT).unwrap();
    std::fs::create_dir_all(dir.join("models")).unwrap();
    write_mask(&dir.join("models/mask.png"));
    let toml = SceneFile::parse(&every_node_json("ball.vm"), Format::Json)
        .unwrap()
        .to_toml_string()
        .unwrap();
    let path = dir.join("every.toml");
    std::fs::write(&path, toml).unwrap();
    let scene = load(&path).unwrap();
    let kinds: Vec<&str> = scene.shape.children().iter().map(|c| c.kind()).collect();
    assert_eq!(kinds, EVERY_KIND);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn defaults_are_filled_in() {
    let scene = load_str(
        "[shape]\ntype = \"sphere\"\nradius = 1\n",
        Format::Toml,
        Path::new("."),
    )
    .unwrap();
    assert_eq!(
        scene.camera,
        Camera {
            up: Some([0.0, 1.0, 0.0]),
            ..Camera::default()
        }
    );
    assert_eq!(scene.camera.fov, 45.0);
    assert_eq!(scene.lights, vec![Light::default_key()]);
    assert_eq!(scene.render, RenderSettings::default());
    assert_eq!(scene.render.method, "auto-relaxed");
    assert_eq!(scene.file, "<scene>");

    let scene = load_str(
        r#"{"camera": {"position": [1, 2, 3], "look_at": [0, 1, 0]},
            "lights": [{"direction": [0, -2, 0]}, {"position": [1, 1, 1], "intensity": 2}],
            "render": {"width": 64, "cone_tile": 8, "pixel_eps": true, "background": [1, 0, 0]},
            "shape": {"type": "sphere", "radius": 1}}"#,
        Format::Json,
        Path::new("."),
    )
    .unwrap();
    assert_eq!(scene.camera.position, [1.0, 2.0, 3.0]);
    assert_eq!(scene.camera.fov, 45.0);
    assert_eq!(
        scene.lights[0].kind,
        LightKind::Directional {
            direction: [0.0, -1.0, 0.0]
        }
    );
    let (to_light, distance) = scene.lights[0].towards(glam::Vec3::ZERO);
    assert_eq!((to_light, distance), (glam::Vec3::Y, f32::INFINITY));
    assert_eq!(
        scene.lights[1].kind,
        LightKind::Point {
            position: [1.0, 1.0, 1.0]
        }
    );
    assert_eq!(scene.lights[1].intensity, 2.0);
    assert_eq!(scene.lights[1].color, [1.0; 3]);
    assert_eq!(scene.render.width, 64);
    assert_eq!(scene.render.height, 512);
    assert_eq!(scene.render.cone_tile, Some(8));
    assert!(scene.render.pixel_eps);
    assert_eq!(scene.render.background, Some([1.0, 0.0, 0.0]));

    // An empty list means no lights.
    let scene = load_str(
        r#"{"lights": [], "shape": {"type": "sphere", "radius": 1}}"#,
        Format::Json,
        Path::new("."),
    )
    .unwrap();
    assert!(scene.lights.is_empty());
}

#[test]
fn malformed_json_reports_line_and_column() {
    let text = "{\n  \"shape\": {\n    \"type\": \"sphere\" \"radius\": 1\n  }\n}\n";
    let e = parse_err(text, Format::Json, "bad.json");
    match &e {
        SceneError::Parse {
            file,
            line,
            column,
            message,
        } => {
            assert_eq!(file, "bad.json");
            assert_eq!((*line, *column), (3, 22), "{e}");
            assert!(message.contains("expected `,` or `}`"), "{message}");
            assert!(!message.contains("at line"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().starts_with("bad.json:3:22: expected"), "{e}");

    // A value of the wrong type is reported where it stands.
    let text = "{\n  \"render\": {\n    \"width\": \"wide\"\n  },\n  \"shape\": {\"type\": \"sphere\", \"radius\": 1}\n}";
    let e = parse_err(text, Format::Json, "bad.json");
    assert!(e.to_string().starts_with("bad.json:3:"), "{e}");
    assert!(e.to_string().contains("expected u32"), "{e}");
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let text = "[shape]\ntype = \"sphere\"\nradius = = 1\n";
    let e = parse_err(text, Format::Toml, "bad.toml");
    match &e {
        SceneError::Parse { line, column, .. } => {
            assert_eq!((*line, *column), (3, 10), "{e}");
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().starts_with("bad.toml:3:10: "), "{e}");

    let text =
        "[render]\nwidth = 10\nheight = \"tall\"\n\n[shape]\ntype = \"sphere\"\nradius = 1\n";
    let e = parse_err(text, Format::Toml, "bad.toml");
    assert!(e.to_string().starts_with("bad.toml:3:"), "{e}");
    assert!(e.to_string().contains("expected u32"), "{e}");
}

#[test]
fn unknown_fields_and_types_list_what_is_expected() {
    let e = parse_err(
        r#"{"shape": {"type": "sphere", "radus": 1}}"#,
        Format::Json,
        "s.json",
    );
    let msg = e.to_string();
    assert!(msg.starts_with("s.json:1:"), "{msg}");
    assert!(msg.contains("unknown field `radus`"), "{msg}");
    assert!(msg.contains("`radius`") && msg.contains("`color`"), "{msg}");

    let e = parse_err(
        "[shape]\ntype = \"sphre\"\nradius = 1\n",
        Format::Toml,
        "s.toml",
    );
    let msg = e.to_string();
    assert!(msg.starts_with("s.toml:"), "{msg}");
    assert!(msg.contains("unknown variant `sphre`"), "{msg}");
    assert!(
        msg.contains("`sphere`") && msg.contains("`round_box`") && msg.contains("`vm`"),
        "{msg}"
    );

    let e = parse_err(
        "[camera]\nfow = 30\n[shape]\ntype = \"sphere\"\nradius = 1\n",
        Format::Toml,
        "s.toml",
    );
    let msg = e.to_string();
    assert!(msg.starts_with("s.toml:2:1: "), "{msg}");
    assert!(
        msg.contains("unknown field `fow`") && msg.contains("`fov`"),
        "{msg}"
    );

    let e = parse_err(r#"{"shapes": {}}"#, Format::Json, "s.json");
    assert!(e.to_string().contains("unknown field `shapes`"), "{e}");

    let e = parse_err(r#"{"camera": {}}"#, Format::Json, "s.json");
    assert!(e.to_string().contains("missing field `shape`"), "{e}");

    let e = parse_err(r#"{"shape": {"radius": 1}}"#, Format::Json, "s.json");
    assert!(e.to_string().contains("missing field `type`"), "{e}");

    let e = parse_err(
        r#"{"shape": {"type": "box", "size": [1, 2]}}"#,
        Format::Json,
        "s.json",
    );
    assert!(
        e.to_string()
            .contains("expected a number or a list of three numbers"),
        "{e}"
    );

    let e = parse_err(
        r#"{"shape": {"type": "mirror", "axes": "xw", "shape": {"type": "sphere", "radius": 1}}}"#,
        Format::Json,
        "s.json",
    );
    assert!(e.to_string().contains("\"xw\""), "{e}");

    let e = parse_err(
        r#"{"shape": {"type": "blobs", "points": [[0, 0, 0]], "radius": 1, "threshold": 0.5, "falloff": "gauss"}}"#,
        Format::Json,
        "s.json",
    );
    assert!(
        e.to_string()
            .contains("expected one of `cubic`, `quartic`, `cauchy`"),
        "{e}"
    );
}

#[test]
fn constructor_errors_name_the_file_and_node() {
    let dir = temp_dir("negative");
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        r#"[shape]
type = "union"

[[shape.children]]
type = "box"
size = 1

[[shape.children]]
type = "translate"
offset = [1, 0, 0]
shape = { type = "sphere", radius = -1 }
"#,
    )
    .unwrap();
    let e = load(&path).unwrap_err();
    match &e {
        SceneError::Shape {
            file, node_path, ..
        } => {
            assert_eq!(file, &path.display().to_string());
            assert_eq!(node_path, "shape.children[1].shape");
        }
        other => panic!("{other:?}"),
    }
    let msg = e.to_string();
    let expected = format!(
        "{}: shape.children[1].shape: sphere: parameter `radius` = -1 is invalid",
        path.display()
    );
    assert!(msg.starts_with(&expected), "{msg}");

    // Structural errors of the schema itself are reported the same way.
    let e = load_str(
        r#"{"shape": {"type": "difference", "children": [{"type": "sphere", "radius": 1}]}}"#,
        Format::Json,
        Path::new("."),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("<scene>: shape: difference: needs at least two children"),
        "{e}"
    );
    let e = load_str(
        r#"{"shape": {"type": "rotate", "axis": [0, 1, 0], "shape": {"type": "sphere", "radius": 1}}}"#,
        Format::Json,
        Path::new("."),
    )
    .unwrap_err();
    assert!(e.to_string().contains("shape: rotate: give either"), "{e}");
    let e = load_str(
        r#"{"shape": {"type": "expr", "expr": "sqrt(x*x + ) - 1"}}"#,
        Format::Json,
        Path::new("."),
    )
    .unwrap_err();
    assert!(e.to_string().starts_with("<scene>: shape: expr:1:"), "{e}");
    let e = load_str(
        r#"{"shape": {"type": "union", "children": [{"type": "sphere", "radius": 1},
            {"type": "blobs", "points": [[0, 0, 0], [1, 0, 0]], "radius": [1, 2, 3], "threshold": 0.5}]}}"#,
        Format::Json,
        Path::new("."),
    )
    .unwrap_err();
    assert!(
        e.to_string().starts_with(
            "<scene>: shape.children[1]: blobs: `radius` has 3 values for 2 skeletons"
        ),
        "{e}"
    );

    // Lights are checked too.
    let e = load_str(
        r#"{"lights": [{"intensity": 1}], "shape": {"type": "sphere", "radius": 1}}"#,
        Format::Json,
        Path::new("."),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("<scene>: lights[0]: a light needs `direction`"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_and_unreadable_files_are_io_errors() {
    let dir = temp_dir("missing");
    let path = dir.join("nowhere.toml");
    let e = load(&path).unwrap_err();
    match &e {
        SceneError::Io { path: p, .. } => assert_eq!(p, &path),
        other => panic!("{other:?}"),
    }
    assert!(
        e.to_string().starts_with(&path.display().to_string()),
        "{e}"
    );

    // A directory with a scene's name.
    let sub = dir.join("folder.json");
    std::fs::create_dir_all(&sub).unwrap();
    assert!(matches!(load(&sub), Err(SceneError::Io { .. })));

    // A FIFO as the scene or as a `.vm` file is refused, not opened (opening
    // one would wait for a writer forever).
    #[cfg(unix)]
    {
        let fifo = dir.join("pipe.json");
        let vm_fifo = dir.join("pipe.vm");
        for f in [&fifo, &vm_fifo] {
            let made = std::process::Command::new("mkfifo")
                .arg(f)
                .status()
                .unwrap();
            assert!(made.success());
        }
        let vm_scene = dir.join("vm-fifo.json");
        std::fs::write(&vm_scene, r#"{"shape": {"type": "vm", "path": "pipe.vm"}}"#).unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        let (a, b) = (fifo.clone(), vm_scene.clone());
        std::thread::spawn(move || tx.send((load(&a), load(&b))).unwrap());
        let (scene, vm) = rx
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("loading a FIFO blocked");
        for (result, path) in [(scene, &fifo), (vm, &vm_fifo)] {
            match result.unwrap_err() {
                SceneError::Io { path: p, message } => {
                    assert_eq!(&p, path);
                    assert!(
                        message.contains("a FIFO (named pipe), not a regular file"),
                        "{message}"
                    );
                }
                other => panic!("{other:?}"),
            }
        }
    }

    // An extension that names no format.
    let e = load(dir.join("scene.yaml")).unwrap_err();
    assert!(matches!(e, SceneError::UnknownFormat { .. }), "{e:?}");

    // A missing `.vm` file names its path, the node and the scene.
    let scene = dir.join("vm.json");
    std::fs::write(&scene, r#"{"shape": {"type": "vm", "path": "absent.vm"}}"#).unwrap();
    match load(&scene).unwrap_err() {
        SceneError::Io { path, message } => {
            assert_eq!(path, dir.join("absent.vm"));
            assert!(message.contains("shape"), "{message}");
        }
        other => panic!("{other:?}"),
    }

    // A bad `.vm` file reports its own line and column.
    std::fs::write(dir.join("bad.vm"), "_0 var-x\n_1 frobnicate _0\n").unwrap();
    std::fs::write(&scene, r#"{"shape": {"type": "vm", "path": "bad.vm"}}"#).unwrap();
    let msg = load(&scene).unwrap_err().to_string();
    assert!(msg.contains("bad.vm:2:4: unknown opcode"), "{msg}");

    // Not UTF-8.
    let binary = dir.join("binary.toml");
    std::fs::write(&binary, b"[shape]\ntype = \"\xff\"\n").unwrap();
    let e = load(&binary).unwrap_err();
    assert!(
        matches!(
            e,
            SceneError::Parse {
                line: 2,
                column: 9,
                ..
            }
        ),
        "{e:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn vm_nodes_load_relative_to_the_scene() {
    let dir = temp_dir("vm");
    std::fs::create_dir_all(dir.join("scenes/models")).unwrap();
    std::fs::write(dir.join("scenes/models/sphere.vm"), SPHERE_VM).unwrap();
    let path = dir.join("scenes/vm.toml");
    std::fs::write(
        &path,
        "[shape]\ntype = \"translate\"\noffset = [0, 1, 0]\nshape = { type = \"vm\", path = \"models/sphere.vm\" }\n",
    )
    .unwrap();
    let scene = load(&path).unwrap();
    assert_eq!(scene.shape.kind(), "translate");
    // translate + the 11 clauses of the file.
    assert_eq!(scene.shape.node_count(), 12);
    assert_eq!(scene.base_dir, dir.join("scenes"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn vm_files_must_be_regular_files_within_the_size_limit() {
    let dir = temp_dir("vm-regular");
    std::fs::write(dir.join("sphere.vm"), SPHERE_VM).unwrap();
    let text = sdfray_scene::read_vm_text(&dir.join("sphere.vm")).unwrap();
    assert_eq!(text, SPHERE_VM);
    // A directory, a missing file.
    for bad in [dir.clone(), dir.join("missing.vm")] {
        match sdfray_scene::read_vm_text(&bad) {
            Err(SceneError::Io { path, .. }) => assert_eq!(path, bad),
            other => panic!("{}: {other:?}", bad.display()),
        }
    }
    // A device that never ends is refused before anything is read.
    #[cfg(unix)]
    {
        let zero = Path::new("/dev/zero");
        match sdfray_scene::read_vm_text(zero) {
            Err(e @ SceneError::Io { .. }) => {
                assert!(e.to_string().contains("not a regular file"), "{e}");
                assert!(e.to_string().contains("/dev/zero"), "{e}");
            }
            other => panic!("/dev/zero: {other:?}"),
        }
        // A FIFO is refused without waiting for a writer.
        let fifo = dir.join("pipe.vm");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success());
        if made {
            match sdfray_scene::read_vm_text(&fifo) {
                Err(e @ SceneError::Io { .. }) => {
                    assert!(e.to_string().contains("not a regular file"), "{e}");
                }
                other => panic!("FIFO: {other:?}"),
            }
        }
        // A scene whose `vm` node names the device (outside its folder, so
        // allowed explicitly) says which scene it is.
        let scene = dir.join("zero.toml");
        std::fs::write(&scene, "[shape]\ntype = \"vm\"\npath = \"/dev/zero\"\n").unwrap();
        let e = load(&scene).unwrap_err();
        assert!(matches!(e, SceneError::Refused { .. }), "{e:?}");
        let e = sdfray_scene::load_allowing(&scene, &["/dev".into()]).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        assert!(e.to_string().contains("zero.toml"), "{e}");
    }
    // Above the size limit (a sparse file: no disk space is used).
    let big = dir.join("big.vm");
    let file = std::fs::File::create(&big).unwrap();
    file.set_len(MAX_FILE_SIZE + 1).unwrap();
    drop(file);
    match sdfray_scene::read_vm_text(&big) {
        Err(SceneError::TooLarge { size, limit, .. }) => {
            assert_eq!((size, limit), (MAX_FILE_SIZE + 1, MAX_FILE_SIZE));
        }
        other => panic!("big.vm: {other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A JSON scene of `levels` nested `round` nodes around a sphere (`type` last
/// when `late`, which takes the buffered path).
fn deep_json(levels: usize, late: bool) -> String {
    let (open, close, leaf) = if late {
        (
            r#"{"radius": 0.01, "shape": "#,
            r#", "type": "round"}"#,
            r#"{"radius": 1, "type": "sphere"}"#,
        )
    } else {
        (
            r#"{"type": "round", "radius": 0.01, "shape": "#,
            "}",
            r#"{"type": "sphere", "radius": 1}"#,
        )
    };
    format!(
        r#"{{"shape": {}{leaf}{}}}"#,
        open.repeat(levels),
        close.repeat(levels)
    )
}

#[test]
fn the_deepest_scenes_fit_a_small_stack() {
    // Root object + 62 `round` nodes + the sphere: 64 levels, the most accepted.
    assert_eq!(MAX_DEPTH, 64);
    let texts = [deep_json(62, false), deep_json(62, true)];
    let too_deep = deep_json(63, false);
    let worker = std::thread::Builder::new()
        .stack_size(256 << 10)
        .spawn(move || {
            for text in &texts {
                let scene = SceneFile::parse(text, Format::Json).unwrap();
                assert_eq!(scene.shape.depth(), 63);
                let shape = scene.shape.build(Path::new(".")).unwrap();
                assert_eq!(shape.node_count(), 63);
                let toml = scene.to_toml_string().unwrap();
                assert_eq!(SceneFile::parse(&toml, Format::Toml).unwrap(), scene);
                let json = scene.to_json_string().unwrap();
                assert_eq!(SceneFile::parse(&json, Format::Json).unwrap(), scene);
            }
            assert!(SceneFile::parse(&too_deep, Format::Json).is_err());
        })
        .unwrap();
    worker.join().unwrap();
}

/// `[shape.shape.shape...]` nested `levels` deep with a sphere at the bottom.
fn deep_toml(levels: usize) -> String {
    let mut text = String::new();
    let mut header = String::from("shape");
    for _ in 0..levels {
        text.push_str(&format!("[{header}]\ntype = \"round\"\nradius = 0.01\n"));
        header.push_str(".shape");
    }
    text.push_str(&format!("[{header}]\ntype = \"sphere\"\nradius = 1\n"));
    text
}

#[test]
fn deep_nesting_is_refused_not_a_crash() {
    // Moderate depth is fine.
    let ok = SceneFile::parse(&deep_toml(60), Format::Toml).unwrap();
    assert_eq!(ok.shape.depth(), 61);
    assert!(ok.shape.build(Path::new(".")).is_ok());

    // Far too deep, in every way TOML can nest.
    let e = parse_err(&deep_toml(1000), Format::Toml, "deep.toml");
    assert!(e.to_string().contains("nests deeper than"), "{e}");
    let inline = format!(
        "[shape]\ntype = \"expr\"\nexpr = \"x\"\ncolor = {}0{}\n",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let e = parse_err(&inline, Format::Toml, "deep.toml");
    assert!(matches!(e, SceneError::Parse { line: 4, .. }), "{e:?}");
    let tables = format!(
        "shape = {}{}\n",
        "{a = ".repeat(100_000),
        "}".repeat(100_000)
    );
    assert!(SceneFile::parse(&tables, Format::Toml).is_err());
    let dotted = format!("{} = 1\n", vec!["a"; 100_000].join("."));
    assert!(SceneFile::parse(&dotted, Format::Toml).is_err());

    let json = format!(
        "{}{{\"type\": \"sphere\", \"radius\": 1}}{}",
        "{\"type\": \"round\", \"radius\": 0.01, \"shape\": ".repeat(100_000),
        "}".repeat(100_000)
    );
    let json = format!("{{\"shape\": {json}}}");
    let e = parse_err(&json, Format::Json, "deep.json");
    // Level 65 is the 64th `round` object: after `{"shape": ` and 63 openings.
    let column = 10 + 63 * r#"{"type": "round", "radius": 0.01, "shape": "#.len() + 1;
    let expected = format!("deep.json:1:{column}: the file nests deeper than 64 levels");
    assert!(e.to_string().starts_with(&expected), "{e}");

    // A tree built in code is measured before it is built.
    let mut desc = ShapeDesc::Sphere {
        radius: 1.0,
        color: None,
    };
    for _ in 0..MAX_DEPTH {
        desc = ShapeDesc::Round {
            radius: 0.0,
            shape: Box::new(desc),
            color: None,
        };
    }
    let e = desc.build(Path::new(".")).unwrap_err();
    assert!(e.to_string().contains("levels deep"), "{e}");
    let scene = SceneFile::new(desc);
    assert!(matches!(
        scene.to_toml_string(),
        Err(SceneError::Serialize { .. })
    ));

    // A tree within the depth limit whose text would nest too deeply (each
    // level of `children` is two levels of JSON) is not written.
    let mut desc = ShapeDesc::Sphere {
        radius: 1.0,
        color: None,
    };
    for _ in 0..40 {
        desc = ShapeDesc::Union {
            k: 0.0,
            children: vec![desc],
            color: None,
        };
    }
    assert!(desc.build(Path::new(".")).is_ok());
    let e = SceneFile::new(desc).to_json_string().unwrap_err();
    assert!(e.to_string().contains("would nest deeper than 64"), "{e}");
}

#[test]
fn oversized_files_are_refused_before_reading() {
    let dir = temp_dir("large");
    let path = dir.join("huge.json");
    let file = std::fs::File::create(&path).unwrap();
    // Sparse: takes no disk space.
    file.set_len(MAX_FILE_SIZE + 1).unwrap();
    drop(file);
    match load(&path).unwrap_err() {
        SceneError::TooLarge { size, limit, .. } => {
            assert_eq!(size, MAX_FILE_SIZE + 1);
            assert_eq!(limit, MAX_FILE_SIZE);
        }
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn hostile_text_never_panics() {
    // Truncations of valid scenes and a few odd inputs: all errors or successes, no panic.
    for text in [EXAMPLE_JSON, EXAMPLE_TOML] {
        let format = if text == EXAMPLE_JSON {
            Format::Json
        } else {
            Format::Toml
        };
        for end in (0..text.len()).step_by(7) {
            if text.is_char_boundary(end) {
                let _ = load_str(&text[..end], format, Path::new("."));
            }
        }
    }
    for text in [
        "",
        "\u{feff}",
        "[shape]\ntype = \"sphere\"\nradius = nan\n",
        "[shape]\ntype = \"sphere\"\nradius = inf\n",
        "[shape]\ntype = \"box\"\nsize = -1\n",
        "[shape]\ntype = \"blobs\"\nradius = 1\nthreshold = 0.5\n",
        "[shape]\ntype = \"union\"\nchildren = []\n",
        "[shape]\ntype = \"scale\"\nfactor = [1, 1, 1, 1]\nshape = {type = \"sphere\", radius = 1}\n",
        "[shape]\ntype = \"twist\"\nrate = 1\nshape = {type = \"plane\", normal = [0, 1, 0]}\n",
        "[shape]\ntype = \"repeat\"\nperiod = 0\nshape = {type = \"sphere\", radius = 1}\n",
        "[shape]\ntype = \"repeat\"\nperiod = 1\ncount = [-1, 0, 0]\nshape = {type = \"sphere\", radius = 1}\n",
        "[shape]\ntype = \"vm\"\npath = \"\"\n",
        "[shape]\ntype = \"expr\"\nexpr = \"((((((\"\n",
    ] {
        assert!(load_str(text, Format::Toml, Path::new(".")).is_err(), "{text}");
    }
}

/// Serde reads derived structs from sequences of their fields too; a scene
/// file never means that, so lists where tables belong are refused, with
/// the place and what belongs there.
#[test]
fn structs_written_as_lists_are_refused() {
    let sphere = r#"{"type": "sphere", "radius": 1}"#;
    let json_cases = [
        (
            format!("[null, null, {{}}, {sphere}]"),
            "a scene: a table/object",
        ),
        (
            format!(r#"{{"camera": [[0, 0, 5], [0, 0, 0], [0, 1, 0], 45], "shape": {sphere}}}"#),
            "a camera: a table/object",
        ),
        (
            format!(r#"{{"lights": [[[0, -1, 0], null, [1, 1, 1], 1]], "shape": {sphere}}}"#),
            "a light: a table/object",
        ),
        (
            format!(r#"{{"render": [64, 64], "shape": {sphere}}}"#),
            "render settings: a table/object",
        ),
    ];
    for (text, expected) in &json_cases {
        let e = SceneFile::parse_named(text, Format::Json, "list.json").unwrap_err();
        let message = e.to_string();
        assert!(matches!(e, SceneError::Parse { .. }), "{message}");
        assert!(message.starts_with("list.json:1:"), "{message}");
        assert!(message.contains("invalid type: sequence"), "{message}");
        assert!(message.contains(expected), "{message}");
    }
    let toml = "camera = [[0, 0, 5], [0, 0, 0], [0, 1, 0], 45]\n\n\
                [shape]\ntype = \"sphere\"\nradius = 1\n";
    let e = SceneFile::parse_named(toml, Format::Toml, "list.toml").unwrap_err();
    let message = e.to_string();
    assert!(message.starts_with("list.toml:1:"), "{message}");
    assert!(message.contains("a camera: a table/object"), "{message}");
    // Tables are still tables.
    let ok = format!(r#"{{"camera": {{"fov": 30}}, "render": {{"width": 8}}, "shape": {sphere}}}"#);
    let scene = SceneFile::parse(&ok, Format::Json).unwrap();
    assert_eq!(scene.camera.unwrap().fov, 30.0);
}

#[test]
fn orthographic_cameras_need_their_height_and_only_they_take_one() {
    let scene = |camera: &str| {
        load_str(
            &format!("[camera]\n{camera}\n[shape]\ntype = \"sphere\"\nradius = 1\n"),
            Format::Toml,
            Path::new("."),
        )
    };
    let ortho = scene("projection = \"orthographic\"\nheight = 2.5").unwrap();
    assert_eq!(
        ortho.camera.to_trace().unwrap().projection,
        sdfray_trace::Projection::Orthographic { height: 2.5 }
    );
    // It is written back with its keys.
    let text = ortho.description.to_json_string().unwrap();
    assert!(
        text.contains("\"projection\":\"orthographic\"")
            || text.contains("\"projection\": \"orthographic\""),
        "{text}"
    );
    let err = scene("projection = \"orthographic\"")
        .unwrap_err()
        .to_string();
    assert!(err.contains("camera") && err.contains("height"), "{err}");
    let err = scene("height = 2").unwrap_err().to_string();
    assert!(
        err.contains("camera") && err.contains("orthographic"),
        "{err}"
    );
    let err = scene("projection = \"fisheye\"").unwrap_err().to_string();
    assert!(
        err.contains("fisheye") || err.contains("projection"),
        "{err}"
    );
}

#[test]
fn eases_and_transitions_refuse_bad_input_by_name_and_place() {
    let bad = [
        (
            r#"{"shape": {"type": "bend_radial", "r0": 0, "r1": 1, "dz": 1, "ease": "in_bogus", "shape": {"type": "sphere", "radius": 1}}}"#,
            "unknown ease `in_bogus`",
        ),
        (
            r#"{"shape": {"type": "transition_linear", "children": [{"type": "sphere", "radius": 1}]}}"#,
            "exactly two children",
        ),
        (
            r#"{"shape": {"type": "bend_linear", "p0": [1, 0, 0], "p1": [1, 0, 0], "v": [0, 1, 0], "shape": {"type": "sphere", "radius": 1}}}"#,
            "p0 and p1 must differ",
        ),
    ];
    for (text, want) in bad {
        let e = load_str(text, Format::Json, Path::new("."))
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains(want) && e.contains("shape"), "{e}");
    }
}

#[test]
fn an_up_axis_turns_the_default_camera_and_key_light() {
    let dir = Path::new(".");
    let shape = "[shape]\ntype = \"sphere\"\nradius = 1\n";
    let z_up = load_str(&format!("[render]\nup = \"z\"\n{shape}"), Format::Toml, dir).unwrap();
    // The default camera at [0, 0, 5] with y up, turned y → z: at [0, −5, 0], z up.
    assert_eq!(z_up.camera.position, [0.0, -5.0, 0.0]);
    assert_eq!(z_up.camera.up, Some([0.0, 0.0, 1.0]));
    let key = Light::default_key();
    let turned = Light::default_key_for(sdfray_render::UpAxis::Z);
    assert_eq!(z_up.lights, vec![turned]);
    match (key.kind, turned.kind) {
        (LightKind::Directional { direction: d }, LightKind::Directional { direction: t }) => {
            assert_eq!(t, [d[0], -d[2], d[1]]);
        }
        _ => panic!("the key light is directional"),
    }
    // A camera without `up` takes the axis; one with it keeps its own, and
    // lights written in the file stay as written.
    let written = load_str(
        &format!(
            "[render]\nup = \"z\"\n[camera]\nposition = [3, -4, 1]\n[[lights]]\ndirection = [0, 0, -1]\n{shape}"
        ),
        Format::Toml,
        dir,
    )
    .unwrap();
    assert_eq!(written.camera.up, Some([0.0, 0.0, 1.0]));
    assert_eq!(written.camera.position, [3.0, -4.0, 1.0]);
    assert_eq!(
        written.lights[0].kind,
        LightKind::Directional {
            direction: [0.0, 0.0, -1.0]
        }
    );
    let own = load_str(
        &format!("[render]\nup = \"z\"\n[camera]\nup = [0, 1, 0]\n{shape}"),
        Format::Toml,
        dir,
    )
    .unwrap();
    assert_eq!(own.camera.up, Some([0.0, 1.0, 0.0]));
    // Without the setting nothing moves.
    let plain = load_str(shape, Format::Toml, dir).unwrap();
    assert_eq!(plain.camera.position, [0.0, 0.0, 5.0]);
    assert_eq!(plain.lights, vec![Light::default_key()]);
    // A bad axis is an error at `render.up`.
    let e = load_str(
        &format!("[render]\nup = \"upwards\"\n{shape}"),
        Format::Toml,
        dir,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("render.up") && e.contains("not an axis"), "{e}");
}
