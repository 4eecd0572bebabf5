//! The `sdfray` binary end to end: outputs, analytic depth, statistics,
//! errors and exit codes, determinism, and a golden image.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_sdfray");

fn sdfray(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the sdfray binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        stdout(o),
        stderr(o)
    );
}

/// Writes `text` as `name` in a fresh temporary folder; returns (folder, file).
fn scene_file(name: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const SPHERE: &str = r#"
[camera]
position = [0, 0, 4]
look_at = [0, 0, 0]
fov = 45

[render]
eps = 1e-5

[shape]
type = "sphere"
radius = 1
"#;

/// The workspace's `scenes` folder.
fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// Reads a `<f4` C-order 2-D `.npy` file: (shape, values).
fn read_npy(path: &Path) -> ((usize, usize), Vec<f32>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert_eq!((10 + header_len) % 64, 0, "data must start 64-byte aligned");
    let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
    assert!(header.contains("'descr': '<f4'"), "{header}");
    assert!(header.contains("'fortran_order': False"), "{header}");
    let shape = header.split("'shape': (").nth(1).unwrap();
    let shape = shape.split(')').next().unwrap();
    let dims: Vec<usize> = shape
        .split(',')
        .map(|d| d.trim().parse().unwrap())
        .collect();
    let data: Vec<f32> = bytes[10 + header_len..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(data.len(), dims[0] * dims[1]);
    ((dims[0], dims[1]), data)
}

#[test]
fn render_writes_a_png_of_the_requested_size() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let out = dir.path().join("out.png");
    let o = sdfray(&["render", s(&scene), "-o", s(&out), "--size", "64x48"]);
    assert_ok(&o);
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 48));
    // The sphere is in the middle and lit; the corners are sky.
    let centre = img.get_pixel(32, 24);
    let corner = img.get_pixel(0, 0);
    assert_ne!(centre, corner);
    // Quiet on a pipe: no progress bar, nothing on stderr.
    assert_eq!(stderr(&o), "");
    // No temporary files are left next to the output.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn depth_of_a_unit_sphere_is_the_ray_sphere_intersection() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let (w, h) = (80usize, 60usize);
    let depth = dir.path().join("depth.npy");
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.path().join("img.png")),
        "--size",
        "80x60",
        "--depth",
        s(&depth),
    ]);
    assert_ok(&o);
    let (shape, data) = read_npy(&depth);
    assert_eq!(shape, (h, w));
    // Rays from (0, 0, 4) towards −z through pixel centres, vertical fov 45°.
    let tan_half = (45f64.to_radians() / 2.0).tan();
    let aspect = w as f64 / h as f64;
    let (mut hits, mut misses) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let sx = ((x as f64 + 0.5) / w as f64 * 2.0 - 1.0) * aspect * tan_half;
            let sy = (1.0 - (y as f64 + 0.5) / h as f64 * 2.0) * tan_half;
            let len = (sx * sx + sy * sy + 1.0).sqrt();
            let d = [sx / len, sy / len, -1.0 / len];
            // |o + t d|² = 1 with o = (0, 0, 4): t² + 2·4·d_z t + 15 = 0.
            let b = 4.0 * d[2];
            let disc = b * b - 15.0;
            let got = data[y * w + x];
            if disc > 1e-2 {
                let t = -b - disc.sqrt();
                assert!(
                    (got as f64 - t).abs() < 1e-3,
                    "pixel ({x}, {y}): depth {got}, expected {t}"
                );
                hits += 1;
            } else if disc < -1e-2 {
                assert_eq!(got, f32::INFINITY, "pixel ({x}, {y}) should miss");
                misses += 1;
            }
        }
    }
    assert!(hits > 500 && misses > 500, "{hits} hits, {misses} misses");
}

#[test]
fn exr_depth_is_written() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let depth = dir.path().join("depth.exr");
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.path().join("img.png")),
        "--size",
        "32x24",
        "--depth",
        s(&depth),
    ]);
    assert_ok(&o);
    let bytes = std::fs::read(&depth).unwrap();
    assert_eq!(
        &bytes[..4],
        &[0x76, 0x2f, 0x31, 0x01],
        "OpenEXR magic number"
    );
}

#[test]
fn stats_have_their_fields_and_sane_values() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let stats = dir.path().join("stats.json");
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.path().join("img.png")),
        "--size",
        "40x30",
        "--stats",
        s(&stats),
        "--method",
        "relaxed",
    ]);
    assert_ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    let n = |k: &str| v[k].as_u64().unwrap_or_else(|| panic!("no field {k}: {v}"));
    assert_eq!(n("pixels"), 1200);
    assert_eq!(n("hits") + n("misses") + n("exhausted"), 1200);
    assert!(n("hits") > 100);
    for counter in ["iterations", "evals", "bound_evals"] {
        let c = &v[counter];
        let (sum, mean, max) = (
            c["sum"].as_u64().unwrap(),
            c["mean"].as_f64().unwrap(),
            c["max"].as_u64().unwrap(),
        );
        assert!(
            mean <= max as f64 + 1e-9,
            "{counter}: mean {mean} > max {max}"
        );
        assert!((mean * 1200.0 - sum as f64).abs() < 1e-6 * sum as f64 + 1e-9);
    }
    assert!(v["evals"]["mean"].as_f64().unwrap() >= v["iterations"]["mean"].as_f64().unwrap());
    assert_eq!(n("normal_evals"), n("hits"));
    assert!(v["time_ms"].as_f64().unwrap() > 0.0);
    assert_eq!(v["settings"]["method"], "relaxed");
    assert_eq!(v["settings"]["normals"], "dual");
    assert_eq!(v["settings"]["eps"].as_f64().unwrap() as f32, 1e-5);
}

#[test]
fn normal_map_and_steps_map_are_pngs() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let normals = dir.path().join("n.png");
    let steps = dir.path().join("s.png");
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.path().join("img.png")),
        "--size",
        "64x48",
        "--normal-map",
        s(&normals),
        "--steps-map",
        s(&steps),
    ]);
    assert_ok(&o);
    let n = image::open(&normals).unwrap().to_rgb8();
    assert_eq!(n.dimensions(), (64, 48));
    assert_eq!(n.get_pixel(0, 0).0, [0, 0, 0], "misses are black");
    // The sphere's centre faces the camera: n ≈ (0, 0, 1) → (128, 128, 255).
    let c = n.get_pixel(32, 24).0;
    assert!(
        c[2] > 250 && (c[0] as i32 - 128).abs() < 8 && (c[1] as i32 - 128).abs() < 8,
        "{c:?}"
    );
    // The heatmap has its colour bar underneath.
    let st = image::open(&steps).unwrap().to_rgb8();
    assert!(st.width() >= 64 && st.height() > 48);
}

/// `--tape-map`: where pruning simplified the tape. A union of two spheres far
/// apart: pixels on one sphere run a tape of one sphere, shorter than the
/// full tape, and pixels proved empty run none (the colour map's 0).
#[test]
fn the_tape_map_shows_shorter_tapes_where_pruning_simplified() {
    let scene_text = "[camera]\nposition = [0, 0, 6]\n[render]\nshadows = false\n\
        [shape]\ntype = \"union\"\nchildren = [\n\
        { type = \"translate\", offset = [-1.2, 0, 0], shape = { type = \"sphere\", radius = 0.8 } },\n\
        { type = \"translate\", offset = [1.2, 0, 0], shape = { type = \"sphere\", radius = 0.8 } },\n]\n";
    let (dir, scene) = scene_file("two.toml", scene_text);
    let map = dir.path().join("tape.png");
    let stats = dir.path().join("stats.json");
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.path().join("img.png")),
        "--size",
        "96x48",
        "--tape-map",
        s(&map),
        "--stats",
        s(&stats),
    ]);
    assert_ok(&o);
    let st: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let full = st["tape_len"].as_u64().unwrap();
    let prune = &st["prune"];
    assert!(
        prune["tile_tape_len_min"].as_u64().unwrap() < full,
        "{prune}"
    );
    assert!(prune["tiles_empty"][2].as_u64().unwrap() > 0, "{prune}");
    let img = image::open(&map).unwrap().to_rgb8();
    assert!(
        img.width() >= 96 && img.height() > 48,
        "with its colour bar"
    );
    // A corner (proved empty) and a sphere's centre differ in colour.
    assert_ne!(img.get_pixel(0, 0).0, img.get_pixel(24, 24).0);
    // Without pruning the same flag maps the full tape everywhere it ran.
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.path().join("img.png")),
        "--size",
        "96x48",
        "--no-prune",
        "--tape-map",
        s(&map),
    ]);
    assert_ok(&o);
}

#[test]
fn malformed_scenes_report_file_line_and_column() {
    let (_dir, scene) = scene_file(
        "bad.toml",
        "[camera]\nposition = [0, 0, 4]\nfov = \n[shape]\ntype = \"sphere\"\nradius = 1\n",
    );
    let o = sdfray(&["render", s(&scene), "--size", "8"]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.starts_with("sdfray: error: "), "{err}");
    assert!(err.contains("bad.toml:3:"), "no file:line:col in {err}");
    assert!(!err.contains("panicked"), "{err}");

    let (_dir, scene) = scene_file(
        "bad.json",
        "{\"shape\": {\"type\": \"sphere\", \"radius\": -1}}",
    );
    let o = sdfray(&["info", s(&scene)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("radius"), "{}", stderr(&o));

    let o = sdfray(&["render", "/no/such/scene.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("/no/such/scene.toml"), "{}", stderr(&o));
}

#[test]
fn unknown_methods_list_the_valid_ones() {
    let (_dir, scene) = scene_file("sphere.toml", SPHERE);
    let o = sdfray(&["render", s(&scene), "--method", "warp-drive"]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    for m in [
        "sphere",
        "relaxed",
        "auto-relaxed",
        "segment",
        "march-bisect",
    ] {
        assert!(err.contains(m), "{m} not listed in {err}");
    }
    // The same from a scene file.
    let (_dir, scene) = scene_file(
        "m.toml",
        "[render]\nmethod = \"warp-drive\"\n[shape]\ntype = \"sphere\"\nradius = 1\n",
    );
    let o = sdfray(&["render", s(&scene), "--size", "8"]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("warp-drive") && err.contains("sphere-planar") && err.contains("segment"),
        "{err}"
    );
}

#[test]
fn bad_sizes_are_refused_before_any_work() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    for size in ["0x10", "100000x100000", "16385x1", "10x"] {
        let out = dir.path().join("never.png");
        let start = std::time::Instant::now();
        let o = sdfray(&["render", s(&scene), "--size", size, "-o", s(&out)]);
        assert_eq!(o.status.code(), Some(2), "{size}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(size), "{err}");
        assert!(start.elapsed().as_secs() < 5);
        assert!(!out.exists());
    }
    let o = sdfray(&["render", s(&scene), "--size", "0x10"]);
    assert!(stderr(&o).contains("at least 1 pixel"), "{}", stderr(&o));
    let o = sdfray(&["render", s(&scene), "--size", "100000x100000"]);
    assert!(stderr(&o).contains("at most 16384"), "{}", stderr(&o));
    // Sizes from the scene file are checked too.
    let (_d, big) = scene_file(
        "big.toml",
        "[render]\nwidth = 16384\nheight = 16384\n[shape]\ntype = \"sphere\"\nradius = 1\n",
    );
    let o = sdfray(&["render", s(&big), "-o", s(&dir.path().join("big.png"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("64 Mi pixels"), "{}", stderr(&o));
}

#[test]
fn unwritable_outputs_fail_and_leave_no_file() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let missing = dir.path().join("no/such/folder/out.png");
    let o = sdfray(&["render", s(&scene), "--size", "16", "-o", s(&missing)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    assert!(!missing.exists());
    // A bad side output stops the render before the main image is written.
    let out = dir.path().join("out.png");
    let o = sdfray(&[
        "render",
        s(&scene),
        "--size",
        "16",
        "-o",
        s(&out),
        "--depth",
        s(&dir.path().join("nowhere/d.npy")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!out.exists());
    let o = sdfray(&[
        "render",
        s(&scene),
        "--size",
        "16",
        "-o",
        s(&out),
        "--depth",
        s(&dir.path().join("d.tiff")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains(".exr or .npy"), "{}", stderr(&o));
    let entries: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(entries.len(), 1, "only the scene is left");
}

/// Whether a failed `--device gpu` run failed for want of an adapter: then
/// it must have said so, and (unless `SDFRAY_REQUIRE_GPU=1`) the test skips.
fn no_adapter(o: &Output) -> bool {
    if o.status.code() == Some(1) && stderr(o).contains("no GPU adapter") {
        assert_ne!(
            std::env::var("SDFRAY_REQUIRE_GPU").as_deref(),
            Ok("1"),
            "SDFRAY_REQUIRE_GPU=1, but: {}",
            stderr(o)
        );
        eprintln!("skipped: {}", stderr(o).trim());
        return true;
    }
    false
}

#[test]
fn gpu_renders_what_the_cpu_renders() {
    // Plain, and with a refiner and the cone pre-pass (on the GPU too).
    for extra in [&[][..], &["--refine", "itp", "--cone-tile", "8"][..]] {
        gpu_renders_what_the_cpu_renders_with(extra);
    }
}

fn gpu_renders_what_the_cpu_renders_with(extra: &[&str]) {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let run = |device: &str| {
        let (out, stats) = (
            dir.path().join(format!("{device}.png")),
            dir.path().join(format!("{device}.json")),
        );
        let mut args = vec![
            "render",
            s(&scene),
            "--device",
            device,
            "--method",
            "relaxed",
            "--no-prune",
            "--size",
            "40x30",
            "-o",
            s(&out),
            "--stats",
            s(&stats),
        ];
        args.extend_from_slice(extra);
        let o = sdfray(&args);
        (o, out, stats)
    };
    let (o, out, stats) = run("gpu");
    if no_adapter(&o) {
        assert!(!out.exists() && !stats.exists(), "no output files");
        return;
    }
    assert_ok(&o);
    assert!(stdout(&o).contains(" on gpu: "), "{}", stdout(&o));
    let gpu: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert!(
        gpu["device"].as_str().unwrap().starts_with("gpu: "),
        "{gpu}"
    );
    let (o, _, stats) = run("cpu");
    assert_ok(&o);
    let cpu: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(cpu["device"], "cpu");
    assert_eq!(gpu["hits"], cpu["hits"]);
    assert!(gpu["hits"].as_u64().unwrap() > 100);
    let (g, c) = (
        gpu["evals"]["sum"].as_f64().unwrap(),
        cpu["evals"]["sum"].as_f64().unwrap(),
    );
    assert!((g - c).abs() <= 0.01 * c, "evaluations: gpu {g}, cpu {c}");
    if !extra.is_empty() {
        assert_eq!(gpu["settings"]["cone_tile"], 8, "{gpu}");
        assert!(gpu["refine_evals"].as_u64().unwrap() > 0, "{gpu}");
    }
}

#[test]
fn gpu_refusals_exit_1_and_write_nothing() {
    // No finite global bound: the sphere family's steps need one.
    let unbounded = SPHERE.replace(
        "type = \"sphere\"\nradius = 1",
        "type = \"expr\"\nexpr = \"(x*x + y*y + z*z - 1) / (3 + x)\"",
    );
    let (dir, scene) = scene_file("unbounded.toml", &unbounded);
    let out = dir.path().join("i.png");
    for (flags, says) in [
        (
            &["--method", "sphere"][..],
            "no finite global Lipschitz bound",
        ),
        (
            &["--method", "relaxed", "--refine", "itp", "--cone-tile", "8"][..],
            "--method segment",
        ),
    ] {
        let mut args = vec!["render", s(&scene), "--device", "gpu", "-o", s(&out)];
        args.extend_from_slice(flags);
        let o = sdfray(&args);
        assert_eq!(o.status.code(), Some(1), "{flags:?}: {}", stderr(&o));
        assert!(!out.exists(), "{flags:?}: no output");
        // Refused before any adapter is looked for.
        assert!(stderr(&o).contains(says), "{flags:?}: {}", stderr(&o));
    }
}

#[test]
fn bench_on_the_gpu_times_what_it_runs_and_names_what_it_refuses() {
    let o = sdfray(&[
        "bench",
        "--device",
        "gpu",
        "--size",
        "8",
        "--scenes",
        "grazing-plane,blobs-1001",
        "--methods",
        "march-bisect,segment",
        "--repeats",
        "3",
        "--json",
    ]);
    if no_adapter(&o) {
        return;
    }
    assert_ok(&o);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let records = v.as_array().unwrap();
    let names: Vec<String> = records
        .iter()
        .map(|r| {
            format!(
                "{} {}",
                r["scene"].as_str().unwrap(),
                r["method"].as_str().unwrap()
            )
        })
        .collect();
    // The blob set too: on a driver with a loop cap (llvmpipe), in several
    // dispatches.
    assert_eq!(
        names,
        [
            "blobs-1001 march-bisect",
            "blobs-1001 segment",
            "grazing-plane march-bisect",
            "grazing-plane segment"
        ],
        "{names:?}"
    );
    for r in records {
        assert!(r["device"].as_str().unwrap().starts_with("gpu: "), "{r}");
        assert_eq!(r["rays"], 64);
        assert_eq!(r["repeats"], 3);
        assert!(r["compile_ms"].as_f64().unwrap() > 0.0, "{r}");
        assert!(r["trace_ms"].as_f64().unwrap() > 0.0, "{r}");
        assert!(r["agreement"].as_f64().unwrap() >= 0.9, "{r}");
    }
    // What the GPU does not run is named; with nothing left, exit code 1.
    let o = sdfray(&[
        "bench",
        "--device",
        "gpu",
        "--size",
        "8",
        "--scenes",
        "colonnade",
        "--methods",
        "sphere",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("nothing to bench on the GPU")
            && stderr(&o).contains("colonnade sphere: ")
            && stderr(&o).contains("no finite global Lipschitz bound"),
        "{}",
        stderr(&o)
    );
    let o = sdfray(&["bench", "--scenes", "nowhere"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no scene `nowhere`"), "{}", stderr(&o));
}

#[test]
fn info_names_the_gpu_adapter() {
    let (_dir, scene) = scene_file("sphere.toml", SPHERE);
    let o = sdfray(&["info", s(&scene), "--device", "gpu"]);
    if no_adapter(&o) {
        return;
    }
    assert_ok(&o);
    let out = stdout(&o);
    let line = out
        .lines()
        .find(|l| l.starts_with("gpu:"))
        .unwrap_or_default();
    assert!(line.len() > "gpu:".len() + 4, "{out}");
    assert!(out.contains("the model lowers to WGSL"), "{out}");
}

fn validate_glsl(src: &str, stage: naga::ShaderStage) {
    let module = naga::front::glsl::Frontend::default()
        .parse(&naga::front::glsl::Options::from(stage), src)
        .unwrap_or_else(|e| panic!("{}\n{src}", e.emit_to_string(src)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("{}\n{src}", e.emit_to_string(src)));
}

#[test]
fn shaders_of_every_flavour_validate() {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/suite/primitives.toml");
    let dir = tempfile::tempdir().unwrap();
    // The sphere-tracing family, `march-bisect` and `segment` (its interval
    // code, on a small tape: gyroid-sphere).
    let gyroid = scene.with_file_name("gyroid-sphere.toml");
    for (method, scene, lang, file) in [
        ("relaxed", &scene, "wgsl", "p.wgsl"),
        ("relaxed", &scene, "glsl", "p.glsl"),
        ("relaxed", &scene, "shadertoy", "toy.glsl"),
        ("march-bisect", &scene, "wgsl", "mb.wgsl"),
        ("march-bisect", &scene, "glsl", "mb.glsl"),
        ("march-bisect", &scene, "shadertoy", "mb-toy.glsl"),
        ("segment", &gyroid, "wgsl", "seg.wgsl"),
        ("segment", &gyroid, "glsl", "seg.glsl"),
        ("segment", &gyroid, "shadertoy", "seg-toy.glsl"),
    ] {
        let out = dir.path().join(file);
        let o = sdfray(&[
            "shader",
            s(scene),
            "--method",
            method,
            "--lang",
            lang,
            "-o",
            s(&out),
        ]);
        assert_ok(&o);
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(
            text.contains(&format!("tracer `{method}`")),
            "{method} {lang}"
        );
        match lang {
            "wgsl" => {
                let module = sdfray_gpu::validate_wgsl(&text).unwrap();
                assert!(module.entry_points.iter().any(|e| e.name == "fs_main"));
                assert!(text.contains("struct View"));
            }
            "glsl" => validate_glsl(&text, naga::ShaderStage::Fragment),
            _ => {
                assert!(text.contains("void mainImage(out vec4 fragColor, in vec2 fragCoord)"));
                assert!(!text.contains("#version"), "Shadertoy adds its own header");
                // What Shadertoy wraps around an image pass.
                let wrapped = format!(
                    "#version 450\nlayout(std140, binding = 1) uniform ShadertoyInputs {{ vec3 iResolution; }};\n\
                     layout(location = 0) out vec4 shadertoy_out;\n{text}\n\
                     void main() {{ mainImage(shadertoy_out, gl_FragCoord.xy); }}\n"
                );
                validate_glsl(&wrapped, naga::ShaderStage::Fragment);
            }
        }
    }
    // With a refiner (its code and setting baked in).
    for (lang, file) in [("wgsl", "r.wgsl"), ("glsl", "r.glsl")] {
        let out = dir.path().join(file);
        let o = sdfray(&[
            "shader",
            s(&scene),
            "--method",
            "relaxed",
            "--refine",
            "newton",
            "--lang",
            lang,
            "-o",
            s(&out),
        ]);
        assert_ok(&o);
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains("refiner `newton`"), "{lang}");
        if lang == "wgsl" {
            assert!(text.contains("params.refine = 4u;"));
            sdfray_gpu::validate_wgsl(&text).unwrap();
        } else {
            validate_glsl(&text, naga::ShaderStage::Fragment);
        }
    }
    // What exported shaders do not hold is refused, naming it: blob sets.
    let blobs = scene.with_file_name("blobs-1001.json");
    let out = dir.path().join("blobs.wgsl");
    let o = sdfray(&["shader", s(&blobs), "--method", "sphere", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("`blobs`"), "{}", stderr(&o));
    assert!(!out.exists());
}

#[test]
fn flags_override_the_scene() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let stats = dir.path().join("s.json");
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.path().join("i.png")),
        "--size",
        "20x10",
        "--method",
        "segment",
        "--max-steps",
        "77",
        "--pixel-eps",
        "--normals",
        "central",
        "--refine",
        "itp",
        "--cone-tile",
        "4",
        "--camera-pos",
        "0,-0.5,3",
        "--no-shadows",
        "--ao",
        "--stats",
        s(&stats),
    ]);
    assert_ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(20), Some(10))
    );
    let st = &v["settings"];
    assert_eq!(st["method"], "segment");
    assert_eq!(st["max_steps"], 77);
    assert_eq!(st["pixel_eps"], true);
    assert_eq!(st["normals"], "central");
    assert_eq!(st["refine"], "itp");
    assert_eq!(st["cone_tile"], 4);
    assert_eq!(st["shadows"], false);
    assert_eq!(st["ao"], true);
    assert!(st.get("ambient_occlusion").is_none(), "{st}");
    assert_eq!(
        v["normal_evals"].as_u64().unwrap(),
        6 * v["hits"].as_u64().unwrap()
    );
}

#[test]
fn images_do_not_depend_on_the_thread_count() {
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/scene.toml");
    let dir = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let png = dir.path().join(format!("t{threads}.png"));
        let npy = dir.path().join(format!("t{threads}.npy"));
        let steps = dir.path().join(format!("s{threads}.png"));
        let o = sdfray(&[
            "render",
            s(&golden),
            "--threads",
            threads,
            "--size",
            "80x60",
            "--method",
            "auto-relaxed",
            "-o",
            s(&png),
            "--depth",
            s(&npy),
            "--steps-map",
            s(&steps),
        ]);
        assert_ok(&o);
        outputs.push([
            std::fs::read(&png).unwrap(),
            std::fs::read(&npy).unwrap(),
            std::fs::read(&steps).unwrap(),
        ]);
    }
    assert!(
        outputs[0] == outputs[1],
        "outputs differ between 1 and 2 threads"
    );
}

/// Golden image: the render of tests/golden/scene.toml must match the
/// committed tests/golden/scene.png within a mean absolute difference of
/// 1/255 per channel, and within 8/255 on all but 0.2 % of the pixels (a
/// silhouette pixel may flip between hit and miss on another CPU).
/// `SDFRAY_UPDATE_GOLDEN=1 cargo test -p sdfray-cli` rewrites the golden file.
#[test]
fn golden_image_matches() {
    let golden_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let golden = golden_dir.join("scene.png");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scene.png");
    let o = sdfray(&["render", s(&golden_dir.join("scene.toml")), "-o", s(&out)]);
    assert_ok(&o);
    if std::env::var_os("SDFRAY_UPDATE_GOLDEN").is_some() {
        std::fs::copy(&out, &golden).unwrap();
        eprintln!("updated {}", golden.display());
        return;
    }
    let want = image::open(&golden)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (write it with SDFRAY_UPDATE_GOLDEN=1)",
                golden.display()
            )
        })
        .to_rgb8();
    let got = image::open(&out).unwrap().to_rgb8();
    assert_eq!(got.dimensions(), want.dimensions());
    let pixels = (got.width() * got.height()) as f64;
    let mut sum = [0f64; 3];
    let mut far = 0usize;
    for (a, b) in got.pixels().zip(want.pixels()) {
        let mut worst = 0;
        for (total, (x, y)) in sum.iter_mut().zip(a.0.iter().zip(b.0)) {
            let d = (*x as i32 - y as i32).unsigned_abs();
            *total += d as f64;
            worst = worst.max(d);
        }
        if worst > 8 {
            far += 1;
        }
    }
    for (c, total) in sum.iter().enumerate() {
        let mean = total / pixels;
        assert!(
            mean <= 1.0,
            "channel {c}: mean absolute difference {mean:.3}/255 > 1/255"
        );
    }
    assert!(
        far as f64 <= 0.002 * pixels,
        "{far} pixels differ by more than 8/255 (allowed {:.0})",
        0.002 * pixels
    );
}

#[test]
fn compare_writes_a_mosaic_and_a_table() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let mosaic = dir.path().join("mosaic.png");
    let o = sdfray(&[
        "compare",
        s(&scene),
        "--methods",
        "sphere,relaxed,segment,sphere-planar,march-bisect",
        "-o",
        s(&mosaic),
        "--size",
        "32",
    ]);
    assert_ok(&o);
    let out = stdout(&o);
    assert!(out.contains("| method"), "{out}");
    for m in [
        "| sphere ",
        "| relaxed ",
        "| segment ",
        "sphere-planar (heuristic)",
        "march-bisect (heuristic)",
    ] {
        assert!(out.contains(m), "{m} missing from\n{out}");
    }
    // The first method's ratio is 1.
    let first = out.lines().find(|l| l.starts_with("| sphere ")).unwrap();
    assert!(first.trim_end().ends_with("1.000 |"), "{first}");
    let img = image::open(&mosaic).unwrap().to_rgb8();
    // Five panels of two 32-pixel images side by side, at least.
    assert!(
        img.width() >= 4 * 32 && img.height() >= 2 * 64,
        "{:?}",
        img.dimensions()
    );

    let o = sdfray(&[
        "compare",
        s(&scene),
        "--methods",
        "sphere,teleport",
        "--size",
        "8",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn info_describes_the_shape() {
    let o = sdfray(&["info", s(&scenes().join("showcase.toml"))]);
    assert_ok(&o);
    let out = stdout(&o);
    for key in [
        "nodes:",
        "exactness:",
        "lipschitz:",
        "bounds:",
        "tape:",
        "registers",
        "| kind",
        "| torus",
        "| twist",
    ] {
        assert!(out.contains(key), "{key} missing from\n{out}");
    }
    let o = sdfray(&["info", s(&scenes().join("suite/blobs-1001.json"))]);
    assert_ok(&o);
    assert!(stdout(&o).contains("| blobs"), "{}", stdout(&o));
}

#[test]
fn bench_runs_the_suite() {
    let o = sdfray(&["bench", "--size", "24"]);
    assert_ok(&o);
    let out = stdout(&o);
    assert!(out.contains("| scene"), "{out}");
    for scene in [
        "blobs-1001",
        "colonnade",
        "gyroid-sphere",
        "grazing-plane",
        "primitives",
        "twisted-bent",
    ] {
        assert!(out.contains(scene), "{scene} missing from\n{out}");
    }
    assert!(out.contains("march-bisect (heuristic)"));
    // 6 scenes × 7 methods, plus header and alignment rows.
    assert!(out.lines().filter(|l| l.starts_with('|')).count() >= 44);

    let o = sdfray(&[
        "bench",
        "--size",
        "8",
        "--json",
        "--methods",
        "sphere,segment",
    ]);
    assert_ok(&o);
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let records = v.as_array().unwrap();
    assert_eq!(records.len(), 12);
    for r in records {
        assert_eq!(r["rays"], 64);
        assert!(r["mean_evals"].as_f64().unwrap() <= r["max_evals"].as_f64().unwrap());
    }
}

#[test]
fn a_closed_stdout_is_a_quiet_exit() {
    let mut child = Command::new(BIN)
        .args(["bench", "--size", "8", "--methods", "sphere"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        stderr(&o)
    );
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

#[test]
fn usage_errors_exit_with_2() {
    let o = sdfray(&["render"]);
    assert_eq!(o.status.code(), Some(2));
    let o = sdfray(&["frobnicate"]);
    assert_eq!(o.status.code(), Some(2));
    let o = sdfray(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(stdout(&o).contains("render"));
}

#[test]
fn bake_writes_a_grid_that_reads_back_and_refuses_bad_paths() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sdfray-grid/tests/data/bunny.obj");
    let out = dir.path().join("bunny.sdfgrid");
    let o = sdfray(&[
        "bake",
        s(&mesh),
        "-o",
        s(&out),
        "--resolution",
        "32",
        "--mips",
    ]);
    assert_ok(&o);
    assert!(stdout(&o).contains("3674 triangles"), "{}", stdout(&o));
    let grid = sdfray_grid::GridMips::read(&out).unwrap();
    assert!(grid.level_count() >= 2);
    let longest = grid.fine().dims().into_iter().max().unwrap();
    assert!(
        (32..=40).contains(&longest),
        "{longest} nodes on the longest side"
    );
    let missing = sdfray(&["bake", "/no/such/mesh.obj", "-o", s(&out)]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).contains("/no/such/mesh.obj"));
    let bad_dir = dir.path().join("no-folder/x.sdfgrid");
    let o = sdfray(&["bake", s(&mesh), "-o", s(&bad_dir)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!bad_dir.exists());
}

/// A field with no known Lipschitz bound (a division) that NaNs outside
/// `x > -1` (a logarithm), seen through a box.
const UNBOUNDED: &str = r#"
[camera]
position = [0.3, 0.2, 5]
look_at = [0, 0, 0]
fov = 45

[render]
width = 32
height = 32

[shape]
type = "intersection"
children = [
  { type = "expr", expr = "(x*x + y*y + z*z - 1) / (2 + x) + 0*ln(x + 1.5)" },
  { type = "box", size = 4 },
]
"#;

#[test]
fn fields_without_a_bound_default_to_segment_and_the_sphere_family_warns() {
    let (dir, scene) = scene_file("u.toml", UNBOUNDED);
    let stats = dir.path().join("u.json");
    let png = dir.path().join("u.png");
    let o = sdfray(&["render", s(&scene), "-o", s(&png), "--stats", s(&stats)]);
    assert_ok(&o);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["settings"]["method"], "segment", "{json}");
    assert_eq!(json["settings"]["conservative"], true, "{json}");
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    // Rays that reach x ≤ −1.5 see NaN: reported, never hits.
    assert!(json["invalid"].as_u64().unwrap() > 0, "{json}");
    assert!(stdout(&o).contains("invalid"), "{}", stdout(&o));

    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&png),
        "--stats",
        s(&stats),
        "--method",
        "auto-relaxed",
    ]);
    assert_ok(&o);
    assert!(
        stderr(&o).contains("warning: the field has no known Lipschitz bound"),
        "{}",
        stderr(&o)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(json["settings"]["conservative"], false, "{json}");
    // A bound given by the user silences it.
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&png),
        "--method",
        "sphere",
        "--lipschitz",
        "5",
    ]);
    assert_ok(&o);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}

/// A scene with nothing but a camera and a shape: every setting its default.
const BARE: &str = r#"
[camera]
position = [0, 0.5, 4]
look_at = [0, 0, 0]
fov = 40

[shape]
type = "expr"
expr = "SHAPE"
"#;

#[test]
fn the_command_line_and_the_library_give_the_same_defaults() {
    // A shape with a known bound and one without (the default method differs).
    for (text, method) in [
        ("abs(x) - 1", "auto-relaxed"),
        ("(x*x + y*y + z*z - 1) / (3 + x)", "segment"),
    ] {
        let (dir, scene) = scene_file("bare.toml", &BARE.replace("SHAPE", text));
        let stats = dir.path().join("s.json");
        let o = sdfray(&[
            "render",
            s(&scene),
            "-o",
            s(&dir.path().join("o.png")),
            "--size",
            "8",
            "--stats",
            s(&stats),
        ]);
        assert_ok(&o);
        let cli: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();

        // The library with nothing set but the size, and the method rule.
        let shape = sdfray_shape::expr::parse(text).unwrap();
        let mut options = sdfray_render::RenderOptions::new(8, 8);
        options.settings.method = sdfray_trace::Method::default_for(shape.lipschitz(), None);
        let camera = sdfray_trace::Camera {
            position: glam::Vec3::new(0.0, 0.5, 4.0),
            look_at: glam::Vec3::ZERO,
            up: glam::Vec3::Y,
            fov: 40.0,
            projection: sdfray_trace::Projection::Perspective,
        };
        let lib = sdfray_render::render(&shape, &camera, &options).unwrap();
        let lib_stats = dir.path().join("lib.json");
        lib.write_stats(&lib_stats).unwrap();
        let lib: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&lib_stats).unwrap()).unwrap();
        assert_eq!(cli["settings"]["method"], method, "{text}");
        assert_eq!(cli["settings"], lib["settings"], "{text}");
        // And the defaults a scene file fills in are those too.
        let loaded = sdfray_scene::load(&scene).unwrap();
        let d = sdfray_render::RenderOptions::default();
        assert_eq!(loaded.render.eps, d.settings.eps);
        assert_eq!(loaded.render.max_steps, d.settings.max_steps);
        assert_eq!(loaded.render.t_max, d.settings.t_max);
        assert_eq!(loaded.render.shadows, d.shading.shadows);
        assert_eq!(loaded.render.ao, d.shading.ambient_occlusion);
        assert_eq!(
            (loaded.render.width, loaded.render.height),
            (d.width, d.height)
        );
        assert_eq!(loaded.render.background, None, "the sky, as the library's");
    }
}

/// A scene whose graph is `depth` nodes deep on its longest path: a union
/// (one level) of a coloured sphere and `min(x, …, x)` with `depth − 1`
/// arguments (a chain of `depth − 2` minimums over the leaf `x`).
fn deep_scene(depth: usize) -> String {
    let args = vec!["x"; depth - 1].join(",");
    format!(
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\n\
         [render]\nshadows = false\n\n\
         [shape]\ntype = \"union\"\nchildren = [\n  \
         {{ type = \"sphere\", radius = 0.5, color = [1, 0, 0] }},\n  \
         {{ type = \"expr\", expr = \"min({args})\" }},\n]\n"
    )
}

#[test]
fn the_deepest_accepted_graph_renders_compares_and_benches_and_one_more_level_is_refused() {
    let depth = sdfray_tape::MAX_DEPTH;
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("suite");
    std::fs::create_dir(&suite).unwrap();
    let scene = suite.join("deep.toml");
    std::fs::write(&scene, deep_scene(depth)).unwrap();
    let out = dir.path().join("deep.png");
    // Worker threads have small stacks: nothing may recurse per level there.
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&out),
        "--size",
        "8",
        "--threads",
        "3",
    ]);
    assert_ok(&o);
    assert!(stdout(&o).contains("8x8"), "{}", stdout(&o));
    let mosaic = dir.path().join("deep-compare.png");
    let o = sdfray(&[
        "compare",
        s(&scene),
        "-o",
        s(&mosaic),
        "--size",
        "8",
        "--threads",
        "2",
        "--methods",
        "sphere,segment",
    ]);
    assert_ok(&o);
    assert!(mosaic.exists());
    let o = sdfray(&["info", s(&scene)]);
    assert_ok(&o);
    assert!(stdout(&o).contains("1 coloured parts"), "{}", stdout(&o));
    let o = sdfray(&[
        "bench",
        "--suite",
        s(&suite),
        "--size",
        "8",
        "--threads",
        "2",
        "--methods",
        "sphere",
    ]);
    assert_ok(&o);
    assert!(stdout(&o).contains("| deep"), "{}", stdout(&o));

    std::fs::write(&scene, deep_scene(depth + 1)).unwrap();
    for args in [
        vec![
            "render",
            s(&scene),
            "-o",
            s(&out),
            "--size",
            "8",
            "--threads",
            "2",
        ],
        vec!["info", s(&scene)],
    ] {
        let o = sdfray(&args);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(s(&scene)), "{e}");
        assert!(e.contains(&format!("above the limit of {depth}")), "{e}");
        // The cause is said once.
        assert_eq!(e.matches("above the limit").count(), 1, "{e}");
    }
}

#[test]
fn an_infinite_far_end_in_a_scene_is_refused_not_traced_forever() {
    let text = "[render]\nmethod = \"march-bisect\"\nt_max = inf\n\n\
                [shape]\ntype = \"plane\"\nnormal = [0, 1, 0]\noffset = -1\n";
    let (dir, scene) = scene_file("far.toml", text);
    let out = dir.path().join("far.png");
    for args in [
        vec!["render", s(&scene), "-o", s(&out), "--size", "8"],
        vec![
            "compare",
            s(&scene),
            "-o",
            s(&out),
            "--size",
            "8",
            "--methods",
            "march-bisect",
        ],
    ] {
        let o = sdfray(&args);
        assert_eq!(o.status.code(), Some(1));
        let e = stderr(&o);
        assert!(e.contains("far.toml: render settings"), "{e}");
        assert!(e.contains("t_max must be a finite number ≤ 1e15"), "{e}");
    }
    assert!(!out.exists());
}

#[cfg(unix)]
#[test]
fn a_fifo_as_scene_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.toml");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    // Nothing ever writes to the FIFO: opening it would block forever.
    let o = sdfray(&["info", s(&fifo)]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("pipe.toml"), "{e}");
    assert!(
        e.contains("it is a FIFO (named pipe), not a regular file"),
        "{e}"
    );
}

#[test]
fn outputs_naming_the_same_file_are_refused_before_any_work() {
    let (dir, scene) = scene_file("s.toml", SPHERE);
    let out = dir.path().join("x.png");
    let same = dir.path().join(".").join("x.png");
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&out),
        "--normal-map",
        s(&same),
        "--size",
        "8",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("the image and the normal map would be the same file"),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn outputs_appear_all_or_not_at_all_and_keep_their_permissions() {
    let (dir, scene) = scene_file("s.toml", SPHERE);
    let image = dir.path().join("s.png");
    let depth = dir.path().join("s.npy");
    std::fs::write(&image, b"old").unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&image, std::fs::Permissions::from_mode(0o600)).unwrap();
    }
    // The statistics pass the checks (their folder exists) but cannot be
    // written (no file can be created in /proc): the image and the depth,
    // written before them, must not replace anything either.
    #[cfg(target_os = "linux")]
    {
        let stats = Path::new("/proc/sdfray-cli-test-stats.json");
        let o = sdfray(&[
            "render",
            s(&scene),
            "-o",
            s(&image),
            "--depth",
            s(&depth),
            "--stats",
            s(stats),
            "--size",
            "8",
        ]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("sdfray-cli-test-stats.json"),
            "{}",
            stderr(&o)
        );
        assert_eq!(std::fs::read(&image).unwrap(), b"old");
        assert!(!depth.exists());
        // No temporary file is left beside the outputs.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }
    // Everything written: the image keeps its 0600.
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&image),
        "--depth",
        s(&depth),
        "--size",
        "8",
    ]);
    assert_ok(&o);
    assert!(depth.exists());
    assert_ne!(std::fs::read(&image).unwrap(), b"old");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&image).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600);
        let mode = std::fs::metadata(&depth).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644);
    }
}

#[test]
fn negative_numbers_are_values_and_messages_say_things_once() {
    let (_dir, scene) = scene_file("s.toml", SPHERE);
    // A negative value reaches the value check instead of reading as a flag.
    let o = sdfray(&["render", s(&scene), "--fov", "-10"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("expected a finite number > 0, got `-10`"), "{e}");
    let o = sdfray(&["render", s(&scene), "--t-min", "-100", "--size", "4"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("t_min must be a finite number ≥ 0"),
        "{}",
        stderr(&o)
    );
    // A camera 1e38 away renders; camera errors say `camera:` once.
    let (dir, far) = scene_file(
        "far.toml",
        &SPHERE.replace("position = [0, 0, 4]", "position = [0, 0, 1e38]"),
    );
    let out = dir.path().join("far.png");
    let o = sdfray(&[
        "render",
        s(&far),
        "-o",
        s(&out),
        "--size",
        "4",
        "--t-max",
        "1e15",
    ]);
    assert!(
        !stderr(&o).contains("look_at must differ"),
        "{}",
        stderr(&o)
    );
    let o = sdfray(&["render", s(&scene), "-o", s(&out), "--look-at", "0,0,4"]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("s.toml: camera: look_at must differ from position"),
        "{e}"
    );
    assert!(!e.contains("camera: camera:"), "{e}");
    // A missing file names its cause once.
    let o = sdfray(&["info", "/no/such/scene.toml"]);
    let e = stderr(&o);
    assert_eq!(e.matches("No such file").count(), 1, "{e}");
}

/// A unit cube centred on the origin as OBJ, with the triangles of its first
/// three faces wound inwards (the winding number alone inverted the signs).
fn half_reversed_cube_obj() -> String {
    let mut text = String::new();
    for i in 0..8 {
        let c = |bit: i32| if i & bit != 0 { 0.5 } else { -0.5 };
        text.push_str(&format!("v {} {} {}\n", c(1), c(2), c(4)));
    }
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    for (f, q) in quads.iter().enumerate() {
        for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            let t = if f < 3 { [t[0], t[2], t[1]] } else { t };
            text.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
        }
    }
    text
}

#[test]
fn bake_orients_inconsistent_meshes_and_reports_them() {
    let (dir, mesh) = scene_file("cube.obj", &half_reversed_cube_obj());
    let out = dir.path().join("cube.npy");
    let o = sdfray(&[
        "bake",
        s(&mesh),
        "-o",
        s(&out),
        "--resolution",
        "16",
        "--storage",
        "f32",
    ]);
    assert_ok(&o);
    let text = stdout(&o);
    assert!(text.contains("6 triangles turned over"), "{text}");
    assert!(!text.contains(" 0 inconsistently wound edges"), "{text}");
    // The node nearest the centre is inside: about −0.5.
    let mips = sdfray_grid::Grid::read_npy(
        &out,
        glam::Vec3::ZERO,
        1.0,
        sdfray_grid::Storage::F32,
        f32::INFINITY,
    )
    .unwrap();
    let values = mips.values();
    let min = values.iter().copied().fold(f32::INFINITY, f32::min);
    assert!(min < -0.4, "deepest value {min}");

    #[cfg(unix)]
    {
        let fifo = dir.path().join("pipe.obj");
        assert!(Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success());
        let o = sdfray(&["bake", s(&fifo), "-o", s(&out)]);
        assert_eq!(o.status.code(), Some(1));
        assert!(
            stderr(&o).contains("pipe.obj: it is a FIFO"),
            "{}",
            stderr(&o)
        );
    }
}

const SPHERE_VM: &str = "_0 var-x\n_1 var-y\n_2 var-z\n_3 square _0\n_4 square _1\n_5 square _2\n_6 add _3 _4\n_7 add _6 _5\n_8 sqrt _7\n_9 const 1\n_a sub _8 _9\n";

/// A folder with `models/ball.vm` and `scenes/`, each scene of `refs`
/// (name, `vm` path) a sphere model seen from the front.
fn vm_scenes(refs: &[(&str, String)]) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().canonicalize().unwrap();
    let (scenes, models) = (root.join("scenes"), root.join("models"));
    std::fs::create_dir_all(&scenes).unwrap();
    std::fs::create_dir_all(&models).unwrap();
    std::fs::write(models.join("ball.vm"), SPHERE_VM).unwrap();
    for (name, path) in refs {
        let text = format!(
            "[camera]\nposition = [0, 0, 4]\n[render]\nwidth = 8\nheight = 8\n\
             [shape]\ntype = \"vm\"\npath = \"{path}\"\n"
        );
        std::fs::write(scenes.join(name), text).unwrap();
    }
    (dir, scenes, models)
}

#[test]
fn scenes_may_not_read_files_outside_their_folder_unless_allowed() {
    let (_dir, scenes, models) = vm_scenes(&[
        ("climb.toml", "../models/ball.vm".into()),
        ("absolute.toml", "ABSOLUTE".into()),
    ]);
    // The absolute path names the models' folder of this tree.
    let model = models.join("ball.vm");
    let abs_scene = scenes.join("absolute.toml");
    let text = std::fs::read_to_string(&abs_scene).unwrap();
    std::fs::write(&abs_scene, text.replace("ABSOLUTE", s(&model))).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(&models, scenes.join("linked")).unwrap();
    #[cfg(unix)]
    std::fs::write(
        scenes.join("link.toml"),
        "[shape]\ntype = \"vm\"\npath = \"linked/ball.vm\"\n",
    )
    .unwrap();

    let mut names = vec!["climb.toml", "absolute.toml"];
    if cfg!(unix) {
        names.push("link.toml");
    }
    let out = tempfile::tempdir().unwrap();
    for name in names {
        let scene = scenes.join(name);
        let png = out.path().join("x.png");
        let commands: [Vec<&str>; 3] = [
            vec!["info", s(&scene)],
            vec!["render", s(&scene), "-o", s(&png), "--size", "8"],
            vec![
                "compare",
                s(&scene),
                "-o",
                s(&png),
                "--size",
                "8",
                "--methods",
                "sphere,segment",
            ],
        ];
        for args in &commands {
            let o = sdfray(args);
            assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
            let err = stderr(&o);
            assert!(
                err.contains(&format!("{}: shape: the file `", s(&scene))),
                "{err}"
            );
            assert!(err.contains(s(&model)), "{err}");
            assert!(err.contains("lies outside the scene's folder"), "{err}");
            assert!(err.contains("--allow-path DIR"), "{err}");
            assert!(!png.exists(), "{args:?} wrote an image");

            let mut allowed = args.clone();
            allowed.extend(["--allow-path", s(&models)]);
            let o = sdfray(&allowed);
            assert_ok(&o);
            let _ = std::fs::remove_file(&png);
        }
        let o = sdfray(&["info", s(&scene), "--allow-path", s(&models)]);
        assert!(stdout(&o).contains("nodes:      11"), "{}", stdout(&o));
    }
}

#[test]
fn allow_path_is_repeatable_and_inside_files_need_none() {
    let (_dir, scenes, models) = vm_scenes(&[("climb.toml", "../models/ball.vm".into())]);
    let other = tempfile::tempdir().unwrap();
    // Several folders: any of them may hold the file.
    let o = sdfray(&[
        "info",
        s(&scenes.join("climb.toml")),
        "--allow-path",
        s(other.path()),
        "--allow-path",
        s(&models),
    ]);
    assert_ok(&o);
    // Only an unrelated folder: still refused.
    let o = sdfray(&[
        "info",
        s(&scenes.join("climb.toml")),
        "--allow-path",
        s(other.path()),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("lies outside"), "{}", stderr(&o));

    // A model next to the scene, or below it, needs no flag.
    std::fs::create_dir_all(scenes.join("sub")).unwrap();
    std::fs::write(scenes.join("sub/ball.vm"), SPHERE_VM).unwrap();
    std::fs::write(
        scenes.join("inside.toml"),
        "[shape]\ntype = \"vm\"\npath = \"sub/../sub/ball.vm\"\n",
    )
    .unwrap();
    let o = sdfray(&["info", s(&scenes.join("inside.toml"))]);
    assert_ok(&o);
    assert!(stdout(&o).contains("nodes:      11"), "{}", stdout(&o));
}

#[test]
fn bench_refuses_suites_reading_outside_their_folder_unless_allowed() {
    let (_dir, scenes, models) = vm_scenes(&[("climb.toml", "../models/ball.vm".into())]);
    let o = sdfray(&["bench", "--suite", s(&scenes), "--size", "8"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("climb.toml: shape: the file `../models/ball.vm`"),
        "{}",
        stderr(&o)
    );
    let o = sdfray(&[
        "bench",
        "--suite",
        s(&scenes),
        "--size",
        "8",
        "--methods",
        "segment",
        "--allow-path",
        s(&models),
    ]);
    assert_ok(&o);
    assert!(stdout(&o).contains("climb"), "{}", stdout(&o));
}

#[test]
fn errors_quote_at_most_a_short_excerpt_of_a_token_file() {
    let secret = "ghp_0123456789abcdefghijklmnopqrstuvwxyz";
    let (dir, _scenes, _models) = vm_scenes(&[]);
    let scenes = dir.path().join("scenes");
    std::fs::write(scenes.join("token.vm"), format!("# a token\n_0 {secret}\n")).unwrap();
    std::fs::write(
        scenes.join("token.toml"),
        "[shape]\ntype = \"vm\"\npath = \"token.vm\"\n",
    )
    .unwrap();
    std::fs::write(
        scenes.join("key.toml"),
        format!("[shape]\ntype = \"{secret}\"\n"),
    )
    .unwrap();
    for name in ["token.toml", "key.toml"] {
        let o = sdfray(&["info", s(&scenes.join(name))]);
        assert_eq!(o.status.code(), Some(1));
        let err = stderr(&o);
        assert!(err.contains(&secret[..16]), "{err}");
        assert!(!err.contains(&secret[..17]), "{err}");
        assert!(err.contains('…'), "{err}");
    }
}

#[test]
fn mesh_writes_a_watertight_mesh_that_reads_back() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let out = dir.path().join("sphere.stl");
    let o = sdfray(&["mesh", s(&scene), "-o", s(&out), "--resolution", "32"]);
    assert_ok(&o);
    let line = stdout(&o);
    assert!(line.contains("watertight yes"), "{line}");
    assert!(
        line.contains(" vertices, ") && line.contains(" triangles, "),
        "{line}"
    );
    let (mesh, report) = sdfray_grid::Mesh::load(&out).unwrap();
    assert!(report.is_watertight(), "{report}");
    assert!(
        line.contains(&format!("{} triangles", report.triangles)),
        "{line}"
    );
    let b = mesh.bounds();
    assert!(
        (b.max.x - 1.0).abs() < 0.01 && (b.min.y + 1.0).abs() < 0.01,
        "{b:?}"
    );
    // ASCII STL and the other formats.
    for (name, extra) in [
        ("sphere-ascii.stl", "--ascii"),
        ("sphere.obj", ""),
        ("sphere.ply", ""),
        ("sphere-mc.obj", "--algorithm mc"),
        ("sphere-mt.ply", "--algorithm mt"),
    ] {
        let path = dir.path().join(name);
        let mut args = vec!["mesh", s(&scene), "-o", s(&path), "--resolution", "16"];
        args.extend(extra.split_whitespace());
        assert_ok(&sdfray(&args));
        assert!(
            sdfray_grid::Mesh::load(&path).unwrap().1.is_watertight(),
            "{name}"
        );
    }
}

#[test]
fn mesh_of_the_showcase_needs_a_region_and_cuts_it_closed() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scenes().join("showcase.toml");
    let out = dir.path().join("showcase.ply");
    // The ground plane makes the shape unbounded.
    let o = sdfray(&["mesh", s(&scene), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("unbounded"), "{}", stderr(&o));
    assert!(stderr(&o).contains("--region"), "{}", stderr(&o));
    assert!(!out.exists());
    let o = sdfray(&[
        "mesh",
        s(&scene),
        "-o",
        s(&out),
        "--resolution",
        "48",
        "--region",
        "-3,-0.5,-2,3,2.5,2",
    ]);
    assert_ok(&o);
    assert!(stdout(&o).contains("watertight yes"), "{}", stdout(&o));
    assert!(sdfray_grid::Mesh::load(&out).unwrap().1.is_watertight());
}

#[test]
fn mesh_refuses_unknown_extensions_and_bad_regions_before_any_work() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    for name in ["part.off", "part", "part.obj.gz"] {
        let out = dir.path().join(name);
        let o = sdfray(&["mesh", s(&scene), "-o", s(&out)]);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(".stl or .obj or .ply or .glb or .3mf"),
            "{}",
            stderr(&o)
        );
        assert!(!out.exists(), "{name}");
    }
    let out = dir.path().join("part.obj");
    let o = sdfray(&["mesh", s(&scene), "-o", s(&out), "--ascii"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--ascii"), "{}", stderr(&o));
    let o = sdfray(&["mesh", s(&scene), "-o", s(&out), "--region", "1,1,1,0,0,0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = sdfray(&["mesh", "/no/such/scene.toml", "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("/no/such/scene.toml"));
    // Only the scene file is left.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn mesh_the_readme_command_works_as_typed() {
    let readme = include_str!("../../../README.md");
    let line = readme
        .lines()
        .find(|l| l.starts_with("sdfray mesh "))
        .expect("the README shows a mesh command");
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // Run from the repository root, as typed, writing into a fresh folder.
    let words: Vec<String> = line.split_whitespace().skip(1).map(String::from).collect();
    let at = words.iter().position(|w| w == "-o").unwrap() + 1;
    let out = dir.path().join(&words[at]);
    let mut args = words.clone();
    args[at] = out.to_str().unwrap().to_string();
    let o = Command::new(BIN)
        .args(&args)
        .current_dir(&root)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_ok(&o);
    assert!(stdout(&o).contains("watertight yes"), "{}", stdout(&o));
    assert!(sdfray_grid::Mesh::load(&out).unwrap().1.is_watertight());
}

#[test]
fn samples_per_pixel_from_the_flag_and_the_scene() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let stats = dir.path().join("stats.json");
    let img = dir.path().join("img.png");
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&img),
        "--size",
        "40x30",
        "--spp",
        "4",
        "--stats",
        s(&stats),
    ]);
    assert_ok(&o);
    assert!(
        stderr(&o).contains("at 4 samples per pixel (4800 rays)")
            || stdout(&o).contains("at 4 samples per pixel (4800 rays)"),
        "{}{}",
        stdout(&o),
        stderr(&o)
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    assert_eq!(v["pixels"], 1200);
    assert_eq!(v["samples"], 4800);
    assert_eq!(v["settings"]["spp"], 4);
    let n = |k: &str| v[k].as_u64().unwrap();
    assert_eq!(
        n("hits") + n("misses") + n("exhausted") + n("invalid"),
        4800
    );

    // The scene's key, overridden by the flag; a refused count names itself
    // and writes nothing.
    let (dir, scene) = scene_file(
        "aa.toml",
        &SPHERE.replace("eps = 1e-5", "eps = 1e-5\nspp = 9"),
    );
    let stats = dir.path().join("stats.json");
    let o = sdfray(&[
        "render",
        s(&scene),
        "-o",
        s(&dir.path().join("a.png")),
        "--size",
        "20",
        "--stats",
        s(&stats),
    ]);
    assert_ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    assert_eq!(v["samples"], 3600);
    let bad = dir.path().join("bad.png");
    let o = sdfray(&["render", s(&scene), "-o", s(&bad), "--spp", "8"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("render settings") && stderr(&o).contains("not 8"),
        "{}",
        stderr(&o)
    );
    assert!(!bad.exists());
}

#[test]
fn a_turntable_writes_numbered_frames_together() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let out = dir.path().join("turn.png");
    let depth = dir.path().join("d.npy");
    let o = sdfray(&[
        "render",
        s(&scene),
        "--size",
        "24x16",
        "--frames",
        "3",
        "--orbit",
        "90",
        "-o",
        s(&out),
        "--depth",
        s(&depth),
    ]);
    assert_ok(&o);
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "d_0000.npy",
            "d_0001.npy",
            "d_0002.npy",
            "sphere.toml",
            "turn_0000.png",
            "turn_0001.png",
            "turn_0002.png"
        ]
    );
    // The first frame is the scene's own camera.
    let single = dir.path().join("single.png");
    assert_ok(&sdfray(&[
        "render",
        s(&scene),
        "--size",
        "24x16",
        "-o",
        s(&single),
    ]));
    let pixels = |p: &Path| image::open(p).unwrap().to_rgb8().into_raw();
    assert_eq!(pixels(&dir.path().join("turn_0000.png")), pixels(&single));
    assert!(stdout(&o).contains("turn_0002.png"), "{}", stdout(&o));
}

#[test]
fn a_turntable_that_cannot_be_written_leaves_no_frame() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let out = dir.path().join("turn.png");
    // The last frame's depth file cannot be written: a folder stands there.
    std::fs::create_dir(dir.path().join("d_0001.npy")).unwrap();
    let o = sdfray(&[
        "render",
        s(&scene),
        "--size",
        "16",
        "--frames",
        "2",
        "-o",
        s(&out),
        "--depth",
        s(&dir.path().join("d.npy")),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["d_0001.npy", "sphere.toml"]);
}

#[test]
fn dask_without_python_says_what_to_install() {
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let out = dir.path().join("turn.png");
    let o = Command::new(BIN)
        .args(["render", s(&scene), "--frames", "2", "-o", s(&out)])
        .args(["--dask", "tcp://127.0.0.1:9"])
        .env("SDFRAY_PYTHON", dir.path().join("no-such-python"))
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(
        e.contains("could not be started") && e.contains("sdfray[dask]"),
        "{e}"
    );
    // Flags that would not travel to the workers are refused, not dropped.
    let o = sdfray(&[
        "render",
        s(&scene),
        "--frames",
        "2",
        "--stats",
        "s.json",
        "--dask",
        "tcp://127.0.0.1:9",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--stats cannot be used with --dask"),
        "{}",
        stderr(&o)
    );
    // --dask and --orbit need --frames.
    let o = sdfray(&["render", s(&scene), "--dask", "tcp://127.0.0.1:9"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists());
}

/// `--dask` hands every render and camera flag to the workers: the
/// interpreter it runs (here a script that records its arguments) gets them
/// as JSON objects of Python's keywords.
#[cfg(unix)]
#[test]
fn dask_forwards_the_render_and_camera_flags() {
    use std::os::unix::fs::PermissionsExt;
    let (dir, scene) = scene_file("sphere.toml", SPHERE);
    let record = dir.path().join("args.txt");
    let fake = dir.path().join("python");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/sh\nprintf '%s\\n' \"$@\" > '{}'\n",
            record.display()
        ),
    )
    .unwrap();
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let o = Command::new(BIN)
        .args(["render", s(&scene), "--frames", "3", "--orbit", "90"])
        .args(["--size", "40x30", "--method", "segment", "--eps", "0.001"])
        .args(["--spp", "4", "--no-prune", "--no-shadows", "--ao"])
        .args(["--background", "0.1,0.2,0.3", "--kappa", "1.7"])
        .args(["--camera-pos", "0,1,-5", "--orthographic", "2.5"])
        .args(["--dask", "tcp://127.0.0.1:9", "-o"])
        .arg(dir.path().join("t.png"))
        .env("SDFRAY_PYTHON", &fake)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&record).unwrap();
    let args: Vec<&str> = text.lines().collect();
    let after = |flag: &str| {
        let at = args.iter().position(|a| *a == flag).expect(flag);
        serde_json::from_str::<serde_json::Value>(args[at + 1]).unwrap()
    };
    assert_eq!(
        after("--settings"),
        serde_json::json!({
            "width": 40, "height": 30, "method": "segment", "eps": 0.001,
            "pixel_eps": false, "spp": 4, "prune": false, "shadows": false,
            "ao": true, "background": [0.1, 0.2, 0.3], "kappa": 1.7
        })
    );
    assert_eq!(
        after("--camera"),
        serde_json::json!({
            "position": [0.0, 1.0, -5.0], "projection": "orthographic", "height": 2.5
        })
    );
    assert_eq!(
        args[args.iter().position(|a| *a == "--frames").unwrap() + 1],
        "3"
    );
    assert_eq!(
        args[args.iter().position(|a| *a == "--orbit").unwrap() + 1],
        "90"
    );
}

#[test]
fn shader_the_readme_command_works_as_typed() {
    let readme = include_str!("../../../README.md");
    let line = readme
        .lines()
        .find(|l| l.starts_with("sdfray shader "))
        .expect("the README shows a shader command");
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut args: Vec<String> = line.split_whitespace().skip(1).map(String::from).collect();
    let at = args.iter().position(|w| w == "-o").unwrap() + 1;
    let out = dir.path().join(&args[at]);
    args[at] = out.to_str().unwrap().to_string();
    let o = Command::new(BIN)
        .args(&args)
        .current_dir(&root)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_ok(&o);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("void mainImage("), "{text}");
}

/// Every setting a scene file holds, given instead as flags and `--set`:
/// the same settings record and the same image.
#[test]
fn flags_and_set_give_what_scene_keys_give() {
    let keys = r#"
method = "segment"
eps = 0.0005
max_steps = 300
t_min = 0.5
t_max = 50.0
lipschitz = 1.5
kappa = 1.3
min_step = 0.002
packet = 128
normals = "central"
prune_tiles = [32, 8]
spp = 4
shadows = false
ao = true
background = [0.1, 0.2, 0.3]
ambient = 0.5
specular = 0.1
"#;
    let shape = "[camera]\nposition = [0, 0.5, 4]\nfov = 40\n\n[shape]\ntype = \"torus\"\nmajor = 1\nminor = 0.3\n";
    let dir = tempfile::tempdir().unwrap();
    let with_keys = dir.path().join("keys.toml");
    std::fs::write(
        &with_keys,
        format!("[render]\nwidth = 12\nheight = 10\n{keys}\n{shape}"),
    )
    .unwrap();
    let bare = dir.path().join("bare.toml");
    std::fs::write(&bare, shape).unwrap();
    let run = |scene: &Path, extra: &[&str], name: &str| {
        let png = dir.path().join(format!("{name}.png"));
        let stats = dir.path().join(format!("{name}.json"));
        let mut args = vec!["render", s(scene), "-o", s(&png), "--stats", s(&stats)];
        args.extend_from_slice(extra);
        let o = sdfray(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let stats: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        (std::fs::read(&png).unwrap(), stats["settings"].clone())
    };
    let (png_keys, settings_keys) = run(&with_keys, &[], "keys");
    let (png_flags, settings_flags) = run(
        &bare,
        &[
            "--size",
            "12x10",
            "--method",
            "segment",
            "--eps",
            "0.0005",
            "--max-steps",
            "300",
            "--t-min",
            "0.5",
            "--t-max",
            "50",
            "--lipschitz",
            "1.5",
            "--kappa",
            "1.3",
            "--set",
            "min_step=0.002",
            "--set",
            "packet=128",
            "--normals",
            "central",
            "--prune-tiles",
            "32,8",
            "--spp",
            "4",
            "--no-shadows",
            "--ao",
            "--background",
            "0.1,0.2,0.3",
            "--set",
            "ambient=0.5",
            "--set",
            "specular=0.1",
        ],
        "flags",
    );
    assert_eq!(settings_keys, settings_flags);
    assert_eq!(settings_keys["min_step"].as_f64(), Some(0.002));
    assert_eq!(settings_keys["packet"], serde_json::json!(128));
    assert!(png_keys == png_flags, "the images differ");
    // --set reaches any setting by its scene key, and wins over the file.
    let (_, over) = run(&with_keys, &["--set", "min_step=0.004"], "over");
    assert_eq!(over["min_step"].as_f64(), Some(0.004));
    // Unknown names and values of the wrong kind name the setting; a setting
    // of another method is refused, not dropped.
    for (flag, expect) in [
        ("min_stpe=1", "unknown parameter `min_stpe`"),
        ("packet=1.5", "`packet` must be a whole number"),
        ("shadows=2", "`shadows` must be True or False"),
        ("nonsense", "expected NAME=VALUE"),
    ] {
        let o = sdfray(&[
            "render",
            s(&bare),
            "-o",
            s(&dir.path().join("x.png")),
            "--set",
            flag,
        ]);
        assert_eq!(o.status.code(), Some(1), "{flag}");
        assert!(stderr(&o).contains(expect), "{flag}: {}", stderr(&o));
    }
    let o = sdfray(&[
        "render",
        s(&bare),
        "-o",
        s(&dir.path().join("x.png")),
        "--method",
        "sphere",
        "--kappa",
        "1.2",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("`kappa` is a parameter of method segment"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("x.png").exists());
}

#[test]
fn two_d_scenes_render_as_distance_images() {
    let (dir, path) = scene_file(
        "flat.toml",
        "[render]\nwidth = 64\nheight = 48\n[shape]\ntype = \"difference\"\nchildren = [\n  { type = \"rectangle\", size = [2, 1] },\n  { type = \"vesica\", radius = 0.4, distance = 0.2 },\n]\n",
    );
    let out = dir.path().join("flat.png");
    let o = sdfray(&["render", s(&path), "-o", s(&out)]);
    assert_ok(&o);
    assert!(stdout(&o).contains("2D image 64x48"), "{}", stdout(&o));
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 48));
    // The view is the rectangle's box grown by 0.2 on each side, widened to
    // 4:3: x from -1.2 to 1.2. The centre is in the hole (outside: warm), a
    // point in the bar inside (cool), a corner outside.
    let px = |x: f32, y: f32| {
        let (w, h) = (2.4f32, 1.8f32);
        let i = ((x + 1.2) / w * 64.0) as u32;
        let j = ((0.9 - y) / h * 48.0) as u32;
        img.get_pixel(i, j).0
    };
    let warm = |c: [u8; 3]| c[0] > c[2];
    assert!(warm(px(0.05, 0.05)), "the hole");
    assert!(!warm(px(-0.8, 0.0)), "the bar");
    assert!(warm(px(-1.15, 0.85)), "a corner");
    // 3D-only outputs are refused; --view 3d traces the prism instead.
    let o = sdfray(&[
        "render",
        s(&path),
        "-o",
        s(&out),
        "--depth",
        s(&dir.path().join("d.npy")),
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("--depth is for 3D renders"),
        "{}",
        stderr(&o)
    );
    let o = sdfray(&["render", s(&path), "-o", s(&out), "--view", "3d"]);
    assert_ok(&o);
    assert!(!stdout(&o).contains("2D image"));
    let o = sdfray(&["render", s(&path), "-o", s(&out), "--bounds-2d", "0,0,1,1"]);
    assert_ok(&o);
    assert!(stdout(&o).contains("x -0.16666"), "{}", stdout(&o));
    let o = sdfray(&["render", s(&path), "-o", s(&out), "--bounds-2d", "1,0,0,1"]);
    assert!(
        !o.status.success() && stderr(&o).contains("X0 < X1"),
        "{}",
        stderr(&o)
    );
    // A 3D shape with --view 2d is refused with the reason.
    let (sdir, sphere) = scene_file("ball.toml", SPHERE);
    let o = sdfray(&[
        "render",
        s(&sphere),
        "-o",
        s(&sdir.path().join("b.png")),
        "--view",
        "2d",
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("needs a 2D shape"),
        "{}",
        stderr(&o)
    );
    let o = sdfray(&["info", s(&path)]);
    assert_ok(&o);
    assert!(stdout(&o).contains("vesica"), "{}", stdout(&o));
}

#[test]
fn scene_files_choose_the_view_and_its_bounds() {
    // `view = "3d"` traces a 2D shape; `view = "2d"` with `bounds_2d` draws
    // that part of the plane; the flags override both.
    let flat = "[shape]\ntype = \"heart\"\nheight = 1\n";
    let (dir, three) = scene_file(
        "three.toml",
        &format!("[render]\nwidth = 32\nheight = 32\nview = \"3d\"\n{flat}"),
    );
    let out = dir.path().join("o.png");
    let o = sdfray(&["render", s(&three), "-o", s(&out)]);
    assert_ok(&o);
    assert!(!stdout(&o).contains("2D image"), "{}", stdout(&o));
    let o = sdfray(&["render", s(&three), "-o", s(&out), "--view", "2d"]);
    assert_ok(&o);
    assert!(stdout(&o).contains("2D image 32x32"), "{}", stdout(&o));
    let (dir2, two) = scene_file(
        "two.toml",
        &format!(
            "[render]\nwidth = 32\nheight = 32\nview = \"2d\"\nbounds_2d = [0, 0, 2, 2]\n{flat}"
        ),
    );
    let out2 = dir2.path().join("o.png");
    let o = sdfray(&["render", s(&two), "-o", s(&out2)]);
    assert_ok(&o);
    assert!(stdout(&o).contains("x 0 .. 2, y 0 .. 2"), "{}", stdout(&o));
    let o = sdfray(&[
        "render",
        s(&two),
        "-o",
        s(&out2),
        "--bounds-2d",
        "-1,-1,1,1",
    ]);
    assert_ok(&o);
    assert!(
        stdout(&o).contains("x -1 .. 1, y -1 .. 1"),
        "{}",
        stdout(&o)
    );
    // Bounds for a 3D image, and views that are no views, are refused.
    let o = sdfray(&["render", s(&two), "-o", s(&out2), "--view", "3d"]);
    assert!(
        !o.status.success()
            && stderr(&o).contains("the `bounds_2d` setting is the view of a 2D image"),
        "{}",
        stderr(&o)
    );
    let (dir3, bad) = scene_file("bad.toml", &format!("[render]\nview = \"flat\"\n{flat}"));
    let o = sdfray(&["render", s(&bad), "-o", s(&dir3.path().join("o.png"))]);
    assert!(
        !o.status.success() && stderr(&o).contains("`view` = \"flat\" is not a view"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn info_writes_vm_models_that_read_back() {
    let (dir, path) = scene_file(
        "m.toml",
        "[shape]\ntype = \"union\"\nk = 0.1\nchildren = [\n  { type = \"sphere\", radius = 1 },\n  { type = \"box\", size = [1, 2, 0.5] },\n]\n",
    );
    let vm = dir.path().join("m.vm");
    let o = sdfray(&["info", s(&path), "--vm", s(&vm)]);
    assert_ok(&o);
    let text = std::fs::read_to_string(&vm).unwrap();
    assert!(
        text.lines().nth(1).unwrap().starts_with("_0 var-x"),
        "{text}"
    );
    // A scene that reads the file back describes the same field.
    let back = dir.path().join("back.toml");
    std::fs::write(&back, "[shape]\ntype = \"vm\"\npath = \"m.vm\"\n").unwrap();
    let a = sdfray_scene::load(&path).unwrap();
    let b = sdfray_scene::load(&back).unwrap();
    let (ta, tb) = (
        sdfray_tape::Tape::new(&a.shape).unwrap(),
        sdfray_tape::Tape::new(&b.shape).unwrap(),
    );
    let (mut ea, mut eb) = (
        sdfray_eval::ScalarEvaluator::new(&ta),
        sdfray_eval::ScalarEvaluator::new(&tb),
    );
    for i in 0..200 {
        let t = i as f32 * 0.37;
        let (x, y, z) = (t.sin() * 2.0, (t * 1.3).cos() * 2.0, (t * 0.7).sin() * 1.5);
        assert!((ea.eval(x, y, z) - eb.eval(x, y, z)).abs() < 1e-5);
    }
    // Soft objects have no clause form.
    let (bdir, blobs) = scene_file(
        "b.toml",
        "[shape]\ntype = \"blobs\"\npoints = [[0, 0, 0]]\nradius = 1\nthreshold = 0.5\n",
    );
    let o = sdfray(&["info", s(&blobs), "--vm", s(&bdir.path().join("b.vm"))]);
    assert!(
        !o.status.success() && stderr(&o).contains("soft objects"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_world_up_axis_turns_the_default_camera_sky_and_light() {
    let text =
        "[render]\nwidth = 40\nheight = 40\n[shape]\ntype = \"torus\"\nmajor = 0.8\nminor = 0.3\n";
    let (dir, path) = scene_file("t.toml", text);
    let y = dir.path().join("y.png");
    assert_ok(&sdfray(&["render", s(&path), "-o", s(&y)]));
    // The same scene turned to z up (the torus about z: its ring in xy).
    let turned = "[render]\nwidth = 40\nheight = 40\nup = \"z\"\n[shape]\ntype = \"rotate\"\naxis = [1, 0, 0]\ndegrees = 90\nshape = { type = \"torus\", major = 0.8, minor = 0.3 }\n";
    let (zdir, zpath) = scene_file("z.toml", turned);
    let z = zdir.path().join("z.png");
    assert_ok(&sdfray(&["render", s(&zpath), "-o", s(&z)]));
    let a = image::open(&y).unwrap().to_rgb8();
    let b = image::open(&z).unwrap().to_rgb8();
    let worst = a
        .pixels()
        .zip(b.pixels())
        .flat_map(|(p, q)| (0..3).map(move |c| (i32::from(p[c]) - i32::from(q[c])).abs()))
        .max()
        .unwrap();
    assert!(worst <= 2, "the turned scene differs by {worst}");
    // The flag does the same, and a bad axis is an error.
    let f = zdir.path().join("f.png");
    let (_fdir, flagged) = scene_file("f.toml", &turned.replace("up = \"z\"\n", ""));
    assert_ok(&sdfray(&[
        "render",
        s(&flagged),
        "-o",
        s(&f),
        "--world-up",
        "z",
    ]));
    assert_eq!(std::fs::read(&f).unwrap(), std::fs::read(&z).unwrap());
    let o = sdfray(&["render", s(&flagged), "-o", s(&f), "--world-up", "w"]);
    assert!(
        !o.status.success() && stderr(&o).contains("is not an axis"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn colormap_2d_colours_a_2d_image_from_the_flag_or_the_scene() {
    // The default (`signed`), a map by flag and a map by scene setting give
    // three different images; the flag overrides the setting; bad names and
    // 3D renders are refused with the reason.
    let flat = "[shape]\ntype = \"heart\"\nheight = 1\n";
    let render = "[render]\nwidth = 32\nheight = 32\nview = \"2d\"\n";
    let (dir, plain) = scene_file("plain.toml", &format!("{render}{flat}"));
    let (_d2, turbo) = scene_file(
        "turbo.toml",
        &format!("{render}colormap_2d = \"turbo\"\n{flat}"),
    );
    let png = |scene: &Path, extra: &[&str], name: &str| {
        let out = dir.path().join(name);
        let mut a = vec!["render", s(scene), "-o", s(&out)];
        a.extend_from_slice(extra);
        assert_ok(&sdfray(&a));
        image::open(&out).unwrap().to_rgb8().into_raw()
    };
    let signed = png(&plain, &[], "signed.png");
    let viridis = png(&plain, &["--colormap-2d", "viridis"], "viridis.png");
    let from_scene = png(&turbo, &[], "turbo.png");
    let overridden = png(&turbo, &["--colormap-2d", "viridis"], "over.png");
    let explicit_signed = png(&plain, &["--colormap-2d", "signed"], "signed2.png");
    assert_ne!(signed, viridis);
    assert_ne!(signed, from_scene);
    assert_ne!(viridis, from_scene);
    assert_eq!(overridden, viridis, "the flag overrides the scene's map");
    assert_eq!(explicit_signed, signed, "`signed` is the default");
    let o = sdfray(&[
        "render",
        s(&plain),
        "-o",
        s(&dir.path().join("x.png")),
        "--colormap-2d",
        "rainbow",
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("viridis"),
        "{}",
        stderr(&o)
    );
    let o = sdfray(&[
        "render",
        s(&turbo),
        "-o",
        s(&dir.path().join("y.png")),
        "--view",
        "3d",
    ]);
    assert!(
        !o.status.success()
            && stderr(&o).contains("the `colormap_2d` setting is the view of a 2D image"),
        "{}",
        stderr(&o)
    );
}
