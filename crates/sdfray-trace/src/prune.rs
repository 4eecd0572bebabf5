//! Spatial pruning in front of every tracer, for camera images: a hierarchy
//! of screen tiles (MPR, Keeter 2020, over a perspective frustum instead of
//! a voxel grid), each bounding the field over its frustum with interval
//! arithmetic.
//!
//! At each level a tile (coarsest first; 64, 16 and 8 pixels by default)
//! does three things with the tape its parent handed it:
//!
//! 1. It evaluates the tape over the box around its frustum, from the depth
//!    its parent proved empty up to the far end of the shape's bounds,
//!    recording which side each choice site takes. A range above 0 proves
//!    every ray of the tile a miss; otherwise the tape is simplified with
//!    those choices ([`Tape::simplify`]): its values in the box are the full
//!    tape's, bit for bit. (The finest tiles below a parent skip this step
//!    and take the parent's tape.)
//! 2. It marches its frustum front to back in depth slabs about as deep as
//!    the tile is wide there, with the simplified tape: slabs whose range is
//!    above 0 are empty, and the first slab that is not is where its
//!    children (or its pixels) start. Through empty space the march
//!    gallops ([`Gallop`]: runs of 2, 4, … slabs bounded at once).
//! 3. It hands both to its children; the finest tiles trace their pixel
//!    rays from that start in depth chunks, each bounded (and skipped when
//!    proved empty, galloping likewise) and simplified over its own box.
//!
//! Boxes are grown by a margin that covers the rounding of ray points, so a
//! ray's samples always lie in the box its tape was simplified over. Depth
//! is measured along the camera's forward axis: the pixel ray with unit
//! direction `d` reaches depth `z` at `t = z / (d·forward)`.

use crate::march::{clip, run_packet, trace_bounds, Ctx, Params, Ray};
use crate::{CameraFrame, RayResult, Settings, TraceError, Watch};
use glam::Vec3;
use rayon::prelude::*;
use sdfray_eval::{GradientBatchEvaluator, Interval, IntervalEvaluator};
use sdfray_shape::Aabb;
use sdfray_tape::{Choice, Tape};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// Tile sizes of the pruning hierarchy, coarsest first.
pub const DEFAULT_TILES: [u32; 3] = [64, 16, 8];

/// Largest tile accepted.
pub const MAX_TILE: u32 = 1024;

/// Deepest hierarchy accepted.
pub const MAX_LEVELS: usize = 8;

/// Slabs per tile column at most (a floor on the slab depth).
const MAX_SLABS: f32 = 256.0;

/// Slabs per depth chunk of the finest tiles' tracing.
const CHUNK_SLABS: usize = 4;

/// Deepest slab (or chunk) a march through empty space grows to, in slabs
/// (chunks) of the tile's own depth.
const MAX_GALLOP: u32 = 64;

/// Simplified tapes a worker keeps for reuse at most (then it starts afresh).
const CACHE_TAPES: usize = 512;

/// A simplified tape kept for reuse: `tape` is `parent` simplified with
/// `choices` (and no soft-object set, so nothing else went into it).
/// Holding `parent` keeps its address, the cache key, from being reused.
struct Simplified {
    parent: Tape,
    choices: Box<[Choice]>,
    tape: Tape,
}

/// What pruning did over one image.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PruneStats {
    /// Tiles examined at each level, coarsest first.
    pub tiles: Vec<u64>,
    /// Of those, the tiles proved empty (all their rays miss).
    pub tiles_empty: Vec<u64>,
    /// Depth slabs bounded, and those proved empty.
    pub slabs: u64,
    pub slabs_empty: u64,
    /// Interval evaluations of a tape over a box (tiles, slabs and the
    /// finest tiles' last simplification).
    pub interval_evals: u64,
    /// Interval gradients of a chunk's tape over its box (segment tracing's
    /// bound for the chunk's rays; each is three directional walks).
    pub gradient_evals: u64,
    /// Depth chunks the finest tiles bounded, and those proved empty.
    pub chunks: u64,
    pub chunks_empty: u64,
    /// Chunks that traced rays, and the lengths of their tapes.
    pub traced_tiles: u64,
    pub tape_len_sum: u64,
    pub tape_len_min: u32,
    pub tape_len_max: u32,
    /// Length of the full tape.
    pub full_len: u32,
}

impl PruneStats {
    fn new(levels: usize, full_len: usize) -> PruneStats {
        PruneStats {
            tiles: vec![0; levels],
            tiles_empty: vec![0; levels],
            tape_len_min: u32::MAX,
            full_len: full_len as u32,
            ..PruneStats::default()
        }
    }

    fn merge(&mut self, o: &PruneStats) {
        for (a, b) in self.tiles.iter_mut().zip(&o.tiles) {
            *a += b;
        }
        for (a, b) in self.tiles_empty.iter_mut().zip(&o.tiles_empty) {
            *a += b;
        }
        self.slabs += o.slabs;
        self.slabs_empty += o.slabs_empty;
        self.interval_evals += o.interval_evals;
        self.gradient_evals += o.gradient_evals;
        self.chunks += o.chunks;
        self.chunks_empty += o.chunks_empty;
        self.traced_tiles += o.traced_tiles;
        self.tape_len_sum += o.tape_len_sum;
        self.tape_len_min = self.tape_len_min.min(o.tape_len_min);
        self.tape_len_max = self.tape_len_max.max(o.tape_len_max);
    }

    /// Mean instructions per traced finest tile (0 when none traced).
    #[must_use]
    pub fn mean_tape_len(&self) -> f64 {
        self.tape_len_sum as f64 / self.traced_tiles.max(1) as f64
    }

    /// The fraction of slabs proved empty.
    #[must_use]
    pub fn empty_slab_fraction(&self) -> f64 {
        self.slabs_empty as f64 / self.slabs.max(1) as f64
    }

    /// The fraction of tiles (all levels) proved empty.
    #[must_use]
    pub fn empty_tile_fraction(&self) -> f64 {
        let all: u64 = self.tiles.iter().sum();
        let empty: u64 = self.tiles_empty.iter().sum();
        empty as f64 / all.max(1) as f64
    }
}

/// Checks a hierarchy of tile sizes: 1 to [`MAX_LEVELS`] sizes in
/// `1..=`[`MAX_TILE`], strictly decreasing.
pub fn validate_tiles(tiles: &[u32]) -> Result<(), TraceError> {
    let bad = |what: String| Err(TraceError::InvalidParameter(what));
    if tiles.is_empty() || tiles.len() > MAX_LEVELS {
        return bad(format!(
            "prune tiles: 1 to {MAX_LEVELS} sizes are needed (got {})",
            tiles.len()
        ));
    }
    if let Some(t) = tiles.iter().find(|&&t| t == 0 || t > MAX_TILE) {
        return bad(format!("prune tiles: {t} is not in 1..={MAX_TILE} pixels"));
    }
    if tiles.windows(2).any(|w| w[1] >= w[0]) {
        return bad(format!(
            "prune tiles must shrink from level to level (got {tiles:?})"
        ));
    }
    Ok(())
}

/// A rectangle of pixels `[x0, x1) × [y0, y1)`.
#[derive(Debug, Clone, Copy)]
struct Rect {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

/// What every tile of one image shares.
struct Job<'a> {
    frame: &'a CameraFrame,
    settings: &'a Settings,
    params: Params,
    bounds: Aabb,
    tiles: &'a [u32],
    /// Depth range of the shape's bounds in front of the camera.
    z0: f32,
    z1: f32,
    /// Margin every box is grown by, beyond the relative rounding margin.
    margin: f32,
    /// Trace the pixels (else only record where they would start).
    trace: bool,
    /// Record the exact gradient at each hit, with the tape of its chunk.
    gradients: bool,
}

/// One thread's evaluators and scratch.
struct Worker {
    ctx: Ctx,
    interval: IntervalEvaluator,
    choices: Vec<Choice>,
    rays: Vec<Ray>,
    slots: Vec<usize>,
    /// Far end of each ray's whole range.
    ends: Vec<f32>,
    /// The rays of one depth chunk, and their places in `rays`.
    batch: Vec<Ray>,
    batch_of: Vec<usize>,
    stats: PruneStats,
    /// Start distances of the pixels of the top tile (`+inf`: proved to
    /// miss); empty when tracing, which does not report them.
    starts: Vec<f32>,
    /// Whether any pixel of the top tile got a ray (else its buffers hold
    /// the defaults the image starts with).
    touched: bool,
    /// The results of the pixels of the top tile.
    part: Vec<RayResult>,
    /// The top tile being done: `out` and `starts` are row-major over it.
    top: Rect,
    /// Gradients at the hits of the top tile (when asked for).
    grads: Vec<Vec3>,
    /// Tape length each ray of the top tile last ran with.
    lens: Vec<u32>,
    gradient: GradientBatchEvaluator,
    points: Vec<Vec3>,
    hit_slots: Vec<usize>,
    values: Vec<f32>,
    found: Vec<Vec3>,
    /// Simplified tapes by parent and choices, keyed by a hash of both:
    /// neighbouring tiles and chunks often decide the same sites, and a tape
    /// found here is the very one made before, so evaluators already set to
    /// it need no retargeting.
    cache: HashMap<u64, Vec<Simplified>>,
    cached: usize,
}

impl Job<'_> {
    /// The box around the frustum of `r` between depths `za` and `zb`.
    fn frustum(&self, r: Rect, za: f32, zb: f32) -> Aabb {
        let f = self.frame;
        let (sx0, sy1) = f.plane_at(r.x0 as f32, r.y0 as f32);
        let (sx1, sy0) = f.plane_at(r.x1 as f32, r.y1 as f32);
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for z in [za, zb] {
            for (sx, sy) in [(sx0, sy0), (sx1, sy0), (sx0, sy1), (sx1, sy1)] {
                let p = f.point_at_depth(sx, sy, z);
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        // Ray points are rounded: a relative margin of many ulps, and the
        // absolute one (the tracers' tolerance and the bounds' own margin).
        let scale = lo.abs().max(hi.abs()).max_element();
        let m = self.margin + 1e-5 * scale;
        Aabb::new(lo - Vec3::splat(m), hi + Vec3::splat(m))
    }

    /// Depth of a slab of a tile `size` pixels wide that starts at depth `z`.
    fn slab_depth(&self, size: u32, z: f32) -> f32 {
        (size as f32 * self.frame.pixel_footprint(z)).max((self.z1 - self.z0) / MAX_SLABS)
    }
}

fn proves_empty(i: Interval) -> bool {
    !i.nan && i.lo > 0.0
}

/// How many slabs (or chunks) a march through a column bounds at once: one
/// at first, twice as many after each two runs in a row proved empty (up to
/// [`MAX_GALLOP`]), and half as many after a run of several that is not
/// proved empty, which is then bounded again; after such a failure the runs
/// no longer grow (the surface is near). Empty space so costs a few bounds
/// however deep it is, at the price of a bound or two more than a slab at a
/// time where the surface is within a few slabs.
#[derive(Debug, Clone, Copy)]
struct Gallop {
    span: u32,
    empties: u32,
    grow: bool,
}

impl Gallop {
    fn new() -> Gallop {
        Gallop {
            span: 1,
            empties: 0,
            grow: true,
        }
    }

    /// The run just bounded was proved empty.
    fn empty(&mut self) {
        self.empties += 1;
        if self.grow && self.empties >= 2 {
            self.span = (2 * self.span).min(MAX_GALLOP);
            self.empties = 0;
        }
    }

    /// The run just bounded was not proved empty: whether it is halved and
    /// to be bounded again (else it was a single slab or chunk).
    fn shrink(&mut self) -> bool {
        if self.span == 1 {
            return false;
        }
        self.span /= 2;
        self.empties = 0;
        self.grow = false;
        true
    }
}

impl Worker {
    /// The gradients at the hits of the rays just traced with `tape` (their
    /// points lie in the box it holds in, so they are the full tape's).
    fn hit_gradients(&mut self, tape: &Tape) {
        self.points.clear();
        self.hit_slots.clear();
        for (ray, &i) in self.batch.iter().zip(&self.batch_of) {
            let k = self.slots[i];
            if ray.result.outcome == crate::Outcome::Hit && ray.result.t.is_finite() {
                self.points.push(ray.origin + ray.dir * ray.result.t);
                self.hit_slots.push(k);
            }
        }
        if self.points.is_empty() {
            return;
        }
        let n = self.points.len();
        self.values.resize(n, 0.0);
        self.found.resize(n, Vec3::ZERO);
        self.gradient.set_tape(tape);
        self.gradient
            .eval(&self.points, &mut self.values, &mut self.found);
        for (&k, &g) in self.hit_slots.iter().zip(&self.found) {
            self.grads[k] = g;
        }
    }

    fn bound(&mut self, tape: &Tape, b: &Aabb) -> Interval {
        self.stats.interval_evals += 1;
        self.interval.eval_box_choices(tape, b, &mut self.choices)
    }

    /// [`bound`](Self::bound) without the choices (for tests of the range only).
    fn range(&mut self, tape: &Tape, b: &Aabb) -> Interval {
        self.stats.interval_evals += 1;
        self.interval.eval_box_range(tape, b)
    }

    /// `parent` simplified with the choices (and soft-object regions) of the
    /// last [`bound`](Self::bound) over it: from the cache when the same
    /// parent and choices were seen before.
    fn simplified(&mut self, parent: &Tape) -> Tape {
        let regions = self.interval.blob_regions();
        if !regions.is_empty() {
            return parent.simplify_in(&self.choices, regions);
        }
        if self.choices.iter().all(|&c| c == Choice::Both) {
            return parent.clone();
        }
        let mut key = parent.instrs().as_ptr() as u64;
        for &c in &self.choices {
            key = (key.rotate_left(5) ^ c as u64).wrapping_mul(0x517c_c1b7_2722_0a95);
        }
        let choices = &self.choices[..];
        if let Some(e) = self.cache.get(&key).and_then(|v| {
            v.iter()
                .find(|e| e.parent.is(parent) && *e.choices == *choices)
        }) {
            return e.tape.clone();
        }
        let tape = parent.simplify(choices);
        if self.cached >= CACHE_TAPES {
            self.cache.clear();
            self.cached = 0;
        }
        self.cache.entry(key).or_default().push(Simplified {
            parent: parent.clone(),
            choices: choices.into(),
            tape: tape.clone(),
        });
        self.cached += 1;
        tape
    }

    /// The depth of the first slab of `r`'s frustum from `z` on that is not
    /// proved empty, or `None` when all are. The march gallops ([`Gallop`]);
    /// the start found is that of a slab of the tile's own depth.
    fn first_slab(
        &mut self,
        job: &Job,
        tape: &Tape,
        r: Rect,
        size: u32,
        mut z: f32,
    ) -> Option<f32> {
        let mut run = Gallop::new();
        while z < job.z1 {
            let zb = (z + run.span as f32 * job.slab_depth(size, z)).min(job.z1);
            let b = job.frustum(r, z, zb);
            self.stats.slabs += 1;
            if proves_empty(self.range(tape, &b)) {
                self.stats.slabs_empty += 1;
                z = zb;
                run.empty();
            } else if !run.shrink() {
                return Some(z);
            }
        }
        None
    }

    /// Prunes tile `r` of `level` with its parent's `tape`, from depth `z`
    /// on, and traces its pixels into `out` (row-major over the top tile).
    fn descend(
        &mut self,
        job: &Job,
        level: usize,
        r: Rect,
        tape: &Tape,
        z: f32,
        out: &mut [RayResult],
    ) {
        self.stats.tiles[level] += 1;
        // The finest tiles below a parent take its tape as it is: their
        // column is barely narrower than the parent's, so simplifying over it
        // gains little (their chunks simplify over the boxes that matter),
        // and bounding it whole seldom proves it empty where the parent's
        // did not; their slab march ([`Worker::first_slab`]) proves that too.
        let column = if level > 0 && level + 1 == job.tiles.len() {
            tape.clone()
        } else {
            let b = job.frustum(r, z, job.z1);
            if proves_empty(self.bound(tape, &b)) {
                self.stats.tiles_empty[level] += 1;
                return;
            }
            self.simplified(tape)
        };
        let size = job.tiles[level];
        let Some(start) = self.first_slab(job, &column, r, size, z) else {
            self.stats.tiles_empty[level] += 1;
            return;
        };
        if level + 1 < job.tiles.len() {
            let child = job.tiles[level + 1];
            for y in (r.y0..r.y1).step_by(child as usize) {
                for x in (r.x0..r.x1).step_by(child as usize) {
                    let c = Rect {
                        x0: x,
                        y0: y,
                        x1: (x + child).min(r.x1),
                        y1: (y + child).min(r.y1),
                    };
                    self.descend(job, level + 1, c, &column, start, out);
                }
            }
            return;
        }
        self.trace(job, r, &column, start, out);
    }

    /// Traces the pixels of `r` (with `column`, valid from depth `start`
    /// on, where they start: the frustum before it is proved empty, or lies
    /// outside the shape's bounds), chunk by chunk in depth: each chunk of
    /// [`CHUNK_SLABS`] slabs is bounded again, skipped when proved empty,
    /// and otherwise traced with the tape simplified over it. A ray that
    /// leaves a chunk by its far end (every tracer samples or certifies up to
    /// its range's end) goes on in the next chunk from that end, keeping its
    /// counts and its share of the step cap. `march-bisect` takes the rest of
    /// the frustum as one chunk, since its fixed step follows from its range.
    fn trace(&mut self, job: &Job, r: Rect, column: &Tape, start: f32, out: &mut [RayResult]) {
        let top = self.top;
        let (f, s) = (job.frame, job.settings);
        self.rays.clear();
        self.slots.clear();
        self.ends.clear();
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                let (o, d) = f.pixel_ray(x, y);
                let t0 = (start / d.dot(f.forward)).max(s.t_min);
                if let Some((a, b)) = clip(&job.bounds, o, d, t0, s.t_max) {
                    let w = (top.x1 - top.x0) as usize;
                    let k = (y - top.y0) as usize * w + (x - top.x0) as usize;
                    if !self.touched {
                        self.touched = true;
                        out.fill(RayResult::MISS);
                        self.starts.fill(f32::INFINITY);
                        self.grads.fill(Vec3::ZERO);
                        self.lens.fill(0);
                    }
                    if let Some(start) = self.starts.get_mut(k) {
                        *start = a;
                    }
                    self.rays.push(Ray::new(o, d, a, b));
                    self.slots.push(k);
                    self.ends.push(b);
                }
            }
        }
        if self.rays.is_empty() || !job.trace {
            return;
        }
        let size = *job.tiles.last().expect("at least one level");
        // Without choice sites there is nothing to simplify per chunk, but
        // segment tracing still takes each chunk's tighter gradient bound.
        let whole = s.method == crate::Method::MarchBisect
            || (column.choice_count() == 0
                && column.blobs().is_empty()
                && s.method != crate::Method::Segment);
        let mut z = start;
        // Chunks gallop through empty space as slabs do ([`Gallop`]): a run
        // of several chunks is bounded by its range only; a single chunk
        // records its choices, and is traced when not proved empty.
        let mut run = Gallop::new();
        while !self.rays.is_empty() {
            let zb = if whole {
                job.z1
            } else {
                let mut zb = z;
                for _ in 0..CHUNK_SLABS * run.span as usize {
                    zb = (zb + job.slab_depth(size, zb)).min(job.z1);
                }
                zb
            };
            let last = zb >= job.z1;
            let b = job.frustum(r, z, zb);
            let iv = if run.span > 1 {
                self.range(column, &b)
            } else {
                self.bound(column, &b)
            };
            self.stats.chunks += 1;
            if !proves_empty(iv) && run.shrink() {
                continue;
            }
            let st = &mut self.stats;
            if proves_empty(iv) {
                st.chunks_empty += 1;
                run.empty();
                if last {
                    for (ray, &k) in self.rays.iter().zip(&self.slots) {
                        out[k] = ray.result;
                    }
                    break;
                }
                z = zb;
                for ray in &mut self.rays {
                    let t = zb / ray.dir.dot(f.forward);
                    ray.t_min = ray.t_min.max(t);
                }
                continue;
            }
            let tape = self.simplified(column);
            let st = &mut self.stats;
            st.traced_tiles += 1;
            st.tape_len_sum += tape.len() as u64;
            st.tape_len_min = st.tape_len_min.min(tape.len() as u32);
            st.tape_len_max = st.tape_len_max.max(tape.len() as u32);
            // The rays with part of their range in this chunk, counts carried on.
            self.batch.clear();
            self.batch_of.clear();
            let mut k = 0;
            while k < self.rays.len() {
                let old = self.rays[k];
                if !(old.t_min < self.ends[k]) {
                    // Nothing of the ray is left: it missed.
                    out[self.slots[k]] = old.result;
                    self.rays.swap_remove(k);
                    self.slots.swap_remove(k);
                    self.ends.swap_remove(k);
                    continue;
                }
                let end = if last {
                    self.ends[k]
                } else {
                    (zb / old.dir.dot(f.forward)).min(self.ends[k])
                };
                if old.t_min < end {
                    let mut ray = Ray::new(old.origin, old.dir, old.t_min, end);
                    ray.result = old.result;
                    self.batch.push(ray);
                    self.batch_of.push(k);
                }
                // Else its range starts in a later chunk.
                k += 1;
            }
            if self.rays.is_empty() {
                break;
            }
            if !self.batch.is_empty() {
                if !self.ctx.tape.is(&tape) {
                    self.ctx.set_tape(&tape);
                }
                // Segment tracing bounds its steps with the chunk's gradient
                // where that is finite: one bound for all of the chunk's rays.
                // Not through soft-object sets, whose segment bounds use the
                // segment's own distances (Galin et al.) and are far tighter.
                if s.method == crate::Method::Segment && tape.blobs().is_empty() {
                    self.stats.gradient_evals += 1;
                    let g = self.interval.eval_box_gradient(&tape, &b);
                    if g.iter().all(|g| !g.nan && g.magnitude().is_finite()) {
                        self.ctx.region_gradient = Some(g);
                    }
                }
                run_packet(&job.params, &mut self.ctx, &mut self.batch, s.packet);
                self.ctx.region_gradient = None;
                if job.gradients {
                    self.hit_gradients(&tape);
                }
                for &k in &self.batch_of {
                    self.lens[self.slots[k]] = tape.len() as u32;
                }
                // Back to the rays, latest first so that removals keep the
                // indices still to come.
                for (ray, &k) in self.batch.iter().zip(&self.batch_of).rev() {
                    let through =
                        ray.result.outcome == crate::Outcome::Miss && ray.t_max < self.ends[k];
                    if through && !last {
                        // Left this chunk by its far end: on to the next one.
                        self.rays[k] = *ray;
                        self.rays[k].t_min = ray.t_max;
                        continue;
                    }
                    out[self.slots[k]] = ray.result;
                    self.rays.swap_remove(k);
                    self.slots.swap_remove(k);
                    self.ends.swap_remove(k);
                }
            }
            z = zb;
        }
    }
}

/// What [`run`] makes of one image (row-major per pixel).
pub(crate) struct Output {
    pub rays: Vec<RayResult>,
    /// Where each ray started (`+inf`: proved a miss); empty when traced.
    pub starts: Vec<f32>,
    /// The exact gradient at each hit (zero elsewhere); empty unless asked for.
    pub gradients: Vec<Vec3>,
    /// Instructions of the tape each ray ended with (0: no tape ran: pruning
    /// proved the ray a miss); empty unless traced.
    pub tape_lens: Vec<u32>,
    pub stats: PruneStats,
}

/// Traces a camera image through the tile hierarchy `tiles` (coarsest
/// first), with `settings` valid and their pixel ε resolved; with
/// `gradients`, also the gradient at each hit, evaluated with the tape of
/// its tile. `done` is told the pixels of each top tile as it ends.
pub(crate) fn trace_image_pruned(
    tape: &Tape,
    frame: &CameraFrame,
    settings: &Settings,
    tiles: &[u32],
    gradients: bool,
    done: &dyn Watch,
) -> Result<Output, TraceError> {
    run(tape, frame, settings, tiles, (true, gradients), done)
}

/// Where pruning through the hierarchy `tiles` starts each pixel ray of a
/// camera image (row-major; `+inf` where it proved the ray a miss): every
/// point of the ray before its start is proved outside the shape (or lies
/// outside the shape's bounds). `settings` must be valid.
pub fn prune_starts(
    tape: &Tape,
    frame: &CameraFrame,
    settings: &Settings,
    tiles: &[u32],
) -> Result<Vec<f32>, TraceError> {
    settings.validate()?;
    Ok(run(tape, frame, settings, tiles, (false, false), &|_| {})?.starts)
}

/// The depth range of `bounds` in front of the camera, up to `t_max`.
fn depth_range(bounds: &Aabb, frame: &CameraFrame, t_max: f32) -> (f32, f32) {
    if !bounds.is_finite() {
        return (0.0, t_max);
    }
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for k in 0..8 {
        let pick = |bit: usize, axis: usize| {
            if k & bit == 0 {
                bounds.min[axis]
            } else {
                bounds.max[axis]
            }
        };
        let c = Vec3::new(pick(1, 0), pick(2, 1), pick(4, 2));
        let depth = (c - frame.position).dot(frame.forward);
        lo = lo.min(depth);
        hi = hi.max(depth);
    }
    (lo.max(0.0), hi.min(t_max))
}

fn run(
    tape: &Tape,
    frame: &CameraFrame,
    settings: &Settings,
    tiles: &[u32],
    (trace, gradients): (bool, bool),
    done: &dyn Watch,
) -> Result<Output, TraceError> {
    validate_tiles(tiles)?;
    let (w, h) = (frame.width, frame.height);
    let bounds = trace_bounds(tape, settings);
    let (z0, z1) = depth_range(&bounds, frame, settings.t_max);
    let n = w as usize * h as usize;
    let gradients = trace && gradients;
    let mut o = Output {
        // Filled by all threads: its pages are mapped in as they are written.
        rays: (0..if trace { n } else { 0 })
            .into_par_iter()
            .map(|_| RayResult::MISS)
            .collect(),
        starts: vec![f32::INFINITY; if trace { 0 } else { n }],
        gradients: vec![Vec3::ZERO; if gradients { n } else { 0 }],
        tape_lens: vec![0; if trace { n } else { 0 }],
        stats: PruneStats::new(tiles.len(), tape.len()),
    };
    if !(z1 > z0) {
        done.done(n as u64);
        o.stats.tape_len_min = 0;
        return Ok(o);
    }
    let job = Job {
        frame,
        settings,
        params: Params::new(tape, settings),
        bounds,
        tiles,
        z0,
        z1,
        margin: 10.0 * settings.eps,
        trace,
        gradients,
    };
    let top = tiles[0];
    let tops: Vec<Rect> = (0..h.div_ceil(top))
        .flat_map(|ty| {
            (0..w.div_ceil(top)).map(move |tx| Rect {
                x0: tx * top,
                y0: ty * top,
                x1: ((tx + 1) * top).min(w),
                y1: ((ty + 1) * top).min(h),
            })
        })
        .collect();
    let skipped = AtomicBool::new(false);
    // Each worker keeps its top tile's buffers and copies them into the
    // image when the tile is done (not at all when no pixel got a ray: the
    // image starts with their defaults), so no image-sized memory beyond the
    // output is touched.
    let out = Mutex::new(&mut o);
    tops.par_iter().for_each_init(
        || Worker::new(tape, tiles.len()),
        |worker, &r| {
            if done.stop() {
                skipped.store(true, Ordering::Relaxed);
                return;
            }
            let pixels = (r.x1 - r.x0) as usize * (r.y1 - r.y0) as usize;
            // Sized for the tile here, filled with their defaults only when
            // a ray first touches the tile (most top tiles of a sparse image
            // are proved empty and never are).
            let n = |on: bool| if on { pixels } else { 0 };
            worker.part.resize(n(trace), RayResult::MISS);
            worker.starts.resize(n(!trace), f32::INFINITY);
            worker.grads.resize(n(gradients), Vec3::ZERO);
            worker.lens.resize(n(trace), 0);
            worker.stats = PruneStats::new(tiles.len(), tape.len());
            worker.top = r;
            worker.touched = false;
            let mut part = std::mem::take(&mut worker.part);
            worker.descend(&job, 0, r, tape, z0, &mut part);
            worker.part = part;
            let mut o = out.lock().unwrap_or_else(|e| e.into_inner());
            o.stats.merge(&worker.stats);
            if worker.touched {
                let tw = (r.x1 - r.x0) as usize;
                for y in r.y0..r.y1 {
                    let row = (y - r.y0) as usize * tw;
                    let at = y as usize * w as usize + r.x0 as usize;
                    if trace {
                        o.rays[at..at + tw].copy_from_slice(&worker.part[row..row + tw]);
                        o.tape_lens[at..at + tw].copy_from_slice(&worker.lens[row..row + tw]);
                    } else {
                        o.starts[at..at + tw].copy_from_slice(&worker.starts[row..row + tw]);
                    }
                    if gradients {
                        o.gradients[at..at + tw].copy_from_slice(&worker.grads[row..row + tw]);
                    }
                }
            }
            drop(o);
            done.done(pixels as u64);
        },
    );
    if skipped.into_inner() {
        return Err(TraceError::Cancelled);
    }
    if o.stats.traced_tiles == 0 {
        o.stats.tape_len_min = 0;
    }
    Ok(o)
}

impl Worker {
    fn new(tape: &Tape, levels: usize) -> Worker {
        Worker {
            ctx: Ctx::new(tape),
            interval: IntervalEvaluator::new(tape),
            choices: Vec::new(),
            rays: Vec::new(),
            slots: Vec::new(),
            ends: Vec::new(),
            batch: Vec::new(),
            batch_of: Vec::new(),
            stats: PruneStats::new(levels, tape.len()),
            starts: Vec::new(),
            touched: false,
            part: Vec::new(),
            top: Rect {
                x0: 0,
                y0: 0,
                x1: 0,
                y1: 0,
            },
            grads: Vec::new(),
            lens: Vec::new(),
            gradient: GradientBatchEvaluator::new(tape),
            points: Vec::new(),
            hit_slots: Vec::new(),
            values: Vec::new(),
            found: Vec::new(),
            cache: HashMap::new(),
            cached: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Marches slabs `0, 1, 2, …` as [`Worker::first_slab`] does, where the
    /// slabs before `surface` are empty and a run is proved empty exactly
    /// when it lies before it: the start found and the bounds it took.
    fn march(surface: u32, slabs: u32) -> (Option<u32>, u32) {
        let (mut z, mut run, mut bounds) = (0, Gallop::new(), 0);
        while z < slabs {
            let zb = (z + run.span).min(slabs);
            bounds += 1;
            if zb <= surface {
                z = zb;
                run.empty();
            } else if !run.shrink() {
                return (Some(z), bounds);
            }
        }
        (None, bounds)
    }

    #[test]
    fn galloping_finds_the_first_slab_not_proved_empty_in_few_bounds() {
        for slabs in [1, 7, 64, 1000] {
            for surface in 0..=slabs {
                let (start, bounds) = march(surface, slabs);
                // Never past the surface, never short of it: the same start
                // as a march one slab at a time.
                let want = (surface < slabs).then_some(surface);
                assert_eq!(start, want, "surface {surface} of {slabs}");
                // A slab at a time takes surface + 1 bounds; galloping at
                // most two more near the front, logarithmically many after
                // (two per doubling, up to two per halving, and one per
                // MAX_GALLOP slabs once the runs are that deep).
                let log = 32 - surface.max(1).leading_zeros();
                let gallop = 4 * log + 3 + surface / MAX_GALLOP;
                assert!(
                    bounds <= (surface + 3).min(gallop),
                    "surface {surface} of {slabs}: {bounds} bounds"
                );
            }
        }
    }
}
