//! Descriptions with their defaults filled in, and the loader.

use crate::build::UNNAMED;
use crate::desc::{Camera, LightDesc, SceneFile};
use crate::error::SceneError;
use crate::read::Format;
use crate::settings::RenderSettings;
use glam::Vec3;
use sdfray_shape::Shape;
use std::path::{Path, PathBuf};

/// What kind of light, and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// A light at infinity.
    Directional {
        /// Unit direction the light travels (from the light into the scene).
        direction: [f32; 3],
    },
    /// A point light.
    Point {
        /// Its position.
        position: [f32; 3],
    },
}

/// A checked light with its defaults filled in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Directional or point.
    pub kind: LightKind,
    /// Linear RGB colour (finite, ≥ 0).
    pub color: [f32; 3],
    /// Intensity multiplier (finite, ≥ 0).
    pub intensity: f32,
}

impl Light {
    /// The light used when a scene has no `lights`: a white directional key light
    /// from the upper right, on the side of the default camera.
    #[must_use]
    pub fn default_key() -> Light {
        let d = Vec3::new(-1.0, -2.0, -1.0).normalize();
        Light {
            kind: LightKind::Directional {
                direction: d.to_array(),
            },
            color: [1.0; 3],
            intensity: 1.0,
        }
    }

    /// The [`Light::default_key`] of a world whose up axis is `up` (turned as
    /// [`sdfray_render::UpAxis::world_from_y_up`] says).
    #[must_use]
    pub fn default_key_for(up: sdfray_render::UpAxis) -> Light {
        let mut light = Light::default_key();
        if let LightKind::Directional { direction } = &mut light.kind {
            *direction = up.world_from_y_up(Vec3::from(*direction)).to_array();
        }
        light
    }

    /// From point `p`: the unit direction towards the light and the distance to
    /// it (infinite for a directional light).
    #[must_use]
    pub fn towards(&self, p: Vec3) -> (Vec3, f32) {
        match self.kind {
            LightKind::Directional { direction } => (-Vec3::from(direction), f32::INFINITY),
            LightKind::Point { position } => {
                let d = Vec3::from(position) - p;
                let len = d.length();
                if len > 0.0 {
                    (d / len, len)
                } else {
                    (Vec3::Y, 0.0)
                }
            }
        }
    }
}

fn finite(v: [f32; 3]) -> bool {
    v.iter().all(|c| c.is_finite())
}

impl LightDesc {
    /// Checks the light: exactly one of `direction` (finite, non-zero) and
    /// `position` (finite); `color` finite and ≥ 0; `intensity` finite and ≥ 0.
    /// The error message says what is expected.
    pub fn resolve(&self) -> Result<Light, String> {
        let kind = match (self.direction, self.position) {
            (Some(d), None) => {
                let dir = Vec3::from(d);
                match sdfray_shape::unit_vector(dir) {
                    Some(unit) if finite(d) => LightKind::Directional {
                        direction: unit.to_array(),
                    },
                    _ => {
                        return Err(format!(
                            "`direction` = {d:?} must be a finite, non-zero vector"
                        ))
                    }
                }
            }
            (None, Some(p)) if finite(p) => LightKind::Point { position: p },
            (None, Some(p)) => return Err(format!("`position` = {p:?} must be finite")),
            (Some(_), Some(_)) => {
                return Err(
                    "give either `direction` (a directional light) or `position` (a point light), not both"
                        .into(),
                )
            }
            (None, None) => {
                return Err(
                    "a light needs `direction` (a directional light) or `position` (a point light)"
                        .into(),
                )
            }
        };
        if !(finite(self.color) && self.color.iter().all(|&c| c >= 0.0)) {
            return Err(format!(
                "`color` = {:?} must be finite and zero or greater",
                self.color
            ));
        }
        if !(self.intensity.is_finite() && self.intensity >= 0.0) {
            return Err(format!(
                "`intensity` = {} must be finite and zero or greater",
                self.intensity
            ));
        }
        Ok(Light {
            kind,
            color: self.color,
            intensity: self.intensity,
        })
    }
}

/// A scene ready to render: the built shape and the settings with defaults
/// filled in, plus the description it came from.
#[derive(Debug, Clone)]
pub struct LoadedScene {
    /// The built shape graph.
    pub shape: Shape,
    /// The camera ([`Camera::default_for`] the `up` axis when the file has
    /// none), its `up` filled in (the `up` axis, else y). Not checked:
    /// command-line flags may still override it.
    pub camera: Camera,
    /// The lights (one [`Light::default_key_for`] the `up` axis when the
    /// file has none).
    pub lights: Vec<Light>,
    /// The render settings.
    pub render: RenderSettings,
    /// The description as parsed.
    pub description: SceneFile,
    /// The file's name as used in errors (`<scene>` for text).
    pub file: String,
    /// The folder that relative paths (`vm` nodes) were resolved against.
    pub base_dir: PathBuf,
}

impl SceneFile {
    /// Builds the shape (`.vm` paths relative to `base_dir`, naming files
    /// under it), checks the lights and fills in defaults; errors call the
    /// scene `file`.
    pub fn resolve(&self, base_dir: &Path, file: &str) -> Result<LoadedScene, SceneError> {
        self.resolve_allowing(base_dir, file, &[])
    }

    /// Like [`SceneFile::resolve`], also reading files under the folders of
    /// `allow` (see [`ShapeDesc::build_allowing`](crate::ShapeDesc::build_allowing)).
    pub fn resolve_allowing(
        &self,
        base_dir: &Path,
        file: &str,
        allow: &[PathBuf],
    ) -> Result<LoadedScene, SceneError> {
        let shape = self.shape.build_allowing(base_dir, file, allow)?;
        let mut render = RenderSettings::default();
        // No method in the file: one that is conservative for this field.
        render.apply_for_shape(&self.render, shape.lipschitz(), false);
        let up = render.up_axis().map_err(|message| SceneError::Invalid {
            file: file.to_string(),
            path: "render.up".into(),
            message,
        })?;
        let lights = match &self.lights {
            None => vec![up.map_or_else(Light::default_key, Light::default_key_for)],
            Some(list) => list
                .iter()
                .enumerate()
                .map(|(i, l)| {
                    l.resolve().map_err(|message| SceneError::Invalid {
                        file: file.to_string(),
                        path: format!("lights[{i}]"),
                        message,
                    })
                })
                .collect::<Result<_, _>>()?,
        };
        // The world's up axis is the default camera's, and the default `up`
        // of a camera that gives none.
        let world_up = up.unwrap_or_default();
        let mut camera = self.camera.unwrap_or_else(|| Camera::default_for(world_up));
        camera.up.get_or_insert(world_up.vector().to_array());
        camera.projection().map_err(|message| SceneError::Invalid {
            file: file.to_string(),
            path: "camera".into(),
            message,
        })?;
        Ok(LoadedScene {
            shape,
            camera,
            lights,
            render,
            description: self.clone(),
            file: file.to_string(),
            base_dir: base_dir.to_path_buf(),
        })
    }
}

/// Reads, parses and builds a `.json` or `.toml` scene file; `vm` paths are
/// relative to the file's folder and must name files under it, `..` and
/// symbolic links resolved ([`SceneError::Refused`] otherwise; see
/// [`load_allowing`] to allow other folders).
pub fn load(path: impl AsRef<Path>) -> Result<LoadedScene, SceneError> {
    load_allowing(path, &[])
}

/// Like [`load`], also reading the files a scene refers to under the folders
/// of `allow`.
pub fn load_allowing(path: impl AsRef<Path>, allow: &[PathBuf]) -> Result<LoadedScene, SceneError> {
    let path = path.as_ref();
    let description = SceneFile::read(path)?;
    let base_dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    description.resolve_allowing(base_dir, &path.display().to_string(), allow)
}

/// Parses and builds scene text; `vm` paths are relative to `base_dir` and
/// must name files under it, as for [`load`]; errors call the source
/// `<scene>`.
pub fn load_str(text: &str, format: Format, base_dir: &Path) -> Result<LoadedScene, SceneError> {
    load_str_allowing(text, format, base_dir, &[])
}

/// Like [`load_str`], also reading the files the scene refers to under the
/// folders of `allow`.
pub fn load_str_allowing(
    text: &str,
    format: Format,
    base_dir: &Path,
    allow: &[PathBuf],
) -> Result<LoadedScene, SceneError> {
    SceneFile::parse(text, format)?.resolve_allowing(base_dir, UNNAMED, allow)
}
