//! The structure-of-arrays packet of `sphere` and `sphere-planar`.
//!
//! A packet of rays is held as lanes: one array per quantity (origin,
//! direction, `t`, sign, the last accepted sample, counts, state). Each round
//! forms the sample points of every lane in one pass, evaluates them in one
//! batch call, and updates every lane in one branch-free pass (it
//! vectorizes): the common step `t += F/L`, a hit by the value test, a miss
//! at the far end. Lanes that end stay in place (their samples are wasted
//! work for the evaluator, which costs less than moving them) until half of
//! the packet has ended; then the packet is compacted and refilled.
//!
//! Every other case (a NaN, a sign change that starts a crossing's
//! refinement, the step cap, a refiner after a hit, `sphere-planar`'s secant
//! correction at a hit) is
//! handed to the per-ray state machine of `march.rs` with the lane's state
//! written back, and the ray finishes there: the same arithmetic in the
//! same order, so depths, counts and outcomes are the state machine's bit
//! for bit (`march.rs`'s tests compare the two on every scene of the suite).

use crate::march::{self, Ctx, Params, Ray};
use crate::{Method, Outcome};

/// Lane states.
const LIVE: u32 = 0;
const HIT: u32 = 1;
const MISS: u32 = 2;
/// Handed to the state machine: the ray's [`Ray`] holds its state.
const SCALAR: u32 = 3;
/// Needs the state machine for its current sample (set by the update pass).
const SLOW: u32 = 4;

/// The lanes of one packet, kept per thread between packets (no allocation
/// once grown to the packet's width).
#[derive(Default)]
pub(crate) struct Lanes {
    ox: Vec<f32>,
    oy: Vec<f32>,
    oz: Vec<f32>,
    dx: Vec<f32>,
    dy: Vec<f32>,
    dz: Vec<f32>,
    t: Vec<f32>,
    t_max: Vec<f32>,
    /// 0 before the first sample, else ±1.
    sign: Vec<f32>,
    /// 1.0 while the ray has not accepted a sample (`Ray::first`), else 0.
    first: Vec<f32>,
    t_acc: Vec<f32>,
    r_acc: Vec<f32>,
    d_prev: Vec<f32>,
    iterations: Vec<u32>,
    evals: Vec<u32>,
    /// As wide as the other lanes, so that the update pass vectorizes.
    state: Vec<u32>,
    /// The ray of each lane.
    ray: Vec<u32>,
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    values: Vec<f32>,
    /// Rays refining a crossing, finished by the state machine after the lanes.
    scalar: Vec<u32>,
    /// Lanes in use (the arrays are as long as the widest packet yet).
    n: usize,
}

impl Lanes {
    /// Room for `width` lanes in every array (no lane live).
    fn reserve(&mut self, width: usize) {
        macro_rules! sized {
            ($($f:ident: $x:expr),*) => { $( if self.$f.len() < width { self.$f.resize(width, $x); } )* };
        }
        sized!(ox: 0.0, oy: 0.0, oz: 0.0, dx: 0.0, dy: 0.0, dz: 0.0, t: 0.0, t_max: 0.0);
        sized!(sign: 0.0, first: 0.0, t_acc: 0.0, r_acc: 0.0, d_prev: 0.0);
        sized!(iterations: 0, evals: 0, state: SCALAR, ray: 0);
        sized!(xs: 0.0, ys: 0.0, zs: 0.0, values: 0.0);
        self.n = 0;
    }

    /// Sets lane `k` to ray `i`, live.
    #[inline]
    fn load(&mut self, k: usize, i: u32, r: &Ray) {
        self.ox[k] = r.origin.x;
        self.oy[k] = r.origin.y;
        self.oz[k] = r.origin.z;
        self.dx[k] = r.dir.x;
        self.dy[k] = r.dir.y;
        self.dz[k] = r.dir.z;
        self.t[k] = r.t;
        self.t_max[k] = r.t_max;
        self.sign[k] = r.sign;
        self.first[k] = if r.first { 1.0 } else { 0.0 };
        self.t_acc[k] = r.t_acc;
        self.r_acc[k] = r.r_acc;
        self.d_prev[k] = r.d_prev;
        self.iterations[k] = r.result.iterations;
        self.evals[k] = r.result.evals;
        self.state[k] = LIVE;
        self.ray[k] = i;
    }

    /// Writes lane `k`'s state back to its ray (`rays[self.ray[k]]`).
    #[inline]
    fn write_back(&self, k: usize, r: &mut Ray) {
        r.t = self.t[k];
        r.sign = self.sign[k];
        r.first = self.first[k] != 0.0;
        r.t_acc = self.t_acc[k];
        r.r_acc = self.r_acc[k];
        r.d_prev = self.d_prev[k];
        r.result.iterations = self.iterations[k];
        r.result.evals = self.evals[k];
        match self.state[k] {
            HIT => {
                r.result.outcome = Outcome::Hit;
                r.result.t = self.t[k];
            }
            MISS => {
                r.result.outcome = Outcome::Miss;
                r.result.t = f32::INFINITY;
            }
            _ => {}
        }
    }

    /// Moves lane `from` to lane `to` (`to < from`).
    #[inline]
    fn move_lane(&mut self, from: usize, to: usize) {
        macro_rules! mv {
            ($($f:ident),*) => { $( self.$f[to] = self.$f[from]; )* };
        }
        mv!(ox, oy, oz, dx, dy, dz, t, t_max, sign, first, t_acc, r_acc, d_prev);
        mv!(iterations, evals, state, ray);
    }
}

/// Whether [`run`] takes rays of method `p`.
pub(crate) fn applies(p: &Params) -> bool {
    matches!(p.method, Method::Sphere | Method::SpherePlanar)
}

/// Advances every ray of `rays` to its end, `width` lanes at a time, for
/// `sphere` and `sphere-planar` ([`applies`]).
pub(crate) fn run(p: &Params, ctx: &mut Ctx, rays: &mut [Ray], width: usize) {
    let width = width.max(1);
    let mut l = std::mem::take(&mut ctx.lanes);
    l.reserve(width);
    l.scalar.clear();
    let mut next = 0usize;
    // Hits go to the state machine when it does more than record them.
    let plain_hits = p.method == Method::Sphere && p.refine.is_none();
    let avx2 = ctx.batch.backend().has_avx2();
    loop {
        // Refill up to the width (rays already refining a crossing go
        // straight to the state machine).
        while l.n < width && next < rays.len() {
            let r = &rays[next];
            if r.bracket_hi.is_nan() {
                l.load(l.n, next as u32, r);
                l.n += 1;
            } else {
                l.scalar.push(next as u32);
            }
            next += 1;
        }
        let n = l.n;
        if n == 0 {
            break;
        }
        // The sample points: `origin + dir·t`, as `Ray::at`.
        lane_pass(avx2, || {
            points(&l.ox[..n], &l.dx[..n], &l.t[..n], &mut l.xs[..n]);
            points(&l.oy[..n], &l.dy[..n], &l.t[..n], &mut l.ys[..n]);
            points(&l.oz[..n], &l.dz[..n], &l.t[..n], &mut l.zs[..n]);
        });
        ctx.batch
            .eval(&l.xs[..n], &l.ys[..n], &l.zs[..n], &mut l.values[..n]);
        let (live, slow) = lane_pass(avx2, || update(p, &mut l, plain_hits));
        if slow > 0 {
            for k in 0..n {
                if l.state[k] != SLOW {
                    continue;
                }
                let i = l.ray[k] as usize;
                let ray = &mut rays[i];
                l.state[k] = LIVE;
                l.write_back(k, ray);
                let done = march::take_sample(p, ctx, ray, l.values[k]);
                l.state[k] = SCALAR;
                if !done {
                    l.scalar.push(i as u32);
                }
            }
        }
        // Compact once half of the packet has ended (or all of it).
        if 2 * live <= n {
            let mut keep = 0;
            for k in 0..n {
                match l.state[k] {
                    LIVE => {
                        if k != keep {
                            l.move_lane(k, keep);
                        }
                        keep += 1;
                    }
                    SCALAR => {}
                    _ => {
                        let i = l.ray[k] as usize;
                        l.write_back(k, &mut rays[i]);
                    }
                }
            }
            l.n = keep;
        }
    }
    // Rays refining a crossing (rare): the state machine's packet loop.
    let scalar = std::mem::take(&mut l.scalar);
    ctx.lanes = l;
    if !scalar.is_empty() {
        march::run_listed(p, ctx, rays, &scalar, width);
    }
    ctx.lanes.scalar = scalar;
}

/// Runs the lane pass `f` (inlined into it) built for AVX2 where the CPU
/// has it (`avx2`, the batch evaluator's choice), which is where LLVM finds
/// its lane loops worth vectorizing; the baseline build otherwise. The
/// arithmetic is the same (no fused multiply-adds are formed), so the bits
/// are too.
#[inline(always)]
fn lane_pass<T>(avx2: bool, f: impl FnOnce() -> T) -> T {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        #[target_feature(enable = "avx2")]
        unsafe fn with_avx2<T>(f: impl FnOnce() -> T) -> T {
            f()
        }
        // SAFETY: `avx2` is only true where the CPU reports AVX2.
        return unsafe { with_avx2(f) };
    }
    let _ = avx2;
    f()
}

/// All ones where `c`, else zero.
#[inline(always)]
fn mask(c: bool) -> u32 {
    0u32.wrapping_sub(u32::from(c))
}

/// `a` where `m` is all ones, `b` where it is zero.
#[inline(always)]
fn sel(m: u32, a: f32, b: f32) -> f32 {
    f32::from_bits((m & a.to_bits()) | (!m & b.to_bits()))
}

/// `out[k] = o[k] + d[k]·t[k]`.
#[inline(always)]
fn points(o: &[f32], d: &[f32], t: &[f32], out: &mut [f32]) {
    for (((x, &o), &d), &t) in out.iter_mut().zip(o).zip(d).zip(t) {
        *x = o + d * t;
    }
}

/// One branch-free pass over the lanes with their samples in `l.values`:
/// each live lane steps (`t += r`), hits (`r < ε`, when `plain_hits`),
/// misses (`t + r` reaches the far end) or is marked [`SLOW`] for the state
/// machine, unchanged. Returns the live and the slow lanes' counts.
///
/// Per live lane, as `march::intake`, `march::step`, `march::sphere` and
/// `march::go` do: the sign is fixed by the first sample, `r = sign·v/L`;
/// `r < 0` after the first accepted sample is a crossing, NaN invalid, and
/// the step cap is checked after the far end.
#[inline(always)]
fn update(p: &Params, l: &mut Lanes, plain_hits: bool) -> (usize, usize) {
    let n = l.n;
    let (inv_l, eps, eps_rel) = (p.inv_lipschitz, p.eps, p.eps_rel);
    // `iterations + 1 < max_steps` (`max_steps` ≥ 1).
    let cap = p.max_steps - 1;
    let values = &l.values[..n];
    let t = &mut l.t[..n];
    let t_max = &l.t_max[..n];
    let sign = &mut l.sign[..n];
    let first = &mut l.first[..n];
    let t_acc = &mut l.t_acc[..n];
    let r_acc = &mut l.r_acc[..n];
    let d_prev = &mut l.d_prev[..n];
    let iterations = &mut l.iterations[..n];
    let evals = &mut l.evals[..n];
    let state = &mut l.state[..n];
    let (mut live, mut slow) = (0u32, 0u32);
    for k in 0..n {
        let v = values[k];
        let s0 = sign[k];
        let s = if s0 == 0.0 {
            if v < 0.0 {
                -1.0
            } else {
                1.0
            }
        } else {
            s0
        };
        let r = v * s * inv_l;
        let tk = t[k];
        let next = tk + r;
        let st = state[k];
        let is_live = st == LIVE;
        let not_first = first[k] == 0.0;
        let eps_t = eps + eps_rel * tk;
        // NaN fails every comparison: neither a step, a hit nor a miss.
        let far = r >= eps_t;
        let beyond = next >= t_max[k];
        let miss = is_live & far & beyond;
        let step = is_live & far & !beyond & (iterations[k] < cap);
        let hit = is_live & plain_hits & (r < eps_t) & !(not_first & (r < 0.0));
        let took = step | miss | hit;
        let moved = step | miss;
        // Every lane is written, through bit masks rather than conditional
        // stores (masked stores are slow on some CPUs).
        let (m_took, m_moved, m_step) = (mask(took), mask(moved), mask(step));
        sign[k] = sel(m_took, s, s0);
        t_acc[k] = sel(m_moved, tk, t_acc[k]);
        r_acc[k] = sel(m_moved, r, r_acc[k]);
        d_prev[k] = sel(m_moved, r, d_prev[k]);
        first[k] = sel(m_moved, 0.0, first[k]);
        t[k] = sel(m_step, next, tk);
        iterations[k] += u32::from(took);
        evals[k] += u32::from(took);
        // The lane's next state: the one it had unless it was live.
        let ended = if hit { HIT } else { MISS };
        let ended = if took { ended } else { SLOW };
        let ended = if step { LIVE } else { ended };
        let m_live = mask(is_live);
        state[k] = (m_live & ended) | (!m_live & st);
        live += u32::from(step);
        slow += u32::from(is_live & !took);
    }
    (live as usize, slow as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::march::{clip, run_packet_states, trace_bounds};
    use crate::{Camera, Projection, Refiner, Settings};
    use glam::Vec3;
    use sdfray_tape::Tape;

    /// Every scene of the suite with its camera (perspective).
    fn suite() -> Vec<(String, Tape, Camera)> {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/suite");
        let mut out = Vec::new();
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                matches!(
                    p.extension().and_then(|e| e.to_str()),
                    Some("toml" | "json")
                )
            })
            .collect();
        files.sort();
        for f in files {
            let scene = sdfray_scene::load(&f).unwrap();
            let c = &scene.camera;
            let camera = Camera {
                position: c.position.into(),
                look_at: c.look_at.into(),
                up: c.up.map_or(Vec3::Y, Vec3::from),
                fov: c.fov,
                projection: Projection::Perspective,
            };
            out.push((
                f.file_name().unwrap().to_string_lossy().into_owned(),
                Tape::new(&scene.shape).unwrap(),
                camera,
            ));
        }
        assert!(out.len() >= 6, "the suite's scenes");
        out
    }

    /// The rays of a `size`² image of `camera`, clipped as `trace_with`
    /// clips them; `carried` gives some rays counts from an earlier range
    /// (as spatial pruning's chunks do).
    fn rays(tape: &Tape, camera: &Camera, s: &Settings, size: u32, carried: bool) -> Vec<Ray> {
        let frame = camera.frame(size, size).unwrap();
        let bounds = trace_bounds(tape, s);
        let mut out = Vec::new();
        for y in 0..size {
            for x in 0..size {
                let (o, d) = frame.pixel_ray(x, y);
                if let Some((t0, t1)) = clip(&bounds, o, d, s.t_min, s.t_max) {
                    let mut r = Ray::new(o, d, t0, t1);
                    if carried && (x + y) % 3 == 0 {
                        r.result.iterations = (x * 7 + y) % s.max_steps;
                        r.result.evals = r.result.iterations + 2;
                    }
                    out.push(r);
                }
            }
        }
        out
    }

    /// The lanes give every ray the state machine's result (depth, counts,
    /// outcome, certification) bit for bit: on every scene of the suite,
    /// with and without a refiner, with step caps that end rays early, the
    /// pixel-cone ε, `sphere-planar`, and packet widths that do and do not
    /// divide the rays.
    #[test]
    fn lanes_are_the_state_machine_bit_for_bit() {
        let variants: Vec<(Method, Settings, usize, bool)> = vec![
            (Method::Sphere, Settings::default(), 256, false),
            (
                Method::Sphere,
                Settings {
                    max_steps: 9,
                    ..Settings::default()
                },
                64,
                true,
            ),
            (
                Method::Sphere,
                Settings {
                    eps: 1e-5,
                    eps_rel: 1e-3,
                    refine: Some(Refiner::Bisection),
                    ..Settings::default()
                },
                37,
                false,
            ),
            (
                Method::Sphere,
                Settings {
                    refine: Some(Refiner::Illinois),
                    lipschitz: Some(0.5),
                    ..Settings::default()
                },
                256,
                false,
            ),
            (Method::SpherePlanar, Settings::default(), 100, true),
        ];
        let mut seen = [0usize; 4];
        for (name, tape, camera) in suite() {
            let mut ctx = Ctx::new(&tape);
            for (method, s, width, carried) in &variants {
                let s = Settings {
                    method: *method,
                    ..s.clone()
                };
                let p = Params::new(&tape, &s);
                let mut want = rays(&tape, &camera, &s, 48, *carried);
                let mut got = want.clone();
                run_packet_states(&p, &mut ctx, &mut want, *width);
                run(&p, &mut ctx, &mut got, *width);
                for (k, (a, b)) in want.iter().zip(&got).enumerate() {
                    let (ra, rb) = (a.result, b.result);
                    assert_eq!(
                        (ra.outcome, ra.t.to_bits(), ra.iterations, ra.evals),
                        (rb.outcome, rb.t.to_bits(), rb.iterations, rb.evals),
                        "{name}, {method:?}, ray {k}"
                    );
                    assert_eq!(
                        (ra.refine_evals, ra.bound_evals, ra.certified),
                        (rb.refine_evals, rb.bound_evals, rb.certified),
                        "{name}, {method:?}, ray {k}"
                    );
                    seen[ra.outcome as usize] += 1;
                }
            }
        }
        // Hits, misses and exhausted rays were all compared.
        assert!(seen.iter().take(3).all(|&c| c > 100), "{seen:?}");
    }
}
