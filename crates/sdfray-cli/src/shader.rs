//! `sdfray shader`: a scene's shape, its gradient, a tracer and shading as
//! one self-contained shader (WGSL, GLSL, or a Shadertoy image pass).

use crate::args::{ShaderArgs, ShaderLang};
use crate::job::{self, check_output};
use anyhow::{Context, Result};
use glam::Vec3;
use sdfray_gpu::shader::{export, Flavour, Look};
use sdfray_tape::Tape;

pub fn run(args: &ShaderArgs) -> Result<()> {
    let scene = job::load_scene(&args.scene, &args.allow_path)?;
    let job = job::resolve(&scene, &args.trace, args.method.as_deref())?;
    if let Some(p) = &args.output {
        let ext: &[&str] = match args.lang {
            ShaderLang::Wgsl => &["wgsl"],
            ShaderLang::Glsl => &["glsl", "frag"],
            ShaderLang::Shadertoy => &["glsl", "frag", "txt"],
        };
        check_output(p, "shader", ext)?;
    }
    let tape = Tape::new(&scene.shape).with_context(|| scene.file.clone())?;
    // The scene's first directional light (or its default key light).
    let light_direction = scene
        .lights
        .iter()
        .find_map(|l| match l.kind {
            sdfray_scene::LightKind::Directional { direction } => Some(Vec3::from(direction)),
            sdfray_scene::LightKind::Point { .. } => None,
        })
        .unwrap_or(Vec3::new(-0.5, -1.0, -0.6));
    let look = Look {
        camera: job.camera,
        light_direction,
        color: Vec3::new(0.8, 0.78, 0.74),
        source: scene.file.clone(),
    };
    let flavour = match args.lang {
        ShaderLang::Wgsl => Flavour::Wgsl,
        ShaderLang::Glsl => Flavour::Glsl,
        ShaderLang::Shadertoy => Flavour::Shadertoy,
    };
    let mut settings = job.options.settings.clone();
    // Exported shaders trace every ray with the full tape.
    settings.prune.clear();
    let text = export(&tape, &settings, &look, flavour).with_context(|| scene.file.clone())?;
    match &args.output {
        Some(p) => {
            sdfray_shape::files::write_atomic(p, |w| w.write_all(text.as_bytes()))
                .with_context(|| format!("{}: cannot write the shader", p.display()))?;
            crate::report::print(&format!(
                "{}: {} shader, {} lines, tracer {}\n",
                p.display(),
                flavour.name(),
                text.lines().count(),
                settings.method.name()
            ))
        }
        None => crate::report::print(&text),
    }
}
