//! Tracers: where a ray first meets the surface `f = 0`, by every sampling
//! technique of the literature (see `docs/techniques.md` of the project and the
//! papers cited on each method).
//!
//! Rays travel in packets: every step gathers the sample points of the rays
//! still active, evaluates them in one batch call, updates each ray's state
//! machine and compacts the active list (`sphere` and `sphere-planar` hold
//! their packets as structure-of-arrays lanes updated in one branch-free
//! pass, and hand only their rare cases to the state machine). Each ray reports iterations, field
//! evaluations (wasted ones included), bound evaluations and an [`Outcome`].
//!
//! | method | conservative | reference |
//! |---|---|---|
//! | `sphere` | yes (with a true Lipschitz bound) | Hart 1996 |
//! | `sphere-planar` | **no** (heuristic) | last-two-steps secant correction, erratum E1 |
//! | `relaxed` | yes (overlap test) | Keinert et al. 2014 |
//! | `accelerated` | yes (overlap test) | Bálint & Valasek 2018 |
//! | `auto-relaxed` | yes (overlap test) | `accelerated`'s rule, β from `beta_auto` (Bán & Valasek 2023's smoothed slope took more samples) |
//! | `segment` | yes (local interval bounds) | Galin et al. 2020 |
//! | `march-bisect` | **no** (heuristic) | fixed-step march + bracket refiner |
//!
//! The per-tile cone pre-pass (Aaltonen 2018) sits in front of any of them for
//! camera images ([`trace_image`]); refiners ([`Refiner`]) run after any tracer.
//! This crate does not shade or write images; `sdfray-render` does.

// `!(a <= b)` is used on purpose: it is true for NaN, unlike `a > b`.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod camera;
mod cone;
mod lanes;
mod march;
mod normals;
mod prune;
mod refine;

pub use camera::{Camera, CameraError, CameraFrame, Projection};
pub use cone::{cone_pass, pixel_starts as cone_pixel_starts, tile_cones, ConeTile, TileCone};
pub use march::{trace_rays, trace_rays_watched, trace_rays_with_starts, validate_rays};
pub use march::{ACCELERATED_MAX_FACTOR, BETA_DOWN, BETA_TOP, BETA_UP};
pub use normals::{normals, NormalMethod};
pub use prune::{prune_starts, validate_tiles, PruneStats, DEFAULT_TILES as DEFAULT_PRUNE_TILES};
pub use refine::Refiner;

use sdfray_tape::Tape;

/// How a ray ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Outcome {
    Hit = 0,
    /// Left `[t_min, t_max]` or the scene's bounds.
    Miss = 1,
    /// Reached the step cap.
    Exhausted = 2,
    /// The field is NaN where the ray needs it (`sqrt` or `ln` of a negative
    /// value), or changes sign without a root (a pole): no surface can be
    /// certified on this ray, and none is reported.
    Invalid = 3,
}

impl Outcome {
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Hit => "hit",
            Outcome::Miss => "miss",
            Outcome::Exhausted => "exhausted",
            Outcome::Invalid => "invalid",
        }
    }
}

/// What one ray reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayResult {
    /// Ray parameter of the hit; `+inf` unless the outcome is a hit.
    pub t: f32,
    pub iterations: u32,
    /// Field evaluations, wasted ones (failed relaxed steps, refiner probes) included.
    pub evals: u32,
    /// Field evaluations spent refining the hit (a crossing's bracket, or the
    /// chosen refiner), counted in `evals` too.
    pub refine_evals: u32,
    /// Interval / local-bound evaluations (segment tracing).
    pub bound_evals: u32,
    pub outcome: Outcome,
    /// False when part of the ray was crossed by uncertified fixed steps
    /// (segment tracing where no finite bound exists): a surface thinner than
    /// such a step may have been missed there.
    pub certified: bool,
}

impl RayResult {
    /// A ray that has not been traced: a miss after no work.
    pub const MISS: RayResult = RayResult {
        t: f32::INFINITY,
        iterations: 0,
        evals: 0,
        refine_evals: 0,
        bound_evals: 0,
        outcome: Outcome::Miss,
        certified: true,
    };
}

/// The tracers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    Sphere,
    SpherePlanar,
    Relaxed,
    Accelerated,
    AutoRelaxed,
    Segment,
    MarchBisect,
}

impl Method {
    pub const ALL: [Method; 7] = [
        Method::Sphere,
        Method::SpherePlanar,
        Method::Relaxed,
        Method::Accelerated,
        Method::AutoRelaxed,
        Method::Segment,
        Method::MarchBisect,
    ];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Method::Sphere => "sphere",
            Method::SpherePlanar => "sphere-planar",
            Method::Relaxed => "relaxed",
            Method::Accelerated => "accelerated",
            Method::AutoRelaxed => "auto-relaxed",
            Method::Segment => "segment",
            Method::MarchBisect => "march-bisect",
        }
    }

    /// Parses a name; the error lists the valid ones.
    pub fn from_name(name: &str) -> Result<Method, TraceError> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                TraceError::InvalidParameter(format!(
                    "unknown method `{name}`: expected one of {}",
                    Method::ALL.map(Method::name).join(", ")
                ))
            })
    }

    /// Whether the method never skips the first surface when the field's bounds are true.
    #[must_use]
    pub fn is_conservative(self) -> bool {
        !matches!(self, Method::SpherePlanar | Method::MarchBisect)
    }
}

/// Errors of tracing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TraceError {
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// A [`Watch`] asked the trace to stop before every ray had ended.
    #[error("cancelled")]
    Cancelled,
}

/// Watches a long trace from its worker threads: told how many rays have
/// ended as each group of rays (a few thousand) ends, and asked before each
/// group whether to stop. A trace that skipped a group for it returns
/// [`TraceError::Cancelled`], never a partial result. Any `Fn(u64) + Sync`
/// closure is a watch that never stops.
pub trait Watch: Sync {
    /// `rays` more rays have ended.
    fn done(&self, _rays: u64) {}
    /// Whether to stop now.
    fn stop(&self) -> bool {
        false
    }
}

impl<F: Fn(u64) + Sync> Watch for F {
    fn done(&self, rays: u64) {
        self(rays);
    }
}

/// Every knob of every tracer; [`Settings::default`] gives the documented defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    pub method: Method,
    /// Absolute hit tolerance ε (distance units).
    pub eps: f32,
    /// Relative tolerance: stop when `r < eps + eps_rel·t` (the pixel cone,
    /// `eps_rel = tan(fov/2)/H`; set by the image tracer when `pixel_eps` is on).
    pub eps_rel: f32,
    pub pixel_eps: bool,
    pub max_steps: u32,
    pub t_min: f32,
    /// Far limit; rays are also clipped to the shape's bounding box when finite.
    pub t_max: f32,
    /// Over-relaxation ω of `relaxed`, in [1, 2).
    pub omega: f32,
    /// `relaxed`: keep ω after a failed overlap test (Galin's variant) instead of
    /// setting ω = 1 for the rest of the ray (Keinert et al.'s listing).
    pub keep_omega: bool,
    /// `relaxed`: return the minimum-error candidate for rays that exhaust their steps.
    pub force_hit: bool,
    /// β of `accelerated` (Bálint & Valasek use 0.88).
    pub beta_accelerated: f32,
    /// β of `auto-relaxed`: where each ray's adaptive β starts, as
    /// `beta_accelerated` for `accelerated` (the two share a step rule).
    pub beta_auto: f32,
    /// Segment growth factor κ of `segment`.
    pub kappa: f32,
    /// Minimum step of `segment` (Galin et al. use 1e-3).
    pub min_step: f32,
    /// Step of `march-bisect`; 0 picks `(t_max − t_min) / max_steps`.
    pub march_step: f32,
    /// Refiner run after the tracer (`march-bisect` always brackets; default bisection).
    pub refine: Option<Refiner>,
    /// Overrides the shape's global Lipschitz bound (needed for fields whose
    /// bound is unknown; the result is then only as safe as the value given).
    pub lipschitz: Option<f32>,
    /// Rays per packet.
    pub packet: usize,
    /// Tile sizes of the spatial pruning of camera images, coarsest first
    /// (`prune.rs`); empty turns pruning off. Not used with the cone pre-pass.
    pub prune: Vec<u32>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            method: Method::AutoRelaxed,
            eps: 1e-4,
            eps_rel: 0.0,
            pixel_eps: false,
            max_steps: 256,
            t_min: 0.0,
            t_max: 100.0,
            omega: 1.6,
            keep_omega: false,
            force_hit: false,
            beta_accelerated: 0.88,
            beta_auto: 0.88,
            kappa: 1.5,
            min_step: 1e-3,
            march_step: 0.0,
            refine: None,
            lipschitz: None,
            packet: 256,
            prune: prune::DEFAULT_TILES.to_vec(),
        }
    }
}

/// Largest step cap accepted.
pub const MAX_STEPS_LIMIT: u32 = 1 << 24;

/// Largest `t_max` accepted. Far ends beyond it help no image (points that
/// far have no f32 precision left, and their squared coordinates near the
/// f32 range), and they let a tracer's arithmetic reach infinity: with an
/// infinite far end, `march-bisect` on an unbounded shape steps to `t = ∞`
/// and halves a bracket `[t, ∞]` forever, and a bracket near `f32::MAX`
/// overflows when halved in the same way.
pub const MAX_T: f32 = 1e15;

impl Settings {
    /// Checks every parameter, naming the first bad one.
    pub fn validate(&self) -> Result<(), TraceError> {
        let bad = |what: &str| Err(TraceError::InvalidParameter(what.to_string()));
        if !(self.eps.is_finite() && self.eps >= 0.0) {
            return bad("eps must be a finite number ≥ 0");
        }
        if !(self.eps_rel.is_finite() && self.eps_rel >= 0.0) {
            return bad("eps_rel must be a finite number ≥ 0");
        }
        if self.eps == 0.0 && self.eps_rel == 0.0 && !self.pixel_eps {
            return bad("eps must be > 0 (or use the pixel-cone ε)");
        }
        if self.max_steps == 0 || self.max_steps > MAX_STEPS_LIMIT {
            return bad("max_steps must be in 1..=16777216");
        }
        if !(self.t_min.is_finite() && self.t_min >= 0.0) {
            return bad("t_min must be a finite number ≥ 0");
        }
        if !(self.t_max.is_finite() && self.t_max <= MAX_T) {
            return bad("t_max must be a finite number ≤ 1e15");
        }
        if self.t_max <= self.t_min {
            return bad("t_max must be greater than t_min");
        }
        if !(self.omega >= 1.0 && self.omega < 2.0) {
            return bad("omega must be in [1, 2)");
        }
        if !(self.beta_accelerated > 0.0 && self.beta_accelerated <= 1.0) {
            return bad("beta (accelerated) must be in (0, 1]");
        }
        if !(self.beta_auto > 0.0 && self.beta_auto <= 1.0) {
            return bad("beta (auto-relaxed) must be in (0, 1]");
        }
        if !(self.kappa >= 1.0 && self.kappa.is_finite()) {
            return bad("kappa must be a finite number ≥ 1");
        }
        if !(self.min_step.is_finite() && self.min_step > 0.0) {
            return bad("min_step must be a finite number > 0");
        }
        if !(self.march_step.is_finite() && self.march_step >= 0.0) {
            return bad("march_step must be a finite number ≥ 0");
        }
        if let Some(l) = self.lipschitz {
            if !(l.is_finite() && l > 0.0) {
                return bad("lipschitz must be a finite number > 0");
            }
        }
        if self.packet == 0 || self.packet > 1 << 20 {
            return bad("packet must be in 1..=1048576");
        }
        if !self.prune.is_empty() {
            validate_tiles(&self.prune)?;
        }
        Ok(())
    }

    /// The Lipschitz bound the tracers divide by, and whether it is the shape's
    /// own (true) or assumed (1 for fields whose bound is unknown).
    #[must_use]
    pub fn effective_lipschitz(&self, tape: &Tape) -> (f32, bool) {
        match self.lipschitz {
            Some(l) => (l, false),
            None => usable_bound(tape.lipschitz()).map_or((1.0, false), |l| (l, true)),
        }
    }
}

/// A global Lipschitz bound the tracers can divide by: finite and positive
/// (shapes report `∞` when they have none).
#[must_use]
pub fn usable_bound(l: f32) -> Option<f32> {
    (l.is_finite() && l > 0.0).then_some(l)
}

impl Method {
    /// The method to use when none is given, for a field whose own global
    /// Lipschitz bound is `own` (∞ when unknown) and the user's `lipschitz`:
    /// `auto-relaxed`, or `segment` for fields without a known bound, where
    /// the sphere family would divide by an assumed 1.
    #[must_use]
    pub fn default_for(own: f32, lipschitz: Option<f32>) -> Method {
        if lipschitz.is_none() && usable_bound(own).is_none() {
            Method::Segment
        } else {
            Method::AutoRelaxed
        }
    }
}

impl Settings {
    /// Why these settings cannot be conservative on a field whose own global
    /// Lipschitz bound is `own` (∞ when unknown), when they cannot: the
    /// sphere family on a field without a known bound (it divides by 1,
    /// which may not bound the field, and can skip surfaces). `None` when
    /// they can, or when the method never is (`sphere-planar`,
    /// `march-bisect` are heuristics by definition).
    #[must_use]
    pub fn conservative_warning(&self, own: f32) -> Option<String> {
        let sphere_family = matches!(
            self.method,
            Method::Sphere | Method::Relaxed | Method::Accelerated | Method::AutoRelaxed
        );
        let known = usable_bound(own).is_some();
        (sphere_family && !known && self.lipschitz.is_none()).then(|| {
            format!(
                "the field has no known Lipschitz bound: `{}` divides by 1, which may not bound it, \
                 and can skip surfaces; use method `segment` (local bounds) or give a Lipschitz bound",
                self.method.name()
            )
        })
    }
}

/// Sums, means and maxima over rays.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Summary {
    pub rays: u64,
    pub hits: u64,
    pub misses: u64,
    pub exhausted: u64,
    /// Rays ended on a NaN or a pole of the field ([`Outcome::Invalid`]).
    pub invalid: u64,
    /// Rays that took uncertified steps ([`RayResult::certified`] false).
    pub uncertified: u64,
    pub iterations: u64,
    pub evals: u64,
    pub refine_evals: u64,
    pub bound_evals: u64,
    pub max_iterations: u32,
    pub max_evals: u32,
    pub max_bound_evals: u32,
}

impl Summary {
    /// The summary of `results`, in parallel over large images (sums and
    /// maxima of integers: the same whatever the split).
    #[must_use]
    pub fn of(results: &[RayResult]) -> Summary {
        use rayon::prelude::*;
        const PART: usize = 1 << 16;
        if results.len() <= PART {
            return Summary::of_part(results);
        }
        results
            .par_chunks(PART)
            .map(Summary::of_part)
            .reduce(Summary::default, |a, b| Summary {
                rays: a.rays + b.rays,
                hits: a.hits + b.hits,
                misses: a.misses + b.misses,
                exhausted: a.exhausted + b.exhausted,
                invalid: a.invalid + b.invalid,
                uncertified: a.uncertified + b.uncertified,
                iterations: a.iterations + b.iterations,
                evals: a.evals + b.evals,
                refine_evals: a.refine_evals + b.refine_evals,
                bound_evals: a.bound_evals + b.bound_evals,
                max_iterations: a.max_iterations.max(b.max_iterations),
                max_evals: a.max_evals.max(b.max_evals),
                max_bound_evals: a.max_bound_evals.max(b.max_bound_evals),
            })
    }

    fn of_part(results: &[RayResult]) -> Summary {
        let mut s = Summary::default();
        for r in results {
            s.rays += 1;
            match r.outcome {
                Outcome::Hit => s.hits += 1,
                Outcome::Miss => s.misses += 1,
                Outcome::Exhausted => s.exhausted += 1,
                Outcome::Invalid => s.invalid += 1,
            }
            s.uncertified += u64::from(!r.certified);
            s.iterations += r.iterations as u64;
            s.evals += r.evals as u64;
            s.refine_evals += r.refine_evals as u64;
            s.bound_evals += r.bound_evals as u64;
            s.max_iterations = s.max_iterations.max(r.iterations);
            s.max_evals = s.max_evals.max(r.evals);
            s.max_bound_evals = s.max_bound_evals.max(r.bound_evals);
        }
        s
    }
    #[must_use]
    pub fn mean_evals(&self) -> f64 {
        self.evals as f64 / self.rays.max(1) as f64
    }
    /// Mean field evaluations per ray spent refining hits (part of [`mean_evals`](Self::mean_evals)).
    #[must_use]
    pub fn mean_refine_evals(&self) -> f64 {
        self.refine_evals as f64 / self.rays.max(1) as f64
    }
    #[must_use]
    pub fn mean_iterations(&self) -> f64 {
        self.iterations as f64 / self.rays.max(1) as f64
    }
    #[must_use]
    pub fn mean_bound_evals(&self) -> f64 {
        self.bound_evals as f64 / self.rays.max(1) as f64
    }
}

/// Traces a camera image (row-major results), with the optional per-tile cone pre-pass.
pub fn trace_image(
    tape: &Tape,
    frame: &CameraFrame,
    settings: &Settings,
    cone_tile: Option<u32>,
) -> Result<Vec<RayResult>, TraceError> {
    trace_image_with_progress(tape, frame, settings, cone_tile, &|_| {})
}

/// [`trace_image`], watched by `done` (told how many rays have ended as each
/// group of rays ends, asked whether to stop).
pub fn trace_image_with_progress(
    tape: &Tape,
    frame: &CameraFrame,
    settings: &Settings,
    cone_tile: Option<u32>,
    done: &dyn Watch,
) -> Result<Vec<RayResult>, TraceError> {
    Ok(trace_image_detailed(tape, frame, settings, cone_tile, false, done)?.rays)
}

/// The settings a camera image is traced with: `settings` with the pixel-cone
/// ε resolved for `frame` (when `pixel_eps` is on), checked. Every image
/// tracer (this crate's, the GPU's) starts from them.
pub fn image_settings(settings: &Settings, frame: &CameraFrame) -> Result<Settings, TraceError> {
    let mut s = settings.clone();
    if s.pixel_eps {
        if frame.orthographic {
            // Pixels do not grow with distance: half a pixel, everywhere.
            s.eps = s.eps.max(0.5 * frame.pixel_footprint(1.0));
        } else {
            s.eps_rel = frame.pixel_radius();
        }
    }
    s.validate()?;
    Ok(s)
}

/// The ranges `[t0, t1]` tracers sample of rays for `tape` with
/// `settings`: `clipper(origin, dir, start)` is the ray's range from
/// `start` (at least `t_min`) to `t_max`, clipped to the shape's bounds
/// grown by a small margin, or `None` when the ray misses them. Every
/// tracer (this crate's, the GPU's) clips its rays so.
pub fn ray_clipper(
    tape: &Tape,
    settings: &Settings,
) -> impl Fn(glam::Vec3, glam::Vec3, f32) -> Option<(f32, f32)> + Sync {
    let bounds = march::trace_bounds(tape, settings);
    let (t_min, t_max) = (settings.t_min, settings.t_max);
    move |origin, dir, start| march::clip(&bounds, origin, dir, start.max(t_min), t_max)
}

/// A traced camera image with what the tracer learnt on the way.
#[derive(Debug, Clone)]
pub struct ImageTrace {
    /// One result per pixel, row-major.
    pub rays: Vec<RayResult>,
    /// What spatial pruning did (`None` when it was off).
    pub prune: Option<PruneStats>,
    /// The exact gradient of the field at each hit (zero elsewhere), when
    /// asked for and pruning was on: evaluated with the simplified tape of
    /// the hit's tile, so the same bits as the full tape's for much less.
    pub gradients: Option<Vec<glam::Vec3>>,
    /// Instructions of the tape each ray ended with, when pruning was on
    /// (0 where pruning proved the ray a miss before any tape ran).
    pub tape_lengths: Option<Vec<u32>>,
}

/// [`trace_image_with_progress`], also returning what spatial pruning did
/// (off when `settings.prune` is empty or the cone pre-pass is on) and,
/// with `gradients` and pruning on, the gradient at each hit.
pub fn trace_image_detailed(
    tape: &Tape,
    frame: &CameraFrame,
    settings: &Settings,
    cone_tile: Option<u32>,
    gradients: bool,
    done: &dyn Watch,
) -> Result<ImageTrace, TraceError> {
    let s = image_settings(settings, frame)?;
    let width = frame.width as usize;
    let ray = |i: usize| frame.pixel_ray((i % width) as u32, (i / width) as u32);
    let n = width * frame.height as usize;
    let plain = |rays| ImageTrace {
        rays,
        prune: None,
        gradients: None,
        tape_lengths: None,
    };
    match cone_tile {
        None if !s.prune.is_empty() => {
            let o = prune::trace_image_pruned(tape, frame, &s, &s.prune, gradients, done)?;
            Ok(ImageTrace {
                rays: o.rays,
                prune: Some(o.stats),
                gradients: gradients.then_some(o.gradients),
                tape_lengths: Some(o.tape_lens),
            })
        }
        None => Ok(plain(march::trace_with(tape, n, ray, &[], &s, done)?)),
        Some(tile) => {
            let tiles = cone_pass(tape, frame, &s, tile)?;
            let (starts, extra) = cone::pixel_starts(frame, &tiles, tile);
            let mut out = march::trace_with(tape, n, ray, &starts, &s, done)?;
            for (r, e) in out.iter_mut().zip(extra) {
                r.evals += e;
            }
            Ok(plain(out))
        }
    }
}

/// Fixed steps per ray of [`reference_image`].
pub const REFERENCE_STEPS: u32 = 4096;

/// A brute-force reference for a camera image: a dense march of
/// [`REFERENCE_STEPS`] fixed steps over each ray's range (clipped to the
/// shape's bounds), every crossing refined by bisection. It makes no use of
/// any Lipschitz bound, so it is right wherever the surface is thicker than
/// its step; `bench` and `compare` measure hit masks against it.
pub fn reference_image(
    tape: &Tape,
    frame: &CameraFrame,
    settings: &Settings,
) -> Result<Vec<RayResult>, TraceError> {
    let s = Settings {
        method: Method::MarchBisect,
        max_steps: REFERENCE_STEPS,
        march_step: 0.0,
        refine: None,
        prune: Vec::new(),
        ..settings.clone()
    };
    trace_image(tape, frame, &s, None)
}

/// The fraction of rays whose hit or no-hit agrees between `a` and `b`.
#[must_use]
pub fn hit_agreement(a: &[RayResult], b: &[RayResult]) -> f64 {
    let hits = |r: &[RayResult]| {
        r.iter()
            .map(|r| r.outcome == Outcome::Hit)
            .collect::<Vec<_>>()
    };
    mask_agreement(&hits(a), &hits(b))
}

/// The fraction of places where two hit masks agree.
#[must_use]
pub fn mask_agreement(a: &[bool], b: &[bool]) -> f64 {
    let same = a.iter().zip(b).filter(|(x, y)| x == y).count();
    same as f64 / a.len().max(1) as f64
}
