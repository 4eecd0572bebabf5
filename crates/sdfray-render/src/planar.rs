//! Images of 2D shapes: the field sampled over a rectangle of the xy plane
//! and shown as a signed-distance colour map, the way 2D SDFs are inspected
//! (after Quilez's 2D distance pictures).
//!
//! A 2D shape ([`Shape::is_planar`]) is a field of (x, y) endless along z;
//! tracing rays at it shows a prism. This module owns the other view: one
//! field value per pixel centre at z = 0, coloured by sign (warm outside,
//! cool inside), darkened towards the boundary, striped every `band` units of
//! distance, with the zero contour drawn white about one and a half pixels
//! wide. It does not trace, shade or light anything.

use crate::{check_size, Canvas, ColorMap, RenderError};
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use sdfray_eval::BatchEvaluator;
use sdfray_shape::Shape;
use sdfray_tape::Tape;

/// The part of the xy plane an image shows: `min` at the bottom-left corner
/// of the image, `max` at the top-right (y grows upwards, as in the world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarView {
    pub min: Vec2,
    pub max: Vec2,
}

/// The view used for shapes with no finite 2D box (half planes, slabs,
/// endless repetitions): the square of side 4 about the origin.
pub const UNBOUNDED_VIEW: PlanarView = PlanarView {
    min: Vec2::new(-2.0, -2.0),
    max: Vec2::new(2.0, 2.0),
};

impl PlanarView {
    /// The shape's 2D box (x and y of [`Shape::bounds`]) grown by 10 % of its
    /// larger side on every edge, then widened about its centre to the
    /// image's aspect ratio, so that pixels are square. A shape without a
    /// finite 2D box gets [`UNBOUNDED_VIEW`], widened the same way.
    #[must_use]
    pub fn fit(shape: &Shape, width: u32, height: u32) -> PlanarView {
        let b = shape.bounds();
        let (min, max) = (b.min.truncate(), b.max.truncate());
        let view = if min.is_finite() && max.is_finite() && max.cmpge(min).all() {
            let side = (max - min).max_element().max(1e-3);
            PlanarView {
                min: min - Vec2::splat(0.1 * side),
                max: max + Vec2::splat(0.1 * side),
            }
        } else {
            UNBOUNDED_VIEW
        };
        view.with_aspect(width, height)
    }

    /// The view widened (never narrowed) about its centre so that its
    /// aspect ratio is `width : height`.
    #[must_use]
    pub fn with_aspect(self, width: u32, height: u32) -> PlanarView {
        let centre = 0.5 * (self.min + self.max);
        let size = self.max - self.min;
        let aspect = width as f32 / height as f32;
        let half = if size.x / size.y < aspect {
            Vec2::new(0.5 * size.y * aspect, 0.5 * size.y)
        } else {
            Vec2::new(0.5 * size.x, 0.5 * size.x / aspect)
        };
        PlanarView {
            min: centre - half,
            max: centre + half,
        }
    }

    /// Checks that the corners are finite and `min < max` on both axes.
    pub fn validate(&self) -> Result<(), RenderError> {
        if self.min.is_finite() && self.max.is_finite() && self.max.cmpgt(self.min).all() {
            Ok(())
        } else {
            Err(RenderError::InvalidOption(format!(
                "the 2D view needs finite corners with x0 < x1 and y0 < y1, not ({}, {}) to ({}, {})",
                self.min.x, self.min.y, self.max.x, self.max.y
            )))
        }
    }

    /// The world point at the centre of pixel `(i, j)` of a `width × height`
    /// image (pixel (0, 0) is the top-left one).
    #[must_use]
    pub fn pixel_centre(&self, i: u32, j: u32, width: u32, height: u32) -> Vec2 {
        let size = self.max - self.min;
        Vec2::new(
            self.min.x + (i as f32 + 0.5) / width as f32 * size.x,
            self.max.y - (j as f32 + 0.5) / height as f32 * size.y,
        )
    }
}

/// A rendered 2D image: the field at every pixel centre and its colour map.
#[derive(Debug, Clone)]
pub struct PlanarImage {
    pub view: PlanarView,
    /// Field values, row by row from the top (`width × height`).
    pub distance: Vec<f32>,
    /// The colour map (sRGB).
    pub canvas: Canvas,
    /// Spacing of the iso-distance bands in world units.
    pub band: f32,
}

/// Colour of the outside (sRGB, before shading).
pub const OUTSIDE: Vec3 = Vec3::new(0.90, 0.60, 0.30);
/// Colour of the inside.
pub const INSIDE: Vec3 = Vec3::new(0.40, 0.65, 0.90);
/// Colour of the zero contour.
pub const CONTOUR: Vec3 = Vec3::ONE;

/// How a 2D image colours the field (the `colormap_2d` setting).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlanarColors {
    /// [`OUTSIDE`] and [`INSIDE`], darker towards the boundary (`"signed"`).
    #[default]
    Signed,
    /// The field's range over the image, `−m … m` with `m` the largest
    /// `|d|`, through a colour map (`"viridis"`, `"turbo"`): the zero
    /// contour falls mid-map.
    Map(ColorMap),
}

impl PlanarColors {
    /// Every name [`PlanarColors::from_name`] takes.
    pub const NAMES: [&'static str; 3] = ["signed", "viridis", "turbo"];

    /// The colours of a name, or why it is none.
    pub fn from_name(name: &str) -> Result<PlanarColors, String> {
        match name {
            "signed" => Ok(PlanarColors::Signed),
            other => ColorMap::from_name(other)
                .map(PlanarColors::Map)
                .ok_or_else(|| {
                    format!(
                        "`colormap_2d` = {other:?} is not a 2D colour map: expected one of {}",
                        PlanarColors::NAMES.map(|n| format!("{n:?}")).join(", ")
                    )
                }),
        }
    }
}

/// The colour of field value `d` where one pixel is `pixel` world units
/// wide and the bands are `band` apart: the side's colour, darker near the
/// boundary, a dark line every `band` (the contours `d = k·band`), and the
/// zero contour in white, fading out from one to two pixels away.
#[must_use]
pub fn distance_color(d: f32, pixel: f32, band: f32) -> [u8; 3] {
    if d.is_nan() {
        return [255, 0, 255];
    }
    let base = if d > 0.0 { OUTSIDE } else { INSIDE };
    let c = base * (1.0 - 0.5 * (-4.0 * d.abs() / band).exp());
    lines(c, d, pixel, band)
}

/// [`distance_color`] with `map` in place of the sides' colours: `d`'s
/// place in `−m … m` through the map, the same band lines and contour.
#[must_use]
pub fn mapped_distance_color(d: f32, m: f32, map: ColorMap, pixel: f32, band: f32) -> [u8; 3] {
    if d.is_nan() {
        return [255, 0, 255];
    }
    let t = if m > 0.0 { 0.5 + 0.5 * d / m } else { 0.5 };
    lines(Vec3::from(map.eval(t)), d, pixel, band)
}

/// `c` with a dark line every `band` of `|d|` and the zero contour in white.
fn lines(mut c: Vec3, d: f32, pixel: f32, band: f32) -> [u8; 3] {
    let a = d.abs();
    // Distance to the nearest band line, in pixels.
    let phase = (a / band).fract();
    let off = phase.min(1.0 - phase) * band / pixel;
    c *= 0.8 + 0.2 * smoothstep(0.0, 1.5, off);
    let contour = 1.0 - smoothstep(1.0, 2.0, a / pixel);
    c = c.lerp(CONTOUR, contour);
    c.to_array()
        .map(|x| (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Renders 2D `shape` over `view` (default [`PlanarView::fit`]) into a
/// `width × height` distance colour map. The bands are a "round" step
/// (1, 2 or 5 times a power of ten) near a twentieth of the view's width;
/// `colors` chooses the palette.
///
/// Refuses shapes that depend on z ([`Shape::is_planar`] false): their z = 0
/// section is not what a 3D render of them shows, so it says so instead.
pub fn render_planar(
    shape: &Shape,
    width: u32,
    height: u32,
    view: Option<PlanarView>,
    colors: PlanarColors,
) -> Result<PlanarImage, RenderError> {
    check_size(width, height)?;
    if !shape.is_planar() {
        return Err(RenderError::InvalidOption(
            "a 2D image needs a 2D shape (one whose field does not depend on z: 2D primitives, text, images and their unions, offsets, moves in the xy plane)".into(),
        ));
    }
    let view = match view {
        Some(v) => {
            v.validate()?;
            v
        }
        None => PlanarView::fit(shape, width, height),
    };
    let tape = Tape::new(shape)?;
    let w = width as usize;
    let mut distance = vec![0.0f32; w * height as usize];
    distance.par_chunks_mut(w).enumerate().for_each_init(
        || {
            (
                BatchEvaluator::new(&tape),
                Vec::new(),
                Vec::new(),
                vec![0.0f32; w],
            )
        },
        |(eval, xs, ys, zs), (j, row)| {
            xs.clear();
            ys.clear();
            for i in 0..width {
                let p = view.pixel_centre(i, j as u32, width, height);
                xs.push(p.x);
                ys.push(p.y);
            }
            eval.eval(xs, ys, zs, row);
        },
    );
    let pixel = (view.max.x - view.min.x) / width as f32;
    let band = round_step((view.max.x - view.min.x) / 20.0);
    let mut canvas = Canvas::new(width, height, [0, 0, 0]);
    let m = distance
        .iter()
        .filter(|d| d.is_finite())
        .fold(0.0f32, |m, d| m.max(d.abs()));
    for (px, &d) in canvas.pixels.iter_mut().zip(&distance) {
        *px = match colors {
            PlanarColors::Signed => distance_color(d, pixel, band),
            PlanarColors::Map(map) => mapped_distance_color(d, m, map, pixel, band),
        };
    }
    Ok(PlanarImage {
        view,
        distance,
        canvas,
        band,
    })
}

/// The "round" number (1, 2 or 5 times a power of ten) nearest above `x`.
fn round_step(x: f32) -> f32 {
    let p = 10f32.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&s| s >= x)
        .unwrap_or(10.0 * p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_circle_is_coloured_by_the_sign_of_its_distance() {
        let circle = Shape::infinite_cylinder(1.0).unwrap();
        let img = render_planar(&circle, 64, 48, None, PlanarColors::Signed).unwrap();
        // The fitted view holds the box grown by 10 % of its side (0.2 on each
        // edge) and has the image's aspect.
        assert!((img.view.max.y - 1.2).abs() < 1e-5, "{:?}", img.view);
        assert!(
            ((img.view.max.x - img.view.min.x) / (img.view.max.y - img.view.min.y) - 64.0 / 48.0)
                .abs()
                < 1e-5
        );
        let pixel = (img.view.max.x - img.view.min.x) / 64.0;
        for j in 0..48 {
            for i in 0..64 {
                let p = img.view.pixel_centre(i, j, 64, 48);
                let d = img.distance[(j * 64 + i) as usize];
                assert!((d - (p.length() - 1.0)).abs() < 1e-5);
                let c = img.canvas.get(i, j);
                if d.abs() > 2.0 * pixel {
                    // Warm outside (red over blue), cool inside.
                    assert_eq!(c[0] > c[2], d > 0.0, "pixel ({i}, {j}), d = {d}");
                } else if d.abs() < 0.5 * pixel {
                    assert_eq!(c, [255, 255, 255], "the zero contour at ({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn three_dimensional_shapes_and_bad_views_are_refused() {
        let sphere = Shape::sphere(1.0).unwrap();
        assert!(render_planar(&sphere, 8, 8, None, PlanarColors::Signed).is_err());
        let circle = Shape::infinite_cylinder(1.0).unwrap();
        let flat = PlanarView {
            min: Vec2::new(0.0, 1.0),
            max: Vec2::new(1.0, 1.0),
        };
        assert!(render_planar(&circle, 8, 8, Some(flat), PlanarColors::Signed).is_err());
        assert!(render_planar(&circle, 0, 8, None, PlanarColors::Signed).is_err());
    }

    #[test]
    fn colour_maps_place_the_field_in_its_range() {
        let circle = Shape::infinite_cylinder(1.0).unwrap();
        let img = render_planar(&circle, 40, 40, None, PlanarColors::Map(ColorMap::Turbo)).unwrap();
        let m = img.distance.iter().fold(0.0f32, |m, d| m.max(d.abs()));
        let pixel = (img.view.max.x - img.view.min.x) / 40.0;
        for (k, &d) in img.distance.iter().enumerate() {
            let c = img.canvas.pixels[k];
            let phase = (d.abs() / img.band).fract();
            let off = phase.min(1.0 - phase) * img.band / pixel;
            if d.abs() > 2.0 * pixel && off > 1.5 {
                // Away from the lines: the map's colour at d's place in −m … m.
                let want = ColorMap::Turbo.eval(0.5 + 0.5 * d / m);
                for (got, want) in c.iter().zip(want) {
                    assert!(
                        (f32::from(*got) / 255.0 - want).abs() < 0.003,
                        "{c:?} vs {want:?}"
                    );
                }
            } else if d.abs() < 0.5 * pixel {
                assert_eq!(c, [255, 255, 255]);
            }
        }
        assert_eq!(PlanarColors::from_name("signed"), Ok(PlanarColors::Signed));
        assert_eq!(
            PlanarColors::from_name("viridis"),
            Ok(PlanarColors::Map(ColorMap::Viridis))
        );
        let e = PlanarColors::from_name("jet").unwrap_err();
        assert!(e.contains("colormap_2d") && e.contains("\"turbo\""), "{e}");
    }

    #[test]
    fn bands_are_round_steps() {
        assert_eq!(round_step(0.13), 0.2);
        assert_eq!(round_step(0.3), 0.5);
        assert_eq!(round_step(0.7), 1.0);
        assert!((round_step(1.6) - 2.0).abs() < 1e-6);
    }
}
