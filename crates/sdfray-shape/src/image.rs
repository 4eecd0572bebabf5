//! Image masks as 2D shapes: a picture thresholded into inside and outside
//! pixels, turned into a grid of signed distances and sampled bilinearly.
//!
//! The shape a mask stands for is the union of its inside pixels, each a
//! closed square one pixel wide. At every pixel centre the grid holds the
//! exact signed distance to that union's boundary (the outside of the image
//! counts as outside), from an exact Euclidean distance transform
//! (Felzenszwalb and Huttenlocher, "Distance Transforms of Sampled
//! Functions", 2012) run on the grid of half-pixel points: the point of a
//! pixel square nearest to another pixel's centre has coordinates that are
//! each an edge of the square or the centre's own, so it lies on that grid.
//!
//! Between centres the value is the bilinear interpolant of the four nearest
//! samples; outside the box of the centres it is the value at the nearest
//! point of that box plus the distance to it. The samples are 1-Lipschitz, so
//! each partial derivative of the interpolant is a convex combination of
//! differences of neighbouring samples and at most 1 in size: the field is
//! √2-Lipschitz (the continuation outside the box adds a unit slope across
//! the box's edge to a slope of at most 1 along it). Between centres it is
//! within √2/2 pixel of the distance to the pixel union, but its own zero
//! set rounds the pixel corners, so it is reported as a general field with
//! Lipschitz bound √2, not as a distance bound. This module owns the mask
//! and the field; reading files is its callers' (scene files check paths).

use crate::{Aabb, ShapeError};
use glam::{Vec2, Vec3};

/// Most pixels an image mask may have (2048 × 2048).
pub const MAX_IMAGE_PIXELS: usize = 1 << 22;

/// The Lipschitz bound of every image field (see the module's notes).
pub const IMAGE_LIPSCHITZ: f32 = std::f32::consts::SQRT_2;

/// An image mask's signed-distance grid, centred on the origin of the xy
/// plane, endless along z.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageField {
    width: u32,
    height: u32,
    /// World size of a pixel.
    pixel: f32,
    /// Signed distances at the pixel centres, row by row from the top row
    /// of the picture (the largest y).
    values: Vec<f32>,
    /// What the mask came from, for descriptions (`"mask.png"`).
    source: String,
    /// The file and settings it was read with, when it was read from one
    /// (what a scene file's `image` node writes).
    origin: Option<ImageOrigin>,
}

/// The PNG file an [`ImageField`] was read from and how: what a scene
/// file's `image` node says, so the field can be written back as one.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageOrigin {
    /// The file, absolute.
    pub path: std::path::PathBuf,
    pub size: ImageSize,
    pub threshold: f32,
    pub invert: bool,
}

/// How big an image is in the world: give its width or its height (the
/// other follows from the picture's aspect, pixels being square).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ImageSize {
    Width(f32),
    Height(f32),
}

fn check_threshold(threshold: f32) -> Result<(), ShapeError> {
    if threshold.is_finite() && (0.0..=1.0).contains(&threshold) {
        Ok(())
    } else {
        Err(ShapeError::InvalidParameter {
            node: "image",
            param: "threshold",
            value: f64::from(threshold),
            reason: "must be between 0 and 1",
        })
    }
}

fn bad(reason: String) -> ShapeError {
    ShapeError::InvalidStructure {
        node: "image",
        reason,
    }
}

impl ImageField {
    /// The field of a mask of `width × height` pixels (`inside`, row by row
    /// from the top), pixels `pixel` world units wide. Needs at least one
    /// inside pixel.
    pub fn from_mask(
        inside: &[bool],
        width: u32,
        height: u32,
        pixel: f32,
        source: &str,
    ) -> Result<ImageField, ShapeError> {
        let count = width as usize * height as usize;
        if width == 0 || height == 0 || inside.len() != count {
            return Err(bad(format!(
                "{source}: a mask of {width} × {height} pixels needs that many values, not {}",
                inside.len()
            )));
        }
        if count > MAX_IMAGE_PIXELS {
            return Err(ShapeError::TooLarge {
                what: "image",
                count,
                limit: MAX_IMAGE_PIXELS,
            });
        }
        crate::error::check_positive("image", "pixel size", pixel)?;
        if !inside.iter().any(|&b| b) {
            return Err(bad(format!(
                "{source}: no pixel is inside (every pixel is darker than the threshold; `invert` flips the mask)"
            )));
        }
        let values = signed_distances(inside, width as usize, height as usize, pixel);
        Ok(ImageField {
            width,
            height,
            pixel,
            values,
            source: source.to_string(),
            origin: None,
        })
    }

    /// Decodes a PNG picture (`bytes`, named `source` in errors) and makes
    /// the mask of its pixels whose brightness (luma times alpha, 0 to 1) is
    /// at least `threshold`, or below it with `invert` (dark ink on white).
    pub fn from_png(
        bytes: &[u8],
        source: &str,
        size: ImageSize,
        threshold: f32,
        invert: bool,
    ) -> Result<ImageField, ShapeError> {
        check_threshold(threshold)?;
        let picture = ::image::load_from_memory_with_format(bytes, ::image::ImageFormat::Png)
            .map_err(|e| bad(format!("{source} is not a readable PNG image: {e}")))?;
        let (width, height) = (picture.width(), picture.height());
        if width as usize * height as usize > MAX_IMAGE_PIXELS {
            return Err(ShapeError::TooLarge {
                what: "image",
                count: width as usize * height as usize,
                limit: MAX_IMAGE_PIXELS,
            });
        }
        let luma = picture.to_luma_alpha8();
        let brightness: Vec<f32> = luma
            .pixels()
            .map(|p| f32::from(p.0[0]) / 255.0 * (f32::from(p.0[1]) / 255.0))
            .collect();
        ImageField::from_brightness(&brightness, width, height, size, threshold, invert, source)
    }

    /// The mask of a grey picture given as numbers (`brightness`, each 0 to
    /// 1, row by row from the top, `width × height` of them; a numpy array
    /// in Python): inside where a pixel is at least `threshold`, or below
    /// it with `invert`. `source` names the picture in errors.
    pub fn from_brightness(
        brightness: &[f32],
        width: u32,
        height: u32,
        size: ImageSize,
        threshold: f32,
        invert: bool,
        source: &str,
    ) -> Result<ImageField, ShapeError> {
        check_threshold(threshold)?;
        let count = width as usize * height as usize;
        if count > MAX_IMAGE_PIXELS {
            return Err(ShapeError::TooLarge {
                what: "image",
                count,
                limit: MAX_IMAGE_PIXELS,
            });
        }
        if width == 0 || height == 0 || brightness.len() != count {
            return Err(bad(format!(
                "{source}: a picture of {width} × {height} pixels needs that many values, not {}",
                brightness.len()
            )));
        }
        if let Some(i) = brightness
            .iter()
            .position(|b| !(b.is_finite() && (0.0..=1.0).contains(b)))
        {
            return Err(bad(format!(
                "{source}: the pixel in row {}, column {} is {}, not a brightness between 0 and 1",
                i / width as usize,
                i % width as usize,
                brightness[i]
            )));
        }
        let inside: Vec<bool> = brightness
            .iter()
            .map(|&b| (b >= threshold) != invert)
            .collect();
        let pixel = match size {
            ImageSize::Width(w) => {
                crate::error::check_positive("image", "width", w)?;
                w / width as f32
            }
            ImageSize::Height(h) => {
                crate::error::check_positive("image", "height", h)?;
                h / height as f32
            }
        };
        ImageField::from_mask(&inside, width, height, pixel, source)
    }

    /// Reads the PNG file at `path` and makes its mask as
    /// [`ImageField::from_png`] does; errors name the file.
    pub fn read(
        path: &std::path::Path,
        size: ImageSize,
        threshold: f32,
        invert: bool,
    ) -> Result<ImageField, ShapeError> {
        let bytes = crate::files::read_regular(path).map_err(|e| {
            bad(format!(
                "cannot read the image file {}: {e}",
                path.display()
            ))
        })?;
        let field =
            ImageField::from_png(&bytes, &path.display().to_string(), size, threshold, invert)?;
        let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        Ok(field.with_origin(ImageOrigin {
            path,
            size,
            threshold,
            invert,
        }))
    }

    /// The field, marked as read from `origin` (see [`ImageField::origin`]).
    #[must_use]
    pub fn with_origin(mut self, origin: ImageOrigin) -> ImageField {
        self.origin = Some(origin);
        self
    }

    /// The file and settings the mask was read with; `None` for masks made
    /// from values (a numpy array), which no scene file can name.
    #[must_use]
    pub fn origin(&self) -> Option<&ImageOrigin> {
        self.origin.as_ref()
    }

    /// Pixels across and down.
    #[must_use]
    pub fn dimensions(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// World size of a pixel.
    #[must_use]
    pub fn pixel(&self) -> f32 {
        self.pixel
    }

    /// What the mask came from.
    #[must_use]
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The samples, row by row from the top.
    #[must_use]
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// Rebuilds a field from its parts (as [`crate::wire`] stores them).
    pub(crate) fn from_parts(
        width: u32,
        height: u32,
        pixel: f32,
        values: Vec<f32>,
        source: String,
    ) -> Result<ImageField, ShapeError> {
        let count = width as usize * height as usize;
        if width == 0 || height == 0 || count > MAX_IMAGE_PIXELS || values.len() != count {
            return Err(bad(format!(
                "{width} × {height} pixels with {} values",
                values.len()
            )));
        }
        if !(pixel.is_finite() && pixel > 0.0 && values.iter().all(|v| v.is_finite())) {
            return Err(bad("a non-finite pixel size or value".into()));
        }
        Ok(ImageField {
            width,
            height,
            pixel,
            values,
            source,
            origin: None,
        })
    }

    /// A short description for `info`.
    #[must_use]
    pub fn describe(&self) -> String {
        format!(
            "image {}×{} px of {} ({})",
            self.width, self.height, self.pixel, self.source
        )
    }

    /// The box of the picture (z endless).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        let half = 0.5 * self.pixel * Vec2::new(self.width as f32, self.height as f32);
        Aabb {
            min: Vec3::new(-half.x, -half.y, f32::NEG_INFINITY),
            max: Vec3::new(half.x, half.y, f32::INFINITY),
        }
    }

    fn sample(&self, column: usize, row: usize) -> f32 {
        self.values[row * self.width as usize + column]
    }

    /// The field at `p` (z ignored) and its gradient.
    #[must_use]
    pub fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        let (w, h) = (self.width as usize, self.height as usize);
        // Continuous sample coordinates: column u from the left, row v from the top.
        let u = p.x / self.pixel + 0.5 * w as f32 - 0.5;
        let v = 0.5 * h as f32 - 0.5 - p.y / self.pixel;
        let cu = u.clamp(0.0, (w - 1) as f32);
        let cv = v.clamp(0.0, (h - 1) as f32);
        let i0 = (cu.floor() as usize).min(w.saturating_sub(2));
        let j0 = (cv.floor() as usize).min(h.saturating_sub(2));
        let (i1, j1) = ((i0 + 1).min(w - 1), (j0 + 1).min(h - 1));
        let (fx, fy) = (cu - i0 as f32, cv - j0 as f32);
        let (a, b) = (self.sample(i0, j0), self.sample(i1, j0));
        let (c, d) = (self.sample(i0, j1), self.sample(i1, j1));
        let top = a + (b - a) * fx;
        let bottom = c + (d - c) * fx;
        let value = top + (bottom - top) * fy;
        // Derivatives along u and v, zero across a clamped axis.
        let du = if u == cu && i1 != i0 {
            (1.0 - fy) * (b - a) + fy * (d - c)
        } else {
            0.0
        };
        let dv = if v == cv && j1 != j0 {
            bottom - top
        } else {
            0.0
        };
        let mut gradient = Vec3::new(du, -dv, 0.0) / self.pixel;
        let off = Vec2::new(u - cu, v - cv);
        let out = off.length();
        if out > 0.0 {
            gradient += Vec3::new(off.x / out, -off.y / out, 0.0);
        }
        (value + out * self.pixel, gradient)
    }

    /// The field at `p`.
    #[must_use]
    pub fn value(&self, p: Vec3) -> f32 {
        self.value_gradient(p).0
    }

    /// A range holding every value over `region`: the value at its centre
    /// widened by the Lipschitz bound times its half diagonal in xy, and
    /// never below the least sample (the least value anywhere).
    #[must_use]
    pub fn range(&self, region: &Aabb) -> (f32, f32) {
        let least = self.values.iter().copied().fold(f32::INFINITY, f32::min);
        let (lo, hi) = (region.min.truncate(), region.max.truncate());
        if !(lo.is_finite() && hi.is_finite()) {
            return (least, f32::INFINITY);
        }
        let centre = 0.5 * (lo + hi);
        let reach = IMAGE_LIPSCHITZ * 0.5 * (hi - lo).length();
        let v = self.value(centre.extend(0.0));
        // A little slack for the rounding of the interpolation.
        let slack = 1e-5 * (v.abs() + reach + self.pixel);
        ((v - reach - slack).max(least), v + reach + slack)
    }
}

/// Squared distances along one line from each index to the nearest index
/// whose cost is finite, plus that cost: the lower envelope of the parabolas
/// `(x − q)² + f(q)` (Felzenszwalb and Huttenlocher).
fn envelope(f: &[f64], out: &mut [f64], sites: &mut Vec<usize>, starts: &mut Vec<f64>) {
    sites.clear();
    starts.clear();
    let meet = |q: usize, p: usize| {
        let (qf, pf) = (q as f64, p as f64);
        ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * qf - 2.0 * pf)
    };
    for q in (0..f.len()).filter(|&q| f[q].is_finite()) {
        let mut s = f64::NEG_INFINITY;
        while let Some(&p) = sites.last() {
            s = meet(q, p);
            if s <= *starts.last().expect("a start per site") {
                sites.pop();
                starts.pop();
                s = f64::NEG_INFINITY;
            } else {
                break;
            }
        }
        sites.push(q);
        starts.push(s);
    }
    if sites.is_empty() {
        out.fill(f64::INFINITY);
        return;
    }
    let mut k = 0;
    for (x, o) in out.iter_mut().enumerate() {
        let xf = x as f64;
        while k + 1 < sites.len() && starts[k + 1] < xf {
            k += 1;
        }
        let d = xf - sites[k] as f64;
        *o = d * d + f[sites[k]];
    }
}

/// The exact squared Euclidean distance from every point of a `w × h` grid
/// to the nearest point marked in `feature` (infinite where none is).
fn distance_transform(feature: &[bool], w: usize, h: usize) -> Vec<f64> {
    let mut grid: Vec<f64> = feature
        .iter()
        .map(|&f| if f { 0.0 } else { f64::INFINITY })
        .collect();
    let (mut sites, mut starts) = (Vec::new(), Vec::new());
    let mut line = vec![0.0; w.max(h)];
    let mut out = vec![0.0; w.max(h)];
    // Down each column, then along each row.
    for x in 0..w {
        for (y, l) in line[..h].iter_mut().enumerate() {
            *l = grid[y * w + x];
        }
        envelope(&line[..h], &mut out[..h], &mut sites, &mut starts);
        for (y, &o) in out[..h].iter().enumerate() {
            grid[y * w + x] = o;
        }
    }
    for y in 0..h {
        line[..w].copy_from_slice(&grid[y * w..(y + 1) * w]);
        envelope(&line[..w], &mut out[..w], &mut sites, &mut starts);
        grid[y * w..(y + 1) * w].copy_from_slice(&out[..w]);
    }
    grid
}

/// The signed distance from every pixel centre to the boundary of the union
/// of inside pixel squares, in world units (`pixel` wide pixels).
fn signed_distances(inside: &[bool], w: usize, h: usize, pixel: f32) -> Vec<f32> {
    // The half-pixel grid: point (a, b) with a in 0..=2w, b in 0..=2h; pixel
    // (i, j) covers a in 2i..=2i+2, b in 2j..=2j+2 and has its centre at
    // (2i + 1, 2j + 1).
    let (gw, gh) = (2 * w + 1, 2 * h + 1);
    let mut in_inside = vec![false; gw * gh];
    // The outside of the picture is outside: its border lines belong to it.
    let mut in_outside = vec![false; gw * gh];
    for b in 0..gh {
        for a in 0..gw {
            if a == 0 || b == 0 || a == gw - 1 || b == gh - 1 {
                in_outside[b * gw + a] = true;
            }
        }
    }
    for j in 0..h {
        for i in 0..w {
            let target = if inside[j * w + i] {
                &mut in_inside
            } else {
                &mut in_outside
            };
            for b in 2 * j..=2 * j + 2 {
                for a in 2 * i..=2 * i + 2 {
                    target[b * gw + a] = true;
                }
            }
        }
    }
    let to_inside = distance_transform(&in_inside, gw, gh);
    drop(in_inside);
    let to_outside = distance_transform(&in_outside, gw, gh);
    let half = 0.5 * f64::from(pixel);
    (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .map(|(i, j)| {
            let at = (2 * j + 1) * gw + 2 * i + 1;
            if inside[j * w + i] {
                -(to_outside[at].sqrt() * half) as f32
            } else {
                (to_inside[at].sqrt() * half) as f32
            }
        })
        .collect()
}

impl crate::GridField for ImageField {
    fn value(&self, p: Vec3) -> f32 {
        ImageField::value(self, p)
    }
    fn value_gradient(&self, p: Vec3) -> (f32, Vec3) {
        ImageField::value_gradient(self, p)
    }
    fn range(&self, region: &Aabb) -> (f32, f32) {
        ImageField::range(self, region)
    }
    fn slope(&self, _region: &Aabb) -> f32 {
        IMAGE_LIPSCHITZ
    }
    fn bounds(&self) -> Aabb {
        ImageField::bounds(self)
    }
    fn lipschitz(&self) -> f32 {
        IMAGE_LIPSCHITZ
    }
    fn exactness(&self) -> crate::Exactness {
        crate::Exactness::Field
    }
    fn describe(&self) -> String {
        ImageField::describe(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_envelope_is_the_nearest_site() {
        let f = [
            f64::INFINITY,
            0.0,
            f64::INFINITY,
            f64::INFINITY,
            0.0,
            f64::INFINITY,
        ];
        let mut out = [0.0; 6];
        envelope(&f, &mut out, &mut Vec::new(), &mut Vec::new());
        assert_eq!(out, [1.0, 0.0, 1.0, 1.0, 0.0, 1.0]);
    }
}
