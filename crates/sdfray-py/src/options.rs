//! Keyword parameters of `sdfray.trace` and `sdfray.render`, resolved into the
//! Rust crates' settings.
//!
//! The settings themselves (names, types, defaults, checks) are
//! `sdfray_scene`'s ([`SETTINGS`], [`RenderSettings`]), the same for scene
//! files and the command line; this module turns Python values into them and
//! reads `lights=`. It knows nothing about Python, so the benchmark example
//! (`examples/bench_native.rs`) includes the same file and renders a scene
//! with exactly the settings `sdfray.load(...).render()` uses.

use glam::Vec3;
use sdfray_render::{Light, LightKind, RenderOptions};
use sdfray_scene::{LoadedScene, RenderDesc, RenderSettings, Value as SettingValue, SETTINGS};
use sdfray_trace::Settings;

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

/// The settings `params` give (a Python call's keywords), over the
/// defaults for a shape of global Lipschitz bound `own_lipschitz`, and the
/// lights they give (`lights=`, images only). With `trace_only`, settings
/// of images only are unknown.
fn settings(
    own_lipschitz: f32,
    params: &[(String, Value)],
    trace_only: bool,
) -> Result<(RenderSettings, Option<Vec<Light>>), String> {
    let mut desc = RenderDesc::default();
    let mut lights = None;
    for (name, v) in params {
        let setting = match v {
            Value::Unset => continue,
            Value::Lights(list) if name == "lights" && !trace_only => {
                lights = Some(
                    list.iter()
                        .enumerate()
                        .map(|(i, fields)| light(fields, i))
                        .collect::<Result<Vec<_>, _>>()?,
                );
                continue;
            }
            // The default background, named.
            Value::Text(t) if name == "background" && t == "sky" => continue,
            Value::Bool(b) => SettingValue::Bool(*b),
            Value::Number(x) => SettingValue::Number(*x),
            Value::Text(t) => SettingValue::Text(t.clone()),
            Value::Numbers(xs) => SettingValue::Numbers(xs.clone()),
            Value::Lights(_) => {
                return Err(format!(
                    "`{name}` must not be a list of dicts (only `lights` is)"
                ))
            }
        };
        if name == "lights" && !trace_only {
            return Err(format!(
                "`lights` must be a list of dicts, not {}",
                describe(v)
            ));
        }
        if name == "width" || name == "height" {
            return Err(format!(
                "`{name}` is given twice (as an argument and a parameter)"
            ));
        }
        let known = SETTINGS.iter().find(|s| s.name == name);
        if known.is_none_or(|s| trace_only && !s.traces) {
            return Err(sdfray_scene::unknown_setting(name, trace_only));
        }
        if name == "background" && !matches!(v, Value::Numbers(_)) {
            return Err(format!(
                "`background` must be \"sky\" or a linear RGB colour (r, g, b), not {}",
                describe(v)
            ));
        }
        desc.set(name, &setting)?;
    }
    let mut s = RenderSettings::default();
    s.apply_for_shape(&desc, own_lipschitz, false);
    Ok((s, lights))
}

/// Tracer settings from `params` (the tracer's keywords only), over the
/// defaults for a shape of global Lipschitz bound `own_lipschitz`.
pub fn trace_settings(own_lipschitz: f32, params: &[(String, Value)]) -> Result<Settings, String> {
    settings(own_lipschitz, params, true)?.0.trace_settings()
}

/// Render options for a `width × height` image from `params` (every setting
/// but the size, and `lights`).
pub fn render_options(
    width: u32,
    height: u32,
    own_lipschitz: f32,
    params: &[(String, Value)],
) -> Result<RenderOptions, String> {
    let (mut s, lights) = settings(own_lipschitz, params, false)?;
    s.width = width;
    s.height = height;
    let mut opts = s.options()?;
    if let Some(lights) = lights {
        opts.shading.lights = lights;
        opts.shading.validate().map_err(|e| e.to_string())?;
    }
    Ok(opts)
}

/// The parameters of a loaded scene's render settings, named as
/// [`render_options`] takes them, in the order of [`SETTINGS`] (unset
/// optional settings are [`Value::Unset`]; the sky background is `"sky"`).
#[must_use]
pub fn scene_params(render: &RenderSettings) -> Vec<(String, Value)> {
    let desc = serde_json::to_value(render.to_desc()).unwrap_or_default();
    SETTINGS
        .iter()
        .map(|s| {
            let v = match desc.get(s.name) {
                None if s.name == "background" => Value::Text("sky".into()),
                None => Value::Unset,
                Some(serde_json::Value::Bool(b)) => Value::Bool(*b),
                Some(serde_json::Value::String(t)) => Value::Text(t.clone()),
                Some(serde_json::Value::Array(xs)) => {
                    Value::Numbers(xs.iter().filter_map(json_number).collect())
                }
                Some(x) => json_number(x).map_or(Value::Unset, Value::Number),
            };
            (s.name.to_string(), v)
        })
        .collect()
}

/// A JSON number of a setting: a whole number as it is, any other as the
/// shortest decimal of the f32 it holds (so a scene's `0.9` is `0.9` in
/// Python, not `0.8999999761581421`).
fn json_number(v: &serde_json::Value) -> Option<f64> {
    v.as_u64()
        .map(|n| n as f64)
        .or_else(|| v.as_f64().map(|x| decimal(x as f32)))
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
        up: Vec3::from(scene.camera.up_vector()),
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
