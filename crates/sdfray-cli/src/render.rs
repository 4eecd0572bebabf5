//! `sdfray render`: one scene, one tracer, the shaded image and whatever
//! per-pixel outputs were asked for; or a turntable of frames (`--frames`),
//! here or on a Dask cluster (`--dask`, through the Python package).

use crate::args::{Device, RenderArgs, ViewName};
use crate::job::{self, check_output};
use crate::progress::Bar;
use crate::report;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

pub fn run(args: &RenderArgs) -> Result<()> {
    let scene = job::load_scene(&args.scene, &args.allow_path)?;
    let job = job::resolve(&scene, &args.trace, args.method.as_deref())?;
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| job::default_output(&args.scene, ".png"));

    // Every output is vetted before any work, so a typo costs nothing.
    check_output(&output, "image", &["png"])?;
    if let Some(p) = &args.depth {
        check_output(p, "depth", &["exr", "npy"])?;
    }
    if let Some(p) = &args.normal_map {
        check_output(p, "normal map", &["png"])?;
    }
    if let Some(p) = &args.steps_map {
        check_output(p, "steps map", &["png"])?;
    }
    if let Some(p) = &args.tape_map {
        check_output(p, "tape map", &["png"])?;
    }
    if let Some(p) = &args.stats {
        check_output(p, "statistics", &["json"])?;
    }
    let named = [
        (Some(&output), "image"),
        (args.depth.as_ref(), "depth"),
        (args.normal_map.as_ref(), "normal map"),
        (args.steps_map.as_ref(), "steps map"),
        (args.tape_map.as_ref(), "tape map"),
        (args.stats.as_ref(), "statistics"),
    ];
    let outputs: Vec<(&Path, &str)> = named
        .iter()
        .filter_map(|(p, what)| p.map(|p| (p.as_path(), *what)))
        .collect();
    job::check_distinct(&outputs)?;
    let view = match args.view {
        Some(ViewName::Auto) => sdfray_scene::View::Auto,
        Some(ViewName::TwoD) => sdfray_scene::View::TwoD,
        Some(ViewName::ThreeD) => sdfray_scene::View::ThreeD,
        None => job.view.unwrap_or(sdfray_scene::View::Auto),
    };
    if view.is_2d(scene.shape.is_planar()) {
        return render_2d(args, &scene, &job, &output);
    }
    let flat_only = [
        (args.bounds_2d.is_some(), "--bounds-2d"),
        (args.colormap_2d.is_some(), "--colormap-2d"),
        (job.bounds_2d.is_some(), "the `bounds_2d` setting"),
        (job.colormap_2d.is_some(), "the `colormap_2d` setting"),
    ];
    if let Some((_, given)) = flat_only.iter().find(|(set, _)| *set) {
        anyhow::bail!(
            "{}: {given} is the view of a 2D image, and this one is 3D (--view 2d, or `view = \"2d\"`, draws a 2D shape's field)",
            scene.file
        );
    }
    if let Some(address) = &args.dask {
        return on_dask(args, address, &output);
    }

    if let Some(w) = job
        .options
        .settings
        .conservative_warning(scene.shape.lipschitz())
    {
        eprintln!("warning: {w}");
    }
    let gpu = match job.device {
        Device::Gpu => {
            // What the GPU cannot do is said before looking for an adapter.
            let tape = sdfray_tape::Tape::new(&scene.shape).with_context(|| scene.file.clone())?;
            let mut settings = job.options.settings.clone();
            settings.prune.clear();
            sdfray_gpu::check_settings(&tape, &settings).with_context(|| scene.file.clone())?;
            Some(sdfray_gpu::Gpu::new().context("--device gpu")?)
        }
        Device::Cpu => None,
    };
    let frames = args.frames.unwrap_or(1);
    let cameras = match args.frames {
        None => vec![job.camera],
        Some(n) => job.camera.turntable(n, args.orbit.unwrap_or(360.0)),
    };
    // Every output of every frame or none: each is written beside its
    // target, and all are renamed into place once the last one is written.
    let mut reports = Vec::new();
    // A failed render is reported with the scene's name, a failed write
    // with the file's own.
    let mut rendering = false;
    let written = sdfray_render::output::all_or_nothing(|| {
        for (i, camera) in cameras.iter().enumerate() {
            let name = |p: &Path| match args.frames {
                None => p.to_path_buf(),
                Some(n) => frame_path(p, i as u32, n),
            };
            let stage = if frames > 1 {
                format!("frame {}/{frames}", i + 1)
            } else {
                "tracing".to_string()
            };
            rendering = true;
            let image = job::with_threads(args.trace.threads, || {
                let bar = Bar::new(1, &stage);
                match &gpu {
                    Some(gpu) => sdfray_render::render_with_tracer(
                        &scene.shape,
                        camera,
                        &job.options,
                        &bar,
                        gpu,
                    ),
                    None => sdfray_render::render_with_progress(
                        &scene.shape,
                        camera,
                        &job.options,
                        &bar,
                    ),
                }
            })
            .map_err(|e| sdfray_render::RenderError::InvalidOption(format!("{e:#}")))??;
            rendering = false;
            write_outputs(args, &image, &name(&output), &name)?;
            reports.push((name(&output), image.stats));
        }
        Ok(())
    });
    match written {
        Err(e) if rendering => return Err(anyhow::Error::new(e).context(scene.file.clone())),
        other => other?,
    }
    for (path, s) in &reports {
        report::print(&format!(
            "{}: {}x{} with {}{}{} in {:.0} ms (trace {:.0} ms): {} hits, {} misses, {} exhausted{}; {:.2} evals per ray (max {})\n",
            path.display(),
            s.width,
            s.height,
            s.settings.method,
            if s.device == "cpu" {
                String::new()
            } else {
                format!(" on {}", s.device)
            },
            if s.settings.spp > 1 {
                format!(" at {} samples per pixel ({} rays)", s.settings.spp, s.samples)
            } else {
                String::new()
            },
            s.time_ms,
            s.trace_ms,
            s.hits,
            s.misses,
            s.exhausted,
            trouble(s),
            s.evals.mean,
            s.evals.max,
        ))?;
    }
    Ok(())
}

/// Writes the image and every other output asked for, each to the path
/// `name` gives it (its frame's file in a turntable).
/// Draws a 2D shape's field over the xy plane (`--view 2d`).
fn render_2d(
    args: &RenderArgs,
    scene: &sdfray_scene::LoadedScene,
    job: &job::Job,
    output: &Path,
) -> Result<()> {
    let three_d_only = [
        (args.depth.is_some(), "--depth"),
        (args.normal_map.is_some(), "--normal-map"),
        (args.steps_map.is_some(), "--steps-map"),
        (args.tape_map.is_some(), "--tape-map"),
        (args.stats.is_some(), "--stats"),
        (args.frames.is_some(), "--frames"),
        (args.dask.is_some(), "--dask"),
        (job.device == Device::Gpu, "--device gpu"),
    ];
    if let Some((_, flag)) = three_d_only.iter().find(|(given, _)| *given) {
        anyhow::bail!(
            "{}: {flag} is for 3D renders, and this is a 2D image of a 2D shape (--view 3d traces it as a prism endless along z)",
            scene.file
        );
    }
    let view = args.bounds_2d.or(job.bounds_2d).map(|[x0, y0, x1, y1]| {
        sdfray_render::PlanarView {
            min: glam::Vec2::new(x0, y0),
            max: glam::Vec2::new(x1, y1),
        }
        .with_aspect(job.options.width, job.options.height)
    });
    let colors = args.colormap_2d.or(job.colormap_2d).unwrap_or_default();
    let image = sdfray_render::render_planar(
        &scene.shape,
        job.options.width,
        job.options.height,
        view,
        colors,
    )
    .with_context(|| scene.file.clone())?;
    sdfray_render::output::write_png(output, &image.canvas)?;
    let v = image.view;
    println!(
        "{}: 2D image {}x{} of x {} .. {}, y {} .. {}, bands every {}",
        output.display(),
        job.options.width,
        job.options.height,
        v.min.x,
        v.max.x,
        v.min.y,
        v.max.y,
        image.band
    );
    Ok(())
}

fn write_outputs(
    args: &RenderArgs,
    image: &sdfray_render::Rendered,
    output: &Path,
    name: &dyn Fn(&Path) -> PathBuf,
) -> Result<(), sdfray_render::RenderError> {
    image.write_png(output)?;
    if let Some(p) = &args.depth {
        image.write_depth(name(p))?;
    }
    if let Some(p) = &args.normal_map {
        image.write_normal_map(name(p))?;
    }
    if let Some(p) = &args.steps_map {
        image.write_steps_map(name(p), args.steps_quantity.quantity(), args.colormap.map())?;
    }
    if let Some(p) = &args.tape_map {
        image.write_steps_map(
            name(p),
            sdfray_render::Quantity::TapeLength,
            args.colormap.map(),
        )?;
    }
    if let Some(p) = &args.stats {
        image.write_stats(name(p))?;
    }
    Ok(())
}

/// The file of frame `i` of `frames` for the output `path`: `out.png` →
/// `out_0000.png` (four digits at least, more when there are more frames),
/// as `sdfray.distributed.frame_paths` names them.
pub fn frame_path(path: &Path, i: u32, frames: u32) -> PathBuf {
    let digits = (frames.saturating_sub(1)).to_string().len().max(4);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}_{i:0digits$}.{}", ext.to_string_lossy()),
        None => format!("{stem}_{i:0digits$}"),
    };
    path.with_file_name(name)
}

/// The interpreter `--dask` runs: `SDFRAY_PYTHON`, or `python3`.
fn python() -> String {
    std::env::var("SDFRAY_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// `--dask`: the frames rendered by `python3 -m sdfray.distributed` on the
/// cluster, which writes them all or none as this command does.
fn on_dask(args: &RenderArgs, address: &str, output: &Path) -> Result<()> {
    let t = &args.trace;
    let unsupported = [
        (
            t.threads.is_some(),
            "--threads (each worker has its own threads)",
        ),
        (
            args.depth.is_some()
                || args.normal_map.is_some()
                || args.steps_map.is_some()
                || args.tape_map.is_some()
                || args.stats.is_some(),
            "--depth/--normal-map/--steps-map/--tape-map/--stats",
        ),
    ];
    if let Some((_, flags)) = unsupported.iter().find(|(set, _)| *set) {
        anyhow::bail!(
            "{flags} cannot be used with --dask yet (the frames come back as PNG images only): \
             render here without --dask for them"
        );
    }
    let (settings, camera) = dask_overrides(args);
    let frames = args.frames.unwrap_or(1);
    let mut command = std::process::Command::new(python());
    command
        .args(["-m", "sdfray.distributed"])
        .arg(&args.scene)
        .args(["--dask", address, "--frames", &frames.to_string()])
        .args(["--orbit", &args.orbit.unwrap_or(360.0).to_string()])
        .arg("-o")
        .arg(output)
        .args(["--settings", &settings.to_string()])
        .args(["--camera", &camera.to_string()]);
    for dir in &args.allow_path {
        command.arg("--allow-path").arg(dir);
    }
    let status = command.status().with_context(|| {
        format!(
            "--dask runs `{} -m sdfray.distributed`, which could not be started; install \
             Python 3 and the sdfray package with its dask extra (pip install \"sdfray[dask]\"), \
             or name the interpreter in SDFRAY_PYTHON",
            python()
        )
    })?;
    if !status.success() {
        anyhow::bail!(
            "`{} -m sdfray.distributed` failed ({status}); if it said that sdfray or dask is \
             missing, install the package with its dask extra (pip install \"sdfray[dask]\") \
             or name another interpreter in SDFRAY_PYTHON",
            python()
        );
    }
    Ok(())
}

/// The flags of a `--dask` render as the keyword arguments of Python's
/// `Scene.render` (the settings) and of `sdfray.Camera` (the camera), as
/// JSON objects holding only what the flags set: the workers apply them over
/// the scene file's own, as this command does here.
fn dask_overrides(args: &RenderArgs) -> (serde_json::Value, serde_json::Value) {
    use serde_json::{json, Map, Value};
    // An f32 by its shortest decimal (0.1, not 0.10000000149011612).
    let num = |x: f32| json!(x.to_string().parse::<f64>().unwrap_or(f64::from(x)));
    let vec3 = |v: [f32; 3]| Value::Array(v.iter().map(|&x| num(x)).collect());
    let t = &args.trace;
    let mut s = Map::new();
    let mut put = |k: &str, v: Value| {
        s.insert(k.to_string(), v);
    };
    if let Some((w, h)) = t.size {
        put("width", json!(w));
        put("height", json!(h));
    }
    if let Some(m) = &args.method {
        put("method", json!(m));
    }
    if let Some(n) = t.cone_tile {
        put("cone_tile", json!(n));
    }
    if t.no_cone {
        put("cone_tile", Value::Null);
    }
    if let Some(n) = t.spp {
        put("spp", json!(n));
    }
    if t.no_prune {
        put("prune", json!(false));
    }
    if let Some(tiles) = &t.prune_tiles {
        put("prune", json!(true));
        put("prune_tiles", json!(tiles));
    }
    if let Some(e) = t.eps {
        put("eps", num(e));
        put("pixel_eps", json!(false));
    }
    if t.pixel_eps {
        put("pixel_eps", json!(true));
    }
    for (k, v) in [("t_min", t.t_min), ("t_max", t.t_max)] {
        if let Some(v) = v {
            put(k, num(v));
        }
    }
    if let Some(n) = t.max_steps {
        put("max_steps", json!(n));
    }
    if let Some(n) = &t.normals {
        put("normals", json!(n));
    }
    if let Some(r) = &t.refine {
        put("refine", json!(r));
    }
    for (k, v) in [
        ("omega", t.omega),
        ("beta", t.beta),
        ("kappa", t.kappa),
        ("lipschitz", t.lipschitz),
    ] {
        if let Some(v) = v {
            put(k, num(v));
        }
    }
    if let Some(up) = &t.world_up {
        put("up", json!(up));
    }
    if let Some(bg) = t.background {
        put("background", vec3(bg));
    }
    if t.shadows || t.no_shadows {
        put("shadows", json!(t.shadows));
    }
    if t.ao || t.no_ao {
        put("ao", json!(t.ao));
    }
    let mut c = Map::new();
    for (k, v) in [
        ("position", t.camera_pos),
        ("look_at", t.look_at),
        ("up", t.up),
    ] {
        if let Some(v) = v {
            c.insert(k.into(), vec3(v));
        }
    }
    if let Some(fov) = t.fov {
        c.insert("fov".into(), num(fov));
        c.insert("projection".into(), json!("perspective"));
        c.insert("height".into(), Value::Null);
    }
    if let Some(h) = t.orthographic {
        c.insert("projection".into(), json!("orthographic"));
        c.insert("height".into(), num(h));
    }
    (Value::Object(s), Value::Object(c))
}

/// The outcomes a user must be told of when there are any: rays ended on a
/// NaN or pole of the field, rays that took uncertified steps.
fn trouble(s: &sdfray_render::Stats) -> String {
    let mut t = String::new();
    if s.invalid > 0 {
        t += &format!(", {} invalid (NaN or pole of the field)", s.invalid);
    }
    if s.uncertified > 0 {
        t += &format!(", {} uncertified (no finite bound)", s.uncertified);
    }
    t
}
