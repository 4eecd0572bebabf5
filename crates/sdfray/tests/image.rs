//! Image masks as 2D shapes: the samples against a brute-force distance to
//! the mask's boundary edges, the interpolation against bilinear formulas
//! written here, the stated error and Lipschitz bounds against sampled
//! values, and the files (PNG decoding, scene files, shape bytes, errors).

use glam::{DVec2, Vec3};
use sdfray_eval::ScalarEvaluator;
use sdfray_shape::image::{ImageField, ImageSize, IMAGE_LIPSCHITZ};
use sdfray_shape::{Aabb, Exactness, Shape};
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

/// A `w × h` mask of two discs and a bar, with a few stray pixels flipped.
fn test_mask(w: usize, h: usize, rng: &mut Rng) -> Vec<bool> {
    let mut mask = vec![false; w * h];
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
            let disc = |cx: f64, cy: f64, r: f64| (x - cx).hypot(y - cy) < r;
            mask[j * w + i] = disc(0.3 * w as f64, 0.4 * h as f64, 0.22 * h as f64)
                || disc(0.7 * w as f64, 0.6 * h as f64, 0.3 * h as f64)
                || (y > 0.85 * h as f64 && x > 0.2 * w as f64);
            if rng.next() < 0.03 {
                mask[j * w + i] = !mask[j * w + i];
            }
        }
    }
    mask
}

/// The mask's boundary as unit edges in pixel coordinates (x right from the
/// picture's left edge, y down from its top): every edge between an inside
/// and an outside pixel, and every edge of an inside pixel on the border.
fn boundary_edges(mask: &[bool], w: usize, h: usize) -> Vec<(DVec2, DVec2)> {
    let at = |i: i64, j: i64| {
        i >= 0
            && j >= 0
            && (i as usize) < w
            && (j as usize) < h
            && mask[j as usize * w + i as usize]
    };
    let mut edges = Vec::new();
    for j in -1..h as i64 {
        for i in -1..w as i64 {
            let (x, y) = ((i + 1) as f64, (j + 1) as f64);
            if at(i, j) != at(i + 1, j) {
                edges.push((DVec2::new(x, y - 1.0), DVec2::new(x, y)));
            }
            if at(i, j) != at(i, j + 1) {
                edges.push((DVec2::new(x - 1.0, y), DVec2::new(x, y)));
            }
        }
    }
    edges
}

fn segment_distance(p: DVec2, (a, b): (DVec2, DVec2)) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    (p - a - ab * t).length()
}

/// The signed distance in world units from world point `p` to the union of
/// the inside pixels, by brute force over the boundary edges.
fn truth(p: DVec2, mask: &[bool], w: usize, h: usize, pixel: f64, edges: &[(DVec2, DVec2)]) -> f64 {
    let q = DVec2::new(p.x / pixel + 0.5 * w as f64, 0.5 * h as f64 - p.y / pixel);
    let d = edges
        .iter()
        .map(|&e| segment_distance(q, e))
        .fold(f64::INFINITY, f64::min)
        * pixel;
    let (i, j) = (q.x.floor(), q.y.floor());
    let inside = i >= 0.0
        && j >= 0.0
        && (i as usize) < w
        && (j as usize) < h
        && mask[j as usize * w + i as usize];
    if inside {
        -d
    } else {
        d
    }
}

const W: usize = 23;
const H: usize = 17;
const PIXEL: f64 = 0.125;

fn field() -> (ImageField, Vec<bool>, Vec<(DVec2, DVec2)>) {
    let mask = test_mask(W, H, &mut Rng(0x2545_f491_4f6c_dd1d));
    let edges = boundary_edges(&mask, W, H);
    let f = ImageField::from_mask(&mask, W as u32, H as u32, PIXEL as f32, "test mask").unwrap();
    (f, mask, edges)
}

fn centre(i: usize, j: usize) -> DVec2 {
    DVec2::new(
        (i as f64 + 0.5 - 0.5 * W as f64) * PIXEL,
        (0.5 * H as f64 - j as f64 - 0.5) * PIXEL,
    )
}

#[test]
fn pixel_centres_hold_the_exact_signed_distance_to_the_mask() {
    let (f, mask, edges) = field();
    let shape = Shape::image(f.clone());
    let tape = Tape::new(&shape).unwrap();
    let mut ev = ScalarEvaluator::new(&tape);
    for j in 0..H {
        for i in 0..W {
            let c = centre(i, j);
            let want = truth(c, &mask, W, H, PIXEL, &edges);
            let got = f64::from(ev.eval(c.x as f32, c.y as f32, 7.0));
            assert!(
                (got - want).abs() < 1e-4,
                "pixel ({i}, {j}): {got} vs {want}"
            );
            assert_eq!(got < 0.0, mask[j * W + i]);
        }
    }
}

/// Bilinear interpolation of the brute-force samples, continued outside the
/// centres' box by the distance to it.
fn interpolated(p: DVec2, samples: &[f64]) -> f64 {
    let u = p.x / PIXEL + 0.5 * W as f64 - 0.5;
    let v = 0.5 * H as f64 - 0.5 - p.y / PIXEL;
    let (cu, cv) = (u.clamp(0.0, (W - 1) as f64), v.clamp(0.0, (H - 1) as f64));
    let (i, j) = (
        (cu.floor() as usize).min(W - 2),
        (cv.floor() as usize).min(H - 2),
    );
    let (fx, fy) = (cu - i as f64, cv - j as f64);
    let s = |a: usize, b: usize| samples[b * W + a];
    let value = s(i, j) * (1.0 - fx) * (1.0 - fy)
        + s(i + 1, j) * fx * (1.0 - fy)
        + s(i, j + 1) * (1.0 - fx) * fy
        + s(i + 1, j + 1) * fx * fy;
    value + (u - cu).hypot(v - cv) * PIXEL
}

#[test]
fn between_centres_the_field_is_bilinear_and_near_the_distance() {
    let (f, mask, edges) = field();
    let samples: Vec<f64> = (0..H)
        .flat_map(|j| (0..W).map(move |i| (i, j)))
        .map(|(i, j)| truth(centre(i, j), &mask, W, H, PIXEL, &edges))
        .collect();
    let mut rng = Rng(7);
    let half = DVec2::new(W as f64, H as f64) * PIXEL * 0.5;
    let mut worst_error = 0.0f64;
    for n in 0..3000 {
        // Mostly over the picture, some beyond it.
        let reach = if n % 4 == 0 { 1.6 } else { 1.0 };
        let p = DVec2::new(rng.next() * 2.0 - 1.0, rng.next() * 2.0 - 1.0) * half * reach;
        let got = f64::from(f.value(Vec3::new(p.x as f32, p.y as f32, 0.0)));
        let want = interpolated(p, &samples);
        assert!((got - want).abs() < 1e-4, "{p}: {got} vs bilinear {want}");
        let inner = p.abs().cmple(half - DVec2::splat(0.5 * PIXEL)).all();
        if inner {
            let d = truth(p, &mask, W, H, PIXEL, &edges);
            worst_error = worst_error.max((got - d).abs());
        }
    }
    let stated = std::f64::consts::SQRT_2 / 2.0 * PIXEL;
    assert!(
        worst_error <= stated + 1e-4,
        "error {worst_error} > √2/2 pixel {stated}"
    );
    assert!(
        worst_error > 0.05 * PIXEL,
        "the samples never left the centres ({worst_error})"
    );
}

#[test]
fn sampled_lipschitz_ratios_stay_under_root_two() {
    let (f, _, _) = field();
    let shape = Shape::image(f.clone());
    assert_eq!(shape.exactness(), Exactness::Field);
    assert_eq!(shape.lipschitz(), IMAGE_LIPSCHITZ);
    assert!(shape.is_planar());
    let b = shape.bounds();
    assert_eq!(b.max.x, (W as f64 * PIXEL * 0.5) as f32);
    assert_eq!(b.max.y, (H as f64 * PIXEL * 0.5) as f32);
    let mut rng = Rng(99);
    let half = DVec2::new(W as f64, H as f64) * PIXEL * 0.6;
    let mut worst = 0.0f64;
    for _ in 0..20000 {
        let a = DVec2::new(rng.next() * 2.0 - 1.0, rng.next() * 2.0 - 1.0) * half;
        let step = PIXEL * (0.02 + 2.0 * rng.next());
        let angle = rng.next() * std::f64::consts::TAU;
        let b = a + DVec2::new(angle.cos(), angle.sin()) * step;
        let fa = f64::from(f.value(Vec3::new(a.x as f32, a.y as f32, 0.0)));
        let fb = f64::from(f.value(Vec3::new(b.x as f32, b.y as f32, 0.0)));
        worst = worst.max((fa - fb).abs() / (a - b).length());
    }
    let l = f64::from(IMAGE_LIPSCHITZ);
    assert!(worst <= l * 1.001 + 1e-4, "ratio {worst} > {l}");
    assert!(worst > 0.9, "the samples never tested the bound ({worst})");
}

#[test]
fn ranges_and_gradients_hold_what_sampling_finds() {
    let (f, _, _) = field();
    let mut rng = Rng(3);
    for _ in 0..300 {
        let c = DVec2::new(rng.next() * 4.0 - 2.0, rng.next() * 3.0 - 1.5);
        let r = DVec2::new(rng.next(), rng.next()) * 0.6;
        let region = Aabb {
            min: Vec3::new((c.x - r.x) as f32, (c.y - r.y) as f32, -1.0),
            max: Vec3::new((c.x + r.x) as f32, (c.y + r.y) as f32, 1.0),
        };
        let (lo, hi) = f.range(&region);
        for _ in 0..20 {
            let p = Vec3::new(
                (c.x + r.x * (2.0 * rng.next() - 1.0)) as f32,
                (c.y + r.y * (2.0 * rng.next() - 1.0)) as f32,
                0.0,
            );
            let v = f.value(p);
            assert!(
                lo <= v && v <= hi,
                "{v} outside [{lo}, {hi}] over {region:?}"
            );
        }
    }
    // The gradient is that of the interpolant, away from cell edges.
    for _ in 0..300 {
        let p = Vec3::new(
            rng.next() as f32 * 4.0 - 2.0,
            rng.next() as f32 * 3.0 - 1.5,
            0.0,
        );
        let (_, g) = f.value_gradient(p);
        let e = 1e-4;
        let dx = (f.value(p + Vec3::X * e) - f.value(p - Vec3::X * e)) / (2.0 * e);
        let dy = (f.value(p + Vec3::Y * e) - f.value(p - Vec3::Y * e)) / (2.0 * e);
        let cell = |x: f32, n: usize| {
            let u = x / PIXEL as f32 + 0.5 * n as f32 - 0.5;
            (u - u.round()).abs() < 0.01
        };
        if !(cell(p.x, W) || cell(-p.y, H)) {
            assert!(
                (dx - g.x).abs() < 2e-2 && (dy - g.y).abs() < 2e-2,
                "{p}: ({dx}, {dy}) vs {g}"
            );
        }
    }
}

fn write_png(path: &std::path::Path, w: u32, h: u32, luma_alpha: impl Fn(u32, u32) -> [u8; 2]) {
    let img = image::ImageBuffer::from_fn(w, h, |x, y| image::LumaA(luma_alpha(x, y)));
    img.save_with_format(path, image::ImageFormat::Png).unwrap();
}

#[test]
fn pngs_are_thresholded_by_brightness_and_alpha() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mask.png");
    // Left half white and opaque, right half white but transparent, a grey
    // column in the middle of the left half.
    write_png(&path, 8, 4, |x, _| match x {
        2 => [100, 255],
        0..=3 => [255, 255],
        _ => [255, 0],
    });
    let f = ImageField::read(&path, ImageSize::Width(8.0), 0.5, false).unwrap();
    let inside = |x: f32| f.value(Vec3::new(x, 0.5, 0.0)) < 0.0;
    // Pixel centres at x = -3.5 .. 3.5; column 2 (x = -1.5) is grey (0.39).
    assert_eq!(
        [-3.5, -2.5, -1.5, -0.5, 0.5, 1.5].map(inside),
        [true, true, false, true, false, false]
    );
    let low = ImageField::read(&path, ImageSize::Width(8.0), 0.3, false).unwrap();
    assert!(low.value(Vec3::new(-1.5, 0.5, 0.0)) < 0.0);
    let inverted = ImageField::read(&path, ImageSize::Height(2.0), 0.5, true).unwrap();
    assert_eq!(inverted.pixel(), 0.5);
    assert!(inverted.value(Vec3::new(0.75, 0.0, 0.0)) < 0.0);
    assert!(inverted.value(Vec3::new(-1.75, 0.0, 0.0)) > 0.0);
}

#[test]
fn bad_files_and_parameters_are_errors_that_name_them() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("none.png");
    let e = ImageField::read(&missing, ImageSize::Height(1.0), 0.5, false).unwrap_err();
    assert!(e.to_string().contains("none.png"), "{e}");
    let junk = dir.path().join("junk.png");
    std::fs::write(&junk, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let e = ImageField::read(&junk, ImageSize::Height(1.0), 0.5, false).unwrap_err();
    assert!(
        e.to_string()
            .contains("junk.png is not a readable PNG image"),
        "{e}"
    );
    let black = dir.path().join("black.png");
    write_png(&black, 4, 4, |_, _| [0, 255]);
    let e = ImageField::read(&black, ImageSize::Height(1.0), 0.5, false).unwrap_err();
    assert!(e.to_string().contains("no pixel is inside"), "{e}");
    for t in [-0.1, 1.5, f32::NAN] {
        assert!(ImageField::read(&black, ImageSize::Height(1.0), t, true).is_err());
    }
    assert!(ImageField::read(&black, ImageSize::Width(-1.0), 0.5, true).is_err());
}

#[test]
fn scene_files_and_shape_bytes_carry_images() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("m.png"), 6, 5, |x, y| {
        if (1..5).contains(&x) && (1..4).contains(&y) {
            [255, 255]
        } else {
            [0, 255]
        }
    });
    let text = r#"
[shape]
type = "image"
path = "m.png"
width = 3
"#;
    let scene = sdfray_scene::load_str(text, sdfray_scene::Format::Toml, dir.path()).unwrap();
    let direct =
        ImageField::read(&dir.path().join("m.png"), ImageSize::Width(3.0), 0.5, false).unwrap();
    let p = Vec3::new(0.3, -0.2, 5.0);
    assert_eq!(scene.shape.kind(), "image");
    let tape = Tape::new(&scene.shape).unwrap();
    let mut ev = ScalarEvaluator::new(&tape);
    assert_eq!(ev.eval(p.x, p.y, p.z), direct.value(p));
    // Shape bytes read back bit for bit.
    let bytes = sdfray_shape::wire::encode(&scene.shape).unwrap();
    let back = sdfray_shape::wire::decode(&bytes).unwrap();
    let tape = Tape::new(&back).unwrap();
    let mut ev = ScalarEvaluator::new(&tape);
    assert_eq!(ev.eval(p.x, p.y, p.z).to_bits(), direct.value(p).to_bits());
    // Errors name the node and the file.
    let e = sdfray_scene::load_str(
        "[shape]\ntype = \"image\"\npath = \"gone.png\"\n",
        sdfray_scene::Format::Toml,
        dir.path(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("gone.png"), "{e}");
    let e = sdfray_scene::load_str(
        "[shape]\ntype = \"image\"\npath = \"m.png\"\nwidth = 1\nheight = 1\n",
        sdfray_scene::Format::Toml,
        dir.path(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("not both"), "{e}");
}

#[test]
fn image_nodes_are_written_back_with_their_file() {
    let dir = tempfile::tempdir().unwrap();
    write_png(&dir.path().join("m.png"), 6, 5, |x, y| {
        if (1..5).contains(&x) && (2..4).contains(&y) {
            [0, 255]
        } else {
            [255, 255]
        }
    });
    let text = "[shape]\ntype = \"translate\"\noffset = [0.5, 0, 0]\n[shape.shape]\ntype = \"image\"\npath = \"m.png\"\nheight = 2\nthreshold = 0.4\ninvert = true\n";
    let scene = sdfray_scene::load_str(text, sdfray_scene::Format::Toml, dir.path()).unwrap();
    // Read directly too: both remember the file and how it was read.
    let direct =
        ImageField::read(&dir.path().join("m.png"), ImageSize::Height(2.0), 0.4, true).unwrap();
    let origin = direct.origin().unwrap();
    assert!(origin.path.is_absolute() && origin.path.ends_with("m.png"));
    for shape in [
        scene.shape.clone(),
        Shape::image(direct.clone())
            .translate(Vec3::new(0.5, 0.0, 0.0))
            .unwrap(),
    ] {
        let desc = sdfray_scene::ShapeDesc::describe(&shape).unwrap();
        let written = sdfray_scene::SceneFile::new(desc).to_toml_string().unwrap();
        assert!(
            written.contains("invert = true") && written.contains("height = 2"),
            "{written}"
        );
        // Read back from elsewhere (the file named by its absolute path,
        // so its folder must be allowed).
        let elsewhere = tempfile::tempdir().unwrap();
        let refused =
            sdfray_scene::load_str(&written, sdfray_scene::Format::Toml, elsewhere.path());
        assert!(refused.is_err());
        let back = sdfray_scene::load_str_allowing(
            &written,
            sdfray_scene::Format::Toml,
            elsewhere.path(),
            &[dir.path().to_path_buf()],
        )
        .unwrap();
        let (t0, t1) = (Tape::new(&shape).unwrap(), Tape::new(&back.shape).unwrap());
        let (mut e0, mut e1) = (ScalarEvaluator::new(&t0), ScalarEvaluator::new(&t1));
        for p in [
            Vec3::new(0.3, -0.2, 5.0),
            Vec3::new(1.9, 0.7, 0.0),
            Vec3::ZERO,
        ] {
            assert_eq!(
                e0.eval(p.x, p.y, p.z).to_bits(),
                e1.eval(p.x, p.y, p.z).to_bits()
            );
        }
    }
    // A mask made from values names no file: refused, saying so.
    let mask =
        ImageField::from_mask(&[true, false, true, true], 2, 2, 0.5, "a numpy array").unwrap();
    let e = sdfray_scene::ShapeDesc::describe(&Shape::image(mask))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("made from values") && e.contains("a numpy array"),
        "{e}"
    );
}
