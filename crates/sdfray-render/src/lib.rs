//! Images from sdfray's tracers: shaded pictures people want to look at, and
//! the per-pixel data (depth, normals, step counts) people want to measure.
//!
//! The pipeline is shape → [`Tape`](sdfray_tape::Tape) → tracer
//! ([`sdfray_trace::trace_image`]) → shading (this crate) → files:
//!
//! ```no_run
//! use glam::Vec3;
//! use sdfray_render::{RenderOptions, render};
//! use sdfray_shape::Shape;
//! use sdfray_trace::Camera;
//!
//! let shape = Shape::sphere(1.0)?.color(Vec3::new(0.8, 0.3, 0.2))?;
//! let camera = Camera { position: Vec3::new(0.0, 1.0, 4.0), ..Camera::default() };
//! let image = render(&shape, &camera, &RenderOptions::new(320, 240))?;
//! image.write_png("sphere.png")?;
//! image.write_depth("depth.npy")?;               // or .exr
//! image.write_steps_map("evals.png", sdfray_render::Quantity::Evals, Default::default())?;
//! println!("{:.1} evaluations per ray", image.stats.evals.mean);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! - [`render`] traces every pixel, then shades the hits: Lambert diffuse from
//!   each [`Light`], a hemispherical ambient term, a small Blinn–Phong
//!   highlight, optional soft shadows and ambient occlusion (both by sampling
//!   the field, after Quilez), per-shape colours ([`materials`]), and a sky
//!   gradient (or a flat colour) where rays miss.
//! - [`Rendered`] holds the per-pixel arrays (row-major, pixel (0, 0) top-left)
//!   and [`Stats`]; its `write_*` methods write PNG, EXR, NPY and JSON files,
//!   each atomically ([`output`]).
//! - [`canvas`] composes 8-bit images: normal maps, heatmaps with a perceptual
//!   [`ColorMap`] and a labelled colour bar (drawn with the built-in [`font`]),
//!   and mosaics.
//!
//! The image is the same, bit for bit, whatever the number of threads: every
//! pixel is computed from its own ray by the same sequence of operations.
//! Image sizes are checked before anything is allocated ([`check_size`]).

pub mod canvas;
pub mod colormap;
pub mod font;
pub mod materials;
pub mod output;
pub mod planar;
mod render;
mod shade;
mod stats;

pub use canvas::Canvas;
pub use colormap::ColorMap;
pub use materials::{ColorParts, MAX_COLOR_PARTS};
pub use planar::{render_planar, PlanarColors, PlanarImage, PlanarView};
pub use render::{render, render_with_progress, render_with_tracer, ExternalTrace, ImageTracer};
pub use stats::{Counter, PruneReport, SettingsUsed, Stats};

use glam::Vec3;
use rayon::prelude::*;
use sdfray_trace::{NormalMethod, Settings};
use std::path::PathBuf;

/// Largest width or height accepted, in pixels.
pub const MAX_DIMENSION: u32 = 16_384;
/// Largest number of pixels accepted (64 Mi = 67,108,864).
pub const MAX_PIXELS: u64 = 64 << 20;

/// Checks an image size against [`MAX_DIMENSION`] and [`MAX_PIXELS`].
pub fn check_size(width: u32, height: u32) -> Result<(), RenderError> {
    let reason = if width == 0 || height == 0 {
        "width and height must be at least 1 pixel"
    } else if width > MAX_DIMENSION || height > MAX_DIMENSION {
        "width and height must be at most 16384 pixels"
    } else if width as u64 * height as u64 > MAX_PIXELS {
        "the image must have at most 64 Mi pixels (67,108,864)"
    } else {
        return Ok(());
    };
    Err(RenderError::InvalidSize {
        width,
        height,
        reason,
    })
}

/// Everything [`render`] can fail with.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The image size is out of range (checked before any allocation).
    #[error("invalid image size {width}x{height}: {reason}")]
    InvalidSize {
        width: u32,
        height: u32,
        reason: &'static str,
    },
    /// A shading option is out of range.
    #[error("invalid render option: {0}")]
    InvalidOption(String),
    /// A tracer setting is out of range, or tracing failed.
    #[error(transparent)]
    Trace(#[from] sdfray_trace::TraceError),
    /// The camera is unusable.
    #[error(transparent)]
    Camera(#[from] sdfray_trace::CameraError),
    /// The shape (or one of its coloured parts) could not be compiled.
    #[error("cannot compile the shape: {0}")]
    Shape(#[from] sdfray_shape::ShapeError),
    /// A file could not be written.
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    /// A tracer outside this crate (the GPU's) failed or refused the work.
    #[error("{0}")]
    Device(String),
    /// The file name does not say which format to write.
    #[error("{}: unknown file type: expected {expected}", path.display())]
    UnknownFormat {
        path: PathBuf,
        expected: &'static str,
    },
}

/// Which per-ray count a heatmap shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Quantity {
    /// Tracer iterations.
    Iterations,
    /// Field evaluations, wasted ones included (the default).
    #[default]
    Evals,
    /// Interval / local-bound evaluations (segment tracing).
    BoundEvals,
    /// Instructions of the tape the ray ended with (spatial pruning's map).
    TapeLength,
}

impl Quantity {
    /// Every quantity.
    pub const ALL: [Quantity; 4] = [
        Quantity::Iterations,
        Quantity::Evals,
        Quantity::BoundEvals,
        Quantity::TapeLength,
    ];

    /// The name shown on colour bars and accepted on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Iterations => "iterations",
            Quantity::Evals => "evals",
            Quantity::BoundEvals => "bound-evals",
            Quantity::TapeLength => "tape-length",
        }
    }

    /// Parses a name.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Quantity> {
        Quantity::ALL.into_iter().find(|q| q.name() == name)
    }
}

/// Where a light is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// At infinity; `direction` is the way the light travels (from the light
    /// into the scene), need not be unit.
    Directional { direction: Vec3 },
    /// At a point; no fall-off with distance.
    Point { position: Vec3 },
}

/// A light: where, what colour (linear RGB), how strong.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub color: Vec3,
    pub intensity: f32,
}

impl Light {
    /// A white directional key light from the upper right, behind the viewer
    /// of the default camera.
    #[must_use]
    pub fn key() -> Light {
        Light {
            kind: LightKind::Directional {
                direction: Vec3::new(-1.0, -2.0, -1.0),
            },
            color: Vec3::ONE,
            intensity: 1.0,
        }
    }

    /// The [`Light::key`] of a world whose up axis is `up`: the key light
    /// turned by [`UpAxis::world_from_y_up`], so that it still shines from
    /// above. `UpAxis::Y` gives `key()` itself.
    #[must_use]
    pub fn key_for(up: UpAxis) -> Light {
        let mut light = Light::key();
        if let LightKind::Directional { direction } = &mut light.kind {
            *direction = up.world_from_y_up(*direction);
        }
        light
    }
}

/// A world's up axis, one of the six signed coordinate axes: sdfray's own
/// convention is `Y`; fogleman/sdf's models (and most CAD) are `Z`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpAxis {
    X,
    #[default]
    Y,
    Z,
    NegX,
    NegY,
    NegZ,
}

impl UpAxis {
    /// Every axis with its name (`"x"`, `"-x"`, ...).
    pub const ALL: [(UpAxis, &'static str); 6] = [
        (UpAxis::X, "x"),
        (UpAxis::Y, "y"),
        (UpAxis::Z, "z"),
        (UpAxis::NegX, "-x"),
        (UpAxis::NegY, "-y"),
        (UpAxis::NegZ, "-z"),
    ];

    /// Parses `x`, `y`, `z`, `-x`, `-y`, `-z` (also `+z`, any case).
    #[must_use]
    pub fn from_name(name: &str) -> Option<UpAxis> {
        let name = name.trim().to_ascii_lowercase();
        let name = name.strip_prefix('+').unwrap_or(&name);
        UpAxis::ALL
            .into_iter()
            .find(|(_, n)| *n == name)
            .map(|(a, _)| a)
    }

    /// The axis's name.
    #[must_use]
    pub fn name(self) -> &'static str {
        UpAxis::ALL
            .into_iter()
            .find(|(a, _)| *a == self)
            .map_or("y", |(_, n)| n)
    }

    /// The unit vector along the axis.
    #[must_use]
    pub fn vector(self) -> Vec3 {
        self.world_from_y_up(Vec3::Y)
    }

    /// Turns a vector of a y-up world into this world: a quarter or half turn
    /// (a signed permutation of the coordinates, so exact in floating point)
    /// taking +y to this axis: about x for `Z` (y → z, z → −y) and `NegZ`,
    /// about z for `X` (y → x, x → −y) and `NegX`, a half turn about x for
    /// `NegY`.
    #[must_use]
    pub fn world_from_y_up(self, v: Vec3) -> Vec3 {
        match self {
            UpAxis::Y => v,
            UpAxis::Z => Vec3::new(v.x, -v.z, v.y),
            UpAxis::NegZ => Vec3::new(v.x, v.z, -v.y),
            UpAxis::X => Vec3::new(v.y, -v.x, v.z),
            UpAxis::NegX => Vec3::new(-v.y, v.x, v.z),
            UpAxis::NegY => Vec3::new(v.x, -v.y, -v.z),
        }
    }
}

/// What rays that miss show.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Background {
    /// A gradient by the ray's angle to the camera's up vector: `ground`
    /// below the horizon, `horizon` at it, `zenith` straight up (linear RGB).
    Sky {
        zenith: Vec3,
        horizon: Vec3,
        ground: Vec3,
    },
    /// One flat colour (linear RGB).
    Solid(Vec3),
}

impl Default for Background {
    fn default() -> Self {
        Background::Sky {
            zenith: Vec3::new(0.16, 0.30, 0.62),
            horizon: Vec3::new(0.72, 0.79, 0.88),
            ground: Vec3::new(0.32, 0.32, 0.34),
        }
    }
}

/// How hits are lit and coloured.
#[derive(Debug, Clone, PartialEq)]
pub struct Shading {
    /// Soft shadows towards every light (Quilez's `k·h/t` penumbra).
    pub shadows: bool,
    /// Ambient occlusion sampled along the normal (Quilez).
    pub ambient_occlusion: bool,
    pub background: Background,
    pub lights: Vec<Light>,
    /// The world's up axis, which the sky gradient and the hemispherical
    /// ambient term follow; `None`: the camera's up vector (so a rolled
    /// camera rolls the sky with it). The lights are as given: use
    /// [`Light::key_for`] for a key light that follows the axis too.
    pub up: Option<UpAxis>,
    /// Strength of the hemispherical sky light.
    pub ambient: f32,
    /// Colour of parts no `Color` node covers (linear RGB): a light grey.
    pub default_color: Vec3,
    /// Penumbra sharpness `k` (larger is harder).
    pub shadow_softness: f32,
    /// Most field samples per shadow ray.
    pub shadow_steps: u32,
    /// Farthest ambient-occlusion sample; `None`: 4 % of the camera's distance
    /// to its look-at point.
    pub ao_distance: Option<f32>,
    /// How near a coloured part must be to paint a hit; `None`: 5 % of the
    /// camera's distance to its look-at point (see [`materials`]).
    pub color_reach: Option<f32>,
    /// Strength of the highlight.
    pub specular: f32,
    /// Fade hits into the background between `max(t_max / 2, 4 × the
    /// camera's distance to its look-at point)` and `t_max`, so infinite
    /// planes meet the sky smoothly.
    pub horizon_fade: bool,
}

impl Default for Shading {
    fn default() -> Self {
        Shading {
            shadows: true,
            ambient_occlusion: false,
            background: Background::default(),
            lights: vec![Light::key()],
            up: None,
            ambient: 0.35,
            default_color: Vec3::splat(0.72),
            shadow_softness: 12.0,
            shadow_steps: 96,
            ao_distance: None,
            color_reach: None,
            specular: 0.25,
            horizon_fade: true,
        }
    }
}

impl Shading {
    /// Checks every option, naming the first bad one.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::InvalidOption(m));
        let colour_ok = |c: Vec3| c.is_finite() && c.min_element() >= 0.0;
        let bg_ok = match self.background {
            Background::Sky {
                zenith,
                horizon,
                ground,
            } => colour_ok(zenith) && colour_ok(horizon) && colour_ok(ground),
            Background::Solid(c) => colour_ok(c),
        };
        if !bg_ok {
            return bad("background colours must be finite and ≥ 0".into());
        }
        if !colour_ok(self.default_color) {
            return bad("the default colour must be finite and ≥ 0".into());
        }
        for (i, l) in self.lights.iter().enumerate() {
            let place_ok = match l.kind {
                LightKind::Directional { direction } => {
                    direction.is_finite() && direction.length_squared() > 0.0
                }
                LightKind::Point { position } => position.is_finite(),
            };
            if !(place_ok && colour_ok(l.color) && l.intensity.is_finite() && l.intensity >= 0.0) {
                return bad(format!(
                    "light {i}: needs a finite non-zero direction or a finite position, and a colour and intensity ≥ 0"
                ));
            }
        }
        let nonneg = |v: f32| v.is_finite() && v >= 0.0;
        if !nonneg(self.ambient) || !nonneg(self.specular) {
            return bad("ambient and specular strengths must be finite and ≥ 0".into());
        }
        if !(self.shadow_softness.is_finite() && self.shadow_softness > 0.0) {
            return bad("shadow softness must be finite and > 0".into());
        }
        if self.shadow_steps == 0 || self.shadow_steps > 1 << 16 {
            return bad("shadow steps must be in 1..=65536".into());
        }
        for (name, v) in [
            ("ao distance", self.ao_distance),
            ("colour reach", self.color_reach),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return bad(format!("{name} must be finite and > 0"));
                }
            }
        }
        Ok(())
    }
}

/// Everything [`render`] needs besides the shape and camera.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    /// Tracer, tolerances and method parameters.
    pub settings: Settings,
    /// Side of the cone pre-pass tiles in pixels; `None`: no pre-pass.
    pub cone_tile: Option<u32>,
    pub normals: NormalMethod,
    pub shading: Shading,
    /// Samples per pixel: 1, or the square `n²` of an `n × n` grid of
    /// sub-pixel centres (at most [`MAX_SPP`]); see [`check_spp`].
    pub spp: u32,
    /// Render only these pixels of the `width × height` image (`None`: all
    /// of them); the result is `window.width × window.height`.
    pub window: Option<Window>,
}

/// Largest number of samples per pixel accepted (an 8 × 8 grid).
pub const MAX_SPP: u32 = 64;

/// The side `n` of the `n × n` sample grid of `spp` samples per pixel, or
/// why `spp` is refused: it must be a square (1, 4, 9, …, 64), and the
/// image's samples must number at most [`MAX_PIXELS`].
pub fn check_spp(width: u32, height: u32, spp: u32) -> Result<u32, RenderError> {
    let side = (1..=8u32).find(|n| n * n == spp).ok_or_else(|| {
        RenderError::InvalidOption(format!(
            "spp (samples per pixel) must be a square from 1 to {MAX_SPP} \
             (1, 4, 9, 16, 25, 36, 49 or 64: an n × n grid in each pixel), not {spp}"
        ))
    })?;
    let samples = u64::from(width) * u64::from(height) * u64::from(spp);
    if samples > MAX_PIXELS {
        return Err(RenderError::InvalidOption(format!(
            "{width}x{height} at {spp} samples per pixel is {samples} samples; \
             at most 64 Mi (67,108,864) are traced at once"
        )));
    }
    Ok(side)
}

/// A rectangle of an image's pixels, `width × height` from the top-left
/// pixel `(x, y)`: a tile of a larger render.
///
/// A window renders the very pixels, bit for bit, that the whole image has
/// there when its edges fall on the edges of the tiles the tracer works in:
/// its `x` and `y` must be multiples of the coarsest spatial-pruning tile
/// (`settings.prune[0]`, 64 pixels by default) or of the cone pre-pass tile,
/// and its width and height too unless it reaches the image's right or
/// bottom edge. [`render`] refuses other windows, so that a tiled render is
/// never silently different from the whole one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl Window {
    /// Checks that the window lies inside a `width × height` image and is
    /// aligned to tiles of `tile` pixels (`None`: no tiles to align to).
    ///
    /// # Errors
    /// [`RenderError::InvalidOption`], saying which edge is wrong.
    pub fn check(&self, width: u32, height: u32, tile: Option<u32>) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::InvalidOption(m));
        let (x1, y1) = (
            u64::from(self.x) + u64::from(self.width),
            u64::from(self.y) + u64::from(self.height),
        );
        if self.width == 0 || self.height == 0 || x1 > u64::from(width) || y1 > u64::from(height) {
            return bad(format!(
                "window {}x{} at ({}, {}) must be at least 1x1 and lie inside the {width}x{height} image",
                self.width, self.height, self.x, self.y
            ));
        }
        if let Some(tile) = tile {
            let aligned = |start: u32, size: u32, end: u64, full: u32| {
                start.is_multiple_of(tile) && (size.is_multiple_of(tile) || end == u64::from(full))
            };
            if !(aligned(self.x, self.width, x1, width) && aligned(self.y, self.height, y1, height))
            {
                return bad(format!(
                    "window {}x{} at ({}, {}) is not aligned to the tracer's {tile}-pixel tiles: \
                     its corner and size must be multiples of {tile} (the size may instead reach \
                     the image's edge), or its pixels would differ from the whole image's",
                    self.width, self.height, self.x, self.y
                ));
            }
        }
        Ok(())
    }
}

/// Default image size, pixels a side.
pub const DEFAULT_SIZE: u32 = 512;

impl Default for RenderOptions {
    /// Every default: a [`DEFAULT_SIZE`]² image, the tracer's and the
    /// shader's defaults. Scene files, the command line and Python take
    /// theirs from here.
    fn default() -> RenderOptions {
        RenderOptions::new(DEFAULT_SIZE, DEFAULT_SIZE)
    }
}

impl RenderOptions {
    /// The tiles that decide a pixel's result, in pixels a side: the cone
    /// pre-pass's, or else the coarsest spatial-pruning level's (`None`
    /// when neither is on). A [`Window`] must be aligned to them.
    #[must_use]
    pub fn tile(&self) -> Option<u32> {
        self.cone_tile.or(self.settings.prune.first().copied())
    }

    /// The defaults for a `width × height` image.
    #[must_use]
    pub fn new(width: u32, height: u32) -> RenderOptions {
        RenderOptions {
            width,
            height,
            settings: Settings::default(),
            cone_tile: None,
            normals: NormalMethod::Dual,
            shading: Shading::default(),
            spp: 1,
            window: None,
        }
    }
}

/// What a render produced: per-pixel arrays, row-major, `width × height`.
///
/// With several samples per pixel ([`RenderOptions::spp`]) each pixel
/// gathers its samples: the mean colour, the nearest hit's depth and
/// normal, the summed counts, and the fraction of samples that hit.
#[derive(Debug, Clone)]
pub struct Rendered {
    pub width: u32,
    pub height: u32,
    /// Ray parameter t of the hit (distance along the unit ray); `+inf` elsewhere.
    /// With several samples, the nearest of the pixel's hits.
    pub depth: Vec<f32>,
    /// Unit outward normal at the hit (the nearest one); zero elsewhere.
    pub normal: Vec<[f32; 3]>,
    /// Shaded colour, linear RGB in `[0, 1]`: the mean of the pixel's samples.
    pub rgb: Vec<[f32; 3]>,
    /// Tracer counts, summed over the pixel's samples.
    pub iterations: Vec<u32>,
    pub evals: Vec<u32>,
    pub bound_evals: Vec<u32>,
    /// [`sdfray_trace::Outcome`] as `u8`: 0 hit, 1 miss, 2 exhausted, 3 invalid.
    /// With several samples: hit if any sample hit, else invalid, exhausted
    /// or miss, the first of these that some sample had.
    pub outcome: Vec<u8>,
    /// The fraction of the pixel's samples that hit (0 or 1 with one sample):
    /// the pixel's coverage, an alpha channel.
    pub coverage: Vec<f32>,
    /// Instructions of the tape each ray ended with: a tape simplified for
    /// its tile with spatial pruning, the full tape without; 0 where no
    /// tape ran. With several samples, the longest.
    pub tape_len: Vec<u32>,
    pub stats: Stats,
}

impl Rendered {
    /// The per-pixel counts of a quantity.
    #[must_use]
    pub fn counts(&self, quantity: Quantity) -> &[u32] {
        match quantity {
            Quantity::Iterations => &self.iterations,
            Quantity::Evals => &self.evals,
            Quantity::BoundEvals => &self.bound_evals,
            Quantity::TapeLength => &self.tape_len,
        }
    }

    /// The shaded image in 8-bit sRGB.
    #[must_use]
    pub fn shaded(&self) -> Canvas {
        Canvas {
            width: self.width,
            height: self.height,
            pixels: self
                .rgb
                .par_iter()
                .map(|c| c.map(linear_to_srgb8))
                .collect(),
        }
    }

    /// The normal map: `(n + 1) / 2` per component, black where rays miss.
    #[must_use]
    pub fn normal_map(&self) -> Canvas {
        Canvas {
            width: self.width,
            height: self.height,
            pixels: self
                .normal
                .iter()
                .map(|n| {
                    if n.iter().all(|&c| c == 0.0) {
                        [0, 0, 0]
                    } else {
                        n.map(|c| ((c.clamp(-1.0, 1.0) + 1.0) * 0.5 * 255.0 + 0.5) as u8)
                    }
                })
                .collect(),
        }
    }

    /// The counts of `quantity` mapped linearly from `[min, max]` to `map`.
    #[must_use]
    pub fn heatmap(&self, quantity: Quantity, min: f64, max: f64, map: ColorMap) -> Canvas {
        let span = (max - min).max(1e-9);
        Canvas {
            width: self.width,
            height: self.height,
            pixels: self
                .counts(quantity)
                .iter()
                .map(|&v| map.eval_u8(((v as f64 - min) / span) as f32))
                .collect(),
        }
    }

    /// The heatmap of `quantity` over `[0, max]` with its colour bar (labelled
    /// with the quantity's name, 0 and the maximum) underneath.
    #[must_use]
    pub fn steps_map(&self, quantity: Quantity, map: ColorMap) -> Canvas {
        let max = self
            .counts(quantity)
            .iter()
            .copied()
            .max()
            .unwrap_or(0)
            .max(1) as f64;
        let heat = self.heatmap(quantity, 0.0, max, map);
        with_color_bar(&heat, quantity.name(), 0.0, max, map)
    }

    /// Writes the shaded image as PNG.
    pub fn write_png(&self, path: impl AsRef<std::path::Path>) -> Result<(), RenderError> {
        output::write_png(path.as_ref(), &self.shaded())
    }

    /// Writes the depth as EXR (one `Z` channel of f32) or NPY (`<f4`, shape
    /// `(H, W)`), chosen by the extension; `+inf` where rays miss.
    pub fn write_depth(&self, path: impl AsRef<std::path::Path>) -> Result<(), RenderError> {
        output::write_depth(path.as_ref(), self.width, self.height, &self.depth)
    }

    /// Writes the normal map as PNG.
    pub fn write_normal_map(&self, path: impl AsRef<std::path::Path>) -> Result<(), RenderError> {
        output::write_png(path.as_ref(), &self.normal_map())
    }

    /// Writes the heatmap of `quantity` with its colour bar as PNG.
    pub fn write_steps_map(
        &self,
        path: impl AsRef<std::path::Path>,
        quantity: Quantity,
        map: ColorMap,
    ) -> Result<(), RenderError> {
        output::write_png(path.as_ref(), &self.steps_map(quantity, map))
    }

    /// Writes [`Stats`] as pretty JSON.
    pub fn write_stats(&self, path: impl AsRef<std::path::Path>) -> Result<(), RenderError> {
        output::write_json(path.as_ref(), &self.stats)
    }
}

/// `image` with a colour bar for `[min, max]` underneath, as wide as the
/// image (but wide enough for its labels).
#[must_use]
pub fn with_color_bar(image: &Canvas, name: &str, min: f64, max: f64, map: ColorMap) -> Canvas {
    let scale = canvas::label_scale(image.width);
    let label_room = font::text_width(
        &format!(
            "{} {} {}",
            canvas::format_count(min),
            name,
            canvas::format_count(max)
        ),
        scale,
    ) + 16 * scale;
    let width = image.width.max(label_room);
    let bar = canvas::color_bar(width, name, min, max, map, scale);
    let mut out = Canvas::new(width, image.height + bar.height, canvas::PANEL);
    out.blit(image, (width - image.width) / 2, 0);
    out.blit(&bar, 0, image.height);
    out
}

/// Linear `[0, 1]` to 8-bit sRGB (the IEC 61966-2-1 transfer function).
///
/// The value is that of [`linear_to_srgb8_formula`] bit for bit, found in a
/// table of the 255 inputs where the formula's output steps up (each found
/// by bisection over the `f32` values with the formula itself), so no
/// power is computed per pixel. (Checked against the formula on every `f32`
/// of `[0, 1]`; the tests check the steps and a dense sweep.)
#[must_use]
pub fn linear_to_srgb8(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    let table = srgb_table();
    // The bucket of `c` gives the output at its low end; the next steps, if
    // any lie inside the bucket, are passed one by one (at most a few).
    let bucket = ((c * SRGB_BUCKETS as f32) as usize).min(SRGB_BUCKETS - 1);
    let mut k = table.bucket_start[bucket] as usize;
    while k < 255 && c >= table.steps[k] {
        k += 1;
    }
    k as u8
}

/// The IEC 61966-2-1 transfer function computed directly (one `powf`), to
/// 8 bits: the definition [`linear_to_srgb8`] follows.
#[must_use]
pub fn linear_to_srgb8_formula(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

const SRGB_BUCKETS: usize = 4096;

struct SrgbTable {
    /// `steps[k]`: the smallest input whose output is `k + 1`.
    steps: [f32; 255],
    /// The output at the low end of each of `SRGB_BUCKETS` equal buckets of `[0, 1]`.
    bucket_start: [u8; SRGB_BUCKETS],
}

fn srgb_table() -> &'static SrgbTable {
    static TABLE: std::sync::OnceLock<SrgbTable> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut steps = [0.0f32; 255];
        for (k, step) in steps.iter_mut().enumerate() {
            // The formula is monotone in its input: bisect over the bit
            // patterns of [0, 1] (ordered as the values are) for the first
            // input reaching k + 1.
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if usize::from(linear_to_srgb8_formula(f32::from_bits(mid))) > k {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *step = f32::from_bits(lo);
        }
        let mut bucket_start = [0u8; SRGB_BUCKETS];
        for (b, start) in bucket_start.iter_mut().enumerate() {
            let c = b as f32 / SRGB_BUCKETS as f32;
            *start = steps.iter().take_while(|&&s| s <= c).count() as u8;
        }
        SrgbTable {
            steps,
            bucket_start,
        }
    })
}

/// Reports the stages of a long render (implemented by the command line's
/// progress bar). Called from worker threads.
pub trait Progress: Sync {
    /// A stage begins with `total` units of work.
    fn stage(&self, _name: &'static str, _total: u64) {}
    /// `amount` units of the current stage are done.
    fn advance(&self, _amount: u64) {}
    /// Whether to stop: asked between groups of rays and chunks of pixels; a
    /// render that stops returns [`sdfray_trace::TraceError::Cancelled`].
    fn stop(&self) -> bool {
        false
    }
}

/// Reports nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_checked() {
        assert!(check_size(1, 1).is_ok());
        assert!(check_size(16384, 4096).is_ok());
        for (w, h) in [(0, 10), (10, 0), (16385, 1), (1, 100_000), (16384, 4097)] {
            let e = check_size(w, h).unwrap_err().to_string();
            assert!(e.contains(&format!("{w}x{h}")), "{e}");
        }
    }

    #[test]
    fn srgb_table_equals_the_formula() {
        // Every step, the values either side of it, and a dense sweep.
        for &s in &srgb_table().steps {
            let mut c = f32::from_bits(s.to_bits() - 3);
            for _ in 0..6 {
                assert_eq!(linear_to_srgb8(c), linear_to_srgb8_formula(c), "{c:e}");
                c = f32::from_bits(c.to_bits() + 1);
            }
        }
        for i in 0..=1_000_000u32 {
            let c = i as f32 / 1e6;
            assert_eq!(linear_to_srgb8(c), linear_to_srgb8_formula(c), "{c:e}");
        }
        for c in [
            -1.0,
            -0.0,
            1e-40,
            2.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ] {
            assert_eq!(linear_to_srgb8(c), linear_to_srgb8_formula(c), "{c:e}");
        }
    }

    #[test]
    fn srgb_encoding_has_its_fixed_points() {
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(1.0), 255);
        assert_eq!(linear_to_srgb8(0.5), 188);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        assert_eq!(linear_to_srgb8(7.0), 255);
    }

    #[test]
    fn shading_options_are_checked() {
        assert!(Shading::default().validate().is_ok());
        let mut s = Shading::default();
        s.lights.push(Light {
            kind: LightKind::Directional {
                direction: Vec3::ZERO,
            },
            color: Vec3::ONE,
            intensity: 1.0,
        });
        assert!(s.validate().unwrap_err().to_string().contains("light 1"));
        let s = Shading {
            ao_distance: Some(-1.0),
            ..Shading::default()
        };
        assert!(s.validate().is_err());
    }
}
