//! `sdfray render`: one scene, one tracer, the shaded image and whatever
//! per-pixel outputs were asked for; or a turntable of frames (`--frames`),
//! here or on a Dask cluster (`--dask`, through the Python package).

use crate::args::{Device, RenderArgs};
use crate::gpu::GpuTracer;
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
            Some(GpuTracer::open()?)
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
        (t.cone_tile.is_some() || t.no_cone, "--cone-tile/--no-cone"),
        (t.spp.is_some(), "--spp"),
        (
            t.no_prune || t.prune_tiles.is_some(),
            "--no-prune/--prune-tiles",
        ),
        (t.eps.is_some() || t.pixel_eps, "--eps/--pixel-eps"),
        (t.max_steps.is_some(), "--max-steps"),
        (t.t_min.is_some() || t.t_max.is_some(), "--t-min/--t-max"),
        (
            t.normals.is_some() || t.refine.is_some(),
            "--normals/--refine",
        ),
        (
            t.omega.is_some() || t.beta.is_some() || t.kappa.is_some() || t.lipschitz.is_some(),
            "--omega/--beta/--kappa/--lipschitz",
        ),
        (
            t.camera_pos.is_some() || t.look_at.is_some() || t.up.is_some(),
            "--camera-pos/--look-at/--up",
        ),
        (
            t.fov.is_some() || t.orthographic.is_some(),
            "--fov/--orthographic",
        ),
        (t.threads.is_some(), "--threads"),
        (
            t.shadows || t.no_shadows || t.ao || t.no_ao || t.background.is_some(),
            "--shadows/--ao/--background",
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
            "{flags} cannot be used with --dask yet (only --size, --method and --allow-path \
             travel to the cluster): put the settings in the scene file, or render here without --dask"
        );
    }
    let frames = args.frames.unwrap_or(1);
    let mut command = std::process::Command::new(python());
    command
        .args(["-m", "sdfray.distributed"])
        .arg(&args.scene)
        .args(["--dask", address, "--frames", &frames.to_string()])
        .args(["--orbit", &args.orbit.unwrap_or(360.0).to_string()])
        .arg("-o")
        .arg(output);
    if let Some((w, h)) = t.size {
        command.args(["--size", &format!("{w}x{h}")]);
    }
    if let Some(m) = &args.method {
        command.args(["--method", m]);
    }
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
