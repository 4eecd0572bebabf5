//! The packet engine and the per-ray state machines of every tracer.
//!
//! One loop drives all methods: gather the sample point of each active ray,
//! evaluate the packet in one batch call, let each ray's state machine consume
//! its value and say where to sample next or that it is done, then compact.
//! The first sample fixes the ray's sign (rays that start inside trace `−f`).
//! `sphere` and `sphere-planar` take their common cases in the lanes of
//! `lanes.rs` instead, and come here for the rest.

use crate::refine::{self, Refiner};
use crate::{Method, Outcome, RayResult, Settings, TraceError, Watch};
use glam::Vec3;
use rayon::prelude::*;
use sdfray_eval::{
    BatchEvaluator, GradientEvaluator, Interval, ScalarEvaluator, SegmentBatchEvaluator,
};
use sdfray_shape::Aabb;
use sdfray_tape::Tape;
use std::sync::atomic::{AtomicBool, Ordering};

/// Per-thread evaluators.
pub(crate) struct Ctx {
    /// The tape the evaluators run.
    pub tape: Tape,
    pub batch: BatchEvaluator,
    pub scalar: ScalarEvaluator,
    pub segment: SegmentBatchEvaluator,
    pub gradient: GradientEvaluator,
    /// Intervals of the field's partial derivatives over the region every
    /// ray of the packet stays in (spatial pruning's depth chunk), all
    /// finite: segment tracing then bounds each step with them
    /// ([`region_bound`]) instead of bounding each segment.
    pub region_gradient: Option<[Interval; 3]>,
    /// The lanes of the structure-of-arrays packet (`lanes.rs`).
    pub lanes: crate::lanes::Lanes,
}

impl Ctx {
    pub fn new(tape: &Tape) -> Self {
        Ctx {
            tape: tape.clone(),
            batch: BatchEvaluator::new(tape),
            scalar: ScalarEvaluator::new(tape),
            segment: SegmentBatchEvaluator::new(tape),
            gradient: GradientEvaluator::new(tape),
            region_gradient: None,
            lanes: crate::lanes::Lanes::default(),
        }
    }

    /// Evaluates `tape` from now on (a tape simplified over the region the
    /// next rays stay in).
    pub fn set_tape(&mut self, tape: &Tape) {
        self.tape = tape.clone();
        self.batch.set_tape(tape);
        self.scalar.set_tape(tape);
        self.segment.set_tape(tape);
        self.gradient.set_tape(tape);
    }
}

/// The parts of the settings every step needs, resolved once.
#[derive(Clone, Copy)]
pub(crate) struct Params {
    pub method: Method,
    pub eps: f32,
    pub eps_rel: f32,
    pub max_steps: u32,
    /// The bound the sphere family divides by (the shape's own, the user's,
    /// or 1 for fields with none) and its inverse.
    pub lipschitz: f32,
    pub inv_lipschitz: f32,
    /// The shape's own global Lipschitz bound (∞ when it has none): segment
    /// tracing takes the smaller of it and each local bound.
    pub global_lipschitz: f32,
    pub omega: f32,
    pub keep_omega: bool,
    pub force_hit: bool,
    pub beta_accelerated: f32,
    pub beta_auto: f32,
    pub kappa: f32,
    pub min_step: f32,
    pub march_step: f32,
    pub refine: Option<Refiner>,
}

impl Params {
    #[inline]
    pub fn eps_at(&self, t: f32) -> f32 {
        self.eps + self.eps_rel * t
    }
}

impl Params {
    /// The step parameters of valid `settings` for `tape`.
    pub fn new(tape: &Tape, settings: &Settings) -> Params {
        let (lipschitz, _) = settings.effective_lipschitz(tape);
        Params {
            method: settings.method,
            eps: settings.eps,
            eps_rel: settings.eps_rel,
            max_steps: settings.max_steps,
            lipschitz,
            inv_lipschitz: 1.0 / lipschitz,
            global_lipschitz: crate::usable_bound(tape.lipschitz()).unwrap_or(f32::INFINITY),
            omega: settings.omega,
            keep_omega: settings.keep_omega,
            force_hit: settings.force_hit,
            beta_accelerated: settings.beta_accelerated,
            beta_auto: settings.beta_auto,
            kappa: settings.kappa,
            min_step: settings.min_step,
            march_step: settings.march_step,
            refine: settings.refine,
        }
    }
}

/// The box rays are clipped to: the shape's bounds, grown a little.
pub(crate) fn trace_bounds(tape: &Tape, settings: &Settings) -> Aabb {
    // Bounds of primitives touch their surfaces; start a little outside so the
    // first sample's sign (inside or outside) is not decided by rounding.
    let bounds = tape.bounds();
    let margin = if bounds.is_finite() {
        1e-4 * (bounds.max - bounds.min).length() + 10.0 * settings.eps
    } else {
        0.0
    };
    bounds.grown(margin)
}

/// State of one ray. Fields are shared by the methods; each uses its own subset.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
    pub t_min: f32,
    pub t_max: f32,
    /// Where the next sample is taken.
    pub t: f32,
    /// +1 or −1 once the first sample is known; 0 before.
    pub sign: f32,
    /// Last accepted sample and its distance bound `r = sign·f/λ`.
    pub t_acc: f32,
    pub r_acc: f32,
    /// The accepted sample before it, and the step between the two.
    pub r_prev: f32,
    pub d_prev: f32,
    /// Step proposed from `t_acc` to `t`.
    pub step: f32,
    /// The pending sample is a plain (always safe) step: no overlap test.
    pub plain: bool,
    pub first: bool,
    /// ω of `relaxed`; the current β of `accelerated` and `auto-relaxed`.
    pub omega: f32,
    /// Segment length (segment tracing).
    pub segment: f32,
    /// Far end of the bracket being refined after a sign change; NaN before.
    pub bracket_hi: f32,
    /// The last sample whose overlap test failed (`accelerated`,
    /// `auto-relaxed`) and its distance bound: its ball still holds, so once
    /// an accepted ball reaches it the ray moves on from it. NaN when none.
    pub kept_t: f32,
    pub kept_r: f32,
    /// Segment tracing: the local bound that certifies the gap between
    /// `t_acc` and the pending sample (a step shorter than the certified one
    /// was not possible), or of the bracket being refined; 0 when none.
    pub verify: f32,
    /// Segment tracing in a region with a bound ([`Ctx::region_gradient`]):
    /// the steps the ray took there with that bound.
    pub region: u8,
    /// Minimum-error candidate (relaxed, force_hit).
    pub best_t: f32,
    pub best_err: f32,
    pub result: RayResult,
}

impl Ray {
    pub(crate) fn new(origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Ray {
        Ray {
            origin,
            dir,
            t_min,
            t_max,
            t: t_min,
            sign: 0.0,
            t_acc: t_min,
            r_acc: 0.0,
            r_prev: 0.0,
            d_prev: 0.0,
            step: 0.0,
            plain: true,
            first: true,
            omega: 1.0,
            segment: t_max - t_min,
            bracket_hi: f32::NAN,
            kept_t: f32::NAN,
            kept_r: 0.0,
            verify: 0.0,
            region: 0,
            best_t: t_min,
            best_err: f32::INFINITY,
            result: RayResult::MISS,
        }
    }

    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// `[t0, t1]` of the ray inside the box (slab test), or `None`.
pub(crate) fn clip(b: &Aabb, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, f32)> {
    if b.is_empty() {
        return None;
    }
    let (mut t0, mut t1) = (t_min, t_max);
    // The three divisions at once (the same bits as one by one).
    let inv_d = d.recip();
    for axis in 0..3 {
        let (lo, hi) = (b.min[axis], b.max[axis]);
        if lo == f32::NEG_INFINITY && hi == f32::INFINITY {
            continue;
        }
        let inv = inv_d[axis];
        let (mut a, mut c) = ((lo - o[axis]) * inv, (hi - o[axis]) * inv);
        if a > c {
            std::mem::swap(&mut a, &mut c);
        }
        if a.is_nan() || c.is_nan() {
            // Parallel to the slab: inside it or not at all.
            if o[axis] < lo || o[axis] > hi {
                return None;
            }
            continue;
        }
        t0 = t0.max(a);
        t1 = t1.min(c);
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Checks rays for the tracers: as many origins as directions, all finite,
/// directions of unit length; the error names the first bad ray.
pub fn validate_rays(origins: &[Vec3], dirs: &[Vec3]) -> Result<(), TraceError> {
    if origins.len() != dirs.len() {
        return Err(TraceError::InvalidParameter(format!(
            "{} origins but {} directions",
            origins.len(),
            dirs.len()
        )));
    }
    let bad = |(o, d): (&Vec3, &Vec3)| {
        !o.is_finite() || !d.is_finite() || (d.length() - 1.0).abs() > 1e-3
    };
    // In parallel, reporting the first bad ray as a serial scan would.
    let Some(i) = origins.par_iter().zip(dirs).position_first(bad) else {
        return Ok(());
    };
    let (o, d) = (origins[i], dirs[i]);
    Err(TraceError::InvalidParameter(
        if !o.is_finite() || !d.is_finite() {
            format!("ray {i}: origin and direction must be finite")
        } else {
            format!(
                "ray {i}: direction must have unit length (has {})",
                d.length()
            )
        },
    ))
}

/// Traces arbitrary rays (unit directions), in parallel; results in ray order.
pub fn trace_rays(
    tape: &Tape,
    origins: &[Vec3],
    dirs: &[Vec3],
    settings: &Settings,
) -> Result<Vec<RayResult>, TraceError> {
    trace_rays_with_starts(tape, origins, dirs, &[], settings)
}

/// Like [`trace_rays`], each ray starting at `starts[i]` (a conservative start
/// such as the cone pass gives; `+inf` = proven empty) when `starts` is not empty.
pub fn trace_rays_with_starts(
    tape: &Tape,
    origins: &[Vec3],
    dirs: &[Vec3],
    starts: &[f32],
    settings: &Settings,
) -> Result<Vec<RayResult>, TraceError> {
    trace_rays_watched(tape, origins, dirs, starts, settings, &|_| {})
}

/// [`trace_rays_with_starts`], watched by `watch` (told how many rays have
/// ended as each group ends, asked whether to stop).
pub fn trace_rays_watched(
    tape: &Tape,
    origins: &[Vec3],
    dirs: &[Vec3],
    starts: &[f32],
    settings: &Settings,
    watch: &dyn Watch,
) -> Result<Vec<RayResult>, TraceError> {
    settings.validate()?;
    validate_rays(origins, dirs)?;
    trace_with(
        tape,
        origins.len(),
        |i| (origins[i], dirs[i]),
        starts,
        settings,
        watch,
    )
}

/// The packet tracer over `n` rays, ray `i` being `ray(i)` (a unit
/// direction): rays are made inside the parallel jobs, so camera images need
/// no arrays of origins and directions. `settings` must be valid. `done`
/// is told the number of rays of each job as the job ends, and asked before
/// each job whether to stop.
pub(crate) fn trace_with(
    tape: &Tape,
    n: usize,
    ray: impl Fn(usize) -> (Vec3, Vec3) + Sync,
    starts: &[f32],
    settings: &Settings,
    done: &dyn Watch,
) -> Result<Vec<RayResult>, TraceError> {
    if !starts.is_empty() && starts.len() != n {
        return Err(TraceError::InvalidParameter(
            "one start per ray is needed".into(),
        ));
    }
    let params = Params::new(tape, settings);
    let bounds = trace_bounds(tape, settings);
    let mut out = vec![RayResult::MISS; n];
    // Each job streams its rays through a packet of `settings.packet` active
    // rays, refilling as rays finish so that batches stay full.
    let job = settings.packet * 16;
    let skipped = AtomicBool::new(false);
    out.par_chunks_mut(job).enumerate().for_each_init(
        || Ctx::new(tape),
        |ctx, (chunk, results)| {
            if done.stop() {
                skipped.store(true, Ordering::Relaxed);
                return;
            }
            let base = chunk * job;
            let mut rays = Vec::with_capacity(results.len());
            let mut slots = Vec::with_capacity(results.len());
            for (k, _) in results.iter().enumerate() {
                let i = base + k;
                let start = starts
                    .get(i)
                    .copied()
                    .unwrap_or(settings.t_min)
                    .max(settings.t_min);
                let (o, d) = ray(i);
                if let Some((t0, t1)) = clip(&bounds, o, d, start, settings.t_max) {
                    rays.push(Ray::new(o, d, t0, t1));
                    slots.push(k);
                }
            }
            run_packet(&params, ctx, &mut rays, settings.packet);
            for (ray, k) in rays.iter().zip(slots) {
                results[k] = ray.result;
            }
            done.done(results.len() as u64);
        },
    );
    if skipped.into_inner() {
        return Err(TraceError::Cancelled);
    }
    Ok(out)
}

/// Advances every ray to its end, `width` rays at a time: `sphere` and
/// `sphere-planar` in the structure-of-arrays packet (`lanes.rs`), every
/// other method through the per-ray state machines.
pub(crate) fn run_packet(p: &Params, ctx: &mut Ctx, rays: &mut [Ray], width: usize) {
    if crate::lanes::applies(p) {
        return crate::lanes::run(p, ctx, rays, width);
    }
    run_packet_states(p, ctx, rays, width);
}

/// [`run_packet`] through the per-ray state machines for every method (the
/// structure-of-arrays packet's reference in tests).
pub(crate) fn run_packet_states(p: &Params, ctx: &mut Ctx, rays: &mut [Ray], width: usize) {
    if p.method == Method::MarchBisect {
        return run_packet_march(p, ctx, rays, width);
    }
    run_states(p, ctx, rays, None, width);
}

/// The rays `listed` (indices into `rays`) advanced to their ends by the
/// state machines, `width` at a time (not `march-bisect`).
pub(crate) fn run_listed(
    p: &Params,
    ctx: &mut Ctx,
    rays: &mut [Ray],
    listed: &[u32],
    width: usize,
) {
    run_states(p, ctx, rays, Some(listed), width);
}

/// Consumes the field value `v` sampled at `ray.t` by the state machine;
/// returns whether the ray is done.
#[inline]
pub(crate) fn take_sample(p: &Params, ctx: &mut Ctx, ray: &mut Ray, v: f32) -> bool {
    match intake(ray, v) {
        Some(f) => step(p, ctx, ray, f),
        None => true,
    }
}

/// The state machines' packet loop over `listed` rays (all when `None`).
fn run_states(p: &Params, ctx: &mut Ctx, rays: &mut [Ray], listed: Option<&[u32]>, width: usize) {
    let mut active: Vec<u32> = Vec::with_capacity(width);
    let mut next = 0usize;
    let total = listed.map_or(rays.len(), <[u32]>::len);
    let pick = |j: usize| listed.map_or(j as u32, |l| l[j]);
    let (mut xs, mut ys, mut zs, mut values) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut seg = SegmentScratch::default();
    loop {
        refill(&mut active, &mut next, total, width, pick);
        if active.is_empty() {
            break;
        }
        // Sized once, then written in place: pushes would reload each vector
        // around every store.
        let n = active.len();
        xs.resize(n, 0.0);
        ys.resize(n, 0.0);
        zs.resize(n, 0.0);
        for (((&i, x), y), z) in active.iter().zip(&mut xs).zip(&mut ys).zip(&mut zs) {
            let r = &rays[i as usize];
            let q = r.at(r.t);
            (*x, *y, *z) = (q.x, q.y, q.z);
        }
        values.resize(n, 0.0);
        ctx.batch.eval(&xs, &ys, &zs, &mut values);
        if p.method == Method::Segment {
            segment_round(p, ctx, rays, &mut active, &values, &mut seg);
            continue;
        }
        let spheres = matches!(p.method, Method::Sphere | Method::SpherePlanar);
        let mut keep = 0;
        for k in 0..active.len() {
            let i = active[k] as usize;
            let ray = &mut rays[i];
            let done = if spheres && sphere_step(p, ray, values[k]) {
                false
            } else {
                take_sample(p, ctx, ray, values[k])
            };
            if !done {
                active[keep] = active[k];
                keep += 1;
            }
        }
        active.truncate(keep);
    }
}

/// The common step of `sphere` and `sphere-planar`, inlined in the packet
/// loop: a ray past its first sample and not refining a crossing, whose
/// sample `v` is outside by at least ε and whose next sample stays in its
/// range and step cap, moves on by `F/L`. Does exactly what [`intake`],
/// [`step`], [`sphere`] and [`go`] would; returns `false` (having changed
/// nothing) for every other case, which they then take.
#[inline(always)]
fn sphere_step(p: &Params, ray: &mut Ray, v: f32) -> bool {
    if ray.first || !ray.bracket_hi.is_nan() {
        return false;
    }
    let r = v * ray.sign * p.inv_lipschitz;
    let t = ray.t;
    let next = t + r;
    // NaN fails the first test.
    if !(r >= p.eps_at(t)) || next >= ray.t_max || ray.result.iterations + 1 >= p.max_steps {
        return false;
    }
    ray.result.evals += 1;
    ray.result.iterations += 1;
    ray.d_prev = r;
    ray.r_acc = r;
    ray.t_acc = t;
    ray.t = next;
    true
}

/// Refills the packet with the next rays (`pick(j)` the `j`-th of `rays`)
/// once half of it has finished.
#[inline]
fn refill(
    active: &mut Vec<u32>,
    next: &mut usize,
    rays: usize,
    width: usize,
    pick: impl Fn(usize) -> u32,
) {
    if active.len() <= width / 2 {
        while active.len() < width && *next < rays {
            active.push(pick(*next));
            *next += 1;
        }
    }
}

/// Steps a segment-tracing ray takes with a region's bound (spatial
/// pruning's chunk) before it bounds its segments again: the region's bound
/// saves a segment bound per step, and is often the tighter one over a short
/// region, but where the ray runs nearly parallel to a surface the segment's
/// bound along the ray is far tighter than the region's over every direction.
const REGION_STEPS: u8 = 8;

/// A bound of `|∇f·d|` over a region where the partial derivatives lie in
/// `g` (finite): `Σᵢ |dᵢ|·|gᵢ|`, rounded up.
#[inline]
pub(crate) fn region_bound(g: &[Interval; 3], d: Vec3) -> f32 {
    let s =
        d.x.abs() * g[0].magnitude() + d.y.abs() * g[1].magnitude() + d.z.abs() * g[2].magnitude();
    (s * (1.0 + 1e-5)).next_up()
}

/// Whether a `march-bisect` ray is taking fixed steps: past its first sample
/// (which fixed its sign and step) and not bisecting.
#[inline]
fn marching(r: &Ray) -> bool {
    r.sign != 0.0 && !r.first && r.bracket_hi.is_nan() && r.step > 0.0
}

/// Fixed-step samples a marching `march-bisect` ray takes per round.
const MARCH_AHEAD: usize = 8;

/// [`run_packet`] for `march-bisect`. A ray past its first sample and not yet
/// bisecting has known sample positions (fixed steps, clamped to its far
/// end), so each round evaluates up to [`MARCH_AHEAD`] of them at once and
/// passes the positive ones before the far end with a few instructions each,
/// exactly as [`march_bisect`] would. The first other sample (a sign change,
/// NaN, the far end, the step cap) goes to the state machine, and the samples
/// after it are wasted (counted as evaluations). Hits, misses and their `t`
/// are those of one sample per round.
fn run_packet_march(p: &Params, ctx: &mut Ctx, rays: &mut [Ray], width: usize) {
    let width = width.max(1);
    let mut active: Vec<u32> = Vec::with_capacity(width);
    let mut count: Vec<usize> = Vec::with_capacity(width);
    let mut next = 0usize;
    let cap = width * MARCH_AHEAD;
    // Sized once, then written in place: pushes would reload each vector
    // around every store.
    let [mut xs, mut ys, mut zs, mut values, mut ts] = std::array::from_fn(|_| vec![0.0f32; cap]);
    loop {
        refill(&mut active, &mut next, rays.len(), width, |j| j as u32);
        if active.is_empty() {
            break;
        }
        count.clear();
        let mut n = 0;
        for &i in &active {
            let r = &rays[i as usize];
            let ahead = if marching(r) { MARCH_AHEAD } else { 1 };
            let (o, d, h, t_max) = (r.origin, r.dir, r.step, r.t_max);
            let mut t = r.t;
            let mut c = 0;
            let mut k = r.result.iterations;
            for (((x, y), z), ts) in xs[n..n + ahead]
                .iter_mut()
                .zip(&mut ys[n..n + ahead])
                .zip(&mut zs[n..n + ahead])
                .zip(&mut ts[n..n + ahead])
            {
                let q = o + d * t;
                (*x, *y, *z, *ts) = (q.x, q.y, q.z, t);
                c += 1;
                if t >= t_max {
                    break;
                }
                k += 1;
                t = march_at(r, k, h, t_max);
            }
            n += c;
            count.push(c);
        }
        ctx.batch
            .eval(&xs[..n], &ys[..n], &zs[..n], &mut values[..n]);
        let mut keep = 0;
        let mut base = 0;
        for k in 0..active.len() {
            let i = active[k] as usize;
            let ray = &mut rays[i];
            let c = count[k];
            let (samples, at) = (&values[base..base + c], &ts[base..base + c]);
            base += c;
            // The positive samples before the far end, within the step cap:
            // what `step` and `march_bisect` do with each is to accept it and
            // move on by one fixed step.
            let mut j = 0;
            if marching(ray) {
                let limit = (p.max_steps.saturating_sub(1)).saturating_sub(ray.result.iterations);
                let limit = (limit as usize).min(c);
                while j < limit && samples[j] * ray.sign > 0.0 && at[j] < ray.t_max {
                    j += 1;
                }
                if j > 0 {
                    ray.result.iterations += j as u32;
                    ray.result.evals += j as u32;
                    ray.t_acc = at[j - 1];
                    ray.r_acc = samples[j - 1] * ray.sign;
                    ray.t = march_at(ray, ray.result.iterations, ray.step, ray.t_max);
                }
            }
            let mut done = false;
            if j < c {
                done = match intake(ray, samples[j]) {
                    Some(f) => step(p, ctx, ray, f),
                    None => true,
                };
                // Samples evaluated past this one were taken for nothing.
                ray.result.evals += (c - j - 1) as u32;
            }
            if !done {
                active[keep] = active[k];
                keep += 1;
            }
        }
        active.truncate(keep);
    }
}

/// Buffers of one segment-tracing round.
#[derive(Default)]
struct SegmentScratch {
    /// (slot in `active`, sign-corrected field value) of rays waiting for a bound.
    pending: Vec<(u32, f32)>,
    retry: Vec<(u32, f32)>,
    a: Vec<Vec3>,
    b: Vec<Vec3>,
    bounds: Vec<f32>,
    ranges: Vec<Interval>,
    done: Vec<bool>,
    /// Slots of rays refining a crossing: their next sample waits for a
    /// bound over their bracket.
    brackets: Vec<u32>,
}

/// One round of segment tracing over the packet: the field values are in;
/// the local bounds (and value ranges) of every ray's segment come from one
/// batched interval walk (16 segments per walk), then each ray takes
/// [`segment_step`].
fn segment_round(
    p: &Params,
    ctx: &mut Ctx,
    rays: &mut [Ray],
    active: &mut Vec<u32>,
    values: &[f32],
    s: &mut SegmentScratch,
) {
    s.pending.clear();
    s.brackets.clear();
    s.done.clear();
    s.done.resize(active.len(), false);
    for (k, &i) in active.iter().enumerate() {
        let ray = &mut rays[i as usize];
        let Some(f) = intake(ray, values[k]) else {
            s.done[k] = true;
            continue;
        };
        ray.result.iterations += 1;
        if ray.bracket_hi.is_finite() {
            ray.result.refine_evals += 1;
            bracket_update(ray, f);
            if bracket_done(p, ctx, ray) {
                s.done[k] = true;
            } else {
                s.brackets.push(k as u32);
            }
            continue;
        }
        if f <= 0.0 {
            s.done[k] = if ray.first {
                let t = ray.t;
                hit(p, ctx, ray, t);
                true
            } else {
                let (a, fa, b) = (ray.t_acc, ray.r_acc, ray.t);
                let done = crossing(p, ctx, ray, (a, fa), (b, f));
                if !done && ray.bracket_hi.is_finite() {
                    s.brackets.push(k as u32);
                }
                done
            };
            continue;
        }
        if ray.verify > 0.0 {
            // The step was longer than the certified one (the minimum step):
            // the balls of radius F/λ around both ends must cover the gap
            // (the overlap test of Keinert et al. 2014), else a surface
            // thinner than the step could lie in it. On failure, this sample
            // is wasted and the ray takes the certified step instead.
            let lambda = std::mem::take(&mut ray.verify);
            if ray.r_acc + f < lambda * (ray.t - ray.t_acc) {
                let t = ray.t_acc + ray.r_acc / lambda;
                s.done[k] = go(p, ctx, ray, t);
                continue;
            }
        }
        s.pending.push((k as u32, f));
    }
    // With a bound of the region the packet is in (it holds on the rest of
    // every ray's range, which ends where the region does), a ray takes it
    // for up to `REGION_STEPS` steps where it places the next sample far
    // enough: the bracket's midpoint, or a step of at least the minimum step.
    // The others bound their segment as without it, and take the smaller of
    // both bounds.
    let region = ctx.region_gradient;
    if let Some(g) = &region {
        let mut keep = 0;
        for j in 0..s.brackets.len() {
            let k = s.brackets[j];
            let ray = &mut rays[active[k as usize] as usize];
            let lambda = region_bound(g, ray.dir).min(p.global_lipschitz);
            let half = 0.5 * (ray.bracket_hi - ray.t_acc);
            if ray.region < REGION_STEPS && ray.r_acc >= lambda * half {
                ray.region += 1;
                ray.verify = lambda;
                bracket_sample(ray);
            } else {
                s.brackets[keep] = k;
                keep += 1;
            }
        }
        s.brackets.truncate(keep);
        let mut keep = 0;
        for j in 0..s.pending.len() {
            let (k, f) = s.pending[j];
            let ray = &mut rays[active[k as usize] as usize];
            let lambda = region_bound(g, ray.dir).min(p.global_lipschitz);
            if ray.region < REGION_STEPS && f >= lambda * p.min_step {
                ray.region += 1;
                let segment = ray.segment;
                ray.segment = f32::INFINITY;
                s.done[k as usize] = segment_step(p, ctx, ray, f, lambda, false);
                // Where the region's bound is not taken, the segment grows on
                // from where it was.
                ray.segment = ray.segment.min(p.kappa * segment.max(p.min_step));
            } else {
                s.pending[keep] = (k, f);
                keep += 1;
            }
        }
        s.pending.truncate(keep);
    }
    // The smaller of a segment's bound and the region's.
    let tighter = |lambda: f32, ray: &Ray| match &region {
        Some(g) => lambda.min(region_bound(g, ray.dir)),
        None => lambda,
    };
    // Rays refining a crossing: a bound over the near half of each bracket
    // places the next sample (no root lies before `min(mid, a + F(a)/λ)`).
    if !s.brackets.is_empty() {
        s.a.clear();
        s.b.clear();
        for &k in &s.brackets {
            // The bound of the bracket's near half, where the next sample lies.
            let ray = &rays[active[k as usize] as usize];
            s.a.push(ray.at(ray.t_acc));
            s.b.push(ray.at(0.5 * (ray.t_acc + ray.bracket_hi)));
        }
        s.bounds.resize(s.brackets.len(), 0.0);
        ctx.segment.bounds(&s.a, &s.b, &mut s.bounds);
        for (&k, &lambda) in s.brackets.iter().zip(&s.bounds) {
            let ray = &mut rays[active[k as usize] as usize];
            ray.result.bound_evals += 1;
            let lambda = tighter(lambda, ray).min(p.global_lipschitz);
            ray.verify = if lambda.is_finite() { lambda } else { 0.0 };
            bracket_sample(ray);
        }
    }
    // Bounds for every pending ray; an unbounded one retries on a shorter segment.
    while !s.pending.is_empty() {
        s.a.clear();
        s.b.clear();
        for &(k, _) in &s.pending {
            let ray = &rays[active[k as usize] as usize];
            let end = (ray.t + ray.segment).min(ray.t_max);
            s.a.push(ray.at(ray.t));
            s.b.push(ray.at(end));
        }
        s.bounds.resize(s.pending.len(), 0.0);
        s.ranges.resize(s.pending.len(), Interval::point(0.0));
        ctx.segment
            .bounds_and_ranges(&s.a, &s.b, &mut s.bounds, &mut s.ranges);
        s.retry.clear();
        for ((&(k, f), &lambda), range) in s.pending.iter().zip(&s.bounds).zip(&s.ranges) {
            let ray = &mut rays[active[k as usize] as usize];
            ray.result.bound_evals += 1;
            // The global bound holds on every segment too, and so does the
            // region's.
            let lambda = tighter(lambda, ray).min(p.global_lipschitz);
            // A range of sign·f above 0 proves the whole segment empty.
            let empty = !range.nan
                && if ray.sign > 0.0 {
                    range.lo > 0.0
                } else {
                    range.hi < 0.0
                };
            if !lambda.is_finite() && !empty && ray.segment > p.min_step {
                ray.segment = (ray.segment * 0.125).max(p.min_step);
                s.retry.push((k, f));
                continue;
            }
            s.done[k as usize] = segment_step(p, ctx, ray, f, lambda, empty);
        }
        std::mem::swap(&mut s.pending, &mut s.retry);
    }
    let mut keep = 0;
    for k in 0..active.len() {
        if !s.done[k] {
            active[keep] = active[k];
            keep += 1;
        }
    }
    active.truncate(keep);
}

/// Counts the field value `v` sampled at `ray.t` and returns it as the ray
/// traces it (`sign·v`; the first sample fixes the sign), or `None` after
/// ending the ray as [`Outcome::Invalid`] on a NaN: no step and no sign
/// change can be certified from it.
#[inline]
fn intake(ray: &mut Ray, v: f32) -> Option<f32> {
    ray.result.evals += 1;
    if ray.sign == 0.0 {
        ray.sign = if v < 0.0 { -1.0 } else { 1.0 };
    }
    let f = v * ray.sign;
    if f.is_nan() {
        finish(ray, Outcome::Invalid, f32::INFINITY);
        return None;
    }
    Some(f)
}

#[inline]
fn finish(ray: &mut Ray, outcome: Outcome, t: f32) {
    ray.result.outcome = outcome;
    ray.result.t = if outcome == Outcome::Hit {
        t
    } else {
        f32::INFINITY
    };
}

/// A hit at `t` by the value test (`F < ε`): run the refiner, then record.
fn hit(p: &Params, ctx: &mut Ctx, ray: &mut Ray, t: f32) {
    let t = match p.refine {
        Some(refiner) => refine::after_hit(refiner, p, ctx, ray, t),
        None => t,
    };
    finish(ray, Outcome::Hit, t);
}

/// Samples a bracket refinement may take beyond the tracer's step cap.
const BRACKET_SAMPLES: u32 = 96;
/// Samples of a bracket placed by its local bound before it is bisected.
const CERTIFIED_SAMPLES: u32 = 24;

/// A sign change between the accepted sample `(a, F(a))`, `F(a) > 0`, and
/// `(b, F(b))`, `F(b) ≤ 0`: the crossing is refined to the bracket
/// tolerance before it is reported (bisection inside the packet, or the
/// chosen bracket refiner). Returns whether the ray is done.
fn crossing(
    p: &Params,
    ctx: &mut Ctx,
    ray: &mut Ray,
    (a, fa): (f32, f32),
    (b, fb): (f32, f32),
) -> bool {
    match p.refine {
        Some(refiner @ (Refiner::Illinois | Refiner::Itp | Refiner::Newton)) => {
            ray.verify = 0.0;
            match refine::bracket(refiner, p, ctx, ray, (a, fa), (b, fb)) {
                Some((t, lo, hi)) => land(p, ctx, ray, t, lo, hi),
                None => {
                    finish(ray, Outcome::Invalid, f32::INFINITY);
                    true
                }
            }
        }
        _ => {
            ray.t_acc = a;
            ray.r_acc = fa;
            ray.bracket_hi = b;
            ray.step = 0.0;
            bracket_next(p, ctx, ray)
        }
    }
}

/// One sample of the crossing refinement: `F(t_acc) > 0 ≥ F(bracket_hi)`.
fn bisect(p: &Params, ctx: &mut Ctx, ray: &mut Ray, f: f32) -> bool {
    ray.result.refine_evals += 1;
    bracket_update(ray, f);
    bracket_next(p, ctx, ray)
}

/// Moves the end of the bracket that the sample `F(t) = f` replaces.
#[inline]
fn bracket_update(ray: &mut Ray, f: f32) {
    if f > 0.0 {
        ray.t_acc = ray.t;
        ray.r_acc = f;
    } else {
        ray.bracket_hi = ray.t;
    }
}

/// Ends the bracket refinement when it is within tolerance, or sets its next
/// sample with the bound already known for it.
fn bracket_next(p: &Params, ctx: &mut Ctx, ray: &mut Ray) -> bool {
    if bracket_done(p, ctx, ray) {
        return true;
    }
    bracket_sample(ray);
    false
}

/// Whether the bracket refinement ends now (and the ray with it): the bracket
/// is within tolerance (a hit), its samples are used up (exhausted), or (with
/// a local bound λ of the bracket) the value test holds at `a` (a hit).
fn bracket_done(p: &Params, ctx: &mut Ctx, ray: &mut Ray) -> bool {
    let (a, b, fa) = (ray.t_acc, ray.bracket_hi, ray.r_acc);
    let lambda = ray.verify;
    // `step` counts the bracket's samples (its own use has ended with the march).
    ray.step += 1.0;
    if lambda > 0.0 && fa * p.inv_lipschitz < p.eps_at(a) && fa < lambda * p.eps_at(a) {
        ray.verify = 0.0;
        finish(ray, Outcome::Hit, a);
        return true;
    }
    let mid = 0.5 * (a + b);
    if b - a <= refine::tolerance(p, b) || mid <= a || mid >= b {
        land(p, ctx, ray, mid, a, b)
    } else if ray.step > BRACKET_SAMPLES as f32 {
        // Not refined to the tolerance: no hit can be claimed.
        ray.verify = 0.0;
        finish(ray, Outcome::Exhausted, f32::INFINITY);
        true
    } else {
        false
    }
}

/// The next sample of a bracket: its midpoint, or where a local bound λ of
/// the bracket is known, never beyond `a + F(a)/λ`, so that the root found
/// is the first one of the bracket. Without a bound, or after
/// [`CERTIFIED_SAMPLES`] (the ray is then marked uncertified), it is plain
/// bisection: some root of the bracket.
#[inline]
fn bracket_sample(ray: &mut Ray) {
    let (a, b, fa, lambda) = (ray.t_acc, ray.bracket_hi, ray.r_acc, ray.verify);
    let mid = 0.5 * (a + b);
    ray.t = if lambda > 0.0 && ray.step <= CERTIFIED_SAMPLES as f32 {
        mid.min(a + fa / lambda).max(a.next_up())
    } else {
        if lambda > 0.0 {
            // A loose bound on a near-tangent ray: bisect the rest. The hit is
            // then within the bracket's width of the first root.
            ray.result.certified = false;
        }
        mid
    };
}

/// Reports the refined crossing `t` of the bracket `[a, b]` as a hit. A sign
/// change is a root only where the field is continuous: when the shape has
/// no finite global bound, a finite local bound over the bracket must prove
/// continuity, else (a pole, a jump) the ray is invalid.
fn land(p: &Params, ctx: &mut Ctx, ray: &mut Ray, t: f32, a: f32, b: f32) -> bool {
    ray.verify = 0.0;
    // A finite bound of the region the ray is in proves continuity too.
    if a < b && !p.global_lipschitz.is_finite() && ctx.region_gradient.is_none() {
        ray.result.bound_evals += 1;
        let mut bound = [0.0f32];
        ctx.segment.bounds(&[ray.at(a)], &[ray.at(b)], &mut bound);
        if !bound[0].is_finite() {
            finish(ray, Outcome::Invalid, f32::INFINITY);
            return true;
        }
    }
    finish(ray, Outcome::Hit, t);
    true
}

/// Ends a ray that ran out of steps (or returns its best candidate with `force_hit`).
fn exhausted(p: &Params, ctx: &mut Ctx, ray: &mut Ray) {
    if p.force_hit && ray.best_err.is_finite() {
        let t = ray.best_t;
        hit(p, ctx, ray, t);
    } else {
        finish(ray, Outcome::Exhausted, f32::INFINITY);
    }
}

/// Consumes the sample `f = sign·f(r(t))`; returns whether the ray is done.
fn step(p: &Params, ctx: &mut Ctx, ray: &mut Ray, f: f32) -> bool {
    ray.result.iterations += 1;
    if ray.bracket_hi.is_finite() {
        return bisect(p, ctx, ray, f);
    }
    match p.method {
        Method::Sphere | Method::SpherePlanar => sphere(p, ctx, ray, f),
        Method::Relaxed => relaxed(p, ctx, ray, f),
        Method::Accelerated => accelerated(p, ctx, ray, f, p.beta_accelerated),
        // The same rule: Bán and Valasek's smoothed slope took 6–7 % more
        // samples on every scene of the suite (docs/benchmarks.md).
        Method::AutoRelaxed => accelerated(p, ctx, ray, f, p.beta_auto),
        Method::Segment => unreachable!("segment rays are stepped by segment_round"),
        Method::MarchBisect => march_bisect(p, ctx, ray, f),
    }
}

/// Ends the ray if it has left its range or used its steps; else moves to `t`.
#[inline]
fn go(p: &Params, ctx: &mut Ctx, ray: &mut Ray, t: f32) -> bool {
    // Reaching the far end is leaving the range: the bounds' exit is outside.
    if t >= ray.t_max {
        finish(ray, Outcome::Miss, f32::INFINITY);
        return true;
    }
    if ray.result.iterations >= p.max_steps {
        exhausted(p, ctx, ray);
        return true;
    }
    ray.t = t;
    false
}

/// Proposes the next sample of an over-relaxed method: the accepted empty ball
/// reaching the far end proves a miss; otherwise sample at most at the far end
/// (the overlap test then decides).
#[inline]
fn propose(p: &Params, ctx: &mut Ctx, ray: &mut Ray, step: f32) -> bool {
    if ray.t_acc >= ray.t_max || ray.t_acc + ray.r_acc >= ray.t_max {
        finish(ray, Outcome::Miss, f32::INFINITY);
        return true;
    }
    if ray.result.iterations >= p.max_steps {
        exhausted(p, ctx, ray);
        return true;
    }
    ray.step = step.min(ray.t_max - ray.t_acc);
    ray.t = ray.t_acc + ray.step;
    false
}

/// Hart 1996: `t += r`. `SpherePlanar` adds the secant extrapolation of erratum E1
/// after the last step (heuristic).
fn sphere(p: &Params, ctx: &mut Ctx, ray: &mut Ray, f: f32) -> bool {
    let r = f * p.inv_lipschitz;
    let t = ray.t;
    if r < 0.0 && !ray.first {
        // Stepped past a sign change (the divisor is no true bound here).
        let fa = ray.r_acc * p.lipschitz;
        return crossing(p, ctx, ray, (ray.t_acc, fa), (t, f));
    }
    if r < p.eps_at(t) {
        let mut t_hit = t;
        if p.method == Method::SpherePlanar && !ray.first && ray.r_acc > r {
            // s = f_n · d / (f_{n−1} − f_n), clamped to 100 last steps (grazing planes need ~1/|m|).
            let s = (r * ray.d_prev / (ray.r_acc - r)).clamp(0.0, 100.0 * ray.d_prev);
            t_hit += s;
        }
        hit(p, ctx, ray, t_hit);
        return true;
    }
    ray.first = false;
    ray.d_prev = r;
    ray.r_acc = r;
    ray.t_acc = t;
    go(p, ctx, ray, t + r)
}

/// Records an accepted sample: `Some(done)` when it ends the ray's stepping
/// (a hit by the value test, or a sign change past the last accepted sample,
/// which is then refined), `None` to go on.
#[inline]
fn accept(p: &Params, ctx: &mut Ctx, ray: &mut Ray, r: f32) -> Option<bool> {
    let t = ray.t;
    if r < 0.0 && !ray.first {
        let (a, fa) = (ray.t_acc, ray.r_acc * p.lipschitz);
        return Some(crossing(p, ctx, ray, (a, fa), (t, r * p.lipschitz)));
    }
    if !ray.first {
        ray.d_prev = t - ray.t_acc;
        ray.r_prev = ray.r_acc;
    }
    ray.t_acc = t;
    ray.r_acc = r;
    let eps = p.eps_at(t);
    // The minimum-error candidate is only ever used by `force_hit`.
    if p.force_hit {
        let err = r.abs() / eps.max(f32::MIN_POSITIVE);
        if err < ray.best_err {
            ray.best_err = err;
            ray.best_t = t;
        }
    }
    if r < eps {
        hit(p, ctx, ray, t);
        return Some(true);
    }
    // A failed sample ahead whose ball meets this one: everything up to it is
    // covered by the two balls, so it is accepted in turn, for free.
    if ray.kept_t > t && t + r >= ray.kept_t - ray.kept_r {
        let (tk, rk) = (ray.kept_t, ray.kept_r);
        ray.kept_t = f32::NAN;
        ray.d_prev = tk - t;
        ray.r_prev = r;
        ray.t_acc = tk;
        ray.r_acc = rk;
        ray.t = tk;
        if rk < p.eps_at(tk) {
            hit(p, ctx, ray, tk);
            return Some(true);
        }
    } else if !(ray.kept_t > t) {
        ray.kept_t = f32::NAN;
    }
    None
}

/// Keeps a sample that failed its overlap test, when it lies outside.
#[inline]
fn keep_failed(ray: &mut Ray, r: f32) {
    if r > 0.0 {
        ray.kept_t = ray.t;
        ray.kept_r = r;
    }
}

/// Keinert et al. 2014: steps of `ω·r`, accepted when the unbounding spheres overlap.
fn relaxed(p: &Params, ctx: &mut Ctx, ray: &mut Ray, f: f32) -> bool {
    let r = f * p.inv_lipschitz;
    if ray.first {
        ray.omega = p.omega;
    }
    // A sample inside (r < 0) means the spheres cannot certify the gap: fail too.
    if !ray.plain && ray.omega > 1.0 && (r < 0.0 || ray.r_acc + r < ray.step) {
        // Overlap test failed: this sample was wasted. Fall back.
        let t = if p.keep_omega {
            ray.t_acc + ray.r_acc
        } else {
            let t = ray.t_acc + ray.step * (2.0 - ray.omega);
            ray.omega = 1.0;
            t
        };
        ray.plain = true;
        return go(p, ctx, ray, t);
    }
    if let Some(done) = accept(p, ctx, ray, r) {
        return done;
    }
    ray.first = false;
    ray.plain = false;
    propose(p, ctx, ray, ray.omega * r)
}

/// `accelerated`'s β adapts per ray: it starts at the setting, moves a
/// fraction [`BETA_UP`] of the way to [`BETA_TOP`] after each accepted long
/// step and is multiplied by [`BETA_DOWN`] (down to half the setting) after
/// each failed overlap test. On the suite this takes fewer evaluations than
/// any fixed β on every scene (docs/benchmarks.md).
pub const BETA_UP: f32 = 0.45;
pub const BETA_TOP: f32 = 0.99;
pub const BETA_DOWN: f32 = 0.8;

/// The longest step of `accelerated`, as a multiple of the sample's distance
/// `r`. With β = 1 its step is `2r/(1 + m)` for the secant slope `−m`, over
/// `2r` only where the field grows along the ray: the ray has passed its
/// nearest surface, and the planar guess is most often wrong there, because
/// another surface comes nearer. Capped at `2r` (the field is never assumed
/// to grow), with [`BETA_UP`], the suite's scenes take as few or fewer
/// evaluations (docs/benchmarks.md).
pub const ACCELERATED_MAX_FACTOR: f32 = 2.0;

/// Bálint & Valasek 2018: the step whose next sphere just touches the current one,
/// relaxed by β (adapted per ray from `beta`, see [`BETA_UP`]); first step and the
/// step after a failure are plain. `accelerated` starts β at its setting
/// `beta_accelerated`, `auto-relaxed` at `beta_auto`.
fn accelerated(p: &Params, ctx: &mut Ctx, ray: &mut Ray, f: f32, beta: f32) -> bool {
    let r = f * p.inv_lipschitz;
    if ray.first {
        ray.omega = beta;
    }
    if !ray.plain && (r < 0.0 || ray.step > ray.r_acc + r) {
        keep_failed(ray, r);
        ray.omega = (ray.omega * BETA_DOWN).max(0.5 * beta);
        ray.plain = true;
        ray.step = ray.r_acc;
        return go(p, ctx, ray, ray.t_acc + ray.r_acc);
    }
    if !ray.plain && !ray.first {
        ray.omega += (BETA_TOP.max(beta) - ray.omega) * BETA_UP;
    }
    let was_plain = ray.plain || ray.first;
    if let Some(done) = accept(p, ctx, ray, r) {
        return done;
    }
    let first = ray.first;
    ray.first = false;
    let (ri, rp, d) = (ray.r_acc, ray.r_prev, ray.d_prev);
    let step = if first || (was_plain && d == 0.0) {
        ri
    } else {
        let denom = (d + rp - ri).max(1e-12);
        (ri + ray.omega * ri * (d - rp + ri) / denom).min(ACCELERATED_MAX_FACTOR * ri)
    };
    ray.plain = step <= ri;
    propose(p, ctx, ray, step)
}

/// Galin et al. 2020: the segment-tracing step from `F = f > 0` at `ray.t`
/// with the local bound `lambda` of the segment ahead (capped by the shape's
/// global bound); the next segment is κ times this step.
///
/// - Hit when `F < ε·L` (L the divisor of the sphere family) and `F < ε·λ`.
/// - The whole segment when its value range (`empty`) excludes 0.
/// - Where the certified step `F/λ` is shorter than the minimum step, the
///   minimum step, which the next sample verifies (overlap test).
/// - Where no finite bound exists even on a segment of the minimum step, the
///   ray marches by the minimum step and is marked uncertified.
fn segment_step(
    p: &Params,
    ctx: &mut Ctx,
    ray: &mut Ray,
    f: f32,
    lambda: f32,
    empty: bool,
) -> bool {
    let t = ray.t;
    let eps = p.eps_at(t);
    if f * p.inv_lipschitz < eps && f < lambda * eps {
        hit(p, ctx, ray, t);
        return true;
    }
    ray.first = false;
    ray.t_acc = t;
    ray.r_acc = f;
    let end = (t + ray.segment).min(ray.t_max);
    let safe = if !lambda.is_finite() {
        0.0
    } else if lambda > 0.0 {
        f / lambda
    } else {
        f32::INFINITY
    };
    if empty {
        // The value range certifies the whole segment.
        if end >= ray.t_max {
            finish(ray, Outcome::Miss, f32::INFINITY);
            return true;
        }
        ray.segment = (p.kappa * (end - t)).max(p.min_step);
        return go(p, ctx, ray, end.max(t.next_up()));
    }
    let delta = safe.min(ray.segment);
    ray.segment = (p.kappa * delta).max(p.min_step);
    if delta >= p.min_step {
        // Galin et al.'s step.
        return go(p, ctx, ray, t + delta);
    }
    if lambda.is_finite() {
        // λ holds on [t, t + min_step] (the segment is at least that long,
        // or ends at the far end): the next sample verifies the step.
        ray.verify = lambda;
    } else {
        // No bound at all (δ = 0, the segment is the minimum): uncertified.
        ray.result.certified = false;
    }
    let next = t + p.min_step;
    if next >= ray.t_max && lambda.is_finite() && t < ray.t_max {
        // The far end is within the minimum step: sample it, so that the
        // step to it is verified too (a ray range may end anywhere: at the
        // bounds, or where spatial pruning hands the ray on).
        if ray.result.iterations >= p.max_steps {
            exhausted(p, ctx, ray);
            return true;
        }
        ray.t = ray.t_max;
        return false;
    }
    go(p, ctx, ray, next)
}

/// Fixed steps until the sign changes, then a bracket refiner (heuristic:
/// features thinner than the step can be jumped).
fn march_bisect(p: &Params, ctx: &mut Ctx, ray: &mut Ray, f: f32) -> bool {
    let t = ray.t;
    if f <= 0.0 {
        if ray.first {
            finish(ray, Outcome::Hit, t);
            return true;
        }
        let (a, fa) = (ray.t_acc, ray.r_acc);
        return crossing(p, ctx, ray, (a, fa), (t, f));
    }
    ray.first = false;
    ray.t_acc = t;
    ray.r_acc = f;
    if t >= ray.t_max {
        finish(ray, Outcome::Miss, f32::INFINITY);
        return true;
    }
    // The fixed step, computed at the first sample and kept in `step` (which
    // this method does not otherwise use).
    if ray.step == 0.0 {
        ray.step = if p.march_step > 0.0 {
            p.march_step
        } else {
            ((ray.t_max - ray.t_min) / p.max_steps.saturating_sub(2).max(1) as f32).max(1e-6)
        };
    }
    let h = ray.step;
    // The far end itself is sampled: a crossing just before it must be seen.
    if ray.result.iterations >= p.max_steps {
        exhausted(p, ctx, ray);
        return true;
    }
    ray.t = march_at(ray, ray.result.iterations, h, ray.t_max);
    false
}

/// The `k`-th fixed-step sample of a `march-bisect` ray (the 0-th at its
/// start), from the start rather than by adding steps, so that rounding
/// cannot shorten the steps and leave the far end beyond the step cap.
#[inline]
fn march_at(ray: &Ray, k: u32, h: f32, t_max: f32) -> f32 {
    (ray.t_min + k as f32 * h).min(t_max)
}
