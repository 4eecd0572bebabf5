//! Every render setting, defined once: the [`settings!`] list below gives
//! each setting's name, type, default and meaning, and generates from it
//!
//! - [`RenderDesc`], what a scene file's `render` table, the command line's
//!   flags and Python's keywords set (every field optional; serde);
//! - [`RenderSettings`], the same settings with every default filled in;
//! - [`SETTINGS`], each setting's name and kind, which Python checks its
//!   keywords by;
//! - [`RenderDesc::set`], a setting by name from a loosely typed value (a
//!   Python keyword), and [`RenderSettings::apply`], one description over
//!   another.
//!
//! [`RenderSettings::options`] then turns the settings into the renderer's
//! [`RenderOptions`], for every front end alike.

use sdfray_render::{Background, RenderOptions, Shading, UpAxis};
use sdfray_trace::{Method, NormalMethod, Refiner, Settings};
use serde::{Deserialize, Serialize};

/// What a setting holds, as Python checks it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A whole number ≥ 0.
    Count,
    /// A finite number.
    Number,
    /// `true` or `false`.
    Flag,
    /// A name.
    Text,
    /// A list of whole numbers (tile sizes).
    Counts,
    /// Three numbers (a linear RGB colour).
    Rgb,
    /// Four numbers (a rectangle `[x0, y0, x1, y1]`).
    Rect,
}

impl Kind {
    /// The kind's name as Python's checks call it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Kind::Count => "count",
            Kind::Number => "number",
            Kind::Flag => "flag",
            Kind::Text => "text",
            Kind::Counts => "counts",
            Kind::Rgb => "rgb",
            Kind::Rect => "rect",
        }
    }
}

/// A loosely typed setting value (a Python keyword's), turned into a
/// setting's type by [`RenderDesc::set`].
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `True` / `False`.
    Bool(bool),
    /// Any number.
    Number(f64),
    /// A string.
    Text(String),
    /// A short list of numbers.
    Numbers(Vec<f64>),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Bool(true) => write!(f, "True"),
            Value::Bool(false) => write!(f, "False"),
            Value::Number(x) => write!(f, "{x}"),
            Value::Text(s) => write!(f, "{s:?}"),
            Value::Numbers(xs) => write!(f, "{xs:?}"),
        }
    }
}

/// A setting's type: its [`Kind`] and how a [`Value`] becomes one.
trait SettingType: Sized {
    const KIND: Kind;
    fn from_value(name: &str, v: &Value) -> Result<Self, String>;
}

fn count_of(name: &str, v: &Value) -> Result<u32, String> {
    match v {
        Value::Number(x) if x.fract() == 0.0 && *x >= 0.0 && *x <= f64::from(u32::MAX) => {
            Ok(*x as u32)
        }
        other => Err(format!("`{name}` must be a whole number ≥ 0, not {other}")),
    }
}

impl SettingType for u32 {
    const KIND: Kind = Kind::Count;
    fn from_value(name: &str, v: &Value) -> Result<u32, String> {
        count_of(name, v)
    }
}

impl SettingType for f32 {
    const KIND: Kind = Kind::Number;
    fn from_value(name: &str, v: &Value) -> Result<f32, String> {
        match v {
            Value::Number(x) => Ok(*x as f32),
            other => Err(format!("`{name}` must be a number, not {other}")),
        }
    }
}

impl SettingType for bool {
    const KIND: Kind = Kind::Flag;
    fn from_value(name: &str, v: &Value) -> Result<bool, String> {
        match v {
            Value::Bool(b) => Ok(*b),
            other => Err(format!("`{name}` must be True or False, not {other}")),
        }
    }
}

impl SettingType for String {
    const KIND: Kind = Kind::Text;
    fn from_value(name: &str, v: &Value) -> Result<String, String> {
        match v {
            Value::Text(s) => Ok(s.clone()),
            other => Err(format!("`{name}` must be a string, not {other}")),
        }
    }
}

impl SettingType for Vec<u32> {
    const KIND: Kind = Kind::Counts;
    fn from_value(name: &str, v: &Value) -> Result<Vec<u32>, String> {
        match v {
            Value::Numbers(xs) => xs
                .iter()
                .map(|&x| count_of(name, &Value::Number(x)))
                .collect(),
            Value::Number(_) => Ok(vec![count_of(name, v)?]),
            other => Err(format!(
                "`{name}` must be a list of whole numbers (sizes in pixels, coarsest first), not {other}"
            )),
        }
    }
}

impl SettingType for [f32; 3] {
    const KIND: Kind = Kind::Rgb;
    fn from_value(name: &str, v: &Value) -> Result<[f32; 3], String> {
        match v {
            Value::Numbers(xs) if xs.len() == 3 => Ok([xs[0] as f32, xs[1] as f32, xs[2] as f32]),
            other => Err(format!(
                "`{name}` must be a linear RGB colour (r, g, b), not {other}"
            )),
        }
    }
}

impl SettingType for [f32; 4] {
    const KIND: Kind = Kind::Rect;
    fn from_value(name: &str, v: &Value) -> Result<[f32; 4], String> {
        match v {
            Value::Numbers(xs) if xs.len() == 4 => {
                Ok([xs[0] as f32, xs[1] as f32, xs[2] as f32, xs[3] as f32])
            }
            other => Err(format!(
                "`{name}` must be a rectangle [x0, y0, x1, y1], not {other}"
            )),
        }
    }
}

/// The resolved type of a setting: `set` ones always have a value, `opt`
/// ones may have none (their meaning says what none means).
macro_rules! resolved {
    (set, $t:ty) => { $t };
    (opt, $t:ty) => { Option<$t> };
}

macro_rules! default_of {
    (set, $e:expr) => {
        $e
    };
    (opt, $e:expr) => {
        $e
    };
}

macro_rules! apply_one {
    (set, $slot:expr, $v:expr) => {
        if let Some(v) = $v {
            $slot = v.clone();
        }
    };
    (opt, $slot:expr, $v:expr) => {
        if $v.is_some() {
            $slot.clone_from($v);
        }
    };
}

macro_rules! described {
    (set, $v:expr) => {
        Some($v.clone())
    };
    (opt, $v:expr) => {
        $v.clone()
    };
}

/// Whether a setting of this group is the tracer's (`trace`) or only a
/// rendered image's (`image`).
macro_rules! group_traces {
    (trace) => {
        true
    };
    (image) => {
        false
    };
}

/// One setting: its name (the scene key and Python keyword), what it holds,
/// and whether tracing rays (Python's `trace`) takes it or only rendering.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Setting {
    /// The scene-file key and Python keyword.
    pub name: &'static str,
    /// What it holds.
    pub kind: Kind,
    /// Whether the tracer takes it (else only images do).
    pub traces: bool,
}

/// The error of an unknown setting `name`, listing the known ones (those
/// of the tracer only with `trace_only`).
#[must_use]
pub fn unknown(name: &str, trace_only: bool) -> String {
    let names: Vec<&str> = SETTINGS
        .iter()
        .filter(|s| s.traces || !trace_only)
        .map(|s| s.name)
        .collect();
    format!(
        "unknown parameter `{name}`: expected one of {}",
        names.join(", ")
    )
}

macro_rules! settings {
    ($(
        $(#[doc = $doc:literal])+
        $name:ident: $group:ident $how:ident $ty:ty = $default:expr;
    )*) => {
        /// Render settings as a scene file, the command line or Python give
        /// them: each one optional (absent: the default). The fields are those
        /// of [`RenderSettings`], which says what each means.
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        #[serde(
            remote = "Self",
            deny_unknown_fields,
            expecting = "render settings: a table/object such as `{ width = 640, method = \"segment\" }`"
        )]
        pub struct RenderDesc {
            $(
                $(#[doc = $doc])+
                #[serde(default, skip_serializing_if = "Option::is_none")]
                pub $name: Option<$ty>,
            )*
        }

        /// Render settings with every default filled in: the tracer's and
        /// the shader's own ([`sdfray_trace::Settings`],
        /// [`sdfray_render::Shading`], [`sdfray_render::RenderOptions`]), so
        /// that scene files, the command line, Python and Rust agree on every
        /// setting not given.
        #[derive(Debug, Clone, PartialEq)]
        pub struct RenderSettings {
            $(
                $(#[doc = $doc])+
                pub $name: resolved!($how, $ty),
            )*
        }

        impl Default for RenderSettings {
            fn default() -> RenderSettings {
                RenderSettings {
                    $($name: default_of!($how, $default),)*
                }
            }
        }

        /// Every setting, in the order of the README's table.
        pub const SETTINGS: &[Setting] = &[
            $(Setting {
                name: stringify!($name),
                kind: <$ty as SettingType>::KIND,
                traces: group_traces!($group),
            },)*
        ];

        impl RenderSettings {
            /// Overwrites every setting that `desc` sets, leaving the others.
            pub fn apply(&mut self, desc: &RenderDesc) {
                $(apply_one!($how, self.$name, &desc.$name);)*
            }

            /// The settings as a description that sets every one that has a
            /// value.
            #[must_use]
            pub fn to_desc(&self) -> RenderDesc {
                RenderDesc {
                    $($name: described!($how, self.$name),)*
                }
            }
        }

        impl RenderDesc {
            /// Sets the setting `name` from `value`, or says why not (an
            /// unknown name lists the known ones; a value of the wrong type
            /// names the setting).
            pub fn set(&mut self, name: &str, value: &Value) -> Result<(), String> {
                match name {
                    $(stringify!($name) => {
                        self.$name = Some(<$ty as SettingType>::from_value(name, value)?);
                    })*
                    other => {
                        return Err(unknown(other, false));
                    }
                }
                Ok(())
            }

            /// Whether nothing is set (so the `render` section can be left out).
            #[must_use]
            pub fn is_default(&self) -> bool {
                *self == RenderDesc::default()
            }
        }
    };
}

settings! {
    /// Tracer name; default `"auto-relaxed"`, or `"segment"` when the
    /// shape has no known Lipschitz bound and none is given
    /// ([`sdfray_trace::Method::default_for`]).
    method: trace set String = Settings::default().method.name().into();
    /// Absolute hit tolerance ε; default `1e-4`.
    eps: trace set f32 = Settings::default().eps;
    /// Use the pixel-cone ε (grows with distance) instead of `eps`; default false.
    pixel_eps: trace set bool = Settings::default().pixel_eps;
    /// Most tracer iterations per ray; default 256.
    max_steps: trace set u32 = Settings::default().max_steps;
    /// Smallest ray parameter; default 0.
    t_min: trace set f32 = Settings::default().t_min;
    /// Largest ray parameter; default 100 (rays are also clipped to the
    /// shape's bounds).
    t_max: trace set f32 = Settings::default().t_max;
    /// Lipschitz divisor used instead of the shape's own bound; default none
    /// (the shape's; 1 where it has none).
    lipschitz: trace opt f32 = Settings::default().lipschitz;
    /// Over-relaxation ω of `relaxed`; default none (1.6).
    omega: trace opt f32 = None;
    /// `relaxed` keeps ω after a failed overlap test; default none (no).
    keep_omega: trace opt bool = None;
    /// `relaxed` returns its best candidate on rays that exhaust their
    /// steps; default none (no).
    force_hit: trace opt bool = None;
    /// β of `accelerated` and `auto-relaxed` (where each ray starts; 0.88);
    /// default none (the method's own).
    beta: trace opt f32 = None;
    /// Segment growth factor κ of `segment`; default none (1.5).
    kappa: trace opt f32 = None;
    /// Minimum step of `segment`; default none (1e-3).
    min_step: trace opt f32 = None;
    /// Step of `march-bisect`; default none (the ray's range / (step cap − 2)).
    march_step: trace opt f32 = None;
    /// Bracket refiner (`"bisection"`, `"illinois"`, `"itp"`, `"newton"`,
    /// `"fixed-point"`); default none (crossings are refined all the same).
    refine: trace opt String = None;
    /// Rays per packet; default 256.
    packet: trace set u32 = Settings::default().packet as u32;
    /// Image width in pixels; default 512.
    width: image set u32 = RenderOptions::default().width;
    /// Image height in pixels; default 512.
    height: image set u32 = RenderOptions::default().height;
    /// Normal estimator (`"dual"`, `"central"`, `"forward"`, `"tetra"`);
    /// default `"dual"`.
    normals: image set String = RenderOptions::default().normals.name().into();
    /// Spatial pruning of camera images (interval bounds over a tile
    /// hierarchy); default true (off with the cone pre-pass).
    prune: image set bool = !Settings::default().prune.is_empty();
    /// Tile sizes of the pruning hierarchy, coarsest first; default `[64, 16, 8]`.
    prune_tiles: image set Vec<u32> = sdfray_trace::DEFAULT_PRUNE_TILES.to_vec();
    /// Side of the cone pre-pass tiles in pixels; default none (no pre-pass).
    cone_tile: image opt u32 = RenderOptions::default().cone_tile;
    /// Samples per pixel (anti-aliasing: an n × n grid, 1, 4, 9, …, 64); default 1.
    spp: image set u32 = RenderOptions::default().spp;
    /// Soft shadows; default true.
    shadows: image set bool = Shading::default().shadows;
    /// Ambient occlusion; default false.
    ao: image set bool = Shading::default().ambient_occlusion;
    /// Linear RGB colour of rays that miss; default none: the sky gradient.
    background: image opt [f32; 3] = None;
    /// The world's up axis, `"x"`, `"y"`, `"z"`, `"-x"`, `"-y"` or `"-z"`:
    /// the sky gradient, the ambient term and the default key light follow
    /// it, and a scene's camera takes it as its default `up` (`"z"` for
    /// fogleman/sdf's z-up models); default none: y up, the sky following
    /// the camera's up vector.
    up: image opt String = None;
    /// What to draw: `"3d"` traces rays from the camera; `"2d"` draws a 2D
    /// shape's field over the xy plane as a signed-distance colour map;
    /// `"auto"` is `"2d"` for 2D shapes and `"3d"` for others. Default none:
    /// `"auto"` on the command line, `"3d"` in Python's `render`.
    view: image opt String = None;
    /// The part of the xy plane a 2D image shows, `[x0, y0, x1, y1]`
    /// (widened about its centre to the image's aspect); default none: the
    /// shape's 2D box grown by 10 % of its larger side.
    bounds_2d: image opt [f32; 4] = None;
    /// The colours of a 2D image: `"signed"` (warm outside, cool inside,
    /// darker towards the boundary), `"viridis"` or `"turbo"` (the field
    /// from −m to m, m its largest magnitude in the image, through the
    /// map); band lines and the white zero contour over either. Default
    /// none: `"signed"`.
    colormap_2d: image opt String = None;
    /// Strength of the sky light; default 0.35.
    ambient: image set f32 = Shading::default().ambient;
    /// Strength of the highlight; default 0.25.
    specular: image set f32 = Shading::default().specular;
}

/// Methods a method-specific setting belongs to.
fn owners(name: &str) -> Option<&'static [Method]> {
    Some(match name {
        "omega" | "keep_omega" | "force_hit" => &[Method::Relaxed],
        "beta" => &[Method::Accelerated, Method::AutoRelaxed],
        "kappa" | "min_step" => &[Method::Segment],
        "march_step" => &[Method::MarchBisect],
        _ => return None,
    })
}

impl RenderSettings {
    /// The defaults for a shape whose global Lipschitz bound is
    /// `own_lipschitz`: the method is one that is conservative for it.
    #[must_use]
    pub fn for_shape(own_lipschitz: f32) -> RenderSettings {
        RenderSettings {
            method: Method::default_for(own_lipschitz, None).name().into(),
            ..RenderSettings::default()
        }
    }

    /// Resolves `desc` over these settings. When `desc` names no method but
    /// sets a Lipschitz divisor, the method follows the divisor's rule
    /// ([`Method::default_for`]) unless `method_given` says a method was
    /// chosen before.
    pub fn apply_for_shape(&mut self, desc: &RenderDesc, own_lipschitz: f32, method_given: bool) {
        self.apply(desc);
        if desc.method.is_none() && !method_given {
            self.method = Method::default_for(own_lipschitz, self.lipschitz)
                .name()
                .into();
        }
    }

    /// These settings with the tracer `method`, leaving out the settings of
    /// other methods (a benchmark of every method over one scene).
    #[must_use]
    pub fn with_method(&self, method: Method) -> RenderSettings {
        let mut s = self.clone();
        s.method = method.name().into();
        let mine = |name: &str| owners(name).is_some_and(|m| m.contains(&method));
        if !mine("omega") {
            (s.omega, s.keep_omega, s.force_hit) = (None, None, None);
        }
        if !mine("beta") {
            s.beta = None;
        }
        if !mine("kappa") {
            (s.kappa, s.min_step) = (None, None);
        }
        if !mine("march_step") {
            s.march_step = None;
        }
        s
    }

    /// The tracer settings. Unknown names, settings of another method and
    /// values out of range are refused, naming the setting.
    pub fn trace_settings(&self) -> Result<Settings, String> {
        let method = Method::from_name(&self.method).map_err(|e| e.to_string())?;
        let given = [
            ("omega", self.omega.is_some()),
            ("keep_omega", self.keep_omega.is_some()),
            ("force_hit", self.force_hit.is_some()),
            ("beta", self.beta.is_some()),
            ("kappa", self.kappa.is_some()),
            ("min_step", self.min_step.is_some()),
            ("march_step", self.march_step.is_some()),
        ];
        for (name, set) in given {
            let methods = owners(name).expect("a method's setting");
            if set && !methods.contains(&method) {
                let names: Vec<&str> = methods.iter().map(|m| m.name()).collect();
                return Err(format!(
                    "`{name}` is a parameter of method {}, not of `{}`",
                    names.join(" and "),
                    method.name()
                ));
            }
        }
        let d = Settings::default();
        let s = Settings {
            method,
            eps: self.eps,
            pixel_eps: self.pixel_eps,
            max_steps: self.max_steps,
            t_min: self.t_min,
            t_max: self.t_max,
            omega: self.omega.unwrap_or(d.omega),
            keep_omega: self.keep_omega.unwrap_or(d.keep_omega),
            force_hit: self.force_hit.unwrap_or(d.force_hit),
            beta_accelerated: match (method, self.beta) {
                (Method::Accelerated, Some(b)) => b,
                _ => d.beta_accelerated,
            },
            beta_auto: match (method, self.beta) {
                (Method::AutoRelaxed, Some(b)) => b,
                _ => d.beta_auto,
            },
            kappa: self.kappa.unwrap_or(d.kappa),
            min_step: self.min_step.unwrap_or(d.min_step),
            march_step: self.march_step.unwrap_or(d.march_step),
            refine: self
                .refine
                .as_deref()
                .map(Refiner::from_name)
                .transpose()
                .map_err(|e| e.to_string())?,
            lipschitz: self.lipschitz,
            packet: self.packet as usize,
            prune: if self.prune {
                sdfray_trace::validate_tiles(&self.prune_tiles).map_err(|e| e.to_string())?;
                self.prune_tiles.clone()
            } else {
                Vec::new()
            },
            ..d
        };
        s.validate().map_err(|e| e.to_string())?;
        Ok(s)
    }

    /// The `up` setting as an axis (`None` when not set), or why the name is
    /// not one.
    pub fn up_axis(&self) -> Result<Option<UpAxis>, String> {
        self.up
            .as_deref()
            .map(|name| {
                UpAxis::from_name(name).ok_or_else(|| {
                    format!(
                        "`up` = {name:?} is not an axis: expected \"x\", \"y\", \"z\", \"-x\", \"-y\" or \"-z\""
                    )
                })
            })
            .transpose()
    }

    /// The renderer's options (with the default lights: callers set the
    /// scene's), every setting checked.
    pub fn options(&self) -> Result<RenderOptions, String> {
        self.view_name()?;
        self.planar_colors()?;
        sdfray_render::check_size(self.width, self.height).map_err(|e| e.to_string())?;
        sdfray_render::check_spp(self.width, self.height, self.spp).map_err(|e| e.to_string())?;
        let mut options = RenderOptions::new(self.width, self.height);
        options.settings = self.trace_settings()?;
        options.cone_tile = self.cone_tile;
        options.spp = self.spp;
        options.normals = NormalMethod::from_name(&self.normals).map_err(|e| e.to_string())?;
        let shading = &mut options.shading;
        shading.shadows = self.shadows;
        shading.ambient_occlusion = self.ao;
        shading.ambient = self.ambient;
        shading.specular = self.specular;
        if let Some(bg) = self.background {
            shading.background = Background::Solid(glam::Vec3::from(bg));
        }
        if let Some(up) = self.up_axis()? {
            shading.up = Some(up);
            shading.lights = vec![sdfray_render::Light::key_for(up)];
        }
        shading.validate().map_err(|e| e.to_string())?;
        Ok(options)
    }
}

/// What a render draws (the `view` setting).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// A 2D image for 2D shapes, a 3D one for others.
    Auto,
    /// A 2D shape's field over the xy plane.
    TwoD,
    /// Rays traced from the camera.
    ThreeD,
}

impl View {
    /// The view of a name (`"auto"`, `"2d"`, `"3d"`).
    pub fn from_name(name: &str) -> Result<View, String> {
        match name {
            "auto" => Ok(View::Auto),
            "2d" => Ok(View::TwoD),
            "3d" => Ok(View::ThreeD),
            other => Err(format!(
                "`view` = {other:?} is not a view: expected \"auto\", \"2d\" or \"3d\""
            )),
        }
    }

    /// Whether a shape (2D when `planar`) is drawn in 2D.
    #[must_use]
    pub fn is_2d(self, planar: bool) -> bool {
        match self {
            View::Auto => planar,
            View::TwoD => true,
            View::ThreeD => false,
        }
    }
}

impl RenderSettings {
    /// The `colormap_2d` setting (`"signed"` when not set), or why the name
    /// is none.
    pub fn planar_colors(&self) -> Result<sdfray_render::PlanarColors, String> {
        self.colormap_2d.as_deref().map_or(
            Ok(sdfray_render::PlanarColors::Signed),
            sdfray_render::PlanarColors::from_name,
        )
    }

    /// The `view` setting (`None` when not set), or why the name is none.
    pub fn view_name(&self) -> Result<Option<View>, String> {
        self.view.as_deref().map(View::from_name).transpose()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_and_2d_bounds_are_settings() {
        let mut d = RenderDesc::default();
        d.set("view", &Value::Text("2d".into())).unwrap();
        d.set("bounds_2d", &Value::Numbers(vec![-1.0, -2.0, 3.0, 4.0]))
            .unwrap();
        let mut s = RenderSettings::default();
        s.apply(&d);
        assert_eq!(s.view_name().unwrap(), Some(View::TwoD));
        assert_eq!(s.bounds_2d, Some([-1.0, -2.0, 3.0, 4.0]));
        assert!(View::Auto.is_2d(true) && !View::Auto.is_2d(false));
        let err = d
            .set("bounds_2d", &Value::Numbers(vec![1.0, 2.0]))
            .unwrap_err();
        assert!(err.contains("[x0, y0, x1, y1]"), "{err}");
        s.view = Some("flat".into());
        let err = s.options().unwrap_err();
        assert!(err.contains("`view` = \"flat\" is not a view"), "{err}");
        s.view = None;
        d.set("colormap_2d", &Value::Text("turbo".into())).unwrap();
        s.apply(&d);
        assert_eq!(
            s.planar_colors(),
            Ok(sdfray_render::PlanarColors::Map(
                sdfray_render::ColorMap::Turbo
            ))
        );
        s.colormap_2d = Some("jet".into());
        let err = s.options().unwrap_err();
        assert!(err.contains("`colormap_2d` = \"jet\""), "{err}");
    }

    #[test]
    fn every_setting_is_listed_once_and_described_by_its_serde_name() {
        let full = RenderSettings {
            lipschitz: Some(2.0),
            omega: Some(1.5),
            keep_omega: Some(true),
            force_hit: Some(true),
            beta: Some(0.5),
            kappa: Some(1.2),
            min_step: Some(1e-3),
            march_step: Some(0.1),
            refine: Some("itp".into()),
            cone_tile: Some(8),
            background: Some([1.0, 0.0, 0.0]),
            up: Some("z".into()),
            view: Some("2d".into()),
            bounds_2d: Some([-1.0, -1.0, 1.0, 1.0]),
            colormap_2d: Some("viridis".into()),
            ..RenderSettings::default()
        };
        let json = serde_json::to_value(full.to_desc()).unwrap();
        let keys: Vec<&str> = json
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        let mut names: Vec<&str> = SETTINGS.iter().map(|s| s.name).collect();
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        names.sort_unstable();
        assert_eq!(sorted, names);
        // Each setting set by name reads back.
        let mut desc = RenderDesc::default();
        for &Setting { name, kind, .. } in SETTINGS {
            let v = match kind {
                Kind::Count => Value::Number(4.0),
                Kind::Number => Value::Number(0.5),
                Kind::Flag => Value::Bool(true),
                Kind::Text => Value::Text("x".into()),
                Kind::Counts => Value::Numbers(vec![16.0, 4.0]),
                Kind::Rgb => Value::Numbers(vec![0.1, 0.2, 0.3]),
                Kind::Rect => Value::Numbers(vec![-1.0, -1.0, 1.0, 1.0]),
            };
            desc.set(name, &v).unwrap();
            // A value of another kind is refused by name.
            let wrong = if kind == Kind::Flag {
                Value::Number(1.0)
            } else {
                Value::Bool(true)
            };
            let err = RenderDesc::default().set(name, &wrong).unwrap_err();
            assert!(err.contains(name), "{err}");
        }
        assert!(desc.eps == Some(0.5) && desc.width == Some(4) && desc.ao == Some(true));
        let err = desc.set("omeag", &Value::Number(1.0)).unwrap_err();
        assert!(
            err.contains("unknown parameter `omeag`") && err.contains("omega"),
            "{err}"
        );
    }

    #[test]
    fn an_up_axis_turns_the_sky_and_the_key_light() {
        let mut s = RenderSettings {
            up: Some("z".into()),
            ..RenderSettings::default()
        };
        let o = s.options().unwrap();
        assert_eq!(o.shading.up, Some(UpAxis::Z));
        let key = sdfray_render::Light::key();
        let turned = sdfray_render::Light::key_for(UpAxis::Z);
        match (key.kind, turned.kind) {
            (
                sdfray_render::LightKind::Directional { direction: d },
                sdfray_render::LightKind::Directional { direction: t },
            ) => {
                // y up becomes z up: (x, y, z) → (x, −z, y).
                assert_eq!(t, glam::Vec3::new(d.x, -d.z, d.y));
                assert!(t.z < 0.0, "the light still shines down");
            }
            _ => panic!("the key light is directional"),
        }
        assert_eq!(o.shading.lights, vec![turned]);
        s.up = Some("up".into());
        let err = s.options().unwrap_err();
        assert!(err.contains("`up` = \"up\" is not an axis"), "{err}");
    }

    #[test]
    fn defaults_are_the_librarys() {
        let d = RenderSettings::default();
        let o = d.options().unwrap();
        let lib = RenderOptions::default();
        assert_eq!(o.settings, lib.settings);
        assert_eq!((o.width, o.height, o.spp), (lib.width, lib.height, lib.spp));
        assert_eq!(o.normals, lib.normals);
        assert_eq!(o.cone_tile, lib.cone_tile);
        assert_eq!(o.shading, lib.shading);
    }

    #[test]
    fn settings_of_another_method_are_refused() {
        let s = RenderSettings {
            method: "segment".into(),
            omega: Some(1.5),
            ..RenderSettings::default()
        };
        let err = s.trace_settings().unwrap_err();
        assert!(
            err.contains("`omega` is a parameter of method relaxed"),
            "{err}"
        );
    }
}
