//! Shading of hit points, one chunk of pixels at a time.
//!
//! For the hits of a chunk, in this order:
//! 1. normals (the methods of [`sdfray_trace::normals`], batched, with the
//!    same bits) with a finite-difference step of
//!    `max(footprint, 1e-5)`, the pixel's footprint at the hit (`2·pixel_radius·t`,
//!    or the pixel's size for orthographic cameras); where
//!    the chosen method gives no direction (a degenerate gradient), central
//!    differences are tried;
//! 2. colours from the coloured parts ([`crate::materials`]);
//! 3. soft shadows towards each light: a sphere march from just above the
//!    surface whose penumbra is the smallest `k·h/t` seen (Quilez, "soft
//!    shadows in raymarched SDFs", 2010), all shadow rays of the chunk
//!    marching together through the batch evaluator;
//! 4. ambient occlusion: five samples along the normal, each occluding by
//!    how much the field there falls short of the distance travelled
//!    (Quilez, "Rendering worlds with two triangles", 2008), scaled to the
//!    scene by the sample distance;
//! 5. Lambert diffuse per light, a hemispherical sky/ground ambient term
//!    times the occlusion, and a Blinn–Phong highlight; hits far away fade
//!    into the background.
//!
//! Every field value is divided by the shape's Lipschitz bound, so shadows
//! and occlusion measure distance also for fields that are no SDF; for
//! general fields (whose global bound can be orders of magnitude too large,
//! as for a thousand blobs) by the local gradient's length at the hit when
//! that is smaller. Every
//! pixel's result depends only on its own ray, never on how pixels are
//! grouped, which keeps images identical whatever the thread count.

use crate::materials::{ColorParts, LookupScratch};
use crate::{Background, LightKind, Shading};
use glam::Vec3;
use sdfray_eval::{BatchEvaluator, GradientBatchEvaluator};
use sdfray_shape::{Aabb, Exactness};
use sdfray_tape::Tape;
use sdfray_trace::{CameraFrame, NormalMethod, Outcome, RayResult};
use std::sync::atomic::{AtomicU64, Ordering};

/// Sky and ground colours of the ambient term (linear RGB).
const SKY_AMBIENT: Vec3 = Vec3::new(0.60, 0.70, 0.90);
const GROUND_AMBIENT: Vec3 = Vec3::new(0.40, 0.34, 0.28);
/// `x⁴⁸`, the highlight's falloff (exponent 48), by six multiplications
/// rather than `powf`.
fn highlight(x: f32) -> f32 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    let x16 = x8 * x8;
    x16 * x16 * x16
}
/// Ambient-occlusion samples.
const AO_SAMPLES: usize = 5;

/// The outputs of a chunk of pixels, one entry per pixel: the hit's depth
/// (`inf` on a miss), unit normal (zero on a miss) and linear colour. Every
/// pixel of a chunk is written by [`Scene::shade_chunk`], so the image-sized
/// buffers behind them can start as zeroed memory that the operating system
/// maps in lazily, page by page, on the shading threads.
pub(crate) struct Out<'a> {
    pub depth: &'a mut [f32],
    pub normal: &'a mut [[f32; 3]],
    pub rgb: &'a mut [[f32; 3]],
}

impl Out<'_> {
    fn len(&self) -> usize {
        self.depth.len()
    }

    fn miss(&mut self, k: usize, rgb: Vec3) {
        self.depth[k] = f32::INFINITY;
        self.normal[k] = [0.0; 3];
        self.rgb[k] = rgb.to_array();
    }

    fn hit(&mut self, k: usize, depth: f32, normal: Vec3, rgb: Vec3) {
        self.depth[k] = depth;
        self.normal[k] = normal.to_array();
        self.rgb[k] = rgb.to_array();
    }
}

/// Evaluation counts of the shading, summed over threads.
#[derive(Debug, Default)]
pub(crate) struct Counts {
    pub normal: AtomicU64,
    pub shadow: AtomicU64,
    pub ao: AtomicU64,
    pub color: AtomicU64,
    pub gradient: AtomicU64,
}

/// A light, resolved for shading.
#[derive(Debug, Clone, Copy)]
struct ShadeLight {
    kind: LightKind,
    /// Colour times intensity.
    radiance: Vec3,
    /// For a directional light, the unit direction towards it.
    towards: Vec3,
}

impl ShadeLight {
    fn new(kind: LightKind, radiance: Vec3) -> ShadeLight {
        let towards = match kind {
            LightKind::Directional { direction } => -direction.normalize(),
            LightKind::Point { .. } => Vec3::ZERO,
        };
        ShadeLight {
            kind,
            radiance,
            towards,
        }
    }

    /// Unit direction from `p` towards the light, and the distance to it.
    fn towards(&self, p: Vec3) -> (Vec3, f32) {
        match self.kind {
            LightKind::Directional { .. } => (self.towards, f32::INFINITY),
            LightKind::Point { position } => {
                let d = position - p;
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

/// Everything shading needs, shared by all threads.
pub(crate) struct Scene<'a> {
    pub frame: &'a CameraFrame,
    pub parts: &'a ColorParts,
    pub shading: &'a Shading,
    pub normals: NormalMethod,
    pub t_max: f32,
    pub eps: f32,
    /// The camera's up vector: the sky gradient's and the ambient term's "up".
    pub up: Vec3,
    pub ao_distance: f32,
    pub color_reach: f32,
    /// Where the horizon fade begins (it ends at `t_max`).
    fade_start: f32,
    inv_lipschitz: f32,
    /// Scale shadow and occlusion samples by the local gradient (general
    /// fields, whose global bound may be far too large) instead of the global bound.
    local_scale: bool,
    bounds: Aabb,
    lights: Vec<ShadeLight>,
}

/// Per-thread scratch space: the evaluators and every buffer a chunk needs,
/// kept between chunks so that shading allocates nothing once a thread's
/// buffers have grown to a chunk's size.
pub(crate) struct Scratch {
    batch: BatchEvaluator,
    gradient: GradientBatchEvaluator,
    lookup: LookupScratch,
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    out: Vec<f32>,
    hits: Hits,
}

/// The hits of a chunk and what shading computes for them, one entry per hit.
#[derive(Default)]
struct Hits {
    slot: Vec<usize>,
    dirs: Vec<Vec3>,
    ts: Vec<f32>,
    points: Vec<Vec3>,
    steps: Vec<f32>,
    values: Vec<f32>,
    gradients: Vec<Vec3>,
    normals: Vec<Vec3>,
    /// Hits whose normal is retried by central differences, their points,
    /// steps and new normals.
    retry: Vec<usize>,
    retry_points: Vec<Vec3>,
    retry_steps: Vec<f32>,
    retry_normals: Vec<Vec3>,
    facing: Vec<Vec3>,
    inv_lipschitz: Vec<f32>,
    colors: Vec<Vec3>,
    offsets: Vec<f32>,
    /// Light fraction per light and hit, light-major.
    shadow: Vec<f32>,
    shadow_rays: Vec<ShadowRay>,
    march_t: Vec<f32>,
    march_res: Vec<f32>,
    march_active: Vec<usize>,
    ao: Vec<f32>,
    plus: Vec<f32>,
}

impl Hits {
    fn clear(&mut self) {
        self.slot.clear();
        self.dirs.clear();
        self.ts.clear();
        self.points.clear();
        self.steps.clear();
    }
}

/// `v` holding `n` copies of `x`, reusing its storage.
fn refill<T: Copy>(v: &mut Vec<T>, n: usize, x: T) {
    v.clear();
    v.resize(n, x);
}

impl Scratch {
    pub fn new(tape: &Tape, parts: &ColorParts) -> Scratch {
        Scratch {
            batch: BatchEvaluator::new(tape),
            gradient: GradientBatchEvaluator::new(tape),
            lookup: LookupScratch::new(parts),
            xs: Vec::new(),
            ys: Vec::new(),
            zs: Vec::new(),
            out: Vec::new(),
            hits: Hits::default(),
        }
    }

    /// Evaluates the field at `points`.
    fn eval(&mut self, points: impl Iterator<Item = Vec3>) -> &[f32] {
        eval_into(
            &mut self.batch,
            [&mut self.xs, &mut self.ys, &mut self.zs],
            &mut self.out,
            points,
        )
    }
}

/// Evaluates the field at `points` with `batch`, through the coordinate
/// buffers `xyz`, into `out`.
fn eval_into<'o>(
    batch: &mut BatchEvaluator,
    [xs, ys, zs]: [&mut Vec<f32>; 3],
    out: &'o mut Vec<f32>,
    points: impl Iterator<Item = Vec3>,
) -> &'o [f32] {
    xs.clear();
    ys.clear();
    zs.clear();
    for p in points {
        xs.push(p.x);
        ys.push(p.y);
        zs.push(p.z);
    }
    refill(out, xs.len(), 0.0);
    batch.eval(xs, ys, zs, out);
    out
}

/// Finite-difference unit normals at `points` (steps `steps`) into `out`,
/// with the batch evaluator: the same bits as [`sdfray_trace::normals`],
/// whose scalar evaluator the batch one equals bit for bit.
fn difference_normals(
    scratch: &mut Scratch,
    method: NormalMethod,
    points: &[Vec3],
    steps: &[f32],
    plus: &mut Vec<f32>,
    out: &mut Vec<Vec3>,
) {
    let n = points.len();
    refill(out, n, Vec3::ZERO);
    let axes = [Vec3::X, Vec3::Y, Vec3::Z];
    match method {
        NormalMethod::Central => {
            for (a, &e) in axes.iter().enumerate() {
                let f = scratch.eval(points.iter().zip(steps).map(|(&p, &h)| p + e * h));
                plus.clear();
                plus.extend_from_slice(f);
                let f = scratch.eval(points.iter().zip(steps).map(|(&p, &h)| p - e * h));
                for ((g, &fp), &fm) in out.iter_mut().zip(plus.iter()).zip(f) {
                    g[a] = fp - fm;
                }
            }
        }
        NormalMethod::Forward => {
            let f0 = scratch.eval(points.iter().copied());
            plus.clear();
            plus.extend_from_slice(f0);
            for (a, &e) in axes.iter().enumerate() {
                let f = scratch.eval(points.iter().zip(steps).map(|(&p, &h)| p + e * h));
                for ((g, &fa), &f0) in out.iter_mut().zip(f).zip(plus.iter()) {
                    g[a] = fa - f0;
                }
            }
        }
        NormalMethod::Tetra => {
            for k in [
                Vec3::new(1.0, -1.0, -1.0),
                Vec3::new(-1.0, -1.0, 1.0),
                Vec3::new(-1.0, 1.0, -1.0),
                Vec3::ONE,
            ] {
                let f = scratch.eval(points.iter().zip(steps).map(|(&p, &h)| p + k * h));
                for (g, &v) in out.iter_mut().zip(f) {
                    *g += k * v;
                }
            }
        }
        NormalMethod::Dual => unreachable!("dual normals come from the gradients"),
    }
    for g in out.iter_mut() {
        *g = g.normalize_or_zero();
    }
}

/// A shadow ray: from `origin` along unit `dir` up to `t_end`.
#[derive(Debug, Clone, Copy)]
struct ShadowRay {
    origin: Vec3,
    dir: Vec3,
    t_end: f32,
    /// Smallest step, and the distance below which the ray is blocked.
    min_step: f32,
    /// Field to distance: one over the Lipschitz bound used.
    inv_lipschitz: f32,
    /// Output slot.
    slot: usize,
}

fn lerp(a: Vec3, b: Vec3, t: f32) -> Vec3 {
    a + (b - a) * t
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Where the ray `o + t·d` (t ≥ 0) leaves `bounds`, at most `t_max`; 0 when
/// it never enters.
fn exit_distance(bounds: &Aabb, o: Vec3, d: Vec3, t_max: f32) -> f32 {
    if bounds.is_empty() {
        return 0.0;
    }
    let (mut t0, mut t1) = (0.0f32, t_max);
    for axis in 0..3 {
        let (lo, hi) = (bounds.min[axis], bounds.max[axis]);
        if lo == f32::NEG_INFINITY && hi == f32::INFINITY {
            continue;
        }
        if d[axis] == 0.0 {
            if o[axis] < lo || o[axis] > hi {
                return 0.0;
            }
            continue;
        }
        let inv = 1.0 / d[axis];
        let (a, b) = ((lo - o[axis]) * inv, (hi - o[axis]) * inv);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    if t1 < t0 {
        0.0
    } else {
        t1
    }
}

impl<'a> Scene<'a> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        tape: &'a Tape,
        frame: &'a CameraFrame,
        parts: &'a ColorParts,
        shading: &'a Shading,
        normals: NormalMethod,
        t_max: f32,
        eps: f32,
        lipschitz: f32,
        up: Vec3,
        view_distance: f32,
    ) -> Scene<'a> {
        let view = if view_distance.is_finite() && view_distance > 0.0 {
            view_distance
        } else {
            1.0
        };
        let bounds = tape.bounds();
        // Leave a margin so shadow rays leaving a primitive's box still see it.
        let bounds = if bounds.is_finite() {
            bounds.grown(1e-3 * (bounds.max - bounds.min).length() + 1e-3)
        } else {
            bounds
        };
        Scene {
            frame,
            parts,
            shading,
            normals,
            t_max,
            eps,
            up: up.try_normalize().unwrap_or(Vec3::Y),
            ao_distance: shading.ao_distance.unwrap_or(0.04 * view),
            color_reach: shading.color_reach.unwrap_or(0.05 * view),
            // Far beyond what the camera looks at: only unbounded surfaces
            // (planes, repetitions) reach it.
            fade_start: (0.5 * t_max).max(4.0 * view),
            inv_lipschitz: 1.0 / lipschitz,
            local_scale: tape.exactness() == Exactness::Field,
            bounds,
            lights: shading
                .lights
                .iter()
                .map(|l| ShadeLight::new(l.kind, l.color * l.intensity))
                .collect(),
        }
    }

    /// The background seen along unit direction `dir`.
    pub fn background(&self, dir: Vec3) -> Vec3 {
        match self.shading.background {
            Background::Solid(c) => c,
            Background::Sky {
                zenith,
                horizon,
                ground,
            } => {
                let u = dir.dot(self.up).clamp(-1.0, 1.0);
                if u >= 0.0 {
                    lerp(horizon, zenith, u.sqrt())
                } else {
                    lerp(horizon, ground, (-u).sqrt())
                }
            }
        }
    }

    /// Shades the pixels `first .. first + out.len()` whose rays are `rays`.
    pub fn shade_chunk(
        &self,
        scratch: &mut Scratch,
        first: usize,
        rays: &[RayResult],
        known_gradients: Option<&[Vec3]>,
        mut out: Out<'_>,
        counts: &Counts,
    ) {
        let width = self.frame.width as usize;
        // The buffers leave the scratch for the chunk, so the evaluators in
        // it stay usable beside them.
        let mut h = std::mem::take(&mut scratch.hits);
        h.clear();

        // Misses get the background; hits are gathered. The pixel's column
        // and row are stepped along rather than divided out.
        let (mut x, mut y) = ((first % width) as u32, (first / width) as u32);
        for (k, ray) in rays.iter().enumerate().take(out.len()) {
            let (origin, d) = self.frame.pixel_ray(x, y);
            if ray.outcome == Outcome::Hit && ray.t.is_finite() {
                h.slot.push(k);
                h.dirs.push(d);
                h.ts.push(ray.t);
                h.points.push(origin + d * ray.t);
            } else {
                out.miss(k, self.background(d));
            }
            x += 1;
            if x as usize == width {
                x = 0;
                y += 1;
            }
        }
        let n = h.slot.len();
        if n > 0 {
            self.shade_hits(scratch, &mut h, known_gradients, &mut out, counts);
        }
        scratch.hits = h;
    }

    /// Shades the gathered hits `h` of a chunk into `out`.
    fn shade_hits(
        &self,
        scratch: &mut Scratch,
        h: &mut Hits,
        known_gradients: Option<&[Vec3]>,
        out: &mut Out<'_>,
        counts: &Counts,
    ) {
        let n = h.slot.len();
        // 1. Normals; shading uses them turned towards the viewer. Exact
        // gradients (dual numbers, batched) serve the normals and the local
        // scale of general fields below; they are computed once.
        let want_gradients = self.normals == NormalMethod::Dual || self.local_scale;
        h.gradients.clear();
        if want_gradients {
            match known_gradients {
                // The tracer's, with the same bits (its tile's simplified tape).
                Some(known) => h.gradients.extend(h.slot.iter().map(|&k| known[k])),
                None => {
                    refill(&mut h.values, n, 0.0);
                    refill(&mut h.gradients, n, Vec3::ZERO);
                    scratch
                        .gradient
                        .eval(&h.points, &mut h.values, &mut h.gradients);
                }
            }
        }
        // Finite-difference steps: the pixel's footprint at the hit.
        let footprint = |t: f32| self.frame.pixel_footprint(t).max(1e-5);
        if self.normals == NormalMethod::Dual {
            // Unit normals, and the hits whose gradient gives none, in one pass.
            h.normals.clear();
            h.retry.clear();
            for (j, g) in h.gradients.iter().enumerate() {
                let nr = g.normalize_or_zero();
                if nr == Vec3::ZERO {
                    h.retry.push(j);
                }
                h.normals.push(nr);
            }
        } else {
            h.steps.clear();
            h.steps.extend(h.ts.iter().map(|&t| footprint(t)));
            difference_normals(
                scratch,
                self.normals,
                &h.points,
                &h.steps,
                &mut h.plus,
                &mut h.normals,
            );
            h.retry.clear();
            if self.normals != NormalMethod::Central {
                h.retry
                    .extend((0..n).filter(|&j| h.normals[j] == Vec3::ZERO));
            }
        }
        counts
            .normal
            .fetch_add(n as u64 * self.normals.evals() as u64, Ordering::Relaxed);
        // Where the gradient is degenerate (a kink, or a kernel without a
        // derivative there), central differences over the pixel's footprint
        // usually still see the surface's orientation.
        if !h.retry.is_empty() {
            h.retry_points.clear();
            h.retry_points.extend(h.retry.iter().map(|&j| h.points[j]));
            h.retry_steps.clear();
            h.retry_steps
                .extend(h.retry.iter().map(|&j| footprint(h.ts[j])));
            difference_normals(
                scratch,
                NormalMethod::Central,
                &h.retry_points,
                &h.retry_steps,
                &mut h.plus,
                &mut h.retry_normals,
            );
            for (&j, &nr) in h.retry.iter().zip(&h.retry_normals) {
                h.normals[j] = nr;
            }
            counts.normal.fetch_add(
                h.retry.len() as u64 * NormalMethod::Central.evals() as u64,
                Ordering::Relaxed,
            );
        }
        if self.local_scale && self.normals != NormalMethod::Dual {
            counts.gradient.fetch_add(n as u64, Ordering::Relaxed);
        }

        // 2. Colours (the default colour everywhere when there are no
        // coloured parts: then no pass is needed).
        let colored = !self.parts.is_empty();
        if colored {
            refill(&mut h.colors, n, Vec3::ZERO);
            let evals = self.parts.lookup(
                &mut scratch.lookup,
                &h.points,
                self.color_reach,
                self.shading.default_color,
                &mut h.colors,
            );
            counts.color.fetch_add(evals, Ordering::Relaxed);
        }

        if !self.shading.shadows && !self.shading.ambient_occlusion {
            // Neither shadows nor occlusion: the facing normal, the colour and
            // the light of each hit in one pass.
            for j in 0..n {
                let d = h.dirs[j];
                let nr = self.facing(h.normals[j], d);
                let base = if colored {
                    h.colors[j]
                } else {
                    self.shading.default_color
                };
                let c = self.light(h.points[j], d, nr, base, h.ts[j], 1.0, |_| 1.0);
                out.hit(h.slot[j], h.ts[j], h.normals[j], c);
            }
            return;
        }

        // With shadows or occlusion: the facing normals first, which both march from.
        h.facing.clear();
        h.facing.extend(
            h.normals
                .iter()
                .zip(&h.dirs)
                .map(|(&nr, &d)| self.facing(nr, d)),
        );
        // Field to distance at each hit: the global bound, or for general
        // fields the local gradient's length when that is smaller (a
        // first-order distance estimate: right for shading, which need not
        // be conservative, and far better than a loose global bound).
        if self.local_scale {
            h.inv_lipschitz.clear();
            h.inv_lipschitz.extend(h.gradients.iter().map(|g| {
                let g = g.length();
                if g.is_finite() && g > 1e-6 {
                    self.inv_lipschitz.max(1.0 / g)
                } else {
                    self.inv_lipschitz
                }
            }));
        } else {
            refill(&mut h.inv_lipschitz, n, self.inv_lipschitz);
        }

        // 3. Shadows, per light; 1 where lit.
        h.offsets.clear();
        h.offsets.extend(
            h.ts.iter()
                .map(|&t| self.frame.pixel_footprint(t) + 4.0 * self.eps + 1e-5),
        );
        refill(&mut h.shadow, n * self.lights.len(), 1.0);
        if self.shading.shadows {
            for (li, light) in self.lights.iter().enumerate() {
                h.shadow_rays.clear();
                for j in 0..n {
                    let (l, dist) = light.towards(h.points[j]);
                    if h.facing[j].dot(l) <= 0.0 {
                        continue;
                    }
                    let o = h.points[j] + h.facing[j] * h.offsets[j];
                    let t_end =
                        exit_distance(&self.bounds, o, l, self.t_max).min(dist - h.offsets[j]);
                    h.shadow_rays.push(ShadowRay {
                        origin: o,
                        dir: l,
                        t_end,
                        min_step: 0.5 * h.offsets[j],
                        inv_lipschitz: h.inv_lipschitz[j],
                        slot: j,
                    });
                }
                let evals = self.soft_shadows(scratch, h, li * n..(li + 1) * n);
                counts.shadow.fetch_add(evals, Ordering::Relaxed);
            }
        }

        // 4. Ambient occlusion; 1 where open.
        refill(&mut h.ao, n, 1.0);
        if self.shading.ambient_occlusion {
            let scale = self.ao_distance / 0.13;
            // `plus` holds the occlusion.
            refill(&mut h.plus, n, 0.0);
            let mut weight = 1.0;
            for i in 0..AO_SAMPLES {
                let s = scale * (0.01 + 0.12 * i as f32 / (AO_SAMPLES - 1) as f32);
                let f = scratch.eval(h.points.iter().zip(&h.facing).map(|(&p, &nr)| p + nr * s));
                for ((occ, &v), &inv_l) in h.plus.iter_mut().zip(f).zip(&h.inv_lipschitz) {
                    *occ += (s - v * inv_l) * weight;
                }
                weight *= 0.95;
            }
            counts
                .ao
                .fetch_add((n * AO_SAMPLES) as u64, Ordering::Relaxed);
            for (a, &occ) in h.ao.iter_mut().zip(&h.plus) {
                *a = (1.0 - 3.0 * occ / scale).clamp(0.0, 1.0);
            }
        }

        // 5. Light.
        for j in 0..n {
            let base = if colored {
                h.colors[j]
            } else {
                self.shading.default_color
            };
            let shadow = &h.shadow;
            let c = self.light(
                h.points[j],
                h.dirs[j],
                h.facing[j],
                base,
                h.ts[j],
                h.ao[j],
                |li| shadow[li * n + j],
            );
            out.hit(h.slot[j], h.ts[j], h.normals[j], c);
        }
    }

    /// The normal `nr` turned towards the viewer looking along `d` (`−d`
    /// where there is none).
    #[inline]
    fn facing(&self, nr: Vec3, d: Vec3) -> Vec3 {
        let nr = if nr == Vec3::ZERO { -d } else { nr };
        if nr.dot(d) > 0.0 {
            -nr
        } else {
            nr
        }
    }

    /// The colour of a hit at `p` at distance `t` along `d` with facing
    /// normal `nr`, base colour `base`, occlusion `ao` (1 open) and the
    /// light fraction `lit(li)` of light `li` (1 lit): ambient, diffuse and
    /// highlight per light, the horizon fade, clamped to [0, 1].
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn light(
        &self,
        p: Vec3,
        d: Vec3,
        nr: Vec3,
        base: Vec3,
        t: f32,
        ao: f32,
        lit: impl Fn(usize) -> f32,
    ) -> Vec3 {
        let hemisphere = 0.5 + 0.5 * nr.dot(self.up);
        let ambient = lerp(GROUND_AMBIENT, SKY_AMBIENT, hemisphere) * (self.shading.ambient * ao);
        let mut c = base * ambient;
        for (li, light) in self.lights.iter().enumerate() {
            let (l, _) = light.towards(p);
            let ndl = nr.dot(l);
            if ndl <= 0.0 {
                continue;
            }
            let lit = light.radiance * lit(li);
            c += base * lit * ndl;
            let half = (l - d).normalize_or_zero();
            let spec = highlight(nr.dot(half).max(0.0)) * self.shading.specular;
            c += lit * (spec * ndl.min(1.0));
        }
        if self.shading.horizon_fade && self.fade_start < self.t_max {
            let fade = smoothstep(self.fade_start, self.t_max, t);
            c = lerp(c, self.background(d), fade);
        }
        c.clamp(Vec3::ZERO, Vec3::ONE)
    }

    /// Marches the chunk's shadow rays (`h.shadow_rays`) together; writes the
    /// light fraction (0 blocked to 1 lit, smoothed) of each to
    /// `h.shadow[lane][ray.slot]` and returns the evaluations spent.
    fn soft_shadows(
        &self,
        scratch: &mut Scratch,
        h: &mut Hits,
        lane: std::ops::Range<usize>,
    ) -> u64 {
        let k = self.shading.shadow_softness;
        let rays = &h.shadow_rays;
        let (t, res, active) = (&mut h.march_t, &mut h.march_res, &mut h.march_active);
        t.clear();
        t.extend(rays.iter().map(|r| r.min_step * 2.0));
        refill(res, rays.len(), 1.0);
        active.clear();
        active.extend((0..rays.len()).filter(|&i| t[i] < rays[i].t_end));
        let mut evals = 0u64;
        for _ in 0..self.shading.shadow_steps {
            if active.is_empty() {
                break;
            }
            evals += active.len() as u64;
            let f = scratch.eval(active.iter().map(|&i| rays[i].origin + rays[i].dir * t[i]));
            let mut still = 0;
            for a in 0..active.len() {
                let i = active[a];
                let ray = &rays[i];
                let d = f[a] * ray.inv_lipschitz;
                if d < 0.5 * ray.min_step {
                    res[i] = 0.0;
                    continue;
                }
                res[i] = res[i].min(k * d / t[i]);
                if res[i] < 1e-3 {
                    res[i] = 0.0;
                    continue;
                }
                t[i] += d.max(ray.min_step);
                if t[i] < ray.t_end {
                    active[still] = i;
                    still += 1;
                }
            }
            active.truncate(still);
        }
        let out = &mut h.shadow[lane];
        for (ray, &r) in rays.iter().zip(res.iter()) {
            let r = r.clamp(0.0, 1.0);
            out[ray.slot] = r * r * (3.0 - 2.0 * r);
        }
        evals
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_distance_of_boxes() {
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        assert_eq!(exit_distance(&b, Vec3::ZERO, Vec3::X, 100.0), 1.0);
        assert_eq!(
            exit_distance(&b, Vec3::new(-3.0, 0.0, 0.0), Vec3::X, 100.0),
            4.0
        );
        assert_eq!(
            exit_distance(&b, Vec3::new(3.0, 0.0, 0.0), Vec3::X, 100.0),
            0.0
        );
        assert_eq!(
            exit_distance(&Aabb::INFINITE, Vec3::ZERO, Vec3::Y, 50.0),
            50.0
        );
        let half_space = Aabb::new(
            Vec3::NEG_INFINITY,
            Vec3::new(f32::INFINITY, 0.0, f32::INFINITY),
        );
        assert_eq!(
            exit_distance(&half_space, Vec3::new(0.0, -1.0, 0.0), Vec3::Y, 50.0),
            1.0
        );
    }
}
