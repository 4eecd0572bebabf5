//! The render pipeline: check, compile, trace, shade, gather statistics.

use crate::shade::{Counts, Out, Scene, Scratch};
use crate::stats::{SettingsUsed, Stats};
use crate::{
    check_size, check_spp, ColorParts, NoProgress, Progress, RenderError, RenderOptions, Rendered,
    UpAxis,
};
use rayon::prelude::*;
use sdfray_shape::Shape;
use sdfray_tape::Tape;
use sdfray_trace::{
    trace_image_detailed, Camera, NormalMethod, Outcome, RayResult, TraceError, Watch,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Pixels shaded together (one job of a worker thread).
const CHUNK: usize = 1024;

/// A render's progress as the tracer's watch.
struct Watched<'a>(&'a dyn Progress);

impl Watch for Watched<'_> {
    fn done(&self, rays: u64) {
        self.0.advance(rays);
    }
    fn stop(&self) -> bool {
        self.0.stop()
    }
}

/// Renders `shape` seen by `camera`.
pub fn render(
    shape: &Shape,
    camera: &Camera,
    opts: &RenderOptions,
) -> Result<Rendered, RenderError> {
    render_with_progress(shape, camera, opts, &NoProgress)
}

/// [`render`], reporting its stages (`"tracing"`, then `"shading"` in chunks)
/// to `progress`.
pub fn render_with_progress(
    shape: &Shape,
    camera: &Camera,
    opts: &RenderOptions,
    progress: &dyn Progress,
) -> Result<Rendered, RenderError> {
    render_impl(shape, camera, opts, progress, None)
}

/// What a tracer outside this crate (the GPU's) found for a camera image:
/// one result per pixel (row-major) and, when asked for, the field's exact
/// gradient at each hit (zero elsewhere).
#[derive(Debug, Clone)]
pub struct ExternalTrace {
    pub rays: Vec<sdfray_trace::RayResult>,
    pub gradients: Option<Vec<glam::Vec3>>,
}

/// A tracer outside this crate: given the tape, the camera frame, the
/// tracer settings, the cone pre-pass's tile size (if any) and whether
/// gradients are wanted, the traced image.
pub trait ImageTracer {
    /// Where it runs, for the statistics (`"cpu"`, `"gpu: <adapter>"`).
    fn device(&self) -> String;
    fn trace(
        &self,
        tape: &Tape,
        frame: &sdfray_trace::CameraFrame,
        settings: &sdfray_trace::Settings,
        cone_tile: Option<u32>,
        gradients: bool,
    ) -> Result<ExternalTrace, RenderError>;
}

/// [`render_with_progress`] with the rays traced by `tracer` (the GPU's)
/// instead of this crate's tracers; shading, statistics and files are the
/// same. There is no spatial pruning on this path: the statistics record
/// the settings without it. The cone pre-pass is the tracer's to run.
pub fn render_with_tracer(
    shape: &Shape,
    camera: &Camera,
    opts: &RenderOptions,
    progress: &dyn Progress,
    tracer: &dyn ImageTracer,
) -> Result<Rendered, RenderError> {
    render_impl(shape, camera, opts, progress, Some(tracer))
}

fn render_impl(
    shape: &Shape,
    camera: &Camera,
    opts: &RenderOptions,
    progress: &dyn Progress,
    tracer: Option<&dyn ImageTracer>,
) -> Result<Rendered, RenderError> {
    let start = Instant::now();
    // Check everything before allocating anything image-sized.
    let (width, height) = (opts.width, opts.height);
    check_size(width, height)?;
    // Several samples per pixel: an `side × side` grid of sub-pixel centres,
    // which are the pixel centres of a frame `side` times as fine.
    let side = check_spp(width, height, opts.spp)?;
    opts.settings.validate()?;
    opts.shading.validate()?;
    if let Some(tile) = opts.cone_tile {
        if tile == 0 || tile > 256 {
            return Err(RenderError::InvalidOption(format!(
                "cone tile must be in 1..=256 pixels, not {tile}"
            )));
        }
    }
    let mut frame = camera.frame(width * side, height * side)?;
    let (width, height) = match opts.window {
        None => (width, height),
        Some(window) => {
            // The tracer's tiles are `tile` samples a side, so in pixels a
            // window must be aligned to `tile / gcd(tile, side)`.
            let tile = opts.tile().map(|t| t / gcd(t, side));
            window.check(width, height, tile)?;
            frame = frame.window(
                window.x * side,
                window.y * side,
                window.width * side,
                window.height * side,
            )?;
            (window.width, window.height)
        }
    };
    let tape = Tape::new(shape)?;
    let parts = ColorParts::new(shape)?;

    progress.stage("tracing", u64::from(frame.width) * u64::from(frame.height));
    let trace_start = Instant::now();
    // Exact gradients at the hits serve dual-number normals and the local
    // scale of general fields; pruning evaluates them with its short tapes.
    let want_gradients =
        opts.normals == NormalMethod::Dual || tape.exactness() == sdfray_shape::Exactness::Field;
    let mut used = opts.settings.clone();
    let (rays, pruned, gradients, tape_lengths) = match tracer {
        None => {
            let traced = trace_image_detailed(
                &tape,
                &frame,
                &opts.settings,
                opts.cone_tile,
                want_gradients,
                &Watched(progress),
            )?;
            (
                traced.rays,
                traced.prune,
                traced.gradients,
                traced.tape_lengths,
            )
        }
        Some(tracer) => {
            used.prune.clear();
            let traced = tracer.trace(&tape, &frame, &used, opts.cone_tile, want_gradients)?;
            progress.advance(u64::from(frame.width) * u64::from(frame.height));
            (traced.rays, None, traced.gradients, None)
        }
    };
    // Without pruning every traced ray ran the full tape.
    let tape_len = tape_lengths.unwrap_or_else(|| {
        rays.iter()
            .map(|r| if r.evals > 0 { tape.len() as u32 } else { 0 })
            .collect()
    });
    let trace_ms = trace_start.elapsed().as_secs_f64() * 1e3;

    let shade_start = Instant::now();
    let (lipschitz, _) = opts.settings.effective_lipschitz(&tape);
    let scene = Scene::new(
        &tape,
        &frame,
        &parts,
        &opts.shading,
        opts.normals,
        opts.settings.t_max,
        opts.settings.eps,
        lipschitz,
        opts.shading.up.map_or(camera.up, UpAxis::vector),
        (camera.look_at - camera.position).length(),
    );
    // Zeroed buffers, mapped in as the shading threads write them.
    let n = rays.len();
    let mut depth = vec![0.0f32; n];
    let mut normal = vec![[0.0f32; 3]; n];
    let mut rgb = vec![[0.0f32; 3]; n];
    let counts = Counts::default();
    progress.stage("shading", rays.len().div_ceil(CHUNK) as u64);
    let skipped = AtomicBool::new(false);
    // One scratch per worker thread, made on its first chunk and kept: the
    // chunks then allocate nothing.
    let scratches: Vec<Mutex<Option<Scratch>>> = (0..rayon::current_num_threads().max(1))
        .map(|_| Mutex::new(None))
        .collect();
    depth
        .par_chunks_mut(CHUNK)
        .zip(normal.par_chunks_mut(CHUNK))
        .zip(rgb.par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(chunk, ((depth, normal), rgb))| {
            if progress.stop() {
                skipped.store(true, Ordering::Relaxed);
                return;
            }
            let slot = rayon::current_thread_index().unwrap_or(0) % scratches.len();
            let mut guard = scratches[slot].lock().unwrap_or_else(|e| e.into_inner());
            let scratch = guard.get_or_insert_with(|| Scratch::new(&tape, &parts));
            let (first, len) = (chunk * CHUNK, depth.len());
            scene.shade_chunk(
                scratch,
                first,
                &rays[first..first + len],
                gradients.as_ref().map(|g| &g[first..first + len]),
                Out { depth, normal, rgb },
                &counts,
            );
            progress.advance(1);
        });
    if skipped.into_inner() {
        return Err(TraceError::Cancelled.into());
    }
    let shade_ms = shade_start.elapsed().as_secs_f64() * 1e3;

    let settings = SettingsUsed::new(
        &used,
        &tape,
        frame.pixel_radius(),
        opts.cone_tile,
        opts.normals,
        opts.shading.shadows,
        opts.shading.ambient_occlusion,
    );
    let mut stats = Stats::from_rays(width, height, &rays, &tape, settings);
    stats.settings.spp = opts.spp;
    stats.prune = pruned.as_ref().map(crate::stats::PruneReport::from);
    if let Some(tracer) = tracer {
        stats.device = tracer.device();
    }
    stats.normal_evals = counts.normal.load(Ordering::Relaxed);
    stats.shadow_evals = counts.shadow.load(Ordering::Relaxed);
    stats.ao_evals = counts.ao.load(Ordering::Relaxed);
    stats.color_evals = counts.color.load(Ordering::Relaxed);
    stats.gradient_evals = counts.gradient.load(Ordering::Relaxed);
    stats.color_parts = parts.len();
    stats.color_parts_dropped = parts.dropped();
    stats.trace_ms = trace_ms;
    stats.shade_ms = shade_ms;
    stats.time_ms = start.elapsed().as_secs_f64() * 1e3;

    if side == 1 {
        return Ok(Rendered {
            width,
            height,
            depth,
            normal,
            rgb,
            iterations: rays.iter().map(|r| r.iterations).collect(),
            evals: rays.iter().map(|r| r.evals).collect(),
            bound_evals: rays.iter().map(|r| r.bound_evals).collect(),
            outcome: rays.iter().map(|r| r.outcome as u8).collect(),
            coverage: rays
                .iter()
                .map(|r| if r.outcome == Outcome::Hit { 1.0 } else { 0.0 })
                .collect(),
            tape_len,
            stats,
        });
    }
    let samples = Out {
        depth: &mut depth,
        normal: &mut normal,
        rgb: &mut rgb,
    };
    Ok(gather(
        width, height, side, &samples, &rays, &tape_len, stats,
    ))
}

/// The greatest common divisor of `a` and `b`.
fn gcd(mut a: u32, mut b: u32) -> u32 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// Outcomes in the order a pixel of several samples takes them: the first
/// that one of its samples had.
const OUTCOME_RANK: [Outcome; 4] = [
    Outcome::Hit,
    Outcome::Invalid,
    Outcome::Exhausted,
    Outcome::Miss,
];

/// One pixel gathered from its samples.
#[derive(Clone, Copy)]
struct Gathered {
    depth: f32,
    normal: [f32; 3],
    rgb: [f32; 3],
    iterations: u32,
    evals: u32,
    bound_evals: u32,
    outcome: u8,
    coverage: f32,
    tape_len: u32,
}

/// Gathers the `side × side` samples of each pixel (row-major in a frame
/// `side` times as wide and high) into the pixel.
fn gather(
    width: u32,
    height: u32,
    side: u32,
    samples: &Out<'_>,
    rays: &[RayResult],
    tape_len: &[u32],
    stats: crate::Stats,
) -> Rendered {
    let (w, side) = (width as usize, side as usize);
    let sw = w * side;
    let weight = 1.0 / (side * side) as f32;
    let one = |i: usize| {
        let (px, py) = (i % w, i / w);
        let mut g = Gathered {
            depth: f32::INFINITY,
            normal: [0.0; 3],
            rgb: [0.0; 3],
            iterations: 0,
            evals: 0,
            bound_evals: 0,
            outcome: 0,
            coverage: 0.0,
            tape_len: 0,
        };
        let (mut hits, mut rank) = (0u32, OUTCOME_RANK.len() - 1);
        for sy in 0..side {
            let row = (py * side + sy) * sw + px * side;
            for j in row..row + side {
                let r = &rays[j];
                for (c, v) in g.rgb.iter_mut().zip(samples.rgb[j]) {
                    *c += v;
                }
                if r.outcome == Outcome::Hit {
                    hits += 1;
                    if samples.depth[j] < g.depth {
                        g.depth = samples.depth[j];
                        g.normal = samples.normal[j];
                    }
                }
                if let Some(k) = OUTCOME_RANK.iter().position(|&o| o == r.outcome) {
                    rank = rank.min(k);
                }
                g.iterations = g.iterations.saturating_add(r.iterations);
                g.evals = g.evals.saturating_add(r.evals);
                g.bound_evals = g.bound_evals.saturating_add(r.bound_evals);
                g.tape_len = g.tape_len.max(tape_len[j]);
            }
        }
        g.rgb = g.rgb.map(|c| (c * weight).min(1.0));
        g.coverage = hits as f32 * weight;
        g.outcome = OUTCOME_RANK[rank] as u8;
        g
    };
    let pixels: Vec<Gathered> = (0..w * height as usize).into_par_iter().map(one).collect();
    Rendered {
        width,
        height,
        depth: pixels.iter().map(|p| p.depth).collect(),
        normal: pixels.iter().map(|p| p.normal).collect(),
        rgb: pixels.iter().map(|p| p.rgb).collect(),
        iterations: pixels.iter().map(|p| p.iterations).collect(),
        evals: pixels.iter().map(|p| p.evals).collect(),
        bound_evals: pixels.iter().map(|p| p.bound_evals).collect(),
        outcome: pixels.iter().map(|p| p.outcome).collect(),
        coverage: pixels.iter().map(|p| p.coverage).collect(),
        tape_len: pixels.iter().map(|p| p.tape_len).collect(),
        stats,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Quantity;
    use glam::Vec3;
    use sdfray_trace::Method;

    fn scene() -> Shape {
        let ball = Shape::sphere(1.0)
            .unwrap()
            .color(Vec3::new(0.8, 0.2, 0.1))
            .unwrap();
        let cube = Shape::round_box(Vec3::splat(1.2), 0.1)
            .unwrap()
            .translate(Vec3::new(1.8, -0.4, 0.0))
            .unwrap();
        let floor = Shape::plane(Vec3::Y, -1.0).unwrap();
        ball.smooth_union(&cube, 0.2).unwrap().union(&floor)
    }

    fn camera() -> Camera {
        Camera {
            position: Vec3::new(1.0, 1.5, 5.0),
            look_at: Vec3::new(0.5, -0.2, 0.0),
            up: Vec3::Y,
            fov: 45.0,
            projection: sdfray_trace::Projection::Perspective,
        }
    }

    #[test]
    fn same_image_with_one_or_two_threads() {
        let opts = RenderOptions::new(96, 64);
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| render(&scene(), &camera(), &opts).unwrap())
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a.shaded(), b.shaded());
        assert_eq!(a.rgb, b.rgb);
        assert_eq!(a.normal, b.normal);
        assert_eq!(a.evals, b.evals);
        assert_eq!(
            a.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
            b.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(a.stats.shadow_evals, b.stats.shadow_evals);
    }

    /// Renders the windows of `tile` pixels that cover a `w × h` image and
    /// checks that each holds the whole render's pixels, bit for bit.
    fn windows_match_the_whole(mut opts: RenderOptions, tile: u32) {
        let whole = render(&scene(), &camera(), &opts).unwrap();
        let (w, h) = (opts.width, opts.height);
        for y in (0..h).step_by(tile as usize) {
            for x in (0..w).step_by(tile as usize) {
                opts.window = Some(crate::Window {
                    x,
                    y,
                    width: tile.min(w - x),
                    height: tile.min(h - y),
                });
                let part = render(&scene(), &camera(), &opts).unwrap();
                for row in 0..part.height {
                    let at = |r: &Rendered, i: usize| {
                        (
                            r.rgb[i],
                            r.normal[i],
                            r.depth[i].to_bits(),
                            r.evals[i],
                            r.iterations[i],
                        )
                    };
                    for col in 0..part.width {
                        let i = ((y + row) * w + x + col) as usize;
                        let j = (row * part.width + col) as usize;
                        assert_eq!(
                            at(&whole, i),
                            at(&part, j),
                            "pixel ({}, {})",
                            x + col,
                            y + row
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn windows_aligned_to_the_tiles_render_the_whole_images_pixels() {
        // Pruned (64-pixel top tiles), with shadows: windows of 64 and 128.
        let opts = RenderOptions::new(150, 100);
        windows_match_the_whole(opts.clone(), 64);
        windows_match_the_whole(opts.clone(), 128);
        // The cone pre-pass, 8-pixel tiles.
        let mut cone = RenderOptions::new(50, 30);
        cone.cone_tile = Some(8);
        windows_match_the_whole(cone, 16);
    }

    #[test]
    fn windows_off_the_tiles_or_outside_the_image_are_refused() {
        let mut opts = RenderOptions::new(150, 100);
        let window = |x, y, width, height| crate::Window {
            x,
            y,
            width,
            height,
        };
        for (w, needle) in [
            (
                window(32, 0, 64, 64),
                "not aligned to the tracer's 64-pixel tiles",
            ),
            (window(0, 0, 100, 64), "not aligned"),
            (window(128, 64, 23, 36), "lie inside the 150x100 image"),
            (window(0, 0, 0, 64), "at least 1x1"),
        ] {
            opts.window = Some(w);
            let e = render(&scene(), &camera(), &opts).unwrap_err().to_string();
            assert!(e.contains(needle), "{w:?}: {e}");
        }
        // Reaching the right and bottom edges is fine.
        opts.window = Some(window(128, 64, 22, 36));
        assert_eq!(
            render(&scene(), &camera(), &opts).unwrap().rgb.len(),
            22 * 36
        );
    }

    #[test]
    fn depth_of_a_sphere_is_the_ray_parameter() {
        let shape = Shape::sphere(1.0).unwrap();
        let cam = Camera::default(); // at (0, 0, 4) looking at the origin
        let mut opts = RenderOptions::new(40, 30);
        opts.settings.eps = 1e-5;
        let img = render(&shape, &cam, &opts).unwrap();
        let frame = cam.frame(40, 30).unwrap();
        let mut hits = 0;
        for y in 0..30 {
            for x in 0..40 {
                let d = frame.pixel_direction(x, y);
                let o = cam.position;
                // |o + t d| = 1: t² + 2 (o·d) t + |o|² − 1 = 0.
                let b = o.dot(d);
                let disc = b * b - (o.length_squared() - 1.0);
                let i = (y * 40 + x) as usize;
                if disc > 1e-3 {
                    let t = -b - disc.sqrt();
                    assert!(
                        (img.depth[i] - t).abs() < 1e-3,
                        "pixel {x},{y}: {} vs {t}",
                        img.depth[i]
                    );
                    let n = Vec3::from(img.normal[i]);
                    assert!((n - (o + d * t)).length() < 1e-2);
                    hits += 1;
                } else if disc < -1e-3 {
                    assert_eq!(img.depth[i], f32::INFINITY);
                    assert_eq!(img.normal[i], [0.0; 3]);
                }
            }
        }
        assert!(hits > 100);
        let s = &img.stats;
        assert_eq!(s.hits + s.misses + s.exhausted + s.invalid, 1200);
        assert!(s.evals.mean <= s.evals.max as f64);
        assert_eq!(s.normal_evals, s.hits);
    }

    #[test]
    fn tracing_reports_progress_per_group_of_rays() {
        use std::sync::Mutex;
        #[derive(Default)]
        struct Log(Mutex<Vec<(&'static str, u64, u64)>>);
        impl Progress for Log {
            fn stage(&self, name: &'static str, total: u64) {
                self.0.lock().unwrap().push((name, total, 0));
            }
            fn advance(&self, amount: u64) {
                if let Some(last) = self.0.lock().unwrap().last_mut() {
                    last.2 += amount;
                }
            }
        }
        let log = Log::default();
        let mut opts = RenderOptions::new(100, 90);
        opts.settings.packet = 64; // groups of 1,024 rays: several updates
        render_with_progress(&scene(), &camera(), &opts, &log).unwrap();
        let log = log.0.into_inner().unwrap();
        assert_eq!(log[0], ("tracing", 9000, 9000), "{log:?}");
        assert_eq!(log[1].0, "shading");
        assert_eq!(log[1].1, log[1].2);
    }

    #[test]
    fn a_progress_that_stops_cancels_every_path() {
        use std::sync::atomic::AtomicU64;
        /// Stops once `after` units of work are done.
        struct StopAfter {
            after: u64,
            seen: AtomicU64,
        }
        impl Progress for StopAfter {
            fn advance(&self, amount: u64) {
                self.seen.fetch_add(amount, Ordering::Relaxed);
            }
            fn stop(&self) -> bool {
                self.seen.load(Ordering::Relaxed) >= self.after
            }
        }
        let mut opts = RenderOptions::new(200, 150);
        opts.settings.packet = 64;
        for (prune, cone) in [(true, None), (false, None), (false, Some(8))] {
            if !prune {
                opts.settings.prune.clear();
            }
            opts.cone_tile = cone;
            // Stopping during tracing, during shading, and never.
            for after in [1, 30_000, u64::MAX] {
                let watch = StopAfter {
                    after,
                    seen: AtomicU64::new(0),
                };
                let got = render_with_progress(&scene(), &camera(), &opts, &watch);
                if after == u64::MAX {
                    assert!(got.is_ok(), "{prune} {cone:?}");
                } else {
                    assert!(
                        matches!(got, Err(RenderError::Trace(TraceError::Cancelled))),
                        "{prune} {cone:?} {after}: {:?}",
                        got.map(|_| ())
                    );
                    // Work stopped early: far fewer units than the whole.
                    assert!(watch.seen.into_inner() < 30_000 + 200 * 150 / 2);
                }
            }
        }
    }

    #[test]
    fn shading_switches_change_the_cost() {
        let mut opts = RenderOptions::new(48, 32);
        opts.shading.ambient_occlusion = true;
        let full = render(&scene(), &camera(), &opts).unwrap();
        assert!(full.stats.shadow_evals > 0 && full.stats.ao_evals > 0);
        assert_eq!(full.stats.color_parts, 1);
        assert!(full.stats.color_evals > 0);
        opts.shading.shadows = false;
        opts.shading.ambient_occlusion = false;
        let bare = render(&scene(), &camera(), &opts).unwrap();
        assert_eq!((bare.stats.shadow_evals, bare.stats.ao_evals), (0, 0));
        // The tracer is unaffected by shading.
        assert_eq!(full.evals, bare.evals);
        assert_ne!(full.rgb, bare.rgb);
    }

    #[test]
    fn shadows_darken_the_floor_under_the_ball() {
        let shape = Shape::sphere(0.5)
            .unwrap()
            .union(&Shape::plane(Vec3::Y, -1.0).unwrap());
        let cam = Camera {
            position: Vec3::new(0.0, 4.0, 0.01),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov: 60.0,
            projection: sdfray_trace::Projection::Perspective,
        };
        let mut opts = RenderOptions::new(64, 64);
        opts.shading.ambient_occlusion = false;
        opts.shading.lights = vec![crate::Light {
            kind: crate::LightKind::Directional {
                direction: Vec3::new(1.0, -1.0, 0.0),
            },
            color: Vec3::ONE,
            intensity: 1.0,
        }];
        let img = render(&shape, &cam, &opts).unwrap();
        let frame = cam.frame(64, 64).unwrap();
        // Floor points: one in the ball's shadow (the light travels along +x and
        // down at 45°, so the shadow is centred at x = 1), one far from it.
        let brightness_at = |p: Vec3| {
            let (mut best, mut best_d) = (0, f32::INFINITY);
            for i in 0..64 * 64 {
                let q =
                    cam.position + frame.pixel_direction(i % 64, i / 64) * img.depth[i as usize];
                let dd = (q - p).length();
                if dd < best_d {
                    best_d = dd;
                    best = i as usize;
                }
            }
            img.rgb[best].iter().sum::<f32>()
        };
        let shadowed = brightness_at(Vec3::new(1.0, -1.0, 0.0));
        let lit = brightness_at(Vec3::new(-1.2, -1.0, 1.2));
        assert!(shadowed < 0.6 * lit, "shadowed {shadowed}, lit {lit}");
    }

    /// A slab seen face-on through an orthographic camera, cut by a slanted
    /// edge: flat, unshadowed, in front of a flat background.
    fn edge_scene(theta: f32, offset: f32) -> (Shape, Camera, RenderOptions) {
        let edge = Shape::plane(Vec3::new(theta.cos(), theta.sin(), 0.0), offset).unwrap();
        let slab = Shape::cube(Vec3::new(8.0, 8.0, 1.0)).unwrap();
        let cam = Camera {
            position: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov: 45.0,
            projection: sdfray_trace::Projection::Orthographic { height: 2.0 },
        };
        let mut opts = RenderOptions::new(24, 16);
        opts.shading.shadows = false;
        opts.shading.specular = 0.0;
        opts.shading.background = crate::Background::Solid(Vec3::new(0.1, 0.2, 0.9));
        (slab.intersection(&edge, 0.0).unwrap(), cam, opts)
    }

    #[test]
    fn samples_per_pixel_cover_the_pixel_grid() {
        let (theta, offset) = (0.7f32, 0.13f32);
        let (shape, cam, mut opts) = edge_scene(theta, offset);
        let one = render(&shape, &cam, &opts).unwrap();
        assert!(one.coverage.iter().all(|&c| c == 0.0 || c == 1.0));
        let frame = cam.frame(24, 16).unwrap();
        let n = Vec3::new(theta.cos(), theta.sin(), 0.0);
        let (face, sky) = (
            one.rgb[one.coverage.iter().position(|&c| c == 1.0).unwrap()],
            [0.1f32, 0.2, 0.9],
        );
        let mut partial = 0;
        for side in [2u32, 3, 4] {
            opts.spp = side * side;
            let img = render(&shape, &cam, &opts).unwrap();
            assert_eq!((img.width, img.height), (24, 16));
            assert_eq!(img.stats.samples, 24 * 16 * u64::from(opts.spp));
            assert_eq!(img.stats.pixels, 24 * 16);
            assert_eq!(img.stats.settings.spp, opts.spp);
            for py in 0..16u32 {
                for px in 0..24u32 {
                    // The sub-pixel centres, from the image's own frame, and
                    // which of them lie inside the edge (x·n < offset).
                    let (mut inside, mut near) = (0u32, false);
                    for sy in 0..side {
                        for sx in 0..side {
                            let (o, _) = frame.ray_at(
                                px as f32 + (sx as f32 + 0.5) / side as f32,
                                py as f32 + (sy as f32 + 0.5) / side as f32,
                            );
                            let d = o.dot(n) - offset;
                            near |= d.abs() < 1e-3;
                            inside += u32::from(d < 0.0);
                        }
                    }
                    if near {
                        continue;
                    }
                    let i = (py * 24 + px) as usize;
                    let want = inside as f32 / opts.spp as f32;
                    assert_eq!(img.coverage[i], want, "pixel {px},{py} at {side}²");
                    // Linear colour is the coverage-weighted blend.
                    for c in 0..3 {
                        let blend = want * face[c] + (1.0 - want) * sky[c];
                        assert!((img.rgb[i][c] - blend).abs() < 1e-5, "{px},{py}");
                    }
                    assert_eq!(img.outcome[i] == 0, inside > 0);
                    assert_eq!(img.depth[i].is_finite(), inside > 0);
                    partial += usize::from(inside > 0 && inside < opts.spp);
                }
            }
            // Counts are summed over each pixel's samples.
            let total: u64 = img.evals.iter().map(|&e| u64::from(e)).sum();
            assert_eq!(total, img.stats.evals.sum);
            let total: u64 = img.iterations.iter().map(|&e| u64::from(e)).sum();
            assert_eq!(total, img.stats.iterations.sum);
        }
        assert!(partial > 20, "the edge crosses pixels: {partial}");
    }

    #[test]
    fn samples_per_pixel_must_be_a_square_and_fit() {
        let mut opts = RenderOptions::new(16, 16);
        for bad in [0, 2, 3, 5, 8, 65, 81, 100] {
            opts.spp = bad;
            let e = render(&scene(), &camera(), &opts).unwrap_err().to_string();
            assert!(e.contains("spp") && e.contains(&bad.to_string()), "{e}");
        }
        let mut opts = RenderOptions::new(8192, 8192);
        opts.spp = 4;
        let e = render(&scene(), &camera(), &opts).unwrap_err().to_string();
        assert!(e.contains("268435456 samples"), "{e}");
    }

    #[test]
    fn bad_sizes_fail_before_tracing() {
        let e = render(&scene(), &camera(), &RenderOptions::new(0, 10)).unwrap_err();
        assert!(matches!(e, RenderError::InvalidSize { .. }));
        let e = render(&scene(), &camera(), &RenderOptions::new(100_000, 100_000)).unwrap_err();
        assert!(matches!(e, RenderError::InvalidSize { .. }));
    }

    #[test]
    fn every_method_renders() {
        for m in Method::ALL {
            let mut opts = RenderOptions::new(24, 16);
            opts.settings.method = m;
            let img = render(&scene(), &camera(), &opts).unwrap();
            assert_eq!(img.stats.settings.method, m.name());
            assert!(img.stats.hits > 0);
            let map = img.steps_map(Quantity::Evals, crate::ColorMap::Viridis);
            assert!(map.height > 16 && map.width >= 24);
        }
    }
}
