//! Flags and scene file combined into a checked job, before any work starts:
//! every flag overrides the scene, names are resolved to enums, sizes and
//! ranges are checked, and output paths are vetted.

use crate::args::{Device, TraceArgs};
use anyhow::{bail, Context, Result};
use glam::Vec3;
use sdfray_render::{Light, LightKind, RenderOptions, UpAxis};
use sdfray_scene::{LoadedScene, RenderDesc, Value};
use sdfray_trace::{Camera, Projection};
use std::path::{Path, PathBuf};

/// Loads a scene file; errors carry its file:line:column. The files it
/// refers to must lie under its folder or one of `allow` (`--allow-path`).
pub fn load_scene(path: &Path, allow: &[PathBuf]) -> Result<LoadedScene> {
    // The scene error already starts with the file name.
    sdfray_scene::load_allowing(path, allow).map_err(anyhow::Error::new)
}

/// The flags as a render description: each flag sets its setting, and
/// `--set NAME=VALUE` any setting (the command line's flags and the scene
/// file's `render` table are the same settings, [`sdfray_scene::SETTINGS`]).
pub fn flag_settings(args: &TraceArgs, method: Option<&str>) -> Result<RenderDesc> {
    let both = |on: bool, off: bool| {
        if on {
            Some(true)
        } else if off {
            Some(false)
        } else {
            None
        }
    };
    let mut desc = RenderDesc {
        width: args.size.map(|(w, _)| w),
        height: args.size.map(|(_, h)| h),
        method: method.map(str::to_string),
        cone_tile: args.cone_tile,
        spp: args.spp,
        prune: if args.no_prune {
            Some(false)
        } else {
            args.prune_tiles.as_ref().map(|_| true)
        },
        prune_tiles: args.prune_tiles.clone(),
        eps: args.eps,
        pixel_eps: if args.pixel_eps {
            Some(true)
        } else {
            args.eps.map(|_| false)
        },
        max_steps: args.max_steps,
        t_min: args.t_min,
        t_max: args.t_max,
        normals: args.normals.clone(),
        refine: args.refine.clone(),
        omega: args.omega,
        beta: args.beta,
        kappa: args.kappa,
        lipschitz: args.lipschitz,
        background: args.background,
        up: args.world_up.clone(),
        shadows: both(args.shadows, args.no_shadows),
        ao: both(args.ao, args.no_ao),
        ..RenderDesc::default()
    };
    for item in &args.set {
        let (name, text) = item.split_once('=').with_context(|| {
            format!("--set {item}: expected NAME=VALUE, such as --set min_step=0.002")
        })?;
        let value = setting_value(text.trim());
        desc.set(name.trim(), &value)
            .map_err(|e| anyhow::anyhow!("--set {item}: {e}"))?;
    }
    Ok(desc)
}

/// A `--set` value: a number, `true`/`false`, a list `[a, b]` / `a,b` of
/// numbers, or else a name.
fn setting_value(text: &str) -> Value {
    match text {
        "true" => return Value::Bool(true),
        "false" => return Value::Bool(false),
        _ => {}
    }
    if let Ok(x) = text.parse::<f64>() {
        return Value::Number(x);
    }
    let list = text.trim_start_matches('[').trim_end_matches(']');
    let numbers: Option<Vec<f64>> = list.split(',').map(|v| v.trim().parse().ok()).collect();
    match numbers {
        Some(xs) if list.contains(',') || text.starts_with('[') => Value::Numbers(xs),
        _ => Value::Text(text.trim_matches('"').to_string()),
    }
}

/// The camera of the scene with the flags applied (`--orthographic HEIGHT`
/// makes it orthographic, `--fov` perspective). With `--world-up`, a scene
/// without a camera gets the default camera of that axis, and a camera
/// without `up` that axis.
pub fn camera(scene: &LoadedScene, args: &TraceArgs) -> Result<Camera> {
    let flag_up = world_up_flag(scene, args)?;
    let written = scene.description.camera;
    let c = &match (flag_up, written) {
        (Some(up), None) => sdfray_scene::Camera::default_for(up),
        (Some(up), Some(w)) if w.up.is_none() => sdfray_scene::Camera {
            up: Some(up.vector().to_array()),
            ..scene.camera
        },
        _ => scene.camera,
    };
    let mut projection = c
        .projection()
        .map_err(|e| anyhow::anyhow!("{}: camera: {e}", scene.file))?;
    if let Some(height) = args.orthographic {
        projection = Projection::Orthographic { height };
    } else if args.fov.is_some() {
        projection = Projection::Perspective;
    }
    Ok(Camera {
        position: Vec3::from(args.camera_pos.unwrap_or(c.position)),
        look_at: Vec3::from(args.look_at.unwrap_or(c.look_at)),
        up: Vec3::from(args.up.unwrap_or(c.up_vector())),
        fov: args.fov.unwrap_or(c.fov),
        projection,
    })
}

/// The axis of `--world-up`, if given.
fn world_up_flag(scene: &LoadedScene, args: &TraceArgs) -> Result<Option<UpAxis>> {
    args.world_up
        .as_deref()
        .map(|name| {
            UpAxis::from_name(name).with_context(|| {
                format!(
                    "{}: --world-up {name}: expected x, y, z, -x, -y or -z",
                    scene.file
                )
            })
        })
        .transpose()
}

/// A scene ready to render: camera and options, all checked.
pub struct Job {
    pub camera: Camera,
    pub options: RenderOptions,
    pub device: Device,
    /// The scene's (or `--set`'s) `view` setting, if any.
    pub view: Option<sdfray_scene::View>,
    /// The scene's (or `--set`'s) `bounds_2d` setting, if any.
    pub bounds_2d: Option<[f32; 4]>,
    /// The scene's (or `--set`'s) `colormap_2d` setting, if any.
    pub colormap_2d: Option<sdfray_render::PlanarColors>,
}

/// Combines scene and flags; `method` overrides the tracer.
pub fn resolve(scene: &LoadedScene, args: &TraceArgs, method: Option<&str>) -> Result<Job> {
    let mut render = scene.render.clone();
    let flags = flag_settings(args, method)?;
    // No method given anywhere: one that is conservative for this field.
    render.apply_for_shape(
        &flags,
        scene.shape.lipschitz(),
        scene.description.render.method.is_some(),
    );
    if args.no_cone {
        render.cone_tile = None;
    }
    let context = || format!("{}: render settings", scene.file);
    let mut options = render
        .options()
        .map_err(anyhow::Error::msg)
        .with_context(context)?;
    let camera = camera(scene, args)?;
    camera
        .frame(render.width, render.height)
        .with_context(|| scene.file.clone())?;
    // A scene without lights has the key light of its up axis, which the
    // flag may have changed.
    let scene_lights = match (world_up_flag(scene, args)?, &scene.description.lights) {
        (Some(up), None) => vec![sdfray_scene::Light::default_key_for(up)],
        _ => scene.lights.clone(),
    };
    options.shading.lights = scene_lights
        .iter()
        .map(|l| Light {
            kind: match l.kind {
                sdfray_scene::LightKind::Directional { direction } => LightKind::Directional {
                    direction: Vec3::from(direction),
                },
                sdfray_scene::LightKind::Point { position } => LightKind::Point {
                    position: Vec3::from(position),
                },
            },
            color: Vec3::from(l.color),
            intensity: l.intensity,
        })
        .collect();
    options.shading.validate().with_context(context)?;
    let view = render
        .view_name()
        .map_err(anyhow::Error::msg)
        .with_context(context)?;
    Ok(Job {
        camera,
        options,
        device: args.device,
        view,
        bounds_2d: render.bounds_2d,
        colormap_2d: render
            .colormap_2d
            .as_ref()
            .map(|_| render.planar_colors())
            .transpose()
            .map_err(anyhow::Error::msg)
            .with_context(context)?,
    })
}

/// Checks that an output path can be written: its folder exists, it is no
/// folder itself, and its extension is one of `extensions`.
pub fn check_output(path: &Path, what: &str, extensions: &[&str]) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if !extensions.contains(&ext.as_str()) {
        let list: Vec<String> = extensions.iter().map(|e| format!(".{e}")).collect();
        bail!(
            "{}: the {what} must be a {} file",
            path.display(),
            list.join(" or ")
        );
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        bail!(
            "{}: cannot write the {what}: the folder {} does not exist",
            path.display(),
            dir.display()
        );
    }
    if path.is_dir() {
        bail!(
            "{}: cannot write the {what}: it is a folder",
            path.display()
        );
    }
    Ok(())
}

/// The path a file would be written at, with its folder and any symbolic
/// link resolved (the file itself need not exist).
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match (dir.canonicalize(), path.file_name()) {
        (Ok(d), Some(name)) => d.join(name),
        _ => path.to_path_buf(),
    }
}

/// Refuses two outputs (`(path, what)`) that name the same file, however
/// they spell it (`out.png`, `./out.png`, a link to it).
pub fn check_distinct(outputs: &[(&Path, &str)]) -> Result<()> {
    let resolved: Vec<PathBuf> = outputs.iter().map(|(p, _)| resolved(p)).collect();
    for (i, (path, what)) in outputs.iter().enumerate() {
        if let Some(j) = (0..i).find(|&j| resolved[j] == resolved[i]) {
            bail!(
                "{}: the {} and the {what} would be the same file; give each output its own path",
                path.display(),
                outputs[j].1
            );
        }
    }
    Ok(())
}

/// `<scene stem><suffix>` in the current folder.
pub fn default_output(scene: &Path, suffix: &str) -> PathBuf {
    let stem = scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sdfray".into());
    PathBuf::from(format!("{stem}{suffix}"))
}

/// Runs `work` on a pool of `threads` workers, or on the global pool.
pub fn with_threads<T: Send>(threads: Option<u32>, work: impl FnOnce() -> T + Send) -> Result<T> {
    match threads {
        None => Ok(work()),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n as usize)
                .build()
                .context("cannot start the worker threads")?;
            Ok(pool.install(work))
        }
    }
}
