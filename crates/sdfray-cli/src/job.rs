//! Flags and scene file combined into a checked job, before any work starts:
//! every flag overrides the scene, names are resolved to enums, sizes and
//! ranges are checked, and output paths are vetted.

use crate::args::{Device, TraceArgs};
use anyhow::{bail, Context, Result};
use glam::Vec3;
use sdfray_render::{Background, Light, LightKind, RenderOptions};
use sdfray_scene::{LoadedScene, RenderSettings};
use sdfray_trace::{Camera, Method, NormalMethod, Projection, Refiner, Settings};
use std::path::{Path, PathBuf};

/// Loads a scene file; errors carry its file:line:column. The files it
/// refers to must lie under its folder or one of `allow` (`--allow-path`).
pub fn load_scene(path: &Path, allow: &[PathBuf]) -> Result<LoadedScene> {
    // The scene error already starts with the file name.
    sdfray_scene::load_allowing(path, allow).map_err(anyhow::Error::new)
}

/// Applies the flags to the scene's render settings (each flag wins).
fn apply_flags(render: &mut RenderSettings, args: &TraceArgs, method: Option<&str>) {
    if let Some((w, h)) = args.size {
        render.width = w;
        render.height = h;
    }
    if let Some(m) = method {
        render.method = m.to_string();
    }
    if let Some(t) = args.cone_tile {
        render.cone_tile = Some(t);
    }
    if args.no_cone {
        render.cone_tile = None;
    }
    if let Some(n) = args.spp {
        render.spp = n;
    }
    if args.no_prune {
        render.prune = false;
    }
    if let Some(t) = &args.prune_tiles {
        render.prune = true;
        render.prune_tiles.clone_from(t);
    }
    if let Some(e) = args.eps {
        render.eps = e;
        render.pixel_eps = false;
    }
    if args.pixel_eps {
        render.pixel_eps = true;
    }
    if let Some(n) = args.max_steps {
        render.max_steps = n;
    }
    if let Some(t) = args.t_min {
        render.t_min = t;
    }
    if let Some(t) = args.t_max {
        render.t_max = t;
    }
    if let Some(n) = &args.normals {
        render.normals = n.clone();
    }
    if let Some(r) = &args.refine {
        render.refine = Some(r.clone());
    }
    if args.omega.is_some() {
        render.omega = args.omega;
    }
    if args.beta.is_some() {
        render.beta = args.beta;
    }
    if args.kappa.is_some() {
        render.kappa = args.kappa;
    }
    if let Some(bg) = args.background {
        render.background = Some(bg);
    }
    if args.shadows {
        render.shadows = true;
    }
    if args.no_shadows {
        render.shadows = false;
    }
    if args.ao {
        render.ao = true;
    }
    if args.no_ao {
        render.ao = false;
    }
}

/// The tracer settings of resolved render settings.
pub fn tracer_settings(render: &RenderSettings, lipschitz: Option<f32>) -> Result<Settings> {
    let mut s = Settings {
        method: Method::from_name(&render.method)?,
        eps: render.eps,
        pixel_eps: render.pixel_eps,
        max_steps: render.max_steps,
        t_min: render.t_min,
        t_max: render.t_max,
        refine: render
            .refine
            .as_deref()
            .map(Refiner::from_name)
            .transpose()?,
        lipschitz,
        prune: if render.prune {
            render.prune_tiles.clone()
        } else {
            Vec::new()
        },
        ..Settings::default()
    };
    if let Some(w) = render.omega {
        s.omega = w;
    }
    if let Some(b) = render.beta {
        s.beta_accelerated = b;
        s.beta_auto = b;
    }
    if let Some(k) = render.kappa {
        s.kappa = k;
    }
    s.validate()?;
    Ok(s)
}

/// The camera of the scene with the flags applied (`--orthographic HEIGHT`
/// makes it orthographic, `--fov` perspective).
pub fn camera(scene: &LoadedScene, args: &TraceArgs) -> Result<Camera> {
    let c = &scene.camera;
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
        up: Vec3::from(args.up.unwrap_or(c.up)),
        fov: args.fov.unwrap_or(c.fov),
        projection,
    })
}

/// A scene ready to render: camera and options, all checked.
pub struct Job {
    pub camera: Camera,
    pub options: RenderOptions,
    pub device: Device,
}

/// Combines scene and flags; `method` overrides the tracer.
pub fn resolve(scene: &LoadedScene, args: &TraceArgs, method: Option<&str>) -> Result<Job> {
    let mut render = scene.render.clone();
    if method.is_none() && scene.description.render.method.is_none() {
        // No method given anywhere: one that is conservative for this field.
        render.method = Method::default_for(scene.shape.lipschitz(), args.lipschitz)
            .name()
            .into();
    }
    apply_flags(&mut render, args, method);
    let context = || format!("{}: render settings", scene.file);
    if args.device == Device::Gpu && render.cone_tile.is_some() {
        bail!(
            "{}: the cone pre-pass (cone tile) is not on the GPU yet: use --no-cone or --device cpu",
            scene.file
        );
    }
    sdfray_render::check_size(render.width, render.height).with_context(context)?;
    sdfray_render::check_spp(render.width, render.height, render.spp).with_context(context)?;
    let settings = tracer_settings(&render, args.lipschitz).with_context(context)?;
    let normals = NormalMethod::from_name(&render.normals).with_context(context)?;
    let camera = camera(scene, args)?;
    camera
        .frame(render.width, render.height)
        .with_context(|| scene.file.clone())?;

    let mut options = RenderOptions::new(render.width, render.height);
    options.settings = settings;
    options.cone_tile = render.cone_tile;
    options.spp = render.spp;
    options.normals = normals;
    options.shading.shadows = render.shadows;
    options.shading.ambient_occlusion = render.ao;
    // The sky gradient unless the scene or a flag sets a background colour.
    if let Some(bg) = render.background {
        options.shading.background = Background::Solid(Vec3::from(bg));
    }
    options.shading.lights = scene
        .lights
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
    Ok(Job {
        camera,
        options,
        device: args.device,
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
