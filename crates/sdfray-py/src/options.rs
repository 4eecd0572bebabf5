//! Keyword parameters of `sdfray.trace` and `sdfray.render`, resolved into the
//! Rust crates' settings.
//!
//! This module owns the names users type (`omega=1.6`, `cone_tile=8`,
//! `background=(1, 1, 1)`) and their checks; it knows nothing about Python, so
//! the benchmark example (`examples/render_scene.rs`) includes the same file
//! and renders a scene with exactly the settings `sdfray.load(...).render()`
//! uses. Ranges are checked by the crates themselves
//! ([`Settings::validate`], [`Shading::validate`]); this module only rejects
//! unknown names, wrong types and parameters of another method.

use glam::Vec3;
use sdfray_render::{Background, Light, LightKind, RenderOptions, Shading};
use sdfray_scene::{LoadedScene, RenderSettings};
use sdfray_trace::{Method, NormalMethod, Refiner, Settings};

/// A parameter value as given by the caller.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `None`: the parameter keeps its default.
    Unset,
    Bool(bool),
    Number(f64),
    Text(String),
    /// A short list of numbers (a colour, a direction).
    Numbers(Vec<f64>),
    /// Lights, each as a list of `(key, value)` pairs.
    Lights(Vec<Vec<(String, Value)>>),
}

/// Parameters of the tracer (accepted by `trace` and `render`).
pub const TRACE_PARAMS: [&str; 16] = [
    "method",
    "eps",
    "pixel_eps",
    "max_steps",
    "t_min",
    "t_max",
    "omega",
    "keep_omega",
    "force_hit",
    "beta",
    "kappa",
    "min_step",
    "march_step",
    "refine",
    "lipschitz",
    "packet",
];

/// Parameters only `render` accepts.
pub const RENDER_PARAMS: [&str; 13] = [
    "width",
    "height",
    "cone_tile",
    "spp",
    "prune",
    "prune_tiles",
    "normals",
    "shadows",
    "ao",
    "background",
    "lights",
    "ambient",
    "specular",
];

/// `x` as the f64 with the shortest decimal that reads back as `x` (so a
/// scene's `0.9` is `0.9` in Python, not `0.8999999761581421`).
#[must_use]
pub fn decimal(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(x as f64)
}

fn describe(v: &Value) -> String {
    match v {
        Value::Unset => "None".into(),
        Value::Bool(b) => format!("{b}"),
        Value::Number(x) => format!("{x}"),
        Value::Text(s) => format!("{s:?}"),
        Value::Numbers(xs) => format!("{xs:?}"),
        Value::Lights(_) => "a list of lights".into(),
    }
}

fn number(name: &str, v: &Value) -> Result<f32, String> {
    match v {
        Value::Number(x) => Ok(*x as f32),
        other => Err(format!(
            "`{name}` must be a number, not {}",
            describe(other)
        )),
    }
}

fn count(name: &str, v: &Value) -> Result<u32, String> {
    match v {
        Value::Number(x) if x.fract() == 0.0 && *x >= 0.0 && *x <= u32::MAX as f64 => Ok(*x as u32),
        other => Err(format!(
            "`{name}` must be a whole number ≥ 0, not {}",
            describe(other)
        )),
    }
}

fn flag(name: &str, v: &Value) -> Result<bool, String> {
    match v {
        Value::Bool(b) => Ok(*b),
        other => Err(format!(
            "`{name}` must be True or False, not {}",
            describe(other)
        )),
    }
}

fn text<'a>(name: &str, v: &'a Value) -> Result<&'a str, String> {
    match v {
        Value::Text(s) => Ok(s),
        other => Err(format!(
            "`{name}` must be a string, not {}",
            describe(other)
        )),
    }
}

fn vec3(name: &str, v: &Value) -> Result<Vec3, String> {
    match v {
        Value::Numbers(xs) if xs.len() == 3 => {
            Ok(Vec3::new(xs[0] as f32, xs[1] as f32, xs[2] as f32))
        }
        Value::Number(x) => Ok(Vec3::splat(*x as f32)),
        other => Err(format!(
            "`{name}` must be three numbers (x, y, z), not {}",
            describe(other)
        )),
    }
}

/// Methods a method-specific parameter belongs to.
fn owners(name: &str) -> Option<&'static [Method]> {
    Some(match name {
        "omega" | "keep_omega" | "force_hit" => &[Method::Relaxed],
        "beta" => &[Method::Accelerated, Method::AutoRelaxed],
        "kappa" | "min_step" => &[Method::Segment],
        "march_step" => &[Method::MarchBisect],
        _ => return None,
    })
}

/// Tracer settings from `params`, starting at [`Settings::default`] with
/// `default_method`. Unknown names, wrong types and parameters of another
/// method are refused; ranges are checked ([`Settings::validate`]).
/// Names in `also_allowed` are skipped (the caller handles them).
pub fn trace_settings(
    own_lipschitz: f32,
    params: &[(String, Value)],
    also_allowed: &[&str],
) -> Result<Settings, String> {
    let mut s = Settings::default();
    let user_lipschitz = match params.iter().find(|(k, _)| k == "lipschitz") {
        Some((name, v)) if *v != Value::Unset => Some(number(name, v)?),
        _ => None,
    };
    // Without a method: one that is conservative for the field.
    s.method = Method::default_for(own_lipschitz, user_lipschitz);
    if let Some((_, v)) = params.iter().find(|(k, _)| k == "method") {
        if *v != Value::Unset {
            s.method = Method::from_name(text("method", v)?).map_err(|e| e.to_string())?;
        }
    }
    for (name, v) in params {
        if *v == Value::Unset || name == "method" {
            continue;
        }
        if let Some(methods) = owners(name) {
            if !methods.contains(&s.method) {
                let names: Vec<&str> = methods.iter().map(|m| m.name()).collect();
                return Err(format!(
                    "`{name}` is a parameter of method {}, not of `{}`",
                    names.join(" and "),
                    s.method.name()
                ));
            }
        }
        match name.as_str() {
            "eps" => s.eps = number(name, v)?,
            "pixel_eps" => s.pixel_eps = flag(name, v)?,
            "max_steps" => s.max_steps = count(name, v)?,
            "t_min" => s.t_min = number(name, v)?,
            "t_max" => s.t_max = number(name, v)?,
            "omega" => s.omega = number(name, v)?,
            "keep_omega" => s.keep_omega = flag(name, v)?,
            "force_hit" => s.force_hit = flag(name, v)?,
            "beta" => {
                let beta = number(name, v)?;
                if s.method == Method::Accelerated {
                    s.beta_accelerated = beta;
                } else {
                    s.beta_auto = beta;
                }
            }
            "kappa" => s.kappa = number(name, v)?,
            "min_step" => s.min_step = number(name, v)?,
            "march_step" => s.march_step = number(name, v)?,
            "refine" => {
                s.refine = Some(Refiner::from_name(text(name, v)?).map_err(|e| e.to_string())?)
            }
            "lipschitz" => s.lipschitz = Some(number(name, v)?),
            "packet" => s.packet = count(name, v)? as usize,
            other if also_allowed.contains(&other) => {}
            other => {
                let mut known: Vec<&str> = TRACE_PARAMS.to_vec();
                known.extend_from_slice(also_allowed);
                return Err(format!(
                    "unknown parameter `{other}`: expected one of {}",
                    known.join(", ")
                ));
            }
        }
    }
    s.validate().map_err(|e| e.to_string())?;
    Ok(s)
}

fn light(fields: &[(String, Value)], i: usize) -> Result<Light, String> {
    let mut direction = None;
    let mut position = None;
    let mut color = Vec3::ONE;
    let mut intensity = 1.0;
    for (k, v) in fields {
        let key = format!("lights[{i}].{k}");
        match k.as_str() {
            "direction" => direction = Some(vec3(&key, v)?),
            "position" => position = Some(vec3(&key, v)?),
            "color" => color = vec3(&key, v)?,
            "intensity" => intensity = number(&key, v)?,
            _ => {
                return Err(format!(
                "lights[{i}]: unknown key `{k}`: expected direction or position, color, intensity"
            ))
            }
        }
    }
    let kind = match (direction, position) {
        (Some(direction), None) => LightKind::Directional { direction },
        (None, Some(position)) => LightKind::Point { position },
        _ => {
            return Err(format!(
                "lights[{i}]: give exactly one of `direction` (a directional light) or `position` (a point light)"
            ))
        }
    };
    Ok(Light {
        kind,
        color,
        intensity,
    })
}

/// Render options for a `width × height` image from `params` (tracer and
/// render parameters; see [`TRACE_PARAMS`] and [`RENDER_PARAMS`]).
pub fn render_options(
    width: u32,
    height: u32,
    own_lipschitz: f32,
    params: &[(String, Value)],
) -> Result<RenderOptions, String> {
    let settings = trace_settings(own_lipschitz, params, &RENDER_PARAMS)?;
    let mut opts = RenderOptions::new(width, height);
    opts.settings = settings;
    let mut shading = Shading::default();
    let mut prune = true;
    for (name, v) in params {
        if *v == Value::Unset {
            continue;
        }
        match name.as_str() {
            "prune" => prune = flag(name, v)?,
            "prune_tiles" => {
                opts.settings.prune = match v {
                    Value::Numbers(xs) => xs
                        .iter()
                        .map(|&x| count(name, &Value::Number(x)))
                        .collect::<Result<_, _>>()?,
                    Value::Number(x) => vec![count(name, &Value::Number(*x))?],
                    other => {
                        return Err(format!(
                            "`prune_tiles` must be a list of tile sizes in pixels, coarsest first, not {}",
                            describe(other)
                        ))
                    }
                };
                sdfray_trace::validate_tiles(&opts.settings.prune).map_err(|e| e.to_string())?;
            }
            "width" | "height" => {
                return Err(format!(
                    "`{name}` is given twice (as an argument and a parameter)"
                ))
            }
            "cone_tile" => opts.cone_tile = Some(count(name, v)?),
            "spp" => {
                opts.spp = count(name, v)?;
                sdfray_render::check_spp(width, height, opts.spp).map_err(|e| e.to_string())?;
            }
            "normals" => {
                opts.normals = NormalMethod::from_name(text(name, v)?).map_err(|e| e.to_string())?
            }
            "shadows" => shading.shadows = flag(name, v)?,
            "ao" => shading.ambient_occlusion = flag(name, v)?,
            "background" => {
                shading.background = match v {
                    Value::Text(s) if s == "sky" => Background::default(),
                    other => Background::Solid(vec3(name, other).map_err(|_| {
                        format!(
                            "`background` must be \"sky\" or a linear RGB colour (r, g, b), not {}",
                            describe(other)
                        )
                    })?),
                }
            }
            "lights" => match v {
                Value::Lights(list) => {
                    shading.lights = list
                        .iter()
                        .enumerate()
                        .map(|(i, fields)| light(fields, i))
                        .collect::<Result<_, _>>()?
                }
                other => {
                    return Err(format!(
                        "`lights` must be a list of dicts, not {}",
                        describe(other)
                    ))
                }
            },
            "ambient" => shading.ambient = number(name, v)?,
            "specular" => shading.specular = number(name, v)?,
            _ => {}
        }
    }
    if !prune {
        opts.settings.prune = Vec::new();
    }
    shading.validate().map_err(|e| e.to_string())?;
    opts.shading = shading;
    Ok(opts)
}

/// The parameters of a loaded scene's render settings, named as
/// [`render_options`] takes them, with `width` and `height` first (unset
/// optional settings are [`Value::Unset`]).
#[must_use]
pub fn scene_params(render: &RenderSettings) -> Vec<(String, Value)> {
    let num = |x: f32| Value::Number(decimal(x));
    let opt_num = |x: Option<f32>| x.map_or(Value::Unset, num);
    let list = |v: [f32; 3]| Value::Numbers(v.iter().map(|&c| decimal(c)).collect());
    vec![
        ("width".into(), Value::Number(render.width as f64)),
        ("height".into(), Value::Number(render.height as f64)),
        ("method".into(), Value::Text(render.method.clone())),
        ("eps".into(), num(render.eps)),
        ("pixel_eps".into(), Value::Bool(render.pixel_eps)),
        ("max_steps".into(), Value::Number(render.max_steps as f64)),
        ("normals".into(), Value::Text(render.normals.clone())),
        (
            "cone_tile".into(),
            render
                .cone_tile
                .map_or(Value::Unset, |t| Value::Number(t as f64)),
        ),
        ("spp".into(), Value::Number(render.spp as f64)),
        ("prune".into(), Value::Bool(render.prune)),
        (
            "prune_tiles".into(),
            Value::Numbers(render.prune_tiles.iter().map(|&t| t as f64).collect()),
        ),
        (
            "refine".into(),
            render.refine.clone().map_or(Value::Unset, Value::Text),
        ),
        ("t_min".into(), num(render.t_min)),
        ("t_max".into(), num(render.t_max)),
        ("omega".into(), opt_num(render.omega)),
        ("beta".into(), opt_num(render.beta)),
        ("kappa".into(), opt_num(render.kappa)),
        (
            "background".into(),
            render
                .background
                .map_or_else(|| Value::Text("sky".into()), list),
        ),
        ("shadows".into(), Value::Bool(render.shadows)),
        ("ao".into(), Value::Bool(render.ao)),
    ]
}

/// A scene's lights as [`Value::Lights`].
#[must_use]
pub fn scene_lights(scene: &LoadedScene) -> Value {
    let list = |v: [f32; 3]| Value::Numbers(v.iter().map(|&c| decimal(c)).collect());
    Value::Lights(
        scene
            .lights
            .iter()
            .map(|l| {
                let place = match l.kind {
                    sdfray_scene::LightKind::Directional { direction } => {
                        ("direction".to_string(), list(direction))
                    }
                    sdfray_scene::LightKind::Point { position } => {
                        ("position".to_string(), list(position))
                    }
                };
                vec![
                    place,
                    ("color".into(), list(l.color)),
                    ("intensity".into(), Value::Number(decimal(l.intensity))),
                ]
            })
            .collect(),
    )
}

/// The camera of a loaded scene.
#[must_use]
#[allow(dead_code)] // used by examples/bench_native.rs
pub fn scene_camera(scene: &LoadedScene) -> sdfray_trace::Camera {
    // Loading checked the projection keys.
    scene.camera.to_trace().unwrap_or(sdfray_trace::Camera {
        position: Vec3::from(scene.camera.position),
        look_at: Vec3::from(scene.camera.look_at),
        up: Vec3::from(scene.camera.up),
        fov: scene.camera.fov,
        projection: sdfray_trace::Projection::Perspective,
    })
}

/// What `sdfray.load(path).render(width=..., height=...)` renders with:
/// the scene's settings and lights, the size overridden when given.
#[allow(dead_code)] // used by examples/bench_native.rs
pub fn scene_render_options(
    scene: &LoadedScene,
    size: Option<(u32, u32)>,
) -> Result<RenderOptions, String> {
    let (width, height) = size.unwrap_or((scene.render.width, scene.render.height));
    let mut params: Vec<(String, Value)> = scene_params(&scene.render)
        .into_iter()
        .filter(|(k, _)| k != "width" && k != "height")
        .collect();
    params.push(("lights".into(), scene_lights(scene)));
    render_options(width, height, scene.shape.lipschitz(), &params)
}
