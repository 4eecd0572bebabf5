//! Text: the outline shape's values against brute force (dense samples of
//! its loops), its sign against a winding-number count (the font's own
//! non-zero rule), its loops against the font's curves sampled directly,
//! its Lipschitz bound against sampled ratios, and its errors.

use glam::{DVec2, Vec2};
use sdfray_eval::ScalarEvaluator;
use sdfray_shape::{text, Exactness, Shape};
use sdfray_tape::Tape;

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn d2(p: Vec2) -> DVec2 {
    DVec2::new(f64::from(p.x), f64::from(p.y))
}

/// Points along every edge of `loops`, at most `step` apart.
fn dense(loops: &[Vec<Vec2>], step: f64) -> Vec<DVec2> {
    let mut out = Vec::new();
    for l in loops {
        for i in 0..l.len() {
            let (a, b) = (d2(l[i]), d2(l[(i + 1) % l.len()]));
            let n = ((b - a).length() / step).ceil().max(1.0) as usize;
            out.extend((0..n).map(|k| a + (b - a) * (k as f64 / n as f64)));
        }
    }
    out
}

/// The winding number of the loops around `p` (the font's fill rule).
fn winding(loops: &[Vec<Vec2>], p: DVec2) -> i32 {
    let mut w = 0;
    for l in loops {
        for i in 0..l.len() {
            let (a, b) = (d2(l[i]), d2(l[(i + 1) % l.len()]));
            let side = (b - a).perp_dot(p - a);
            if a.y <= p.y && b.y > p.y && side > 0.0 {
                w += 1;
            } else if a.y > p.y && b.y <= p.y && side < 0.0 {
                w -= 1;
            }
        }
    }
    w
}

fn eval(shape: &Shape) -> impl FnMut(DVec2) -> f64 {
    let tape = Tape::new(shape).unwrap();
    let mut ev = ScalarEvaluator::new(&tape);
    move |p: DVec2| f64::from(ev.eval(p.x as f32, p.y as f32, 0.37))
}

#[test]
fn text_is_the_exact_signed_distance_to_its_flattened_outline() {
    // Holes (A, g, 8, e), a descender, two lines.
    let string = "Ag8\ne";
    let loops = text::text_loops(string, None, 1.0, None).unwrap();
    let shape = Shape::text(string, None, 1.0, None).unwrap();
    assert_eq!(shape.kind(), "outline");
    assert!(shape.is_planar() && shape.exactness() == Exactness::Exact);
    assert_eq!(shape.lipschitz(), 1.0);
    // Samples 2e-4 apart overestimate the distance to an edge by 1e-4 at most.
    let samples = dense(&loops, 2e-4);
    let b = shape.bounds();
    let mut f = eval(&shape);
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let (mut inside, mut outside) = (0, 0);
    for i in 0..600 {
        // Every other point near the outline, where the strokes are.
        let p = if i % 2 == 0 {
            DVec2::new(
                f64::from(b.min.x) - 0.2 + rng.next() * f64::from(b.max.x - b.min.x + 0.4),
                f64::from(b.min.y) - 0.2 + rng.next() * f64::from(b.max.y - b.min.y + 0.4),
            )
        } else {
            let s = samples[(rng.next() * samples.len() as f64) as usize];
            s + DVec2::new(rng.next() - 0.5, rng.next() - 0.5) * 0.1
        };
        let brute = samples
            .iter()
            .map(|s| (*s - p).length())
            .fold(f64::INFINITY, f64::min);
        let got = f(p);
        assert!(
            (got.abs() - brute).abs() <= 1e-4 + 2e-6,
            "at {p}: |{got}| vs brute force {brute}"
        );
        if brute > 1e-5 {
            let w = winding(&loops, p);
            assert_eq!(got < 0.0, w != 0, "sign at {p}: {got}, winding {w}");
            // Even-odd and non-zero agree for the bundled font.
            assert!(w.abs() <= 1, "overlapping contours at {p}");
            if w != 0 {
                inside += 1;
            } else {
                outside += 1;
            }
        }
    }
    assert!(inside > 100 && outside > 100, "{inside} in, {outside} out");
    // Sampled Lipschitz ratios stay under 1.
    let mut worst = 0.0f64;
    for _ in 0..3000 {
        let a = DVec2::new(rng.next() * 2.0 - 1.0, rng.next() * 2.0 - 1.0);
        let d = DVec2::new(rng.next() - 0.5, rng.next() - 0.5) * 0.1;
        worst = worst.max((f(a) - f(a + d)).abs() / d.length());
    }
    assert!(worst <= 1.0 + 1e-3 && worst > 0.5, "ratio {worst}");
}

/// Samples the font's curves themselves (not the flattened loops).
struct CurveSampler {
    scale: f64,
    pen: DVec2,
    last: DVec2,
    points: Vec<DVec2>,
}

impl CurveSampler {
    fn at(&self, x: f32, y: f32) -> DVec2 {
        DVec2::new(f64::from(x), f64::from(y))
    }
    fn push(&mut self, p: DVec2) {
        self.points.push((p + self.pen) * self.scale);
    }
}

impl ttf_parser::OutlineBuilder for CurveSampler {
    fn move_to(&mut self, x: f32, y: f32) {
        self.last = self.at(x, y);
        self.push(self.last);
    }
    fn line_to(&mut self, x: f32, y: f32) {
        self.last = self.at(x, y);
        self.push(self.last);
    }
    fn quad_to(&mut self, x1: f32, y1: f32, x: f32, y: f32) {
        let (p0, p1, p2) = (self.last, self.at(x1, y1), self.at(x, y));
        for i in 1..=200 {
            let t = f64::from(i) / 200.0;
            self.push(p0 * (1.0 - t).powi(2) + p1 * 2.0 * t * (1.0 - t) + p2 * t * t);
        }
        self.last = p2;
    }
    fn curve_to(&mut self, x1: f32, y1: f32, x2: f32, y2: f32, x: f32, y: f32) {
        let (p0, p1, p2, p3) = (self.last, self.at(x1, y1), self.at(x2, y2), self.at(x, y));
        for i in 1..=200 {
            let t = f64::from(i) / 200.0;
            let u = 1.0 - t;
            self.push(
                p0 * u.powi(3) + p1 * 3.0 * u * u * t + p2 * 3.0 * u * t * t + p3 * t.powi(3),
            );
        }
        self.last = p3;
    }
    fn close(&mut self) {}
}

fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let e = b - a;
    let t = ((p - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
    (p - a - e * t).length()
}

#[test]
fn flattened_loops_lie_within_the_tolerance_of_the_font_curves() {
    let face = ttf_parser::Face::parse(text::DEFAULT_FONT, 0).unwrap();
    let (size, tol) = (2.0, 0.01);
    for ch in ['S', 'o', '@', '&'] {
        let string = ch.to_string();
        let loops = text::text_loops(&string, None, size, Some(tol)).unwrap();
        let glyph = face.glyph_index(ch).unwrap();
        let mut s = CurveSampler {
            scale: f64::from(size) / f64::from(face.units_per_em()),
            pen: DVec2::ZERO,
            last: DVec2::ZERO,
            points: Vec::new(),
        };
        let rect = face.outline_glyph(glyph, &mut s).unwrap();
        // The loops are centred on the box of the ink: so are the samples.
        let lo = DVec2::new(f64::from(rect.x_min), f64::from(rect.y_min)) * s.scale;
        let hi = DVec2::new(f64::from(rect.x_max), f64::from(rect.y_max)) * s.scale;
        let centre = (lo + hi) * 0.5;
        let mut worst = 0.0f64;
        for p in &s.points {
            let q = *p - centre;
            let d = loops
                .iter()
                .flat_map(|l| (0..l.len()).map(move |i| (d2(l[i]), d2(l[(i + 1) % l.len()]))))
                .map(|(a, b)| segment_distance(q, a, b))
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(d);
        }
        assert!(worst <= f64::from(tol) * 1.001, "{ch}: {worst} > {tol}");
        // Fine enough to be tested: the chords do stray from the curves.
        assert!(worst > f64::from(tol) * 0.05, "{ch}: {worst}");
    }
}

#[test]
fn text_errors_name_their_cause() {
    let missing = std::path::Path::new("/nonexistent/font.ttf");
    let e = text::read_font(missing).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/font.ttf"), "{e}");
    let dir = tempfile_dir();
    let junk = dir.join("junk.ttf");
    std::fs::write(&junk, b"not a font at all").unwrap();
    let e = text::read_font(&junk).unwrap_err().to_string();
    assert!(
        e.contains("junk.ttf") && e.contains("not a TrueType"),
        "{e}"
    );
    let e = error_of(Shape::text("x", Some(b"junk"), 1.0, None));
    assert!(e.contains("font could not be read"), "{e}");
    let e = error_of(Shape::text("a\u{4e2d}", None, 1.0, None));
    assert!(e.contains("U+4E2D"), "{e}");
    let e = Shape::text("   ", None, 1.0, None).unwrap_err().to_string();
    assert!(e.contains("no glyph outlines"), "{e}");
    assert!(Shape::text("a", None, 0.0, None).is_err());
    assert!(Shape::text("a", None, 1.0, Some(-1.0)).is_err());
    let e = error_of(Shape::text(&"@".repeat(2000), None, 1.0, None));
    assert!(e.contains("larger tolerance"), "{e}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// The error's message (a shape that was made is not printed: it is large).
fn error_of(r: Result<Shape, sdfray_shape::ShapeError>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn tempfile_dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("sdfray-text-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn text_is_set_left_to_right_and_line_by_line() {
    // Two of the same glyph side by side are one advance apart (a
    // monospaced font: every advance is the same), two lines one line
    // height apart.
    let face = ttf_parser::Face::parse(text::DEFAULT_FONT, 0).unwrap();
    let em = f64::from(face.units_per_em());
    let advance = f64::from(
        face.glyph_hor_advance(face.glyph_index('o').unwrap())
            .unwrap(),
    ) / em;
    let line = f64::from(
        i32::from(face.ascender()) - i32::from(face.descender()) + i32::from(face.line_gap()),
    ) / em;
    let width = |s: &str| {
        let b = Shape::text(s, None, 1.0, None).unwrap().bounds();
        (f64::from(b.max.x - b.min.x), f64::from(b.max.y - b.min.y))
    };
    let (w1, h1) = width("o");
    let (w2, _) = width("oo");
    assert!((w2 - w1 - advance).abs() < 1e-5, "{w2} − {w1} vs {advance}");
    let (_, h2) = width("o\no");
    assert!((h2 - h1 - line).abs() < 1e-5, "{h2} − {h1} vs {line}");
    // Centred on the ink.
    let b = Shape::text("Hi", None, 1.0, None).unwrap().bounds();
    assert!((b.min.x + b.max.x).abs() < 1e-6 && (b.min.y + b.max.y).abs() < 1e-6);
}
