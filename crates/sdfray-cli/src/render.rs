//! `sdfray render`: one scene, one tracer, the shaded image and whatever
//! per-pixel outputs were asked for.

use crate::args::{Device, RenderArgs};
use crate::gpu::GpuTracer;
use crate::job::{self, check_output};
use crate::progress::Bar;
use crate::report;
use anyhow::{Context, Result};
use std::path::Path;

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
    let image = job::with_threads(args.trace.threads, || {
        let bar = Bar::new(1, "tracing");
        match &gpu {
            Some(gpu) => sdfray_render::render_with_tracer(
                &scene.shape,
                &job.camera,
                &job.options,
                &bar,
                gpu,
            ),
            None => {
                sdfray_render::render_with_progress(&scene.shape, &job.camera, &job.options, &bar)
            }
        }
    })?
    .with_context(|| scene.file.clone())?;

    // Every output or none: each is written beside its target, and all are
    // renamed into place once the last one is written.
    sdfray_render::output::all_or_nothing(|| {
        image.write_png(&output)?;
        if let Some(p) = &args.depth {
            image.write_depth(p)?;
        }
        if let Some(p) = &args.normal_map {
            image.write_normal_map(p)?;
        }
        if let Some(p) = &args.steps_map {
            image.write_steps_map(p, args.steps_quantity.quantity(), args.colormap.map())?;
        }
        if let Some(p) = &args.tape_map {
            image.write_steps_map(p, sdfray_render::Quantity::TapeLength, args.colormap.map())?;
        }
        if let Some(p) = &args.stats {
            image.write_stats(p)?;
        }
        Ok(())
    })?;
    let s = &image.stats;
    report::print(&format!(
        "{}: {}x{} with {}{} in {:.0} ms (trace {:.0} ms): {} hits, {} misses, {} exhausted{}; {:.2} evals per ray (max {})\n",
        output.display(),
        s.width,
        s.height,
        s.settings.method,
        if s.device == "cpu" {
            String::new()
        } else {
            format!(" on {}", s.device)
        },
        s.time_ms,
        s.trace_ms,
        s.hits,
        s.misses,
        s.exhausted,
        trouble(s),
        s.evals.mean,
        s.evals.max,
    ))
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
