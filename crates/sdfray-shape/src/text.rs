//! Text as a 2D shape: the glyph outlines of a string in a TrueType or
//! OpenType font (read with `ttf-parser`), flattened to closed loops and
//! held as one [`Node::Outline`](crate::Node::Outline).
//!
//! Glyph curves (quadratic in TrueType fonts, cubic in CFF ones) are cut
//! into chords at evenly spaced parameters, as many as make the chord of
//! each piece stay within `tolerance` of its curve: a piece of parameter
//! length `h` strays from its chord by at most `h²/8·max|B″|`, and `|B″|`
//! is at most `2|p0 − 2p1 + p2|` for a quadratic and
//! `6·max(|p0 − 2p1 + p2|, |p1 − 2p2 + p3|)` for a cubic. The loops so lie
//! within `tolerance` of the font's outlines (Hausdorff distance), so the
//! shape's value, the exact signed distance to the loops, is within
//! `tolerance` of the exact distance to the outlines.
//!
//! Inside is decided by the even-odd rule, which is the font's own
//! (non-zero) rule wherever a glyph's contours do not overlap one another,
//! as in the bundled font; overlapping contours would be filled wrongly.
//! Glyphs are set one after another by their advance widths, without
//! kerning; `\n` starts a new line (the font's ascender less descender plus
//! line gap below). The whole is centred on the origin (the box around its
//! ink), like every primitive.

use crate::{files, Result, Shape, ShapeError, MAX_POLYGON_POINTS};
use glam::Vec2;
use std::path::Path;

/// The font used when none is given: Inconsolata by Raph Levien, under the
/// SIL Open Font License 1.0 (`crates/sdfray-shape/data/fonts/`).
pub const DEFAULT_FONT: &[u8] = include_bytes!("../data/fonts/Inconsolata.otf");

/// The flattening tolerance when none is given, as a fraction of `size`.
pub const DEFAULT_TOLERANCE: f32 = 1e-3;

/// Most chords one curve is cut into.
const MAX_CHORDS: usize = 4096;

/// The signed area of a closed loop (positive when anticlockwise).
#[must_use]
pub fn loop_area(points: &[Vec2]) -> f32 {
    let n = points.len();
    0.5 * (0..n)
        .map(|i| points[i].perp_dot(points[(i + 1) % n]))
        .sum::<f32>()
}

fn bad(reason: String) -> ShapeError {
    ShapeError::InvalidStructure {
        node: "text",
        reason,
    }
}

/// Reads a font file for [`Shape::text`], the error naming the path.
///
/// # Errors
/// [`ShapeError::InvalidStructure`] when the file cannot be read or is no
/// font `ttf-parser` can read.
pub fn read_font(path: &Path) -> Result<Vec<u8>> {
    let bytes = files::read_regular(path)
        .map_err(|e| bad(format!("cannot read the font file {}: {e}", path.display())))?;
    check_font(&bytes, &path.display().to_string())?;
    Ok(bytes)
}

/// Checks that `bytes` (from the file `name`) are a font [`Shape::text`]
/// can read.
///
/// # Errors
/// [`ShapeError::InvalidStructure`] naming the file when they are not.
pub fn check_font(bytes: &[u8], name: &str) -> Result<()> {
    ttf_parser::Face::parse(bytes, 0)
        .map(|_| ())
        .map_err(|e| bad(format!("{name} is not a TrueType or OpenType font: {e}")))
}

/// Collects one glyph's contours in world units.
struct Flattener {
    /// World units per font unit.
    scale: f32,
    /// The pen position, in font units.
    pen: Vec2,
    /// The tolerance in font units.
    tolerance: f32,
    last: Vec2,
    current: Vec<Vec2>,
    loops: Vec<Vec<Vec2>>,
    points: usize,
}

impl Flattener {
    fn push(&mut self, p: Vec2) {
        self.last = p;
        let w = (p + self.pen) * self.scale;
        if self.current.last() != Some(&w) {
            self.current.push(w);
            self.points += 1;
        }
    }
    fn finish(&mut self) {
        let mut l = std::mem::take(&mut self.current);
        while l.len() > 1 && l.first() == l.last() {
            l.pop();
        }
        if l.len() >= 3 && loop_area(&l) != 0.0 {
            self.loops.push(l);
        }
    }
    fn chords(&self, reach: f32) -> usize {
        // `reach` bounds the chord error times n²; n = ceil(sqrt(reach / tol)).
        let n = (reach / self.tolerance).sqrt().ceil();
        if n.is_finite() {
            (n as usize).clamp(1, MAX_CHORDS)
        } else {
            MAX_CHORDS
        }
    }
}

impl ttf_parser::OutlineBuilder for Flattener {
    fn move_to(&mut self, x: f32, y: f32) {
        self.finish();
        self.push(Vec2::new(x, y));
    }
    fn line_to(&mut self, x: f32, y: f32) {
        self.push(Vec2::new(x, y));
    }
    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        let (p0, p1, p2) = (self.last, Vec2::new(x1, y1), Vec2::new(x, y));
        let n = self.chords((p0 - 2.0 * p1 + p2).length() / 4.0);
        for i in 1..=n {
            let t = i as f32 / n as f32;
            let u = 1.0 - t;
            self.push(p0 * (u * u) + p1 * (2.0 * u * t) + p2 * (t * t));
        }
        self.last = p2;
    }
    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        let (p0, p1, p2, p3) = (
            self.last,
            Vec2::new(x1, y1),
            Vec2::new(x2, y2),
            Vec2::new(x, y),
        );
        let m = (p0 - 2.0 * p1 + p2)
            .length()
            .max((p1 - 2.0 * p2 + p3).length());
        let n = self.chords(0.75 * m);
        for i in 1..=n {
            let t = i as f32 / n as f32;
            let u = 1.0 - t;
            self.push(
                p0 * (u * u * u)
                    + p1 * (3.0 * u * u * t)
                    + p2 * (3.0 * u * t * t)
                    + p3 * (t * t * t),
            );
        }
        self.last = p3;
    }
    fn close(&mut self) {
        self.finish();
    }
}

/// The loops of `string` set in `font` (the bundled [`DEFAULT_FONT`] when
/// `None`) at `size` world units to the em, each curve flattened to within
/// `tolerance` world units (`DEFAULT_TOLERANCE·size` when `None`), centred
/// on the origin.
///
/// # Errors
/// [`ShapeError::InvalidParameter`] for a size or tolerance that is not
/// positive, [`ShapeError::InvalidStructure`] for a font that cannot be
/// read, a character the font has no glyph for, or a string without
/// outlines, [`ShapeError::TooLarge`] past [`MAX_POLYGON_POINTS`] points.
pub fn text_loops(
    string: &str,
    font: Option<&[u8]>,
    size: f32,
    tolerance: Option<f32>,
) -> Result<Vec<Vec<Vec2>>> {
    crate::error::check_positive("text", "size", size)?;
    let tolerance = tolerance.unwrap_or(DEFAULT_TOLERANCE * size);
    crate::error::check_positive("text", "tolerance", tolerance)?;
    let face = ttf_parser::Face::parse(font.unwrap_or(DEFAULT_FONT), 0)
        .map_err(|e| bad(format!("the font could not be read: {e}")))?;
    let em = f32::from(face.units_per_em());
    let scale = size / em;
    let line_height =
        f32::from(face.ascender()) - f32::from(face.descender()) + f32::from(face.line_gap());
    let mut f = Flattener {
        scale,
        pen: Vec2::ZERO,
        tolerance: tolerance / scale,
        last: Vec2::ZERO,
        current: Vec::new(),
        loops: Vec::new(),
        points: 0,
    };
    for (row, line) in string.split('\n').enumerate() {
        f.pen = Vec2::new(0.0, -(row as f32) * line_height);
        for ch in line.chars() {
            let glyph = face.glyph_index(ch).ok_or_else(|| {
                bad(format!(
                    "the font has no glyph for {ch:?} (U+{:04X})",
                    u32::from(ch)
                ))
            })?;
            face.outline_glyph(glyph, &mut f);
            f.finish();
            if f.points > MAX_POLYGON_POINTS {
                return Err(ShapeError::TooLarge {
                    what: "text outline (give a larger tolerance)",
                    count: f.points,
                    limit: MAX_POLYGON_POINTS,
                });
            }
            f.pen.x += f32::from(face.glyph_hor_advance(glyph).unwrap_or(0));
        }
    }
    let mut loops = f.loops;
    if loops.is_empty() {
        return Err(bad(format!("{string:?} has no glyph outlines")));
    }
    let (lo, hi) = loops.iter().flatten().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let centre = (lo + hi) * 0.5;
    for l in &mut loops {
        for p in l.iter_mut() {
            *p -= centre;
        }
    }
    Ok(loops)
}

impl Shape {
    /// `string` set in a font as a 2D shape (fogleman/sdf's `text`, but
    /// from the outlines rather than a raster): see [`text_loops`] for the
    /// arguments. Exact for the flattened loops, which lie within
    /// `tolerance` of the font's curves.
    pub fn text(
        string: &str,
        font: Option<&[u8]>,
        size: f32,
        tolerance: Option<f32>,
    ) -> Result<Shape> {
        Shape::outline(text_loops(string, font, size, tolerance)?)
    }
}
